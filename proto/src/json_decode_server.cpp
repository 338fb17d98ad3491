// Decoding of server text messages, for clients (pdr-replay, pdr-loadgen, tests).
#include "json_reader.h"
#include "pdr/proto/json_codec.h"

namespace pdr::proto {

namespace {

using namespace detail;

constexpr std::size_t kValuesPerPose = 12;

Result<std::uint32_t> read_u32(const Json& object, std::string_view key) {
  Result<std::int64_t> value =
      read_integer(object, key, 0, std::numeric_limits<std::uint32_t>::max());
  if (!value) return value.error();
  return static_cast<std::uint32_t>(value.value());
}

// A number, or NaN for null; error if neither.
Result<double> read_number_or_null(const Json& object, std::string_view key) {
  const Json* value = find(object, key);
  if (value == nullptr) return missing(key);
  const std::optional<double> number = as_double_or_null(*value);
  if (!number) return wrong(key, "a number");
  return *number;
}

Result<Vec3> read_vec3(const Json& object, std::string_view key) {
  const Json* value = find(object, key);
  if (value == nullptr) return missing(key);
  if (!value->is_array() || value->size() != 3) return wrong(key, "an array of 3 numbers");
  std::array<double, 3> v{};
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::optional<double> number = as_double_or_null((*value)[i]);
    if (!number) return wrong(key, "an array of 3 numbers");
    v[i] = *number;
  }
  return Vec3{v[0], v[1], v[2]};
}

Result<Pose> decode_pose(const Json& row) {
  if (!row.is_array() || row.size() != kValuesPerPose)
    return wrong("pose", "an array of 12 numbers");
  const std::optional<std::int64_t> t_us = as_int64(row[0]);
  if (!t_us) return make_error(ErrorCode::bad_number, "pose t_us must be an integer");
  std::array<double, kValuesPerPose - 2> v{};
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::optional<double> number = as_double_or_null(row[i + 1]);
    if (!number) return wrong("pose", "an array of 12 numbers");
    v[i] = *number;
  }
  const std::optional<std::int64_t> stance = as_int64(row[kValuesPerPose - 1]);
  if (!stance || (*stance != 0 && *stance != 1)) return wrong("pose stance", "0 or 1");
  Pose pose;
  pose.t_us = *t_us;
  pose.p_nav_m = {v[0], v[1], v[2]};
  pose.v_nav_mps = {v[3], v[4], v[5]};
  pose.q_nav_from_body = {v[6], v[7], v[8], v[9]};
  pose.stance = *stance == 1;
  return pose;
}

template <class Enum>
Result<Enum> read_enum(const Json& object, std::string_view key,
                       std::optional<Enum> (*from_string)(std::string_view)) {
  Result<std::string> text = read_string(object, key);
  if (!text) return text.error();
  const std::optional<Enum> value = from_string(text.value());
  if (!value) return wrong(key, "a known name");
  return *value;
}

