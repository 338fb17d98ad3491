#include <optional>
#include <string>

#include "pdr/cli/arguments.h"
#include "pdr/track/track.h"

namespace pdr::track {

namespace {

constexpr std::string_view kUsage =
    "Usage: pdr-track [OPTIONS] FILE.csv\n"
    "Replays a recording (t,ax,ay,az[,gx,gy,gz][,mx,my,mz][,px,py,pz]) through the estimator.\n"
    "Without gx,gy,gz (a phone with no gyroscope) only --placement handheld runs: steps and\n"
    "distance, heading reported degraded.\n"
    "Writes the trajectory CSV (t,x,y,z,vx,vy,vz,qw,qx,qy,qz,stance) on stdout and a\n"
    "one-line summary on stderr.\n"
    "\n"
    "Options:\n"
    "  --mode ekf|seed          estimator: error-state EKF (default) or the seed pipeline\n"
    "  --calibration on|off     stationary gyro-bias calibration at the start (default on)\n"
    "  --resample HZ            block-average to HZ samples per second first\n"
    "  --placement foot|handheld  foot-mounted IMU (default) or phone in the hand (steps and\n"
    "                           heading, no zero-velocity updates; the summary adds the carry\n"
    "                           mode found, hand|pocket|bag|swinging, and heading=ok|degraded)\n"
    "  --format csv|pedometer-log input format (default csv); pedometer-log is `STEPS LENGTH_M`\n"
    "                           then `EPOCH_MS AX AY AZ` lines (accelerometer only)\n"
    "  --step-scale K           handheld: per-user factor on every step length (default 1;\n"
    "                           e.g. a walked 100 m divided by the distance shown)\n"
    "  --format sensor-logger   FILE is a Sensor Logger export, its folder or .zip\n"
    "                           (Accelerometer.csv + Gravity.csv or TotalAcceleration.csv,\n"
    "                           Gyroscope.csv, Metadata.csv, ...)\n"
    "  --format phyphox         FILE is a phyphox export: its .zip, folder or one CSV table\n"
    "                           (accelerometer with g; gyroscope, magnetometer optional)\n"
    "  --plot FILE.svg          also draw the track seen from above (to scale, steps, start/end,\n"
    "                           the truth beside it when the file has px,py,pz)\n"
    "  -h, --help               show this help\n"
    "\n"
    "Exit status: 0 ok, 1 unreadable or malformed recording, 2 bad options.\n";

// Every option but --help takes a value.
bool takes_value(std::string_view name) {
  return name == "--mode" || name == "--calibration" || name == "--resample" ||
         name == "--placement" || name == "--format" || name == "--step-scale" ||
         name == "--plot";
}

using cli::bad_value;

double parse_positive(std::string_view name, std::string_view expected, std::string_view value) {
  const std::optional<double> number = cli::parse_finite(value);
  if (!number || *number <= 0.0) bad_value(name, expected, value);
  return *number;
}

void apply(TrackOptions& options, std::string_view name, std::string_view value) {
  if (name == "--mode") {
    if (value != "ekf" && value != "seed") bad_value(name, "ekf or seed", value);
    options.mode = value == "ekf" ? Mode::ekf : Mode::seed;
  } else if (name == "--calibration") {
    if (value != "on" && value != "off") bad_value(name, "on or off", value);
    options.calibration = value == "on";
  } else if (name == "--resample") {
    options.resample_hz = parse_positive(name, "a positive rate in Hz", value);
  } else if (name == "--placement") {
    if (value != "foot" && value != "handheld") bad_value(name, "foot or handheld", value);
    options.placement = value == "foot" ? Placement::foot : Placement::handheld;
  } else if (name == "--format") {
    if (value == "csv") options.format = InputFormat::csv;
    else if (value == "pedometer-log") options.format = InputFormat::pedometer_log;
    else if (value == "sensor-logger") options.format = InputFormat::sensor_logger;
    else if (value == "phyphox") options.format = InputFormat::phyphox;
    else bad_value(name, "csv, pedometer-log, sensor-logger or phyphox", value);
  } else if (name == "--step-scale") {
    options.step_scale = parse_positive(name, "a positive factor", value);
  } else if (name == "--plot") {
    if (value.empty()) bad_value(name, "a file name", value);
    options.plot_svg_path = std::string(value);
  }
}

}  // namespace

TrackOptions parse_track_options(const std::vector<std::string>& args) {
  TrackOptions options;
  cli::ArgumentHandlers handlers;
  handlers.takes_value = takes_value;
  handlers.flag = [&options](std::string_view arg) {
    if (arg != "--help" && arg != "-h") return false;
    options.help = true;
    return true;
  };
  handlers.option = [&options](std::string_view name, std::string_view value) {
    apply(options, name, value);
  };
  handlers.operand = [&options](const std::string& path) {
    cli::set_recording_path(options.input_path, path);
  };
  cli::scan_arguments(args, handlers);
  if (!options.help && options.input_path.empty()) throw UsageError("missing FILE.csv");
  return options;
}

void check_supported(const TrackOptions&) {}

EstimatorSettings estimator_settings(const TrackOptions& options) {
  EstimatorSettings settings;
  settings.mode = options.mode;
  settings.calibration.enabled = options.calibration;
  settings.placement = options.placement;
  settings.handheld.length.device_scale = options.step_scale;
  return settings;
}

std::string_view usage() { return kUsage; }

}  // namespace pdr::track
