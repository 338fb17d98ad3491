// The one-pass samples decoder against the nlohmann-json one it stands in front of: on every
// frame either it declines, or it gives the DOM path's batch bit for bit; and the public
// decode_client_text() always gives exactly the DOM path's result (value, or code and message).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "json_samples_fast.h"
#include "pdr/proto/json_codec.h"

namespace pdr::proto {
namespace {

using detail::decode_client_text_dom;
using detail::decode_samples_fast;

// EXPECT_EQ on doubles calls -0.0 and +0.0 equal: compare the bits.
std::uint64_t bits(double value) { return std::bit_cast<std::uint64_t>(value); }

std::string shown(std::string_view text) {
  return std::string(text.substr(0, 160)) + (text.size() > 160 ? "..." : "");
}

void expect_same_batch(const SampleBatch& a, const SampleBatch& b, std::string_view text) {
  EXPECT_EQ(a.seq, b.seq) << shown(text);
  ASSERT_EQ(a.samples.size(), b.samples.size()) << shown(text);
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const ImuSample& x = a.samples[i];
    const ImuSample& y = b.samples[i];
    EXPECT_EQ(x.t_us, y.t_us) << "sample " << i << " of " << shown(text);
    const double xs[] = {x.accel_mps2.x, x.accel_mps2.y, x.accel_mps2.z, x.gyro_radps.x,
                         x.gyro_radps.y, x.gyro_radps.z, x.mag_uT.x,     x.mag_uT.y,
                         x.mag_uT.z};
    const double ys[] = {y.accel_mps2.x, y.accel_mps2.y, y.accel_mps2.z, y.gyro_radps.x,
                         y.gyro_radps.y, y.gyro_radps.z, y.mag_uT.x,     y.mag_uT.y,
                         y.mag_uT.z};
    for (std::size_t k = 0; k < std::size(xs); ++k) {
      EXPECT_EQ(bits(xs[k]), bits(ys[k]))
          << "sample " << i << " value " << k << ": " << xs[k] << " vs " << ys[k] << " in "
          << shown(text);
    }
    EXPECT_EQ(x.has_mag, y.has_mag);
  }
}

void expect_same_result(const Result<ClientMessage>& a, const Result<ClientMessage>& b,
                        std::string_view text) {
  ASSERT_EQ(a.ok(), b.ok()) << shown(text);
  if (!a.ok()) {
    EXPECT_EQ(a.error().code, b.error().code) << shown(text);
    EXPECT_EQ(a.error().message, b.error().message) << shown(text);
    return;
  }
  ASSERT_EQ(a.value().index(), b.value().index()) << shown(text);
  if (const auto* batch = std::get_if<SampleBatch>(&a.value()))
    expect_same_batch(*batch, std::get<SampleBatch>(b.value()), text);
}

/// THEN for any text: the public decoder equals the DOM one, and a fast batch is the DOM batch.
/// Returns whether the fast path took the frame.
bool check_same(std::string_view text, const DecodeLimits& limits = {}) {
  const Result<ClientMessage> dom = decode_client_text_dom(text, limits);
  expect_same_result(dom, decode_client_text(text, limits), text);
  const std::optional<SampleBatch> fast = decode_samples_fast(text, limits);
  if (!fast) return false;
  EXPECT_TRUE(dom.ok()) << "fast path accepted what the DOM path refuses ("
                        << (dom.ok() ? "" : dom.error().message) << "): " << shown(text);
  if (dom.ok() && std::holds_alternative<SampleBatch>(dom.value()))
    expect_same_batch(*fast, std::get<SampleBatch>(dom.value()), text);
  return true;
}

std::string frame_of(std::string_view rows, std::string_view seq = "1") {
  return R"({"type":"samples","seq":)" + std::string(seq) + R"(,"samples":)" + std::string(rows) +
         "}";
}

// ---- generated frames ------------------------------------------------------------------------

/// Random sample frames in many spellings of the same JSON: number forms, whitespace, key order.
class FrameGenerator {
 public:
  explicit FrameGenerator(std::uint64_t seed) : rng_(seed) {}

