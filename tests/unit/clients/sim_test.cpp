// The foot-walk simulator: its signals must integrate back to its own truth, and its error
// model must do exactly what the settings say.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <sstream>

#include "pdr/proto/recording_csv.h"
#include "pdr/sim/cli.h"
#include "pdr/sim/foot_walk.h"

namespace {

using pdr::sim::FootWalk;
using pdr::sim::FootWalkSettings;

Eigen::Vector3d eig(const pdr::Vec3& v) { return {v.x, v.y, v.z}; }
Eigen::Quaterniond eig(const pdr::Quat& q) { return {q.w, q.x, q.y, q.z}; }

FootWalkSettings ideal_settings(double rate_hz = 100.0) {
  FootWalkSettings s;
  s.rate_hz = rate_hz;
  s.imu = {};
  return s;
}

std::size_t index_at(const FootWalk& walk, double t_s) {
  return static_cast<std::size_t>(
      std::lround(t_s * static_cast<double>(walk.samples.size() - 1) / walk.duration_s));
}

// Reference strapdown: exact exponential map of the mean body rate, trapezoid for velocity and
// position; optionally velocity reset to zero at truth stance (an ideal ZUPT).
struct Strapdown {
  Eigen::Quaterniond q_nav_from_body;
  Eigen::Vector3d v_nav_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_nav_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
  double gravity_mps2 = 9.81;

