// Hostile and broken input: each class gets its documented error code and close code
// (docs/protocol.md section 8), and the server goes on serving other sessions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "pdr/proto/binary_frame.h"
#include "pdr/proto/json_codec.h"
#include "process.h"
#include "protocol_client.h"

namespace pdr::test {
namespace {

struct BadInput {
  std::string name;
  bool before_hello = false;  ///< sent instead of the hello
  bool binary = false;
  std::string payload;
  std::string code;           ///< expected error code; empty: no error message
  std::uint16_t close_code = 0;
};

std::vector<ImuSample> frame_of(std::size_t count) {
  const auto& walk = short_walk();
  return {walk.begin(), walk.begin() + static_cast<std::ptrdiff_t>(count)};
}

std::string binary_frame(std::uint32_t seq, std::size_t count) {
  return proto::encode_binary_frame(seq, frame_of(count));
}

std::string with_byte(std::string frame, std::size_t offset, char value) {
  frame[offset] = value;
  return frame;
}

std::string hello_with_token(const std::string& token) {
  proto::Hello hello = make_hello("it-bad-token");
  hello.token = token;
  return proto::encode_hello(hello);
}

std::vector<BadInput> fatal_cases() {
  const std::string good = binary_frame(1, 10);
  return {
      {"MalformedJson", false, false, R"({"type":"samples","seq":1,)", "malformed_json", 4400},
      {"UnknownJsonType", false, false, R"({"type":"teleport","seq":1})", "unknown_type", 4400},
      {"SamplesWithoutSeq", false, false, R"({"type":"samples","samples":[[0,0,0,9.8,0,0,0]]})",
       "missing_field", 4400},
      {"SampleOfSixNumbers", false, false, R"({"type":"samples","seq":1,"samples":[[0,0,0,9.8,0,0]]})",
       "wrong_type", 4400},
      {"FractionalTime", false, false, R"({"type":"samples","seq":1,"samples":[[0.5,0,0,9.8,0,0,0]]})",
       "bad_number", 4400},
      {"EmptyBatch", false, false, R"({"type":"samples","seq":1,"samples":[]})", "empty_batch", 4400},
      // JSON cannot carry infinity: a number beyond double range is malformed (protocol.md 8).
      {"NumberBeyondDoubleRange", false, false,
       R"({"type":"samples","seq":1,"samples":[[0,0,0,1e999,0,0,0]]})", "malformed_json", 4400},
      {"TruncatedBinary", false, true, good.substr(0, 7), "truncated", 4400},
      {"BadMagic", false, true, with_byte(good, 0, 'X'), "bad_magic", 4400},
      {"BadBinaryVersion", false, true, with_byte(good, 4, 9), "unsupported_version", 4400},
      {"UnknownBinaryType", false, true, with_byte(good, 5, 7), "unknown_type", 4400},
      {"ReservedFlag", false, true, with_byte(good, 7, 1), "bad_flags", 4400},
      {"CountMismatch", false, true, good.substr(0, good.size() - 8), "count_mismatch", 4400},
      {"TooManySamples", false, true, binary_frame(1, 1001), "too_many_samples", 4400},
      {"SequenceGap", false, true, binary_frame(3, 10), "sequence_gap", 4400},
      {"SecondHello", false, false, proto::encode_hello(make_hello("it-again")), "unexpected_hello", 4400},
      {"SamplesBeforeHello", true, true, good, "hello_expected", 4400},
      {"HelloNotJson", true, false, "hello?", "malformed_json", 4400},
      {"HelloWithoutDevice", true, false, R"({"type":"hello","protocol":1,"token":"T","sample_rate_hz":100,"placement":"foot"})",
       "bad_hello", 4400},
      {"HelloProtocol2", true, false, R"({"type":"hello","protocol":2,"device_id":"d","token":"T","sample_rate_hz":100,"placement":"foot"})",
       "unsupported_protocol", 4400},
      {"HelloBadRate", true, false, R"({"type":"hello","protocol":1,"device_id":"d","token":"T","sample_rate_hz":0,"placement":"foot"})",
       "bad_sample_rate", 4400},
      {"BadToken", true, false, hello_with_token("wrong"), "unauthorized", 4401},
      // Beyond max_frame_bytes the WebSocket layer closes with 1009 and no error message.
      {"OversizedFrame", false, true, std::string(300'000, 'P'), "", 1009},
  };
}

class FatalInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(FatalInput, GetsItsErrorCodeAndCloseWhileTheServerStaysUp) {
  // GIVEN a server and a device connection (with or without its hello)
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  const BadInput& input = GetParam();
  TestDevice device(server.port());
  if (input.before_hello) {
    ASSERT_FALSE(device.ws().connect());
  } else {
    ASSERT_TRUE(device.open(make_hello("it-bad-" + input.name)));
  }

  // WHEN the bad message arrives
  ASSERT_FALSE(device.ws().send(input.payload, input.binary));

  // THEN the documented error and close follow, and a new session still works
  if (input.code.empty()) {
    ASSERT_FALSE(device.ws().wait_closed());
    EXPECT_TRUE(device.errors().empty());
  } else {
    const std::optional<proto::ErrorMessage> error = device.wait_for_error();
    ASSERT_TRUE(error) << "no error message; close " << device.close_code();
    EXPECT_EQ(error->code, input.code) << error->message;
    EXPECT_TRUE(error->fatal);
    EXPECT_FALSE(error->message.empty());
  }
  EXPECT_EQ(device.close_code(), input.close_code);
  EXPECT_TRUE(server.running());
  EXPECT_TRUE(serves_a_session(server.port()));
}

INSTANTIATE_TEST_SUITE_P(Cases, FatalInput, ::testing::ValuesIn(fatal_cases()),
                         [](const auto& test_info) { return test_info.param.name; });

// Warnings: the frame is accepted and acknowledged; the session goes on.
class WarningInput : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.started()) << server_.transcript();
    ASSERT_TRUE(device_.open(make_hello("it-warning")));
  }

