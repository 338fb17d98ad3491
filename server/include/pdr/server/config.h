// pdr-server configuration: every setting as a flag, an environment variable and a config-file
// key, with precedence flag > environment > config file > default.
//   flag `--max-sessions N`  env `PDR_MAX_SESSIONS`  file line `max-sessions = N`
// Configuration errors are exceptions (ConfigError): they happen once, at start.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace pdr::server {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ServerConfig {
  std::string listen_address = "127.0.0.1";  ///< --listen ADDR:PORT
  std::uint16_t listen_port = 8080;          ///< 0: the OS picks a free port
  std::string data_dir;                      ///< --data-dir; empty: nothing on disk (in memory)
  int threads = 2;  ///< --threads: network threads, one io_context each (connections, sessions)
  std::string token;                         ///< --token: a token with scopes ingest and read
  bool no_auth = false;  ///< --no-auth: every request admitted (local development, loopback only)
  std::size_t max_sessions = 10000;          ///< active + lingering
  std::size_t max_frame_bytes = 262144;      ///< WebSocket message limit, bytes
  std::size_t max_samples_per_frame = 1000;
  double idle_timeout_s = 30.0;
  double handshake_timeout_s = 10.0;         ///< TCP accept to hello
  double linger_s = 60.0;                    ///< a detached session waits this long for a resume
  double output_rate_hz = 10.0;              ///< default pose rate; 0 = every sample
  std::size_t max_queued_frames = 16;        ///< per session, before its socket stops being read
  std::size_t max_write_queue = 512;         ///< messages per connection
  std::size_t max_subscribers = 8;           ///< live subscribers per session
  double shutdown_grace_s = 10.0;            ///< SIGTERM: longest wait for sessions to close
  std::size_t max_unacked_frames = 256;      ///< per session: applied, not yet committed
  std::string storage = "sqlite";            ///< --storage sqlite|memory (with a data dir)
  std::string durability = "process-crash";  ///< or "power-loss" (an fsync per transaction)
  std::size_t storage_queue_records = 1'000'000;  ///< the writer's bounded queue
  int chunk_linger_ms = 200;  ///< samples per stored chunk (a row each) vs how soon acks come
  bool read_only = false;                    ///< --read-only: open the database for reads only
  std::int64_t max_db_mib = 0;               ///< --max-db-mib: cap the database file (0: none)
  int retention_days = 0;                    ///< delete ended sessions older than this; 0: keep
  int retention_raw_days = 0;                ///< delete their raw samples after this; 0: keep
  std::string cors_origins;                  ///< comma-separated origins, "*" for any; "": none
  std::size_t max_upload_bytes = 256u << 20; ///< POST /v1/recordings body limit
  int rest_threads = 2;                      ///< threads for REST handlers and restores
  std::string config_file;                   ///< --config FILE (key = value lines)
  std::string log_level = "info";            ///< --log-level debug|info|warn|error|off
  int slow_commit_ms = 500;                  ///< log a storage transaction slower than this
  bool help = false;
  bool print_options_markdown = false;  ///< --print-options-markdown: the docs' options table
};

/// Looks up an environment variable (injectable for tests).
using EnvLookup = std::function<std::optional<std::string>(const std::string& name)>;
/// Reads a whole file; throws ConfigError if it cannot (injectable for tests).
using FileReader = std::function<std::string(const std::string& path)>;

EnvLookup process_environment();
FileReader filesystem_reader();

/// Builds the configuration from the arguments after the program name, the environment and
/// the config file (from --config, else PDR_CONFIG). Accepts `--opt VALUE` and `--opt=VALUE`.
/// Throws ConfigError naming the option and the source (flag, variable, file:line).
ServerConfig load_config(const std::vector<std::string>& args, const EnvLookup& env,
                         const FileReader& read_file);

/// Parses `key = value` lines (`#` comments, blank lines) into the config; keys are the flag
/// names without dashes in front (`max-sessions`, `max_sessions` also accepted).
void apply_config_text(ServerConfig& config, std::string_view text, const std::string& source_name);

/// Whether `token` equals config.token (compared in constant time); false when none is set.
bool token_accepted(const ServerConfig& config, std::string_view token);

/// 127.0.0.0/8, ::1 or localhost: the addresses --no-auth may listen on.
bool is_loopback_address(std::string_view address);

/// The --help text, generated from the options table (src/options.cpp).
std::string server_usage();
/// The options as a markdown table (option, environment variable, default, meaning): the
/// configuration table of docs/deployment.md, kept equal to it by a test.
std::string options_markdown();

}  // namespace pdr::server
