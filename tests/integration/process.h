// Child processes for the integration tests: the real pdr-server, and one-shot runs of the
// command-line tools. posix_spawn with pipes, no shell; output is drained on a thread so a
// chatty child never blocks on a full pipe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <sys/types.h>
#include <thread>
#include <vector>

#include "temp_dir.h"  // TempDir: tests hold their server data dirs and files in one

namespace pdr::test {

using namespace std::chrono_literals;

/// How a child ended: exit_code when it exited, signal when a signal killed it.
struct ExitStatus {
  std::optional<int> exit_code;
  std::optional<int> signal;
  bool timed_out = false;  ///< still running at the deadline: it was killed
};

/// A running child with stdout and stderr captured (merged in one transcript per stream).
class ChildProcess {
 public:
  /// Environment entries in `env_overrides` replace or add to this process's environment.
  ChildProcess(const std::string& exe, const std::vector<std::string>& args,
               const std::map<std::string, std::string>& env_overrides = {});
  ~ChildProcess();  ///< SIGKILLs a child still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// Waits until stdout holds a line starting with `prefix`; returns that line, or nothing at
  /// the deadline or when the child closed its stdout first.
  std::optional<std::string> wait_for_stdout_line(const std::string& prefix,
                                                  std::chrono::milliseconds timeout);
  void send_signal(int signal_number);
  /// Waits for the child to end; at the deadline it is SIGKILLed and timed_out is set.
  ExitStatus wait(std::chrono::milliseconds timeout);
  bool running();
  /// After the child ended: waits until all its output has been read.
  void join_output();
  std::string stdout_text();
  std::string stderr_text();

 private:
  void drain();  // the reader thread

  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  int stderr_fd_ = -1;
  std::optional<ExitStatus> status_;
  std::mutex mutex_;
  std::condition_variable output_changed_;
  std::string stdout_;
  std::string stderr_;
  bool stdout_closed_ = false;
  std::thread reader_;
};

struct RunResult {
  ExitStatus status;
  std::string out;
  std::string err;
  bool exited_ok() const { return status.exit_code && *status.exit_code == 0; }
};

/// Runs a tool to the end (killed at the deadline).
RunResult run_process(const std::string& exe, const std::vector<std::string>& args,
                      std::chrono::milliseconds timeout = 300s,
                      const std::map<std::string, std::string>& env_overrides = {});

/// A pdr-server on 127.0.0.1 with a random port, its own data dir and token "T" (by default).
/// Extra flags are appended to the command line. Prints the server's output to stderr at
/// destruction when the current test failed.
/// A data directory the caller owns (a restart on the same database).
struct ExistingDataDir {
  std::filesystem::path path;
};

class ServerProcess {
 public:
  static constexpr const char* kToken = "T";

  explicit ServerProcess(std::vector<std::string> extra_args = {},
                         std::map<std::string, std::string> env_overrides = {});
  explicit ServerProcess(ExistingDataDir data_dir, std::vector<std::string> extra_args = {},
                         std::map<std::string, std::string> env_overrides = {});
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  bool started() const { return port_ != 0; }
  pid_t pid() const { return child_.pid(); }
  unsigned short port() const { return port_; }
  std::string port_text() const { return std::to_string(port_); }
  std::string url() const { return "ws://127.0.0.1:" + port_text(); }
  const std::filesystem::path& data_dir() const { return dir_; }
  /// SIGTERM, then waits (SIGKILL at the deadline).
  ExitStatus terminate(std::chrono::milliseconds timeout = 60s);
  void send_signal(int signal_number) { child_.send_signal(signal_number); }
  ExitStatus wait(std::chrono::milliseconds timeout = 60s) { return child_.wait(timeout); }
  bool running() { return child_.running(); }
  std::string transcript();  ///< stdout and stderr so far, for failure messages
  /// After the server ended: waits until all its output has been read.
  void join_output() { child_.join_output(); }
  std::string stdout_text() { return child_.stdout_text(); }
  std::string stderr_text() { return child_.stderr_text(); }  ///< the event log

 private:
  TempDir data_dir_;
  std::filesystem::path dir_;  ///< data_dir_ or the caller's
  ChildProcess child_;
  unsigned short port_ = 0;
};

}  // namespace pdr::test
