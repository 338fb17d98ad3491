// The server's event log (server/src/log.h) as an operator reads it on a real pdr-server's
// stderr: refused sessions name the device and the code but never the token, --log-level
// gates them, and storage transactions slower than --slow-commit-ms are reported.
#include <gtest/gtest.h>

#include <string>

#include "process.h"
#include "protocol_client.h"

namespace pdr::test {
namespace {

constexpr const char* kSecretToken = "not-the-server-token-5f2a9c";

// Lines of `text` that contain `needle`.
std::vector<std::string> lines_with(const std::string& text, const std::string& needle) {
  std::vector<std::string> found;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    if (line.find(needle) != std::string::npos) found.push_back(line);
    start = end + 1;
  }
  return found;
}

// A device with a token the server does not know: refused with unauthorized.
void send_hello_with_bad_token(unsigned short port) {
  TestDevice device(port);
  proto::Hello hello = make_hello("log-test-device");
  hello.token = kSecretToken;
  ASSERT_FALSE(device.open(hello));
  ASSERT_FALSE(device.errors().empty()) << device.describe();
  EXPECT_EQ(device.errors().front().code, "unauthorized");
}

TEST(EventLog, ARefusedSessionIsOneLineWithDeviceAndCodeAndNeverTheToken) {
  // GIVEN a server at the default level (info)
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();

  // WHEN a device offers a wrong token
  send_hello_with_bad_token(server.port());
  server.terminate(30s);
  server.join_output();

  // THEN one session_refused line names the device and the code, and the token is nowhere
  const std::string err = server.stderr_text();
  const std::vector<std::string> refused = lines_with(err, " session_refused ");
  ASSERT_EQ(refused.size(), 1u) << err;
  EXPECT_NE(refused[0].find(" info session_refused "), std::string::npos) << refused[0];
  EXPECT_NE(refused[0].find("device=log-test-device"), std::string::npos) << refused[0];
  EXPECT_NE(refused[0].find("code=unauthorized"), std::string::npos) << refused[0];
  EXPECT_EQ(err.find(kSecretToken), std::string::npos) << err;
  EXPECT_EQ(server.stdout_text().find(kSecretToken), std::string::npos);
}

TEST(EventLog, LogLevelWarnLeavesOutInfoEvents) {
  // GIVEN a server at --log-level warn
  ServerProcess server({"--log-level", "warn"});
  ASSERT_TRUE(server.started()) << server.transcript();

  // WHEN a device is refused (an info event) and the server stops (info too)
  send_hello_with_bad_token(server.port());
  server.terminate(30s);
  server.join_output();

  // THEN neither is logged
  const std::string err = server.stderr_text();
  EXPECT_TRUE(lines_with(err, "session_refused").empty()) << err;
  EXPECT_TRUE(lines_with(err, " info ").empty()) << err;
}

TEST(EventLog, CommitsSlowerThanTheThresholdAreReportedWithWhatTheyWrote) {
  // GIVEN a server that reports every commit (--slow-commit-ms 0)
  ServerProcess server({"--slow-commit-ms", "0", "--chunk-linger-ms", "0"});
  ASSERT_TRUE(server.started()) << server.transcript();

  // WHEN a device streams a few frames and they are acknowledged
  TestDevice device(server.port());
  ASSERT_TRUE(device.open(make_hello("log-test-commits")));
  device.send_frames(short_walk(), 10, 1, proto::Encoding::binary);
  const auto frames = static_cast<std::uint32_t>((short_walk().size() + 9) / 10);  // the last one short
  ASSERT_TRUE(device.wait_for_ack(frames)) << device.describe();
  ASSERT_TRUE(device.end_session()) << device.describe();
  server.terminate(30s);
  server.join_output();

  // THEN slow_commit lines carry the duration and the samples they wrote, all of them in total
  const std::vector<std::string> commits = lines_with(server.stderr_text(), " warn slow_commit ");
  ASSERT_FALSE(commits.empty()) << server.stderr_text();
  std::size_t samples = 0;
  for (const std::string& line : commits) {
    EXPECT_NE(line.find(" duration_ms="), std::string::npos) << line;
    const std::size_t at = line.find(" samples=");
    ASSERT_NE(at, std::string::npos) << line;
    samples += std::stoul(line.substr(at + 9));
  }
  EXPECT_EQ(samples, short_walk().size());
}

}  // namespace
}  // namespace pdr::test
