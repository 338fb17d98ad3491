#include "options.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <type_traits>

namespace pdr::server {

namespace {

using Setter = void (*)(ServerConfig&, const std::string&);
using Shower = std::string (*)(const ServerConfig&);

struct Codec {
  Setter set;
  Shower show;
};

long long parse_integer(const std::string& value, long long min, long long max) {
  long long number = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc() || end != value.data() + value.size() || number < min || number > max) {
    throw ConfigError("expected an integer in " + std::to_string(min) + " .. " +
                      std::to_string(max) + ", got \"" + value + "\"");
  }
  return number;
}

double parse_number(const std::string& value, double min, double max) {
  double number = 0.0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc() || end != value.data() + value.size() || !std::isfinite(number) ||
      number < min || number > max) {
    throw ConfigError("expected a number in " + std::to_string(min) + " .. " +
                      std::to_string(max) + ", got \"" + value + "\"");
  }
  return number;
}

std::string shortest(double value) {
  std::array<char, 32> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), value);
  return std::string(text.data(), result.ptr);
}

// An integer field in [Min, Max].
template <auto Field, long long Min, long long Max>
constexpr Codec integer() {
  return {[](ServerConfig& c, const std::string& v) {
            using T = std::remove_reference_t<decltype(c.*Field)>;
            c.*Field = static_cast<T>(parse_integer(v, Min, Max));
          },
          [](const ServerConfig& c) { return std::to_string(c.*Field); }};
}

// A real-valued field (seconds, hertz) in [Min, Max].
template <auto Field, double Min, double Max>
constexpr Codec number() {
  return {[](ServerConfig& c, const std::string& v) { c.*Field = parse_number(v, Min, Max); },
          [](const ServerConfig& c) { return shortest(c.*Field); }};
}

template <auto Field>
constexpr Codec text() {
  return {[](ServerConfig& c, const std::string& v) { c.*Field = v; },
          [](const ServerConfig& c) { return c.*Field; }};
}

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

std::string show_listen(const ServerConfig& c) {
  const bool v6 = c.listen_address.find(':') != std::string::npos;
  return (v6 ? "[" + c.listen_address + "]" : c.listen_address) + ":" + std::to_string(c.listen_port);
}

constexpr long long kMaxCount = 100'000'000;
using C = ServerConfig;

constexpr Codec kStorage{[](C& c, const std::string& v) { set_choice(c.storage, v, {"sqlite", "memory"}); },
                         [](const C& c) { return c.storage; }};
constexpr Codec kDurability{
    [](C& c, const std::string& v) { set_choice(c.durability, v, {"process-crash", "power-loss"}); },
    [](const C& c) { return c.durability; }};
constexpr Codec kLogLevel{
    [](C& c, const std::string& v) { set_choice(c.log_level, v, {"debug", "info", "warn", "error", "off"}); },
    [](const C& c) { return c.log_level; }};
bool parse_bool(const std::string& v) {
  if (v != "true" && v != "false") throw ConfigError("expected true or false, got \"" + v + "\"");
  return v == "true";
}
constexpr Codec kReadOnly{[](C& c, const std::string& v) { c.read_only = parse_bool(v); },
                          [](const C& c) { return std::string(c.read_only ? "true" : "false"); }};
constexpr Codec kNoAuth{[](C& c, const std::string& v) { c.no_auth = parse_bool(v); },
                        [](const C& c) { return std::string(c.no_auth ? "true" : "false"); }};

constexpr OptionSpec row(std::string_view name, std::string_view metavar, std::string_view help, Codec codec) {
  return {name, metavar, help, codec.set, codec.show};
}

