// pdr-loadgen smoke tests: a few devices for a few seconds, every sample acknowledged.
#include <gtest/gtest.h>

#include "process.h"

namespace pdr::test {
namespace {

// GIVEN a fresh server WHEN pdr-loadgen streams with `extra` flags THEN every session opens,
// streams, is fully acknowledged and ends, and latencies are reported.
void expect_clean_load(const std::vector<std::string>& extra) {
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  std::vector<std::string> args{"--server", server.url(), "--token", "T", "--sessions", "20",
                                "--duration-s", "3", "--ramp-s", "0.5"};
  args.insert(args.end(), extra.begin(), extra.end());
  const RunResult load = run_process(PDR_LOADGEN_EXE, args);
  EXPECT_TRUE(load.exited_ok()) << load.out << load.err;
  EXPECT_NE(load.out.find("opened=20 ended=20 failed=0"), std::string::npos) << load.out;
  EXPECT_NE(load.out.find("unacked_samples=0"), std::string::npos) << load.out;
  EXPECT_NE(load.out.find("frames_refused=0"), std::string::npos) << load.out;
  EXPECT_NE(load.out.find("errors=none"), std::string::npos) << load.out;
  EXPECT_NE(load.out.find("latency_ms_p99="), std::string::npos) << load.out;
  EXPECT_EQ(load.out.find("latency_samples=0"), std::string::npos) << load.out;
}

TEST(Loadgen, AFewDevicesStreamCleanlyAndReportLatency) { expect_clean_load({}); }

// Each I/O thread has its own io_context and pacer: the devices split between them.
TEST(Loadgen, TwoIoThreadsStreamCleanly) { expect_clean_load({"--threads", "2"}); }

TEST(Loadgen, JsonFramesStreamCleanly) { expect_clean_load({"--encoding", "json"}); }

}  // namespace
}  // namespace pdr::test
