#include "pdr/sim/cli.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <numbers>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "pdr/cli/arguments.h"
#include "pdr/proto/recording_csv.h"
#include "walk_output.h"

namespace pdr::sim {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

using Apply = std::function<void(SimCliOptions&, const std::string&)>;

struct OptionSpec {
  std::string_view name;        ///< with the leading dashes
  std::string_view value_name;  ///< empty for a flag
  std::string_view help;
  Apply apply;
};

double parse_number(const std::string& text) {
  const std::optional<double> value = cli::parse_finite(text);
  if (!value) throw std::invalid_argument("not a number: '" + text + "'");
  return *value;
}

std::vector<double> parse_list(const std::string& text) {
  std::vector<double> values;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = text.find(',', begin);
    values.push_back(parse_number(text.substr(begin, comma - begin)));
    if (comma == std::string::npos) return values;
    begin = comma + 1;
  }
}

int checked_count(double value) {
  if (value < 0.0 || value != std::floor(value) || value > 1e9) {
    throw std::invalid_argument("not a count: " + std::to_string(value));
  }
  return static_cast<int>(value);
}

int parse_count(const std::string& text) { return checked_count(parse_number(text)); }

Vec3 parse_vec3(const std::string& text, double scale) {
  const std::vector<double> v = parse_list(text);
  if (v.size() != 3) throw std::invalid_argument("expected X,Y,Z: '" + text + "'");
  return {scale * v[0], scale * v[1], scale * v[2]};
}

// One angle (the usual pattern) or all six XY,XZ,YX,YZ,ZX,ZY.
AxisMisalignment parse_misalignment(const std::string& text) {
  const std::vector<double> v = parse_list(text);
  if (v.size() == 1) return non_orthogonal_axes(v[0]);
  if (v.size() != 6) throw std::invalid_argument("expected 1 or 6 angles: '" + text + "'");
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

std::vector<int> parse_strides(const std::string& text) {
  std::vector<int> strides;
  for (const double v : parse_list(text)) strides.push_back(checked_count(v));
  return strides;
}

std::uint64_t parse_seed(const std::string& text) {
  std::uint64_t seed = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, seed);
  if (ec != std::errc() || ptr != end) throw std::invalid_argument("not a seed: '" + text + "'");
  return seed;
}

// Option handlers that set one number of the settings.
Apply set_number(double FootWalkSettings::*field, double scale = 1.0) {
  return [field, scale](SimCliOptions& o, const std::string& v) {
    o.settings.*field = scale * parse_number(v);
  };
}

Apply set_imu_number(double ImuErrorModel::*field) {
  return
      [field](SimCliOptions& o, const std::string& v) { o.settings.imu.*field = parse_number(v); };
}

std::vector<OptionSpec> walk_options() {
  return {
      {"--rate", "HZ", "sample rate (100)", set_number(&FootWalkSettings::rate_hz)},
      {"--gravity", "MPS2", "gravity of the simulated world (9.81)",
       set_number(&FootWalkSettings::gravity_mps2)},
      {"--leg-m", "M", "length of each straight leg (50)", set_number(&FootWalkSettings::leg_m)},
      {"--stride-m", "M", "nominal stride of the instrumented foot (1.4)",
       set_number(&FootWalkSettings::stride_m)},
      {"--still-start-s", "S", "still time before walking (3)",
       set_number(&FootWalkSettings::still_start_s)},
      {"--still-end-s", "S", "still time after walking (2)",
       set_number(&FootWalkSettings::still_end_s)},
      {"--turn-strides", "N", "swings sharing the 180-degree turn (3)",
       [](SimCliOptions& o, const std::string& v) { o.settings.turn_strides = parse_count(v); }},
      {"--stops", "N", "still periods spread evenly along the walk (0)",
       [](SimCliOptions& o, const std::string& v) { o.settings.stop_count = parse_count(v); }},
      {"--stop-after", "K,L,..", "stops after these strides instead (numbered from 1)",
       [](SimCliOptions& o, const std::string& v) {
         o.settings.stop_after_strides = parse_strides(v);
       }},
      {"--stop-s", "S", "duration of each stop (2)", set_number(&FootWalkSettings::stop_s)},
      {"--fidget-s", "S", "foot wobbles during the first S of the still start (0)",
       set_number(&FootWalkSettings::start_fidget_s)},
      {"--mount-roll-deg", "DEG", "sensor roll on the foot (2.86)",
       set_number(&FootWalkSettings::mount_roll_rad, kRadPerDeg)},
      {"--mount-pitch-deg", "DEG", "sensor pitch on the foot (-4.01)",
       set_number(&FootWalkSettings::mount_pitch_rad, kRadPerDeg)},
  };
}

