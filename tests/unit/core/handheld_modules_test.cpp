// Modules of the hand-held estimator on signals with known answers: the sample clock on batched
// timestamps, the step detector at phone rates, Weinberg's length, and the attitude filter's
// tilt correction and magnetometer gate.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "attitude_filter.h"
#include "sample_clock.h"
#include "step_detector.h"

namespace pdr::detail {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kGravityMps2 = 9.81;

// Sample k of a stream at rate_hz, delivered in batches of `batch` sharing one millisecond.
std::int64_t batched_t_us(std::int64_t k, double rate_hz, std::int64_t batch) {
  const std::int64_t first = k - k % batch;
  const std::int64_t t_us = std::llround(static_cast<double>(first) * 1e6 / rate_hz);
  return t_us / 1000 * 1000;
}

TEST(SampleClock, BatchedTimestampsGiveTheSensorPeriod) {
  // GIVEN an 87 Hz stream delivered 4 samples at a time on a millisecond clock
  SampleClock clock(0.0, 0.5);
  double dt_sum_s = 0.0;
  const int count = 870;
  for (int k = 0; k < count; ++k) dt_sum_s += clock.update(batched_t_us(k, 87.0, 4)).dt_s;
  // THEN the learnt period is the sensor's and the samples advance time by about 10 s
  EXPECT_NEAR(clock.period_s(), 1.0 / 87.0, 0.01 / 87.0);
  EXPECT_NEAR(dt_sum_s, count / 87.0, 0.3);
}

TEST(SampleClock, PauseLongerThanTheGapIsReported) {
  SampleClock clock(0.01, 0.5);
  EXPECT_FALSE(clock.update(0).gap);
  EXPECT_FALSE(clock.update(10000).gap);
  const SampleClock::Tick tick = clock.update(10000 + 600000);
  EXPECT_TRUE(tick.gap);
  EXPECT_EQ(tick.dt_s, 0.0);
  EXPECT_NEAR(clock.period_s(), 0.01, 1e-12) << "a pause does not change the period";
}

struct StepRun {
  int steps = 0;
  double mean_range_mps2 = 0.0;
};

// |f| = g + amplitude sin(2 pi cadence t) through the clock and the detector, as the tracker does.
StepRun run_detector(double rate_hz, std::int64_t batch, double amplitude_mps2, double cadence_hz,
                     double duration_s) {
  SampleClock clock(0.0, 0.5);
  StepDetector detector(StepDetectorSettings{}, kGravityMps2);
  StepRun run;
  const auto count = static_cast<std::int64_t>(duration_s * rate_hz);
  for (std::int64_t k = 0; k < count; ++k) {
    const double t_s = static_cast<double>(k) / rate_hz;  // the sensor's own, even time
    const std::int64_t t_us = batched_t_us(k, rate_hz, batch);
    const double dt_s = clock.update(t_us).dt_s;
    const double norm = kGravityMps2 + amplitude_mps2 * std::sin(2.0 * kPi * cadence_hz * t_s);
    if (const auto detection = detector.update(t_us, norm, dt_s)) {
      ++run.steps;
      run.mean_range_mps2 += detection->range_mps2;
    }
  }
  if (run.steps > 0) run.mean_range_mps2 /= run.steps;
  return run;
}

TEST(StepDetector, CountsEveryStepAtPhoneRatesWithBatchedTimes) {
  // GIVEN 20.2 s of walking at 1.8 steps/s (37 peaks, the last one unconfirmed at the end)
  for (const double rate_hz : {50.0, 87.0, 100.0}) {
    for (const std::int64_t batch : {1, 4}) {
      const StepRun run = run_detector(rate_hz, batch, 3.0, 1.8, 20.2);
      // THEN 36 steps, at every rate, batched or not
      EXPECT_EQ(run.steps, 36) << rate_hz << " Hz, batches of " << batch;
      // AND the range is the filtered peak-to-peak: 2 x 3 m/s^2 x |H(1.8 Hz)| of the 3-Hz filter
      const double gain = 1.0 / std::sqrt(1.0 + std::pow(1.8 / 3.0, 4.0));
      EXPECT_NEAR(run.mean_range_mps2, 6.0 * gain, 0.3) << rate_hz << " Hz, batch " << batch;
    }
  }
}

TEST(StepDetector, SwayBelowTheThresholdsIsNoStep) {
  // GIVEN a hand moving |f| by +-0.8 m/s^2 (under the 1 m/s^2 peak and valley thresholds)
  EXPECT_EQ(run_detector(100.0, 1, 0.8, 1.8, 20.0).steps, 0);
}

TEST(StepDetector, StandingStillIsNoStep) {
  EXPECT_EQ(run_detector(100.0, 4, 0.0, 1.8, 20.0).steps, 0);
}

TEST(WeinbergLength, FourthRootOfTheRangeTimesKAndDeviceScaleClamped) {
  StepLengthSettings s;
  s.weinberg_k = 0.5;
  EXPECT_NEAR(weinberg_step_length_m(s, 16.0), 1.0, 1e-12);  // 0.5 x 16^(1/4)
  s.device_scale = 1.1;
  EXPECT_NEAR(weinberg_step_length_m(s, 16.0), 1.1, 1e-12);
  EXPECT_EQ(weinberg_step_length_m(s, 0.0), s.min_length_m) << "a flat step is clamped up";
  EXPECT_EQ(weinberg_step_length_m(s, -5.0), s.min_length_m) << "negative range is no step";
  EXPECT_EQ(weinberg_step_length_m(s, 1e6), s.max_length_m) << "a knock is clamped down";
}

// --- attitude filter ---------------------------------------------------------------------------

const Eigen::Vector3d kFieldNavUT(24.0 * std::cos(0.4), 24.0 * std::sin(0.4), -41.6);  // dip 60

double yaw_rad(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x_nav = q * Eigen::Vector3d::UnitX();
  return std::atan2(x_nav.y(), x_nav.x());
}

double tilt_rad(const Eigen::Quaterniond& q) {
  return std::acos(std::clamp((q * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
}

TEST(AttitudeFilter, AccelerometerPullsTiltToGravityAndLeavesYaw) {
  // GIVEN a filter started 10 degrees off in roll, the phone lying still and level
  const Eigen::Quaterniond wrong(Eigen::AngleAxisd(10.0 * kPi / 180.0, Eigen::Vector3d::UnitX()));
  AttitudeFilter filter(AttitudeSettings{}, wrong, kGravityMps2);
  const Eigen::Vector3d still_mps2(0.0, 0.0, kGravityMps2);
  for (int k = 0; k < 2000; ++k) {  // 20 s at 100 Hz: 10 time constants
    filter.update(Eigen::Vector3d::Zero(), still_mps2, false, Eigen::Vector3d::Zero(), 0.01);
  }
  // THEN the tilt is gone and the heading did not move
  EXPECT_LT(tilt_rad(filter.q_nav_from_body()), 1e-3);
  EXPECT_NEAR(yaw_rad(filter.q_nav_from_body()), 0.0, 1e-9);
  EXPECT_EQ(filter.diagnostics().tilt_updates, 2000u);
}

TEST(AttitudeFilter, SpecificForceFarFromGravityIsNotUsedForTilt) {
  AttitudeFilter filter(AttitudeSettings{}, Eigen::Quaterniond::Identity(), kGravityMps2);
  filter.update(Eigen::Vector3d::Zero(), {5.0, 0.0, kGravityMps2 + 4.0}, false,
                Eigen::Vector3d::Zero(), 0.01);
  EXPECT_EQ(filter.diagnostics().tilt_rejected, 1u);
  EXPECT_LT(tilt_rad(filter.q_nav_from_body()), 1e-12);
}

struct MagRun {
  double yaw_error_rad = 0.0;
  AttitudeDiagnostics diagnostics;
};

// A level phone truly still (yaw 0) for 60 s, the magnetometer reading the clean field for the
// first 2 s (the 1-s reference is taken from it), then `field_after_reference`; from 2 s on a
// gyro bias of 0.01 rad/s about z is left in (58 s of it: 0.58 rad).
MagRun still_with_bias(bool has_mag, const Eigen::Vector3d& field_after_reference_uT) {
  AttitudeFilter filter(AttitudeSettings{}, Eigen::Quaterniond::Identity(), kGravityMps2);
  const Eigen::Vector3d gyro_radps(0.0, 0.0, 0.01);
  const Eigen::Vector3d still_mps2(0.0, 0.0, kGravityMps2);
  for (int k = 0; k < 6000; ++k) {
    // The field is fixed in navigation axes; the phone's true attitude is the identity.
    const bool start = k < 200;
    const Eigen::Vector3d mag_uT = start ? kFieldNavUT : field_after_reference_uT;
    filter.update(start ? Eigen::Vector3d::Zero() : gyro_radps, still_mps2, has_mag, mag_uT, 0.01);
  }
  return {std::abs(yaw_rad(filter.q_nav_from_body())), filter.diagnostics()};
}

TEST(AttitudeFilter, CleanFieldHoldsYawAgainstGyroBias) {
  const MagRun without = still_with_bias(false, kFieldNavUT);
  const MagRun with = still_with_bias(true, kFieldNavUT);
  // THEN without the field the bias turns the phone 0.58 rad; with it yaw settles at
  // bias x time constant (0.05 rad)
  EXPECT_NEAR(without.yaw_error_rad, 0.58, 0.005);
  EXPECT_LT(with.yaw_error_rad, 0.06);
  EXPECT_TRUE(with.diagnostics.mag_reference_ready);
  EXPECT_NEAR(with.diagnostics.mag_reference_uT, kFieldNavUT.norm(), 1e-9);
  EXPECT_NEAR(with.diagnostics.mag_reference_dip_rad, std::atan2(41.6, 24.0), 1e-9);
  EXPECT_EQ(with.diagnostics.mag_rejected, 0u);
}

TEST(AttitudeFilter, FieldWithMagnitudeOrDipOffIsRejected) {
  // GIVEN after the reference: the field 10 uT stronger (same direction), or as strong but
  // tipped 8 degrees in dip (over the 4-degree tolerance)
  const Eigen::Vector3d stronger_uT = kFieldNavUT * (1.0 + 10.0 / kFieldNavUT.norm());
  const Eigen::Vector3d axis = kFieldNavUT.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d tipped_uT = Eigen::AngleAxisd(8.0 * kPi / 180.0, axis) * kFieldNavUT;
  const MagRun without = still_with_bias(false, kFieldNavUT);
  for (const Eigen::Vector3d& field_uT : {stronger_uT, tipped_uT}) {
    const MagRun run = still_with_bias(true, field_uT);
    // THEN every such sample (from 2 s on) is rejected and the heading is exactly the gyro's
    EXPECT_EQ(run.diagnostics.mag_rejected, 5800u);
    EXPECT_LE(run.diagnostics.mag_accepted, 100u) << "only the clean field after the reference";
    EXPECT_NEAR(run.yaw_error_rad, without.yaw_error_rad, 1e-9);
  }
}

}  // namespace
}  // namespace pdr::detail
