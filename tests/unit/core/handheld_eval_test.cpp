// Hand-held estimator, measured end to end with default settings:
//   - every phone-pedometer recording (counted steps, mean step length): step count and distance
//   - pdr-sim hand-held walks (100-m loops with turns, phone gyro bias and noise): end-point error
//     with the stationary calibration on and off
//   - the magnetometer: a clean field holds the heading, a disturbed one is rejected (no harm)
// Each test prints the figures it measured (the README table is copied from them).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "datasets.h"
#include "pdr/core/estimator.h"
#include "pdr/proto/pedometer_log.h"
#include "pdr/sim/handheld_walk.h"

namespace {

namespace fs = std::filesystem;
using pdr::Estimator;
using pdr::EstimatorSettings;
using pdr::ImuSample;
using pdr::Placement;
using pdr::sim::HandheldWalk;
using pdr::sim::HandheldWalkSettings;

EstimatorSettings handheld_settings(bool calibration = true) {
  EstimatorSettings settings;
  settings.placement = Placement::handheld;
  settings.calibration.enabled = calibration;
  return settings;
}

struct EstimatorRun {
  std::uint32_t steps = 0;
  double distance_m = 0.0;
  pdr::Vec3 end_p_nav_m;
};

EstimatorRun run_estimator(const EstimatorSettings& settings,
                           const std::vector<ImuSample>& samples) {
  Estimator estimator(settings);
  EstimatorRun run;
  for (const ImuSample& sample : samples) run.end_p_nav_m = estimator.update(sample).pose.p_nav_m;
  run.steps = estimator.diagnostics().steps;
  run.distance_m = estimator.diagnostics().distance_m;
  return run;
}

double percent_error(double value, double truth) { return 100.0 * (value - truth) / truth; }

// --- real recordings --------------------------------------------------------------------------

std::vector<fs::path> pedometer_logs() {
  std::vector<fs::path> logs;
  const fs::path dir = pdr::test::datasets_dir() / "phone-pedometer";
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".log") logs.push_back(entry.path());
  }
  std::sort(logs.begin(), logs.end());
  return logs;
}

// The bound on the step count, met on every recording.
constexpr double kMaxStepErrorPercent = 3.0;
// The target is 5 % on distance. With one Weinberg constant for every phone the two
// recordings cannot both meet it: their gait signals are alike (cadence 1.76 and 1.82 Hz, mean
// Weinberg range 10.1 and 10.3 m/s^2) but their true step lengths differ by 16 % (0.80 and
// 0.93 m), so the best one constant leaves +-7.4 %. This bound guards that limit; the
// per-device scale (StepLengthSettings::device_scale) is what closes the rest.
constexpr double kMaxDistanceErrorPercent = 8.0;

TEST(HandheldPedometerLogs, EveryRecordingCountsStepsAndDistanceWithDefaults) {
  PDR_REQUIRE_DATASETS();
  const std::vector<fs::path> logs = pedometer_logs();
  if (logs.empty()) GTEST_SKIP() << "no phone-pedometer/*.log under " << pdr::test::datasets_dir();
  std::printf("| recording | rate Hz | true steps | steps | error | true m | distance m | "
              "error |\n");
  for (const fs::path& path : logs) {
    const pdr::proto::PedometerLog log = pdr::proto::read_pedometer_log_file(path.string());
    const EstimatorRun run = run_estimator(handheld_settings(), log.recording.samples);
    const double true_m = log.true_steps * log.true_step_length_m;
    const double duration_s = pdr::seconds_from_us(log.recording.samples.back().t_us);
    const double step_error = percent_error(run.steps, log.true_steps);
    const double distance_error = percent_error(run.distance_m, true_m);
    std::printf("| %s | %.1f | %u | %u | %+.1f %% | %.2f | %.2f | %+.1f %% |\n",
                path.filename().c_str(),
                static_cast<double>(log.recording.samples.size() - 1) / duration_s,
                log.true_steps, run.steps, step_error, true_m, run.distance_m, distance_error);
    EXPECT_LE(std::abs(step_error), kMaxStepErrorPercent) << path.filename();
    EXPECT_LE(std::abs(distance_error), kMaxDistanceErrorPercent) << path.filename();
  }
}