Result<ServerMessage> decode_welcome(const Json& o) {
  Welcome w;
  Result<std::string> id = read_string(o, "session_id");
  Result<bool> resumed = read_bool(o, "resumed");
  Result<std::uint32_t> resume_seq = read_u32(o, "resume_seq");
  Result<std::string> device = read_string(o, "device_id");
  Result<double> rate = read_double(o, "sample_rate_hz");
  Result<double> output = read_double(o, "output_rate_hz");
  Result<Placement> placement = read_enum<Placement>(o, "placement", placement_from_string);
  Result<Mode> mode = read_enum<Mode>(o, "mode", mode_from_string);
  Result<CalibrationStatus> calibration =
      read_enum<CalibrationStatus>(o, "calibration", calibration_status_from_string);
  for (const Error* e :
       {id ? nullptr : &id.error(), resumed ? nullptr : &resumed.error(),
        resume_seq ? nullptr : &resume_seq.error(), device ? nullptr : &device.error(),
        rate ? nullptr : &rate.error(), output ? nullptr : &output.error(),
        placement ? nullptr : &placement.error(), mode ? nullptr : &mode.error(),
        calibration ? nullptr : &calibration.error()}) {
    if (e != nullptr) return *e;
  }
  w = {id.value(),        resumed.value(), resume_seq.value(),  device.value(), rate.value(),
       placement.value(), mode.value(),    calibration.value(), output.value(), {}, 0};
  if (const Json* limits = find(o, "limits"); limits != nullptr && limits->is_object()) {
    Result<std::int64_t> frame_bytes = read_integer(*limits, "max_frame_bytes", 0, INT64_MAX);
    Result<std::int64_t> samples = read_integer(*limits, "max_samples_per_frame", 0, INT64_MAX);
    Result<double> idle = read_double(*limits, "idle_timeout_s");
    Result<double> linger = read_double(*limits, "linger_s");
    if (frame_bytes) w.limits.max_frame_bytes = static_cast<std::size_t>(frame_bytes.value());
    if (samples) w.limits.max_samples_per_frame = static_cast<std::size_t>(samples.value());
    if (idle) w.limits.idle_timeout_s = idle.value();
    if (linger) w.limits.linger_s = linger.value();
  }
  // Absent from servers that predate it: they ack every frame.
  if (find(o, "ack_interval_ms") != nullptr) {
    Result<std::uint32_t> interval = read_u32(o, "ack_interval_ms");
    if (!interval) return interval.error();
    w.ack_interval_ms = interval.value();
  }
  return ServerMessage{std::move(w)};
}

Result<ServerMessage> decode_poses(const Json& o) {
  Result<std::uint32_t> seq = read_u32(o, "seq");
  if (!seq) return seq.error();
  const Json* rows = find(o, "poses");
  if (rows == nullptr) return missing("poses");
  if (!rows->is_array()) return wrong("poses", "an array");
  PosesMessage message{seq.value(), {}};
  message.poses.reserve(rows->size());
  for (const Json& row : *rows) {
    Result<Pose> pose = decode_pose(row);
    if (!pose) return pose.error();
    message.poses.push_back(pose.value());
  }
  return ServerMessage{std::move(message)};
}

Result<ServerMessage> decode_step(const Json& o) {
  Result<std::uint32_t> seq = read_u32(o, "seq");
  Result<std::int64_t> t_us = read_integer(o, "t_us", INT64_MIN, INT64_MAX);
  Result<std::uint32_t> index = read_u32(o, "index");
  Result<Vec3> p = read_vec3(o, "p");
  Result<double> length = read_number_or_null(o, "length_m");
  for (const Error* e : {seq ? nullptr : &seq.error(), t_us ? nullptr : &t_us.error(),
                         index ? nullptr : &index.error(), p ? nullptr : &p.error(),
                         length ? nullptr : &length.error()}) {
    if (e != nullptr) return *e;
  }
  return ServerMessage{
      StepMessage{seq.value(), Step{t_us.value(), index.value(), p.value(), length.value()}}};
}

Result<ServerMessage> decode_calibration(const Json& o) {
  Result<std::uint32_t> seq = read_u32(o, "seq");
  Result<CalibrationStatus> status =
      read_enum<CalibrationStatus>(o, "status", calibration_status_from_string);
  Result<Vec3> bias = read_vec3(o, "gyro_bias_radps");
  Result<double> gravity = read_number_or_null(o, "gravity_mps2");
  Result<double> rate = read_number_or_null(o, "sample_rate_hz");
  for (const Error* e : {seq ? nullptr : &seq.error(), status ? nullptr : &status.error(),
                         bias ? nullptr : &bias.error(), gravity ? nullptr : &gravity.error(),
                         rate ? nullptr : &rate.error()}) {
    if (e != nullptr) return *e;
  }
  return ServerMessage{
      CalibrationMessage{seq.value(), status.value(), bias.value(), gravity.value(), rate.value()}};
}

