// The whole estimator driven by the simulator: the paper's experiment, stops, rates, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pdr/core/estimator.h"
#include "pdr/sim/foot_walk.h"

namespace pdr {
namespace {

struct RunResult {
  double end_error_m = 0.0;  ///< horizontal distance between estimated and true end
  std::uint32_t steps = 0;
  CalibrationStatus calibration = CalibrationStatus::waiting;
};

RunResult run(const sim::FootWalk& walk, Mode mode, bool calibration) {
  EstimatorSettings settings;
  settings.mode = mode;
  settings.calibration.enabled = calibration;
  Estimator estimator(settings);
  Pose last;
  for (const ImuSample& s : walk.samples) last = estimator.update(s).pose;
  const Vec3& truth = walk.p_nav_m.back();
  return {std::hypot(last.p_nav_m.x - truth.x, last.p_nav_m.y - truth.y),
          estimator.diagnostics().steps, estimator.calibration().status};
}

TEST(Estimator, ReproducesThePapersBeforeAndAfterCalibrationInSeedMode) {
  // GIVEN the paper's experiment: 50 m out, turn, 50 m back at 100 Hz with a biased gyro
  const sim::FootWalk walk = sim::simulate_foot_walk();
  // WHEN the paper's pipeline runs without and with the stationary calibration
  const RunResult before = run(walk, Mode::seed, false);
  const RunResult after = run(walk, Mode::seed, true);
  // THEN (paper: 8.05 m before, 1.28 m after) the bias bends the uncorrected walk by metres and
  // the calibration removes most of it
  EXPECT_GT(before.end_error_m, 4.0);
  EXPECT_LT(after.end_error_m, 2.0);
  EXPECT_LT(after.end_error_m, 0.3 * before.end_error_m)
      << "before " << before.end_error_m << " m, after " << after.end_error_m << " m";
  EXPECT_EQ(after.calibration, CalibrationStatus::calibrated);
}

TEST(Estimator, FilterBeatsThePapersPipelineOnTheSameWalk) {
  const sim::FootWalk walk = sim::simulate_foot_walk();
  const RunResult seed = run(walk, Mode::seed, true);
  const RunResult ekf = run(walk, Mode::ekf, true);
  EXPECT_LT(ekf.end_error_m, 0.5) << "seed " << seed.end_error_m;
  EXPECT_LT(ekf.end_error_m, seed.end_error_m);
}

class EstimatorAtRate : public ::testing::TestWithParam<double> {};

TEST_P(EstimatorAtRate, WalkWithStopsCountsEveryStrideAndClosesTheLoop) {
  // GIVEN a walk with a still start and three stops, at this rate
  sim::FootWalkSettings settings;
  settings.rate_hz = GetParam();
  settings.stop_count = 3;
  const sim::FootWalk walk = sim::simulate_foot_walk(settings);
  // WHEN the filter tracks it
  const RunResult r = run(walk, Mode::ekf, true);
  // THEN every swing is one step (stops add none) and the loop closes to within 1 % of 100 m
  EXPECT_NEAR(static_cast<double>(r.steps), static_cast<double>(walk.step_count), 1.0);
  EXPECT_LT(r.end_error_m, 1.0) << "at " << GetParam() << " Hz";
}

INSTANTIATE_TEST_SUITE_P(Rates, EstimatorAtRate, ::testing::Values(100.0, 200.0, 400.0));

TEST(Estimator, AWalkThatStartsBeforeAStillWindowIsTrackedFromBeforeTheFirstHeelOff) {
  // GIVEN a foot that stands for only 0.5 s (no 1-s still window) before its first heel-off
  sim::FootWalkSettings settings;
  settings.still_start_s = 0.5;
  settings.leg_m = 10.0;
  const sim::FootWalk walk = sim::simulate_foot_walk(settings);
  // WHEN tracked with the default lead-in and with none (start at the first sample of motion)
  const auto end_error_m = [&](double lookback_s) {
    EstimatorSettings s;
    s.calibration.motion_lookback_s = lookback_s;
    Estimator estimator(s);
    Pose last;
    for (const ImuSample& sample : walk.samples) last = estimator.update(sample).pose;
    EXPECT_EQ(estimator.calibration().status, CalibrationStatus::no_still_window);
    const Vec3& truth = walk.p_nav_m.back();
    return std::hypot(last.p_nav_m.x - truth.x, last.p_nav_m.y - truth.y);
  };
  const double with_lead_in_m = end_error_m(EstimatorSettings{}.calibration.motion_lookback_s);
  const double without_m = end_error_m(0.0);
  // THEN the heel-off before the motion test is integrated: the whole walk is not shifted by it
  EXPECT_LT(with_lead_in_m, 0.5 * without_m) << with_lead_in_m << " m vs " << without_m << " m";
}

TEST(Estimator, IsDeterministic) {
  sim::FootWalkSettings settings;
  settings.leg_m = 10.0;
  const sim::FootWalk walk = sim::simulate_foot_walk(settings);
  Estimator a, b;
  for (const ImuSample& s : walk.samples) {
    const Pose pa = a.update(s).pose;
    const Pose pb = b.update(s).pose;
    ASSERT_EQ(pa.p_nav_m.x, pb.p_nav_m.x);
    ASSERT_EQ(pa.q_nav_from_body.w, pb.q_nav_from_body.w);
  }
}

TEST(Estimator, RejectsNonFiniteAndBackwardSamplesAndKeepsTracking) {
  sim::FootWalkSettings settings;
  settings.leg_m = 10.0;
  const sim::FootWalk walk = sim::simulate_foot_walk(settings);
  Estimator clean, dirty;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    clean.update(walk.samples[k]);
    dirty.update(walk.samples[k]);
    if (k % 500 == 250) {
      ImuSample nan = walk.samples[k];
      nan.t_us += 1;
      nan.gyro_radps.y = std::numeric_limits<double>::quiet_NaN();
      EXPECT_EQ(dirty.update(nan).status, SampleStatus::rejected_nonfinite);
      ImuSample old = walk.samples[k];
      old.t_us -= 5'000;
      EXPECT_EQ(dirty.update(old).status, SampleStatus::rejected_time_backwards);
    }
  }
  // THEN the rejected samples changed nothing
  const Pose a = clean.update(walk.samples.back()).pose;
  const Pose b = dirty.update(walk.samples.back()).pose;
  EXPECT_EQ(a.p_nav_m.x, b.p_nav_m.x);
  EXPECT_EQ(a.p_nav_m.y, b.p_nav_m.y);
  EXPECT_GT(dirty.diagnostics().samples_rejected, 0u);
  EXPECT_TRUE(std::isfinite(b.p_nav_m.x));
}

TEST(Estimator, AReadingBeyondAnyImusRangeIsIgnoredNotIntegrated) {
  // A finite glitch (a flipped float bit: 1e300 m/s^2) integrated once would put every later
  // pose out at 1e298 m; ignored like NaN, it changes nothing.
  sim::FootWalkSettings settings;
  settings.leg_m = 10.0;
  const sim::FootWalk walk = sim::simulate_foot_walk(settings);
  Estimator clean, dirty;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    const Pose before = dirty.update(walk.samples[k]).pose;
    clean.update(walk.samples[k]);
    if (k % 700 == 350) {
      ImuSample glitch = walk.samples[k];
      glitch.t_us += 1;
      glitch.accel_mps2.x = 1e300;
      const EstimatorOutput out = dirty.update(glitch);
      EXPECT_EQ(out.status, SampleStatus::rejected_out_of_range);
      EXPECT_EQ(out.pose.p_nav_m.x, before.p_nav_m.x) << "the pose is held";
      glitch.accel_mps2.x = 0.0;
      glitch.gyro_radps.z = -kMaxGyroRadps * 1.01;
      EXPECT_EQ(dirty.update(glitch).status, SampleStatus::rejected_out_of_range);
      glitch.gyro_radps.z = 0.0;
      glitch.accel_mps2.y = kMaxAccelMps2;  // the limit itself is still a reading
      EXPECT_NE(Estimator(dirty.settings()).update(glitch).status, SampleStatus::rejected_out_of_range);
    }
  }
  const Pose a = clean.update(walk.samples.back()).pose;
  const Pose b = dirty.update(walk.samples.back()).pose;
  EXPECT_EQ(a.p_nav_m.x, b.p_nav_m.x);
  EXPECT_EQ(a.p_nav_m.y, b.p_nav_m.y);
  EXPECT_EQ(a.q_nav_from_body.w, b.q_nav_from_body.w);
  EXPECT_GT(dirty.diagnostics().samples_rejected, 0u);
}

TEST(Estimator, GapIsReportedAndNotIntegrated) {
  sim::FootWalkSettings settings;
  settings.leg_m = 10.0;
  const sim::FootWalk walk = sim::simulate_foot_walk(settings);
  Estimator estimator;
  bool saw_gap = false;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    if (k > 400 && k < 500) continue;  // one second missing mid-walk
    const EstimatorOutput out = estimator.update(walk.samples[k]);
    saw_gap = saw_gap || out.status == SampleStatus::gap;
    ASSERT_TRUE(std::isfinite(out.pose.p_nav_m.x));
  }
  EXPECT_TRUE(saw_gap);
  EXPECT_EQ(estimator.diagnostics().gaps, 1u);
}

}  // namespace
}  // namespace pdr
