// Stream protocol codecs (docs/protocol.md): round trips, every error code of hostile input, and
// a deterministic random-bytes loop that must never crash.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "expect_same.h"
#include "pdr/proto/binary_frame.h"
#include "pdr/proto/json_codec.h"
#include "pdr/proto/stream_messages.h"

namespace pdr::proto {
namespace {

using pdr::test::expect_same;

std::vector<ImuSample> some_samples(std::size_t count) {
  std::vector<ImuSample> samples;
  for (std::size_t i = 0; i < count; ++i) {
    const double k = static_cast<double>(i);
    samples.push_back({1'000'000 + static_cast<std::int64_t>(i) * 10'000,
                       {0.1 + k / 3.0, -0.2 * k, 9.81 + 1e-12 * k},
                       {1e-3 / 7.0, -2.5e-17, 3.0 + k}});
  }
  return samples;
}

ErrorCode binary_error(std::string_view frame, std::size_t max_samples = 1000) {
  Result<SampleBatch> result = decode_binary_frame(frame, DecodeLimits{max_samples});
  EXPECT_FALSE(result.ok()) << "frame of " << frame.size() << " bytes decoded";
  return result.ok() ? ErrorCode::internal_error : result.error().code;
}

ErrorCode client_error(std::string_view text, std::size_t max_samples = 1000) {
  Result<ClientMessage> result = decode_client_text(text, DecodeLimits{max_samples});
  EXPECT_FALSE(result.ok()) << text;
  return result.ok() ? ErrorCode::internal_error : result.error().code;
}

// ---- error code table ------------------------------------------------------------------------

TEST(StreamMessages, EveryCodeHasAStableNameThatMapsBack) {
  for (std::size_t i = 0; i < kErrorCodeCount; ++i) {
    const auto code = static_cast<ErrorCode>(i);
    const std::string_view name = to_string(code);
    ASSERT_FALSE(name.empty());
    EXPECT_EQ(error_code_from_string(name), code) << name;
    EXPECT_EQ(is_fatal(code), close_code_for(code) != 0) << name;
  }
  EXPECT_EQ(to_string(ErrorCode::sequence_gap), "sequence_gap");
  EXPECT_EQ(close_code_for(ErrorCode::unauthorized), 4401);
  EXPECT_FALSE(is_fatal(ErrorCode::sample_nonfinite));
  EXPECT_FALSE(error_code_from_string("no_such_code").has_value());
}

// ---- binary frames ---------------------------------------------------------------------------

TEST(BinaryFrame, Float64RoundTripIsExact) {
  const std::vector<ImuSample> samples = some_samples(10);
  const std::string frame = encode_binary_frame(42, samples);
  ASSERT_EQ(frame.size(), kBinaryHeaderBytes + 10 * kRecordBytesF64);
  Result<SampleBatch> decoded = decode_binary_frame(frame, {});
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  EXPECT_EQ(decoded.value().seq, 42u);
  ASSERT_EQ(decoded.value().samples.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i)
    expect_same(decoded.value().samples[i], samples[i]);
}

TEST(BinaryFrame, HeaderLayoutIsLittleEndianAsDocumented) {
  const std::string frame = encode_binary_frame(0x01020304, some_samples(2), BinaryPrecision::f32);
  ASSERT_EQ(frame.size(), 16u + 2 * 32);
  EXPECT_EQ(frame.substr(0, 4), "PDRB");
  EXPECT_EQ(frame[4], 1);
  EXPECT_EQ(frame[5], 1);
  EXPECT_EQ(frame[6], 1);  // F32 flag
  EXPECT_EQ(frame[7], 0);
  EXPECT_EQ(frame[8], 4);
  EXPECT_EQ(frame[11], 1);
  EXPECT_EQ(frame[12], 2);
  // t_us of the first sample (1'000'000 = 0x0F4240) right after the header.
  EXPECT_EQ(static_cast<unsigned char>(frame[16]), 0x40);
  EXPECT_EQ(static_cast<unsigned char>(frame[17]), 0x42);
  EXPECT_EQ(static_cast<unsigned char>(frame[18]), 0x0F);
}

TEST(BinaryFrame, Float32RoundTripKeepsFloatPrecision) {
  const std::vector<ImuSample> samples = some_samples(3);
  Result<SampleBatch> decoded =
      decode_binary_frame(encode_binary_frame(1, samples, BinaryPrecision::f32), {});
  ASSERT_TRUE(decoded.ok());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(decoded.value().samples[i].t_us, samples[i].t_us);
    EXPECT_EQ(decoded.value().samples[i].accel_mps2.x,
              static_cast<double>(static_cast<float>(samples[i].accel_mps2.x)));
    EXPECT_EQ(decoded.value().samples[i].gyro_radps.z,
              static_cast<double>(static_cast<float>(samples[i].gyro_radps.z)));
  }
}

TEST(BinaryFrame, Float32SaturatesHugeValuesInsteadOfOverflowing) {
  std::vector<ImuSample> samples = some_samples(1);
  samples[0].accel_mps2.x = 1e300;
  samples[0].accel_mps2.y = -1e300;
  Result<SampleBatch> decoded =
      decode_binary_frame(encode_binary_frame(1, samples, BinaryPrecision::f32), {});
  ASSERT_TRUE(decoded.ok());
  EXPECT_EQ(decoded.value().samples[0].accel_mps2.x, std::numeric_limits<double>::infinity());
  EXPECT_EQ(decoded.value().samples[0].accel_mps2.y, -std::numeric_limits<double>::infinity());
}

TEST(BinaryFrame, NonFiniteValuesReachTheCallerForAWarning) {
  std::vector<ImuSample> samples = some_samples(2);
  samples[1].gyro_radps.y = std::numeric_limits<double>::quiet_NaN();
  Result<SampleBatch> decoded = decode_binary_frame(encode_binary_frame(1, samples), {});
  ASSERT_TRUE(decoded.ok());
  EXPECT_TRUE(std::isnan(decoded.value().samples[1].gyro_radps.y));
}

TEST(BinaryFrame, TruncatedHeaderOfAnyLength) {
  const std::string frame = encode_binary_frame(1, some_samples(1));
  for (std::size_t length = 0; length < kBinaryHeaderBytes; ++length) {
    EXPECT_EQ(binary_error(frame.substr(0, length)), ErrorCode::truncated) << length;
  }
}

TEST(BinaryFrame, BadHeaderFieldsEachHaveTheirCode) {
  const std::string good = encode_binary_frame(7, some_samples(2));
  const auto with = [&](std::size_t offset, char byte) {
    std::string frame = good;
    frame[offset] = byte;
    return frame;
  };
  EXPECT_EQ(binary_error(with(0, 'X')), ErrorCode::bad_magic);
  EXPECT_EQ(binary_error(with(4, 2)), ErrorCode::unsupported_version);
  EXPECT_EQ(binary_error(with(5, 9)), ErrorCode::unknown_type);
  EXPECT_EQ(binary_error(with(6, 4)), ErrorCode::bad_flags);
  EXPECT_EQ(binary_error(with(7, 1)), ErrorCode::bad_flags);
  std::string seq_zero = good;
  std::memset(seq_zero.data() + 8, 0, 4);
  EXPECT_EQ(binary_error(seq_zero), ErrorCode::bad_number);
}

TEST(BinaryFrame, CountMustMatchTheLengthExactly) {
  const std::string good = encode_binary_frame(7, some_samples(2));
  EXPECT_EQ(binary_error(good + "x"), ErrorCode::count_mismatch);
  EXPECT_EQ(binary_error(good.substr(0, good.size() - 1)), ErrorCode::count_mismatch);
  EXPECT_EQ(binary_error(good.substr(0, kBinaryHeaderBytes)), ErrorCode::count_mismatch);
  std::string flipped = good;
  flipped[6] = 1;  // says F32 but carries F64 records
  EXPECT_EQ(binary_error(flipped), ErrorCode::count_mismatch);
  flipped[6] = 2;  // says MAG but its records have no magnetometer
  EXPECT_EQ(binary_error(flipped), ErrorCode::count_mismatch);
}

std::vector<ImuSample> with_magnetometer(std::vector<ImuSample> samples) {
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].mag_uT = {20.0 + 1.0 / 3.0, -5e-9 * static_cast<double>(i), 41.7};
    samples[i].has_mag = true;
  }
  return samples;
}

