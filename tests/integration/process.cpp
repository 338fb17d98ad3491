#include "process.h"

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <fcntl.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <stdexcept>

extern char** environ;

namespace pdr::test {

namespace {

[[noreturn]] void throw_errno(const std::string& what) {
  throw std::runtime_error(what + ": " + std::strerror(errno));
}

std::vector<std::string> merged_environment(const std::map<std::string, std::string>& overrides) {
  std::vector<std::string> env;
  for (char** entry = environ; *entry; ++entry) {
    const std::string text(*entry);
    const std::string name = text.substr(0, text.find('='));
    if (!overrides.contains(name)) env.push_back(text);
  }
  for (const auto& [name, value] : overrides) env.push_back(name + "=" + value);
  return env;
}

std::vector<char*> c_strings(std::vector<std::string>& strings) {
  std::vector<char*> pointers;
  for (std::string& text : strings) pointers.push_back(text.data());
  pointers.push_back(nullptr);
  return pointers;
}

ExitStatus status_from_wait(int wait_status) {
  ExitStatus status;
  if (WIFEXITED(wait_status)) status.exit_code = WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) status.signal = WTERMSIG(wait_status);
  return status;
}

}  // namespace

ChildProcess::ChildProcess(const std::string& exe, const std::vector<std::string>& args,
                           const std::map<std::string, std::string>& env_overrides) {
  std::array<int, 2> out_pipe{};
  std::array<int, 2> err_pipe{};
  if (pipe2(out_pipe.data(), O_CLOEXEC) != 0 || pipe2(err_pipe.data(), O_CLOEXEC) != 0) {
    throw_errno("pipe2");
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);
  std::vector<std::string> argv_strings{exe};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<std::string> env_strings = merged_environment(env_overrides);
  std::vector<char*> argv = c_strings(argv_strings);
  std::vector<char*> envp = c_strings(env_strings);
  const int rc = posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  close(out_pipe[1]);
  close(err_pipe[1]);
  stdout_fd_ = out_pipe[0];
  stderr_fd_ = err_pipe[0];
  if (rc != 0) {
    close(stdout_fd_);
    close(stderr_fd_);
    errno = rc;
    throw_errno("posix_spawn " + exe);
  }
  reader_ = std::thread([this] { drain(); });
}

ChildProcess::~ChildProcess() {
  if (running()) {
    kill(pid_, SIGKILL);
    wait(10s);
  }
  if (reader_.joinable()) reader_.join();
  close(stdout_fd_);
  close(stderr_fd_);
}

// Reads both pipes until the child closes them; never blocks the child.
void ChildProcess::drain() {
  std::array<pollfd, 2> fds{pollfd{stdout_fd_, POLLIN, 0}, pollfd{stderr_fd_, POLLIN, 0}};
  std::array<char, 65536> buffer{};
  int open_count = 2;
  while (open_count > 0) {
    if (poll(fds.data(), fds.size(), -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      const ssize_t n = read(fds[i].fd, buffer.data(), buffer.size());
      std::lock_guard lock(mutex_);
      if (n > 0) {
        (i == 0 ? stdout_ : stderr_).append(buffer.data(), static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        if (i == 0) stdout_closed_ = true;
        fds[i].fd = -1;
        --open_count;
      }
      output_changed_.notify_all();
    }
  }
}

std::optional<std::string> ChildProcess::wait_for_stdout_line(const std::string& prefix,
                                                              std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  std::optional<std::string> found;
  const auto has_line = [&] {
    for (std::size_t start = 0; start < stdout_.size();) {
      const std::size_t end = stdout_.find('\n', start);
      if (end == std::string::npos) break;
      if (stdout_.compare(start, prefix.size(), prefix) == 0) {
        found = stdout_.substr(start, end - start);
        return true;
      }
      start = end + 1;
    }
    return stdout_closed_;
  };
  output_changed_.wait_for(lock, timeout, has_line);
  return found;
}

void ChildProcess::send_signal(int signal_number) {
  if (!status_) kill(pid_, signal_number);
}

bool ChildProcess::running() {
  if (status_) return false;
  int wait_status = 0;
  const pid_t rc = waitpid(pid_, &wait_status, WNOHANG);
  if (rc == pid_) status_ = status_from_wait(wait_status);
  return !status_;
}

ExitStatus ChildProcess::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  // Polling waitpid: a child's exit has no portable waitable handle short of pidfd.
  while (running()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      kill(pid_, SIGKILL);
      int wait_status = 0;
      waitpid(pid_, &wait_status, 0);
      status_ = status_from_wait(wait_status);
      status_->timed_out = true;
      break;
    }
    std::this_thread::sleep_for(5ms);
  }
  return *status_;
}

void ChildProcess::join_output() {
  // The child has ended, so its pipes close and the reader returns.
  if (reader_.joinable()) reader_.join();
}

std::string ChildProcess::stdout_text() {
  std::lock_guard lock(mutex_);
  return stdout_;
}

std::string ChildProcess::stderr_text() {
  std::lock_guard lock(mutex_);
  return stderr_;
}

RunResult run_process(const std::string& exe, const std::vector<std::string>& args,
                      std::chrono::milliseconds timeout,
                      const std::map<std::string, std::string>& env_overrides) {
  RunResult result;
  {
    ChildProcess child(exe, args, env_overrides);
    result.status = child.wait(timeout);
    child.join_output();
    result.out = child.stdout_text();
    result.err = child.stderr_text();
  }
  return result;
}

}  // namespace pdr::test
