// Zero-velocity detectors against the simulator's truth stance, at 100 Hz and at 400 Hz.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>

#include "pdr/sim/foot_walk.h"
#include "zero_velocity_detector.h"
#include "rotation.h"

namespace pdr::detail {
namespace {

struct Agreement {
  double stance_recall = 0.0;  ///< truth stance samples detected as stance
  double swing_recall = 0.0;   ///< truth swing samples detected as motion
};

Agreement agreement(DetectorKind kind, double rate_hz) {
  sim::FootWalkSettings walk;
  walk.rate_hz = rate_hz;
  walk.leg_m = 10.0;
  const sim::FootWalk w = sim::simulate_foot_walk(walk);
  DetectorSettings settings;
  settings.kind = kind;
  if (kind == DetectorKind::mv) {
    // Accelerometer variance alone: a few samples' window, and its own threshold (std < 0.2).
    settings.window_s = 0.05;
    settings.accel_noise_mps2 = 0.01;
    settings.threshold = 400.0;  // variance / sigma_a^2 < 400 with sigma_a 0.01 m/s^2
  }
  ZeroVelocityDetector detector(settings, rate_hz);
  int stance = 0, stance_hit = 0, swing = 0, swing_hit = 0;
  for (std::size_t k = 0; k < w.samples.size(); ++k) {
    const ImuSample& s = w.samples[k];
    const bool detected = detector.update(to_eigen(s.accel_mps2),
                                          to_eigen(s.gyro_radps) - to_eigen(w.gyro_bias_radps[k]),
                                          walk.gravity_mps2);
    if (w.stance[k]) {
      ++stance;
      stance_hit += detected;
    } else {
      ++swing;
      swing_hit += !detected;
    }
  }
  return {static_cast<double>(stance_hit) / stance, static_cast<double>(swing_hit) / swing};
}

class DetectorAtRate : public ::testing::TestWithParam<std::tuple<DetectorKind, double>> {};

TEST_P(DetectorAtRate, FindsStancesAndSwingsOfASimulatedWalk) {
  const auto [kind, rate_hz] = GetParam();
  const Agreement a = agreement(kind, rate_hz);
  // Swing edges are slow (zero velocity and acceleration at both ends), so some edge samples
  // are legitimately "still"; the bulk of each phase must be right.
  EXPECT_GT(a.stance_recall, 0.85) << "rate " << rate_hz;
  EXPECT_GT(a.swing_recall, 0.75) << "rate " << rate_hz;
}

INSTANTIATE_TEST_SUITE_P(
    ShoeAreMv, DetectorAtRate,
    ::testing::Combine(::testing::Values(DetectorKind::shoe, DetectorKind::are, DetectorKind::mv),
                       ::testing::Values(100.0, 200.0, 400.0)));

TEST(ZeroVelocityDetector, WindowIsSetInSecondsAndConvertedToSamples) {
  DetectorSettings settings;
  settings.window_s = 0.02;
  EXPECT_EQ(ZeroVelocityDetector(settings, 100.0).window_samples(), 2);
  EXPECT_EQ(ZeroVelocityDetector(settings, 400.0).window_samples(), 8);
  settings.window_s = 0.001;
  EXPECT_EQ(ZeroVelocityDetector(settings, 100.0).window_samples(), 1);
}

TEST(ZeroVelocityDetector, ShoeStatisticIsZeroForPerfectRest) {
  ZeroVelocityDetector detector(DetectorSettings{}, 100.0);
  for (int i = 0; i < 5; ++i) detector.update({0.0, 0.0, 9.81}, Eigen::Vector3d::Zero(), 9.81);
  EXPECT_NEAR(detector.statistic(), 0.0, 1e-6);
}

// The SHOE statistic of the latest `window` samples, summed afresh in long double.
double shoe_statistic_afresh(const std::deque<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& window,
                             const DetectorSettings& settings, double gravity_mps2) {
  long double sum_f[3] = {0.0L, 0.0L, 0.0L};
  long double sum_f2 = 0.0L;
  long double sum_w2 = 0.0L;
  for (const auto& [f, w] : window) {
    for (int k = 0; k < 3; ++k) {
      sum_f[k] += f[k];
      sum_f2 += static_cast<long double>(f[k]) * f[k];
      sum_w2 += static_cast<long double>(w[k]) * w[k];
    }
  }
  const long double n = static_cast<long double>(window.size());
  const long double g = gravity_mps2;
  const long double norm_f =
      std::sqrt(sum_f[0] * sum_f[0] + sum_f[1] * sum_f[1] + sum_f[2] * sum_f[2]);
  const long double sigma_a = settings.accel_noise_mps2;
  const long double sigma_g = settings.gyro_noise_radps;
  return static_cast<double>(((sum_f2 - 2.0L * g * norm_f + n * g * g) / (sigma_a * sigma_a) +
                              sum_w2 / (sigma_g * sigma_g)) / n);
}

TEST(ZeroVelocityDetector, RunningSumsStayOnTheWindowSummedAfresh) {
  // GIVEN a simulated walk at 400 Hz with a 2000 m/s^2 glitch in a stance every 1000 samples:
  // what leaves the window must leave no rounding behind in the running sums (without the
  // re-add after a drop the worst below is 2e-10, without the periodic one 1.8e-12)
  sim::FootWalkSettings walk;
  walk.rate_hz = 400.0;
  walk.leg_m = 20.0;
  const sim::FootWalk w = sim::simulate_foot_walk(walk);
  const DetectorSettings settings;
  ZeroVelocityDetector detector(settings, walk.rate_hz);
  std::deque<std::pair<Eigen::Vector3d, Eigen::Vector3d>> window;
  double worst = 0.0;  // |T - T_afresh| / max(T_afresh, threshold)
  for (std::size_t k = 0; k < w.samples.size(); ++k) {
    Eigen::Vector3d accel = to_eigen(w.samples[k].accel_mps2);
    if (k % 1000 == 0 && w.stance[k]) accel.z() += 2000.0;
    const Eigen::Vector3d gyro =
        to_eigen(w.samples[k].gyro_radps) - to_eigen(w.gyro_bias_radps[k]);
    // WHEN the detector runs, and the same statistic is summed afresh over its window
    const bool stance = detector.update(accel, gyro, walk.gravity_mps2);
    window.emplace_back(accel, gyro);
    if (static_cast<int>(window.size()) > detector.window_samples()) window.pop_front();
    const double afresh = shoe_statistic_afresh(window, settings, walk.gravity_mps2);
    const double scale = std::max(afresh, settings.threshold);
    worst = std::max(worst, std::abs(detector.statistic() - afresh) / scale);
    // THEN the stance decisions are the same wherever the statistic is not within rounding
    // of the threshold, and the statistic stays within rounding of the fresh sum
    if (std::abs(afresh - settings.threshold) > 1e-9 * settings.threshold) {
      ASSERT_EQ(stance, afresh < settings.threshold) << "sample " << k;
    }
  }
  EXPECT_LT(worst, 1.5e-12) << "samples " << w.samples.size();
}

}  // namespace
}  // namespace pdr::detail
