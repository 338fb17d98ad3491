// Internal to pdr::eval: the vector arithmetic the metrics share, and the offsets from the start
// that trajectory_error and fit_lever_arm both score.
#pragma once

#include <vector>

#include "pdr/eval/metrics.h"

namespace pdr::eval::detail {

inline Vec3 plus(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 minus(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 scaled(const Vec3& a, double k) { return {k * a.x, k * a.y, k * a.z}; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

/// Each truth sample and the estimate interpolated at its time, both as offsets from their
/// own start (the estimate's position at the truth's first time, the truth's first position).
struct StartOffsets {
  std::vector<Vec3> estimate_m;
  std::vector<Vec3> truth_m;
};

/// Throws std::invalid_argument (from position_at) if the estimate is empty.
inline StartOffsets offsets_from_start(const Trajectory& estimate, const Trajectory& truth) {
  const Vec3 estimate_start_m = position_at(estimate, truth.t_s.front());
  StartOffsets o;
  const std::size_t n = truth.p_m.size();
  o.estimate_m.resize(n);
  o.truth_m.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    o.estimate_m[i] = minus(position_at(estimate, truth.t_s[i]), estimate_start_m);
    o.truth_m[i] = minus(truth.p_m[i], truth.p_m.front());
  }
  return o;
}

}  // namespace pdr::eval::detail