TEST(BinaryFrame, MagnetometerRecordsRoundTripWhenEverySampleHasOne) {
  // GIVEN samples that all carry a magnetometer reading
  const std::vector<ImuSample> samples = with_magnetometer(some_samples(4));
  for (const BinaryPrecision precision : {BinaryPrecision::f64, BinaryPrecision::f32}) {
    // WHEN encoded: the MAG flag and 80-byte (44 compact) records
    const std::string frame = encode_binary_frame(3, samples, precision);
    const bool compact = precision == BinaryPrecision::f32;
    EXPECT_EQ(frame.size(), kBinaryHeaderBytes + 4 * (compact ? kMagRecordBytesF32 : kMagRecordBytesF64));
    EXPECT_EQ(frame[6] & kBinaryFlagMag, kBinaryFlagMag);
    // THEN decoded, every reading is back (exact in f64, float-rounded in f32)
    Result<SampleBatch> decoded = decode_binary_frame(frame, {});
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const ImuSample& s = decoded.value().samples[i];
      EXPECT_TRUE(s.has_mag);
      const auto want = [&](double v) { return compact ? static_cast<double>(static_cast<float>(v)) : v; };
      EXPECT_EQ(s.mag_uT.x, want(samples[i].mag_uT.x));
      EXPECT_EQ(s.mag_uT.y, want(samples[i].mag_uT.y));
      EXPECT_EQ(s.mag_uT.z, want(samples[i].mag_uT.z));
      EXPECT_EQ(s.gyro_radps.z, want(samples[i].gyro_radps.z));
    }
  }
  // AND a frame where one sample has no reading carries none (records stay fixed-size)
  std::vector<ImuSample> mixed = samples;
  mixed[2].has_mag = false;
  const std::string frame = encode_binary_frame(4, mixed);
  EXPECT_EQ(frame.size(), kBinaryHeaderBytes + 4 * kRecordBytesF64);
  Result<SampleBatch> decoded = decode_binary_frame(frame, {});
  ASSERT_TRUE(decoded.ok());
  EXPECT_FALSE(decoded.value().samples[0].has_mag);
}

