// Stationary calibration (the paper's algorithm, gated): wait for a window of `window_s` in which
// the device is really still, then take the mean gyro as the bias and the mean specific force as
// the gravity direction (initial roll/pitch) and magnitude. The paper averages the first second
// blindly; a foot that moves in that second would turn the motion into a wrong bias. If walking
// starts before a still window came, tracking starts there without a bias (reported as such),
// from the attitude at the end of the last window (its rotation taken out of the mean).
#pragma once

#include <deque>

#include <Eigen/Core>

#include "pdr/core/estimator.h"

namespace pdr::detail {

class StationaryCalibration {
 public:
  explicit StationaryCalibration(const CalibrationSettings& settings);

  /// Feeds one accepted sample. Returns true on the sample that completes the calibration
  /// (status becomes calibrated, disabled or timed_out); result() is final from then on.
  bool update(const ImuSample& sample);

  bool finished() const { return result_.status != CalibrationStatus::waiting; }
  const CalibrationResult& result() const { return result_; }

 private:
  struct WindowStats;
  WindowStats window_stats() const;
  bool is_still(const WindowStats& stats) const;
  bool is_motion(const ImuSample& sample) const;
  /// Mean specific force of the window in the body axes of its last sample, m/s^2.
  Eigen::Vector3d accel_mean_in_last_frame() const;
  void finish(const WindowStats& stats, CalibrationStatus status);

  CalibrationSettings settings_;
  std::int64_t window_us_;
  std::int64_t timeout_us_;
  std::deque<ImuSample> window_;
  std::int64_t first_t_us_ = 0;
  bool seen_first_ = false;
  CalibrationResult result_;
};

}  // namespace pdr::detail
