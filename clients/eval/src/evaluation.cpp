#include "pdr/eval/evaluation.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <filesystem>
#include <thread>

#include "pdr/proto/recording_csv.h"
#include "truth.h"

namespace pdr::eval {
namespace {

std::string path_in(const std::string& dir, const std::string& file) {
  return (std::filesystem::path(dir) / file).string();
}

void run_all_configs(const std::vector<ImuSample>& samples, const Truth& truth, double rate_hz,
                     bool resampled, std::vector<RunResult>& runs) {
  for (const RunConfig& config : all_run_configs()) {
    const RunOutput output = run_estimator(samples, config);
    RunResult result;
    result.rate_hz = rate_hz;
    result.resampled = resampled;
    result.config = config;
    result.samples = samples.size();
    result.metric = evaluate(output, truth);
    result.diagnostics = output.diagnostics;
    result.calibration = output.calibration;
    runs.push_back(std::move(result));
  }
}

}  // namespace

Truth load_truth(const RecordingInfo& info, const proto::Recording& recording,
                 const std::string& datasets_dir) {
  Truth truth;
  truth.kind = info.truth;
  if (info.truth == TruthKind::trajectory) {
    if (recording.truth_p_m.size() != recording.samples.size())
      throw DatasetError(info.file + ": truth kind trajectory but no px,py,pz columns");
    // A motion-capture position equal to the previous one in all three coordinates is the
    // last value held while the marker was hidden (real positions differ in their last digits
    // even at rest: vicon-2017-11-22 holds one for 62 samples in mid-stride), so it is left out.
    const std::vector<Vec3>& p_m = recording.truth_p_m;
    for (std::size_t i = 0; i < p_m.size(); ++i) {
      const bool held = i > 0 && p_m[i].x == p_m[i - 1].x && p_m[i].y == p_m[i - 1].y &&
                        p_m[i].z == p_m[i - 1].z;
      if (held) {
        ++truth.held_samples;
        continue;
      }
      truth.trajectory.p_m.push_back(p_m[i]);
      truth.trajectory.t_s.push_back(seconds_from_us(recording.samples[i].t_us));
    }
  } else if (info.truth == TruthKind::checkpoints) {
    truth.checkpoints = read_checkpoints_csv_file(path_in(datasets_dir, info.checkpoints_file));
  }
  return truth;
}

const char* mode_name(Mode mode) {
  switch (mode) {
    case Mode::seed: return "seed";
    case Mode::ekf: return "ekf";
  }
  return "unknown";
}

std::vector<RunConfig> all_run_configs() {
  return {{Mode::seed, true}, {Mode::seed, false}, {Mode::ekf, true}, {Mode::ekf, false}};
}

EstimatorSettings settings_for(const RunConfig& config) {
  EstimatorSettings settings;
  settings.mode = config.mode;
  settings.calibration.enabled = config.calibration_enabled;
  return settings;
}

RunOutput run_estimator(const std::vector<ImuSample>& samples, const RunConfig& config) {
  Estimator estimator(settings_for(config));
  RunOutput output;
  output.trajectory.t_s.reserve(samples.size());
  output.trajectory.p_m.reserve(samples.size());
  output.trajectory.q_nav_from_body.reserve(samples.size());
  std::size_t calibrating_poses = 0;  // the calibration comes first: a prefix of the poses
  for (const ImuSample& sample : samples) {
    const EstimatorOutput out = estimator.update(sample);
    if (is_rejected(out.status)) continue;
    output.trajectory.t_s.push_back(seconds_from_us(out.pose.t_us));
    output.trajectory.p_m.push_back(out.pose.p_nav_m);
    output.trajectory.q_nav_from_body.push_back(out.pose.q_nav_from_body);
    calibrating_poses += out.status == SampleStatus::calibrating;
    if (out.step) output.steps.push_back(*out.step);
  }
  // While calibrating the estimator has no attitude yet (the pose holds the identity); the foot
  // is taken to be at rest then, so those samples get the first tracked attitude. Otherwise the
  // marker-offset fit would see a rotation that never happened when tracking starts.
  auto& q = output.trajectory.q_nav_from_body;
  if (calibrating_poses < q.size())
    std::fill(q.begin(), q.begin() + static_cast<std::ptrdiff_t>(calibrating_poses),
              q[calibrating_poses]);
  output.diagnostics = estimator.diagnostics();
  output.calibration = estimator.calibration();
  return output;
}

Metric evaluate(const RunOutput& run, const Truth& truth) {
  if (run.trajectory.p_m.empty()) return std::monostate{};
  switch (truth.kind) {
    case TruthKind::closed_loop: {
      std::vector<Vec3> step_p_m;
      step_p_m.reserve(run.steps.size());
      for (const Step& step : run.steps) step_p_m.push_back(step.p_nav_m);
      return closed_loop_error(run.trajectory.p_m, step_p_m);
    }
    case TruthKind::trajectory: {
      TrajectoryError error = trajectory_error(run.trajectory, truth.trajectory);
      error.lever_arm = fit_lever_arm(run.trajectory, truth.trajectory);
      return error;
    }
    case TruthKind::checkpoints: return checkpoint_error(run.trajectory, truth.checkpoints);
    case TruthKind::unsupported: break;
  }
  return std::monostate{};
}

RecordingResult evaluate_recording(const RecordingInfo& info, const EvaluationOptions& options) {
  const proto::Recording native =
      proto::read_recording_csv_file(path_in(options.datasets_dir, info.file));
  const Truth truth = load_truth(info, native, options.datasets_dir);
  RecordingResult result;
  result.info = info;
  result.truth_samples_held = truth.held_samples;
  run_all_configs(native.samples, truth, info.rate_hz, false, result.runs);
  if (info.rate_hz > options.resample_rate_hz) {
    const proto::Recording resampled =
        proto::resample_block_average(native, options.resample_rate_hz);
    run_all_configs(resampled.samples, truth, options.resample_rate_hz, true, result.runs);
  }
  return result;
}

std::vector<RecordingResult> evaluate_all(const std::vector<RecordingInfo>& recordings,
                                          const EvaluationOptions& options) {
  std::vector<RecordingResult> results(recordings.size());
  std::vector<std::exception_ptr> failures(recordings.size());
  std::atomic<std::size_t> next{0};
  // Each worker takes the next unclaimed recording and writes only its own slot.
  const auto work = [&] {
    for (std::size_t i = next++; i < recordings.size(); i = next++) {
      try {
        results[i] = evaluate_recording(recordings[i], options);
      } catch (...) {
        failures[i] = std::current_exception();
      }
    }
  };
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const unsigned wanted = options.jobs == 0 ? hardware : options.jobs;
  const auto workers = static_cast<unsigned>(std::min<std::size_t>(wanted, recordings.size()));
  {
    std::vector<std::jthread> threads;
    for (unsigned w = 1; w < workers; ++w) threads.emplace_back(work);
    work();
  }
  for (const std::exception_ptr& failure : failures)
    if (failure) std::rethrow_exception(failure);
  return results;
}

}  // namespace pdr::eval
