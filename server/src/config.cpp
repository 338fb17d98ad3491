#include "pdr/server/config.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace pdr::server {

namespace {

using Setter = void (*)(ServerConfig&, const std::string& value);

struct Option {
  std::string_view name;  ///< flag name without "--"; env is PDR_ + upper snake case
  Setter set;
};

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return std::string(text.substr(first, last - first + 1));
}

long long parse_integer(const std::string& value, long long min, long long max) {
  long long number = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc() || end != value.data() + value.size() || number < min || number > max) {
    throw ConfigError("expected an integer in " + std::to_string(min) + " .. " +
                      std::to_string(max) + ", got \"" + value + "\"");
  }
  return number;
}

std::size_t parse_count(const std::string& value, long long max) {
  return static_cast<std::size_t>(parse_integer(value, 1, max));
}

double parse_seconds(const std::string& value, double min, double max) {
  double number = 0.0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc() || end != value.data() + value.size() || !std::isfinite(number) ||
      number < min || number > max) {
    throw ConfigError("expected a number in " + std::to_string(min) + " .. " +
                      std::to_string(max) + ", got \"" + value + "\"");
  }
  return number;
}

// "ADDR:PORT" with ADDR an IPv4 address or host name, or "[v6]:PORT".
void set_listen(ServerConfig& c, const std::string& value) {
  const auto colon = value.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw ConfigError("expected ADDR:PORT (e.g. 127.0.0.1:8080), got \"" + value + "\"");
  }
  std::string address = value.substr(0, colon);
  if (address.size() >= 2 && address.front() == '[' && address.back() == ']') {
    address = address.substr(1, address.size() - 2);
  }
  c.listen_port = static_cast<std::uint16_t>(parse_integer(value.substr(colon + 1), 0, 65535));
  c.listen_address = address;
}

constexpr long long kMaxCount = 100'000'000;

void set_choice(std::string& field, const std::string& value, std::initializer_list<std::string_view> allowed) {
  for (const std::string_view choice : allowed) {
    if (value == choice) {
      field = value;
      return;
    }
  }
  std::string list;
  for (const std::string_view choice : allowed) list += (list.empty() ? "" : ", ") + std::string(choice);
  throw ConfigError("expected one of " + list + ", got \"" + value + "\"");
}

