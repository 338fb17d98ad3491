// Stationary calibration (the paper's algorithm, gated): wait for a window of `window_s` in which
// the device is really still, then take the mean gyro as the bias and the mean specific force as
// the gravity direction (initial roll/pitch) and magnitude. The paper averages the first second
// blindly; a foot that moves in that second would turn the motion into a wrong bias. If walking
// starts before a still window came, tracking starts without a bias (reported as such) shortly
// before the walking began, from the attitude there (the window's rotation taken out of the mean).
#pragma once

#include <deque>
#include <optional>
#include <vector>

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

  /// Set when walking ended the calibration (no still window came): the samples from where
  /// tracking starts (the first, motion_lookback_s before walking began; the attitude of
  /// result() is at it) to the last one calibrated. The tracker integrates the rest at once.
  /// Empty otherwise: tracking starts at the window's end.
  const std::vector<ImuSample>& lead_in() const { return lead_in_; }

 private:
  struct WindowStats;
  WindowStats window_stats() const;
  bool is_still(const WindowStats& stats) const;
  bool is_motion(const ImuSample& sample) const;
  /// Mean specific force of window samples [0, last] in the body axes of sample `last`, m/s^2.
  Eigen::Vector3d accel_mean_in_frame_of(std::size_t last) const;
  /// walking_t_us: the first sample of walking, if that is what ended the calibration.
  void finish(const WindowStats& stats, CalibrationStatus status,
              std::optional<std::int64_t> walking_t_us = std::nullopt);

  CalibrationSettings settings_;
  std::int64_t window_us_;
  std::int64_t timeout_us_;
  std::deque<ImuSample> window_;
  std::int64_t first_t_us_ = 0;
  bool seen_first_ = false;
  CalibrationResult result_;
  std::vector<ImuSample> lead_in_;
};

}  // namespace pdr::detail
