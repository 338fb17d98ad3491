#include <optional>
#include <string>

#include "pdr/cli/arguments.h"
#include "pdr/proto/stream_messages.h"
#include "pdr/replay/replay.h"

namespace pdr::replay {

namespace {

constexpr std::string_view kUsage =
    "Usage: pdr-replay [OPTIONS] FILE.csv\n"
    "Streams a recording (t,ax,ay,az,gx,gy,gz[,...]) to pdr-server and collects the estimates.\n"
    "Progress on stderr; the final position on stdout. A dropped connection is resumed.\n"
    "\n"
    "Options:\n"
    "  --server ws://HOST:PORT  server (default ws://127.0.0.1:8080; path /v1/stream)\n"
    "  --token T                ingest token (default: $PDR_TOKEN)\n"
    "  --encoding json|binary   sample frames (default binary, float64: exact)\n"
    "  --speed N|max            N x real time (default 1), or as fast as acks allow\n"
    "  --batch N                samples per frame (default 10)\n"
    "  --device ID              device id in the hello (default pdr-replay)\n"
    "  --output FILE            write the received trajectory as CSV (pdr-track's columns)\n"
    "  --output-rate-hz HZ      pose rate to ask for (0 = every sample; default 0 with\n"
    "                           --output, else the server's default)\n"
    "  --ack-interval-ms MS     ask for cumulative acks at most every MS ms (0 .. 10000;\n"
    "                           default: not asked, an ack per frame); keep --max-in-flight\n"
    "                           above the frames sent in MS\n"
    "  --mode ekf|seed          estimator mode (default ekf)\n"
    "  --calibration on|off     stationary calibration (default on)\n"
    "  --placement foot|handheld  foot-mounted IMU (default) or phone in the hand\n"
    "  --step-scale K           handheld: per-user factor on every step length (default 1)\n"
    "  --sample-rate-hz HZ      nominal rate in the hello (default: measured from the file)\n"
    "  --max-in-flight N        unacknowledged frames at most (default 64)\n"
    "  --reconnect-s S          keep trying to resume for S seconds (default 30)\n"
    "  --drop-after N           test aid: drop the connection once frame N is acknowledged\n"
    "  --quiet                  no progress on stderr\n"
    "  -h, --help               show this help\n"
    "\n"
    "Exit status: 0 ok, 1 bad recording / connection lost / server error, 2 bad options.\n";

bool takes_value(std::string_view name) {
  for (std::string_view known :
       {"--server", "--token", "--encoding", "--speed", "--batch", "--device", "--output",
        "--output-rate-hz", "--mode", "--calibration", "--sample-rate-hz", "--max-in-flight",
        "--reconnect-s", "--drop-after", "--placement", "--step-scale", "--ack-interval-ms"}) {
    if (name == known) return true;
  }
  return false;
}

using cli::bad_value;
using cli::parse_number;

std::uint32_t parse_count(std::string_view name, std::string_view value, std::uint32_t min_value) {
  const std::optional<std::uint32_t> count = cli::parse_uint32(value);
  if (!count || *count < min_value) {
    bad_value(name, "an integer >= " + std::to_string(min_value), value);
  }
  return *count;
}

void apply_stream_option(ReplayOptions& options, std::string_view name, std::string_view value) {
  if (name == "--server") {
    options.server_url = std::string(value);
  } else if (name == "--token") {
    options.token = std::string(value);
  } else if (name == "--encoding") {
    if (value != "json" && value != "binary") bad_value(name, "json or binary", value);
    options.encoding = value == "json" ? Encoding::json : Encoding::binary;
  } else if (name == "--speed") {
    options.speed = value == "max" ? 0.0 : parse_number(name, value, 1e-6);
  } else if (name == "--batch") {
    options.batch = parse_count(name, value, 1);
  } else if (name == "--device") {
    if (value.empty()) bad_value(name, "a device id", value);
    options.device_id = std::string(value);
  } else if (name == "--max-in-flight") {
    options.max_in_flight = parse_count(name, value, 1);
  } else if (name == "--reconnect-s") {
    options.reconnect_window_s = parse_number(name, value, 0.0);
  } else if (name == "--drop-after") {
    options.drop_after_frames = parse_count(name, value, 1);
  } else if (name == "--ack-interval-ms") {
    const std::uint32_t ms = parse_count(name, value, 0);
    if (ms > proto::kMaxAckIntervalMs) bad_value(name, "an integer in 0 .. 10000", value);
    options.ack_interval_ms = ms;
  }
}

void apply_estimate_option(ReplayOptions& options, std::string_view name, std::string_view value) {
  if (name == "--output") {
    if (value.empty()) bad_value(name, "a file name", value);
    options.output_path = std::string(value);
  } else if (name == "--output-rate-hz") {
    options.output_rate_hz = parse_number(name, value, 0.0);
  } else if (name == "--mode") {
    if (value != "ekf" && value != "seed") bad_value(name, "ekf or seed", value);
    options.mode = value == "ekf" ? Mode::ekf : Mode::seed;
  } else if (name == "--calibration") {
    if (value != "on" && value != "off") bad_value(name, "on or off", value);
    options.calibration = value == "on";
  } else if (name == "--sample-rate-hz") {
    options.sample_rate_hz = parse_number(name, value, 1.0);
  } else if (name == "--placement") {
    if (value != "foot" && value != "handheld") bad_value(name, "foot or handheld", value);
    options.placement = value == "foot" ? Placement::foot : Placement::handheld;
  } else if (name == "--step-scale") {
    const double scale = parse_number(name, value, proto::kMinStepScale);
    if (scale > proto::kMaxStepScale) bad_value(name, "a number in 0.3 .. 3", value);
    options.step_scale = scale;
  }
}

void check_complete(ReplayOptions& options, const char* env_token) {
  if (options.help) return;
  if (options.input_path.empty()) throw UsageError("missing FILE.csv");
  if (options.token.empty() && env_token) options.token = env_token;
  if (options.token.empty()) throw UsageError("no token: pass --token T or set PDR_TOKEN");
}

}  // namespace

ReplayOptions parse_replay_options(const std::vector<std::string>& args, const char* env_token) {
  ReplayOptions options;
  cli::ArgumentHandlers handlers;
  handlers.takes_value = takes_value;
  handlers.flag = [&options](std::string_view arg) {
    if (arg == "--help" || arg == "-h") options.help = true;
    else if (arg == "--quiet") options.quiet = true;
    else return false;
    return true;
  };
  handlers.option = [&options](std::string_view name, std::string_view value) {
    apply_stream_option(options, name, value);
    apply_estimate_option(options, name, value);
  };
  handlers.operand = [&options](const std::string& path) {
    cli::set_recording_path(options.input_path, path);
  };
  cli::scan_arguments(args, handlers);
  check_complete(options, env_token);
  return options;
}

std::string_view usage() { return kUsage; }

}  // namespace pdr::replay