  std::string frame() {
    std::vector<std::string> members = {ws() + "\"type\"" + ws() + ":" + ws() + "\"samples\"",
                                        ws() + "\"seq\"" + ws() + ":" + ws() + seq(),
                                        ws() + "\"samples\"" + ws() + ":" + ws() + rows()};
    std::shuffle(members.begin(), members.end(), rng_);
    return ws() + "{" + members[0] + ws() + "," + members[1] + ws() + "," + members[2] + ws() +
           "}" + ws();
  }

 private:
  std::size_t below(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }

  // Mostly nothing, sometimes a few of the four JSON whitespace characters.
  std::string ws() {
    std::string out;
    while (below(4) == 0) out += " \t\n\r"[below(4)];
    return out;
  }

  std::string seq() {
    const std::uint64_t max = std::numeric_limits<std::uint32_t>::max();
    const std::uint64_t value = below(8) == 0 ? (below(2) == 0 ? 1 : max) : 1 + below(max);
    return std::to_string(value);
  }

  std::string rows() {
    const std::size_t count = 1 + below(20);
    std::string out = "[";
    for (std::size_t i = 0; i < count; ++i) {
      out += (i == 0 ? "" : ws() + ",") + ws() + "[" + ws() + t_us();
      // 6 values after t_us, or 9 with a magnetometer (other counts: the DOM path's errors).
      const std::size_t values = below(4) == 0 ? 9 : 6;
      for (std::size_t k = 0; k < values; ++k) out += ws() + "," + ws() + value();
      out += ws() + "]";
    }
    return out + ws() + "]";
  }

  // Any integer with |t_us| < 2^61, of any magnitude, the bounds included.
  std::string t_us() {
    const std::int64_t bound = (std::int64_t{1} << 61) - 1;
    if (below(10) == 0) return std::to_string(below(2) == 0 ? bound : -bound);
    if (below(20) == 0) return "-0";
    const auto magnitude = static_cast<std::int64_t>(rng_() >> (3 + below(61)));
    return std::to_string(below(2) == 0 ? magnitude : -magnitude);
  }

  std::string value() {
    switch (below(8)) {
      case 0: return decimal_digits();
      case 1: return midpoint();
      case 2: return integer_token();
      default: return spelt(random_double());
    }
  }

  // Finite doubles: typical IMU readings, any bit pattern (extremes), subnormals, zeros.
  double random_double() {
    switch (below(6)) {
      case 0: return std::uniform_real_distribution<double>(-20.0, 20.0)(rng_);
      case 1: return std::bit_cast<double>((rng_() >> 12) | (below(2) == 0 ? 0 : 1ULL << 63));
      case 2: return below(2) == 0 ? 0.0 : -0.0;
      default: {
        double value = 0.0;
        do value = std::bit_cast<double>(rng_()); while (!std::isfinite(value));
        return value;
      }
    }
  }

  // One double written shortest, with 17 digits, with any precision, fixed, or as E.
  std::string spelt(double value) {
    char buffer[1200];
    std::to_chars_result r{};
    switch (below(5)) {
      case 0: r = std::to_chars(buffer, std::end(buffer), value); break;
      case 1:
        r = std::to_chars(buffer, std::end(buffer), value, std::chars_format::scientific, 16);
        break;
      case 2: {
        const int precision = static_cast<int>(below(40));
        r = std::to_chars(buffer, std::end(buffer), value, std::chars_format::scientific,
                          precision);
        break;
      }
      case 3:
        r = std::abs(value) < 1e30
                ? std::to_chars(buffer, std::end(buffer), value, std::chars_format::fixed,
                                static_cast<int>(1 + below(30)))
                : std::to_chars(buffer, std::end(buffer), value);
        break;
      default: {
        r = std::to_chars(buffer, std::end(buffer), value, std::chars_format::scientific);
        std::replace(buffer, r.ptr, 'e', 'E');
      }
    }
    return std::string(buffer, r.ptr);
  }

  // Random decimal text, up to 40 digits, with or without fraction and exponent, in range.
  std::string decimal_digits() {
    std::string out = below(2) == 0 ? "-" : "";
    const std::size_t int_digits = 1 + below(25);
    out += below(4) == 0 ? "0" : std::to_string(1 + below(9));
    if (out.back() != '0')
      for (std::size_t i = 1; i < int_digits; ++i) out += static_cast<char>('0' + below(10));
    if (below(2) == 0) {
      out += '.';
      for (std::size_t i = 0, n = 1 + below(20); i < n; ++i) out += static_cast<char>('0' + below(10));
    }
    if (below(2) == 0) {
      out += below(2) == 0 ? "e" : "E";
      out += std::string(below(3) == 0 ? "+" : below(2) == 0 ? "-" : "");
      out += std::to_string(below(280));
    }
    return out;
  }

