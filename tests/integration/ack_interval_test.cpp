// Coalesced acks (hello `ack_interval_ms`): a device that asks gets cumulative acks at most
// that often, every pose still before the ack that covers it; a resume loses nothing; a device
// that does not ask gets an ack for every frame, as before.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "pdr/proto/binary_frame.h"
#include "pdr/proto/json_codec.h"
#include "process.h"
#include "protocol_client.h"

namespace pdr::test {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kBatch = 10;
constexpr auto kFramePeriod = std::chrono::milliseconds(10);

std::uint32_t frame_count(std::span<const ImuSample> samples) {
  return static_cast<std::uint32_t>((samples.size() + kBatch - 1) / kBatch);
}

// What a device saw, in arrival order.
struct Received {
  std::vector<std::pair<Clock::time_point, std::uint32_t>> acks;  // arrival, seq
  std::map<std::uint32_t, std::vector<Pose>> poses_by_seq;
  std::uint32_t acked_seq = 0;
  std::uint32_t poses_after_their_ack = 0;  // a pose of a frame already acknowledged
  std::vector<proto::ErrorMessage> errors;
};

// Takes every message waiting (or one within `timeout`) and records it.
void drain(wsclient::Client& ws, Received& seen, std::chrono::milliseconds timeout) {
  wsclient::Message message;
  while (!ws.receive(message, timeout)) {
    timeout = std::chrono::milliseconds(0);
    if (message.binary) continue;
    proto::Result<proto::ServerMessage> decoded = proto::decode_server_text(message.payload);
    if (!decoded) continue;
    if (const auto* ack = std::get_if<proto::Ack>(&decoded.value())) {
      seen.acks.emplace_back(Clock::now(), ack->seq);
      seen.acked_seq = std::max(seen.acked_seq, ack->seq);
    } else if (const auto* poses = std::get_if<proto::PosesMessage>(&decoded.value())) {
      if (poses->seq <= seen.acked_seq) ++seen.poses_after_their_ack;
      auto& rows = seen.poses_by_seq[poses->seq];
      rows.insert(rows.end(), poses->poses.begin(), poses->poses.end());
    } else if (const auto* error = std::get_if<proto::ErrorMessage>(&decoded.value())) {
      seen.errors.push_back(*error);
    }
  }
}

// Sends frames first_seq .. last_seq of `samples` one per kFramePeriod, reading meanwhile.
void stream(wsclient::Client& ws, std::span<const ImuSample> samples, std::uint32_t first_seq,
            std::uint32_t last_seq, Received& seen) {
  Clock::time_point due = Clock::now();
  for (std::uint32_t seq = first_seq; seq <= last_seq; ++seq) {
    ASSERT_FALSE(ws.send_binary(proto::encode_binary_frame(seq, frame_samples(samples, seq, kBatch))));
    due += kFramePeriod;
    std::this_thread::sleep_until(due);
    drain(ws, seen, std::chrono::milliseconds(0));
  }
}

// Reads until an ack covers `seq` (or 10 s pass).
bool wait_for_ack(wsclient::Client& ws, Received& seen, std::uint32_t seq) {
  const Clock::time_point give_up = Clock::now() + std::chrono::seconds(10);
  while (seen.acked_seq < seq && Clock::now() < give_up) drain(ws, seen, std::chrono::milliseconds(100));
  return seen.acked_seq >= seq;
}

proto::Hello hello_with_interval(const std::string& device_id, std::optional<std::uint32_t> ms) {
  proto::Hello hello = make_hello(device_id, 0.0);  // a pose per sample: every one is checked
  hello.ack_interval_ms = ms;
  return hello;
}

class AckInterval : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(server_.started()) << server_.transcript(); }
  ServerProcess server_;
};

// A device that can wait 200 ms for its acks streams a frame every 10 ms to `server`.
void expect_coalesced_acks(ServerProcess& server) {
  // GIVEN a device that can wait 200 ms for its acks
  const std::vector<ImuSample>& samples = short_walk();
  const std::uint32_t frames = frame_count(samples);
  TestDevice device(server.port());
  const auto welcome = device.open(hello_with_interval("it-ack-interval", 200));
  ASSERT_TRUE(welcome) << device.describe();
  EXPECT_EQ(welcome->ack_interval_ms, 200u);

  // WHEN it streams a frame every 10 ms
  Received seen;
  const Clock::time_point start = Clock::now();
  stream(device.ws(), samples, 1, frames, seen);
  ASSERT_TRUE(wait_for_ack(device.ws(), seen, frames));
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();

  // THEN acks are coalesced: at most one per interval over the whole stream (the times this
  // client reads them at say little: it reads only between its sends), and the last one
  // covers every frame
  ASSERT_GE(seen.acks.size(), 2u);
  EXPECT_LE(seen.acks.size(), static_cast<std::size_t>(elapsed_s / 0.2) + 2) << elapsed_s << " s";
  EXPECT_LT(seen.acks.size(), frames / 4);
  // AND every pose arrived, before the ack that covers its frame, equal to the estimator's
  EXPECT_EQ(seen.poses_after_their_ack, 0u);
  std::vector<Pose> received;
  for (const auto& [seq, rows] : seen.poses_by_seq) received.insert(received.end(), rows.begin(), rows.end());
  const std::vector<Pose> expected = reference_poses(samples);
  ASSERT_EQ(received.size(), expected.size());
  for (std::size_t i = 0; i < received.size(); ++i) {
    ASSERT_TRUE(poses_near(expected[i], received[i], 1e-9)) << "row " << i;
  }
  EXPECT_TRUE(seen.errors.empty());
  const auto ended = device.end_session();
  ASSERT_TRUE(ended) << device.describe();
  EXPECT_EQ(ended->samples, samples.size());
}

