// SIGTERM: the server finishes what it has read, closes every client with 1001, exits 0.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <iostream>

#include "process.h"
#include "rest_support.h"
#include "protocol_client.h"

namespace pdr::test {
namespace {

TEST(Shutdown, SigtermFlushesAcksClosesWith1001AndExitsZero) {
  // GIVEN a session streaming, with a live subscriber
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  TestDevice device(server.port());
  const auto welcome = device.open(make_hello("it-shutdown"));
  ASSERT_TRUE(welcome);
  TestDevice subscriber(server.port(), "/v1/sessions/" + welcome->session_id + "/live",
                        {{"Authorization", "Bearer T"}});
  ASSERT_FALSE(subscriber.ws().connect()) << subscriber.ws().close_info().http_status;
  const std::span<const ImuSample> samples = std::span(short_walk()).first(300);
  device.send_frames(samples, 10, 1, proto::Encoding::binary);
  ASSERT_TRUE(device.wait_for_ack(30));

  // WHEN the server gets SIGTERM
  server.send_signal(SIGTERM);

  // THEN both clients get a normal 1001 close and the server exits 0
  while (device.read_one()) {
  }
  EXPECT_EQ(device.close_code(), 1001);
  while (subscriber.read_one()) {
  }
  EXPECT_EQ(subscriber.close_code(), 1001);
  const ExitStatus status = server.wait(60s);
  EXPECT_FALSE(status.timed_out);
  ASSERT_TRUE(status.exit_code.has_value()) << "killed by signal " << status.signal.value_or(0);
  EXPECT_EQ(*status.exit_code, 0);
  TestDevice late(server.port());
  EXPECT_TRUE(late.ws().connect());  // nobody accepts any more
}

TEST(Shutdown, SigtermAcknowledgesEveryAppliedFrameBeforeTheClose) {
  // GIVEN a server on SQLite whose chunks linger 30 s, and a device whose 20 frames were all
  // applied (a pose per sample: every frame answers with poses) but need not be committed yet
  TempDir data;
  ServerProcess server(ExistingDataDir{data.path()}, {"--chunk-linger-ms", "30000"});
  ASSERT_TRUE(server.started()) << server.transcript();
  TestDevice device(server.port());
  const auto welcome = device.open(make_hello("it-shutdown-acks", 0.0));
  ASSERT_TRUE(welcome);
  constexpr std::uint32_t kFrames = 20;
  device.send_frames(std::span(short_walk()).first(kFrames * 10), 10, 1, proto::Encoding::binary);
  while (device.poses_by_seq().count(kFrames) == 0 && device.read_one()) {
  }
  ASSERT_EQ(device.poses_by_seq().count(kFrames), 1u) << device.describe();
  const std::uint32_t acked_before = device.acked_seq();

  // WHEN the server gets SIGTERM
  const auto signalled = std::chrono::steady_clock::now();
  server.send_signal(SIGTERM);
  while (device.read_one()) {
  }
  const auto closed_after = std::chrono::steady_clock::now() - signalled;
  std::cout << "shutdown: acked " << acked_before << " of " << kFrames << " before the signal, " << device.acked_seq()
            << " at the close, "
            << std::chrono::duration_cast<std::chrono::milliseconds>(closed_after).count() << " ms after it"
            << std::endl;

  // THEN the last ack before the 1001 close covers all 20 frames, long before the chunk's linger
  EXPECT_EQ(device.acked_seq(), kFrames) << "acked before the signal: " << acked_before << "\n" << device.describe();
  EXPECT_EQ(device.close_code(), 1001);
  EXPECT_LT(closed_after, 5s) << "storage was asked to commit at once";
  const ExitStatus status = server.wait(60s);
  ASSERT_TRUE(status.exit_code.has_value()) << "killed by signal " << status.signal.value_or(0);
  EXPECT_EQ(*status.exit_code, 0);

  // AND after a restart the session resumes after its last acknowledged frame
  ServerProcess second(ExistingDataDir{data.path()});
  ASSERT_TRUE(second.started()) << second.transcript();
  proto::Hello hello = make_hello("it-shutdown-acks", 0.0);
  hello.session_id = welcome->session_id;
  TestDevice resumed(second.port());
  const auto again = resumed.open(hello);
  ASSERT_TRUE(again) << resumed.describe();
  EXPECT_EQ(again->resume_seq, kFrames);
}

TEST(Shutdown, SigtermWithoutSessionsExitsZero) {
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  const ExitStatus status = server.terminate(60s);
  ASSERT_TRUE(status.exit_code.has_value());
  EXPECT_EQ(*status.exit_code, 0);
}

}  // namespace
}  // namespace pdr::test