TEST(HandheldPedometerLogs, DeviceScaleFromAKnownFirstStretchCorrectsTheRest) {
  PDR_REQUIRE_DATASETS();
  const std::vector<fs::path> logs = pedometer_logs();
  if (logs.empty()) GTEST_SKIP() << "no phone-pedometer/*.log under " << pdr::test::datasets_dir();
  // GIVEN each recording, its first quarter of steps (at least 16) taken as a walk of known
  // length (those steps times the recording's mean step length), as a user would walk a
  // measured stretch once per phone
  for (const fs::path& path : logs) {
    const pdr::proto::PedometerLog log = pdr::proto::read_pedometer_log_file(path.string());
    Estimator estimator(handheld_settings());
    std::vector<double> lengths_m;
    for (const ImuSample& sample : log.recording.samples) {
      if (const auto step = estimator.update(sample).step) lengths_m.push_back(step->length_m);
    }
    ASSERT_GE(lengths_m.size(), 32u) << path.filename();
    const std::size_t known = std::max<std::size_t>(16, lengths_m.size() / 4);
    double known_m = 0.0;
    double rest_m = 0.0;
    for (std::size_t i = 0; i < lengths_m.size(); ++i) {
      (i < known ? known_m : rest_m) += lengths_m[i];
    }
    // WHEN the device scale is set from that stretch and the rest is measured with it
    const double device_scale = static_cast<double>(known) * log.true_step_length_m / known_m;
    const double true_rest_m =
        static_cast<double>(lengths_m.size() - known) * log.true_step_length_m;
    const double before = percent_error(rest_m, true_rest_m);
    const double after = percent_error(device_scale * rest_m, true_rest_m);
    std::printf("%s: scale %.3f from %zu steps; rest of the walk %+.1f %% -> %+.1f %%\n",
                path.filename().c_str(), device_scale, known, before, after);
    // THEN the rest of the walk is within the 5 % target
    EXPECT_LE(std::abs(after), 5.0) << path.filename();
  }
}

// --- simulated walks ---------------------------------------------------------------------------

struct SimResult {
  double end_error_m = 0.0;
  double path_m = 0.0;
  std::uint32_t true_steps = 0;
  std::uint32_t steps = 0;
};

double horizontal_distance_m(const pdr::Vec3& a, const pdr::Vec3& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

// Phones deliver samples in batches: every `batch` samples share the first one's millisecond.
std::vector<ImuSample> batched(std::vector<ImuSample> samples, std::size_t batch) {
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].t_us = samples[k - k % batch].t_us / 1000 * 1000;
  }
  return samples;
}

SimResult run_sim(const HandheldWalk& walk, const std::vector<ImuSample>& samples,
                  const EstimatorSettings& settings) {
  const EstimatorRun run = run_estimator(settings, samples);
  return {horizontal_distance_m(run.end_p_nav_m, walk.p_nav_m.back()), walk.path_length_m,
          walk.step_count, run.steps};
}

struct Shape {
  const char* name;
  std::vector<double> legs_m;
  std::vector<double> turns_rad;
};

// The default closed loop, and an open path whose end is 76 m from its start, so that a
// step-length (scale) error shows in the end point too.
std::vector<Shape> shapes() {
  constexpr double kQuarter = std::numbers::pi / 2;
  return {{"loop 4x25 m", {25.0, 25.0, 25.0, 25.0}, {kQuarter, kQuarter, kQuarter}},
          {"open 40+30+30 m", {40.0, 30.0, 30.0}, {kQuarter, -kQuarter}}};
}

