// Hand-written JSON encoders: the server sends a message per frame per session, so these avoid
// building a DOM and format numbers straight into the output with std::to_chars.
#include <array>
#include <charconv>
#include <cmath>

#include "json_writer.h"
#include "pdr/proto/json_codec.h"

namespace pdr::proto {

namespace detail {

void put_double(std::string& out, double value) {
  if (!std::isfinite(value)) {  // JSON has no NaN or infinity
    out += "null";
    return;
  }
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

void put_int(std::string& out, std::int64_t value) {
  std::array<char, 24> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

void put_uint(std::string& out, std::uint64_t value) {
  std::array<char, 24> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

void put_vec3(std::string& out, const Vec3& v) {
  out += '[';
  put_double(out, v.x);
  out += ',';
  put_double(out, v.y);
  out += ',';
  put_double(out, v.z);
  out += ']';
}

void put_key(std::string& out, std::string_view key) {
  out += ",\"";
  out += key;  // keys are our own ASCII literals
  out += "\":";
}

}  // namespace detail

namespace {

using namespace detail;

// Length of the well-formed UTF-8 sequence at text[i], or 0 if it is ill-formed.
std::size_t utf8_sequence_length(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  std::size_t length = 0;
  unsigned char min_second = 0x80;
  unsigned char max_second = 0xBF;
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    if (lead == 0xE0) min_second = 0xA0;  // overlong
    if (lead == 0xED) max_second = 0x9F;  // surrogates
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    if (lead == 0xF0) min_second = 0x90;  // overlong
    if (lead == 0xF4) max_second = 0x8F;  // beyond U+10FFFF
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  if (byte(i + 1) < min_second || byte(i + 1) > max_second) return 0;
  for (std::size_t k = 2; k < length; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return length;
}

void put_escaped_ascii(std::string& out, unsigned char c) {
  switch (c) {
    case '"': out += "\\\""; return;
    case '\\': out += "\\\\"; return;
    case '\n': out += "\\n"; return;
    case '\r': out += "\\r"; return;
    case '\t': out += "\\t"; return;
    default: break;
  }
  if (c < 0x20 || c == 0x7F) {
    constexpr std::string_view kHex = "0123456789abcdef";
    out += "\\u00";
    out += kHex[c >> 4];
    out += kHex[c & 0xF];
    return;
  }
  out += static_cast<char>(c);
}

void put_string_field(std::string& out, std::string_view key, std::string_view value) {
  put_key(out, key);
  append_json_string(out, value);
}

}  // namespace

void append_json_string(std::string& out, std::string_view text) {
  out += '"';
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      put_escaped_ascii(out, c);
      ++i;
      continue;
    }
    const std::size_t length = utf8_sequence_length(text, i);
    if (length == 0) {
      out += "\xEF\xBF\xBD";  // U+FFFD for each ill-formed byte
      ++i;
    } else {
      out.append(text.substr(i, length));
      i += length;
    }
  }
  out += '"';
}

void append_pose_array(std::string& out, const Pose& pose) {
  out += '[';
  put_int(out, pose.t_us);
  for (double value : {pose.p_nav_m.x, pose.p_nav_m.y, pose.p_nav_m.z, pose.v_nav_mps.x,
                       pose.v_nav_mps.y, pose.v_nav_mps.z, pose.q_nav_from_body.w,
                       pose.q_nav_from_body.x, pose.q_nav_from_body.y, pose.q_nav_from_body.z}) {
    out += ',';
    put_double(out, value);
  }
  out += pose.stance ? ",1]" : ",0]";
}

std::string encode_hello(const Hello& hello) {
  std::string out = "{\"type\":\"hello\"";
  put_key(out, "protocol");
  put_int(out, hello.protocol);
  put_string_field(out, "device_id", hello.device_id);
  put_string_field(out, "token", hello.token);
  put_key(out, "sample_rate_hz");
  put_double(out, hello.sample_rate_hz);
  put_string_field(out, "placement", to_string(hello.placement));
  out += ",\"units\":{\"time\":\"us\",\"accel\":";
  out += hello.accel_unit == AccelUnit::g ? "\"g\"" : "\"m/s^2\"";
  out += ",\"gyro\":";
  out += hello.gyro_unit == GyroUnit::degps ? "\"deg/s\"}" : "\"rad/s\"}";
  put_string_field(out, "mode", mode_name(hello.mode));
  put_key(out, "calibration");
  out += hello.calibration ? "true" : "false";
  if (hello.output_rate_hz) {
    put_key(out, "output_rate_hz");
    put_double(out, *hello.output_rate_hz);
  }
  if (hello.ack_interval_ms) {
    put_key(out, "ack_interval_ms");
    put_uint(out, *hello.ack_interval_ms);
  }
  if (hello.step_scale) {
    put_key(out, "step_scale");
    put_double(out, *hello.step_scale);
  }
  if (!hello.gyroscope) {
    put_key(out, "gyroscope");
    out += "false";
  }
  if (hello.encoding) put_string_field(out, "encoding", to_string(*hello.encoding));
  if (hello.session_id) put_string_field(out, "session_id", *hello.session_id);
  out += '}';
  return out;
}

void append_samples_json(std::string& out, std::uint32_t seq, std::span<const ImuSample> samples) {
  out += "{\"type\":\"samples\",\"seq\":";
  put_uint(out, seq);
  out += ",\"samples\":[";
  bool first = true;
  for (const ImuSample& s : samples) {
    out += first ? "[" : ",[";
    first = false;
    put_int(out, s.t_us);
    for (double value : {s.accel_mps2.x, s.accel_mps2.y, s.accel_mps2.z, s.gyro_radps.x,
                         s.gyro_radps.y, s.gyro_radps.z}) {
      out += ',';
      put_double(out, value);
    }
    if (s.has_mag) {
      for (double value : {s.mag_uT.x, s.mag_uT.y, s.mag_uT.z}) {
        out += ',';
        put_double(out, value);
      }
    }
    out += ']';
  }
  out += "]}";
}

std::string encode_samples_json(std::uint32_t seq, std::span<const ImuSample> samples) {
  std::string out;
  out.reserve(40 + samples.size() * 140);
  append_samples_json(out, seq, samples);
  return out;
}

std::string encode_end() {
  return "{\"type\":\"end\"}";
}

std::string encode_welcome(const Welcome& w) {
  std::string out = "{\"type\":\"welcome\",\"protocol\":1";
  put_string_field(out, "session_id", w.session_id);
  put_key(out, "resumed");
  out += w.resumed ? "true" : "false";
  put_key(out, "resume_seq");
  put_uint(out, w.resume_seq);
  put_string_field(out, "device_id", w.device_id);
  put_key(out, "sample_rate_hz");
  put_double(out, w.sample_rate_hz);
  put_string_field(out, "placement", to_string(w.placement));
  put_string_field(out, "mode", mode_name(w.mode));
  put_string_field(out, "calibration", to_string(w.calibration));
  put_key(out, "output_rate_hz");
  put_double(out, w.output_rate_hz);
  out += ",\"limits\":{\"max_frame_bytes\":";
  put_uint(out, w.limits.max_frame_bytes);
  put_key(out, "max_samples_per_frame");
  put_uint(out, w.limits.max_samples_per_frame);
  put_key(out, "idle_timeout_s");
  put_double(out, w.limits.idle_timeout_s);
  put_key(out, "linger_s");
  put_double(out, w.limits.linger_s);
  out += '}';
  put_key(out, "ack_interval_ms");
  put_uint(out, w.ack_interval_ms);
  out += '}';
  return out;
}

void append_ack(std::string& out, std::uint32_t seq) {
  out += "{\"type\":\"ack\",\"seq\":";
  put_uint(out, seq);
  out += '}';
}

std::string encode_ack(std::uint32_t seq) {
  std::string out;
  append_ack(out, seq);
  return out;
}

std::string encode_poses(std::uint32_t seq, std::span<const Pose> poses) {
  std::string out;
  // A pose row is at most ~275 characters (t_us, ten shortest round-trip doubles of up to 24
  // characters, stance, commas): one allocation for the message, not a regrowth per pose.
  out.reserve(48 + poses.size() * 280);
  out += "{\"type\":\"poses\",\"seq\":";
  put_uint(out, seq);
  out += ",\"poses\":[";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (i != 0) out += ',';
    append_pose_array(out, poses[i]);
  }
  out += "]}";
  return out;
}

std::string encode_step(std::uint32_t seq, const Step& step) {
  std::string out = "{\"type\":\"step\",\"seq\":";
  put_uint(out, seq);
  put_key(out, "t_us");
  put_int(out, step.t_us);
  put_key(out, "index");
  put_uint(out, step.index);
  put_key(out, "p");
  put_vec3(out, step.p_nav_m);
  put_key(out, "length_m");
  put_double(out, step.length_m);
  out += '}';
  return out;
}

std::string encode_calibration(std::uint32_t seq, const CalibrationResult& calibration) {
  std::string out = "{\"type\":\"calibration\",\"seq\":";
  put_uint(out, seq);
  put_string_field(out, "status", to_string(calibration.status));
  put_key(out, "gyro_bias_radps");
  put_vec3(out, calibration.gyro_bias_radps);
  put_key(out, "gravity_mps2");
  put_double(out, calibration.gravity_mps2);
  put_key(out, "sample_rate_hz");
  put_double(out, calibration.sample_rate_hz);
  out += '}';
  return out;
}

std::string encode_ended(const EndedMessage& ended) {
  std::string out = "{\"type\":\"ended\"";
  put_string_field(out, "session_id", ended.session_id);
  put_key(out, "last_seq");
  put_uint(out, ended.last_seq);
  put_key(out, "samples");
  put_uint(out, ended.samples);
  put_key(out, "steps");
  put_uint(out, ended.steps);
  put_key(out, "distance_m");
  put_double(out, ended.distance_m);
  put_key(out, "pose");
  if (ended.pose) {
    append_pose_array(out, *ended.pose);
  } else {
    out += "null";
  }
  if (ended.carry_mode) {
    put_string_field(out, "carry_mode", *ended.carry_mode);
    put_key(out, "heading");
    out += ended.heading_degraded ? "\"degraded\"" : "\"ok\"";
  }
  out += '}';
  return out;
}

std::string encode_error(ErrorCode code, std::string_view message, std::uint32_t seq) {
  std::string out = "{\"type\":\"error\"";
  put_string_field(out, "code", to_string(code));
  put_string_field(out, "message", message);
  if (seq != 0) {
    put_key(out, "seq");
    put_uint(out, seq);
  }
  put_key(out, "fatal");
  out += is_fatal(code) ? "true" : "false";
  out += '}';
  return out;
}

std::string encode_live(const LiveMessage& live) {
  std::string out = "{\"type\":\"live\",\"protocol\":1";
  put_string_field(out, "session_id", live.session_id);
  put_string_field(out, "device_id", live.device_id);
  put_key(out, "output_rate_hz");
  put_double(out, live.output_rate_hz);
  put_string_field(out, "placement", to_string(live.placement));
  put_string_field(out, "mode", mode_name(live.mode));
  put_string_field(out, "calibration", to_string(live.calibration));
  out += '}';
  return out;
}

}  // namespace pdr::proto
