#include <optional>
#include <string>

#include "pdr/cli/arguments.h"
#include "pdr/loadgen/loadgen.h"
#include "pdr/proto/stream_messages.h"

namespace pdr::loadgen {

namespace {

constexpr std::string_view kUsage =
    "Usage: pdr-loadgen [OPTIONS]\n"
    "Streams synthetic foot-mounted IMU samples from many devices to pdr-server, paced in real\n"
    "time, and prints throughput, acks, errors and sample-to-pose latency (key=value lines).\n"
    "\n"
    "Options:\n"
    "  --server ws://HOST:PORT  server (default ws://127.0.0.1:8080; path /v1/stream)\n"
    "  --token T                ingest token (default: $PDR_TOKEN)\n"
    "  --sessions N             simulated devices (default 100)\n"
    "  --rate-hz HZ             samples per second per device (default 100)\n"
    "  --batch N                samples per frame (default 10)\n"
    "  --duration-s S           streaming time per device (default 30)\n"
    "  --encoding json|binary   sample frames (default binary)\n"
    "  --compact                binary frames with float32 records (32 B per sample)\n"
    "  --idle                   open the sessions but send no frames (for memory figures)\n"
    "  --threads N              I/O threads (default 1)\n"
    "  --ramp-s S               open the sessions evenly over S seconds (default N/1000)\n"
    "  --drain-s S              wait up to S seconds for the last acks (default 15)\n"
    "  --output-rate-hz HZ      pose rate asked in the hello (default: the server's)\n"
    "  --ack-interval-ms MS     ask for cumulative acks at most every MS ms (0 .. 10000;\n"
    "                           default: not asked, the server acks every frame)\n"
    "  -h, --help               show this help\n"
    "\n"
    "Exit status: 0 all sessions clean, 1 errors or unacknowledged samples, 2 bad options.\n";

using cli::bad_value;
using cli::parse_number;

std::uint32_t parse_count(std::string_view name, std::string_view value) {
  const std::optional<std::uint32_t> count = cli::parse_uint32(value);
  if (!count || *count == 0) bad_value(name, "a positive integer", value);
  return *count;
}

std::int64_t parse_interval_ms(std::string_view name, std::string_view value) {
  const std::optional<std::uint32_t> ms = cli::parse_uint32(value);
  if (!ms || *ms > proto::kMaxAckIntervalMs) bad_value(name, "an integer in 0 .. 10000", value);
  return *ms;
}

// False when `name` is not an option that takes a value.
bool apply(LoadOptions& options, std::string_view name, std::string_view value) {
  if (name == "--server") options.server_url = std::string(value);
  else if (name == "--token") options.token = std::string(value);
  else if (name == "--sessions") options.sessions = parse_count(name, value);
  else if (name == "--rate-hz") options.rate_hz = parse_number(name, value, 1.0);
  else if (name == "--batch") options.batch = parse_count(name, value);
  else if (name == "--duration-s") options.duration_s = parse_number(name, value, 0.1);
  else if (name == "--threads") options.threads = parse_count(name, value);
  else if (name == "--ramp-s") options.ramp_s = parse_number(name, value, 0.0);
  else if (name == "--drain-s") options.drain_s = parse_number(name, value, 0.0);
  else if (name == "--output-rate-hz") options.output_rate_hz = parse_number(name, value, 0.0);
  else if (name == "--ack-interval-ms") options.ack_interval_ms = parse_interval_ms(name, value);
  else if (name == "--encoding") {
    if (value != "json" && value != "binary") bad_value(name, "json or binary", value);
    options.encoding = value == "json" ? Encoding::json : Encoding::binary;
  } else {
    return false;
  }
  return true;
}

}  // namespace

LoadOptions parse_load_options(const std::vector<std::string>& args, const char* env_token) {
  LoadOptions options;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    if (arg == "--help" || arg == "-h") {
      options.help = true;
      continue;
    }
    if (arg == "--compact") {
      options.compact = true;
      continue;
    }
    if (arg == "--idle") {
      options.idle = true;
      continue;
    }
    const std::size_t equals = arg.find('=');
    const std::string_view name = arg.substr(0, equals);
    std::string_view value;
    if (!arg.starts_with("--")) throw UsageError("unexpected argument '" + std::string(arg) + "'");
    if (equals != std::string_view::npos) {
      value = arg.substr(equals + 1);
    } else if (i + 1 < args.size()) {
      value = args[i + 1];
    } else {
      throw UsageError("'" + std::string(arg) + "': unknown option or missing value");
    }
    if (!apply(options, name, value)) {
      throw UsageError("unknown option '" + std::string(arg) + "'");
    }
    if (equals == std::string_view::npos) ++i;
  }
  if (options.token.empty() && env_token) options.token = env_token;
  if (!options.help && options.token.empty()) {
    throw UsageError("no token: pass --token T or set PDR_TOKEN");
  }
  if (options.ramp_s < 0.0) options.ramp_s = options.sessions / 1000.0;
  return options;
}

std::string_view usage() { return kUsage; }

}  // namespace pdr::loadgen
