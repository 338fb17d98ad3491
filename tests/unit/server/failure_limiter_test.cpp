// Bad tokens limited per address (server/src/failure_limiter.h), with the time passed in.
#include <gtest/gtest.h>

#include "failure_limiter.h"

namespace pdr::server {
namespace {

using namespace std::chrono_literals;
using Clock = FailureLimiter::Clock;

FailureLimiter::Settings small() {
  FailureLimiter::Settings settings;
  settings.max_failures = 3;
  settings.window = 10s;
  settings.penalty = 30s;
  settings.max_addresses = 4;
  return settings;
}

TEST(FailureLimiter, RefusesAnAddressForThePenaltyOnceItFailsMaxTimesInAWindow) {
  FailureLimiter limiter(small());
  const Clock::time_point t0{};
  limiter.failed("10.0.0.1", t0);
  limiter.failed("10.0.0.1", t0 + 1s);
  EXPECT_EQ(limiter.refused_for("10.0.0.1", t0 + 1s), 0s);
  limiter.failed("10.0.0.1", t0 + 2s);
  EXPECT_EQ(limiter.refused_for("10.0.0.1", t0 + 2s), 30s);
  EXPECT_EQ(limiter.refused_for("10.0.0.1", t0 + 31500ms), 1s);  // rounded up, never "0 s" while refused
  EXPECT_EQ(limiter.refused_for("10.0.0.1", t0 + 32s), 0s);
  EXPECT_EQ(limiter.refused_for("10.0.0.2", t0 + 2s), 0s) << "other addresses are not affected";
}

TEST(FailureLimiter, FailuresSpreadWiderThanTheWindowNeverAddUp) {
  FailureLimiter limiter(small());
  const Clock::time_point t0{};
  for (int i = 0; i < 20; ++i) limiter.failed("10.0.0.1", t0 + i * 6s);  // two per window at most
  EXPECT_EQ(limiter.refused_for("10.0.0.1", t0 + 120s), 0s);
}

TEST(FailureLimiter, TracksAtMostMaxAddressesDroppingTheOldest) {
  FailureLimiter limiter(small());
  const Clock::time_point t0{};
  for (int i = 0; i < 3; ++i) limiter.failed("10.0.0.9", t0 + std::chrono::milliseconds(i));
  ASSERT_EQ(limiter.refused_for("10.0.0.9", t0 + 1s), 30s);
  for (int i = 0; i < 100; ++i) limiter.failed("192.168.0." + std::to_string(i), t0 + 1s + std::chrono::milliseconds(i));
  EXPECT_LE(limiter.tracked(), 4u);
}

}  // namespace
}  // namespace pdr::server
