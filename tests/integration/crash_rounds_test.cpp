// Crash rounds: many sessions stream into a real server on SQLite that is killed with SIGKILL at
// a random moment, restarted on the same data directory, and killed again, round after round.
// After every restart each session's stored samples are a prefix of what it sent (each sample
// once) covering everything it saw acknowledged, every session resumes, and after a last
// uninterrupted round every trajectory equals the one an uninterrupted stream gives (1e-6).
// Every welcomed session resumes, even one killed before its first commit: the welcome goes only
// after the session's row is committed, so `unknown_session` after a restart is a broken promise.
//
// The quick version (5 rounds, 100 sessions) runs in ctest; tests/reliability/crash_rounds.sh
// runs the full one. Environment: PDR_CRASH_ROUNDS, PDR_CRASH_SESSIONS, PDR_CRASH_SEED (the
// seed of the kill moments; printed, a random one when unset).
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <random>
#include <thread>

#include "pdr/sim/foot_walk.h"
#include "protocol_client.h"
#include "rest_support.h"

namespace pdr::test {
namespace {

constexpr std::size_t kBatch = 10;
constexpr auto kFramePace = std::chrono::milliseconds(50);  // 10 samples per 50 ms: 2x real time
constexpr int kKillAfterMinMs = 50;     // kill moments are drawn uniformly in [min, max] after
constexpr int kKillAfterMaxMs = 1500;   // the sessions were started (some land in the hellos)
constexpr int kWalkVariants = 4;        // sessions walk one of these (turn direction and length)

std::uint64_t env_number(const char* name, std::uint64_t fallback) {
  const char* text = std::getenv(name);
  return text && *text ? std::strtoull(text, nullptr, 10) : fallback;
}

// Long enough that no session finishes before the last kill: a round streams for 1.5 s at most
// (300 samples at the pace above); each metre of leg adds about 140 samples (out and back).
std::vector<ImuSample> crash_walk(int variant, std::uint64_t rounds) {
  sim::FootWalkSettings settings;
  settings.leg_m = 3.0 + 2.2 * static_cast<double>(rounds) + variant;
  settings.turn_rad = variant % 2 == 0 ? 3.141592653589793 : -3.141592653589793;
  return sim::simulate_foot_walk(settings).samples;
}

double distance_m(const Vec3& a, const Vec3& b) { return std::hypot(a.x - b.x, a.y - b.y, a.z - b.z); }

std::uint32_t frame_count(std::size_t samples) { return static_cast<std::uint32_t>((samples + kBatch - 1) / kBatch); }

// One device's life across the rounds: its session id once welcomed, the highest ack it saw.
struct Stream {
  const std::vector<ImuSample>* samples = nullptr;
  std::string device_id;
  std::string session_id;
  std::uint32_t acked_seq = 0;
  bool welcomed_this_round = false;
  std::uint32_t resume_seq = 0;
  std::string problem;  // a broken promise seen from the device (checked by the main thread)
  int resumed_unacked = 0;  // resumes of this session while nothing of it was acknowledged
};

// Streams from where the server says to resume until the connection ends (the kill) or, with
// `finish`, to the last frame, its ack and the session's end.
void run_stream(unsigned short port, Stream& stream, bool finish) {
  stream.welcomed_this_round = false;
  TestDevice device(port);
  proto::Hello hello = make_hello(stream.device_id, 10.0);
  if (!stream.session_id.empty()) hello.session_id = stream.session_id;
  auto welcome = device.open(hello);
  // A welcomed session is stored: after a restart it is never unknown, acknowledged or not.
  const bool unknown = !welcome && !device.errors().empty() && device.errors().back().code == "unknown_session";
  if (!welcome) {
    if (unknown) stream.problem = "welcomed session " + stream.session_id + " unknown after the restart";
    else if (finish) stream.problem = "no welcome: " + device.describe();
    return;  // the kill came before the welcome
  }
  if (!stream.session_id.empty() && (!welcome->resumed || welcome->session_id != stream.session_id)) {
    stream.problem = "session " + stream.session_id + " not resumed";
    return;
  }
  if (welcome->resume_seq < stream.acked_seq) {
    stream.problem = "resume_seq " + std::to_string(welcome->resume_seq) + " below the acked " +
                     std::to_string(stream.acked_seq);
  }
  if (!stream.session_id.empty() && stream.acked_seq == 0) ++stream.resumed_unacked;
  stream.session_id = welcome->session_id;
  stream.welcomed_this_round = true;
  stream.resume_seq = welcome->resume_seq;
  const std::uint32_t frames = frame_count(stream.samples->size());
  auto next_send = std::chrono::steady_clock::now();
  for (std::uint32_t seq = welcome->resume_seq + 1; seq <= frames; ++seq) {
    if (device.send_frame(seq, frame_samples(*stream.samples, seq, kBatch), proto::Encoding::binary)) break;
    if (!finish) {
      next_send += kFramePace;
      std::this_thread::sleep_until(next_send);
    }
  }
  // Acks already on the wire when the server died still count: read until the connection ends.
  const bool all_acked = device.wait_for_ack(frames);
  while (!all_acked && device.read_one()) {
  }
  stream.acked_seq = std::max(stream.acked_seq, device.acked_seq());
  if (finish) {
    if (!all_acked) stream.problem = "final round not acknowledged: " + device.describe();
    else if (!device.end_session()) stream.problem = "no ended: " + device.describe();
  }
}

// Every stored sample is the sent one at its place (a prefix, nothing twice) and the stored
// prefix covers every acknowledged frame.
::testing::AssertionResult stored_once(HttpClient& reader, const Stream& stream) {
  const std::vector<ImuSample> kept = stored_samples(reader, stream.session_id);
  const std::size_t acked_samples = std::min(stream.samples->size(), std::size_t{stream.acked_seq} * kBatch);
  if (kept.size() < acked_samples || kept.size() > stream.samples->size()) {
    return ::testing::AssertionFailure() << stream.session_id << ": " << kept.size() << " samples stored, "
                                         << acked_samples << " acknowledged";
  }
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const ImuSample& sent = (*stream.samples)[i];
    if (kept[i].t_us != sent.t_us || kept[i].accel_mps2.x != sent.accel_mps2.x) {
      return ::testing::AssertionFailure() << stream.session_id << ": stored sample " << i << " is not the sent one";
    }
  }
  return ::testing::AssertionSuccess();
}

void run_round(unsigned short port, std::vector<Stream>& streams, bool finish) {
  std::vector<std::thread> threads;
  threads.reserve(streams.size());
  for (Stream& stream : streams) threads.emplace_back([port, &stream, finish] { run_stream(port, stream, finish); });
  for (std::thread& thread : threads) thread.join();
}

TEST(CrashRounds, KillNineAtRandomMomentsLosesNothingAcknowledgedAndEndsAsAnUninterruptedRun) {
  const std::uint64_t rounds = env_number("PDR_CRASH_ROUNDS", 5);
  const std::uint64_t sessions = env_number("PDR_CRASH_SESSIONS", 100);
  const std::uint64_t seed = env_number("PDR_CRASH_SEED", std::random_device{}());
  std::cout << "crash rounds: seed " << seed << " (rerun: PDR_CRASH_SEED=" << seed << " PDR_CRASH_ROUNDS="
            << rounds << " PDR_CRASH_SESSIONS=" << sessions << ")" << std::endl;
  std::mt19937_64 random(seed);
  std::uniform_int_distribution<int> kill_after_ms(kKillAfterMinMs, kKillAfterMaxMs);

  std::vector<std::vector<ImuSample>> walks;
  for (int variant = 0; variant < kWalkVariants; ++variant) walks.push_back(crash_walk(variant, rounds));
  std::vector<Stream> streams(sessions);
  for (std::size_t i = 0; i < streams.size(); ++i) {
    streams[i].samples = &walks[i % walks.size()];
    streams[i].device_id = "crash-" + std::to_string(i);
  }

  TempDir data;
  std::size_t kills_with_frames_in_flight = 0;
  std::int64_t slowest_start_ms = 0;
  for (std::uint64_t round = 0; round <= rounds; ++round) {
    const bool final_round = round == rounds;
    const auto start_begin = std::chrono::steady_clock::now();
    ServerProcess server(ExistingDataDir{data.path()});
    ASSERT_TRUE(server.started()) << "round " << round << "\n" << server.transcript();
    slowest_start_ms = std::max<std::int64_t>(
        slowest_start_ms, std::chrono::duration_cast<std::chrono::milliseconds>(
                              std::chrono::steady_clock::now() - start_begin).count());
    HttpClient reader(server.port(), ServerProcess::kToken);
    for (const Stream& stream : streams) {
      if (!stream.session_id.empty()) {
        ASSERT_TRUE(stored_once(reader, stream)) << "after round " << round;
      }
    }
    if (final_round) {
      run_round(server.port(), streams, true);
      break;
    }
    const int delay_ms = kill_after_ms(random);
    std::thread killer([&server, delay_ms] {
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      server.send_signal(SIGKILL);
    });
    run_round(server.port(), streams, false);
    killer.join();
    ASSERT_EQ(server.wait().signal, SIGKILL) << "round " << round;
    kills_with_frames_in_flight += std::any_of(streams.begin(), streams.end(), [](const Stream& s) {
      return s.welcomed_this_round && s.acked_seq < frame_count(s.samples->size());
    });
    for (const Stream& stream : streams) ASSERT_EQ(stream.problem, "") << "round " << round;
  }
  for (const Stream& stream : streams) ASSERT_EQ(stream.problem, "") << "final round";
  // A kill drawn near 50 ms may come before any welcome: a crash among the resumes, also wanted.
  EXPECT_GE(kills_with_frames_in_flight * 2, rounds) << "most kills came while sessions streamed";

  // THEN every sample is stored once and every trajectory is the uninterrupted run's
  ServerProcess server(ExistingDataDir{data.path()});
  ASSERT_TRUE(server.started()) << server.transcript();
  HttpClient reader(server.port(), ServerProcess::kToken);
  std::vector<std::vector<Pose>> expected;
  for (std::size_t variant = 0; variant < walks.size(); ++variant) {
    const std::string id = stream_session(server.port(), "crash-reference-" + std::to_string(variant), walks[variant]);
    expected.push_back(poses_of(reader.get("/v1/sessions/" + id + "/trajectory").json()));
    ASSERT_GT(expected.back().size(), 100u);
  }
  std::size_t samples_stored = 0;
  double largest_difference_m = 0.0;
  for (std::size_t i = 0; i < streams.size(); ++i) {
    const Stream& stream = streams[i];
    ASSERT_TRUE(stored_once(reader, stream));
    samples_stored += stream.samples->size();
    const std::vector<Pose> actual = poses_of(reader.get("/v1/sessions/" + stream.session_id + "/trajectory").json());
    const std::vector<Pose>& reference = expected[i % expected.size()];
    ASSERT_EQ(actual.size(), reference.size()) << stream.session_id;
    for (std::size_t k = 0; k < actual.size(); ++k) {
      ASSERT_TRUE(poses_near(reference[k], actual[k], 1e-6)) << stream.session_id << " pose " << k;
      largest_difference_m = std::max(largest_difference_m, distance_m(actual[k].p_nav_m, reference[k].p_nav_m));
    }
  }
  int resumed_unacked = 0;
  for (const Stream& stream : streams) resumed_unacked += stream.resumed_unacked;
  std::cout << "crash rounds: " << resumed_unacked << " resumes of sessions welcomed but not yet acknowledged"
            << " when the server was killed (all resumed)" << std::endl;
  std::cout << "crash rounds: " << rounds << " kills (" << kills_with_frames_in_flight
            << " while sessions streamed, the rest among the hellos), " << sessions << " sessions, seed " << seed << ", "
            << samples_stored << " samples stored once, 0 acknowledged lost, 0 welcomed sessions unknown after a"
            << " restart, largest position difference "
            << largest_difference_m << " m, slowest restart " << slowest_start_ms << " ms" << std::endl;
}

}  // namespace
}  // namespace pdr::test