std::vector<OptionSpec> sensor_options() {
  return {
      {"--ideal", "", "perfect sensor; error options given as well still apply", nullptr},
      {"--gyro-bias", "X,Y,Z", "gyro bias, rad/s (0.0005,-0.0005,0.004)",
       [](SimCliOptions& o, const std::string& v) {
         o.settings.imu.gyro_bias_radps = parse_vec3(v, 1.0);
       }},
      {"--gyro-bias-deg-s", "X,Y,Z", "gyro bias, deg/s",
       [](SimCliOptions& o, const std::string& v) {
         o.settings.imu.gyro_bias_radps = parse_vec3(v, kRadPerDeg);
       }},
      {"--gyro-bias-walk", "RADPS_SQRT_S", "gyro bias random walk (0)",
       set_imu_number(&ImuErrorModel::gyro_bias_walk_radps_sqrt_s)},
      {"--gyro-noise", "RADPS", "gyro white noise std per sample (0.002)",
       set_imu_number(&ImuErrorModel::gyro_noise_radps)},
      {"--accel-noise", "MPS2", "accelerometer white noise std per sample (0.03)",
       set_imu_number(&ImuErrorModel::accel_noise_mps2)},
      {"--accel-bias", "X,Y,Z", "accelerometer bias, m/s^2 (0,0,0)",
       [](SimCliOptions& o, const std::string& v) {
         o.settings.imu.accel_bias_mps2 = parse_vec3(v, 1.0);
       }},
      {"--misalignment-mrad", "A|XY,XZ,YX,YZ,ZX,ZY", "axis misalignment of both sensors (3)",
       [](SimCliOptions& o, const std::string& v) {
         o.settings.imu.gyro_misalignment = parse_misalignment(v);
         o.settings.imu.accel_misalignment = o.settings.imu.gyro_misalignment;
       }},
      {"--seed", "N", "noise generator seed (1)",
       [](SimCliOptions& o, const std::string& v) { o.settings.seed = parse_seed(v); }},
      {"--output", "FILE", "write the CSV here instead of stdout",
       [](SimCliOptions& o, const std::string& v) { o.output_path = v; }},
      {"--help", "", "this text", [](SimCliOptions& o, const std::string&) { o.help = true; }},
  };
}

Apply set_handheld_number(double HandheldWalkSettings::*field, double scale = 1.0) {
  return [field, scale](SimCliOptions& o, const std::string& v) {
    o.handheld.*field = scale * parse_number(v);
  };
}

std::vector<OptionSpec> handheld_options() {
  return {
      {"--placement", "foot|handheld", "foot-mounted walk (default) or a phone in the hand",
       [](SimCliOptions& o, const std::string& v) {
         if (v != "foot" && v != "handheld") throw std::invalid_argument("expected foot|handheld");
         o.placement = v == "foot" ? Placement::foot : Placement::handheld;
       }},
      {"--legs-m", "A,B,..", "handheld: straight legs of the path (25,25,25,25)",
       [](SimCliOptions& o, const std::string& v) { o.handheld.legs_m = parse_list(v); }},
      {"--turns-deg", "T,..", "handheld: turns between the legs, + = left (90,90,90)",
       [](SimCliOptions& o, const std::string& v) {
         o.handheld.turns_rad.clear();
         for (const double deg : parse_list(v)) o.handheld.turns_rad.push_back(deg * kRadPerDeg);
       }},
      {"--step-m", "M", "handheld: nominal step length (0.7)",
       set_handheld_number(&HandheldWalkSettings::step_length_m)},
      {"--cadence-hz", "HZ", "handheld: steps per second (1.9)",
       set_handheld_number(&HandheldWalkSettings::cadence_hz)},
      {"--mag", "", "handheld: also write a magnetometer (mx,my,mz in uT)",
       [](SimCliOptions& o, const std::string&) { o.handheld.magnetometer = true; }},
      {"--mag-disturbance-ut", "UT", "handheld: field disturbance along 30-45 m of path (0)",
       set_handheld_number(&HandheldWalkSettings::mag_disturbance_uT)},
  };
}

bool wants_handheld(const std::vector<std::string>& args) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--placement=handheld") return true;
    if (args[i] == "--placement" && i + 1 < args.size() && args[i + 1] == "handheld") return true;
  }
  return false;
}

