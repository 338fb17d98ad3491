// Where the phone is carried, from the accelerometer alone (internal to pdr::core). Features,
// followed on every sample, read at every step:
//   tilt swing   RMS angle between the specific force direction (smoothed over 0.1 s) and the
//                gravity direction (over 3 s): a leg, an arm or a swaying bag turns the phone
//                with every stride; a phone held in front to be read hardly turns
//   bounce       std of |f|: how hard the gait shakes the phone
//   flatness     |gravity along the screen normal| / g; uprightness the same along the top edge
// Rules (CarryModeSettings): hand = small swing and lying near flat; swinging = a swing large
// for its bounce (an arm's pendulum turns more than it jolts); pocket = upright with a large
// swing (a thigh); the rest (bag, neck pouch, armband) is bag. A new mode is reported once
// steps_to_change steps in a row agree.
#pragma once

#include <Eigen/Core>

#include "pdr/core/estimator.h"
#include "pdr/core/handheld_settings.h"

namespace pdr::detail {

struct CarryFeatures {
  double tilt_swing_rad = 0.0;
  double bounce_mps2 = 0.0;
  double flatness = 0.0;
  double uprightness = 0.0;
};

class CarryModeClassifier {
 public:
  explicit CarryModeClassifier(const CarryModeSettings& settings);

  /// One sample: specific force (body axes, m/s^2), its norm and the sample period (s, > 0).
  /// Only every stride-th sample is used (CarryModeSettings::max_feature_period_s).
  void update(const Eigen::Vector3d& accel_mps2, double accel_norm_mps2, double dt_s);
  /// A step was taken: classify from the features now.
  void on_step();

  CarryMode mode() const { return mode_; }
  CarryFeatures features() const;
  CarryMode classify(const CarryFeatures& features) const;

 private:
  void follow_period(double dt_s);

  CarryModeSettings settings_;
  bool started_ = false;
  double period_s_ = 0.0;  // the period the weights below were computed for
  int stride_ = 1;         // every stride_-th sample updates the features
  int skipped_ = 0;
  double fast_weight_ = 0.0, gravity_weight_ = 0.0, feature_weight_ = 0.0;
  Eigen::Vector3d fast_mps2_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_mps2_ = Eigen::Vector3d::Zero();
  double mean_norm_mps2_ = 0.0;
  double norm_variance_mps4_ = 0.0;
  double mean_sin2_tilt_ = 0.0;
  CarryMode mode_ = CarryMode::unknown;
  CarryMode candidate_ = CarryMode::unknown;
  int candidate_steps_ = 0;
};

}  // namespace pdr::detail