TEST(BinaryFrame, CountLimitsAreCheckedBeforeAnyAllocation) {
  std::string huge = encode_binary_frame(1, some_samples(1));
  std::memset(huge.data() + 12, 0xFF, 4);  // count = 2^32 - 1
  EXPECT_EQ(binary_error(huge), ErrorCode::too_many_samples);
  EXPECT_EQ(binary_error(encode_binary_frame(1, some_samples(11)), 10),
            ErrorCode::too_many_samples);
  std::string empty = encode_binary_frame(1, some_samples(1)).substr(0, kBinaryHeaderBytes);
  std::memset(empty.data() + 12, 0, 4);
  EXPECT_EQ(binary_error(empty), ErrorCode::empty_batch);
}

// ---- JSON from the device --------------------------------------------------------------------

TEST(JsonSamples, RoundTripIsExact) {
  const std::vector<ImuSample> samples = some_samples(25);
  Result<ClientMessage> decoded = decode_client_text(encode_samples_json(9, samples), {});
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  const auto& batch = std::get<SampleBatch>(decoded.value());
  EXPECT_EQ(batch.seq, 9u);
  ASSERT_EQ(batch.samples.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) expect_same(batch.samples[i], samples[i]);
}

TEST(JsonSamples, TenNumberRowsCarryTheMagnetometerAndOtherCountsAreRefused) {
  // GIVEN a frame whose rows have a magnetometer reading or not
  std::vector<ImuSample> samples = with_magnetometer(some_samples(3));
  samples[1].has_mag = false;
  // WHEN it round-trips: each row keeps what it had, bit for bit
  Result<ClientMessage> decoded = decode_client_text(encode_samples_json(2, samples), {});
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  const auto& batch = std::get<SampleBatch>(decoded.value());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    expect_same(batch.samples[i], samples[i]);
    EXPECT_EQ(batch.samples[i].has_mag, samples[i].has_mag);
    if (samples[i].has_mag) {
      EXPECT_EQ(batch.samples[i].mag_uT.y, samples[i].mag_uT.y);
    }
  }
  // THEN 8 or 11 numbers are a wrong_type error naming the row
  for (const char* text : {R"({"type":"samples","seq":1,"samples":[[5,0,1,2,3,4,5,6]]})",
                           R"({"type":"samples","seq":1,"samples":[[5,0,1,2,3,4,5,6,7,8,9]]})"}) {
    Result<ClientMessage> bad = decode_client_text(text, {});
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_EQ(bad.error().code, ErrorCode::wrong_type);
    EXPECT_NE(bad.error().message.find("sample 0"), std::string::npos) << bad.error().message;
  }
}

