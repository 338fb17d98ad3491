// pdr-server: thin entry point; everything else is in pdr::server and pdr::storage.
//   pdr-server [OPTIONS]                       serve
//   pdr-server token create|list|revoke ...    manage tokens in DIR/pdr.sqlite3
//   pdr-server check --data-dir DIR            SQLite's integrity check of DIR/pdr.sqlite3
#include <sys/resource.h>

#include <chrono>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "auth.h"
#include "log.h"
#include "pdr/server/config.h"
#include "server.h"
#include "token_command.h"
#include "pdr/storage/sqlite_store.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// Every connection is a file descriptor: use the hard limit, not the (often 1024) soft one.
void raise_open_file_limit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    setrlimit(RLIMIT_NOFILE, &limit);
  }
}

std::shared_ptr<pdr::storage::Store> open_database(const pdr::server::ServerConfig& config) {
  if (config.data_dir.empty() || config.storage == "memory") return nullptr;
  pdr::storage::SqliteOptions options;
  options.durability = config.durability == "power-loss" ? pdr::storage::Durability::power_loss
                                                         : pdr::storage::Durability::process_crash;
  options.max_queued_records = static_cast<std::int64_t>(config.storage_queue_records);
  options.sample_linger_ms = config.chunk_linger_ms;
  options.read_only = config.read_only;
  options.exclusive_process = true;  // one server per data directory (token commands may join)
  options.max_page_count = config.max_db_mib * 256;  // 4 KiB pages
  // A failed transaction fails every write in it (no ack): say why, once per transaction, with
  // what it held; a slow one explains late acks. The sessions log their own refusals.
  options.on_transaction = [slow = std::chrono::milliseconds(config.slow_commit_ms)](
                               const pdr::storage::TransactionReport& report) {
    namespace log = pdr::server::log;
    if (report.error != pdr::storage::Errc::ok) {
      log::error("storage_failed")
          .field("code", pdr::storage::to_string(report.error))
          .field("writes_failed", static_cast<std::uint64_t>(report.completions))
          .field("duration_ms", static_cast<double>(report.duration.count()) / 1000.0);
    } else if (report.duration >= slow) {
      log::warn("slow_commit")
          .field("duration_ms", static_cast<double>(report.duration.count()) / 1000.0)
          .field("samples", report.samples)
          .field("poses", report.poses)
          .field("writes", static_cast<std::uint64_t>(report.completions));
    }
  };
  auto store = pdr::storage::open_sqlite_store(config.data_dir, options);
  const pdr::storage::StoreStats stats = store->stats();
  if (!stats.writable) {
    pdr::server::log::warn("database_read_only")
        .field("file", store->path().string())
        .field("reason", stats.write_error)
        .field("effect", "serving reads only, ingest refused");
  }
  return store;
}

// No open door: a server that nothing would admit makes a token, printed here once (stdout, so
// that it reaches the operator's terminal or `podman logs`, never the event log's fields).
void announce_startup_token(pdr::server::ServerConfig& config, pdr::storage::Store* database) {
  namespace log = pdr::server::log;
  if (config.no_auth) {
    log::warn("open_access").field("reason", "--no-auth: every request is admitted without a token");
    return;
  }
  try {
    const auto created = pdr::server::create_startup_token(config, database);
    if (!created) return;
    if (created->id.empty()) {
      std::cout << "no token configured and no data directory: this run's token (scopes ingest and read) is "
                << created->secret << std::endl;
    } else {
      std::cout << "no token configured: created admin token " << created->id
                << " (shown once, stored hashed): " << created->secret << std::endl;
    }
    log::info("startup_token_created").field("id", created->id).field("scope", created->scope);
  } catch (const std::exception& e) {
    log::error("no_token").field("reason", "no token admits anyone and none could be created; create one with "
                                           "`pdr-server token create`").field("error", e.what());
  }
}

// `pdr-server check --data-dir DIR`: opens the file read-only (nothing is migrated or
// written) and prints what PRAGMA integrity_check found; exit 0 only for "ok".
int run_check(const std::vector<std::string>& args) {
  std::filesystem::path data_dir;
  bool usage_ok = true;
  for (std::size_t i = 0; i < args.size() && usage_ok; ++i) {
    if (args[i] == "--data-dir" && i + 1 < args.size()) data_dir = args[++i];
    else if (args[i].rfind("--data-dir=", 0) == 0) data_dir = args[i].substr(11);
    else usage_ok = false;
  }
  if (!usage_ok || data_dir.empty()) {
    std::cerr << "usage: pdr-server check --data-dir DIR\n";
    return kExitUsage;
  }
  try {
    pdr::storage::SqliteOptions options;
    options.read_only = true;
    options.read_connections = 1;
    const auto store = pdr::storage::open_sqlite_store(data_dir, options);
    const std::string found = store->integrity_check();
    std::cout << store->path().string() << ": integrity check: " << found << '\n';
    return found == "ok" ? kExitOk : kExitFailure;
  } catch (const std::exception& e) {
    std::cout << "pdr-server check: " << e.what() << '\n';
    return kExitFailure;
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pdr::server;
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args.front() == "token") {
    return run_token_command(std::vector<std::string>(args.begin() + 1, args.end()), process_environment(),
                             std::cout, std::cerr);
  }
  if (!args.empty() && args.front() == "check") return run_check(std::vector<std::string>(args.begin() + 1, args.end()));
  ServerConfig config;
  try {
    config = load_config(args, process_environment(), filesystem_reader());
  } catch (const ConfigError& e) {
    std::cerr << "pdr-server: " << e.what() << "\nTry 'pdr-server --help'.\n";
    return kExitUsage;
  }
  if (config.help) {
    std::cout << server_usage();
    return kExitOk;
  }
  if (config.print_options_markdown) {
    std::cout << options_markdown();
    return kExitOk;
  }
  pdr::server::log::set_level(pdr::server::log::level_from_string(config.log_level).value_or(pdr::server::log::Level::info));
  try {
    raise_open_file_limit();
    std::shared_ptr<pdr::storage::Store> database = open_database(config);
    announce_startup_token(config, database.get());
    {
      Server server(config, database);
      server.start();
      std::cout << "listening on " << server.local_endpoint() << std::endl;  // flushed: tests wait for it
      server.run();
    }
    database.reset();  // commits what is queued, checkpoints and closes the file
    pdr::server::log::info("stopped");
    std::cerr << "pdr-server: stopped\n";  // the line scripts wait for, at every log level
    return kExitOk;
  } catch (const std::exception& e) {
    std::cerr << "pdr-server: " << e.what() << '\n';
    return kExitFailure;
  }
}
