// pdr-replay: streams a recording CSV to pdr-server (protocol v1, docs/protocol.md) and
// collects the estimates it sends back.
//   pdr-replay [OPTIONS] FILE.csv
// Progress on `err`; one line with the final position on `out`; with --output, the received
// trajectory as CSV (pdr-track's header, one row per pose). A dropped connection is resumed
// with the session id and every unacknowledged frame is sent again.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/cli/arguments.h"
#include "pdr/core/settings.h"

namespace pdr::replay {

/// Exit codes of run() and of the pdr-replay executable.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;  ///< bad recording, connection lost for good, server error
inline constexpr int kExitUsage = 2;   ///< bad options

enum class Encoding { json, binary };

struct ReplayOptions {
  std::string server_url = "ws://127.0.0.1:8080";  ///< --server; path defaults to /v1/stream
  std::string token;                     ///< --token, else $PDR_TOKEN; required
  Encoding encoding = Encoding::binary;  ///< --encoding json|binary
  double speed = 1.0;                    ///< --speed N|max: N x real time; 0 = max
  std::uint32_t batch = 10;              ///< --batch N samples per frame
  std::string device_id = "pdr-replay";  ///< --device ID
  std::optional<std::string> output_path;   ///< --output FILE
  /// --output-rate-hz HZ; absent: 0 (every pose) with --output, else the server's default.
  std::optional<double> output_rate_hz;
  /// --ack-interval-ms MS: cumulative acks at most this often; absent: an ack per frame.
  std::optional<std::uint32_t> ack_interval_ms;
  Mode mode = Mode::ekf;                 ///< --mode ekf|seed (as pdr-track)
  bool calibration = true;               ///< --calibration on|off (as pdr-track)
  Placement placement = Placement::foot;  ///< --placement foot|handheld (as pdr-track)
  std::optional<double> step_scale;      ///< --step-scale K: handheld step-length factor
  std::optional<double> sample_rate_hz;  ///< --sample-rate-hz; absent: measured from the file
  std::uint32_t max_in_flight = 64;      ///< --max-in-flight N unacknowledged frames
  double reconnect_window_s = 30.0;      ///< --reconnect-s: keep resuming this long, s
  std::uint32_t drop_after_frames = 0;   ///< --drop-after N: test aid, drop the link once N is acked
  bool quiet = false;                    ///< --quiet: no progress lines
  bool help = false;                     ///< --help / -h
  std::string input_path;                ///< the recording, required unless help
};

/// Bad command line: the message says which option and what was expected.
using UsageError = cli::UsageError;

/// Parses the arguments after the program name (`--opt VALUE` or `--opt=VALUE`).
/// `env_token` is $PDR_TOKEN (or null), used when --token is absent.
/// Throws UsageError on an unknown option, a bad value, a missing token or file.
ReplayOptions parse_replay_options(const std::vector<std::string>& args,
                                   const char* env_token = nullptr);

std::string_view usage();

/// Runs pdr-replay on `args` (without the program name). Returns kExitOk, kExitFailed or
/// kExitUsage; never throws and never calls exit().
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
        const char* env_token = nullptr);

}  // namespace pdr::replay
