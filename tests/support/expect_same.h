// Field-by-field equality of samples and poses in tests: gtest failures name the field that
// differs. Exact comparison: for round trips (codecs, storage) that must lose nothing.
// Header-only (gtest comes from the test target that includes it).
#pragma once

#include <gtest/gtest.h>

#include "pdr/core/types.h"

namespace pdr::test {

inline void expect_same(const ImuSample& a, const ImuSample& b) {
  EXPECT_EQ(a.t_us, b.t_us);
  EXPECT_EQ(a.accel_mps2.x, b.accel_mps2.x);
  EXPECT_EQ(a.accel_mps2.y, b.accel_mps2.y);
  EXPECT_EQ(a.accel_mps2.z, b.accel_mps2.z);
  EXPECT_EQ(a.gyro_radps.x, b.gyro_radps.x);
  EXPECT_EQ(a.gyro_radps.y, b.gyro_radps.y);
  EXPECT_EQ(a.gyro_radps.z, b.gyro_radps.z);
}

inline void expect_same(const Pose& a, const Pose& b) {
  EXPECT_EQ(a.t_us, b.t_us);
  EXPECT_EQ(a.p_nav_m.x, b.p_nav_m.x);
  EXPECT_EQ(a.p_nav_m.y, b.p_nav_m.y);
  EXPECT_EQ(a.p_nav_m.z, b.p_nav_m.z);
  EXPECT_EQ(a.v_nav_mps.x, b.v_nav_mps.x);
  EXPECT_EQ(a.v_nav_mps.y, b.v_nav_mps.y);
  EXPECT_EQ(a.v_nav_mps.z, b.v_nav_mps.z);
  EXPECT_EQ(a.q_nav_from_body.w, b.q_nav_from_body.w);
  EXPECT_EQ(a.q_nav_from_body.x, b.q_nav_from_body.x);
  EXPECT_EQ(a.q_nav_from_body.y, b.q_nav_from_body.y);
  EXPECT_EQ(a.q_nav_from_body.z, b.q_nav_from_body.z);
  EXPECT_EQ(a.stance, b.stance);
}

}  // namespace pdr::test