TEST(JsonSamples, IntegersAndExponentsAreNumbersToo) {
  Result<ClientMessage> decoded =
      decode_client_text(R"({"type":"samples","seq":1,"samples":[[5,0,1,2e0,-3,4.5E-1,6]]})", {});
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  const ImuSample& s = std::get<SampleBatch>(decoded.value()).samples[0];
  EXPECT_EQ(s.t_us, 5);
  EXPECT_EQ(s.accel_mps2.z, 2.0);
  EXPECT_EQ(s.gyro_radps.y, 0.45);
}

TEST(JsonSamples, NumbersBeyondDoubleRangeAreMalformed) {
  // nlohmann-json refuses overflowing numbers, so JSON frames can never carry infinity.
  EXPECT_EQ(client_error(R"({"type":"samples","seq":1,"samples":[[5,1e400,0,0,0,0,0]]})"),
            ErrorCode::malformed_json);
}

TEST(JsonSamples, MalformedTextIsMalformedJson) {
  for (const char* text : {"", "{", "not json", "[1,2]", "42", "\"str\"", "{\"type\":\"samples\",}",
                           "{\"type\":\"end\"} trailing", "{\"a\":NaN}", "\xff\xfe"}) {
    EXPECT_EQ(client_error(text), ErrorCode::malformed_json) << text;
  }
}

TEST(JsonSamples, TypeFieldProblems) {
  EXPECT_EQ(client_error(R"({"seq":1})"), ErrorCode::missing_field);
  EXPECT_EQ(client_error(R"({"type":7})"), ErrorCode::wrong_type);
  EXPECT_EQ(client_error(R"({"type":"telemetry"})"), ErrorCode::unknown_type);
}

TEST(JsonSamples, SeqProblems) {
  EXPECT_EQ(client_error(R"({"type":"samples","samples":[[1,0,0,0,0,0,0]]})"),
            ErrorCode::missing_field);
  EXPECT_EQ(client_error(R"({"type":"samples","seq":"1","samples":[[1,0,0,0,0,0,0]]})"),
            ErrorCode::wrong_type);
  for (const char* seq : {"0", "-1", "1.5", "4294967296", "1e3", "99999999999999999999999"}) {
    const std::string text =
        std::string(R"({"type":"samples","seq":)") + seq + R"(,"samples":[[1,0,0,0,0,0,0]]})";
    EXPECT_EQ(client_error(text), ErrorCode::bad_number) << seq;
  }
}

TEST(JsonSamples, SampleArrayProblems) {
  const auto frame = [](std::string samples) {
    return R"({"type":"samples","seq":1,"samples":)" + samples + "}";
  };
  EXPECT_EQ(client_error(R"({"type":"samples","seq":1})"), ErrorCode::missing_field);
  EXPECT_EQ(client_error(frame("{}")), ErrorCode::wrong_type);
  EXPECT_EQ(client_error(frame("[]")), ErrorCode::empty_batch);
  EXPECT_EQ(client_error(frame("[[1,0,0,0,0,0]]")), ErrorCode::wrong_type);
  EXPECT_EQ(client_error(frame("[[1,0,0,0,0,0,0,0]]")), ErrorCode::wrong_type);
  EXPECT_EQ(client_error(frame("[7]")), ErrorCode::wrong_type);
  EXPECT_EQ(client_error(frame(R"([[1,0,0,"9.8",0,0,0]])")), ErrorCode::wrong_type);
  EXPECT_EQ(client_error(frame("[[1,0,0,null,0,0,0]]")), ErrorCode::wrong_type);
  EXPECT_EQ(client_error(frame(R"([["1",0,0,0,0,0,0]])")), ErrorCode::wrong_type);
  EXPECT_EQ(client_error(frame("[[1.5,0,0,0,0,0,0]]")), ErrorCode::bad_number);
  EXPECT_EQ(client_error(frame("[[9223372036854775808,0,0,0,0,0,0]]")), ErrorCode::bad_number);
  EXPECT_EQ(client_error(frame("[[1,0,0,0,0,0,0],[2,0,0,0,0,0,0]]"), 1),
            ErrorCode::too_many_samples);
}

