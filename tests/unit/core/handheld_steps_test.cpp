// Step detection in any placement: the adaptive thresholds, the walk gate and the carry mode, on
// signals with known answers; then every phone-steps recording (real, any placement) through the
// estimator with its defaults, against the true step times.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <vector>

#include "carry_mode.h"
#include "datasets.h"
#include "pdr/core/estimator.h"
#include "pdr/eval/steps.h"
#include "step_detector.h"
#include "walk_gate.h"

namespace pdr::detail {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kGravityMps2 = 9.81;

// |f| = g + amplitude sin(2 pi cadence t) at rate_hz through the detector: detections.
int detections(double amplitude_mps2, double cadence_hz, double rate_hz, double duration_s) {
  StepDetector detector(StepDetectorSettings{}, kGravityMps2);
  int count = 0;
  const auto samples = static_cast<std::int64_t>(duration_s * rate_hz);
  for (std::int64_t k = 0; k < samples; ++k) {
    const double t_s = static_cast<double>(k) / rate_hz;
    const double norm = kGravityMps2 + amplitude_mps2 * std::sin(2.0 * kPi * cadence_hz * t_s);
    count += detector.update(std::llround(t_s * 1e6), norm, 1.0 / rate_hz).has_value();
  }
  return count;
}

TEST(AdaptiveStepThresholds, WeakHandHeldAndStrongPocketGaitsCountAlike) {
  // GIVEN 20.2 s at 1.8 steps/s (36 confirmed peaks): a phone held still in front (+-0.6 m/s^2,
  // under the old fixed 1 m/s^2 thresholds) and one in a pocket (+-8 m/s^2), at 100 and 400 Hz
  for (const double rate_hz : {100.0, 400.0}) {
    // THEN both give every step
    EXPECT_EQ(detections(0.6, 1.8, rate_hz, 20.2), 36) << rate_hz << " Hz, weak";
    EXPECT_EQ(detections(8.0, 1.8, rate_hz, 20.2), 36) << rate_hz << " Hz, strong";
  }
}

TEST(AdaptiveStepThresholds, TremorUnderTheFloorIsNoStep) {
  // +-0.3 m/s^2 (0.28 after the 3-Hz filter) stays under min_threshold_mps2 = 0.4
  EXPECT_EQ(detections(0.3, 1.8, 100.0, 20.0), 0);
}

TEST(AdaptiveStepThresholds, ARinglingHalfAsLargeBetweenStrongStepsIsNotAStep) {
  // GIVEN strong steps (+-6 m/s^2 at 1.5 Hz) with a second bump of 1/5 their size between them
  // (a phone knocking in a bag): |f| = g + 6 sin(wt) + 1.2 sin(3wt + phase)
  StepDetector detector(StepDetectorSettings{}, kGravityMps2);
  int count = 0;
  const double rate_hz = 200.0;
  for (int k = 0; k < static_cast<int>(20.0 * rate_hz); ++k) {
    const double t_s = k / rate_hz;
    const double w = 2.0 * kPi * 1.5;
    const double norm = kGravityMps2 + 6.0 * std::sin(w * t_s) + 1.2 * std::sin(3.0 * w * t_s + 1.0);
    count += detector.update(std::llround(t_s * 1e6), norm, 1.0 / rate_hz).has_value();
  }
  // THEN one step per cycle (29 or 30 confirmed in 20 s), not two
  EXPECT_GE(count, 29);
  EXPECT_LE(count, 30);
}

struct Item {
  std::int64_t t_us = 0;
};

std::vector<std::int64_t> drain(WalkGate<Item>& gate) {
  std::vector<std::int64_t> out;
  while (const auto item = gate.pop()) out.push_back(item->t_us);
  return out;
}

TEST(WalkGate, SinglePeaksAreHeldAndARunIsReleasedWhole) {
  WalkGate<Item> gate(WalkGateSettings{});  // 4 in a row, each within 1.2 s
  // GIVEN three peaks 3 s apart (a phone handled, not walked with)
  for (const std::int64_t t_us : {0, 3000000, 6000000}) gate.push({t_us});
  // THEN nothing is released
  EXPECT_TRUE(drain(gate).empty());
  // WHEN four steps follow 0.5 s apart, the first 1.5 s after the last lone peak
  for (int k = 0; k < 4; ++k) gate.push({7500000 + k * 500000});
  // THEN the four are released, oldest first, without the lone peak before them
  EXPECT_EQ(drain(gate), (std::vector<std::int64_t>{7500000, 8000000, 8500000, 9000000}));
  EXPECT_TRUE(gate.walking());
  // AND a later step of the same walk comes out at once
  gate.push({9500000});
  EXPECT_EQ(drain(gate), std::vector<std::int64_t>{9500000});
  // AND after a pause the gate holds again
  gate.push({13000000});
  EXPECT_FALSE(gate.walking());
  EXPECT_TRUE(drain(gate).empty());
}

// 20 s of a gait at 1.8 steps/s: the phone's gravity direction tilted by `tilt_swing_rad` back
// and forth at the stride rate, |f| bouncing by bounce_mps2; g along (0, upright, flat).
CarryMode carry_mode_of(double flat, double upright, double tilt_swing_rad, double bounce_mps2) {
  CarryModeClassifier classifier(CarryModeSettings{});
  const double rate_hz = 100.0;
  const double norm = std::hypot(flat, upright);
  for (int k = 0; k < 2000; ++k) {
    const double t_s = k / rate_hz;
    const double swing = tilt_swing_rad * std::numbers::sqrt2 * std::sin(kPi * 1.8 * t_s);
    const double magnitude = kGravityMps2 + bounce_mps2 * std::numbers::sqrt2 *
                                                std::sin(2.0 * kPi * 1.8 * t_s);
    // Tilt about the x axis: (y, z) rotated by the swing.
    const double y = (upright * std::cos(swing) - flat * std::sin(swing)) / norm;
    const double z = (upright * std::sin(swing) + flat * std::cos(swing)) / norm;
    const Eigen::Vector3d accel(0.0, magnitude * y, magnitude * z);
    classifier.update(accel, accel.norm(), 1.0 / rate_hz);
    if (k % 55 == 54) classifier.on_step();
  }
  return classifier.mode();
}

TEST(CarryMode, PostureSwingAndBounceTellTheModes) {
  // GIVEN gaits made to the thresholds' sides
  EXPECT_EQ(carry_mode_of(0.9, 0.4, 0.08, 1.5), CarryMode::hand) << "flat, little swing";
  EXPECT_EQ(carry_mode_of(0.1, 1.0, 0.30, 4.5), CarryMode::pocket) << "upright, thigh swing";
  EXPECT_EQ(carry_mode_of(0.3, 0.9, 0.30, 1.5), CarryMode::swinging) << "swing, little bounce";
  EXPECT_EQ(carry_mode_of(0.9, 0.3, 0.28, 3.8), CarryMode::bag) << "flat in a rocking bag";
  EXPECT_EQ(carry_mode_of(0.2, 1.0, 0.14, 2.5), CarryMode::bag) << "armband: upright, small swing";
}

}  // namespace
}  // namespace pdr::detail

