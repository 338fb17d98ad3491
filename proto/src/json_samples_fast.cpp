// One-pass reader of the JSON samples message, the frame a JSON device sends 100 times a
// second: an nlohmann-json DOM costs about ten times the parse itself
// (../shared/notes/perf-limits.md). It accepts only a plain, well-formed message and declines
// everything else (nullopt), so the DOM path keeps every error, message and edge case.
// Numbers take nlohmann's route to a double (see token_to_double), so values agree bit for bit.
#include "json_samples_fast.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <system_error>

namespace pdr::proto::detail {

namespace {

constexpr std::size_t kValuesPerRow = 6;  // after t_us: ax, ay, az, gx, gy, gz
constexpr std::size_t kMagValues = 3;     // optional, after those: mx, my, mz

bool is_digit(char c) { return c >= '0' && c <= '9'; }

/// A JSON number token: its text and whether it has neither fraction nor exponent.
struct NumberToken {
  std::string_view text;
  bool integral = true;
};

class Cursor {
 public:
  explicit Cursor(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}

  // JSON whitespace only (RFC 8259): space, tab, line feed, carriage return.
  void skip_ws() {
    while (p_ != end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\n' || *p_ == '\r')) ++p_;
  }
  bool at_end() const { return p_ == end_; }
  /// Skips whitespace, then consumes `c` if it comes next.
  bool eat(char c) {
    skip_ws();
    if (p_ == end_ || *p_ != c) return false;
    ++p_;
    return true;
  }
  /// The remaining text, for a size hint.
  std::string_view rest() const { return {p_, static_cast<std::size_t>(end_ - p_)}; }

  /// A string of printable ASCII without escapes; nullopt for any other string (the DOM path
  /// unescapes and checks UTF-8).
  std::optional<std::string_view> plain_string() {
    if (!eat('"')) return std::nullopt;
    const char* start = p_;
    while (p_ != end_ && *p_ != '"') {
      if (*p_ < 0x20 || *p_ > 0x7e || *p_ == '\\') return std::nullopt;  // char may be signed
      ++p_;
    }
    if (p_ == end_) return std::nullopt;
    return std::string_view(start, static_cast<std::size_t>(p_++ - start));
  }

  /// A number checked against the JSON grammar -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?,
  /// which from_chars alone would not enforce (it takes "inf", "nan", hex with a format flag).
  std::optional<NumberToken> number() {
    skip_ws();
    const char* start = p_;
    if (p_ != end_ && *p_ == '-') ++p_;
    if (p_ == end_ || !is_digit(*p_)) return std::nullopt;
    if (*p_++ != '0') skip_digits();  // a leading 0 stands alone; "01" fails at the caller
    NumberToken token;
    if (p_ != end_ && *p_ == '.') {
      ++p_;
      if (!skip_some_digits()) return std::nullopt;
      token.integral = false;
    }
    if (p_ != end_ && (*p_ == 'e' || *p_ == 'E')) {
      ++p_;
      if (p_ != end_ && (*p_ == '+' || *p_ == '-')) ++p_;
      if (!skip_some_digits()) return std::nullopt;
      token.integral = false;
    }
    token.text = std::string_view(start, static_cast<std::size_t>(p_ - start));
    return token;
  }

 private:
  void skip_digits() {
    while (p_ != end_ && is_digit(*p_)) ++p_;
  }
  bool skip_some_digits() {
    const char* start = p_;
    skip_digits();
    return p_ != start;
  }

  const char* p_;
  const char* end_;
};

template <class T>
bool parse_whole(std::string_view text, T& value) {
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc{} && ptr == text.data() + text.size();
}

/// The double nlohmann-json makes of a token: an integer token that fits int64 (negative) or
/// uint64 is stored as that integer and converted, so "-0" gives +0.0; every other token is
/// parsed as a double (strtod there, from_chars here: both correctly rounded). Beyond double
/// range nlohmann refuses the text, so this declines it too.
bool token_to_double(const NumberToken& token, double& value) {
  if (token.integral) {
    if (token.text.front() == '-') {
      std::int64_t integer = 0;
      if (parse_whole(token.text, integer)) {
        value = static_cast<double>(integer);
        return true;
      }
    } else {
      std::uint64_t integer = 0;
      if (parse_whole(token.text, integer)) {
        value = static_cast<double>(integer);
        return true;
      }
    }
  }
  return parse_whole(token.text, value) && std::isfinite(value);
}

/// An integer token in [min, max], as the DOM path's as_int64 and range checks accept it.
bool token_to_int64(const NumberToken& token, std::int64_t min, std::int64_t max,
                    std::int64_t& value) {
  return token.integral && parse_whole(token.text, value) && value >= min && value <= max;
}

/// `,v,v,...`: one comma-led finite number per element of `values`.
template <std::size_t N>
bool read_values(Cursor& cursor, std::array<double, N>& values) {
  for (double& value : values) {
    if (!cursor.eat(',')) return false;
    const std::optional<NumberToken> token = cursor.number();
    if (!token || !token_to_double(*token, value)) return false;
  }
  return true;
}

/// One row `[t_us,ax,ay,az,gx,gy,gz]` or `[t_us,ax,ay,az,gx,gy,gz,mx,my,mz]`.
bool read_row(Cursor& cursor, ImuSample& sample) {
  if (!cursor.eat('[')) return false;
  const std::optional<NumberToken> t_us = cursor.number();
  if (!t_us ||
      !token_to_int64(*t_us, -kMaxAbsTimeUs + 1, kMaxAbsTimeUs - 1, sample.t_us)) {
    return false;
  }
  std::array<double, kValuesPerRow> v{};
  if (!read_values(cursor, v)) return false;
  sample.accel_mps2 = {v[0], v[1], v[2]};
  sample.gyro_radps = {v[3], v[4], v[5]};
  if (cursor.eat(']')) return true;
  std::array<double, kMagValues> m{};
  if (!read_values(cursor, m)) return false;
  sample.mag_uT = {m[0], m[1], m[2]};
  sample.has_mag = true;
  return cursor.eat(']');
}

/// `[row,...]` with 1 .. limits.max_samples_per_frame rows.
bool read_rows(Cursor& cursor, const DecodeLimits& limits, std::vector<ImuSample>& samples) {
  if (!cursor.eat('[')) return false;
  // Every row opens with '[': the count sizes the vector once (a hint; a bad frame fails anyway).
  const std::string_view rest = cursor.rest();
  const auto brackets = static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '['));
  samples.reserve(std::min(brackets, limits.max_samples_per_frame));
  do {
    if (samples.size() >= limits.max_samples_per_frame) return false;  // the DOM path says why
    if (!read_row(cursor, samples.emplace_back())) return false;
  } while (cursor.eat(','));
  return cursor.eat(']');
}

/// One member's value; false declines the frame (a key twice, an unknown key, a bad value).
bool read_member(Cursor& cursor, std::string_view key, const DecodeLimits& limits,
                 std::array<bool, 3>& seen, SampleBatch& batch) {
  if (key == "type" && !seen[0]) {
    seen[0] = true;
    const std::optional<std::string_view> type = cursor.plain_string();
    return type && *type == "samples";
  }
  if (key == "seq" && !seen[1]) {
    seen[1] = true;
    const std::optional<NumberToken> token = cursor.number();
    std::int64_t seq = 0;
    if (!token || !token_to_int64(*token, 1, std::numeric_limits<std::uint32_t>::max(), seq))
      return false;
    batch.seq = static_cast<std::uint32_t>(seq);
    return true;
  }
  if (key == "samples" && !seen[2]) {
    seen[2] = true;
    return read_rows(cursor, limits, batch.samples);
  }
  return false;
}

}  // namespace

std::optional<SampleBatch> decode_samples_fast(std::string_view text, const DecodeLimits& limits) {
  Cursor cursor(text);
  if (!cursor.eat('{')) return std::nullopt;
  std::array<bool, 3> seen{};  // type, seq, samples
  SampleBatch batch;
  do {
    const std::optional<std::string_view> key = cursor.plain_string();
    if (!key || !cursor.eat(':') || !read_member(cursor, *key, limits, seen, batch))
      return std::nullopt;
  } while (cursor.eat(','));
  if (!cursor.eat('}')) return std::nullopt;
  cursor.skip_ws();
  // Trailing text, or a missing member: the DOM path words the error.
  if (!cursor.at_end() || !seen[0] || !seen[1] || !seen[2]) return std::nullopt;
  return batch;
}

}  // namespace pdr::proto::detail