TEST(JsonSamples, DeepNestingIsAnErrorNotACrash) {
  const std::string deep = R"({"type":"samples","seq":1,"samples":)" + std::string(100000, '[') +
                           std::string(100000, ']') + "}";
  EXPECT_EQ(client_error(deep), ErrorCode::wrong_type);
}

// ---- hello -----------------------------------------------------------------------------------

const char* const kHello =
    R"({"type":"hello","protocol":1,"device_id":"foot-01","token":"t","sample_rate_hz":100,"placement":"foot"})";

std::string hello_with(std::string_view extra) {
  std::string text = kHello;
  text.pop_back();
  return text + "," + std::string(extra) + "}";
}

TEST(Hello, MinimalHelloGetsTheDefaults) {
  Result<ClientMessage> decoded = decode_client_text(kHello, {});
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  const Hello& hello = std::get<Hello>(decoded.value());
  EXPECT_EQ(hello.device_id, "foot-01");
  EXPECT_EQ(hello.sample_rate_hz, 100.0);
  EXPECT_EQ(hello.mode, Mode::ekf);
  EXPECT_TRUE(hello.calibration);
  EXPECT_FALSE(hello.output_rate_hz.has_value());
  EXPECT_FALSE(hello.session_id.has_value());
}

TEST(Hello, EncodeDecodeRoundTrip) {
  Hello hello;
  hello.device_id = "dev.1:a_b-c";
  hello.token = "s3cret \"quoted\"";
  hello.sample_rate_hz = 128.5;
  hello.accel_unit = AccelUnit::g;
  hello.gyro_unit = GyroUnit::degps;
  hello.mode = Mode::seed;
  hello.calibration = false;
  hello.output_rate_hz = 0.0;
  hello.encoding = Encoding::binary;
  hello.session_id = "abc123";
  hello.ack_interval_ms = 250;
  Result<ClientMessage> decoded = decode_client_text(encode_hello(hello), {});
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  const Hello& back = std::get<Hello>(decoded.value());
  EXPECT_EQ(back.device_id, hello.device_id);
  EXPECT_EQ(back.token, hello.token);
  EXPECT_EQ(back.sample_rate_hz, 128.5);
  EXPECT_EQ(back.accel_unit, AccelUnit::g);
  EXPECT_EQ(back.gyro_unit, GyroUnit::degps);
  EXPECT_EQ(back.mode, Mode::seed);
  EXPECT_FALSE(back.calibration);
  EXPECT_EQ(back.output_rate_hz, 0.0);
  EXPECT_EQ(back.encoding, Encoding::binary);
  EXPECT_EQ(back.session_id, "abc123");
  EXPECT_EQ(back.ack_interval_ms, 250u);
}

TEST(Hello, AckIntervalIsOptionalAndBounded) {
  // Absent: the old behaviour (an ack per frame), and the encoder leaves it out too.
  Result<ClientMessage> plain = decode_client_text(kHello, {});
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(std::get<Hello>(plain.value()).ack_interval_ms.has_value());
  EXPECT_EQ(encode_hello(Hello{}).find("ack_interval_ms"), std::string::npos);
  Result<ClientMessage> zero = decode_client_text(hello_with(R"("ack_interval_ms":0)"), {});
  ASSERT_TRUE(zero.ok());
  EXPECT_EQ(std::get<Hello>(zero.value()).ack_interval_ms, 0u);
  for (const char* bad : {"-1", "10001", "2.5", "\"250\"", "null"}) {
    EXPECT_EQ(client_error(hello_with(std::string(R"("ack_interval_ms":)") + bad)), ErrorCode::bad_hello) << bad;
  }
}

