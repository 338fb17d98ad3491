// Error-state EKF: the analytic transition matrix against numeric differences of the nominal
// propagation, the block-structured covariance product against the dense one, and the health
// of the covariance over a long run.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "error_state_ekf.h"
#include "rotation.h"

namespace pdr::detail {
namespace {

using ErrorVector = Eigen::Matrix<double, kStates, 1>;

// A full nominal state, so that a perturbation of any error-state component can be applied.
struct FullState {
  NavState nav;
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  AccelMisalignment mis = AccelMisalignment::Zero();
};

FullState propagated(FullState s, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
                     double dt_s) {
  const Eigen::Vector3d f_unbiased = accel - s.accel_bias;
  const Eigen::Vector3d f_body = f_unbiased - misalignment_jacobian(f_unbiased) * s.mis;
  propagate(s.nav, gyro - s.gyro_bias, f_body, dt_s, 9.81);
  return s;
}

FullState perturbed(FullState s, const ErrorVector& dx) {
  s.nav.p_nav_m += dx.segment<3>(kPos.start);
  s.nav.v_nav_mps += dx.segment<3>(kVel.start);
  s.nav.q_nav_from_body = quat_exp(dx.segment<3>(kAtt.start)) * s.nav.q_nav_from_body;
  s.gyro_bias += dx.segment<3>(kGyroBias.start);
  s.accel_bias += dx.segment<3>(kAccelBias.start);
  s.mis += dx.segment<kAccelMisSize>(kAccelMisStart);
  return s;
}

ErrorVector difference(const FullState& a, const FullState& b) {
  ErrorVector d;
  d.segment<3>(kPos.start) = a.nav.p_nav_m - b.nav.p_nav_m;
  d.segment<3>(kVel.start) = a.nav.v_nav_mps - b.nav.v_nav_mps;
  const Eigen::AngleAxisd aa(a.nav.q_nav_from_body * b.nav.q_nav_from_body.inverse());
  d.segment<3>(kAtt.start) = aa.angle() * aa.axis();
  d.segment<3>(kGyroBias.start) = a.gyro_bias - b.gyro_bias;
  d.segment<3>(kAccelBias.start) = a.accel_bias - b.accel_bias;
  d.segment<kAccelMisSize>(kAccelMisStart) = a.mis - b.mis;
  return d;
}

FullState example_state() {
  FullState s;
  s.nav.q_nav_from_body = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  s.nav.v_nav_mps << 0.3, -0.2, 0.1;
  s.gyro_bias << 0.01, -0.02, 0.03;
  s.accel_bias << 0.1, 0.2, -0.1;
  s.mis << 0.002, -0.001, 0.003, 0.0, -0.002, 0.001;
  return s;
}

TEST(ErrorStateEkf, TransitionMatrixMatchesNumericDifferences) {
  // GIVEN a nominal state in motion and one IMU step at 100 Hz
  const FullState s = example_state();
  const Eigen::Vector3d gyro(0.5, -1.0, 2.0);
  const Eigen::Vector3d accel(1.0, 2.0, 9.0);
  const double dt_s = 0.01;
  const FullState next = propagated(s, gyro, accel, dt_s);
  StrapdownStep step;
  step.r_nav_from_body = s.nav.q_nav_from_body.toRotationMatrix();
  const Eigen::Vector3d f_unbiased = accel - s.accel_bias;
  const Eigen::Vector3d f_body = f_unbiased - misalignment_jacobian(f_unbiased) * s.mis;
  const Eigen::Vector3d rotation = (gyro - s.gyro_bias) * dt_s;
  step.f_nav_mps2 = step.r_nav_from_body * (f_body + 0.5 * rotation.cross(f_body));
  const Covariance phi = transition_matrix(step, f_body, dt_s);

  // WHEN each error component is perturbed and propagated
  Covariance numeric;
  constexpr double kEps = 1e-6;
  for (int i = 0; i < kStates; ++i) {
    const ErrorVector e = ErrorVector::Unit(i) * kEps;
    numeric.col(i) = difference(propagated(perturbed(s, e), gyro, accel, dt_s), next) / kEps;
  }

  // THEN the analytic first-order Jacobian agrees up to second-order terms in dt
  const double max_error = (numeric - phi).cwiseAbs().maxCoeff();
  EXPECT_LT(max_error, 2e-3) << "numeric - analytic:\n" << (numeric - phi);
  // and the first-order couplings themselves are far larger than that residual
  const double coupling = phi.block<3, 3>(kVel.start, kAtt.start).cwiseAbs().maxCoeff();
  EXPECT_GT(coupling, 0.05);
}

TEST(ErrorStateEkf, BlockPropagationEqualsDenseProduct) {
  // GIVEN a filter with a full covariance (built up by propagations and an update)
  EkfSettings settings;
  settings.accel_noise_mps2_sqrt_hz = 0.0;
  settings.gyro_noise_radps_sqrt_hz = 0.0;
  settings.accel_bias_walk_mps3_sqrt_hz = 0.0;
  settings.gyro_bias_walk_radps2_sqrt_hz = 0.0;
  const FullState s = example_state();
  ErrorStateEkf ekf(settings, s.nav, {s.gyro_bias, 0.01}, 9.81);
  const Eigen::Vector3d gyro(0.5, -1.0, 2.0);
  const Eigen::Vector3d accel(1.0, 2.0, 9.0);
  for (int i = 0; i < 20; ++i) ekf.propagate(gyro, accel, 0.01);
  ekf.update_zero_velocity();
  const Covariance before = ekf.covariance();
  const NavState nav = ekf.nav();

  // WHEN one more step is propagated with the block-structured product
  const Eigen::Vector3d f_unbiased = accel - ekf.accel_bias_mps2();
  const Eigen::Vector3d f_body =
      f_unbiased - misalignment_jacobian(f_unbiased) * ekf.accel_misalignment_rad();
  StrapdownStep step;
  step.r_nav_from_body = nav.q_nav_from_body.toRotationMatrix();
  const Eigen::Vector3d rotation = (gyro - ekf.gyro_bias_radps()) * 0.01;
  step.f_nav_mps2 = step.r_nav_from_body * (f_body + 0.5 * rotation.cross(f_body));
  ekf.propagate(gyro, accel, 0.01);

  // THEN it equals Phi P Phi^T computed densely
  const Covariance phi = transition_matrix(step, f_body, 0.01);
  const Covariance dense = phi * before * phi.transpose();
  EXPECT_LT((dense - ekf.covariance()).norm(), 1e-12 * dense.norm()) << "norm " << dense.norm();
}

TEST(ErrorStateEkf, CovarianceStaysSymmetricAndPositiveOverALongRun) {
  // GIVEN a filter alternating swings and stances for 100,000 samples
  EkfSettings settings;
  ErrorStateEkf ekf(settings, NavState{}, {Eigen::Vector3d::Zero(), 0.005}, 9.81);
  for (int i = 0; i < 100'000; ++i) {
    const double phase = (i % 100) / 100.0;
    const bool stance = phase < 0.35;
    const Eigen::Vector3d gyro = stance ? Eigen::Vector3d(0.001, -0.002, 0.0005)
                                        : Eigen::Vector3d(0.3, 4.0 * std::sin(6.28 * phase), 0.2);
    const Eigen::Vector3d accel = stance ? Eigen::Vector3d(0.0, 0.0, 9.81)
                                         : Eigen::Vector3d(5.0 * std::cos(6.28 * phase), 0.5, 12.0);
    ekf.propagate(gyro, accel, 0.01);
    if (stance) {
      ekf.update_zero_velocity();
      ekf.update_zero_angular_rate(gyro);
    }
  }
  // THEN P is symmetric, finite and positive definite
  const Covariance& p = ekf.covariance();
  ASSERT_TRUE(p.allFinite());
  EXPECT_EQ((p - p.transpose()).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::SelfAdjointEigenSolver<Covariance> eig(p);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << "eigenvalues " << eig.eigenvalues().transpose();
}

TEST(ErrorStateEkf, ZeroVelocityUpdateRemovesVelocityAndShrinksItsVariance) {
  // GIVEN a filter that drifted to a velocity during a swing
  ErrorStateEkf ekf(EkfSettings{}, NavState{}, {Eigen::Vector3d::Zero(), 0.005}, 9.81);
  for (int i = 0; i < 50; ++i) ekf.propagate(Eigen::Vector3d::Zero(), {0.5, 0.0, 9.81}, 0.01);
  const double speed_before = ekf.nav().v_nav_mps.norm();
  const double var_before = ekf.covariance()(kVel.start, kVel.start);
  // WHEN the foot is declared at rest
  const UpdateResult r = ekf.update_zero_velocity();
  // THEN the velocity is nearly zero and more certain
  EXPECT_EQ(r.status, UpdateStatus::accepted);
  EXPECT_GT(speed_before, 0.2);
  EXPECT_LT(ekf.nav().v_nav_mps.norm(), 0.05 * speed_before);
  EXPECT_LT(ekf.covariance()(kVel.start, kVel.start), 0.1 * var_before);
}

TEST(ErrorStateEkf, ZeroRateGateRefusesARealRotation) {
  // GIVEN a filter with a confident gyro bias
  ErrorStateEkf ekf(EkfSettings{}, NavState{}, {Eigen::Vector3d::Zero(), 0.001}, 9.81);
  // WHEN a "stance" sample still turns at 0.3 rad/s (a foot pivoting on the spot)
  const UpdateResult pivot = ekf.update_zero_angular_rate({0.0, 0.0, 0.3});
  // THEN the update is refused and the bias is unchanged; a bias-sized reading is accepted
  EXPECT_EQ(pivot.status, UpdateStatus::rejected_gate) << "d2 " << pivot.mahalanobis_sq;
  EXPECT_EQ(ekf.gyro_bias_radps().z(), 0.0);
  const UpdateResult bias = ekf.update_zero_angular_rate({0.0, 0.0, 0.002});
  EXPECT_EQ(bias.status, UpdateStatus::accepted);
  EXPECT_GT(ekf.gyro_bias_radps().z(), 0.0);
}

}  // namespace
}  // namespace pdr::detail
