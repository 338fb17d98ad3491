// The session state machine without sockets: sequence numbers (apply once, acknowledge again,
// refuse gaps), output-rate selection, unit conversion, warnings, and the in-memory store.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "expect_same.h"
#include "pdr/core/estimator.h"
#include "stream/session_state.h"
#include "stream/session_store.h"

namespace pdr::server {
namespace {

constexpr std::int64_t kPeriodUs = 10'000;  // 100 Hz

// A still start (calibration) then a gently swinging motion, deterministic.
std::vector<ImuSample> walk(std::size_t count, std::int64_t t0_us = 0) {
  std::vector<ImuSample> samples;
  for (std::size_t i = 0; i < count; ++i) {
    const double t_s = static_cast<double>(i) * 0.01;
    const double swing = i < 150 ? 0.0 : std::sin(2.0 * std::numbers::pi * t_s);
    samples.push_back({t0_us + static_cast<std::int64_t>(i) * kPeriodUs,
                       {0.3 * swing, 0.1 * swing, 9.81 + 2.0 * swing},
                       {0.002 + 1.5 * swing, -0.001, 0.0005 + 0.2 * swing}});
  }
  return samples;
}

proto::SampleBatch frame(std::uint32_t seq, const std::vector<ImuSample>& all, std::size_t first,
                         std::size_t count) {
  const auto begin = all.begin() + static_cast<std::ptrdiff_t>(first);
  return {seq, std::vector<ImuSample>(begin, begin + static_cast<std::ptrdiff_t>(count))};
}

SessionParams params(double output_rate_hz) {
  SessionParams p;
  p.session_id = "s1";
  p.device_id = "d1";
  p.sample_rate_hz = 100.0;
  p.output_rate_hz = output_rate_hz;
  return p;
}

TEST(SessionState, AppliesFramesInOrderAndAcknowledgesAfterCommit) {
  SessionState state(params(10));
  const auto samples = walk(30);
  const auto out = state.apply(frame(1, samples, 0, 10));
  EXPECT_EQ(out.kind, SessionState::FrameKind::applied);
  EXPECT_EQ(out.samples.size(), 10u);
  EXPECT_EQ(state.accepted_seq(), 1u);
  EXPECT_EQ(state.acked_seq(), 0u);  // not before storage says so
  EXPECT_FALSE(state.all_committed());
  EXPECT_EQ(state.commit(1), 1u);
  EXPECT_TRUE(state.all_committed());
  EXPECT_EQ(state.apply(frame(2, samples, 10, 10)).kind, SessionState::FrameKind::applied);
  EXPECT_EQ(state.commit(5), 1u) << "a commit beyond what was accepted is ignored";
  EXPECT_EQ(state.commit(2), 2u);
  EXPECT_EQ(state.samples_applied(), 20u);
}

TEST(SessionState, DuplicatesAreRecognisedAndNotAppliedTwice) {
  SessionState state(params(0));
  const auto samples = walk(30);
  state.apply(frame(1, samples, 0, 10));
  state.apply(frame(2, samples, 10, 10));
  const auto again = state.apply(frame(2, samples, 10, 10));
  EXPECT_EQ(again.kind, SessionState::FrameKind::duplicate);
  EXPECT_TRUE(again.poses.empty());
  EXPECT_EQ(state.apply(frame(1, samples, 0, 10)).kind, SessionState::FrameKind::duplicate);
  EXPECT_EQ(state.samples_applied(), 20u);
  EXPECT_EQ(state.accepted_seq(), 2u);
}

TEST(SessionState, GapsAreRefusedWithoutChangingState) {
  SessionState state(params(0));
  const auto samples = walk(30);
  state.apply(frame(1, samples, 0, 10));
  const auto gap = state.apply(frame(3, samples, 20, 10));
  EXPECT_EQ(gap.kind, SessionState::FrameKind::gap);
  EXPECT_EQ(gap.expected_seq, 2u);
  EXPECT_EQ(state.accepted_seq(), 1u);
  EXPECT_EQ(state.samples_applied(), 10u);
  EXPECT_EQ(state.apply(frame(2, samples, 10, 10)).kind, SessionState::FrameKind::applied);
}

// GIVEN one recording WHEN it goes through the session in uneven frames, with a resume that
// re-sends frames in between, THEN the poses are exactly the estimator's own, one per sample.
TEST(SessionState, EveryPoseAtRateZeroEqualsTheEstimatorRunDirectly) {
  const auto samples = walk(1200);
  Estimator direct(params(0).settings);
  std::vector<Pose> expected;
  for (const ImuSample& s : samples) expected.push_back(direct.update(s).pose);

  SessionState state(params(0));
  std::vector<Pose> received;
  std::size_t first = 0;
  std::uint32_t seq = 1;
  for (std::size_t size : {1, 7, 100, 13, 250, 29, 400, 400}) {
    size = std::min(size, samples.size() - first);
    if (size == 0) break;
    auto out = state.apply(frame(seq, samples, first, size));
    ASSERT_EQ(out.kind, SessionState::FrameKind::applied);
    received.insert(received.end(), out.poses.begin(), out.poses.end());
    if (seq == 3) {  // a resume that starts one frame too early
      EXPECT_EQ(state.apply(frame(seq, samples, first, size)).kind, SessionState::FrameKind::duplicate);
    }
    first += size;
    ++seq;
  }
  ASSERT_EQ(received.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) test::expect_same(received[i], expected[i]);
}

TEST(SessionState, OutputRateSelectsOnePosePerIntervalOfDeviceTime) {
  SessionState state(params(10));
  const auto samples = walk(1000, 5'000'000);
  std::vector<Pose> poses;
  for (std::uint32_t seq = 1; seq <= 100; ++seq) {
    auto out = state.apply(frame(seq, samples, (seq - 1) * 10, 10));
    poses.insert(poses.end(), out.poses.begin(), out.poses.end());
  }
  ASSERT_EQ(poses.size(), 100u) << "10 s at 10 Hz";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(poses[i].t_us, 5'000'000 + static_cast<std::int64_t>(i) * 100'000);
  }
  const std::optional<Pose> last = state.take_unsent_last_pose();
  ASSERT_TRUE(last.has_value()) << "the final sample was not on the 10 Hz grid";
  EXPECT_EQ(last->t_us, samples.back().t_us);
  EXPECT_FALSE(state.take_unsent_last_pose().has_value()) << "given once";
}

TEST(SessionState, AccelInGAndGyroInDegreesGiveTheSameTrajectory) {
  const auto si = walk(400);
  std::vector<ImuSample> device_units = si;
  for (ImuSample& s : device_units) {
    s.accel_mps2 = {s.accel_mps2.x / proto::kStandardGravityMps2, s.accel_mps2.y / proto::kStandardGravityMps2,
                    s.accel_mps2.z / proto::kStandardGravityMps2};
    s.gyro_radps = {s.gyro_radps.x * 180.0 / std::numbers::pi, s.gyro_radps.y * 180.0 / std::numbers::pi,
                    s.gyro_radps.z * 180.0 / std::numbers::pi};
  }
  SessionParams converted = params(0);
  converted.accel_unit = proto::AccelUnit::g;
  converted.gyro_unit = proto::GyroUnit::degps;
  SessionState a(params(0));
  SessionState b(converted);
  const auto pa = a.apply(frame(1, si, 0, si.size())).poses;
  const auto pb = b.apply(frame(1, device_units, 0, device_units.size())).poses;
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_NEAR(pa.back().p_nav_m.x, pb.back().p_nav_m.x, 1e-9);
  EXPECT_NEAR(pa.back().q_nav_from_body.z, pb.back().q_nav_from_body.z, 1e-9);
}

TEST(SessionState, BadSamplesGiveOneWarningPerCodeAndFrame) {
  SessionState state(params(0));
  auto samples = walk(20);
  samples[3].gyro_radps.x = std::numeric_limits<double>::quiet_NaN();
  samples[4].accel_mps2.z = std::numeric_limits<double>::infinity();
  samples[8].t_us = samples[2].t_us;  // backwards
  const auto out = state.apply(frame(1, samples, 0, 10));
  ASSERT_EQ(out.kind, SessionState::FrameKind::applied);
  ASSERT_EQ(out.warnings.size(), 2u);
  EXPECT_EQ(out.warnings[0].code, proto::ErrorCode::sample_nonfinite);
  EXPECT_NE(out.warnings[0].message.find("2 samples"), std::string::npos) << out.warnings[0].message;
  EXPECT_EQ(out.warnings[1].code, proto::ErrorCode::time_backwards);
  EXPECT_EQ(out.poses.size(), 10u) << "one pose per sample, rejected ones included (as pdr-track)";
  EXPECT_TRUE(state.apply(frame(2, samples, 10, 10)).warnings.empty());
}

TEST(SessionState, ReadingsBeyondAnyImusRangeAreOneWarningAndStoredAsSent) {
  SessionState state(params(0));
  auto samples = walk(10);
  samples[3].accel_mps2.z = 1e300;
  samples[7].gyro_radps.x = -1e6;
  const auto out = state.apply(frame(1, samples, 0, 10));
  ASSERT_EQ(out.kind, SessionState::FrameKind::applied);
  ASSERT_EQ(out.warnings.size(), 1u);
  EXPECT_EQ(out.warnings[0].code, proto::ErrorCode::sample_out_of_range);
  EXPECT_NE(out.warnings[0].message.find("2 samples beyond"), std::string::npos) << out.warnings[0].message;
  EXPECT_FALSE(proto::is_fatal(proto::ErrorCode::sample_out_of_range));
  ASSERT_EQ(out.samples.size(), 10u) << "stored as sent: a rebuild ignores them the same way";
  EXPECT_EQ(out.samples[3].accel_mps2.z, 1e300);
  for (const Pose& pose : out.poses) EXPECT_LT(std::abs(pose.p_nav_m.x), 1.0);
}

TEST(SessionState, ANonFiniteMagnetometerReadingIsDroppedButItsSampleIsKept) {
  SessionState state(params(0));
  auto samples = walk(10);
  for (ImuSample& s : samples) {
    s.mag_uT = {20.0, 3.0, -40.0};
    s.has_mag = true;
  }
  samples[2].mag_uT.y = std::numeric_limits<double>::quiet_NaN();
  samples[5].mag_uT.z = -std::numeric_limits<double>::infinity();
  const auto out = state.apply(frame(1, samples, 0, 10));
  ASSERT_EQ(out.kind, SessionState::FrameKind::applied);
  ASSERT_EQ(out.warnings.size(), 1u);
  EXPECT_EQ(out.warnings[0].code, proto::ErrorCode::sample_nonfinite);
  EXPECT_NE(out.warnings[0].message.find("2 samples"), std::string::npos) << out.warnings[0].message;
  // What is stored: every sample, the two without their reading, nothing non-finite
  ASSERT_EQ(out.samples.size(), 10u);
  for (std::size_t i = 0; i < out.samples.size(); ++i) {
    EXPECT_EQ(out.samples[i].has_mag, i != 2 && i != 5) << i;
    EXPECT_TRUE(std::isfinite(out.samples[i].mag_uT.y) && std::isfinite(out.samples[i].mag_uT.z)) << i;
  }
}

TEST(SessionState, ANonFiniteSampleAndANonFiniteMagnetometerShareOneWarning) {
  SessionState state(params(0));
  auto samples = walk(10);
  for (ImuSample& s : samples) {
    s.mag_uT = {20.0, 3.0, -40.0};
    s.has_mag = true;
  }
  samples[1].accel_mps2.x = std::numeric_limits<double>::quiet_NaN();
  samples[6].mag_uT.x = std::numeric_limits<double>::infinity();
  const auto out = state.apply(frame(1, samples, 0, 10));
  ASSERT_EQ(out.kind, SessionState::FrameKind::applied);
  ASSERT_EQ(out.warnings.size(), 1u) << "one warning per code and frame";
  EXPECT_EQ(out.warnings[0].code, proto::ErrorCode::sample_nonfinite);
  EXPECT_NE(out.warnings[0].message.find("1 sample with NaN or infinity ignored"), std::string::npos)
      << out.warnings[0].message;
  EXPECT_NE(out.warnings[0].message.find("1 sample with a NaN or infinite magnetometer"), std::string::npos)
      << out.warnings[0].message;
  EXPECT_FALSE(out.samples[6].has_mag);
}

TEST(SessionState, RateMismatchIsReportedOnceAfterTwoSeconds) {
  SessionState state(params(10));
  std::vector<ImuSample> slow;
  for (int i = 0; i < 200; ++i) slow.push_back({i * 20'000, {0, 0, 9.81}, {0, 0, 0}});  // 50 Hz
  std::size_t warnings = 0;
  for (std::uint32_t seq = 1; seq <= 20; ++seq) {
    for (const auto& w : state.apply(frame(seq, slow, (seq - 1) * 10, 10)).warnings) {
      EXPECT_EQ(w.code, proto::ErrorCode::rate_mismatch);
      EXPECT_NE(w.message.find("50 Hz"), std::string::npos) << w.message;
      ++warnings;
    }
  }
  EXPECT_EQ(warnings, 1u);
}

TEST(SessionState, CalibrationChangeIsReportedOnce) {
  SessionState state(params(10));
  const auto samples = walk(300);
  std::size_t changes = 0;
  for (std::uint32_t seq = 1; seq <= 30; ++seq) {
    const auto out = state.apply(frame(seq, samples, (seq - 1) * 10, 10));
    if (out.calibration_changed) {
      ++changes;
      EXPECT_EQ(out.calibration_changed->status, CalibrationStatus::calibrated);
    }
  }
  EXPECT_EQ(changes, 1u);
  EXPECT_EQ(state.welcome(true, {}).calibration, CalibrationStatus::calibrated);
}

TEST(SessionState, WelcomeCarriesTheResumePointAndSettings) {
  proto::Hello hello;
  hello.device_id = "foot-7";
  hello.sample_rate_hz = 200;
  hello.mode = Mode::seed;
  hello.calibration = false;
  SessionState state(session_params(hello, "abc", 10.0));
  EXPECT_EQ(state.params().output_rate_hz, 10.0) << "the server default";
  EXPECT_EQ(state.params().settings.mode, Mode::seed);
  EXPECT_FALSE(state.params().settings.calibration.enabled);
  const auto samples = walk(20);
  state.apply(frame(1, samples, 0, 10));
  state.commit(1);
  const proto::Welcome w = state.welcome(true, proto::Limits{});
  EXPECT_EQ(w.session_id, "abc");
  EXPECT_EQ(w.resume_seq, 1u);
  EXPECT_TRUE(w.resumed);
  EXPECT_EQ(w.mode, Mode::seed);
  hello.output_rate_hz = 0.0;
  EXPECT_EQ(session_params(hello, "x", 10.0).output_rate_hz, 0.0) << "the device's choice";
}

TEST(SessionState, HostileTimeStampsDoNotOverflow) {
  SessionState state(params(10));
  std::vector<ImuSample> samples{{-(std::int64_t{1} << 60), {0, 0, 9.81}, {0, 0, 0}},
                                 {std::int64_t{1} << 60, {0, 0, 9.81}, {0, 0, 0}},
                                 {0, {0, 0, 9.81}, {0, 0, 0}}};
  const auto out = state.apply(frame(1, samples, 0, 3));
  EXPECT_EQ(out.kind, SessionState::FrameKind::applied);
  EXPECT_FALSE(out.poses.empty());
}

TEST(InMemorySessionStore, KeepsEverySeqOnceAndCommitsInline) {
  InMemorySessionStore store(InMemorySessionStore::Options{true});
  StoreResult opened = StoreResult::failed;
  store.open_session(SessionStart{"s", "d", 100, proto::Placement::foot, {}, 10, 0},
                     [&opened](StoreResult result) { opened = result; });
  EXPECT_EQ(opened, StoreResult::ok) << "memory commits the session's row at once";
  const auto samples = walk(20);
  std::vector<std::uint32_t> committed;
  for (std::uint32_t seq = 1; seq <= 2; ++seq) {
    FrameRecord frame;
    frame.session_id = "s";
    frame.seq = seq;
    frame.samples = std::span(samples).subspan((seq - 1) * 10, 10);
    store.append_frame(frame, [&committed, seq](StoreResult result) {
      if (result == StoreResult::ok) committed.push_back(seq);
    });
  }
  EXPECT_EQ(committed, (std::vector<std::uint32_t>{1, 2}));
  store.close_session("s", SessionSummary{2, 20, 0, 0.0, {}, true});
  const auto record = store.record("s");
  EXPECT_EQ(record.seqs, (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(record.samples.size(), 20u);
  EXPECT_TRUE(record.closed);
  InMemorySessionStore counts_only;
  counts_only.open_session(SessionStart{"t", "d", 100, proto::Placement::foot, {}, 10, 0}, {});
  counts_only.close_session("t", {});
  EXPECT_EQ(counts_only.session_count(), 0u) << "closed sessions are forgotten";
}

}  // namespace
}  // namespace pdr::server
