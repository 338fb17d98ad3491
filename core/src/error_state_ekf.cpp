#include "error_state_ekf.h"

#include "rotation.h"

namespace pdr::detail {

namespace {
// Zero velocity: a generous gate, only an innovation the covariance cannot explain at all is
// refused (after a long swing the velocity error is large and real).
constexpr double kZeroVelocityGateSq = 1e4;
// Zero angular rate: chi-square, 3 dof, 99.9 %. The detector also passes heel-strike and
// foot-flattening samples that really rotate; fused, they would roll the attitude back.
constexpr double kZeroRateGateSq = 16.27;

// The one way P is kept exactly symmetric: the upper triangle is a copy of the lower one.
// Rounding makes the two differ by an ulp or so after each in-place update; left alone, the
// difference would grow and P would stop being a covariance.
void mirror_lower_triangle(Covariance& p) {
  // In place, without the full transposed copy that an Eigen expression would need.
  for (Eigen::Index col = 1; col < p.cols(); ++col) {
    for (Eigen::Index row = 0; row < col; ++row) p(row, col) = p(col, row);
  }
}

template <typename Block>
void set_diagonal(Block&& block, double value) {
  block.setZero();
  block.diagonal().setConstant(value);
}

}  // namespace

ErrorStateEkf::ErrorStateEkf(const EkfSettings& settings, const NavState& initial,
                             const Prior& prior, double gravity_mps2)
    : settings_(settings), gravity_mps2_(gravity_mps2), nav_(initial),
      gyro_bias_radps_(prior.gyro_bias_radps) {
  const double att_var = settings.initial_attitude_std_rad * settings.initial_attitude_std_rad;
  const double yaw_var = settings.initial_yaw_std_rad * settings.initial_yaw_std_rad;
  p_.block<3, 3>(kAtt.start, kAtt.start).diagonal() << att_var, att_var, yaw_var;
  set_diagonal(p_.block<3, 3>(kGyroBias.start, kGyroBias.start),
               prior.gyro_bias_std_radps * prior.gyro_bias_std_radps);
  set_diagonal(p_.block<3, 3>(kAccelBias.start, kAccelBias.start),
               settings.initial_accel_bias_std_mps2 * settings.initial_accel_bias_std_mps2);
  const double mis_std = settings.initial_accel_misalignment_std_rad;
  p_.block<kAccelMisSize, kAccelMisSize>(kAccelMisStart, kAccelMisStart).diagonal().setConstant(
      mis_std * mis_std);
}

Eigen::Matrix<double, 3, kAccelMisSize> misalignment_jacobian(const Eigen::Vector3d& f_body) {
  Eigen::Matrix<double, 3, kAccelMisSize> j = Eigen::Matrix<double, 3, kAccelMisSize>::Zero();
  j(0, 0) = f_body.y();
  j(0, 1) = f_body.z();
  j(1, 2) = f_body.x();
  j(1, 3) = f_body.z();
  j(2, 4) = f_body.x();
  j(2, 5) = f_body.y();
  return j;
}

Covariance transition_matrix(const StrapdownStep& step, const Eigen::Vector3d& f_body_mps2,
                             double dt_s) {
  Covariance phi = Covariance::Identity();
  phi.block<3, kAccelMisSize>(kVel.start, kAccelMisStart) =
      -dt_s * step.r_nav_from_body * misalignment_jacobian(f_body_mps2);
  phi.block<3, 3>(kPos.start, kVel.start) = dt_s * Eigen::Matrix3d::Identity();
  phi.block<3, 3>(kVel.start, kAtt.start) = -dt_s * skew(step.f_nav_mps2);
  phi.block<3, 3>(kVel.start, kAccelBias.start) = -dt_s * step.r_nav_from_body;
  phi.block<3, 3>(kAtt.start, kGyroBias.start) = -dt_s * step.r_nav_from_body;
  return phi;
}

void ErrorStateEkf::propagate(const Eigen::Vector3d& gyro_raw_radps,
                              const Eigen::Vector3d& accel_raw_mps2, double dt_s) {
  const Eigen::Vector3d f_unbiased = accel_raw_mps2 - accel_bias_mps2_;
  // First order inverse of reading = f + J(f) m.
  const Eigen::Vector3d f_body = f_unbiased - misalignment_jacobian(f_unbiased) * accel_mis_rad_;
  const StrapdownStep step = detail::propagate(nav_, gyro_raw_radps - gyro_bias_radps_, f_body,
                                               dt_s, gravity_mps2_);
  const Eigen::Matrix3d a = -dt_s * skew(step.f_nav_mps2);  // d(dv)/d(dtheta)
  const Eigen::Matrix3d b = -dt_s * step.r_nav_from_body;   // d(dv)/d(dba) and d(dtheta)/d(dbg)
  const Eigen::Matrix<double, 3, kAccelMisSize> bm = b * misalignment_jacobian(f_body);

  // M = Phi P, row blocks in an order that reads each source block before it changes.
  // lazyProduct: inner dimensions of 3 are cheapest coefficient by coefficient; a plain
  // product of these sizes goes through Eigen's blocked GEMM path and its temporaries.
  Covariance& p = p_;
  p.middleRows<3>(kPos.start) += dt_s * p.middleRows<3>(kVel.start);
  p.middleRows<3>(kVel.start) += a.lazyProduct(p.middleRows<3>(kAtt.start)) +
                                 b.lazyProduct(p.middleRows<3>(kAccelBias.start)) +
                                 bm.lazyProduct(p.middleRows<kAccelMisSize>(kAccelMisStart));
  p.middleRows<3>(kAtt.start) += b.lazyProduct(p.middleRows<3>(kGyroBias.start));
  // P = M Phi^T, column blocks in the same order.
  p.middleCols<3>(kPos.start) += dt_s * p.middleCols<3>(kVel.start);
  p.middleCols<3>(kVel.start) += p.middleCols<3>(kAtt.start).lazyProduct(a.transpose()) +
                                 p.middleCols<3>(kAccelBias.start).lazyProduct(b.transpose()) +
                                 p.middleCols<kAccelMisSize>(kAccelMisStart).lazyProduct(bm.transpose());
  p.middleCols<3>(kAtt.start) += p.middleCols<3>(kGyroBias.start).lazyProduct(b.transpose());

  // Process noise: white noise densities and bias random walks, integrated over the step.
  const EkfSettings& s = settings_;
  const auto add_noise = [&](StateBlock block, double density) {
    p.block<3, 3>(block.start, block.start).diagonal().array() += density * density * dt_s;
  };
  add_noise(kVel, s.accel_noise_mps2_sqrt_hz);
  add_noise(kAtt, s.gyro_noise_radps_sqrt_hz);
  add_noise(kGyroBias, s.gyro_bias_walk_radps2_sqrt_hz);
  add_noise(kAccelBias, s.accel_bias_walk_mps3_sqrt_hz);
  // The in-place row and column passes round differently.
  mirror_lower_triangle(p);
}

UpdateResult ErrorStateEkf::update_zero_velocity(double noise_scale) {
  const double r = settings_.zupt_velocity_noise_mps * settings_.zupt_velocity_noise_mps * noise_scale;
  return fuse_block(kVel, -nav_.v_nav_mps, r, kZeroVelocityGateSq);
}

UpdateResult ErrorStateEkf::update_zero_angular_rate(const Eigen::Vector3d& gyro_raw_radps) {
  const double r = settings_.zaru_rate_noise_radps * settings_.zaru_rate_noise_radps;
  return fuse_block(kGyroBias, gyro_raw_radps - gyro_bias_radps_, r, kZeroRateGateSq);
}

UpdateResult ErrorStateEkf::fuse_block(StateBlock block, const Eigen::Vector3d& innovation,
                                       double noise_variance, double gate_sq) {
  // Measurement H selects one 3-block of the error state: H P H^T and P H^T are slices of P.
  Eigen::Matrix3d s = p_.block<3, 3>(block.start, block.start);
  s.diagonal().array() += noise_variance;
  const Eigen::Matrix3d s_inv = s.inverse();
  UpdateResult result;
  result.mahalanobis_sq = innovation.dot(s_inv * innovation);
  if (!(result.mahalanobis_sq < gate_sq)) {
    result.status = UpdateStatus::rejected_gate;
    return result;
  }
  const Eigen::Matrix<double, kStates, 3> p_ht = p_.middleCols<3>(block.start);  // P H^T
  const Eigen::Matrix<double, kStates, 3> k = p_ht * s_inv;
  inject(k * innovation);
  // P -= K H P = (P H^T) S^-1 (P H^T)^T is symmetric: compute the lower triangle only (half
  // the work) and mirror it, so P stays exactly symmetric instead of drifting by rounding.
  p_.triangularView<Eigen::Lower>() -= k.lazyProduct(p_ht.transpose());
  mirror_lower_triangle(p_);
  return result;
}

void ErrorStateEkf::inject(const Eigen::Matrix<double, kStates, 1>& dx) {
  nav_.p_nav_m += dx.segment<3>(kPos.start);
  nav_.v_nav_mps += dx.segment<3>(kVel.start);
  nav_.q_nav_from_body =
      (quat_exp(dx.segment<3>(kAtt.start)) * nav_.q_nav_from_body).normalized();
  gyro_bias_radps_ += dx.segment<3>(kGyroBias.start);
  accel_bias_mps2_ += dx.segment<3>(kAccelBias.start);
  accel_mis_rad_ += dx.segment<kAccelMisSize>(kAccelMisStart);
}

}  // namespace pdr::detail