TEST(Hello, EachBadFieldHasItsCode) {
  EXPECT_EQ(client_error(R"({"type":"hello"})"), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(R"({"type":"hello","protocol":2,"device_id":"d","token":"t"})"),
            ErrorCode::unsupported_protocol);
  EXPECT_EQ(client_error(R"({"type":"hello","protocol":"1"})"), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(R"({"type":"hello","protocol":1,"device_id":"","token":"t"})"),
            ErrorCode::bad_hello);
  EXPECT_EQ(client_error(R"({"type":"hello","protocol":1,"device_id":"a b","token":"t"})"),
            ErrorCode::bad_hello);
  EXPECT_EQ(client_error(R"({"type":"hello","protocol":1,"device_id":"d","token":5})"),
            ErrorCode::bad_hello);
  EXPECT_EQ(client_error(
                R"({"type":"hello","protocol":1,"device_id":"d","token":"t","placement":"foot"})"),
            ErrorCode::bad_sample_rate);
  for (const char* rate : {"0", "-5", "10001", "\"100\"", "null"}) {
    const std::string text =
        std::string(
            R"({"type":"hello","protocol":1,"device_id":"d","token":"t","sample_rate_hz":)") +
        rate + R"(,"placement":"foot"})";
    EXPECT_EQ(client_error(text), ErrorCode::bad_sample_rate) << rate;
  }
  std::string no_placement = kHello;
  no_placement.erase(no_placement.find(R"(,"placement")"));
  EXPECT_EQ(client_error(no_placement + "}"), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(
                std::string(kHello).replace(std::string(kHello).find("\"foot\""), 6, "\"wrist\"")),
            ErrorCode::unsupported_placement);
  EXPECT_EQ(client_error(hello_with(R"("units":{"accel":"ft/s^2"})")),
            ErrorCode::unsupported_units);
  EXPECT_EQ(client_error(hello_with(R"("units":{"time":"ms"})")), ErrorCode::unsupported_units);
  EXPECT_EQ(client_error(hello_with(R"("units":"SI")")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("mode":"magic")")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("calibration":"yes")")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("output_rate_hz":-1)")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("encoding":"xml")")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("session_id":12)")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("session_id":"")")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("step_scale":0)")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("step_scale":3.5)")), ErrorCode::bad_hello);
  EXPECT_EQ(client_error(hello_with(R"("step_scale":"1")")), ErrorCode::bad_hello);
}

TEST(Hello, UnknownFieldsAreIgnored) {
  EXPECT_TRUE(decode_client_text(hello_with(R"("future_field":{"x":[1,2]})"), {}).ok());
}

TEST(Hello, HandheldWithAStepScaleDecodesAndRoundTrips) {
  std::string text = kHello;
  text.replace(text.find("\"foot\""), 6, "\"handheld\"");
  text.insert(text.size() - 1, R"(,"step_scale":1.08)");
  Result<ClientMessage> decoded = decode_client_text(text, {});
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  const Hello& hello = std::get<Hello>(decoded.value());
  EXPECT_EQ(hello.placement, Placement::handheld);
  ASSERT_TRUE(hello.step_scale.has_value());
  EXPECT_EQ(*hello.step_scale, 1.08);
  Result<ClientMessage> again = decode_client_text(encode_hello(hello), {});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(std::get<Hello>(again.value()).step_scale, hello.step_scale);
  EXPECT_FALSE(std::get<Hello>(decode_client_text(kHello, {}).value()).step_scale.has_value());
}

TEST(End, Decodes) {
  Result<ClientMessage> decoded = decode_client_text(encode_end(), {});
  ASSERT_TRUE(decoded.ok());
  EXPECT_TRUE(std::holds_alternative<EndMessage>(decoded.value()));
}

// ---- server messages -------------------------------------------------------------------------

template <class T>
T decode_as(const std::string& text) {
  Result<ServerMessage> decoded = decode_server_text(text);
  EXPECT_TRUE(decoded.ok()) << (decoded.ok() ? "" : decoded.error().message) << "\n" << text;
  if (!decoded.ok() || !std::holds_alternative<T>(decoded.value())) {
    ADD_FAILURE() << "wrong message type: " << text;
    return T{};
  }
  return std::get<T>(decoded.value());
}

