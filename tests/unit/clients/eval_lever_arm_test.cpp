// pdr::eval::fit_lever_arm: the motion-capture marker's offset from the IMU, on trajectories
// built with a known offset.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "pdr/eval/evaluation.h"
#include "pdr/eval/metrics.h"

namespace {

using pdr::Quat;
using pdr::Vec3;
using pdr::eval::Alignment;
using pdr::eval::Trajectory;

Quat multiply(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

Quat about(double angle_rad, double x, double y, double z) {
  const double s = std::sin(0.5 * angle_rad);
  return {std::cos(0.5 * angle_rad), s * x, s * y, s * z};
}

// v rotated by q (q v q*).
Vec3 rotate(const Quat& q, const Vec3& v) {
  const Quat p = multiply(multiply(q, {0.0, v.x, v.y, v.z}), {q.w, -q.x, -q.y, -q.z});
  return {p.x, p.y, p.z};
}

// A walk whose foot turns and pitches: heading grows, pitch swings with each stride.
Trajectory walking_estimate() {
  Trajectory estimate;
  for (int i = 0; i <= 400; ++i) {
    const double t_s = 0.05 * i;
    const double yaw_rad = 0.15 * t_s;
    const double pitch_rad = 0.6 * std::sin(2.0 * 3.14159 * t_s);
    estimate.t_s.push_back(t_s);
    estimate.p_m.push_back({0.8 * t_s * std::cos(yaw_rad), 0.8 * t_s * std::sin(yaw_rad),
                            0.05 * std::sin(2.0 * 3.14159 * t_s)});
    estimate.q_nav_from_body.push_back(
        multiply(about(yaw_rad, 0, 0, 1), about(pitch_rad, 0, 1, 0)));
  }
  return estimate;
}

// truth = start + A (imu offset + (R(t) - R(t0)) lever): the marker seen in another frame,
// A = yaw after a mirror of y.
Trajectory marker_truth(const Trajectory& estimate, const Vec3& lever_body_m, double yaw_rad) {
  Trajectory truth;
  const Vec3 r0_lever = rotate(estimate.q_nav_from_body.front(), lever_body_m);
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  for (std::size_t i = 0; i < estimate.p_m.size(); ++i) {
    const Vec3 lever_nav = rotate(estimate.q_nav_from_body[i], lever_body_m);
    const Vec3 o{estimate.p_m[i].x - estimate.p_m[0].x + lever_nav.x - r0_lever.x,
                 -(estimate.p_m[i].y - estimate.p_m[0].y + lever_nav.y - r0_lever.y),
                 estimate.p_m[i].z - estimate.p_m[0].z + lever_nav.z - r0_lever.z};
    truth.t_s.push_back(estimate.t_s[i]);
    truth.p_m.push_back({5.0 + c * o.x - s * o.y, -2.0 + s * o.x + c * o.y, 1.0 + o.z});
  }
  return truth;
}

TEST(EvalLeverArm, RecoversAKnownMarkerOffsetAndTheHeading) {
  // GIVEN a truth that is the estimate's marker 3 cm forward, 4 cm aside and 1 cm down
  const Trajectory estimate = walking_estimate();
  const Vec3 lever_m{0.03, -0.04, -0.01};
  const Trajectory truth = marker_truth(estimate, lever_m, 1.1);
  // WHEN scored plainly and with the offset fitted
  const auto plain = pdr::eval::trajectory_error(estimate, truth);
  const auto fit = pdr::eval::fit_lever_arm(estimate, truth);
  // THEN the plain score sees the offset as error, the fit finds it and leaves nothing
  EXPECT_GT(plain.rmse_3d_m, 0.02);
  ASSERT_TRUE(fit.observable);
  EXPECT_NEAR(fit.lever_body_m.x, lever_m.x, 1e-6);
  EXPECT_NEAR(fit.lever_body_m.y, lever_m.y, 1e-6);
  EXPECT_NEAR(fit.lever_body_m.z, lever_m.z, 1e-6);
  EXPECT_EQ(fit.fit.alignment, Alignment::mirror);
  EXPECT_NEAR(fit.fit.yaw_rad, 1.1, 1e-6);
  EXPECT_LT(fit.rmse_3d_m, 1e-6);
  // and each half alone finds the same offset, which scores the other half as well
  EXPECT_NEAR(fit.lever_first_half_body_m.y, lever_m.y, 1e-6);
  EXPECT_NEAR(fit.lever_second_half_body_m.y, lever_m.y, 1e-6);
  EXPECT_LT(fit.held_out_rmse_3d_m, 1e-6);
  EXPECT_GT(fit.held_out_plain_rmse_3d_m, 0.02);
}

TEST(EvalLeverArm, AnOffsetThatIsNotThereIsNotFound) {
  // GIVEN a truth that is the IMU path itself plus a drift the offset cannot explain
  const Trajectory estimate = walking_estimate();
  Trajectory truth = marker_truth(estimate, {0, 0, 0}, 0.3);
  for (std::size_t i = 0; i < truth.p_m.size(); ++i) truth.p_m[i].z += 0.002 * truth.t_s[i];
  const auto fit = pdr::eval::fit_lever_arm(estimate, truth);
  // THEN the fitted offset stays small and the residual is the drift's, not zero
  ASSERT_TRUE(fit.observable);
  EXPECT_LT(std::hypot(fit.lever_body_m.x, fit.lever_body_m.y, fit.lever_body_m.z), 0.01);
  EXPECT_GT(fit.rmse_3d_m, 0.01);
}

TEST(EvalLeverArm, ConstantAttitudeLeavesTheOffsetUnobservable) {
  // GIVEN a sliding IMU that never turns: R(t) - R(t0) = 0, so no offset can move the marker
  Trajectory estimate = walking_estimate();
  for (Quat& q : estimate.q_nav_from_body) q = Quat{};
  const Trajectory truth = marker_truth(estimate, {0, 0, 0}, 0.0);
  const auto fit = pdr::eval::fit_lever_arm(estimate, truth);
  EXPECT_FALSE(fit.observable);
  EXPECT_EQ(fit.lever_body_m.x, 0.0);
  EXPECT_NEAR(fit.rmse_3d_m, pdr::eval::trajectory_error(estimate, truth).rmse_3d_m, 1e-12);
}

TEST(EvalLeverArm, NeedsAnAttitudePerPosition) {
  Trajectory estimate = walking_estimate();
  const Trajectory truth = marker_truth(estimate, {0, 0, 0}, 0.0);
  estimate.q_nav_from_body.pop_back();
  EXPECT_THROW(pdr::eval::fit_lever_arm(estimate, truth), std::invalid_argument);
  EXPECT_THROW(pdr::eval::fit_lever_arm(Trajectory{}, truth), std::invalid_argument);
}

TEST(EvalLeverArm, CalibratingSamplesTakeTheFirstTrackedAttitude) {
  // GIVEN a tilted IMU at rest for 3 s (the estimator calibrates over its first second and has
  // no attitude of its own until then)
  std::vector<pdr::ImuSample> samples;
  for (int i = 0; i <= 300; ++i)
    samples.push_back({i * 10'000, {2.0, 1.0, 9.55}, {0.001, -0.002, 0.0005}});
  // WHEN run as pdr-eval runs it
  const auto run = pdr::eval::run_estimator(samples, {pdr::Mode::ekf, true});
  // THEN every pose has an attitude, those of the calibration window the first tracked one: a
  // jump from the identity there would be a rotation that never happened
  const auto& q = run.trajectory.q_nav_from_body;
  ASSERT_EQ(q.size(), samples.size());
  ASSERT_EQ(run.calibration.status, pdr::CalibrationStatus::calibrated);
  const auto first_tracked = static_cast<std::size_t>(run.calibration.window_end_us / 10'000) + 1;
  ASSERT_LT(first_tracked, q.size());
  EXPECT_EQ(q.front().w, q[first_tracked].w);
  EXPECT_EQ(q.front().x, q[first_tracked].x);
  EXPECT_GT(std::abs(q.front().x) + std::abs(q.front().y), 0.05) << "tilted, not the identity";
}

}  // namespace
