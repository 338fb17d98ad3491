#include <gtest/gtest.h>

#include "pdr/core/types.h"

TEST(Types, SecondsFromMicrosecondsIsExactForWholeMicroseconds) {
  EXPECT_DOUBLE_EQ(pdr::seconds_from_us(1'500'000), 1.5);
  EXPECT_DOUBLE_EQ(pdr::seconds_from_us(-250), -0.00025);
}

TEST(Types, DefaultQuaternionIsIdentity) {
  const pdr::Quat q;
  EXPECT_EQ(q.w, 1.0);
  EXPECT_EQ(q.x + q.y + q.z, 0.0);
}
