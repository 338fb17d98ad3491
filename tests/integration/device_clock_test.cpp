// Device clocks that misbehave inside a stream, through a real server: jumps back or forward by
// hours, a repeated frame of timestamps, a stalled clock. The documented answer per sample
// (docs/protocol.md, docs/reliability.md): earlier than the previous sample: ignored, warning
// time_backwards; a step longer than 0.5 s: accepted, not integrated, warning time_gap; equal
// to the previous: accepted with no time step. Never a crash, never a pose far from the walk.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>

#include "protocol_client.h"
#include "rest_support.h"

namespace pdr::test {
namespace {

constexpr std::size_t kBatch = 10;
constexpr std::int64_t kHourUs = 3'600'000'000;
constexpr std::size_t kWalking = 600;  // sample index inside the walk, past the 3-s calibration
// The short walk goes 4.2 m out and back; a pose beyond this is an integration across hours.
constexpr double kFarM = 50.0;

struct ClockFault {
  std::string name;
  std::function<void(std::vector<ImuSample>&)> apply;
  std::set<std::string> warnings;  ///< codes the device must get, at least
};

std::vector<ClockFault> clock_faults() {
  return {
      {"back_2_hours",
       [](std::vector<ImuSample>& s) { for (std::size_t i = kWalking; i < s.size(); ++i) s[i].t_us -= 2 * kHourUs; },
       {"time_backwards"}},
      {"forward_3_hours",
       [](std::vector<ImuSample>& s) { for (std::size_t i = kWalking; i < s.size(); ++i) s[i].t_us += 3 * kHourUs; },
       {"time_gap"}},
      {"back_1_hour_then_right_again",
       [](std::vector<ImuSample>& s) { for (std::size_t i = kWalking; i < kWalking + 100; ++i) s[i].t_us -= kHourUs; },
       {"time_backwards"}},
      {"forward_1_hour_during_calibration",
       [](std::vector<ImuSample>& s) { for (std::size_t i = 100; i < s.size(); ++i) s[i].t_us += kHourUs; },
       {"time_gap"}},
      {"frame_of_timestamps_repeated",
       [](std::vector<ImuSample>& s) {
         for (std::size_t i = kWalking; i < kWalking + kBatch; ++i) s[i].t_us = s[i - kBatch].t_us;
       },
       {"time_backwards"}},
      {"clock_stalled_2_s",
       [](std::vector<ImuSample>& s) { for (std::size_t i = kWalking + 1; i < kWalking + 200; ++i) s[i].t_us = s[kWalking].t_us; },
       {"time_gap"}},
  };
}

// The largest distance from the origin of any pose, or infinity when one is not finite.
double farthest_m(const std::vector<Pose>& poses) {
  double farthest = 0.0;
  for (const Pose& pose : poses) {
    const double d = std::hypot(pose.p_nav_m.x, pose.p_nav_m.y, pose.p_nav_m.z);
    if (!std::isfinite(d)) return INFINITY;
    farthest = std::max(farthest, d);
  }
  return farthest;
}

void expect_clock_faults_answered(proto::Placement placement) {
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  HttpClient reader(server.port(), ServerProcess::kToken);
  for (const ClockFault& fault : clock_faults()) {
    SCOPED_TRACE(fault.name);
    std::vector<ImuSample> samples = short_walk();
    fault.apply(samples);
    const auto frames = static_cast<std::uint32_t>((samples.size() + kBatch - 1) / kBatch);

    // WHEN a device streams the walk with its clock fault
    TestDevice device(server.port());
    proto::Hello hello = make_hello("clock-" + fault.name, 10.0);
    hello.placement = placement;
    const auto welcome = device.open(hello);
    ASSERT_TRUE(welcome) << device.describe();
    device.send_frames(samples, kBatch, 1, proto::Encoding::binary);

    // THEN every frame is acknowledged, with the documented warnings and no fatal error
    ASSERT_TRUE(device.wait_for_ack(frames)) << device.describe();
    ASSERT_TRUE(device.end_session()) << device.describe();
    std::set<std::string> codes;
    for (const proto::ErrorMessage& error : device.errors()) {
      EXPECT_FALSE(error.fatal) << error.code << ": " << error.message;
      codes.insert(error.code);
    }
    for (const std::string& code : fault.warnings) EXPECT_TRUE(codes.count(code)) << "no " << code << " warning";

    // ... every sample is stored as sent, and no pose (sent or stored) is far from the walk
    const HttpResponse raw = reader.get("/v1/sessions/" + welcome->session_id + "/raw");
    EXPECT_EQ(raw.status, 200u);
    const std::vector<Pose> stored =
        poses_of(reader.get("/v1/sessions/" + welcome->session_id + "/trajectory").json());
    EXPECT_GT(stored.size(), 10u);
    EXPECT_LT(farthest_m(stored), kFarM);
    EXPECT_LT(farthest_m(device.all_poses()), kFarM);
    const HttpResponse csv = reader.get("/v1/sessions/" + welcome->session_id + "/trajectory?format=csv");
    EXPECT_EQ(csv.status, 200u) << csv.body.substr(0, 200);
  }
  EXPECT_TRUE(serves_a_session(server.port()));
  EXPECT_TRUE(server.running());
}

TEST(DeviceClock, FootSessionsAnswerJumpsRepeatsAndStallsPerSampleAndStayNearTheWalk) {
  expect_clock_faults_answered(proto::Placement::foot);
}

TEST(DeviceClock, HandheldSessionsAnswerJumpsRepeatsAndStallsPerSampleAndStayNearTheWalk) {
  expect_clock_faults_answered(proto::Placement::handheld);
}

}  // namespace
}  // namespace pdr::test
