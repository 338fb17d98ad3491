// Step-and-heading tracking of a phone held in the hand (internal to pdr::core), the hand-held
// counterpart of the foot-mounted EKF. Zero-velocity updates do not apply to a hand, so the
// position advances by one step length along the walking direction at each detected step:
//   attitude   AttitudeFilter (gyro + gravity, magnetometer gated), bias from the calibration
//   steps      StepDetector on |f|, confirmed by the WalkGate (a run of steps is a walk),
//              length from Weinberg's model
//   heading    mean walking direction over the step (the phone's sway cancels; see
//              pdr/core/handheld_settings.h for the posture assumption)
//   carry      CarryModeClassifier: where the heading's posture assumption does not hold
//              (pocket, bag, swinging hand) or there is no gyroscope, heading_degraded()
// Output in the foot estimator's form: a pose per sample (velocity = step length / step period
// along the heading, stance = standing still) and a Step per detected step.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include "attitude_filter.h"
#include "carry_mode.h"
#include "pdr/core/estimator.h"
#include "pdr/core/handheld_settings.h"
#include "sample_clock.h"
#include "step_detector.h"
#include "walk_gate.h"

namespace pdr::detail {

class HandheldTracker {
 public:
  /// Starts at the origin with the calibrated attitude and gyro bias (zero bias unless the
  /// calibration found a still window); gravity_mps2 is the value the accelerometer shows at rest.
  HandheldTracker(const HandheldSettings& settings, const CalibrationResult& calibration,
                  double gravity_mps2);

  /// Feeds one accepted sample (finite, time not decreasing); fills status, pose and step.
  void update(const ImuSample& sample, EstimatorOutput& out);

  Pose pose(std::int64_t t_us) const;
  std::uint32_t step_count() const { return step_count_; }
  double distance_m() const { return distance_m_; }
  const Eigen::Vector3d& gyro_bias_radps() const { return gyro_bias_radps_; }
  double step_signal_mps2() const { return detector_.signal_mps2(); }
  const AttitudeDiagnostics& attitude_diagnostics() const { return attitude_.diagnostics(); }
  CarryMode carry_mode() const { return carry_.mode(); }
  CarryFeatures carry_features() const { return carry_.features(); }
  /// The heading is not the walking direction: no gyroscope, or a carry mode other than hand.
  bool heading_degraded() const;

 private:
  // A detected step waiting for its walk to be confirmed, with what it needs to be taken later.
  struct PendingStep {
    std::int64_t t_us = 0;  // peak time
    double range_mps2 = 0.0;
    Eigen::Vector2d direction_nav = Eigen::Vector2d::Zero();  // mean over the step (unit or 0)
  };

  Eigen::Vector2d walking_direction_nav() const;
  PendingStep pending_from(const StepDetector::Detection& detection);
  Step take_step(const PendingStep& pending);
  bool standing(std::int64_t t_us) const;

  HandheldSettings settings_;
  Eigen::Vector3d gyro_bias_radps_;
  Eigen::Vector3d heading_axes_body_;  // top edge + camera axis (see walking_direction_nav)
  SampleClock clock_;
  AttitudeFilter attitude_;
  StepDetector detector_;
  WalkGate<PendingStep> gate_;
  CarryModeClassifier carry_;
  Eigen::Vector3d previous_gyro_radps_ = Eigen::Vector3d::Zero();
  bool have_previous_ = false;
  Eigen::Vector2d direction_sum_ = Eigen::Vector2d::Zero();  // since the last step
  Eigen::Vector3d p_nav_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d step_velocity_nav_mps_ = Eigen::Vector2d::Zero();
  std::optional<std::int64_t> start_t_us_;
  std::optional<std::int64_t> last_step_t_us_;
  std::uint32_t step_count_ = 0;
  double distance_m_ = 0.0;
};

}  // namespace pdr::detail