  // The exact midpoint of two neighbouring doubles (a rounding tie), or just above it.
  std::string midpoint() {
    if constexpr (std::numeric_limits<long double>::digits < 64) {
      return spelt(random_double());
    } else {
      double low = 0.0;
      // Not from zero: a value that rounds to 0 underflows in from_chars, and the fast path
      // declines it (EdgeNumbersAgreeWithTheDomPath covers that case).
      do low = random_double();
      while (low == 0.0 || !(std::abs(low) < std::numeric_limits<double>::max()));
      const double high = std::nextafter(low, low < 0 ? -INFINITY : INFINITY);
      const long double middle = (static_cast<long double>(low) + high) / 2;  // exact in 64 bits
      char buffer[1200];
      const auto r =
          std::to_chars(buffer, std::end(buffer), middle, std::chars_format::scientific, 800);
      std::string text(buffer, r.ptr);
      const std::size_t e = text.find('e');
      std::size_t last = text.find_last_not_of('0', e - 1);  // trailing zeros go
      if (text[last] == '.') --last;
      text.erase(last + 1, e - last - 1);
      const bool fraction = text.find('.') != std::string::npos;
      if (below(2) == 0) text.insert(text.find('e'), fraction ? "1" : ".1");  // above the tie
      return text;
    }
  }

  // Integer tokens: nlohmann keeps those as integers (so "-0" reads +0.0) until beyond 64 bits.
  std::string integer_token() {
    switch (below(6)) {
      case 0: return "-0";
      case 1: return std::to_string(rng_());  // uint64, above 2^53: rounded on conversion
      case 2: return std::to_string(static_cast<std::int64_t>(rng_() | 1ULL << 63));
      case 3: return std::to_string(rng_()) + std::to_string(rng_());  // beyond uint64
      default: return std::to_string(static_cast<std::int64_t>(rng_() >> below(64)));
    }
  }

