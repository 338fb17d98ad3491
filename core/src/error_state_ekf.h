// Error-state Kalman filter for a foot-mounted IMU.
// Nominal state: position, velocity, attitude (q_nav_from_body), gyro bias, accelerometer bias,
// accelerometer axis misalignment (six small non-orthogonality angles).
// Error state (21): dp, dv, dtheta (navigation-frame small angle: R_true = (I + [dtheta]x) R),
// dbg, dba, dm. Propagation exploits the block structure of the transition matrix (six non-zero
// off-diagonal blocks) instead of a dense product. Every aiding update follows one recipe:
// innovation, its covariance, a chi-square gate, a status flag; rejection is data.
//
// Why misalignment states: an accelerometer axis tilted by a few mrad toward another leaks the
// swing's forward acceleration into height, a few mm per stride (measured with pdr-sim), which
// is most of the vertical drift seen on the real recordings. Each zero-velocity update after a
// swing observes exactly the velocity error such a tilt causes, so the angles are estimable.
#pragma once

#include <Eigen/Core>

#include "pdr/core/settings.h"
#include "strapdown.h"

namespace pdr::detail {

/// Named slices of the error state (3-vectors, and the 6 misalignment angles).
struct StateBlock {
  int start;
  static constexpr int size = 3;
};
inline constexpr StateBlock kPos{0};
inline constexpr StateBlock kVel{3};
inline constexpr StateBlock kAtt{6};
inline constexpr StateBlock kGyroBias{9};
inline constexpr StateBlock kAccelBias{12};
inline constexpr int kAccelMisStart = 15;
inline constexpr int kAccelMisSize = 6;
inline constexpr int kStates = 21;
static_assert(kAccelBias.start + StateBlock::size == kAccelMisStart, "slices must tile the state");
static_assert(kAccelMisStart + kAccelMisSize == kStates, "slices must tile the state");

using Covariance = Eigen::Matrix<double, kStates, kStates>;
using AccelMisalignment = Eigen::Matrix<double, kAccelMisSize, 1>;

/// Sensitivity of the accelerometer reading to its misalignment angles m = (xy, xz, yx, yz, zx,
/// zy): reading_x = f_x + m_xy f_y + m_xz f_z, and so on, i.e. reading = f + J(f) m.
Eigen::Matrix<double, 3, kAccelMisSize> misalignment_jacobian(const Eigen::Vector3d& f_body);

enum class UpdateStatus { accepted, rejected_gate };

struct UpdateResult {
  UpdateStatus status = UpdateStatus::accepted;
  double mahalanobis_sq = 0.0;  ///< y^T S^-1 y of the innovation
};

class ErrorStateEkf {
 public:
  struct Prior {
    Eigen::Vector3d gyro_bias_radps;  ///< from the calibration (zero without one)
    double gyro_bias_std_radps;       ///< its uncertainty
  };

  ErrorStateEkf(const EkfSettings& settings, const NavState& initial, const Prior& prior,
                double gravity_mps2);

  /// Propagates over dt_s with the mean raw (bias not removed) rate and specific force.
  void propagate(const Eigen::Vector3d& gyro_raw_radps, const Eigen::Vector3d& accel_raw_mps2,
                 double dt_s);

  /// The foot is at rest: velocity is zero.
  UpdateResult update_zero_velocity(double noise_scale = 1.0);
  /// The foot is at rest: the raw rate is the gyro bias.
  UpdateResult update_zero_angular_rate(const Eigen::Vector3d& gyro_raw_radps);

  const NavState& nav() const { return nav_; }
  const Eigen::Vector3d& gyro_bias_radps() const { return gyro_bias_radps_; }
  const Eigen::Vector3d& accel_bias_mps2() const { return accel_bias_mps2_; }
  const AccelMisalignment& accel_misalignment_rad() const { return accel_mis_rad_; }
  const Covariance& covariance() const { return p_; }

 private:
  UpdateResult fuse_block(StateBlock block, const Eigen::Vector3d& innovation,
                          double noise_variance, double gate_sq);
  void inject(const Eigen::Matrix<double, kStates, 1>& dx);

  EkfSettings settings_;
  double gravity_mps2_;
  NavState nav_;
  Eigen::Vector3d gyro_bias_radps_;
  Eigen::Vector3d accel_bias_mps2_ = Eigen::Vector3d::Zero();
  AccelMisalignment accel_mis_rad_ = AccelMisalignment::Zero();
  Covariance p_ = Covariance::Zero();
};

/// Dense transition matrix of one propagation step (for tests of the block-structured product).
/// f_body_mps2: the corrected specific force of the step, body axes.
Covariance transition_matrix(const StrapdownStep& step, const Eigen::Vector3d& f_body_mps2,
                             double dt_s);

}  // namespace pdr::detail
