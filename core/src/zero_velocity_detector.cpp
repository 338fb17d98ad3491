#include "zero_velocity_detector.h"

#include <algorithm>
#include <cmath>

namespace pdr::detail {

ZeroVelocityDetector::ZeroVelocityDetector(const DetectorSettings& settings,
                                           double sample_rate_hz)
    : settings_(settings),
      window_(std::clamp(static_cast<int>(std::lround(settings.window_s * sample_rate_hz)), 1,
                         kMaxWindow)),
      inv_var_accel_(1.0 / (settings.accel_noise_mps2 * settings.accel_noise_mps2)),
      inv_var_gyro_(1.0 / (settings.gyro_noise_radps * settings.gyro_noise_radps)) {}

bool ZeroVelocityDetector::update(const Eigen::Vector3d& accel_mps2,
                                  const Eigen::Vector3d& gyro_radps, double gravity_mps2) {
  Eigen::Vector4d slot;
  slot << accel_mps2, accel_mps2.squaredNorm();
  const double gyro_energy = gyro_radps.squaredNorm();
  if (filled_ == window_) {
    sum_f_f2_ -= accel_[next_];
    sum_w2_ -= gyro_energy_[next_];
  } else {
    ++filled_;
  }
  accel_[next_] = slot;
  gyro_energy_[next_] = gyro_energy;
  sum_f_f2_ += slot;
  sum_w2_ += gyro_energy;
  if (++next_ == window_) next_ = 0;  // a compare, not an integer division per sample
  peak_sum_f2_ = std::max(peak_sum_f2_, sum_f_f2_(3));
  peak_sum_w2_ = std::max(peak_sum_w2_, sum_w2_);
  if (++since_reanchor_ == kReanchorEvery ||
      sum_f_f2_(3) < kReanchorBelowFraction * peak_sum_f2_ ||
      sum_w2_ < kReanchorBelowFraction * peak_sum_w2_) {
    reanchor();
  }
  statistic_ = compute(gravity_mps2);
  return statistic_ < settings_.threshold;
}

// The sums from scratch, slot by slot in slot order: the same roundings as before the running
// sums existed, so on these samples the statistic is bit-identical to the re-summed one.
void ZeroVelocityDetector::reanchor() {
  since_reanchor_ = 0;
  sum_f_f2_.setZero();
  sum_w2_ = 0.0;
  for (int i = 0; i < filled_; ++i) {
    sum_f_f2_ += accel_[i];
    sum_w2_ += gyro_energy_[i];
  }
  peak_sum_f2_ = sum_f_f2_(3);
  peak_sum_w2_ = sum_w2_;
}

// The expansion below cancels (|f|^2 against g^2), so the sums' tiny rounding shows up larger
// in the statistic: on the shared recordings it stays within 1.4e-12 of max(T, threshold) of the
// re-summed statistic, while the closest any sample comes to the threshold is 3e-5.
double ZeroVelocityDetector::compute(double gravity_mps2) const {
  const Eigen::Vector3d sum_f = sum_f_f2_.head<3>();
  const double sum_f2 = sum_f_f2_(3);
  const double sum_w2 = sum_w2_;
  const double n = filled_;
  // Expanded sums: sum|f - c|^2 = sum|f|^2 - 2 c.sum_f + n|c|^2, with c along the mean.
  double accel_term = 0.0;
  switch (settings_.kind) {
    case DetectorKind::shoe:
      accel_term = sum_f2 - 2.0 * gravity_mps2 * sum_f.norm() + n * gravity_mps2 * gravity_mps2;
      return (accel_term * inv_var_accel_ + sum_w2 * inv_var_gyro_) / n;
    case DetectorKind::are:
      return sum_w2 * inv_var_gyro_ / n;
    case DetectorKind::mv:
      accel_term = sum_f2 - sum_f.squaredNorm() / n;
      return accel_term * inv_var_accel_ / n;
  }
  return 0.0;
}

}  // namespace pdr::detail