constexpr std::array<Option, 30> kOptions{{
    {"listen", set_listen},
    {"data-dir", [](ServerConfig& c, const std::string& v) { c.data_dir = v; }},
    {"threads",
     [](ServerConfig& c, const std::string& v) { c.threads = static_cast<int>(parse_integer(v, 1, 256)); }},
    {"token", [](ServerConfig& c, const std::string& v) { c.token = v; }},
    {"max-sessions", [](ServerConfig& c, const std::string& v) { c.max_sessions = parse_count(v, kMaxCount); }},
    {"max-frame-bytes",
     [](ServerConfig& c, const std::string& v) { c.max_frame_bytes = parse_count(v, 64LL << 20); }},
    {"max-samples-per-frame",
     [](ServerConfig& c, const std::string& v) { c.max_samples_per_frame = parse_count(v, 1'000'000); }},
    {"idle-timeout-s",
     [](ServerConfig& c, const std::string& v) { c.idle_timeout_s = parse_seconds(v, 0.1, 86400); }},
    {"handshake-timeout-s",
     [](ServerConfig& c, const std::string& v) { c.handshake_timeout_s = parse_seconds(v, 0.1, 3600); }},
    {"linger-s", [](ServerConfig& c, const std::string& v) { c.linger_s = parse_seconds(v, 0, 86400); }},
    {"output-rate-hz",
     [](ServerConfig& c, const std::string& v) { c.output_rate_hz = parse_seconds(v, 0, 1000); }},
    {"max-queued-frames",
     [](ServerConfig& c, const std::string& v) { c.max_queued_frames = parse_count(v, 1'000'000); }},
    {"max-write-queue",
     [](ServerConfig& c, const std::string& v) { c.max_write_queue = parse_count(v, 1'000'000); }},
    {"max-subscribers",
     [](ServerConfig& c, const std::string& v) { c.max_subscribers = parse_count(v, 1'000'000); }},
    {"shutdown-grace-s",
     [](ServerConfig& c, const std::string& v) { c.shutdown_grace_s = parse_seconds(v, 0, 3600); }},
    {"max-unacked-frames",
     [](ServerConfig& c, const std::string& v) { c.max_unacked_frames = parse_count(v, 1'000'000); }},
    {"storage", [](ServerConfig& c, const std::string& v) { set_choice(c.storage, v, {"sqlite", "memory"}); }},
    {"durability",
     [](ServerConfig& c, const std::string& v) { set_choice(c.durability, v, {"process-crash", "power-loss"}); }},
    {"storage-queue-records",
     [](ServerConfig& c, const std::string& v) { c.storage_queue_records = parse_count(v, kMaxCount); }},
    {"chunk-linger-ms",
     [](ServerConfig& c, const std::string& v) { c.chunk_linger_ms = static_cast<int>(parse_integer(v, 0, 60'000)); }},
    {"read-only",
     [](ServerConfig& c, const std::string& v) {
       if (v != "true" && v != "false") throw ConfigError("expected true or false, got \"" + v + "\"");
       c.read_only = v == "true";
     }},
    {"max-db-mib", [](ServerConfig& c, const std::string& v) { c.max_db_mib = parse_integer(v, 0, 1LL << 30); }},
    {"retention-days",
     [](ServerConfig& c, const std::string& v) { c.retention_days = static_cast<int>(parse_integer(v, 0, 36500)); }},
    {"retention-raw-days",
     [](ServerConfig& c, const std::string& v) { c.retention_raw_days = static_cast<int>(parse_integer(v, 0, 36500)); }},
    {"cors-origins", [](ServerConfig& c, const std::string& v) { c.cors_origins = v; }},
    {"max-upload-bytes",
     [](ServerConfig& c, const std::string& v) { c.max_upload_bytes = parse_count(v, 1LL << 32); }},
    {"rest-threads",
     [](ServerConfig& c, const std::string& v) { c.rest_threads = static_cast<int>(parse_integer(v, 1, 64)); }},
    {"config", [](ServerConfig& c, const std::string& v) { c.config_file = v; }},
    {"help", nullptr},
    {"h", nullptr},
}};

const Option* find_option(std::string_view name) {
  std::string normalised(name);
  std::replace(normalised.begin(), normalised.end(), '_', '-');
  for (const Option& option : kOptions) {
    if (option.name == normalised) return &option;
  }
  return nullptr;
}

std::string env_name(std::string_view option) {
  std::string name = "PDR_";
  for (char c : option) {
    name += c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return name;
}

void apply(ServerConfig& config, const Option& option, const std::string& value,
           const std::string& source) {
  try {
    option.set(config, value);
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
}

struct FlagValue {
  const Option* option;
  std::string value;
  std::string flag;
};

// Splits the command line into (option, value) pairs without applying them yet.
std::vector<FlagValue> parse_flags(const std::vector<std::string>& args, bool& help) {
  std::vector<FlagValue> flags;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h" || arg == "--help") {
      help = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0) throw ConfigError("unexpected argument \"" + arg + "\"");
    const auto equals = arg.find('=');
    const std::string name = arg.substr(2, equals == std::string::npos ? std::string::npos : equals - 2);
    const Option* option = find_option(name);
    if (option == nullptr || option->set == nullptr) throw ConfigError("unknown option --" + name);
    if (equals != std::string::npos) {
      flags.push_back({option, arg.substr(equals + 1), "--" + name});
    } else if (i + 1 < args.size()) {
      flags.push_back({option, args[++i], "--" + name});
    } else {
      throw ConfigError("option --" + name + " needs a value");
    }
  }
  return flags;
}

void apply_environment(ServerConfig& config, const EnvLookup& env) {
  for (const Option& option : kOptions) {
    if (option.set == nullptr || option.name == "config") continue;
    const std::string name = env_name(option.name);
    if (const std::optional<std::string> value = env(name)) apply(config, option, *value, name);
  }
}

}  // namespace

void apply_config_text(ServerConfig& config, std::string_view text, const std::string& source_name) {
  std::istringstream lines{std::string(text)};
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    const std::string content = trim(line.substr(0, line.find('#')));
    if (content.empty()) continue;
    const std::string where = source_name + ":" + std::to_string(number);
    const auto equals = content.find('=');
    if (equals == std::string::npos) throw ConfigError(where + ": expected key = value");
    const std::string key = trim(content.substr(0, equals));
    const Option* option = find_option(key);
    if (option == nullptr || option->set == nullptr || option->name == "config") {
      throw ConfigError(where + ": unknown key \"" + key + "\"");
    }
    apply(config, *option, trim(content.substr(equals + 1)), where);
  }
}

ServerConfig load_config(const std::vector<std::string>& args, const EnvLookup& env,
                         const FileReader& read_file) {
  ServerConfig config;
  const std::vector<FlagValue> flags = parse_flags(args, config.help);
  // The config file is found first (flag, then environment), so that it can be overridden.
  std::string config_file;
  if (const std::optional<std::string> from_env = env("PDR_CONFIG")) config_file = *from_env;
  for (const FlagValue& flag : flags) {
    if (flag.option->name == "config") config_file = flag.value;
  }
  if (!config_file.empty()) apply_config_text(config, read_file(config_file), config_file);
  apply_environment(config, env);
  for (const FlagValue& flag : flags) apply(config, *flag.option, flag.value, flag.flag);
  config.config_file = config_file;
  return config;
}

EnvLookup process_environment() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* value = std::getenv(name.c_str());  // read at start, before threads exist
    if (value == nullptr) return std::nullopt;
    return std::string(value);
  };
}

