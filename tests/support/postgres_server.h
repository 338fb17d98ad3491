// A real PostgreSQL server for a test: its own data directory (a copy of a cached initdb
// template), a free loopback port, trust authentication for user "pdr", stopped and removed
// at destruction. PostgreSQL refuses to run as root, so as root the server (and initdb) run
// as the unprivileged system user "nobody" in a directory it owns.
//
// Where Debian's postgresql-15 (or PDR_PG_BINDIR) is missing, unavailable_reason() says so
// and tests GTEST_SKIP with it.
//
// Thread safety: none; one test thread drives it. The server dies with the test process
// (PR_SET_PDEATHSIG), also when the test crashes.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "temp_dir.h"

namespace pdr::test {

class PostgresServer {
 public:
  /// Why no server can be started here (no binaries, no unprivileged user), or nullopt.
  static std::optional<std::string> unavailable_reason();

  /// Starts a server (throws std::runtime_error with the server log's tail on failure).
  /// Tests run with fsync off (a killed process still loses nothing committed); benchmarks
  /// pass fsync = true to measure what a deployment pays.
  explicit PostgresServer(bool fsync = false);
  ~PostgresServer();
  PostgresServer(const PostgresServer&) = delete;
  PostgresServer& operator=(const PostgresServer&) = delete;

  /// A new, empty database (the first call: the server's own, still empty); its URL.
  std::string create_database();
  std::string url(const std::string& database) const;
  int port() const { return port_; }

  /// Stops the server: `crash` = immediate shutdown (SIGQUIT: no checkpoint, recovery on the
  /// next start, as after a crash), else a fast shutdown (SIGINT).
  void stop(bool crash = false);
  /// Starts it again on the same port and data (after stop()).
  void start();
  bool running() const { return pid_ > 0; }

 private:
  std::filesystem::path data_dir() const { return dir_.path() / "data"; }

  TempDir dir_;
  int port_ = 0;
  bool fsync_ = false;
  pid_t pid_ = -1;
  int database_count_ = 0;
};

}  // namespace pdr::test
