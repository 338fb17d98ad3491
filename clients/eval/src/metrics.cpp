#include "pdr/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "offsets.h"

namespace pdr::eval {
namespace {

using detail::minus;

double horizontal_norm_m(const Vec3& v) { return std::hypot(v.x, v.y); }

double norm_m(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }

double percent_of(double part, double whole) {
  return whole > 0.0 ? 100.0 * part / whole : std::numeric_limits<double>::quiet_NaN();
}

Vec3 mirrored(const Vec3& v) { return {v.x, -v.y, v.z}; }

Vec3 rotated_about_z(const Vec3& v, double yaw_rad) {
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}

void require_non_empty(const Trajectory& trajectory, const char* what) {
  if (trajectory.p_m.empty() || trajectory.t_s.size() != trajectory.p_m.size())
    throw std::invalid_argument(std::string(what) + ": empty or times and positions differ");
}

}  // namespace

// The yaw minimising sum |R e_i - g_i|^2 maximises cos*sum(e.g) + sin*sum(e x g).
HorizontalFit fit_yaw(const std::vector<Vec3>& estimate_m, const std::vector<Vec3>& truth_m,
                      Alignment alignment) {
  double sum_dot = 0.0;
  double sum_cross = 0.0;
  for (std::size_t i = 0; i < estimate_m.size(); ++i) {
    const Vec3 e = alignment == Alignment::mirror ? mirrored(estimate_m[i]) : estimate_m[i];
    sum_dot += e.x * truth_m[i].x + e.y * truth_m[i].y;
    sum_cross += e.x * truth_m[i].y - e.y * truth_m[i].x;
  }
  HorizontalFit fit{alignment, std::atan2(sum_cross, sum_dot), 0.0};
  for (std::size_t i = 0; i < estimate_m.size(); ++i) {
    const double d = horizontal_norm_m(minus(apply_fit(fit, estimate_m[i]), truth_m[i]));
    fit.sum_squared_m2 += d * d;
  }
  return fit;
}

Vec3 position_at(const Trajectory& trajectory, double t_s) {
  require_non_empty(trajectory, "position_at");
  const auto& times = trajectory.t_s;
  const auto after = std::upper_bound(times.begin(), times.end(), t_s);
  if (after == times.begin()) return trajectory.p_m.front();
  if (after == times.end()) return trajectory.p_m.back();
  const auto b = static_cast<std::size_t>(after - times.begin());
  const std::size_t a = b - 1;
  // times[a] <= t_s < times[b], so the span is positive.
  const double w = (t_s - times[a]) / (times[b] - times[a]);
  const Vec3& pa = trajectory.p_m[a];
  const Vec3& pb = trajectory.p_m[b];
  return {pa.x + w * (pb.x - pa.x), pa.y + w * (pb.y - pa.y), pa.z + w * (pb.z - pa.z)};
}

double horizontal_path_length_m(const std::vector<Vec3>& points_m) {
  double length_m = 0.0;
  for (std::size_t i = 1; i < points_m.size(); ++i)
    length_m += horizontal_norm_m(minus(points_m[i], points_m[i - 1]));
  return length_m;
}

ClosedLoopError closed_loop_error(const std::vector<Vec3>& p_nav_m,
                                  const std::vector<Vec3>& step_p_nav_m) {
  if (p_nav_m.empty()) throw std::invalid_argument("closed_loop_error: no positions");
  std::vector<Vec3> path_m;
  path_m.reserve(step_p_nav_m.size() + 2);
  path_m.push_back(p_nav_m.front());
  path_m.insert(path_m.end(), step_p_nav_m.begin(), step_p_nav_m.end());
  path_m.push_back(p_nav_m.back());

  ClosedLoopError error;
  const Vec3 loop_m = minus(p_nav_m.back(), p_nav_m.front());
  error.horizontal_m = horizontal_norm_m(loop_m);
  error.distance_3d_m = norm_m(loop_m);
  error.path_length_m = horizontal_path_length_m(path_m);
  error.horizontal_percent = percent_of(error.horizontal_m, error.path_length_m);
  error.distance_3d_percent = percent_of(error.distance_3d_m, error.path_length_m);
  return error;
}

const char* to_string(Alignment alignment) {
  switch (alignment) {
    case Alignment::rotation: return "rotation";
    case Alignment::mirror: return "mirror";
  }
  return "unknown";
}

HorizontalFit fit_horizontal(const std::vector<Vec3>& estimate_offsets_m,
                             const std::vector<Vec3>& truth_offsets_m) {
  if (estimate_offsets_m.size() != truth_offsets_m.size())
    throw std::invalid_argument("fit_horizontal: sizes differ");
  const HorizontalFit rotation =
      fit_yaw(estimate_offsets_m, truth_offsets_m, Alignment::rotation);
  const HorizontalFit mirror =
      fit_yaw(estimate_offsets_m, truth_offsets_m, Alignment::mirror);
  // Ties (e.g. a straight line, which is its own mirror image) keep the plain rotation.
  return mirror.sum_squared_m2 < rotation.sum_squared_m2 ? mirror : rotation;
}

Vec3 apply_fit(const HorizontalFit& fit, const Vec3& estimate_offset_m) {
  const Vec3 v = fit.alignment == Alignment::mirror ? mirrored(estimate_offset_m)
                                                    : estimate_offset_m;
  return rotated_about_z(v, fit.yaw_rad);
}

TrajectoryError trajectory_error(const Trajectory& estimate, const Trajectory& truth) {
  require_non_empty(estimate, "trajectory_error estimate");
  require_non_empty(truth, "trajectory_error truth");
  const std::size_t n = truth.p_m.size();
  const detail::StartOffsets offsets = detail::offsets_from_start(estimate, truth);
  const std::vector<Vec3>& estimate_offsets_m = offsets.estimate_m;
  const std::vector<Vec3>& truth_offsets_m = offsets.truth_m;

  TrajectoryError error;
  error.fit = fit_horizontal(estimate_offsets_m, truth_offsets_m);
  error.samples = n;
  double sum_squared_3d_m2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = minus(apply_fit(error.fit, estimate_offsets_m[i]), truth_offsets_m[i]);
    sum_squared_3d_m2 += d.x * d.x + d.y * d.y + d.z * d.z;
  }
  const auto count = static_cast<double>(n);
  error.rmse_3d_m = std::sqrt(sum_squared_3d_m2 / count);
  error.rmse_horizontal_m = std::sqrt(error.fit.sum_squared_m2 / count);
  return error;
}

