// Rotation helpers shared by the mechanisations (internal to pdr::core).
// Quaternions are Hamilton, q_nav_from_body (see pdr/core/types.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "pdr/core/types.h"

namespace pdr::detail {

inline Eigen::Vector3d to_eigen(const Vec3& v) { return {v.x, v.y, v.z}; }
inline Vec3 to_vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline Quat to_quat(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Exact exponential map of a rotation vector (rad) to a unit quaternion. Below 1e-4 rad the
/// series is used: its truncation error (angle^4/3840) is below double rounding there.
inline Eigen::Quaterniond quat_exp(const Eigen::Vector3d& rotation_rad) {
  const double angle = rotation_rad.norm();
  double w = 0.0;
  double k = 0.0;  // sin(angle/2)/angle
  if (angle < 1e-4) {
    const double a2 = angle * angle;
    w = 1.0 - a2 / 8.0;
    k = 0.5 - a2 / 48.0;
  } else {
    w = std::cos(0.5 * angle);
    k = std::sin(0.5 * angle) / angle;
  }
  return {w, k * rotation_rad.x(), k * rotation_rad.y(), k * rotation_rad.z()};
}

/// Rodrigues' coefficients a = sin(angle)/angle and b = (1 - cos(angle))/angle^2 from
/// angle^2. Per-sample rotations are small, so below kSeriesMaxAngle2 they come from their
/// Taylor series (no sqrt, sin, cos or division): the first omitted terms, angle^12/13! and
/// angle^12/14!, are below 1e-17 there, under double rounding, so this is still the exact map.
struct RodriguesCoefficients {
  double a = 1.0;
  double b = 0.5;
};

inline RodriguesCoefficients rodrigues_coefficients(double angle2_rad2) {
  constexpr double kSeriesMaxAngle2 = 0.0625;  // (0.25 rad)^2: 25 rad/s at 100 Hz
  const double x = angle2_rad2;
  if (x < kSeriesMaxAngle2) {
    // sum (-x)^n/(2n+1)! and sum (-x)^n/(2n+2)!, n = 0..5, in pairs (Estrin's scheme: three
    // short independent chains instead of one long Horner chain); constants, not divisions.
    const double x2 = x * x;
    const double x4 = x2 * x2;
    const double a = (1.0 - x * (1.0 / 6.0)) + x2 * ((1.0 / 120.0) - x * (1.0 / 5040.0)) +
                     x4 * ((1.0 / 362880.0) - x * (1.0 / 39916800.0));
    const double b = (0.5 - x * (1.0 / 24.0)) + x2 * ((1.0 / 720.0) - x * (1.0 / 40320.0)) +
                     x4 * ((1.0 / 3628800.0) - x * (1.0 / 479001600.0));
    return {a, b};
  }
  const double angle = std::sqrt(x);
  return {std::sin(angle) / angle, (1.0 - std::cos(angle)) / x};
}

/// Exact exponential map to a rotation matrix (Rodrigues): I + a K + b K^2 with K = [v]x,
/// written out entry by entry (K^2 = v v^T - |v|^2 I).
inline Eigen::Matrix3d rotation_exp(const Eigen::Vector3d& rotation_rad) {
  const double vx = rotation_rad.x();
  const double vy = rotation_rad.y();
  const double vz = rotation_rad.z();
  const RodriguesCoefficients c = rodrigues_coefficients(rotation_rad.squaredNorm());
  const double bxy = c.b * vx * vy;
  const double bxz = c.b * vx * vz;
  const double byz = c.b * vy * vz;
  Eigen::Matrix3d r;
  r << 1.0 - c.b * (vy * vy + vz * vz), bxy - c.a * vz, bxz + c.a * vy,
       bxy + c.a * vz, 1.0 - c.b * (vx * vx + vz * vz), byz - c.a * vx,
       bxz - c.a * vy, byz + c.a * vx, 1.0 - c.b * (vx * vx + vy * vy);
  return r;
}

/// Unit quaternion of a rotation matrix (Shepperd: the largest of w, x, y, z is taken from the
/// diagonal, the others from off-diagonal sums). Every component is built scaled by the same
/// positive factor and the vector is then normalised once: one sqrt and one division instead
/// of Eigen's two of each, same signs (w >= 0 when the trace is positive).
inline Eigen::Quaterniond quat_from_rotation(const Eigen::Matrix3d& m) {
  const double trace = m.trace();
  Eigen::Vector4d v;  // (w, x, y, z) times 4 x the component taken from the diagonal
  if (trace > 0.0) {
    v << trace + 1.0, m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1);
  } else if (m(0, 0) >= m(1, 1) && m(0, 0) >= m(2, 2)) {
    v << m(2, 1) - m(1, 2), 1.0 + m(0, 0) - m(1, 1) - m(2, 2), m(0, 1) + m(1, 0),
        m(0, 2) + m(2, 0);
  } else if (m(1, 1) >= m(2, 2)) {
    v << m(0, 2) - m(2, 0), m(0, 1) + m(1, 0), 1.0 + m(1, 1) - m(0, 0) - m(2, 2),
        m(1, 2) + m(2, 1);
  } else {
    v << m(1, 0) - m(0, 1), m(0, 2) + m(2, 0), m(1, 2) + m(2, 1),
        1.0 + m(2, 2) - m(0, 0) - m(1, 1);
  }
  v *= 1.0 / v.norm();
  return {v(0), v(1), v(2), v(3)};
}

/// Roll/pitch of the body from the specific force it measures at rest (yaw = 0):
/// f_body = R_nav_from_body^T * (0, 0, g).
inline Eigen::Quaterniond attitude_from_gravity(const Eigen::Vector3d& f_body_mps2,
                                                double* roll_rad = nullptr,
                                                double* pitch_rad = nullptr) {
  const double roll = std::atan2(f_body_mps2.y(), f_body_mps2.z());
  const double pitch = std::atan2(-f_body_mps2.x(), std::hypot(f_body_mps2.y(), f_body_mps2.z()));
  if (roll_rad) *roll_rad = roll;
  if (pitch_rad) *pitch_rad = pitch;
  return Eigen::Quaterniond(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
}

}  // namespace pdr::detail