// --help order. Help texts say what the option does and what 0 or "none" means; the default
// is appended from ServerConfig{}.
constexpr std::array kOptions{
    row("listen", "ADDR:PORT", "listen address; port 0: a free port, printed as \"listening on ADDR:PORT\"",
        {set_listen, show_listen}),
    row("data-dir", "DIR", "data directory, created if missing; none: nothing on disk (in memory)",
        text<&C::data_dir>()),
    row("threads", "N", "threads running connections and estimators", integer<&C::threads, 1, 256>()),
    row("token", "T",
        "a token with scopes ingest and read (stream, live, REST reads); tokens with scopes: "
        "`pdr-server token create`. Neither: the first start creates an admin token and prints it once",
        text<&C::token>()),
    row("no-auth", "",
        "a switch: admit every request without a token, for local development; refused with a "
        "--listen address that is not loopback",
        kNoAuth),
    row("max-sessions", "N", "active + lingering sessions", integer<&C::max_sessions, 1, kMaxCount>()),
    row("max-frame-bytes", "N", "largest WebSocket message, bytes", integer<&C::max_frame_bytes, 1, (64LL << 20)>()),
    row("max-samples-per-frame", "N", "samples in one frame",
        integer<&C::max_samples_per_frame, 1, 1'000'000>()),
    row("idle-timeout-s", "S", "drop a silent connection after S s, pinging at S/2",
        number<&C::idle_timeout_s, 0.1, 86400.0>()),
    row("handshake-timeout-s", "S", "TCP accept to hello, s", number<&C::handshake_timeout_s, 0.1, 3600.0>()),
    row("linger-s", "S", "keep a detached session this long for a resume, s", number<&C::linger_s, 0.0, 86400.0>()),
    row("output-rate-hz", "R", "default pose rate, Hz; 0: every sample", number<&C::output_rate_hz, 0.0, 1000.0>()),
    row("max-queued-frames", "N", "frames per session before its socket stops being read",
        integer<&C::max_queued_frames, 1, 1'000'000>()),
    row("max-write-queue", "N", "queued messages per connection", integer<&C::max_write_queue, 1, 1'000'000>()),
    row("max-subscribers", "N", "live subscribers per session", integer<&C::max_subscribers, 1, 1'000'000>()),
    row("shutdown-grace-s", "S", "longest wait for sessions to close on SIGTERM, s",
        number<&C::shutdown_grace_s, 0.0, 3600.0>()),
    row("max-unacked-frames", "N",
        "frames per session applied but not yet committed, before its socket stops being read",
        integer<&C::max_unacked_frames, 1, 1'000'000>()),
    row("storage", "sqlite|memory",
        "with --data-dir: SQLite file DIR/pdr.sqlite3, or nothing on disk (no REST data, no resume "
        "after a restart)",
        kStorage),
    row("durability", "MODE",
        "process-crash (acked data survives kill -9) or power-loss (an fsync per batched transaction)",
        kDurability),
    row("storage-queue-records", "N", "storage writer queue bound; full: ingest waits, no ack",
        integer<&C::storage_queue_records, 1, kMaxCount>()),
    row("chunk-linger-ms", "MS",
        "a session's samples gather this long into one stored chunk (one row) before commit; acks wait for it",
        integer<&C::chunk_linger_ms, 0, 60'000>()),
    row("read-only", "true|false", "serve the database read-only: REST reads, no ingest", kReadOnly),
    row("max-db-mib", "N",
        "cap the database file at N MiB: past it, ingest is refused with storage_unavailable as on a "
        "full disk; 0: no cap",
        integer<&C::max_db_mib, 0, (1LL << 30)>()),
    row("retention-days", "N", "delete ended sessions older than N days; 0: keep",
        integer<&C::retention_days, 0, 36500>()),
    row("retention-raw-days", "N", "delete raw samples of ended sessions older than N days; 0: keep",
        integer<&C::retention_raw_days, 0, 36500>()),
    row("cors-origins", "LIST", "comma-separated origins allowed by CORS, or *; none: no CORS",
        text<&C::cors_origins>()),
    row("max-upload-bytes", "N", "POST /v1/recordings body limit, bytes",
        integer<&C::max_upload_bytes, 1, (1LL << 32)>()),
    row("rest-threads", "N", "threads for REST requests and session restores", integer<&C::rest_threads, 1, 64>()),
    row("log-level", "LEVEL",
        "debug|info|warn|error|off: events at this level and above go to stderr, one logfmt line "
        "each (docs/deployment.md, Logs)",
        kLogLevel),
    row("slow-commit-ms", "MS", "log a storage transaction that takes longer (event slow_commit); 0: every one",
        integer<&C::slow_commit_ms, 0, 3'600'000>()),
    row("config", "FILE", "key = value file (also PDR_CONFIG; read before the environment and the flags)",
        text<&C::config_file>()),
};

}  // namespace

std::span<const OptionSpec> server_options() { return kOptions; }

const OptionSpec* find_option(std::string_view name) {
  std::string normalised(name);
  std::replace(normalised.begin(), normalised.end(), '_', '-');
  for (const OptionSpec& option : kOptions) {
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

}  // namespace pdr::server