  void step(const pdr::ImuSample& a, const pdr::ImuSample& b) {
    const double dt_s = pdr::seconds_from_us(b.t_us - a.t_us);
    const Eigen::Vector3d g_nav(0.0, 0.0, -gravity_mps2);
    const Eigen::Vector3d a0 = q_nav_from_body * eig(a.accel_mps2) + g_nav;
    const Eigen::Vector3d w = 0.5 * (eig(a.gyro_radps) + eig(b.gyro_radps)) - gyro_bias_radps;
    const double angle = w.norm() * dt_s;
    if (angle > 0.0) q_nav_from_body = q_nav_from_body * Eigen::AngleAxisd(angle, w.normalized());
    const Eigen::Vector3d a1 = q_nav_from_body * eig(b.accel_mps2) + g_nav;
    const Eigen::Vector3d v0 = v_nav_mps;
    v_nav_mps += 0.5 * (a0 + a1) * dt_s;
    p_nav_m += 0.5 * (v0 + v_nav_mps) * dt_s;
  }
};

Strapdown start_from_truth(const FootWalk& walk, std::size_t k, double gravity_mps2) {
  Strapdown nav;
  nav.q_nav_from_body = eig(walk.q_nav_from_body[k]);
  nav.v_nav_mps = eig(walk.v_nav_mps[k]);
  nav.p_nav_m = eig(walk.p_nav_m[k]);
  nav.gravity_mps2 = gravity_mps2;
  return nav;
}

// Integrates samples [begin, end] and returns the position error against truth at end.
double position_error_m(const FootWalk& walk, const std::vector<pdr::ImuSample>& samples,
                        std::size_t begin, std::size_t end, bool zupt, Strapdown nav) {
  for (std::size_t k = begin; k < end; ++k) {
    nav.step(samples[k], samples[k + 1]);
    if (zupt && walk.stance[k + 1]) nav.v_nav_mps.setZero();
  }
  return (nav.p_nav_m - eig(walk.p_nav_m[end])).norm();
}

double first_stride_error_m(double rate_hz) {
  const FootWalkSettings s = ideal_settings(rate_hz);
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  const std::size_t begin = index_at(walk, s.still_start_s - 0.1);
  const std::size_t end = index_at(walk, s.still_start_s + s.swing_s + 0.2);
  return position_error_m(walk, walk.samples, begin, end, false,
                          start_from_truth(walk, begin, s.gravity_mps2));
}

TEST(SimFootWalk, OneStrideIntegratesBackToTruth) {
  // GIVEN a noise-free walk WHEN the first stride is integrated from the truth state
  const double error_100hz_m = first_stride_error_m(100.0);
  const double error_1khz_m = first_stride_error_m(1000.0);
  // THEN the position matches the truth within discretisation error, shrinking with rate
  // (measured: 1.8 mm at 100 Hz, 18 um at 1 kHz: second order, as the integrator)
  EXPECT_LT(error_100hz_m, 0.01) << "100 Hz error " << error_100hz_m;
  EXPECT_LT(error_1khz_m, 1e-4) << "1 kHz error " << error_1khz_m;
  EXPECT_LT(error_1khz_m, error_100hz_m / 50.0);
}

double whole_walk_zupt_error_m(double rate_hz) {
  const FootWalkSettings s = ideal_settings(rate_hz);
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  return position_error_m(walk, walk.samples, 0, walk.samples.size() - 1, true,
                          start_from_truth(walk, 0, s.gravity_mps2));
}

TEST(SimFootWalk, WholeWalkWithIdealZuptEndsAtTruth) {
  // GIVEN a noise-free walk with the turn WHEN integrated with velocity reset at truth stance
  const double error_100hz_m = whole_walk_zupt_error_m(100.0);
  const double error_1khz_m = whole_walk_zupt_error_m(1000.0);
  // THEN the 100-m walk closes on the truth end: 75 strides of ~2 mm discretisation at 100 Hz
  EXPECT_LT(error_100hz_m, 0.2) << "100 Hz end error " << error_100hz_m << " m";
  EXPECT_LT(error_1khz_m, 0.005) << "1 kHz end error " << error_1khz_m << " m";
}

TEST(SimFootWalk, TruthVelocityIsTheDerivativeOfTruthPosition) {
  const FootWalk walk = pdr::sim::simulate_foot_walk(ideal_settings(1000.0));
  double worst_mps = 0.0;
  for (std::size_t k = 1; k + 1 < walk.samples.size(); ++k) {
    const Eigen::Vector3d numeric = (eig(walk.p_nav_m[k + 1]) - eig(walk.p_nav_m[k - 1])) / 2e-3;
    worst_mps = std::max(worst_mps, (numeric - eig(walk.v_nav_mps[k])).norm());
  }
  EXPECT_LT(worst_mps, 1e-3) << "worst velocity mismatch " << worst_mps;
}

TEST(SimFootWalk, StanceReadsGravityAndNoRotation) {
  const FootWalkSettings s = ideal_settings();
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  std::size_t stance_samples = 0;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    if (!walk.stance[k]) continue;
    ++stance_samples;
    ASSERT_NEAR(eig(walk.samples[k].accel_mps2).norm(), s.gravity_mps2, 1e-9) << "sample " << k;
    ASSERT_LT(eig(walk.samples[k].gyro_radps).norm(), 1e-9) << "sample " << k;
    ASSERT_LT(eig(walk.v_nav_mps[k]).norm(), 1e-12) << "sample " << k;
  }
  EXPECT_GT(stance_samples, walk.samples.size() / 3);
}

TEST(SimFootWalk, SwingsMoveLiftAndPitchTheFoot) {
  const FootWalkSettings s = ideal_settings();
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  double peak_z_m = 0.0;
  double peak_rate_radps = 0.0;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    peak_z_m = std::max(peak_z_m, walk.p_nav_m[k].z);
    peak_rate_radps = std::max(peak_rate_radps, eig(walk.samples[k].gyro_radps).norm());
  }
  EXPECT_NEAR(peak_z_m, s.lift_m, 3e-3);  // 100 Hz samples straddle the peak
  EXPECT_GT(peak_rate_radps, 3.0) << "heel-off and toe-down should rotate the foot fast";
}

