// Runs the estimator over the shared recordings in every configuration pdr-eval compares and
// scores each run against the recording's ground truth. Reads files (throws DatasetError or
// proto::RecordingError); the estimator itself stays pure. Results do not depend on `jobs`.
#pragma once

#include <cstddef>
#include <string>
#include <variant>
#include <vector>

#include "pdr/core/estimator.h"
#include "pdr/eval/dataset.h"
#include "pdr/eval/metrics.h"

namespace pdr::eval {

/// The two knobs pdr-eval varies; everything else is EstimatorSettings{} defaults.
struct RunConfig {
  Mode mode = Mode::ekf;
  bool calibration_enabled = true;
};

/// "seed" or "ekf" (named apart from to_string so a core overload cannot make calls ambiguous).
const char* mode_name(Mode mode);

/// The four configurations in report order: seed/cal, seed/no cal, ekf/cal, ekf/no cal.
std::vector<RunConfig> all_run_configs();

EstimatorSettings settings_for(const RunConfig& config);

struct RunOutput {
  Trajectory trajectory;           ///< pose of every sample the estimator accepted
  std::vector<Step> steps;         ///< in the order detected
  EstimatorDiagnostics diagnostics;///< after the last sample
  CalibrationResult calibration;
};

/// Feeds every sample through a fresh Estimator.
RunOutput run_estimator(const std::vector<ImuSample>& samples, const RunConfig& config);

struct Truth {
  TruthKind kind = TruthKind::unsupported;
  Trajectory trajectory;                ///< kind == trajectory
  std::vector<Checkpoint> checkpoints;  ///< kind == checkpoints
  std::size_t held_samples = 0;         ///< trajectory samples left out: a held (repeated) value
};

/// monostate when the truth kind is unsupported.
using Metric = std::variant<std::monostate, ClosedLoopError, TrajectoryError, CheckpointError>;

Metric evaluate(const RunOutput& run, const Truth& truth);

struct RunResult {
  double rate_hz = 0.0;   ///< nominal rate of the samples fed (manifest rate or the resample rate)
  bool resampled = false; ///< block-averaged from the native rate
  RunConfig config;
  std::size_t samples = 0;///< samples fed
  Metric metric;
  EstimatorDiagnostics diagnostics;
  CalibrationResult calibration;
};

struct RecordingResult {
  RecordingInfo info;
  std::vector<RunResult> runs;  ///< native rate first, then resampled; configs in report order
  std::size_t truth_samples_held = 0;  ///< motion-capture samples not scored (Truth::held_samples)
};

struct EvaluationOptions {
  std::string datasets_dir;         ///< folder holding the files the manifest names
  double resample_rate_hz = 100.0;  ///< second rate; skipped for recordings not faster than it
  unsigned jobs = 0;                ///< worker threads over recordings; 0: hardware concurrency
};

/// Reads one recording and its truth and runs every config at both rates. The truth is always
/// the native-rate one, so both rates are scored against the same reference.
RecordingResult evaluate_recording(const RecordingInfo& info, const EvaluationOptions& options);

/// evaluate_recording for each, in the given order; rethrows the first failure.
std::vector<RecordingResult> evaluate_all(const std::vector<RecordingInfo>& recordings,
                                          const EvaluationOptions& options);

}  // namespace pdr::eval
