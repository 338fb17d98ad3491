#include "postgres_server.h"

#include <fcntl.h>
#include <grp.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

namespace pdr::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr const char* kUser = "pdr";  ///< the superuser initdb creates (trust auth)
constexpr const char* kUnprivileged = "nobody";

/// The bin directory holding initdb and postgres: PDR_PG_BINDIR, else the newest
/// /usr/lib/postgresql/<version>/bin.
std::optional<fs::path> bin_dir() {
  if (const char* env = std::getenv("PDR_PG_BINDIR"); env && *env) {
    if (fs::exists(fs::path(env) / "postgres")) return fs::path(env);
    return std::nullopt;
  }
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/usr/lib/postgresql", ec))
    if (fs::exists(entry.path() / "bin" / "postgres") && fs::exists(entry.path() / "bin" / "initdb"))
      found.push_back(entry.path() / "bin");
  if (found.empty()) return std::nullopt;
  std::sort(found.begin(), found.end());
  return found.back();
}

/// The user the server runs as when we are root.
const passwd* unprivileged_user() { return ::geteuid() == 0 ? ::getpwnam(kUnprivileged) : nullptr; }

/// Child side of spawn: drop root, die with the parent, send output to `log`, exec.
[[noreturn]] void exec_child(const std::vector<std::string>& argv, const fs::path& log,
                             bool as_unprivileged) {
  if (as_unprivileged) {
    const passwd* user = unprivileged_user();
    if (!user || ::setgroups(0, nullptr) != 0 || ::setgid(user->pw_gid) != 0 ||
        ::setuid(user->pw_uid) != 0)
      ::_exit(126);
  }
  // After setuid (a credential change clears it): SIGQUIT is PostgreSQL's immediate shutdown.
  ::prctl(PR_SET_PDEATHSIG, SIGQUIT);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd >= 0) {
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    ::close(fd);
  }
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  ::execv(args[0], args.data());
  ::_exit(127);
}

pid_t spawn(const std::vector<std::string>& argv, const fs::path& log, bool as_unprivileged) {
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) exec_child(argv, log, as_unprivileged);
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

int run(const std::vector<std::string>& argv, const fs::path& log, bool as_unprivileged) {
  return wait_exit(spawn(argv, log, as_unprivileged));
}

std::string tail_of(const fs::path& log) {
  std::ifstream in(log);
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  return text.size() > 2000 ? text.substr(text.size() - 2000) : text;
}

int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof addr;
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0)
    throw std::runtime_error("no free loopback port");
  ::close(fd);
  return ntohs(addr.sin_port);
}

void give_to_server_user(const fs::path& path) {
  if (const passwd* user = unprivileged_user())
    if (::chown(path.c_str(), user->pw_uid, user->pw_gid) != 0)
      throw std::runtime_error("cannot chown " + path.string() + " to " + kUnprivileged);
}

/// initdb takes seconds; a copy of its result a fraction. One template per machine, user and
/// PostgreSQL version, built once (in a temporary name, then renamed: races are harmless).
fs::path cached_template(const fs::path& bin) {
  const char* tmp = std::getenv("TMPDIR");
  const fs::path root = (tmp && *tmp) ? fs::path(tmp) : fs::path("/tmp");
  const std::string version = bin.parent_path().filename().string();
  const fs::path cached = root / ("pdr-pg-template-" + version + "-uid" +
                                  std::to_string(::geteuid()));
  if (fs::exists(cached / "PG_VERSION")) return cached;
  TempDir staging("pdr-pg-initdb");
  give_to_server_user(staging.path());
  const fs::path data = staging.path() / "data";
  const int rc = run({(bin / "initdb").string(), "-D", data.string(), "-U", kUser,
                      "--auth=trust", "--no-sync", "--no-instructions", "-E", "UTF8",
                      "--locale=C"},
                     staging.path() / "initdb.log", unprivileged_user() != nullptr);
  if (rc != 0)
    throw std::runtime_error("initdb failed (" + std::to_string(rc) + "): " +
                             tail_of(staging.path() / "initdb.log"));
  std::error_code ec;
  fs::rename(data, cached, ec);  // another process may have won the race: use theirs
  if (!fs::exists(cached / "PG_VERSION")) throw std::runtime_error("no PostgreSQL template");
  return cached;
}

}  // namespace