TEST(SimFootWalk, PaperPathIsFiftyMetresOutAndBack) {
  const FootWalk walk = pdr::sim::simulate_foot_walk();
  double farthest_x_m = 0.0;
  for (const pdr::Vec3& p : walk.p_nav_m) farthest_x_m = std::max(farthest_x_m, p.x);
  const Eigen::Vector3d end = eig(walk.p_nav_m.back());
  EXPECT_NEAR(walk.path_length_m, 100.0, 1e-9);
  EXPECT_NEAR(farthest_x_m, 50.0, 1e-9);
  EXPECT_LT(end.norm(), 0.1) << "end " << end.transpose();
  EXPECT_EQ(walk.step_count, 36u + 3u + 36u);
  EXPECT_EQ(walk.steps.size(), walk.step_count);
  EXPECT_TRUE(walk.stance.front());
  EXPECT_TRUE(walk.stance.back());
  EXPECT_EQ(walk.samples.size(), walk.p_nav_m.size());
  EXPECT_EQ(walk.samples[1].t_us, 10'000);
}

TEST(SimFootWalk, StartAttitudeIsTiltedWithHeadingAlongNavX) {
  const FootWalkSettings s = ideal_settings();
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  const Eigen::Vector3d f = eig(walk.samples.front().accel_mps2);
  // Roll and pitch from gravity, the way an estimator initialises them.
  EXPECT_NEAR(std::atan2(f.y(), f.z()), s.mount_roll_rad, 1e-12);
  EXPECT_NEAR(std::atan2(-f.x(), std::hypot(f.y(), f.z())), s.mount_pitch_rad, 1e-12);
  const Eigen::Vector3d x_body_in_nav =
      eig(walk.q_nav_from_body.front()) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(x_body_in_nav.y(), 0.0, 1e-15);
  EXPECT_GT(x_body_in_nav.x(), 0.0);
}

TEST(SimErrors, GyroReadsItsBiasDuringStance) {
  FootWalkSettings s = ideal_settings();
  s.imu.gyro_bias_radps = {0.001, -0.002, 0.0087};
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    if (!walk.stance[k]) continue;
    const Eigen::Vector3d gyro = eig(walk.samples[k].gyro_radps);
    ASSERT_LT((gyro - eig(s.imu.gyro_bias_radps)).norm(), 1e-9) << "sample " << k;
  }
}

TEST(SimErrors, BiasWalkDriftsAndTheTruthBiasFollowsIt) {
  FootWalkSettings s = ideal_settings();
  s.imu.gyro_bias_walk_radps_sqrt_s = 1e-3;
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  const double drift_radps =
      (eig(walk.gyro_bias_radps.back()) - eig(walk.gyro_bias_radps.front())).norm();
  // Expected size: 1e-3 * sqrt(80 s * 3 axes) ~ 0.015 rad/s.
  EXPECT_GT(drift_radps, 2e-3);
  EXPECT_LT(drift_radps, 0.06);
  const std::size_t k = walk.samples.size() - 1;  // still end
  EXPECT_LT((eig(walk.samples[k].gyro_radps) - eig(walk.gyro_bias_radps[k])).norm(), 1e-12);
}

TEST(SimErrors, MisalignmentTiltsEachSensingAxisAsSpecified) {
  FootWalkSettings s = ideal_settings();
  s.imu.gyro_misalignment.z_toward_y_mrad = 3.0;
  s.imu.accel_misalignment.x_toward_z_mrad = -2.0;
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  const double gyro_norm = std::hypot(1.0, 3e-3);
  const double accel_norm = std::hypot(1.0, 2e-3);
  double worst = 0.0;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    const pdr::ImuSample& ideal = walk.ideal_samples[k];
    const pdr::ImuSample& measured = walk.samples[k];
    const double gz = (ideal.gyro_radps.z + 3e-3 * ideal.gyro_radps.y) / gyro_norm;
    const double ax = (ideal.accel_mps2.x - 2e-3 * ideal.accel_mps2.z) / accel_norm;
    worst =
        std::max({worst, std::abs(measured.gyro_radps.z - gz), std::abs(measured.accel_mps2.x - ax),
                  std::abs(measured.gyro_radps.x - ideal.gyro_radps.x),
                  std::abs(measured.accel_mps2.z - ideal.accel_mps2.z)});
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(std::abs(walk.samples[330].gyro_radps.z - walk.ideal_samples[330].gyro_radps.z), 1e-4)
      << "the swing's pitch rate should leak into z";
}