TEST(HandheldSimWalk, EndPointWithinThreePercentWithCalibrationAndTheGainFromIt) {
  // GIVEN 100-m walks with turns and a phone gyro: bias (0.004, -0.005, 0.01) rad/s, bias walk,
  // noise, scale and misalignment errors; at 50 and 100 Hz, seeds 1-5
  std::printf("| path | rate Hz | seed | steps (true) | end error, cal on | cal off | cal on, "
              "batched times |\n");
  for (const Shape& shape : shapes()) {
    for (const double rate_hz : {50.0, 100.0}) {
      for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        HandheldWalkSettings walk_settings;
        walk_settings.legs_m = shape.legs_m;
        walk_settings.turns_rad = shape.turns_rad;
        walk_settings.seed = seed;
        walk_settings.rate_hz = rate_hz;
        const HandheldWalk walk = pdr::sim::simulate_handheld_walk(walk_settings);
        // WHEN the estimator runs with defaults, calibration on and off, and on batched times
        const SimResult on = run_sim(walk, walk.samples, handheld_settings(true));
        const SimResult off = run_sim(walk, walk.samples, handheld_settings(false));
        const SimResult lumpy = run_sim(walk, batched(walk.samples, 4), handheld_settings(true));
        std::printf("| %s | %.0f | %llu | %u (%u) | %.2f m (%.2f %%) | %.2f m (%.2f %%) | "
                    "%.2f m |\n",
                    shape.name, rate_hz, static_cast<unsigned long long>(seed), on.steps,
                    on.true_steps, on.end_error_m, 100.0 * on.end_error_m / on.path_m,
                    off.end_error_m, 100.0 * off.end_error_m / off.path_m, lumpy.end_error_m);
        const std::string where = std::string(shape.name) + ", " + std::to_string(rate_hz) +
                                  " Hz, seed " + std::to_string(seed);
        // THEN every step is found and the end point is within 3 % of the distance walked
        EXPECT_EQ(on.steps, on.true_steps) << where;
        EXPECT_EQ(lumpy.steps, on.true_steps) << where << ", batched";
        EXPECT_LE(on.end_error_m, 0.03 * on.path_m) << where;
        EXPECT_LE(lumpy.end_error_m, 0.03 * on.path_m) << where << ", batched";
        // AND without calibration the gyro bias bends the track several times further
        EXPECT_GT(off.end_error_m, 4.0 * on.end_error_m) << where;
      }
    }
  }
}

// --- magnetometer -------------------------------------------------------------------------------

double yaw_of_top_edge_rad(const pdr::Quat& q) {
  const Eigen::Vector3d top_nav = Eigen::Quaterniond(q.w, q.x, q.y, q.z) * Eigen::Vector3d::UnitY();
  return std::atan2(top_nav.y(), top_nav.x());
}

// RMS of the heading error (phone's top edge against the truth) over the tracked samples, deg.
double rms_heading_error_deg(const HandheldWalk& walk, const EstimatorSettings& settings) {
  Estimator estimator(settings);
  double sum_rad2 = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < walk.samples.size(); ++k) {
    const pdr::EstimatorOutput out = estimator.update(walk.samples[k]);
    if (out.status == pdr::SampleStatus::calibrating) continue;
    const double estimated_rad = yaw_of_top_edge_rad(out.pose.q_nav_from_body);
    const double true_rad = yaw_of_top_edge_rad(walk.q_nav_from_body[k]);
    const double error_rad = std::remainder(estimated_rad - true_rad, 2.0 * std::numbers::pi);
    sum_rad2 += error_rad * error_rad;
    ++count;
  }
  return std::sqrt(sum_rad2 / static_cast<double>(count)) * 180.0 / std::numbers::pi;
}

struct HeadingErrors {
  double no_mag_deg = 0.0;
  double clean_deg = 0.0;
  double disturbed_deg = 0.0;
  double disturbed_ungated_deg = 0.0;
};

