#include <cmath>
#include <exception>
#include <filesystem>
#include <iomanip>
#include <optional>
#include <sstream>
#include <string>

#include "pdr/core/estimator.h"
#include "pdr/proto/pedometer_log.h"
#include "pdr/proto/phyphox.h"
#include "pdr/proto/recording_csv.h"
#include "pdr/proto/sensor_logger.h"
#include "pdr/track/track.h"
#include "track_plot.h"

namespace pdr::track {

namespace {

// Rows are batched and handed to the stream in blocks this large: one write() per block.
constexpr std::size_t kOutputBlockBytes = std::size_t{1} << 20;

double mean_rate_hz(const std::vector<ImuSample>& samples) {
  if (samples.size() < 2) return 0.0;
  const double duration_s = seconds_from_us(samples.back().t_us - samples.front().t_us);
  return duration_s > 0.0 ? static_cast<double>(samples.size() - 1) / duration_s : 0.0;
}

// The samples to replay and, for a pedometer log, its truth (shown in the summary).
struct Input {
  proto::Recording recording;
  std::optional<std::uint32_t> true_steps;
  double true_distance_m = 0.0;
};

Input read_input(const TrackOptions& options) {
  Input input;
  if (options.format == InputFormat::pedometer_log) {
    proto::PedometerLog log = proto::read_pedometer_log_file(options.input_path);
    input.true_steps = log.true_steps;
    input.true_distance_m = log.true_steps * log.true_step_length_m;
    input.recording = std::move(log.recording);
  } else if (options.format == InputFormat::phyphox) {
    input.recording = proto::phyphox::read_export(options.input_path).recording;
  } else if (options.format == InputFormat::sensor_logger) {
    input.recording = proto::sensor_logger::read_export(options.input_path).recording;
  } else {
    input.recording = proto::read_recording_csv_file(options.input_path);
  }
  if (options.resample_hz) {
    input.recording = proto::resample_block_average(input.recording, *options.resample_hz);
  }
  if (!input.recording.has_gyro && options.placement == Placement::foot) {
    // Zero-velocity updates integrate the rates: a foot-mounted IMU without them cannot track.
    throw proto::RecordingError(options.input_path +
                                ": no gyroscope (columns gx,gy,gz): foot-mounted tracking needs "
                                "one; for a phone use --placement handheld (steps and distance)");
  }
  return input;
}

const char* estimator_name(const TrackOptions& options) {
  if (options.placement == Placement::handheld) return "handheld";
  return options.mode == Mode::ekf ? "ekf" : "seed";
}

// What --plot draws, gathered during the replay (only when asked: an hour is 360k poses).
void collect(PlotInput& plot, const EstimatorOutput& output, const Input& input, std::size_t i) {
  if (is_rejected(output.status)) return;
  plot.p_nav_m.push_back(output.pose.p_nav_m);
  if (output.step) plot.step_p_nav_m.push_back(output.step->p_nav_m);
  if (input.recording.truth_p_m.size() == input.recording.samples.size()) {
    plot.truth_p_m.push_back(input.recording.truth_p_m[i]);
  }
}

// Feeds every sample to the estimator and writes one trajectory row per output.
Pose replay(Estimator& estimator, const Input& input, std::ostream& out, PlotInput* plot) {
  const std::vector<ImuSample>& samples = input.recording.samples;
  proto::write_trajectory_header(out);
  std::string rows;
  rows.reserve(kOutputBlockBytes + 1024);
  Pose last_pose;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const EstimatorOutput output = estimator.update(samples[i]);
    last_pose = output.pose;
    if (plot != nullptr) collect(*plot, output, input, i);
    proto::append_trajectory_row(rows, last_pose);
    if (rows.size() >= kOutputBlockBytes) {
      out.write(rows.data(), static_cast<std::streamsize>(rows.size()));
      rows.clear();
    }
  }
  out.write(rows.data(), static_cast<std::streamsize>(rows.size()));
  out.flush();
  return last_pose;
}

// One line; downstream scripts parse its tail, so `steps=N distance_m=D` stays last.
void write_summary(std::ostream& err, const TrackOptions& options, const Input& input,
                   const Estimator& estimator, const Pose& last_pose) {
  const std::vector<ImuSample>& samples = input.recording.samples;
  const EstimatorDiagnostics diagnostics = estimator.diagnostics();
  std::ostringstream line;  // formatting flags stay local, not on the caller's stream
  line << std::fixed << "pdr-track: " << std::filesystem::path(options.input_path).filename().string()
       << " samples=" << samples.size() << std::setprecision(1)
       << " rate_hz=" << mean_rate_hz(samples)
       << " mode=" << estimator_name(options)
       << " calibration=" << to_string(estimator.calibration().status) << std::setprecision(2)
       << " end_xy_m=" << std::hypot(last_pose.p_nav_m.x, last_pose.p_nav_m.y);
  if (input.true_steps) {
    line << " truth_steps=" << *input.true_steps << " truth_distance_m=" << input.true_distance_m;
  }
  if (options.placement == Placement::handheld) {
    line << " carry=" << to_string(diagnostics.carry_mode)
         << " heading=" << (diagnostics.heading_degraded ? "degraded" : "ok");
  }
  line << " steps=" << diagnostics.steps << " distance_m=" << diagnostics.distance_m << '\n';
  err << line.str();
}

int track(const TrackOptions& options, std::ostream& out, std::ostream& err) {
  const Input input = read_input(options);
  EstimatorSettings settings = estimator_settings(options);
  settings.handheld.gyroscope = input.recording.has_gyro;
  Estimator estimator(settings);
  PlotInput plot;
  const Pose last_pose = replay(estimator, input, out, options.plot_svg_path ? &plot : nullptr);
  if (!out) {
    err << "pdr-track: error writing the trajectory to standard output\n";
    return kExitBadInput;
  }
  if (options.plot_svg_path) {
    plot.title = "pdr-track " + std::filesystem::path(options.input_path).filename().string() +
                 " (" + estimator_name(options) + ", calibration " +
                 (options.calibration ? "on" : "off") + ")";
    plot.distance_m = estimator.diagnostics().distance_m;
    write_track_plot(plot, *options.plot_svg_path);
  }
  write_summary(err, options, input, estimator, last_pose);
  return kExitOk;
}

}  // namespace

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  try {
    const TrackOptions options = parse_track_options(args);
    if (options.help) {
      out << usage();
      return kExitOk;
    }
    check_supported(options);
    return track(options, out, err);
  } catch (const UsageError& e) {
    err << "pdr-track: " << e.what() << "\nTry 'pdr-track --help'.\n";
    return kExitUsage;
  } catch (const proto::RecordingError& e) {
    err << "pdr-track: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::exception& e) {
    err << "pdr-track: error: " << e.what() << '\n';
    return kExitBadInput;
  }
}

}  // namespace pdr::track
