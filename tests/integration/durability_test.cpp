// The durability contract over real processes and real SQLite files: kill -9 in the middle of
// a stream loses nothing acknowledged, and the resumed session's trajectory is the one an
// uninterrupted run gives; a full or read-only database refuses ingest with a stable code and
// still serves reads.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <thread>

#include "pdr/sim/foot_walk.h"
#include "protocol_client.h"
#include "rest_support.h"

namespace pdr::test {
namespace {

constexpr std::size_t kBatch = 10;

std::uint32_t frame_count(std::size_t samples) { return static_cast<std::uint32_t>((samples + kBatch - 1) / kBatch); }

TEST(Durability, KillNineMidStreamLosesNothingAcknowledgedAndResumesIdentically) {
  // GIVEN a device streaming into a server that is killed with frames in flight
  TempDir data;
  const std::vector<ImuSample>& samples = short_walk();
  const std::uint32_t frames = frame_count(samples.size());
  const std::uint32_t sent_before_kill = frames * 2 / 3;
  std::string session_id;
  std::uint32_t acked_before_kill = 0;
  {
    ServerProcess first(ExistingDataDir{data.path()});
    ASSERT_TRUE(first.started()) << first.transcript();
    TestDevice device(first.port());
    const auto welcome = device.open(make_hello("dur-device", 10.0));
    ASSERT_TRUE(welcome);
    session_id = welcome->session_id;
    device.send_frames(std::span(samples).first(frames / 3 * kBatch), kBatch, 1, proto::Encoding::binary);
    ASSERT_TRUE(device.wait_for_ack(frames / 3));
    // More frames, not waited for: some are committed, some not, when the kill comes.
    device.send_frames(std::span(samples).first(sent_before_kill * kBatch), kBatch, frames / 3 + 1,
                       proto::Encoding::binary);
    device.read_one();
    acked_before_kill = device.acked_seq();
    first.send_signal(SIGKILL);
    EXPECT_EQ(first.wait().signal, SIGKILL);
  }

  // WHEN the server restarts on the same data directory
  ServerProcess second(ExistingDataDir{data.path()});
  ASSERT_TRUE(second.started()) << second.transcript();
  const std::string reader_token = cli_token(data.path(), "read");
  HttpClient reader(second.port(), reader_token);
  const auto stored = reader.get("/v1/sessions/" + session_id).json();
  EXPECT_EQ(stored["status"], "interrupted");
  const std::vector<ImuSample> kept = stored_samples(reader, session_id);
  EXPECT_GE(kept.size(), std::size_t{acked_before_kill} * kBatch) << "every acknowledged sample is stored";

  // ... and the device resumes its session and sends the rest
  proto::Hello hello = make_hello("dur-device", 10.0);
  hello.session_id = session_id;
  TestDevice resumed(second.port());
  const auto welcome = resumed.open(hello);
  ASSERT_TRUE(welcome) << "close " << resumed.close_code() << "\n" << second.transcript();
  EXPECT_TRUE(welcome->resumed);
  EXPECT_GE(welcome->resume_seq, acked_before_kill);
  EXPECT_EQ(std::size_t{welcome->resume_seq} * kBatch, kept.size()) << "resume_seq is the last committed frame";
  resumed.send_frames(samples, kBatch, welcome->resume_seq + 1, proto::Encoding::binary);
  ASSERT_TRUE(resumed.wait_for_ack(frames));
  ASSERT_TRUE(resumed.end_session());

  // THEN every sample is stored once and the trajectory is the uninterrupted one
  const std::vector<ImuSample> all = stored_samples(reader, session_id);
  ASSERT_EQ(all.size(), samples.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    ASSERT_EQ(all[i].t_us, samples[i].t_us) << i;
    ASSERT_EQ(all[i].accel_mps2.x, samples[i].accel_mps2.x) << i;
  }
  const std::string reference = stream_session(second.port(), "dur-reference", samples);
  const auto expected = poses_of(reader.get("/v1/sessions/" + reference + "/trajectory").json());
  const auto actual = poses_of(reader.get("/v1/sessions/" + session_id + "/trajectory").json());
  EXPECT_GT(expected.size(), 50u);
  EXPECT_TRUE(same_trajectory(expected, actual));
}

TEST(Durability, FramesCommittedTogetherAreAcknowledgedByOneAck) {
  // GIVEN a server on SQLite, which holds a session's samples in an open chunk for
  // --chunk-linger-ms and commits them together, and a session past its calibration (a
  // session update, such as the calibration result, commits the open chunk with it)
  TempDir data;
  ServerProcess server(ExistingDataDir{data.path()}, {"--chunk-linger-ms", "2000"});
  ASSERT_TRUE(server.started()) << server.transcript();
  TestDevice device(server.port());
  const auto welcome = device.open(make_hello("ack-device", 10.0));
  ASSERT_TRUE(welcome);
  const std::vector<ImuSample>& samples = short_walk();
  constexpr std::uint32_t kSettled = 40;  // 4 s of the walk's 3-s still start and first step
  constexpr std::uint32_t kFrames = 20;
  ASSERT_GE(samples.size(), (kSettled + kFrames) * kBatch);
  device.send_frames(std::span(samples).first(kSettled * kBatch), kBatch, 1, proto::Encoding::binary);
  ASSERT_TRUE(device.wait_for_ack(kSettled)) << device.describe();
  const std::size_t acks_before = device.acks();

  // WHEN the device sends 20 more frames 25 ms apart (each one's storage callback comes on its
  // own, as in a paced stream)
  const auto send_start = std::chrono::steady_clock::now();
  for (std::uint32_t seq = kSettled + 1; seq <= kSettled + kFrames; ++seq) {
    ASSERT_FALSE(device.send_frame(seq, std::span(samples).subspan((seq - 1) * kBatch, kBatch),
                                   proto::Encoding::binary));
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  const auto sent_in_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                              std::chrono::steady_clock::now() - send_start).count();

  // THEN one transaction commits the 20 (sent within 1.5 s of the chunk's 2 s linger) and storage
  // answers the session once for it, so one ack covers all 20 (docs/protocol.md: one ack per
  // transaction). A machine so slow that sending took longer may split them over two chunks.
  ASSERT_TRUE(device.wait_for_ack(kSettled + kFrames)) << device.describe();
  const std::size_t acks = device.acks() - acks_before;
  if (sent_in_ms < 1500) {
    EXPECT_EQ(acks, std::size_t{1}) << "sent in " << sent_in_ms << " ms\n" << device.describe();
  } else {
    EXPECT_LE(acks, std::size_t{2}) << "sent in " << sent_in_ms << " ms (two chunks at most)\n" << device.describe();
  }
  const std::string reader_token = cli_token(data.path(), "read");
  HttpClient reader(server.port(), reader_token);
  EXPECT_EQ(stored_samples(reader, welcome->session_id).size(), std::size_t{kSettled + kFrames} * kBatch);
}

TEST(Durability, AFullDatabaseRefusesIngestWithAStableCodeAndKeepsServingReads) {
  // GIVEN a server whose database may not grow past 1 MiB
  ServerProcess server({"--max-db-mib", "1"});
  ASSERT_TRUE(server.started()) << server.transcript();
  sim::FootWalkSettings settings;
  settings.leg_m = 400.0;  // ~10 minutes of samples: more than 1 MiB
  const std::vector<ImuSample> samples = sim::simulate_foot_walk(settings).samples;

  // WHEN a device streams into it
  TestDevice device(server.port());
  const auto welcome = device.open(make_hello("full-device", 10.0));
  ASSERT_TRUE(welcome);
  device.send_frames(samples, kBatch, 1, proto::Encoding::binary);
  const auto error = device.wait_for_error();

  // THEN ingest stops with storage_unavailable, /readyz says why, reads still work
  ASSERT_TRUE(error) << "acked " << device.acked_seq() << " of " << frame_count(samples.size());
  EXPECT_EQ(error->code, "storage_unavailable");
  EXPECT_EQ(device.close_code(), 1013);
  HttpClient anonymous(server.port());
  const HttpResponse ready = anonymous.get("/readyz");
  EXPECT_EQ(ready.status, 503u) << ready.body;
  EXPECT_EQ(ready.json()["database"], "disk_full");
  HttpClient reader(server.port(), ServerProcess::kToken);
  EXPECT_EQ(reader.get("/v1/sessions/" + welcome->session_id).status, 200u);
  EXPECT_GE(stored_samples(reader, welcome->session_id).size(), std::size_t{device.acked_seq()} * kBatch);
  // ... and a new device is refused too: at its hello while the refusal window (1 s after the
  // failure) lasts, else at its first samples (its small session row may still fit a page the
  // cap left free; on a slow machine, e.g. under TSan, the window is often over by now)
  TestDevice late(server.port());
  if (late.open(make_hello("full-late", 10.0))) {
    late.send_frames(samples, kBatch, 1, proto::Encoding::binary);
    ASSERT_TRUE(late.wait_for_error()) << late.describe();
    EXPECT_LT(late.acked_seq(), frame_count(samples.size()));
  }
  ASSERT_FALSE(late.errors().empty());
  EXPECT_EQ(late.errors().back().code, "storage_unavailable");
  EXPECT_TRUE(server.running());
}

TEST(Durability, AReadOnlyDatabaseServesReadsAndRefusesIngest) {
  TempDir data;
  std::string session_id;
  {
    ServerProcess writer(ExistingDataDir{data.path()});
    ASSERT_TRUE(writer.started());
    session_id = stream_session(writer.port(), "ro-device", std::span(short_walk()).first(300));
    ASSERT_EQ(writer.terminate().exit_code, 0);
  }
  ServerProcess server(ExistingDataDir{data.path()}, {"--read-only", "true"});
  ASSERT_TRUE(server.started()) << server.transcript();
  HttpClient anonymous(server.port());
  const HttpResponse ready = anonymous.get("/readyz");
  EXPECT_EQ(ready.status, 503u);
  EXPECT_EQ(ready.json()["database"], "read_only");
  HttpClient reader(server.port(), ServerProcess::kToken);
  EXPECT_EQ(reader.get("/v1/sessions/" + session_id + "/trajectory").status, 200u);
  EXPECT_EQ(stored_samples(reader, session_id).size(), 300u);
  TestDevice device(server.port());
  EXPECT_FALSE(device.open(make_hello("ro-late", 10.0)));
  ASSERT_FALSE(device.errors().empty());
  EXPECT_EQ(device.errors().back().code, "storage_unavailable");
}

}  // namespace
}  // namespace pdr::test
