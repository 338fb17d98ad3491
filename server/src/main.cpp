// pdr-server: thin entry point; everything else is in pdr::server and pdr::storage.
//   pdr-server [OPTIONS]                       serve
//   pdr-server token create|list|revoke ...    manage tokens in DIR/pdr.sqlite3
#include <sys/resource.h>

#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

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
  options.max_page_count = config.max_db_mib * 256;  // 4 KiB pages
  auto store = pdr::storage::open_sqlite_store(config.data_dir, options);
  const pdr::storage::StoreStats stats = store->stats();
  if (!stats.writable) {
    std::cerr << "pdr-server: warning: " << store->path().string()
              << " is not writable: serving reads only, ingest refused (" << stats.write_error << ")\n";
  }
  return store;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pdr::server;
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args.front() == "token") {
    return run_token_command(std::vector<std::string>(args.begin() + 1, args.end()), process_environment(),
                             std::cout, std::cerr);
  }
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
  try {
    raise_open_file_limit();
    std::shared_ptr<pdr::storage::Store> database = open_database(config);
    if (config.token.empty()) {
      if (!database || database->list_tokens().empty()) {
        std::cerr << "pdr-server: warning: no --token (PDR_TOKEN) and no stored token: any token is accepted\n";
      }
    }
    {
      Server server(config, database);
      server.start();
      std::cout << "listening on " << server.local_endpoint() << std::endl;  // flushed: tests wait for it
      server.run();
    }
    database.reset();  // commits what is queued, checkpoints and closes the file
    std::cerr << "pdr-server: stopped\n";
    return kExitOk;
  } catch (const std::exception& e) {
    std::cerr << "pdr-server: " << e.what() << '\n';
    return kExitFailure;
  }
}