FileReader filesystem_reader() {
  return [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ConfigError("cannot read config file " + path);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  };
}

bool token_accepted(const ServerConfig& config, std::string_view token) {
  const std::string_view expected = config.token;
  if (expected.empty()) return true;
  // No early exit: the time taken does not reveal how long a matching prefix is.
  unsigned difference = token.size() == expected.size() ? 0u : 1u;
  for (std::size_t i = 0; i < token.size(); ++i) {
    difference |= static_cast<unsigned char>(token[i]) ^
                  static_cast<unsigned char>(expected[i % expected.size()]);
  }
  return difference == 0;
}

std::string_view server_usage() {
  return R"(Usage: pdr-server [OPTIONS]
       pdr-server token create --scope ingest|read|admin [--device ID] [--label TEXT] --data-dir DIR
       pdr-server token list --data-dir DIR
       pdr-server token revoke ID --data-dir DIR
Streaming pedestrian-dead-reckoning server (protocol: docs/protocol.md).

Every option can also be set by an environment variable (PDR_ and the option in upper snake
case, e.g. PDR_MAX_SESSIONS) or a config file line (max-sessions = 100).
Precedence: flag > environment > config file > default.

  --listen ADDR:PORT          listen address (default 127.0.0.1:8080; port 0: a free port,
                              printed as "listening on ADDR:PORT")
  --data-dir DIR              data directory (created if missing; default: none, in memory)
  --threads N                 threads running connections and estimators (default 2)
  --token T                   a token with scopes ingest and read (stream, live, REST reads);
                              tokens with scopes: `pdr-server token create`. Neither: any token
                              is accepted (with a warning)
  --max-sessions N            active + lingering sessions (default 10000)
  --max-frame-bytes N         largest WebSocket message (default 262144)
  --max-samples-per-frame N   (default 1000)
  --idle-timeout-s S          drop a silent connection after S s, pinging at S/2 (default 30)
  --handshake-timeout-s S     accept to hello (default 10)
  --linger-s S                keep a detached session for a resume (default 60)
  --output-rate-hz R          default pose rate, 0 = every sample (default 10)
  --max-queued-frames N       per session, before its socket stops being read (default 16)
  --max-write-queue N         messages per connection (default 512)
  --max-subscribers N         live subscribers per session (default 8)
  --shutdown-grace-s S        longest wait for sessions to close on SIGTERM (default 10)
  --max-unacked-frames N      per session, applied but not yet committed, before its socket
                              stops being read (default 256)
  --storage sqlite|memory     with --data-dir: SQLite file DIR/pdr.sqlite3 (default), or
                              nothing on disk (no REST data, no resume after a restart)
  --durability MODE           process-crash (default: acked data survives kill -9) or
                              power-loss (an fsync per batched transaction)
  --storage-queue-records N   storage writer queue bound; full: ingest waits, no ack (1000000)
  --chunk-linger-ms MS        a session's samples gather this long into one stored chunk (one
                              row) before commit; acks wait for it (default 200)
  --read-only true|false      serve the database read-only: REST reads, no ingest (false)
  --max-db-mib N              cap the database file at N MiB: past it, ingest is refused with
                              storage_unavailable as on a full disk (default 0: no cap)
  --retention-days N          delete ended sessions older than N days (default 0: keep)
  --retention-raw-days N      delete raw samples of ended sessions older than N days (0: keep)
  --cors-origins LIST         comma-separated origins allowed by CORS, or * (default: none)
  --max-upload-bytes N        POST /v1/recordings body limit (default 268435456)
  --rest-threads N            threads for REST requests and session restores (default 2)
  --config FILE               key = value file (also PDR_CONFIG)
  -h, --help                  this text
)";
}

}  // namespace pdr::server