CheckpointError checkpoint_error(const Trajectory& estimate,
                                 const std::vector<Checkpoint>& checkpoints) {
  require_non_empty(estimate, "checkpoint_error estimate");
  if (checkpoints.size() < 2)
    throw std::invalid_argument("checkpoint_error: needs at least two checkpoints");
  const std::size_t n = checkpoints.size();
  const Vec3 estimate_start_m = position_at(estimate, checkpoints.front().t_s);
  const Checkpoint& first = checkpoints.front();
  std::vector<Vec3> estimate_offsets_m(n);
  std::vector<Vec3> truth_offsets_m(n);
  for (std::size_t i = 0; i < n; ++i) {
    estimate_offsets_m[i] = minus(position_at(estimate, checkpoints[i].t_s), estimate_start_m);
    truth_offsets_m[i] = {checkpoints[i].x_m - first.x_m, checkpoints[i].y_m - first.y_m, 0.0};
  }

  CheckpointError error;
  error.fit = fit_horizontal(estimate_offsets_m, truth_offsets_m);
  error.errors_m.resize(n);
  double sum_after_first_m = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = minus(apply_fit(error.fit, estimate_offsets_m[i]), truth_offsets_m[i]);
    error.errors_m[i] = horizontal_norm_m(d);
    error.max_m = std::max(error.max_m, error.errors_m[i]);
    if (i > 0) sum_after_first_m += error.errors_m[i];
  }
  // The first checkpoint is the pivot and always 0: leaving it out keeps the mean honest.
  error.mean_m = sum_after_first_m / static_cast<double>(n - 1);
  error.final_m = error.errors_m.back();
  return error;
}

}  // namespace pdr::eval
