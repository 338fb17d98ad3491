#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "pdr/proto/recording_csv.h"

namespace pdr::proto {

namespace {

Vec3& operator+=(Vec3& a, const Vec3& b) {
  a.x += b.x;
  a.y += b.y;
  a.z += b.z;
  return a;
}

Vec3 divided(const Vec3& v, double n) { return {v.x / n, v.y / n, v.z / n}; }

// Integer mean rounded half away from zero (as llround), exact for any microsecond count.
std::int64_t rounded_mean(std::int64_t sum, std::int64_t count) {
  const std::int64_t quotient = sum / count;
  const std::int64_t remainder = sum % count;
  if (2 * (remainder < 0 ? -remainder : remainder) >= count) return quotient + (sum < 0 ? -1 : 1);
  return quotient;
}

// Sums of one block; emitted as means when the block ends.
struct BlockSum {
  std::int64_t count = 0;
  std::int64_t t_us = 0;
  Vec3 accel;
  Vec3 gyro;
  Vec3 mag;
  Vec3 truth;
};

void emit(const BlockSum& sum, Recording& out, bool has_mag, bool has_truth) {
  const double n = static_cast<double>(sum.count);
  ImuSample& sample = out.samples.emplace_back();
  sample.t_us = rounded_mean(sum.t_us, sum.count);
  sample.accel_mps2 = divided(sum.accel, n);
  sample.gyro_radps = divided(sum.gyro, n);
  if (has_mag) {
    sample.mag_uT = divided(sum.mag, n);
    sample.has_mag = true;
    out.mag_uT.push_back(sample.mag_uT);
  }
  if (has_truth) out.truth_p_m.push_back(divided(sum.truth, n));
}

// Block k holds [t0 + k/rate, t0 + (k+1)/rate). With whole-number rates dt_us * rate is exact,
// so a sample exactly on a boundary opens the next block rather than rounding into the last.
std::int64_t block_index(std::int64_t dt_us, double rate_hz) {
  return static_cast<std::int64_t>(std::floor(static_cast<double>(dt_us) * rate_hz / 1e6));
}

}  // namespace

Recording resample_block_average(const Recording& recording, double rate_hz) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("resample_block_average: rate_hz must be positive and finite");
  }
  Recording out;
  out.has_gyro = recording.has_gyro;
  const auto& samples = recording.samples;
  if (samples.empty()) return out;
  const bool has_mag = recording.mag_uT.size() == samples.size();
  const bool has_truth = recording.truth_p_m.size() == samples.size();
  const std::int64_t t0_us = samples.front().t_us;
  BlockSum sum;
  std::int64_t block = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::int64_t k = block_index(samples[i].t_us - t0_us, rate_hz);
    if (k != block && sum.count > 0) {
      emit(sum, out, has_mag, has_truth);
      sum = BlockSum{};
    }
    block = k;
    ++sum.count;
    sum.t_us += samples[i].t_us;
    sum.accel += samples[i].accel_mps2;
    sum.gyro += samples[i].gyro_radps;
    if (has_mag) sum.mag += recording.mag_uT[i];
    if (has_truth) sum.truth += recording.truth_p_m[i];
  }
  emit(sum, out, has_mag, has_truth);
  return out;
}

}  // namespace pdr::proto