  ServerProcess server_;
  TestDevice device_{server_.port()};
};

TEST_F(WarningInput, NanSampleIsAWarningAndTheFrameIsAcknowledged) {
  std::vector<ImuSample> frame = frame_of(10);
  frame[4].gyro_radps.y = std::numeric_limits<double>::quiet_NaN();
  ASSERT_FALSE(device_.ws().send_binary(proto::encode_binary_frame(1, frame)));
  ASSERT_TRUE(device_.wait_for_ack(1));
  ASSERT_EQ(device_.errors().size(), 1u);
  EXPECT_EQ(device_.errors()[0].code, "sample_nonfinite");
  EXPECT_FALSE(device_.errors()[0].fatal);
  EXPECT_EQ(device_.errors()[0].seq, 1u);
  EXPECT_TRUE(device_.ws().is_open());
  EXPECT_TRUE(device_.end_session());
}

TEST_F(WarningInput, AReadingBeyondAnyImusRangeIsAWarningAndLaterPosesStayFinite) {
  std::vector<ImuSample> frame = frame_of(10);
  frame[4].accel_mps2.x = 1e300;  // finite, so JSON can carry it too
  ASSERT_FALSE(device_.ws().send_text(proto::encode_samples_json(1, frame)));
  ASSERT_TRUE(device_.wait_for_ack(1));
  ASSERT_EQ(device_.errors().size(), 1u);
  EXPECT_EQ(device_.errors()[0].code, "sample_out_of_range");
  EXPECT_FALSE(device_.errors()[0].fatal);
  EXPECT_EQ(device_.errors()[0].seq, 1u);
  EXPECT_TRUE(device_.ws().is_open());
  const auto ended = device_.end_session();
  ASSERT_TRUE(ended && ended->pose);
  // THEN the session's last pose is still near the origin, not out at 1e298 m
  EXPECT_LT(std::abs(ended->pose->p_nav_m.x), 1.0);
  EXPECT_EQ(ended->samples, 10u) << "the sample is counted (and stored) as sent";
}

TEST_F(WarningInput, TimeGoingBackwardsIsAWarningAndTheSessionGoesOn) {
  std::vector<ImuSample> frame = frame_of(10);
  frame[6].t_us = frame[2].t_us;  // earlier than sample 5
  ASSERT_FALSE(device_.ws().send_binary(proto::encode_binary_frame(1, frame)));
  ASSERT_FALSE(device_.ws().send_binary(proto::encode_binary_frame(2, frame_of(10))));
  ASSERT_TRUE(device_.wait_for_ack(1));
  ASSERT_FALSE(device_.errors().empty());
  EXPECT_EQ(device_.errors()[0].code, "time_backwards");
  EXPECT_FALSE(device_.errors()[0].fatal);
  EXPECT_TRUE(device_.ws().is_open());
  EXPECT_TRUE(serves_a_session(server_.port()));
}

}  // namespace
}  // namespace pdr::test