  std::mt19937_64 rng_;
};

TEST(JsonSamplesFast, GeneratedFramesDecodeBitForBitAsTheDomPath) {
  FrameGenerator generator(20261215);
  int taken = 0;
  constexpr int kFrames = 3000;
  for (int i = 0; i < kFrames; ++i) {
    const std::string text = generator.frame();
    const bool took = check_same(text);
    EXPECT_TRUE(took) << "fast path declined a plain samples frame: " << shown(text);
    taken += took ? 1 : 0;
    if (testing::Test::HasFailure()) break;  // one frame's report is enough
  }
  EXPECT_EQ(taken, kFrames);
}

TEST(JsonSamplesFast, WhatTheEncoderWritesTakesTheFastPath) {
  std::vector<ImuSample> samples(10);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double k = static_cast<double>(i);
    samples[i] = {static_cast<std::int64_t>(i) * 10'000, {0.1 * k, -9.81 / (k + 1), 1e-300},
                  {-0.0, 5e-324, -1.7976931348623157e308}};
    if (i % 3 == 0) samples[i].mag_uT = {21.5 - k, -4e-7, 44.0 / (k + 1)};
    samples[i].has_mag = i % 3 == 0;
  }
  EXPECT_TRUE(check_same(encode_samples_json(4'000'000'000u, samples)));
}

// ---- single tokens at the edges of the number grammar and of double range -------------------

TEST(JsonSamplesFast, EdgeNumbersAgreeWithTheDomPath) {
  const std::vector<std::string> tokens = {"0", "-0", "0.0", "-0.0", "-0e0", "0e-999", "1e308", "1.7976931348623157e308",
        "1.7976931348623158e308", "1.7976931348623159e308", "1e309", "-1e309", "4.9e-324",
        "5e-324", "2.4703282292062328e-324", "2.4703282292062327e-324", "2e-324", "1e-400",
        "-1e-400", "2.2250738585072011e-308", "2.2250738585072014e-308", "9007199254740993",
        "9007199254740993.0", "-9007199254740993", "18446744073709551615", "18446744073709551616",
        "-9223372036854775808", "-9223372036854775809", "123456789012345678901234567890",
        "1E+2", "1e-0", "0.000000000000000000000000000001", "1" + std::string(400, '0')};
  for (const std::string& token : tokens) {
    SCOPED_TRACE(token);
    for (const std::string& row : {"[[5," + token + ",0,0,0,0,0]]", "[[5,0,0,0,0,0," + token + "]]",
                                   "[[" + token + ",0,0,0,0,0,0]]"}) {
      check_same(frame_of(row));
    }
  }
}

TEST(JsonSamplesFast, TokensJsonRefusesAreNeverTakenAndKeepTheirError) {
  for (const char* token : {"NaN", "nan", "Infinity", "-Infinity", "inf", "+1", "01", "-01",
                            ".5", "-.5", "1.", "1.e3", "0x10", "1e", "1e+", "-", "--1",
                            "1.5e3.2", "true", "null", "\"1\"", "[]", "{}", "1_0", "\xd9\xa1"}) {
    SCOPED_TRACE(token);
    for (const std::string& row : {"[[5," + std::string(token) + ",0,0,0,0,0]]",
                                   "[[" + std::string(token) + ",0,0,0,0,0,0]]"}) {
      EXPECT_FALSE(check_same(frame_of(row)));
    }
    EXPECT_FALSE(check_same(frame_of("[[1,0,0,0,0,0,0]]", token)));
  }
}

// ---- hostile and unusual frames -------------------------------------------------------------

const std::string kValid = frame_of("[[1000000,0.12,-0.03,9.79,0.001,-0.002,5e-4],"
                                    "[1010000,0.11,-0.02,9.81,1E-3,-0.001,0.0004]]",
                                    "7");

TEST(JsonSamplesFast, TruncatedAtEveryByteKeepsTheDomError) {
  for (const std::string& text : {kValid, std::string(" { \"samples\" :\t[ [1 , 2.5,3,4,5,6,7] ] ,\r\n"
                                          "\"type\" : \"samples\" , \"seq\" : 3 }")}) {
    ASSERT_TRUE(check_same(text));
    for (std::size_t size = 0; size < text.size(); ++size) {
      // A prefix of a frame ending in '}' (or in whitespace after it) is never a whole object.
      EXPECT_FALSE(check_same(std::string_view(text).substr(0, size))) << size;
    }
  }
}

TEST(JsonSamplesFast, EveryByteReplacedAgreesWithTheDomPath) {
  const std::string replacements = std::string("0-+.eE ,:[]{}\"\\ax\x7f\x01") + '\0' + "\x80\xff";
  for (std::size_t i = 0; i < kValid.size(); ++i) {
    for (char c : replacements) {
      std::string text = kValid;
      text[i] = c;
      check_same(text);
      text.insert(i, 1, c);  // and inserted, as an extra byte
      check_same(text);
    }
    if (testing::Test::HasFailure()) break;
  }
}

TEST(JsonSamplesFast, DuplicateKeysAreLeftToTheDomPath) {
  const std::string rows = R"("samples":[[1,0,0,0,0,0,0]])";
  for (const std::string& text :
       {R"({"type":"samples","seq":1,"seq":2,)" + rows + "}",
        R"({"type":"samples","seq":1,)" + rows + R"(,"samples":[[2,1,1,1,1,1,1]]})",
        R"({"type":"samples","type":"samples","seq":1,)" + rows + "}",
        R"({"type":"hello","type":"samples","seq":1,)" + rows + "}"}) {
    EXPECT_FALSE(check_same(text));
  }
}

TEST(JsonSamplesFast, WrongTypesAndRangesKeepTheirError) {
  for (const std::string& text :
       {std::string(R"({"type":7,"seq":1,"samples":[[1,0,0,0,0,0,0]]})"),
        std::string(R"({"type":"sample","seq":1,"samples":[[1,0,0,0,0,0,0]]})"),
        frame_of("[[1,0,0,0,0,0,0]]", "\"1\""), frame_of("[[1,0,0,0,0,0,0]]", "0"),
        frame_of("[[1,0,0,0,0,0,0]]", "4294967296"), frame_of("[[1,0,0,0,0,0,0]]", "1.0"),
        frame_of("[[1,0,0,0,0,0,0]]", "-1"), frame_of("{}"), frame_of("7"), frame_of("null"),
        frame_of("[]"), frame_of("[7]"), frame_of("[[]]"), frame_of("[[1,0,0,0,0,0]]"),
        frame_of("[[1,0,0,0,0,0,0,0]]"), frame_of("[[1,0,0,0,0,0,0],]"),
        frame_of("[[1.0,0,0,0,0,0,0]]"), frame_of("[[1e3,0,0,0,0,0,0]]"),
        frame_of("[[2305843009213693952,0,0,0,0,0,0]]"),
        frame_of("[[-2305843009213693952,0,0,0,0,0,0]]"),
        frame_of("[[9223372036854775808,0,0,0,0,0,0]]"), frame_of("[[1,0,0,[0],0,0,0]]"),
        std::string(R"({"type":"samples","seq":1})"),
        std::string(R"({"type":"samples","samples":[[1,0,0,0,0,0,0]]})"),
        std::string(R"({"seq":1,"samples":[[1,0,0,0,0,0,0]]})")}) {
    EXPECT_FALSE(check_same(text));
  }
  // The largest accepted values do take the fast path.
  EXPECT_TRUE(check_same(frame_of("[[2305843009213693951,0,0,0,0,0,0]]", "4294967295")));
  EXPECT_TRUE(check_same(frame_of("[[-2305843009213693951,0,0,0,0,0,0]]", "1")));
}

TEST(JsonSamplesFast, ValidButUnusualFramesAreLeftToTheDomPath) {
  const std::string rows = R"("samples":[[1,0,0,0,0,0,0]])";
  for (const std::string& text :
       {R"({"type":"samples","seq":1,)" + rows + R"(,"extra":{"a":[1,2]}})",
        R"({"type":"sampl\u0065s","seq":1,)" + rows + "}",
        R"({"type":"samples","s\u0065q":1,)" + rows + "}",
        R"({"type":"samples","seq":1,)" + rows + R"(,"note":"\u00e9t\u00e9"})",
        "\xef\xbb\xbf" + frame_of("[[1,0,0,0,0,0,0]]"),  // a UTF-8 byte order mark
        frame_of("[[1,0,0,0,0,0,0]]") + " x", frame_of("[[1,0,0,0,0,0,0]]") + "{}",
        frame_of("[[1,0,0,0,0,0,0]]") + "\f", "\f" + frame_of("[[1,0,0,0,0,0,0]]"),
        std::string(R"({"type":"hello","protocol":1,"device_id":"d","token":"t",)"
                    R"("sample_rate_hz":100,"placement":"foot"})"),
        std::string(R"({"type":"end"})"), std::string("[1,2]"), std::string("")}) {
    EXPECT_FALSE(check_same(text));
  }
}

TEST(JsonSamplesFast, SampleCountLimitsKeepTheirError) {
  std::string rows = "[";
  for (int i = 0; i < 1001; ++i) rows += (i == 0 ? "" : ",") + std::string("[1,0,0,0,0,0,0]");
  rows += "]";
  EXPECT_FALSE(check_same(frame_of(rows), DecodeLimits{1000}));
  EXPECT_TRUE(check_same(frame_of(rows), DecodeLimits{1001}));
  EXPECT_FALSE(check_same(frame_of("[[1,0,0,0,0,0,0]]"), DecodeLimits{0}));
  std::string huge = "[";
  for (int i = 0; i < 100'000; ++i) huge += (i == 0 ? "" : ",") + std::string("[1,2,3,4,5,6,7]");
  EXPECT_FALSE(check_same(frame_of(huge + "]")));
}

TEST(JsonSamplesFast, DeepNestingKeepsItsError) {
  const std::string depth(100000, '[');
  EXPECT_FALSE(check_same(frame_of(depth + std::string(100000, ']'))));
  EXPECT_FALSE(check_same(frame_of("[" + depth)));
  EXPECT_FALSE(check_same("{\"type\":\"samples\",\"seq\":1,\"samples\":[[1,0,0,0,0,0,0]],"
                          "\"x\":" + depth + std::string(100000, ']') + "}"));
}

}  // namespace
}  // namespace pdr::proto
