// Accuracy metrics of an estimated trajectory against the three kinds of ground truth in
// ../shared/datasets (closed loop, motion-capture trajectory, floor checkpoints).
// Pure functions: no I/O, no state. Positions are metres, times seconds, z up.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "pdr/core/types.h"

namespace pdr::eval {

/// Positions with their times. Precondition everywhere: t_s.size() == p_m.size(), t_s
/// non-decreasing (equal times are allowed, as in the recordings).
struct Trajectory {
  std::vector<double> t_s;
  std::vector<Vec3> p_m;
  std::vector<Quat> q_nav_from_body;  ///< empty, or one attitude per position (estimates)
};

/// Linear interpolation in time; clamped to the first/last position outside the time span.
/// Equal neighbouring times take the later position. Throws std::invalid_argument if empty.
Vec3 position_at(const Trajectory& trajectory, double t_s);

/// Sum of horizontal distances between successive points, m (z ignored).
double horizontal_path_length_m(const std::vector<Vec3>& points_m);

struct ClosedLoopError {
  double horizontal_m = 0.0;       ///< horizontal distance from first to last position
  double distance_3d_m = 0.0;      ///< 3-D distance from first to last position
  double path_length_m = 0.0;      ///< horizontal length of the walk (see closed_loop_error)
  double horizontal_percent = 0.0; ///< horizontal_m as % of path_length_m (NaN if no path)
  double distance_3d_percent = 0.0;///< distance_3d_m as % of path_length_m (NaN if no path)
};

/// Error of a walk that ends where it began. The path length is the horizontal polyline
/// first position -> each step's rest position -> last position: step positions are where the
/// foot was still, so swing wobble and stance noise do not inflate the length.
/// Throws std::invalid_argument if p_nav_m is empty.
ClosedLoopError closed_loop_error(const std::vector<Vec3>& p_nav_m,
                                  const std::vector<Vec3>& step_p_nav_m);

/// The frames of the truth and of the estimate differ by a heading and, since the sources do
/// not document handedness, possibly a mirror image.
enum class Alignment {
  rotation,  ///< truth = R(yaw) * estimate
  mirror,    ///< truth = R(yaw) * diag(1, -1, 1) * estimate
};

const char* to_string(Alignment alignment);

/// Rotation (and mirror) about the vertical axis mapping estimate offsets onto truth offsets.
struct HorizontalFit {
  Alignment alignment = Alignment::rotation;
  double yaw_rad = 0.0;
  double sum_squared_m2 = 0.0;  ///< horizontal residual after the fit, summed over the points
};

/// Least-squares yaw (closed form: atan2 of the summed cross and dot products of the
/// horizontal offsets), tried without and with the mirror; keeps the smaller residual.
/// Offsets are relative to the common pivot (the start); z is ignored. Sizes must match.
HorizontalFit fit_horizontal(const std::vector<Vec3>& estimate_offsets_m,
                             const std::vector<Vec3>& truth_offsets_m);

/// The least-squares yaw for one alignment (closed form); fit_horizontal tries both.
HorizontalFit fit_yaw(const std::vector<Vec3>& estimate_offsets_m,
                      const std::vector<Vec3>& truth_offsets_m, Alignment alignment);

/// Applies the fit to one offset (mirror first, then yaw); z is kept.
Vec3 apply_fit(const HorizontalFit& fit, const Vec3& estimate_offset_m);

/// Motion capture tracks a marker, not the IMU's sensing point. The two are a fixed offset
/// apart in body axes (the lever arm), so the marker moves relative to the IMU whenever the foot
/// pitches or turns, by up to twice the offset. This fit estimates that offset together with
/// the heading, to tell the rig's geometry apart from the estimator's error.
struct LeverArmFit {
  bool observable = false;      ///< false: the attitude hardly changed, no offset was fitted
  Vec3 lever_body_m;            ///< marker minus IMU, in the estimate's body axes
  HorizontalFit fit;            ///< heading (and mirror) fitted together with the offset
  double rmse_3d_m = 0.0;
  double rmse_horizontal_m = 0.0;
  /// Held-out check: the offset fitted on the first half (by time) scores the second half and
  /// the other way round; only the heading is refitted on the scored half. Pooled over both.
  double held_out_rmse_3d_m = 0.0;
  double held_out_plain_rmse_3d_m = 0.0;  ///< the same halves, heading refitted, no offset
  Vec3 lever_first_half_body_m;
  Vec3 lever_second_half_body_m;
};

struct TrajectoryError {
  double rmse_3d_m = 0.0;
  double rmse_horizontal_m = 0.0;
  HorizontalFit fit;
  std::size_t samples = 0;  ///< truth samples compared
  /// Only when the estimate carries its attitudes (fit_lever_arm).
  std::optional<LeverArmFit> lever_arm;
};

/// RMSE against a truth trajectory, after moving the estimate's start onto the truth's first
/// position and fitting the heading about it. The estimate is interpolated at the truth times.
/// Throws std::invalid_argument if either trajectory is empty.
TrajectoryError trajectory_error(const Trajectory& estimate, const Trajectory& truth);

/// The scoring of trajectory_error (same start, estimate interpolated at the truth times) with
/// a lever arm from the IMU to the marker fitted as well: truth offset = A (estimate offset +
/// (R(t) - R(t0)) l), A the heading (and mirror), R the estimate's attitude (its rotation
/// matrix interpolated linearly, as the positions are). Least squares over l and the heading,
/// alternating the closed form of each. Throws std::invalid_argument if either trajectory is
/// empty or the estimate has no attitude per position.
LeverArmFit fit_lever_arm(const Trajectory& estimate, const Trajectory& truth);

/// A footprint measured on the floor: horizontal position at a time, floor-plan axes.
struct Checkpoint {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
};

struct CheckpointError {
  double mean_m = 0.0;            ///< mean over the checkpoints after the first
  double final_m = 0.0;           ///< error at the last checkpoint
  double max_m = 0.0;
  std::vector<double> errors_m;   ///< one per checkpoint (the first is 0 by construction)
  HorizontalFit fit;
};

/// Horizontal errors at the checkpoint times: the estimate (interpolated) is translated so it
/// is at the first checkpoint at the first checkpoint's time, then rotated (or mirrored and
/// rotated) about it. Throws std::invalid_argument with fewer than 2 checkpoints or an empty
/// estimate.
CheckpointError checkpoint_error(const Trajectory& estimate,
                                 const std::vector<Checkpoint>& checkpoints);

}  // namespace pdr::eval