Result<ServerMessage> decode_ended(const Json& o) {
  EndedMessage m;
  Result<std::string> id = read_string(o, "session_id");
  Result<std::uint32_t> last_seq = read_u32(o, "last_seq");
  Result<std::int64_t> samples = read_integer(o, "samples", 0, INT64_MAX);
  Result<std::uint32_t> steps = read_u32(o, "steps");
  Result<double> distance = read_number_or_null(o, "distance_m");
  for (const Error* e : {id ? nullptr : &id.error(), last_seq ? nullptr : &last_seq.error(),
                         samples ? nullptr : &samples.error(), steps ? nullptr : &steps.error(),
                         distance ? nullptr : &distance.error()}) {
    if (e != nullptr) return *e;
  }
  m = {id.value(),    last_seq.value(), static_cast<std::uint64_t>(samples.value()),
       steps.value(), distance.value(), std::nullopt};
  if (const Json* pose = find(o, "pose"); pose != nullptr && !pose->is_null()) {
    Result<Pose> decoded = decode_pose(*pose);
    if (!decoded) return decoded.error();
    m.pose = decoded.value();
  }
  if (find(o, "carry_mode") != nullptr) {
    Result<std::string> carry = read_string(o, "carry_mode");
    if (!carry) return carry.error();
    m.carry_mode = carry.value();
    Result<std::string> heading = read_string(o, "heading");
    m.heading_degraded = heading && heading.value() == "degraded";
  }
  return ServerMessage{std::move(m)};
}

Result<ServerMessage> decode_error(const Json& o) {
  Result<std::string> code = read_string(o, "code");
  if (!code) return code.error();
  ErrorMessage m{code.value(), {}, std::nullopt, false};
  if (Result<std::string> message = read_string(o, "message")) m.message = message.value();
  if (find(o, "seq") != nullptr) {
    Result<std::uint32_t> seq = read_u32(o, "seq");
    if (!seq) return seq.error();
    m.seq = seq.value();
  }
  if (Result<bool> fatal = read_bool(o, "fatal")) m.fatal = fatal.value();
  return ServerMessage{std::move(m)};
}

Result<ServerMessage> decode_live(const Json& o) {
  Result<std::string> id = read_string(o, "session_id");
  Result<std::string> device = read_string(o, "device_id");
  Result<double> output = read_double(o, "output_rate_hz");
  Result<Placement> placement = read_enum<Placement>(o, "placement", placement_from_string);
  Result<Mode> mode = read_enum<Mode>(o, "mode", mode_from_string);
  Result<CalibrationStatus> calibration =
      read_enum<CalibrationStatus>(o, "calibration", calibration_status_from_string);
  for (const Error* e :
       {id ? nullptr : &id.error(), device ? nullptr : &device.error(),
        output ? nullptr : &output.error(), placement ? nullptr : &placement.error(),
        mode ? nullptr : &mode.error(), calibration ? nullptr : &calibration.error()}) {
    if (e != nullptr) return *e;
  }
  return ServerMessage{LiveMessage{id.value(), device.value(), output.value(), placement.value(),
                                   mode.value(), calibration.value()}};
}

}  // namespace

Result<ServerMessage> decode_server_text(std::string_view text) {
  Result<Json> parsed = parse_object(text);
  if (!parsed) return parsed.error();
  const Json& o = parsed.value();
  Result<std::string> type = read_string(o, "type");
  if (!type) return type.error();
  const std::string& t = type.value();
  if (t == "poses") return decode_poses(o);
  if (t == "ack") {
    Result<std::uint32_t> seq = read_u32(o, "seq");
    if (!seq) return seq.error();
    return ServerMessage{Ack{seq.value()}};
  }
  if (t == "welcome") return decode_welcome(o);
  if (t == "step") return decode_step(o);
  if (t == "calibration") return decode_calibration(o);
  if (t == "ended") return decode_ended(o);
  if (t == "error") return decode_error(o);
  if (t == "live") return decode_live(o);
  return ServerMessage{UnknownMessage{t}};
}

}  // namespace pdr::proto