// Options shared by both walks are parsed into the foot settings; the hand-held walk takes them.
void copy_shared(SimCliOptions& o) {
  o.handheld.rate_hz = o.settings.rate_hz;
  o.handheld.gravity_mps2 = o.settings.gravity_mps2;
  o.handheld.still_start_s = o.settings.still_start_s;
  o.handheld.still_end_s = o.settings.still_end_s;
  o.handheld.imu = o.settings.imu;
  o.handheld.seed = o.settings.seed;
}

const std::vector<OptionSpec>& option_table() {
  static const std::vector<OptionSpec> table = [] {
    std::vector<OptionSpec> all = walk_options();
    for (OptionSpec& spec : sensor_options()) all.push_back(std::move(spec));
    for (OptionSpec& spec : handheld_options()) all.push_back(std::move(spec));
    return all;
  }();
  return table;
}

const OptionSpec& find_option(std::string_view name) {
  const auto& table = option_table();
  const auto it = std::find_if(table.begin(), table.end(),
                               [name](const OptionSpec& spec) { return spec.name == name; });
  if (it == table.end()) throw std::invalid_argument("unknown option " + std::string(name));
  return *it;
}

}  // namespace

SimCliOptions parse_sim_arguments(const std::vector<std::string>& args) {
  SimCliOptions options;
  // A phone's error model replaces the foot sensor's before --ideal and the error options apply.
  if (wants_handheld(args)) options.settings.imu = phone_imu_errors();
  // --ideal clears the error model before anything else, wherever it appears.
  if (std::find(args.begin(), args.end(), "--ideal") != args.end()) options.settings.imu = {};
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::size_t equals = args[i].find('=');
    const OptionSpec& spec = find_option(std::string_view(args[i]).substr(0, equals));
    if (!spec.apply) continue;
    std::string value;
    if (equals != std::string::npos) {
      value = args[i].substr(equals + 1);
    } else if (!spec.value_name.empty()) {
      if (i + 1 == args.size())
        throw std::invalid_argument(std::string(spec.name) + " needs a value");
      value = args[++i];
    }
    try {
      spec.apply(options, value);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(spec.name) + ": " + e.what());
    }
  }
  copy_shared(options);
  return options;
}

std::string sim_usage() {
  std::ostringstream text;
  text << "usage: pdr-sim [OPTIONS] > walk.csv\n"
          "Synthetic foot-mounted IMU walk with exact truth (default: the paper's experiment,\n"
          "50 m out, turn, 50 m back, 100 Hz). Columns t,ax,ay,az,gx,gy,gz,px,py,pz.\n"
          "--placement handheld: a phone held in the hand on a 100-m square loop with walked\n"
          "turns; the rate, gravity, still and sensor options apply, the foot's walk options\n"
          "do not (phone sensor errors by default; --mag adds mx,my,mz).\n\n";
  for (const OptionSpec& spec : option_table()) {
    std::string left = "  " + std::string(spec.name);
    if (!spec.value_name.empty()) left += " " + std::string(spec.value_name);
    left.resize(std::max<std::size_t>(left.size() + 1, 34), ' ');
    text << left << spec.help << '\n';
  }
  return text.str();
}

void write_foot_walk_csv(std::ostream& out, const FootWalk& walk) {
  proto::Recording recording;
  recording.samples = walk.samples;
  recording.truth_p_m = walk.p_nav_m;
  proto::write_recording_csv(out, recording);
}

std::string summary_line(const FootWalk& walk, double rate_hz) {
  return walk_summary_line("", walk, rate_hz);
}

int write_walk_output(const std::string& output_path, std::ostream& out, std::ostream& err,
                      const std::function<void(std::ostream&)>& write_csv,
                      const std::string& summary) {
  std::ofstream file;
  if (!output_path.empty()) file.open(output_path);
  std::ostream& sink = output_path.empty() ? out : file;
  write_csv(sink);
  sink.flush();
  if (!sink) {
    err << "pdr-sim: could not write " << (output_path.empty() ? "stdout" : output_path) << '\n';
    return 1;
  }
  err << summary << '\n';
  return 0;
}

int run_sim_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  SimCliOptions options;
  FootWalk walk;
  try {
    options = parse_sim_arguments(args);
    if (options.help) {
      out << sim_usage();
      return 0;
    }
    if (options.placement == Placement::handheld) return run_handheld_sim(options, out, err);
    walk = simulate_foot_walk(options.settings);
  } catch (const std::invalid_argument& e) {
    err << "pdr-sim: " << e.what() << " (see --help)\n";
    return 2;
  }
  const auto write_csv = [&walk](std::ostream& sink) { write_foot_walk_csv(sink, walk); };
  return write_walk_output(options.output_path, out, err, write_csv,
                           summary_line(walk, options.settings.rate_hz));
}

}  // namespace pdr::sim
