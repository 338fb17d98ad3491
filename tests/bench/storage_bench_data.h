// Synthetic data the storage benchmarks write: smooth, deterministic values (so that chunk
// blobs compress as real ones would not: IEEE doubles of a walk hardly compress either).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "pdr/core/types.h"

namespace pdr::bench {

inline constexpr int kSamplesPerBatch = 10;  ///< one 100 Hz frame of 100 ms

/// Batch `seq` of a 100 Hz stream: samples seq*10 .. seq*10+9.
inline std::vector<ImuSample> make_batch(std::int64_t seq) {
  std::vector<ImuSample> batch(kSamplesPerBatch);
  for (int i = 0; i < kSamplesPerBatch; ++i) {
    const std::int64_t n = seq * kSamplesPerBatch + i;
    const double x = static_cast<double>(n);
    batch[i].t_us = n * 10'000;
    batch[i].accel_mps2 = {std::sin(0.01 * x), std::cos(0.01 * x), 9.81};
    batch[i].gyro_radps = {1e-3, -2e-3, 0.5 * std::sin(0.02 * x)};
  }
  return batch;
}

/// Pose `i` of a 10 Hz trajectory: a slow spiral, every fourth pose at stance.
inline Pose make_pose(std::int64_t i) {
  const double x = static_cast<double>(i);
  Pose p;
  p.t_us = i * 100'000;
  p.p_nav_m = {0.01 * x * std::cos(1e-3 * x), 0.01 * x * std::sin(1e-3 * x), 0.0};
  p.v_nav_mps = {1.0, 0.1, 0.0};
  p.q_nav_from_body = {std::cos(5e-4 * x), 0.0, 0.0, std::sin(5e-4 * x)};
  p.stance = i % 4 == 0;
  return p;
}

}  // namespace pdr::bench
