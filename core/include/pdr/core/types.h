// Plain value types shared by every layer. No Eigen here, so that proto/, storage/ and server/
// can include them without pulling heavy headers.
//
// Conventions (written once, used everywhere):
// - Units are SI: metres, metres per second, m/s^2, radians, rad/s. Time is integer
//   microseconds (`t_us`) on the device's own clock; the estimator only uses differences.
// - Body frame: the sensor's own axes, as the device reports them.
// - Navigation frame: local level, z up (against gravity), x and y horizontal; x is the
//   body's initial heading projected on the horizontal plane; origin at the first position.
// - Quaternions are Hamilton, scalar first (w, x, y, z); `q_nav_from_body` rotates a vector
//   given in body axes into navigation axes: v_nav = q * v_body * q^-1.
#pragma once

#include <cmath>
#include <cstdint>

namespace pdr {

struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

/// No NaN or infinity in any component.
inline bool is_finite(const Vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

struct Quat {
  double w = 1.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

/// One raw IMU reading in body axes.
struct ImuSample {
  std::int64_t t_us = 0;  ///< device time, microseconds
  Vec3 accel_mps2;        ///< specific force, gravity included, m/s^2
  Vec3 gyro_radps;        ///< angular rate, raw (bias not removed), rad/s
  // Optional, last, and with default initialisers, so that `{t_us, accel, gyro}` still compiles
  // warning-free (-Wmissing-field-initializers skips members that have one).
  Vec3 mag_uT{};          ///< magnetic field, body axes, microtesla; meaningful if has_mag
  bool has_mag = false;   ///< the device sent a magnetometer reading with this sample
};

/// Estimate after one sample.
struct Pose {
  std::int64_t t_us = 0;
  Vec3 p_nav_m;           ///< position in the navigation frame, metres
  Vec3 v_nav_mps;         ///< velocity in the navigation frame, m/s
  Quat q_nav_from_body;   ///< attitude
  bool stance = false;    ///< zero-velocity detector says the foot is at rest
};

/// Emitted once per detected step (foot-mounted: one per stance of the instrumented foot).
struct Step {
  std::int64_t t_us = 0;  ///< time the stance began
  std::uint32_t index = 0;  ///< 1 for the first step of the session
  Vec3 p_nav_m;           ///< where the foot came to rest
  double length_m = 0.0;  ///< horizontal distance from the previous rest position
};

inline constexpr double kSecondsPerMicrosecond = 1e-6;

inline double seconds_from_us(std::int64_t t_us) {
  return static_cast<double>(t_us) * kSecondsPerMicrosecond;
}

}  // namespace pdr