Pose some_pose(std::int64_t t_us) {
  Pose pose;
  pose.t_us = t_us;
  pose.p_nav_m = {1.0 / 3.0, -2e-300, 5.5};
  pose.v_nav_mps = {0.1, 0.2, -0.3};
  pose.q_nav_from_body = {0.9, 0.1, -0.2, std::sqrt(1.0 - 0.81 - 0.01 - 0.04)};
  pose.stance = t_us % 2 == 0;
  return pose;
}

TEST(ServerMessages, PosesRoundTripExactly) {
  const std::vector<Pose> poses{some_pose(10), some_pose(11), some_pose(-3)};
  const auto message = decode_as<PosesMessage>(encode_poses(5, poses));
  EXPECT_EQ(message.seq, 5u);
  ASSERT_EQ(message.poses.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(message.poses[i].t_us, poses[i].t_us);
    EXPECT_EQ(message.poses[i].p_nav_m.x, poses[i].p_nav_m.x);
    EXPECT_EQ(message.poses[i].p_nav_m.y, poses[i].p_nav_m.y);
    EXPECT_EQ(message.poses[i].v_nav_mps.z, poses[i].v_nav_mps.z);
    EXPECT_EQ(message.poses[i].q_nav_from_body.z, poses[i].q_nav_from_body.z);
    EXPECT_EQ(message.poses[i].stance, poses[i].stance);
  }
}

TEST(ServerMessages, NonFinitePoseValuesTravelAsNull) {
  Pose pose = some_pose(1);
  pose.p_nav_m.x = std::numeric_limits<double>::infinity();
  const std::string text = encode_poses(1, std::vector<Pose>{pose});
  EXPECT_NE(text.find("null"), std::string::npos);
  EXPECT_TRUE(std::isnan(decode_as<PosesMessage>(text).poses.at(0).p_nav_m.x));
}

TEST(ServerMessages, WelcomeRoundTrip) {
  Welcome w;
  w.session_id = "abc";
  w.resumed = true;
  w.resume_seq = 77;
  w.device_id = "d1";
  w.sample_rate_hz = 100;
  w.mode = Mode::seed;
  w.calibration = CalibrationStatus::calibrated;
  w.output_rate_hz = 10;
  w.limits.max_frame_bytes = 1234;
  w.limits.linger_s = 5;
  w.ack_interval_ms = 250;
  const auto back = decode_as<Welcome>(encode_welcome(w));
  EXPECT_EQ(back.session_id, "abc");
  EXPECT_TRUE(back.resumed);
  EXPECT_EQ(back.resume_seq, 77u);
  EXPECT_EQ(back.mode, Mode::seed);
  EXPECT_EQ(back.calibration, CalibrationStatus::calibrated);
  EXPECT_EQ(back.limits.max_frame_bytes, 1234u);
  EXPECT_EQ(back.limits.linger_s, 5.0);
  EXPECT_EQ(back.ack_interval_ms, 250u);
  // A welcome from a server that predates the field: an ack per frame.
  std::string old = encode_welcome(w);
  old.erase(old.find(R"(,"ack_interval_ms")"), std::string(R"(,"ack_interval_ms":250)").size());
  EXPECT_EQ(decode_as<Welcome>(old).ack_interval_ms, 0u);
}

TEST(ServerMessages, AckStepCalibrationEndedLiveRoundTrip) {
  EXPECT_EQ(decode_as<Ack>(encode_ack(4294967295u)).seq, 4294967295u);
  const auto step = decode_as<StepMessage>(encode_step(3, Step{1234, 2, {1, 2, 3}, 0.75}));
  EXPECT_EQ(step.step.index, 2u);
  EXPECT_EQ(step.step.length_m, 0.75);
  CalibrationResult calibration;
  calibration.status = CalibrationStatus::no_still_window;
  calibration.gyro_bias_radps = {1e-3, 2e-3, 3e-3};
  const auto cal = decode_as<CalibrationMessage>(encode_calibration(2, calibration));
  EXPECT_EQ(cal.status, CalibrationStatus::no_still_window);
  EXPECT_EQ(cal.gyro_bias_radps.z, 3e-3);
  EndedMessage ended{"sid", 9, 900, 4, 2.5, some_pose(8)};
  const auto end = decode_as<EndedMessage>(encode_ended(ended));
  EXPECT_EQ(end.samples, 900u);
  ASSERT_TRUE(end.pose.has_value());
  EXPECT_EQ(end.pose->t_us, 8);
  ended.pose.reset();
  EXPECT_FALSE(decode_as<EndedMessage>(encode_ended(ended)).pose.has_value());
  const auto live = decode_as<LiveMessage>(encode_live(
      LiveMessage{"sid", "dev", 10, Placement::foot, Mode::ekf, CalibrationStatus::waiting}));
  EXPECT_EQ(live.device_id, "dev");
}