TEST_F(AckInterval, AcksComeAtMostEveryIntervalWithEveryPoseBeforeTheirAck) {
  expect_coalesced_acks(server_);  // SQLite: acks follow commits, estimates wait for them
}

TEST(AckIntervalMemory, AcksComeAtMostEveryIntervalWhereEachFrameCommitsAtOnce) {
  ServerProcess server({"--storage", "memory"});  // without it: an ack for each of the frames
  ASSERT_TRUE(server.started()) << server.transcript();
  expect_coalesced_acks(server);
}

TEST(AckIntervalAbsent, ADeviceThatDoesNotAskGetsAnAckForEveryFrame) {
  // GIVEN a device whose hello has no ack_interval_ms (every client before it), on a server
  // whose store commits at once (SQLite merges the frames of its 200 ms chunk linger into one
  // commit, so one ack, whatever the hello says)
  ServerProcess server({"--storage", "memory"});
  ASSERT_TRUE(server.started()) << server.transcript();
  const std::vector<ImuSample>& samples = short_walk();
  const std::uint32_t frames = frame_count(samples);
  TestDevice device(server.port());
  const auto welcome = device.open(hello_with_interval("it-ack-every-frame", std::nullopt));
  ASSERT_TRUE(welcome) << device.describe();
  EXPECT_EQ(welcome->ack_interval_ms, 0u);

  // WHEN it streams a frame every 10 ms
  Received seen;
  stream(device.ws(), samples, 1, frames, seen);
  ASSERT_TRUE(wait_for_ack(device.ws(), seen, frames));

  // THEN each frame is acknowledged on its own (a few may merge when the client reads late,
  // never most of them)
  EXPECT_GE(seen.acks.size(), frames / 2) << frames << " frames";
  EXPECT_EQ(seen.poses_after_their_ack, 0u);
  EXPECT_TRUE(seen.errors.empty());
}

TEST_F(AckInterval, AResumeAfterADropLosesNothing) {
  // GIVEN a device with 500 ms acks that drops its link with acks still held by the server
  const std::vector<ImuSample>& samples = short_walk();
  const std::uint32_t frames = frame_count(samples);
  const std::uint32_t sent_before_drop = frames / 2;
  TestDevice first(server_.port());
  const auto welcome = first.open(hello_with_interval("it-ack-resume", 500));
  ASSERT_TRUE(welcome) << first.describe();
  Received before;
  stream(first.ws(), samples, 1, sent_before_drop, before);
  first.ws().drop();

  // WHEN it resumes (asking again) and re-sends everything after the last ack it holds
  TestDevice second(server_.port());
  proto::Hello hello = hello_with_interval("it-ack-resume", 500);
  hello.session_id = welcome->session_id;
  const auto resumed = second.open(hello);
  ASSERT_TRUE(resumed) << second.describe();
  EXPECT_TRUE(resumed->resumed);
  EXPECT_GE(resumed->resume_seq, before.acked_seq);
  EXPECT_LE(resumed->resume_seq, sent_before_drop);
  Received after;
  stream(second.ws(), samples, before.acked_seq + 1, frames, after);
  ASSERT_TRUE(wait_for_ack(second.ws(), after, frames));

  // THEN every sample was applied exactly once, and every frame sent on the new link has its
  // poses there (those applied on the old one came, or were held, on the old one)
  const auto ended = second.end_session();
  ASSERT_TRUE(ended) << second.describe();
  EXPECT_EQ(ended->samples, samples.size());
  EXPECT_EQ(ended->last_seq, frames);
  for (std::uint32_t seq = sent_before_drop + 1; seq <= frames; ++seq) {
    EXPECT_TRUE(after.poses_by_seq.contains(seq)) << "no poses for frame " << seq;
  }
  EXPECT_TRUE(after.errors.empty());
}

}  // namespace
}  // namespace pdr::test
