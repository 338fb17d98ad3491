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
      heading_axes_body_(unit_or(settings.top_axis_body, Eigen::Vector3d::UnitY()) +
                         unit_or(settings.camera_axis_body, -Eigen::Vector3d::UnitZ())),
      clock_(initial_period_s(calibration), settings.max_gap_s),
      attitude_(settings.attitude, attitude_from_gravity(to_eigen(calibration.accel_mean_mps2)),
                gravity_mps2),
      detector_(settings.steps, gravity_mps2),
      gate_(settings.walk),
      carry_(settings.carry) {}

void HandheldTracker::update(const ImuSample& sample, EstimatorOutput& out) {
  if (!start_t_us_) start_t_us_ = sample.t_us;
  const SampleClock::Tick tick = clock_.update(sample.t_us);
  // Without a gyroscope the attitude is tilt from gravity alone (rates held at zero).
  const Eigen::Vector3d gyro_radps = settings_.gyroscope
                                         ? Eigen::Vector3d(to_eigen(sample.gyro_radps) - gyro_bias_radps_)
                                         : Eigen::Vector3d::Zero();
  const Eigen::Vector3d accel_mps2 = to_eigen(sample.accel_mps2);
  const double accel_norm_mps2 = accel_mps2.norm();
  if (tick.gap) {
    out.status = SampleStatus::gap;
  } else {
    // Trapezoidal rate over the interval, as in the foot-mounted mechanisation.
    const Eigen::Vector3d rate_radps =
        have_previous_ ? Eigen::Vector3d(0.5 * (gyro_radps + previous_gyro_radps_)) : gyro_radps;
    const bool has_mag = sample.has_mag && is_finite(sample.mag_uT);
    attitude_.update(rate_radps, accel_mps2, has_mag, to_eigen(sample.mag_uT), tick.dt_s);
    carry_.update(accel_mps2, accel_norm_mps2, tick.dt_s);
  }
  previous_gyro_radps_ = gyro_radps;
  have_previous_ = true;
  direction_sum_ += walking_direction_nav();
  if (const auto detection = detector_.update(sample.t_us, accel_norm_mps2, tick.dt_s)) {
    gate_.push(pending_from(*detection));
  }
  // A confirmed run is taken one step a sample (steps are >= 0.3 s apart: the queue drains).
  if (const auto pending = gate_.pop()) out.step = take_step(*pending);
  out.pose = pose(sample.t_us);
}

Eigen::Vector2d HandheldTracker::walking_direction_nav() const {
  // Top edge (phone flat) plus camera axis (phone upright): their horizontal parts agree in
  // direction for any pitch, and their sum never vanishes between the two postures. Rotation is
  // linear, so the sum of the two axes is rotated once.
  const Eigen::Vector2d horizontal = (attitude_.q_nav_from_body() * heading_axes_body_).head<2>();
  const double norm = horizontal.norm();
  return norm > 0.0 ? Eigen::Vector2d(horizontal / norm) : Eigen::Vector2d::Zero();
}

HandheldTracker::PendingStep HandheldTracker::pending_from(
    const StepDetector::Detection& detection) {
  // The phone yaws with every stride; the mean direction over the step is the walking one.
  const double sum_norm = direction_sum_.norm();
  const Eigen::Vector2d direction =
      sum_norm > 0.0 ? Eigen::Vector2d(direction_sum_ / sum_norm) : walking_direction_nav();
  direction_sum_.setZero();
  return {detection.peak_t_us, detection.range_mps2, direction};
}

Step HandheldTracker::take_step(const PendingStep& pending) {
  const double length_m = weinberg_step_length_m(settings_.length, pending.range_mps2);
  const Eigen::Vector2d& direction = pending.direction_nav;
  carry_.on_step();
  const std::int64_t since_us = pending.t_us - last_step_t_us_.value_or(*start_t_us_);
  const double period_s = std::clamp(seconds_from_us(since_us), settings_.steps.min_step_interval_s,
                                     settings_.steps.max_step_interval_s);
  p_nav_m_.head<2>() += length_m * direction;
  step_velocity_nav_mps_ = (length_m / period_s) * direction;
  last_step_t_us_ = pending.t_us;
  distance_m_ += length_m;
  Step step;
  step.t_us = pending.t_us;
  step.index = ++step_count_;
  step.p_nav_m = to_vec3(p_nav_m_);
  step.length_m = length_m;
  return step;
}

bool HandheldTracker::heading_degraded() const {
  const CarryMode mode = carry_.mode();
  return !settings_.gyroscope || (mode != CarryMode::unknown && mode != CarryMode::hand);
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
