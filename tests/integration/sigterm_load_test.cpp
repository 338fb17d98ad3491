// SIGTERM while 50 sessions stream: nothing acknowledged is lost, every session closes with
// 1001 and no fatal error, the server exits 0 within its drain time, and after a restart every
// session resumes exactly after what was committed. Every committed frame is acknowledged
// before the 1001 close (the session waits for the commit of what it applied before closing):
// stored = acknowledged, exactly; docs/reliability.md gives the figures.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "pdr/proto/recording_csv.h"
#include "pdr/sim/foot_walk.h"
#include "protocol_client.h"
#include "rest_support.h"

namespace pdr::test {
namespace {

constexpr std::size_t kBatch = 10;
constexpr std::size_t kSessions = 50;
constexpr int kGraceS = 5;
constexpr auto kFramePace = std::chrono::milliseconds(20);

std::size_t stored_count(HttpClient& client, const std::string& id) {
  const HttpResponse raw = client.get("/v1/sessions/" + id + "/raw");
  return raw.status == 200 ? proto::parse_recording_csv(raw.body).samples.size() : 0;
}

struct Streamer {
  std::string session_id;
  std::atomic<std::uint32_t> sent{0};  ///< read by the main thread to time the signal
  std::uint32_t acked = 0;
  std::uint16_t close_code = 0;
  std::vector<std::string> fatal_codes;
};

TEST(SigtermUnderLoad, NothingAcknowledgedIsLostExitIsWithinTheDrainTimeAndAllResume) {
  sim::FootWalkSettings settings;
  settings.leg_m = 20.0;  // 35 s of samples: still streaming at the signal
  const std::vector<ImuSample> samples = sim::simulate_foot_walk(settings).samples;
  const auto frames = static_cast<std::uint32_t>((samples.size() + kBatch - 1) / kBatch);
  TempDir data;
  std::vector<Streamer> streamers(kSessions);
  std::chrono::milliseconds exit_after{0};
  {
    ServerProcess server(ExistingDataDir{data.path()}, {"--shutdown-grace-s", std::to_string(kGraceS)});
    ASSERT_TRUE(server.started()) << server.transcript();
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < kSessions; ++i) {
      threads.emplace_back([&, i] {
        Streamer& s = streamers[i];
        TestDevice device(server.port());
        const auto welcome = device.open(make_hello("term-" + std::to_string(i), 10.0));
        if (!welcome) return;
        s.session_id = welcome->session_id;
        for (std::uint32_t seq = 1; seq <= frames; ++seq) {
          if (device.send_frame(seq, frame_samples(samples, seq, kBatch), proto::Encoding::binary)) break;
          s.sent = seq;
          std::this_thread::sleep_for(kFramePace);
          if (!device.ws().is_open()) break;
        }
        while (device.read_one()) {
        }
        s.acked = device.acked_seq();
        s.close_code = device.close_code();
        for (const auto& e : device.errors()) {
          if (e.fatal) s.fatal_codes.push_back(e.code);
        }
      });
    }
    // All streaming by now: at least 1.5 s, and every device has sent its first 25 frames (a
    // slow machine, as under ThreadSanitizer, may take longer to welcome 50 sessions).
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const auto latest = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < latest &&
           std::any_of(streamers.begin(), streamers.end(), [](const Streamer& s) { return s.sent.load() < 25; })) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const auto signalled = std::chrono::steady_clock::now();
    server.send_signal(SIGTERM);
    const ExitStatus status = server.wait(std::chrono::seconds(kGraceS + 30));
    exit_after = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - signalled);
    for (std::thread& thread : threads) thread.join();
    ASSERT_TRUE(status.exit_code.has_value()) << "killed by signal " << status.signal.value_or(0);
    EXPECT_EQ(*status.exit_code, 0);
    EXPECT_LE(exit_after.count(), (kGraceS + 1) * 1000) << "drain time " << kGraceS << " s";
  }

  // THEN after a restart: stored = acknowledged, exactly, and every session resumes there
  ServerProcess server(ExistingDataDir{data.path()});
  ASSERT_TRUE(server.started()) << server.transcript();
  HttpClient reader(server.port(), ServerProcess::kToken);
  std::size_t acked_total = 0;
  std::size_t committed_unacked_frames = 0;
  std::size_t sessions_with_unacked = 0;
  for (std::size_t i = 0; i < kSessions; ++i) {
    const Streamer& s = streamers[i];
    ASSERT_FALSE(s.session_id.empty()) << i;
    EXPECT_EQ(s.close_code, 1001) << s.session_id;
    for (const std::string& code : s.fatal_codes) ADD_FAILURE() << s.session_id << " got fatal " << code;
    EXPECT_GT(s.acked, 0u) << s.session_id;
    EXPECT_LT(s.sent.load(), frames) << "still streaming at the signal";
    const std::size_t stored = stored_count(reader, s.session_id);
    EXPECT_GE(stored, std::size_t{s.acked} * kBatch) << s.session_id << ": acknowledged samples lost";
    EXPECT_EQ(stored, std::size_t{s.acked} * kBatch) << s.session_id << ": committed but not acknowledged";
    EXPECT_LE(stored, std::size_t{s.sent.load()} * kBatch) << s.session_id;
    acked_total += s.acked;
    committed_unacked_frames += stored / kBatch - s.acked;
    sessions_with_unacked += stored / kBatch > s.acked;
    proto::Hello hello = make_hello("term-" + std::to_string(i), 10.0);
    hello.session_id = s.session_id;
    TestDevice device(server.port());
    const auto welcome = device.open(hello);
    ASSERT_TRUE(welcome) << device.describe();
    EXPECT_TRUE(welcome->resumed);
    EXPECT_EQ(std::size_t{welcome->resume_seq} * kBatch, stored) << s.session_id;
  }
  std::cout << "sigterm under load: " << kSessions << " sessions, " << acked_total << " frames acked, "
            << committed_unacked_frames << " more committed but not acked before the close (in "
            << sessions_with_unacked << " sessions), 0 acknowledged lost, exit after " << exit_after.count()
            << " ms (grace " << kGraceS << " s)" << std::endl;
}

}  // namespace
}  // namespace pdr::test