HeadingErrors heading_errors(std::uint64_t seed, bool calibration) {
  HandheldWalkSettings walk_settings;
  walk_settings.seed = seed;
  const HandheldWalk plain = pdr::sim::simulate_handheld_walk(walk_settings);
  walk_settings.magnetometer = true;
  const HandheldWalk clean = pdr::sim::simulate_handheld_walk(walk_settings);
  // Steel under 30-45 m of the path: 40 uT at its peak, changing both magnitude and dip.
  walk_settings.mag_disturbance_uT = 40.0;
  const HandheldWalk disturbed = pdr::sim::simulate_handheld_walk(walk_settings);
  const EstimatorSettings gated = handheld_settings(calibration);
  EstimatorSettings ungated = gated;
  ungated.handheld.attitude.mag_magnitude_tolerance_uT = 1e9;
  ungated.handheld.attitude.mag_dip_tolerance_rad = 10.0;
  return {rms_heading_error_deg(plain, gated), rms_heading_error_deg(clean, gated),
          rms_heading_error_deg(disturbed, gated), rms_heading_error_deg(disturbed, ungated)};
}

TEST(HandheldMagnetometer, CleanFieldHoldsTheHeadingOfAnUncalibratedGyro) {
  // GIVEN the loop with the stationary calibration off (a phone that never stood still), so
  // the whole gyro bias (0.57 deg/s about z) turns the heading
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const HeadingErrors e = heading_errors(seed, false);
    std::printf("seed %llu, calibration off: RMS heading error %.2f deg without magnetometer, "
                "%.2f deg with a clean field\n",
                static_cast<unsigned long long>(seed), e.no_mag_deg, e.clean_deg);
    // THEN a clean field cuts the heading error several times
    EXPECT_LT(e.clean_deg, 0.25 * e.no_mag_deg) << "seed " << seed;
  }
}

void print(const char* what, std::uint64_t seed, const HeadingErrors& e) {
  std::printf("seed %llu, %s: RMS heading error, deg: no mag %.2f, clean %.2f, disturbed %.2f, "
              "disturbed without the gate %.2f\n",
              static_cast<unsigned long long>(seed), what, e.no_mag_deg, e.clean_deg,
              e.disturbed_deg, e.disturbed_ungated_deg);
}

TEST(HandheldMagnetometer, DisturbedFieldIsRejectedAndDoesNoHarmWithCalibration) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    // GIVEN a 40-uT disturbance along 15 m of the loop, calibrated gyro
    const HeadingErrors e = heading_errors(seed, true);
    print("calibration on", seed, e);
    // THEN with the gate the heading stays within 0.3 deg RMS of the clean field's run,
    // while the same field let through costs over 1 deg and several times the gated excess
    EXPECT_LT(e.disturbed_deg, e.clean_deg + 0.3) << "seed " << seed;
    EXPECT_GT(e.disturbed_ungated_deg, e.clean_deg + 1.0) << "seed " << seed;
    EXPECT_GT(e.disturbed_ungated_deg - e.clean_deg, 3.0 * (e.disturbed_deg - e.clean_deg))
        << "seed " << seed;
  }
}

TEST(HandheldMagnetometer, DisturbedFieldIsRejectedWithoutCalibrationToo) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    // GIVEN the same disturbance, uncalibrated gyro: while the field is rejected the bias turns
    // the heading freely, so the gated run loses a little against the clean one
    const HeadingErrors e = heading_errors(seed, false);
    print("calibration off", seed, e);
    // THEN it keeps most of the magnetometer's gain, and the ungated field costs more
    EXPECT_LT(e.disturbed_deg, 0.25 * e.no_mag_deg) << "seed " << seed;
    EXPECT_GT(e.disturbed_ungated_deg, e.disturbed_deg + 0.4) << "seed " << seed;
  }
}

}  // namespace
