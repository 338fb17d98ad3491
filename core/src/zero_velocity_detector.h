// Zero-velocity (stance) detectors over a causal window of the latest samples.
// SHOE/GLRT (Skog, Handel, Nilsson, Rantakokko 2010):
//   T = 1/W * sum_k ( |f_k - g * mean_f/|mean_f||^2 / sigma_a^2 + |w_k|^2 / sigma_g^2 )
// ARE: angular rate energy only; MV: accelerometer moving variance only.
// Stance when T < threshold. The window is set in seconds and converted once to samples.
#pragma once

#include <Eigen/Core>
#include <array>

#include "pdr/core/settings.h"

namespace pdr::detail {

class ZeroVelocityDetector {
 public:
  static constexpr int kMaxWindow = 64;

  /// sample_rate_hz: measured rate of the stream (from the calibration window).
  ZeroVelocityDetector(const DetectorSettings& settings, double sample_rate_hz);

  /// accel_mps2: specific force, body axes; gyro_radps: bias-corrected rate, body axes;
  /// gravity_mps2: magnitude expected at rest. Returns true for stance.
  bool update(const Eigen::Vector3d& accel_mps2, const Eigen::Vector3d& gyro_radps,
              double gravity_mps2);

  double statistic() const { return statistic_; }
  int window_samples() const { return window_; }

 private:
  double compute(double gravity_mps2) const;  ///< the statistic from the running sums

  DetectorSettings settings_;
  int window_;
  double inv_var_accel_;
  double inv_var_gyro_;
  // Ring buffer of the window, (f, |f|^2) per slot, and the window's sums kept running: each
  // sample adds its slot and subtracts the one it replaces instead of re-adding the window
  // (a large part of the seed mode's cost). The sums are re-added from the slots every
  // kReanchorEvery samples, and as soon as |f|^2 or |w|^2 summed falls below a quarter of its
  // largest value since the last re-add (a swing or a shock leaving the window). So each
  // running sum carries at most 2 x 16 roundings of half an ulp of 4 x its current value:
  // under 1.5e-14 of it, whatever passed through the window before.
  static constexpr int kReanchorEvery = 16;
  static constexpr double kReanchorBelowFraction = 0.25;
  void reanchor();
  std::array<Eigen::Vector4d, kMaxWindow> accel_{};
  std::array<double, kMaxWindow> gyro_energy_{};
  Eigen::Vector4d sum_f_f2_ = Eigen::Vector4d::Zero();  ///< (sum f, sum |f|^2) over the window
  double sum_w2_ = 0.0;                                 ///< sum |w|^2 over the window
  double peak_sum_f2_ = 0.0;  ///< largest sum |f|^2 since the last re-add
  double peak_sum_w2_ = 0.0;  ///< largest sum |w|^2 since the last re-add
  int since_reanchor_ = 0;
  int filled_ = 0;
  int next_ = 0;
  double statistic_ = 0.0;
};

}  // namespace pdr::detail