TEST(SimErrors, NoiseHasTheRequestedStandardDeviation) {
  FootWalkSettings s = ideal_settings();
  s.imu.gyro_noise_radps = 0.01;
  s.imu.accel_noise_mps2 = 0.05;
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  double gyro_sq = 0.0;
  double accel_sq = 0.0;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    gyro_sq +=
        (eig(walk.samples[k].gyro_radps) - eig(walk.ideal_samples[k].gyro_radps)).squaredNorm();
    accel_sq +=
        (eig(walk.samples[k].accel_mps2) - eig(walk.ideal_samples[k].accel_mps2)).squaredNorm();
  }
  const double n = 3.0 * static_cast<double>(walk.samples.size());
  EXPECT_NEAR(std::sqrt(gyro_sq / n), 0.01, 0.0005);
  EXPECT_NEAR(std::sqrt(accel_sq / n), 0.05, 0.0025);
}

TEST(SimErrors, SameSeedSameSignalsOtherSeedOtherNoise) {
  FootWalkSettings s;
  s.leg_m = 5.0;
  const FootWalk a = pdr::sim::simulate_foot_walk(s);
  const FootWalk b = pdr::sim::simulate_foot_walk(s);
  s.seed = 2;
  const FootWalk c = pdr::sim::simulate_foot_walk(s);
  ASSERT_EQ(a.samples.size(), c.samples.size());
  EXPECT_EQ(a.samples[100].gyro_radps.x, b.samples[100].gyro_radps.x);
  std::size_t identical = 0;
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    EXPECT_EQ(a.samples[k].accel_mps2.z, b.samples[k].accel_mps2.z);
    identical += a.samples[k].accel_mps2.z == c.samples[k].accel_mps2.z ? 1 : 0;
  }
  EXPECT_EQ(identical, 0u);
}

TEST(SimErrors, GyroBiasBendsTheTrackAndRemovingItStraightensIt) {
  // GIVEN the paper's gyro bias only, integrated with an ideal ZUPT
  FootWalkSettings s = ideal_settings();
  s.imu.gyro_bias_radps = pdr::sim::paper_imu_errors().gyro_bias_radps;
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  const std::size_t last = walk.samples.size() - 1;
  Strapdown nav = start_from_truth(walk, 0, s.gravity_mps2);
  const double before_m = position_error_m(walk, walk.samples, 0, last, true, nav);
  nav.gyro_bias_radps = eig(s.imu.gyro_bias_radps);
  const double after_m = position_error_m(walk, walk.samples, 0, last, true, nav);
  // THEN uncorrected the loop misses by metres (the paper: 8 m); corrected, only the 100-Hz
  // discretisation of the ideal walk remains
  EXPECT_GT(before_m, 5.0) << "before " << before_m << " m, after " << after_m << " m";
  EXPECT_LT(after_m, 0.2) << "before " << before_m << " m, after " << after_m << " m";
}

TEST(SimScenario, StopsAddStillTimeMidWalk) {
  FootWalkSettings s = ideal_settings();
  const double plain_s = pdr::sim::simulate_foot_walk(s).duration_s;
  s.stop_count = 2;
  s.stop_s = 2.5;
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  EXPECT_NEAR(walk.duration_s, plain_s + 5.0, 1e-9);
  std::size_t longest_run = 0;
  std::size_t run = 0;
  for (std::size_t k = index_at(walk, 10.0); k < index_at(walk, 70.0); ++k) {
    run = walk.stance[k] ? run + 1 : 0;
    longest_run = std::max(longest_run, run);
  }
  EXPECT_GE(longest_run, 250u) << "a 2.5-s stop should be one still run";
}

