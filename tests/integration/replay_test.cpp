// pdr-replay against a real server: the trajectory received equals pdr-track's for the same
// file (every row to 1e-9), in both encodings and across a dropped connection.
#include <gtest/gtest.h>

#include <charconv>
#include <fstream>
#include <sstream>

#include "datasets.h"
#include "pdr/proto/recording_csv.h"
#include "process.h"
#include "protocol_client.h"
#include "trajectory_compare.h"

namespace pdr::test {
namespace {

// Writes the short simulated walk as a recording CSV (no ../shared needed).
std::string write_short_walk(const TempDir& dir) {
  proto::Recording recording;
  recording.samples = short_walk();
  const std::string path = (dir.path() / "short-walk.csv").string();
  std::ofstream out(path, std::ios::binary);
  proto::write_recording_csv(out, recording);
  return path;
}

class ReplayVsTrack : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { ASSERT_TRUE(server_.started()) << server_.transcript(); }

  RunResult replay(const std::string& recording, std::vector<std::string> extra) {
    std::vector<std::string> args{"--server", server_.url(), "--token", "T", "--speed", "max",
                                  "--encoding", GetParam(), "--output", output_.string(),
                                  "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    args.push_back(recording);
    return run_process(PDR_REPLAY_EXE, args);
  }

  ServerProcess server_;
  TempDir dir_;
  std::filesystem::path output_ = dir_.path() / "received.csv";
};

TEST_P(ReplayVsTrack, SharedRecordingGivesPdrTracksTrajectory) {
  PDR_REQUIRE_DATASETS();
  // GIVEN a shared recording and pdr-track's trajectory for it
  const std::string recording = dataset("openshoe-loop-02.csv");
  const RunResult track = run_process(PDR_TRACK_EXE, {recording});
  ASSERT_TRUE(track.exited_ok()) << track.err;

  // WHEN it is replayed through the server asking for every pose
  const RunResult replayed = replay(recording, {});

  // THEN the received trajectory is pdr-track's, row for row
  ASSERT_TRUE(replayed.exited_ok()) << replayed.err;
  expect_same_trajectory(track.out, read_file(output_), 1e-9);
  // and the final position on stdout is pdr-track's last row
  const std::vector<double> last = fields_of(lines_of(track.out).back());
  const std::size_t x_at = replayed.out.find(" x_m=");
  ASSERT_NE(x_at, std::string::npos) << replayed.out;
  EXPECT_NEAR(std::stod(replayed.out.substr(x_at + 5)), last[1], 1e-6) << replayed.out;
  EXPECT_NE(replayed.out.find("samples="), std::string::npos) << replayed.out;
}

TEST_P(ReplayVsTrack, ADroppedConnectionIsResumedWithNothingLostOrDoubled) {
  // GIVEN a recording and pdr-track's trajectory for it
  const std::string recording = write_short_walk(dir_);
  const RunResult track = run_process(PDR_TRACK_EXE, {recording});
  ASSERT_TRUE(track.exited_ok()) << track.err;

  // WHEN the replay loses its link once, after frame 40 is acknowledged (one frame in flight
  // at a time, so no estimate can be on the wire when the link goes)
  const RunResult replayed = replay(recording, {"--drop-after", "40", "--max-in-flight", "1"});

  // THEN it resumed and the trajectory is still pdr-track's, row for row
  ASSERT_TRUE(replayed.exited_ok()) << replayed.err;
  EXPECT_NE(replayed.err.find("resumed at seq 41"), std::string::npos) << replayed.err;
  expect_same_trajectory(track.out, read_file(output_), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Encodings, ReplayVsTrack, ::testing::Values("json", "binary"));

TEST(ReplayErrors, BadTokenExitsNonZeroNamingTheError) {
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  TempDir dir;
  const RunResult replayed =
      run_process(PDR_REPLAY_EXE, {"--server", server.url(), "--token", "wrong", "--speed", "max",
                                   "--quiet", write_short_walk(dir)});
  EXPECT_EQ(replayed.status.exit_code.value_or(-1), 1);
  EXPECT_NE(replayed.err.find("unauthorized"), std::string::npos) << replayed.err;
}

TEST(ReplayErrors, NoServerExitsNonZeroNamingTheAddress) {
  unsigned short port = 0;
  {
    ServerProcess server;  // a port that was just free, now closed again
    ASSERT_TRUE(server.started());
    port = server.port();
  }
  TempDir dir;
  const RunResult replayed = run_process(
      PDR_REPLAY_EXE, {"--server", "ws://127.0.0.1:" + std::to_string(port), "--token", "T",
                       "--quiet", write_short_walk(dir)});
  EXPECT_EQ(replayed.status.exit_code.value_or(-1), 1);
  EXPECT_NE(replayed.err.find("cannot connect to 127.0.0.1:" + std::to_string(port)),
            std::string::npos)
      << replayed.err;
}

TEST(ReplayErrors, TokenFromTheEnvironment) {
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  TempDir dir;
  const RunResult replayed =
      run_process(PDR_REPLAY_EXE, {"--server", server.url(), "--speed", "max", "--quiet",
                                   write_short_walk(dir)},
                  300s, {{"PDR_TOKEN", "T"}});
  EXPECT_TRUE(replayed.exited_ok()) << replayed.err;
}

}  // namespace
}  // namespace pdr::test
