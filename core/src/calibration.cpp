#include "calibration.h"

#include <algorithm>
#include <cmath>

#include "rotation.h"

namespace pdr::detail {

namespace {
std::int64_t to_us(double seconds) { return std::llround(seconds * 1e6); }
}  // namespace

struct StationaryCalibration::WindowStats {
  Eigen::Vector3d gyro_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_std = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_std = Eigen::Vector3d::Zero();
};

StationaryCalibration::StationaryCalibration(const CalibrationSettings& settings)
    : settings_(settings),
      window_us_(std::max<std::int64_t>(1, to_us(settings.window_s))),
      timeout_us_(to_us(settings.timeout_s)) {}

bool StationaryCalibration::update(const ImuSample& sample) {
  if (finished()) return false;
  if (!seen_first_) {
    first_t_us_ = sample.t_us;
    seen_first_ = true;
  }
  if (is_motion(sample) && window_.size() >= 2) {
    // Walking started before a still window came: track, with no bias, from shortly before
    // this sample (the lead-in, in finish).
    finish(window_stats(),
           settings_.enabled ? CalibrationStatus::no_still_window : CalibrationStatus::disabled,
           sample.t_us);
    return true;
  }
  window_.push_back(sample);
  // Keep the shortest tail of samples that still spans the window length.
  while (window_.size() > 2 && window_.back().t_us - window_[1].t_us >= window_us_) {
    window_.pop_front();
  }
  const bool full = window_.back().t_us - window_.front().t_us >= window_us_;
  if (!full) return false;

  const WindowStats stats = window_stats();
  if (is_still(stats)) {
    finish(stats, settings_.enabled ? CalibrationStatus::calibrated : CalibrationStatus::disabled);
    return true;
  }
  if (sample.t_us - first_t_us_ >= timeout_us_) {
    // No still window: track anyway with attitude from the latest window and no bias.
    finish(stats, settings_.enabled ? CalibrationStatus::no_still_window
                                    : CalibrationStatus::disabled);
    return true;
  }
  return false;
}

StationaryCalibration::WindowStats StationaryCalibration::window_stats() const {
  WindowStats s;
  const double n = static_cast<double>(window_.size());
  for (const ImuSample& x : window_) {
    s.gyro_mean += to_eigen(x.gyro_radps);
    s.accel_mean += to_eigen(x.accel_mps2);
  }
  s.gyro_mean /= n;
  s.accel_mean /= n;
  for (const ImuSample& x : window_) {
    s.gyro_std += (to_eigen(x.gyro_radps) - s.gyro_mean).cwiseAbs2();
    s.accel_std += (to_eigen(x.accel_mps2) - s.accel_mean).cwiseAbs2();
  }
  s.gyro_std = (s.gyro_std / n).cwiseSqrt();
  s.accel_std = (s.accel_std / n).cwiseSqrt();
  return s;
}

bool StationaryCalibration::is_motion(const ImuSample& sample) const {
  constexpr double kNominalGravityMps2 = 9.81;  // the scale is not measured yet; 2 m/s^2 is plenty
  return to_eigen(sample.gyro_radps).norm() > settings_.motion_gyro_radps ||
         std::abs(to_eigen(sample.accel_mps2).norm() - kNominalGravityMps2) >
             settings_.motion_accel_mps2;
}

bool StationaryCalibration::is_still(const WindowStats& stats) const {
  // Gravity must dominate the specific force: a window in free fall or on a shaker is not rest.
  const double g = stats.accel_mean.norm();
  return stats.gyro_std.maxCoeff() < settings_.max_gyro_std_radps &&
         stats.accel_std.maxCoeff() < settings_.max_accel_std_mps2 &&
         stats.gyro_mean.norm() < settings_.max_gyro_mean_radps && g > 7.0 && g < 12.5;
}

Eigen::Vector3d StationaryCalibration::accel_mean_in_frame_of(std::size_t last) const {
  // Walk back from the last sample: r_last_from_i turns sample i's body axes into the last
  // sample's, by the rotation the gyro measured in between (raw: the bias is not known here,
  // and a few mrad/s is small against the rotation this removes).
  Eigen::Matrix3d r_last_from_i = Eigen::Matrix3d::Identity();
  Eigen::Vector3d sum = to_eigen(window_[last].accel_mps2);
  for (std::size_t i = last; i-- > 0;) {
    const ImuSample& a = window_[i];
    const ImuSample& b = window_[i + 1];
    const Eigen::Vector3d rate_radps = 0.5 * (to_eigen(a.gyro_radps) + to_eigen(b.gyro_radps));
    // v_b = exp(-w dt) v_a: a vector fixed in space, seen from the axes after the rotation.
    r_last_from_i = r_last_from_i * rotation_exp(-rate_radps * seconds_from_us(b.t_us - a.t_us));
    sum += r_last_from_i * to_eigen(a.accel_mps2);
  }
  return sum / static_cast<double>(last + 1);
}

void StationaryCalibration::finish(const WindowStats& stats, CalibrationStatus status,
                                   std::optional<std::int64_t> walking_t_us) {
  result_.status = status;
  const bool use_bias = status == CalibrationStatus::calibrated;
  result_.gyro_bias_radps = use_bias ? to_vec3(stats.gyro_mean) : Vec3{};
  // Walking ended the window: tracking starts at the last sample at least motion_lookback_s
  // before the first sample of walking (or the window's first), so the heel-off that comes
  // before the motion test fires is integrated too. The samples from there on are the lead-in.
  std::size_t start = window_.size() - 1;
  lead_in_.clear();
  if (walking_t_us && settings_.motion_lookback_s > 0.0) {
    const auto lookback_us = static_cast<std::int64_t>(settings_.motion_lookback_s * 1e6);
    while (start > 0 && window_[start].t_us > *walking_t_us - lookback_us) --start;
    lead_in_.assign(window_.begin() + static_cast<std::ptrdiff_t>(start), window_.end());
  }
  // Tracking starts from the attitude at that sample, not the window's middle: a window that
  // ends because walking began (no still window) often holds a slow roll of the foot (vicon
  // 2018-02-09: 0.05-0.2 rad/s over its last second, ~6 degrees in all), and the plain mean
  // would start the filter tilted by it. A still window's gyro mean is bias, not rotation:
  // its plain mean is kept (the paper's).
  const Eigen::Vector3d accel_mean =
      is_still(stats) ? stats.accel_mean : accel_mean_in_frame_of(start);
  result_.accel_mean_mps2 = to_vec3(accel_mean);
  result_.gravity_mps2 = accel_mean.norm();
  result_.accel_noise_mps2 = stats.accel_std.maxCoeff();
  result_.gyro_noise_radps = stats.gyro_std.maxCoeff();
  attitude_from_gravity(accel_mean, &result_.roll_rad, &result_.pitch_rad);
  const double span_s = seconds_from_us(window_.back().t_us - window_.front().t_us);
  result_.sample_rate_hz = static_cast<double>(window_.size() - 1) / span_s;
  result_.window_start_us = window_.front().t_us;
  result_.window_end_us = window_.back().t_us;
  window_.clear();
}

}  // namespace pdr::detail