TEST(SimScenario, FidgetMovesTheFootDuringTheStillStart) {
  FootWalkSettings s = ideal_settings();
  s.start_fidget_s = 1.0;
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  EXPECT_FALSE(walk.stance[index_at(walk, 0.5)]);
  EXPECT_TRUE(walk.stance[index_at(walk, 1.5)]);
  EXPECT_GT(eig(walk.samples[index_at(walk, 0.3)].gyro_radps).norm(), 0.05);
  EXPECT_LT(eig(walk.p_nav_m[index_at(walk, 0.5)]).norm(), 1e-12) << "wobble is in place";
}

TEST(SimScenario, SettingsOutOfRangeThrow) {
  FootWalkSettings s;
  s.rate_hz = 0.0;
  EXPECT_THROW(pdr::sim::simulate_foot_walk(s), std::invalid_argument);
  s = {};
  s.stop_after_strides = {0};
  EXPECT_THROW(pdr::sim::simulate_foot_walk(s), std::invalid_argument);
  s = {};
  s.start_fidget_s = s.still_start_s;
  EXPECT_THROW(pdr::sim::simulate_foot_walk(s), std::invalid_argument);
}

TEST(SimCli, ParsesOptionsWithUnits) {
  const auto o = pdr::sim::parse_sim_arguments({"--rate", "200", "--gyro-bias-deg-s=0,0,0.5",
                                                "--stops", "3", "--misalignment-mrad", "2",
                                                "--seed", "42", "--output", "x.csv"});
  EXPECT_EQ(o.settings.rate_hz, 200.0);
  EXPECT_NEAR(o.settings.imu.gyro_bias_radps.z, 0.5 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_EQ(o.settings.stop_count, 3);
  EXPECT_EQ(o.settings.imu.accel_misalignment.z_toward_y_mrad, 2.0);
  EXPECT_EQ(o.settings.seed, 42u);
  EXPECT_EQ(o.output_path, "x.csv");
  const auto ideal = pdr::sim::parse_sim_arguments({"--gyro-noise", "0.01", "--ideal"});
  EXPECT_EQ(ideal.settings.imu.gyro_noise_radps, 0.01);
  EXPECT_EQ(ideal.settings.imu.gyro_bias_radps.z, 0.0);
  EXPECT_THROW(pdr::sim::parse_sim_arguments({"--rate", "fast"}), std::invalid_argument);
  EXPECT_THROW(pdr::sim::parse_sim_arguments({"--nope"}), std::invalid_argument);
  EXPECT_THROW(pdr::sim::parse_sim_arguments({"--rate"}), std::invalid_argument);
}

TEST(SimCli, WritesARecordingThatReadsBackWithTruth) {
  std::ostringstream out;
  std::ostringstream err;
  ASSERT_EQ(pdr::sim::run_sim_cli({"--leg-m", "5"}, out, err), 0) << err.str();
  std::istringstream in(out.str());
  const pdr::proto::Recording recording = pdr::proto::read_recording_csv(in);
  FootWalkSettings s;
  s.leg_m = 5.0;
  const FootWalk walk = pdr::sim::simulate_foot_walk(s);
  ASSERT_EQ(recording.samples.size(), walk.samples.size());
  ASSERT_EQ(recording.truth_p_m.size(), walk.samples.size());
  EXPECT_EQ(recording.samples[321].gyro_radps.y, walk.samples[321].gyro_radps.y);
  EXPECT_EQ(recording.truth_p_m[321].x, walk.p_nav_m[321].x);
  EXPECT_NE(err.str().find("path 10.00 m"), std::string::npos) << err.str();
  std::ostringstream bad_err;
  EXPECT_EQ(pdr::sim::run_sim_cli({"--stride-m", "-1"}, out, bad_err), 2);
  EXPECT_NE(bad_err.str().find("stride_m"), std::string::npos) << bad_err.str();
}

}  // namespace
