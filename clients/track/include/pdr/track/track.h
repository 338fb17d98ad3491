// pdr-track: replays a recording CSV (or a phone pedometer log) through the estimator and writes
// the trajectory CSV.
//   pdr-track [OPTIONS] FILE
// Trajectory on `out` (one row per estimator output), one summary line on `err` ending with
// `steps=N distance_m=D`. Not thread-safe to share streams; otherwise stateless.
#pragma once

#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/cli/arguments.h"
#include "pdr/core/settings.h"

namespace pdr::track {

/// Exit codes of run() and of the pdr-track executable.
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 1;  ///< unreadable or malformed recording, write failure
inline constexpr int kExitUsage = 2;     ///< bad or unsupported options

using Placement = pdr::Placement;  // foot | handheld, the estimator's own choice
enum class InputFormat { csv, pedometer_log, sensor_logger, phyphox };

struct TrackOptions {
  Mode mode = Mode::ekf;                    ///< --mode ekf|seed
  bool calibration = true;                  ///< --calibration on|off
  std::optional<double> resample_hz;        ///< --resample HZ: block average first, Hz (> 0)
  Placement placement = Placement::foot;    ///< --placement foot|handheld
  InputFormat format = InputFormat::csv;    ///< --format csv|pedometer-log|sensor-logger|phyphox
  double step_scale = 1.0;                  ///< --step-scale K: handheld step lengths x K (> 0)
  std::optional<std::string> plot_svg_path; ///< --plot FILE.svg: also write the plot
  bool help = false;                        ///< --help / -h
  std::string input_path;                   ///< the recording, required unless help
};

/// Bad command line: the message says which option and what was expected.
using UsageError = cli::UsageError;

/// Parses the arguments after the program name; `--opt VALUE` and `--opt=VALUE` both work.
/// Throws UsageError on an unknown option, a bad value, or a missing/extra file argument.
TrackOptions parse_track_options(const std::vector<std::string>& args);

/// Throws UsageError for options that parse but are not implemented yet.
void check_supported(const TrackOptions& options);

/// The estimator settings the options select (defaults for everything else).
EstimatorSettings estimator_settings(const TrackOptions& options);

/// The --help text.
std::string_view usage();

/// Runs pdr-track on `args` (without the program name). Returns kExitOk, kExitBadInput or
/// kExitUsage; never throws and never calls exit().
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace pdr::track