TEST(ServerMessages, ErrorCarriesCodeSeqAndFatal) {
  const auto error =
      decode_as<ErrorMessage>(encode_error(ErrorCode::sequence_gap, "expected 3", 5));
  EXPECT_EQ(error.code, "sequence_gap");
  EXPECT_EQ(error.seq, 5u);
  EXPECT_TRUE(error.fatal);
  const auto warning = decode_as<ErrorMessage>(encode_error(ErrorCode::rate_mismatch, "slow"));
  EXPECT_FALSE(warning.seq.has_value());
  EXPECT_FALSE(warning.fatal);
}

TEST(ServerMessages, StringsWithControlBytesAndBadUtf8StayValidJson) {
  const std::string nasty =
      std::string("a\"b\\c\n\x01\x7f") + "\xff\xc3\x28" + "\xe2\x82\xac" + "\xf0\x9f";
  const auto error = decode_as<ErrorMessage>(encode_error(ErrorCode::bad_hello, nasty));
  EXPECT_EQ(error.message.substr(0, 8), std::string("a\"b\\c\n\x01\x7f"));
  EXPECT_NE(error.message.find("\xe2\x82\xac"), std::string::npos);  // valid euro sign kept
  EXPECT_NE(error.message.find("\xef\xbf\xbd"), std::string::npos);  // replacements present
}

TEST(ServerMessages, UnknownTypeIsNotAnError) {
  const auto unknown = decode_as<UnknownMessage>(R"({"type":"weather","rain":true})");
  EXPECT_EQ(unknown.type, "weather");
}

// ---- hostile random input --------------------------------------------------------------------

// libFuzzer-style loop with a fixed seed: random bytes and mutations of valid frames go through
// every decoder; the test passes if nothing crashes (ASan/UBSan builds make this strict).
TEST(StreamFuzz, RandomBytesAndMutationsNeverCrash) {
  std::mt19937_64 rng(20240611);
  const std::vector<std::string> seeds{
      encode_binary_frame(3, some_samples(4)),
      encode_binary_frame(3, some_samples(4), BinaryPrecision::f32),
      encode_samples_json(3, some_samples(4)),
      std::string(kHello),
      encode_poses(1, std::vector<Pose>{some_pose(1)}),
      encode_welcome(Welcome{}),
      encode_ended(EndedMessage{"s", 1, 1, 1, 1, some_pose(2)})};
  std::uniform_int_distribution<int> byte(0, 255);
  std::size_t decoded_ok = 0;
  for (int iteration = 0; iteration < 30000; ++iteration) {
    std::string input;
    if (iteration % 3 == 0) {
      input.resize(rng() % 200);
      for (char& c : input) c = static_cast<char>(byte(rng));
    } else {
      input = seeds[rng() % seeds.size()];
      const std::size_t edits = 1 + rng() % 4;
      for (std::size_t e = 0; e < edits && !input.empty(); ++e) {
        const std::size_t at = rng() % input.size();
        switch (rng() % 4) {
          case 0: input[at] = static_cast<char>(byte(rng)); break;
          case 1: input.erase(at, 1 + rng() % 8); break;
          case 2: input.insert(at, 1, static_cast<char>(byte(rng))); break;
          default: input.resize(at); break;
        }
      }
    }
    decoded_ok += decode_binary_frame(input, {}).ok();
    decoded_ok += decode_client_text(input, {}).ok();
    decoded_ok += decode_server_text(input).ok();
  }
  std::cout << "fuzz: " << decoded_ok << " of 90000 decodes succeeded\n";
  SUCCEED();
}

}  // namespace
}  // namespace pdr::proto