namespace {

// Every phone-steps recording (manifest-driven), defaults: the figures pdr-eval prints.
TEST(PhoneSteps, EveryPlacementCountedWithOneSetting) {
  PDR_REQUIRE_DATASETS();
  const auto dir = pdr::test::datasets_dir() / "phone-steps";
  const auto manifest = dir / "manifest.json";
  if (!std::filesystem::exists(manifest)) GTEST_SKIP() << "no " << manifest;
  const auto recordings = pdr::eval::read_steps_manifest_file(manifest.string());
  ASSERT_FALSE(recordings.empty());
  const auto results = pdr::eval::evaluate_steps(recordings, dir.string());
  std::vector<double> abs_errors;
  std::size_t true_steps = 0;
  std::size_t matched = 0;
  std::size_t hand_right = 0;
  std::size_t hands = 0;
  for (const auto& r : results) {
    std::printf("%-44s %-13s %4u %4u %+5.1f %% matched %.1f %% carry %s\n", r.info.name.c_str(),
                r.info.placement.c_str(), r.info.true_steps, r.counted, r.error_percent,
                100.0 * static_cast<double>(r.matched) / static_cast<double>(r.true_in_file),
                pdr::to_string(r.carry_mode));
    abs_errors.push_back(std::abs(r.error_percent));
    true_steps += r.true_in_file;
    matched += r.matched;
    const bool is_hand = r.info.placement == "hand";
    hands += is_hand;
    hand_right += is_hand == (r.carry_mode == pdr::CarryMode::hand);
    // Steps and distance are reported in every placement
    EXPECT_GT(r.counted, 0u) << r.info.name;
  }
  std::sort(abs_errors.begin(), abs_errors.end());
  const double median = abs_errors[abs_errors.size() / 2];
  const double share = 100.0 * static_cast<double>(matched) / static_cast<double>(true_steps);
  std::printf("median |error| %.2f %%, worst %.1f %%, matched within 0.3 s %.2f %%, hand vs not "
              "hand right on %zu of %zu\n",
              median, abs_errors.back(), share, hand_right, results.size());
  // THEN (the targets where they are met; the worst trace is not, see docs/estimator.md)
  EXPECT_LE(median, 1.5);
  EXPECT_GE(share, 97.0);
  EXPECT_GE(hand_right, results.size() * 9 / 10) << hands << " hand-held traces";
}

}  // namespace
