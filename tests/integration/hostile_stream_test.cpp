// Mutated sample frames over real WebSocket connections to one real pdr-server: whatever a
// frame has become (a byte flipped, cut, repeated), the server answers with a documented
// message (ack, warning, or a fatal error and a close), keeps what it acknowledged, and goes on
// serving. Fixed seed; the unit tests' StreamFuzz covers the decoders alone, this covers the
// whole path behind them (session state, estimator, storage, the socket).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "pdr/proto/binary_frame.h"
#include "pdr/proto/json_codec.h"
#include "pdr/proto/stream_messages.h"
#include "process.h"
#include "protocol_client.h"

namespace pdr::test {
namespace {

std::string mutated(std::string frame, std::mt19937_64& rng) {
  const std::size_t edits = 1 + rng() % 3;
  for (std::size_t e = 0; e < edits && !frame.empty(); ++e) {
    const std::size_t at = rng() % frame.size();
    switch (rng() % 4) {
      case 0: frame[at] = static_cast<char>(rng()); break;
      case 1: frame.erase(at, 1 + rng() % 8); break;
      case 2: frame.insert(at, frame.substr(at, 1 + rng() % 24)); break;
      default: frame.resize(at); break;
    }
  }
  return frame;
}

TEST(HostileStream, MutatedFramesGetDocumentedAnswersAndTheServerGoesOn) {
  // GIVEN one server with its SQLite store
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  const std::vector<ImuSample>& walk = short_walk();
  std::mt19937_64 rng(20261215);
  int ended = 0;
  int fatal = 0;
  int websocket_closes = 0;
  for (int i = 0; i < 60; ++i) {
    // WHEN a device streams a good frame, then a mutated second one, then asks to end
    TestDevice device(server.port());
    ASSERT_TRUE(device.open(make_hello("it-hostile-" + std::to_string(i)))) << i;
    const auto first = frame_samples(walk, 1, 10);
    const auto second = frame_samples(walk, 2, 10);
    const bool binary = i % 2 == 0;
    ASSERT_FALSE(device.send_frame(1, first, binary ? proto::Encoding::binary : proto::Encoding::json));
    ASSERT_TRUE(device.wait_for_ack(1)) << i << ": " << device.describe();
    const std::string bad = mutated(binary ? proto::encode_binary_frame(2, second)
                                           : proto::encode_samples_json(2, second), rng);
    if (device.ws().send(bad, binary)) continue;  // the server closed first: counted below
    const auto end = device.end_session();

    // THEN every message is a documented one, and what was acknowledged is kept
    for (const proto::ErrorMessage& error : device.errors()) {
      EXPECT_TRUE(proto::error_code_from_string(error.code).has_value()) << i << ": " << error.code;
      EXPECT_FALSE(error.message.empty()) << i << ": " << error.code;
      fatal += error.fatal ? 1 : 0;
    }
    if (end) {
      ++ended;
      EXPECT_GE(end->samples, 10u) << i << ": the acknowledged frame is in the session";
      ASSERT_TRUE(end->pose.has_value()) << i;
      EXPECT_TRUE(is_finite(end->pose->p_nav_m)) << i;
    } else if (device.errors().empty()) {
      // No error message only where the WebSocket layer closes by itself: a text message that
      // is not UTF-8 (1007) or is too big (1009), docs/protocol.md.
      const std::uint16_t code = device.close_code();
      EXPECT_TRUE((code == 1007 && !binary) || code == 1009) << i << ": " << device.describe();
      ++websocket_closes;
    }
    ASSERT_TRUE(server.running()) << "iteration " << i << "\n" << server.transcript();
  }
  std::cout << "hostile stream: " << ended << " of 60 sessions ended normally, " << fatal
            << " fatal errors, " << websocket_closes << " WebSocket-layer closes\n";
  EXPECT_GT(ended, 0) << "some mutations leave a valid frame";
  EXPECT_GT(fatal, 0) << "and some a fatal one";
  EXPECT_TRUE(serves_a_session(server.port()));
}

}  // namespace
}  // namespace pdr::test
