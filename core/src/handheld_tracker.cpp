#include "handheld_tracker.h"

#include <algorithm>

#include "rotation.h"

namespace pdr::detail {

namespace {

double initial_period_s(const CalibrationResult& calibration) {
  return calibration.sample_rate_hz > 0.0 ? 1.0 / calibration.sample_rate_hz : 0.0;
}

Eigen::Vector3d unit_or(const Vec3& v, const Eigen::Vector3d& fallback) {
  const Eigen::Vector3d e = to_eigen(v);
  return e.norm() > 0.0 ? Eigen::Vector3d(e.normalized()) : fallback;
}

}  // namespace

HandheldTracker::HandheldTracker(const HandheldSettings& settings,
                                 const CalibrationResult& calibration, double gravity_mps2)
    : settings_(settings),
      gyro_bias_radps_(to_eigen(calibration.gyro_bias_radps)),
      top_axis_body_(unit_or(settings.top_axis_body, Eigen::Vector3d::UnitY())),
      camera_axis_body_(unit_or(settings.camera_axis_body, -Eigen::Vector3d::UnitZ())),
      clock_(initial_period_s(calibration), settings.max_gap_s),
      attitude_(settings.attitude, attitude_from_gravity(to_eigen(calibration.accel_mean_mps2)),
                gravity_mps2),
      detector_(settings.steps, gravity_mps2) {}

void HandheldTracker::update(const ImuSample& sample, EstimatorOutput& out) {
  if (!start_t_us_) start_t_us_ = sample.t_us;
  const SampleClock::Tick tick = clock_.update(sample.t_us);
  const Eigen::Vector3d gyro_radps = to_eigen(sample.gyro_radps) - gyro_bias_radps_;
  const Eigen::Vector3d accel_mps2 = to_eigen(sample.accel_mps2);
  if (tick.gap) {
    out.status = SampleStatus::gap;
  } else {
    // Trapezoidal rate over the interval, as in the foot-mounted mechanisation.
    const Eigen::Vector3d rate_radps =
        have_previous_ ? Eigen::Vector3d(0.5 * (gyro_radps + previous_gyro_radps_)) : gyro_radps;
    const bool has_mag = sample.has_mag && is_finite(sample.mag_uT);
    attitude_.update(rate_radps, accel_mps2, has_mag, to_eigen(sample.mag_uT), tick.dt_s);
  }
  previous_gyro_radps_ = gyro_radps;
  have_previous_ = true;
  direction_sum_ += walking_direction_nav();
  if (const auto detection = detector_.update(sample.t_us, accel_mps2.norm(), tick.dt_s)) {
    out.step = take_step(*detection);
  }
  out.pose = pose(sample.t_us);
}

Eigen::Vector2d HandheldTracker::walking_direction_nav() const {
  // Top edge (phone flat) plus camera axis (phone upright): their horizontal parts agree in
  // direction for any pitch, and their sum never vanishes between the two postures.
  const Eigen::Vector3d top_nav = attitude_.q_nav_from_body() * top_axis_body_;
  const Eigen::Vector3d camera_nav = attitude_.q_nav_from_body() * camera_axis_body_;
  const Eigen::Vector2d horizontal = top_nav.head<2>() + camera_nav.head<2>();
  const double norm = horizontal.norm();
  return norm > 0.0 ? Eigen::Vector2d(horizontal / norm) : Eigen::Vector2d::Zero();
}

Step HandheldTracker::take_step(const StepDetector::Detection& detection) {
  const double length_m = weinberg_step_length_m(settings_.length, detection.range_mps2);
  // The phone yaws with every stride; the mean direction over the step is the walking one.
  const double sum_norm = direction_sum_.norm();
  const Eigen::Vector2d direction =
      sum_norm > 0.0 ? Eigen::Vector2d(direction_sum_ / sum_norm) : walking_direction_nav();
  direction_sum_.setZero();
  const std::int64_t since_us = detection.peak_t_us - last_step_t_us_.value_or(*start_t_us_);
  const double period_s = std::clamp(seconds_from_us(since_us), settings_.steps.min_step_interval_s,
                                     settings_.steps.max_step_interval_s);
  p_nav_m_.head<2>() += length_m * direction;
  step_velocity_nav_mps_ = (length_m / period_s) * direction;
  last_step_t_us_ = detection.peak_t_us;
  distance_m_ += length_m;
  Step step;
  step.t_us = detection.peak_t_us;
  step.index = ++step_count_;
  step.p_nav_m = to_vec3(p_nav_m_);
  step.length_m = length_m;
  return step;
}

bool HandheldTracker::standing(std::int64_t t_us) const {
  if (!last_step_t_us_) return true;
  return seconds_from_us(t_us - *last_step_t_us_) > settings_.steps.max_step_interval_s;
}

Pose HandheldTracker::pose(std::int64_t t_us) const {
  Pose p;
  p.t_us = t_us;
  p.p_nav_m = to_vec3(p_nav_m_);
  p.stance = standing(t_us);
  if (!p.stance) p.v_nav_mps = {step_velocity_nav_mps_.x(), step_velocity_nav_mps_.y(), 0.0};
  p.q_nav_from_body = to_quat(attitude_.q_nav_from_body());
  return p;
}

}  // namespace pdr::detail
