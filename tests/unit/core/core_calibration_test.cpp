// Stationary calibration: the paper's 1-s gyro mean, gated so that motion never becomes a bias.
#include <gtest/gtest.h>

#include <cmath>

#include "calibration.h"
#include "pdr/sim/foot_walk.h"

namespace pdr::detail {
namespace {

ImuSample still_sample(std::int64_t t_us, const Vec3& gyro_bias, double noise_phase) {
  ImuSample s;
  s.t_us = t_us;
  // Tilted sensor at rest: gravity seen along (0.1, -0.2, ~0.97) g, plus a small deterministic
  // "noise" so that the window has a spread.
  s.accel_mps2 = {0.981 + 0.01 * std::sin(noise_phase), -1.962, 9.561};
  s.gyro_radps = {gyro_bias.x + 0.001 * std::cos(noise_phase), gyro_bias.y, gyro_bias.z};
  return s;
}

TEST(StationaryCalibration, StillWindowGivesTheMeanGyroAsBiasAndTheTiltFromGravity) {
  // GIVEN 2 s of a still, tilted sensor at 100 Hz with a gyro bias
  CalibrationSettings settings;
  StationaryCalibration cal(settings);
  const Vec3 bias{0.01, -0.02, 0.005};
  bool done = false;
  int samples_used = 0;
  for (int k = 0; k < 200 && !done; ++k) {
    done = cal.update(still_sample(k * 10'000, bias, k));
    ++samples_used;
  }
  // THEN it finishes after about one second with the bias, gravity and attitude of the window
  ASSERT_TRUE(done);
  const CalibrationResult& r = cal.result();
  EXPECT_EQ(r.status, CalibrationStatus::calibrated);
  EXPECT_NEAR(samples_used, 101, 1);
  EXPECT_NEAR(r.gyro_bias_radps.x, bias.x, 2e-4);
  EXPECT_NEAR(r.gyro_bias_radps.y, bias.y, 1e-12);
  EXPECT_NEAR(r.gyro_bias_radps.z, bias.z, 1e-12);
  EXPECT_NEAR(r.gravity_mps2, std::sqrt(0.981 * 0.981 + 1.962 * 1.962 + 9.561 * 9.561), 1e-3);
  EXPECT_NEAR(r.sample_rate_hz, 100.0, 1e-9);
  EXPECT_GT(r.gyro_noise_radps, 0.0);
  EXPECT_LT(r.gyro_noise_radps, 0.001);
  EXPECT_NEAR(r.roll_rad, std::atan2(-1.962, 9.561), 1e-3);
  EXPECT_NEAR(r.pitch_rad, std::atan2(-0.981, std::hypot(1.962, 9.561)), 1e-3);
}

TEST(StationaryCalibration, FidgetingFootNeverBecomesABias) {
  // GIVEN a simulated walk whose foot wobbles during its first 2.5 s, then walks
  sim::FootWalkSettings walk;
  walk.still_start_s = 3.0;
  walk.start_fidget_s = 2.5;
  walk.imu = sim::ImuErrorModel{};
  walk.imu.gyro_bias_radps = {0.0, 0.0, 0.004};
  const sim::FootWalk w = sim::simulate_foot_walk(walk);
  StationaryCalibration cal(CalibrationSettings{});
  std::size_t k = 0;
  while (k < w.samples.size() && !cal.update(w.samples[k])) ++k;
  // THEN the bias is taken only from a window after the wobble, or not at all
  ASSERT_TRUE(cal.finished());
  const CalibrationResult& r = cal.result();
  if (r.status == CalibrationStatus::calibrated) {
    EXPECT_GE(r.window_start_us, static_cast<std::int64_t>(2.5e6)) << "window overlaps the wobble";
    EXPECT_NEAR(r.gyro_bias_radps.z, 0.004, 1e-6);
  } else {
    EXPECT_EQ(r.status, CalibrationStatus::no_still_window);
    EXPECT_EQ(r.gyro_bias_radps.z, 0.0);
  }
}

TEST(StationaryCalibration, WalkingBeforeAStillWindowReportsNoStillWindow) {
  // GIVEN a sensor that is still for only 0.3 s, then swings
  StationaryCalibration cal(CalibrationSettings{});
  bool done = false;
  int k = 0;
  for (; k < 30 && !done; ++k) done = cal.update(still_sample(k * 10'000, {0.01, 0, 0}, k));
  ImuSample swing = still_sample(k * 10'000, {0.01, 0, 0}, k);
  swing.gyro_radps = {0.0, 3.0, 0.0};
  done = done || cal.update(swing);
  // THEN tracking may start, without a bias, and the status says why
  ASSERT_TRUE(done);
  EXPECT_EQ(cal.result().status, CalibrationStatus::no_still_window);
  EXPECT_EQ(cal.result().gyro_bias_radps.x, 0.0);
}

TEST(StationaryCalibration, DisabledFindsTheAttitudeButNoBias) {
  CalibrationSettings settings;
  settings.enabled = false;
  StationaryCalibration cal(settings);
  bool done = false;
  for (int k = 0; k < 200 && !done; ++k) done = cal.update(still_sample(k * 10'000, {0.01, 0, 0}, k));
  ASSERT_TRUE(done);
  EXPECT_EQ(cal.result().status, CalibrationStatus::disabled);
  EXPECT_EQ(cal.result().gyro_bias_radps.x, 0.0);
  EXPECT_NEAR(cal.result().roll_rad, std::atan2(-1.962, 9.561), 1e-3);
}

TEST(StationaryCalibration, WobblingRotationIsNotStill) {
  // GIVEN a sensor turning at 0.05 rad/s with a 0.03 rad/s wobble (a foot settling): not a bias
  StationaryCalibration cal(CalibrationSettings{});
  bool done = false;
  for (int k = 0; k < 1400 && !done; ++k) {
    ImuSample s = still_sample(k * 10'000, {0, 0, 0}, k);
    s.gyro_radps.z = 0.05 + 0.03 * std::sin(k * 0.3);
    done = cal.update(s);
  }
  // THEN no window is accepted before the timeout
  EXPECT_FALSE(done);
  EXPECT_EQ(cal.result().status, CalibrationStatus::waiting);
}

TEST(StationaryCalibration, AFootRollingBeforeItsFirstStepStartsFromTheAttitudeAtTheLeadIn) {
  // GIVEN a sensor rolling about x at 0.08 rad/s for 1.5 s (too much spread to be still), gravity
  // seen turning with it, then a swing
  constexpr double kRateRadps = 0.08;
  constexpr double kGravityMps2 = 9.81;
  StationaryCalibration cal(CalibrationSettings{});
  bool done = false;
  int k = 0;
  std::int64_t last_t_us = 0;
  for (; k <= 150 && !done; ++k) {
    ImuSample s;
    s.t_us = k * 10'000;
    const double roll_rad = kRateRadps * seconds_from_us(s.t_us);
    s.accel_mps2 = {0.0, kGravityMps2 * std::sin(roll_rad), kGravityMps2 * std::cos(roll_rad)};
    s.gyro_radps = {kRateRadps, 0.0, 0.0};
    done = cal.update(s);
    last_t_us = s.t_us;
  }
  ASSERT_FALSE(done);
  ImuSample swing;
  swing.t_us = last_t_us + 10'000;
  swing.accel_mps2 = {0.0, 0.0, kGravityMps2};
  swing.gyro_radps = {0.0, 3.0, 0.0};
  ASSERT_TRUE(cal.update(swing));
  // THEN tracking starts motion_lookback_s (0.2 s) before the swing, the samples from there on
  // are the lead-in, and the initial roll is the one at its first sample (0.10 rad), not the
  // window's mean (0.08 rad, 0.3 s earlier); gravity keeps its magnitude
  const CalibrationResult& r = cal.result();
  EXPECT_EQ(r.status, CalibrationStatus::no_still_window);
  const std::vector<ImuSample>& lead_in = cal.lead_in();
  ASSERT_FALSE(lead_in.empty());
  EXPECT_EQ(lead_in.front().t_us, swing.t_us - 200'000);
  EXPECT_EQ(lead_in.back().t_us, last_t_us);
  EXPECT_NEAR(r.roll_rad, kRateRadps * seconds_from_us(lead_in.front().t_us), 1e-6);
  EXPECT_NEAR(r.gravity_mps2, kGravityMps2, 1e-6);
}

TEST(StationaryCalibration, WalkingAfterTwoSamplesLeadsInFromTheFirst) {
  // GIVEN walking on the third sample, long before the 0.2-s lookback has samples to reach back
  StationaryCalibration cal(CalibrationSettings{});
  ASSERT_FALSE(cal.update(still_sample(0, {0.01, 0, 0}, 0)));
  ASSERT_FALSE(cal.update(still_sample(10'000, {0.01, 0, 0}, 1)));
  ImuSample swing = still_sample(20'000, {0.01, 0, 0}, 2);
  swing.gyro_radps = {0.0, 3.0, 0.0};
  ASSERT_TRUE(cal.update(swing));
  // THEN tracking starts at the first sample, with both samples as the lead-in
  ASSERT_EQ(cal.lead_in().size(), 2u);
  EXPECT_EQ(cal.lead_in().front().t_us, 0);
  EXPECT_EQ(cal.result().status, CalibrationStatus::no_still_window);
}

TEST(StationaryCalibration, AStillWindowOrNoLookbackHasNoLeadIn) {
  // GIVEN a still second, and separately the rolling foot of the test above with no lookback
  StationaryCalibration still(CalibrationSettings{});
  bool done = false;
  for (int k = 0; k < 200 && !done; ++k) done = still.update(still_sample(k * 10'000, {0.01, 0, 0}, k));
  ASSERT_TRUE(done);
  CalibrationSettings no_lookback;
  no_lookback.motion_lookback_s = 0.0;
  StationaryCalibration walking(no_lookback);
  for (int k = 0; k < 30; ++k) walking.update(still_sample(k * 10'000, {0.01, 0, 0}, k));
  ImuSample swing = still_sample(30 * 10'000, {0.01, 0, 0}, 30);
  swing.gyro_radps = {0.0, 3.0, 0.0};
  ASSERT_TRUE(walking.update(swing));
  // THEN tracking starts where the calibration ended, as before the lead-in existed
  EXPECT_EQ(still.result().status, CalibrationStatus::calibrated);
  EXPECT_TRUE(still.lead_in().empty());
  EXPECT_EQ(walking.result().status, CalibrationStatus::no_still_window);
  EXPECT_TRUE(walking.lead_in().empty());
}

}  // namespace
}  // namespace pdr::detail