std::optional<std::string> PostgresServer::unavailable_reason() {
  if (!bin_dir())
    return std::string("PostgreSQL server binaries not found (install postgresql-15 with "
                       "cmake/install-deps.sh, or set PDR_PG_BINDIR)");
  if (::geteuid() == 0 && !unprivileged_user())
    return std::string("running as root and no user '") + kUnprivileged +
           "' to run PostgreSQL as";
  return std::nullopt;
}

PostgresServer::PostgresServer(bool fsync) : dir_("pdr-pg"), fsync_(fsync) {
  if (const auto reason = unavailable_reason()) throw std::runtime_error(*reason);
  const fs::path bin = *bin_dir();
  const fs::path cached = cached_template(bin);
  give_to_server_user(dir_.path());
  // cp -a keeps the owner (nobody) and the 0700 mode PostgreSQL insists on.
  if (run({"/bin/cp", "-a", cached.string(), data_dir().string()}, dir_.path() / "cp.log",
          false) != 0)
    throw std::runtime_error("cannot copy the PostgreSQL template: " + tail_of(dir_.path() / "cp.log"));
  port_ = free_port();
  start();
}

PostgresServer::~PostgresServer() {
  try {
    if (running()) stop(true);
  } catch (...) {
    // the temporary directory goes anyway
  }
}

void PostgresServer::start() {
  if (running()) return;
  const fs::path bin = *bin_dir();
  const fs::path log = dir_.path() / "server.log";
  // Tests: fsync off (a process kill still loses nothing committed: the WAL write() happened;
  // only power loss would), small memory, no background noise.
  pid_ = spawn({(bin / "postgres").string(), "-D", data_dir().string(), "-p",
                std::to_string(port_), "-k", dir_.path().string(), "-c",
                "listen_addresses=127.0.0.1", "-c", fsync_ ? "fsync=on" : "fsync=off", "-c",
                fsync_ ? "full_page_writes=on" : "full_page_writes=off",
                "-c", fsync_ ? "shared_buffers=256MB" : "shared_buffers=32MB", "-c", "max_connections=60", "-c",
                fsync_ ? "autovacuum=on" : "autovacuum=off", "-c", "log_min_messages=warning"},
               log, unprivileged_user() != nullptr);
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error("postgres exited at start: " + tail_of(log));
    }
    if (run({(bin / "pg_isready").string(), "-q", "-h", "127.0.0.1", "-p", std::to_string(port_),
             "-t", "1"},
            dir_.path() / "isready.log", false) == 0)
      return;
    std::this_thread::sleep_for(50ms);
  }
  stop(true);
  throw std::runtime_error("postgres did not become ready in 30 s: " + tail_of(log));
}

void PostgresServer::stop(bool crash) {
  if (!running()) return;
  ::kill(pid_, crash ? SIGQUIT : SIGINT);
  // The postmaster exits once every backend has; force it after 20 s.
  for (int i = 0; i < 400; ++i) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return;
    }
    std::this_thread::sleep_for(50ms);
  }
  ::kill(pid_, SIGKILL);
  wait_exit(pid_);
  pid_ = -1;
}

std::string PostgresServer::url(const std::string& database) const {
  return "postgresql://" + std::string(kUser) + "@127.0.0.1:" + std::to_string(port_) + "/" +
         database;
}

std::string PostgresServer::create_database() {
  // A fresh server's own database is empty: the first test of a process (ctest runs each
  // test in its own) uses it and saves a createdb.
  if (database_count_++ == 0) return url("postgres");
  const std::string name = "pdr_test_" + std::to_string(database_count_);
  const fs::path bin = *bin_dir();
  if (run({(bin / "createdb").string(), "-h", "127.0.0.1", "-p", std::to_string(port_), "-U",
           kUser, name},
          dir_.path() / "createdb.log", false) != 0)
    throw std::runtime_error("createdb failed: " + tail_of(dir_.path() / "createdb.log"));
  return url(name);
}

}  // namespace pdr::test
