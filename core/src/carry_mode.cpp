#include "carry_mode.h"

#include <Eigen/Geometry>  // cross()

#include <algorithm>
#include <cmath>

namespace pdr::detail {

namespace {
// As in the step detector: recomputing the weights costs three divisions; a 0.5 % change of
// the period changes them by as little.
constexpr double kReweighFraction = 0.005;
}  // namespace

CarryModeClassifier::CarryModeClassifier(const CarryModeSettings& settings)
    : settings_(settings) {}

void CarryModeClassifier::follow_period(double dt_s) {
  if (period_s_ != 0.0 && std::abs(dt_s - period_s_) <= kReweighFraction * period_s_) return;
  period_s_ = dt_s;
  // Features of a 0.1-s direction and 3-s means need no more than ~50 samples a second: every
  // stride-th sample is used, so a 400-Hz phone pays for 50.
  stride_ = std::max(1, static_cast<int>(settings_.max_feature_period_s / dt_s));
  const double used_period_s = stride_ * dt_s;
  fast_weight_ = std::min(1.0, used_period_s / settings_.fast_time_constant_s);
  gravity_weight_ = std::min(1.0, used_period_s / settings_.gravity_time_constant_s);
  feature_weight_ = std::min(1.0, used_period_s / settings_.feature_time_constant_s);
}

void CarryModeClassifier::update(const Eigen::Vector3d& accel_mps2, double accel_norm_mps2,
                                 double dt_s) {
  if (!(dt_s > 0.0) || ++skipped_ < stride_) return;
  skipped_ = 0;
  if (!started_) {
    fast_mps2_ = gravity_mps2_ = accel_mps2;
    mean_norm_mps2_ = accel_norm_mps2;
    started_ = true;
  }
  follow_period(dt_s);
  fast_mps2_ += fast_weight_ * (accel_mps2 - fast_mps2_);
  gravity_mps2_ += gravity_weight_ * (accel_mps2 - gravity_mps2_);
  mean_norm_mps2_ += gravity_weight_ * (accel_norm_mps2 - mean_norm_mps2_);
  const double deviation_mps2 = accel_norm_mps2 - mean_norm_mps2_;
  norm_variance_mps4_ += feature_weight_ * (deviation_mps2 * deviation_mps2 - norm_variance_mps4_);
  // sin^2 of the angle between the two directions, without a square root or an arc function.
  const double norms2 = fast_mps2_.squaredNorm() * gravity_mps2_.squaredNorm();
  const double sin2 = norms2 > 0.0 ? fast_mps2_.cross(gravity_mps2_).squaredNorm() / norms2 : 0.0;
  mean_sin2_tilt_ += feature_weight_ * (sin2 - mean_sin2_tilt_);
}

CarryFeatures CarryModeClassifier::features() const {
  CarryFeatures f;
  f.tilt_swing_rad = std::asin(std::sqrt(std::clamp(mean_sin2_tilt_, 0.0, 1.0)));
  f.bounce_mps2 = std::sqrt(std::max(0.0, norm_variance_mps4_));
  const double g = gravity_mps2_.norm();
  if (g > 0.0) {
    f.flatness = std::abs(gravity_mps2_.z()) / g;
    f.uprightness = std::abs(gravity_mps2_.y()) / g;
  }
  return f;
}

CarryMode CarryModeClassifier::classify(const CarryFeatures& f) const {
  const CarryModeSettings& s = settings_;
  if (f.tilt_swing_rad < s.hand_max_tilt_swing_rad && f.flatness > s.hand_min_flatness) {
    return CarryMode::hand;
  }
  const double swing_per_bounce = f.bounce_mps2 > 0.0 ? f.tilt_swing_rad / f.bounce_mps2 : 0.0;
  if (f.tilt_swing_rad > s.swinging_min_tilt_swing_rad &&
      swing_per_bounce > s.swinging_min_swing_per_bounce) {
    return CarryMode::swinging;
  }
  if (f.tilt_swing_rad > s.pocket_min_tilt_swing_rad && f.uprightness > s.pocket_min_uprightness) {
    return CarryMode::pocket;
  }
  return CarryMode::bag;
}

void CarryModeClassifier::on_step() {
  const CarryMode now = classify(features());
  candidate_steps_ = now == candidate_ ? candidate_steps_ + 1 : 1;
  candidate_ = now;
  if (candidate_steps_ >= settings_.steps_to_change) mode_ = candidate_;
}

}  // namespace pdr::detail
