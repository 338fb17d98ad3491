#include "stream/stored_settings.h"

#include <nlohmann/json.hpp>

namespace pdr::server {

namespace {

using nlohmann::json;

const char* accel_name(proto::AccelUnit unit) { return unit == proto::AccelUnit::g ? "g" : "m/s^2"; }
const char* gyro_name(proto::GyroUnit unit) { return unit == proto::GyroUnit::degps ? "deg/s" : "rad/s"; }

[[noreturn]] void bad(const std::string& key, const std::string& why) {
  throw std::invalid_argument("settings: \"" + key + "\" " + why);
}

}  // namespace

std::string settings_json(const SessionParams& params) {
  json j{{"mode", proto::mode_name(params.settings.mode)},
         {"calibration", params.settings.calibration.enabled},
         {"output_rate_hz", params.output_rate_hz},
         {"accel_unit", accel_name(params.accel_unit)},
         {"gyro_unit", gyro_name(params.gyro_unit)}};
  // Only where it does something: foot sessions keep the settings they always had.
  if (params.placement == proto::Placement::handheld) j["step_scale"] = params.settings.handheld.length.device_scale;
  return j.dump();
}

void apply_settings_json(SessionParams& params, std::string_view text) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw std::invalid_argument("settings: not a JSON object");
  for (const auto& [key, value] : j.items()) {
    if (key == "mode") {
      const auto mode = value.is_string() ? proto::mode_from_string(value.get<std::string>()) : std::nullopt;
      if (!mode) bad(key, "must be \"ekf\" or \"seed\"");
      params.settings.mode = *mode;
    } else if (key == "calibration") {
      if (!value.is_boolean()) bad(key, "must be true or false");
      params.settings.calibration.enabled = value.get<bool>();
    } else if (key == "output_rate_hz") {
      if (!value.is_number() || value.get<double>() < 0.0 || value.get<double>() > proto::kMaxOutputRateHz) {
        bad(key, "must be a number in 0 .. 1000 (0: every sample)");
      }
      params.output_rate_hz = value.get<double>();
    } else if (key == "accel_unit") {
      if (value == "g") params.accel_unit = proto::AccelUnit::g;
      else if (value == "m/s^2") params.accel_unit = proto::AccelUnit::mps2;
      else bad(key, "must be \"m/s^2\" or \"g\"");
    } else if (key == "gyro_unit") {
      if (value == "deg/s") params.gyro_unit = proto::GyroUnit::degps;
      else if (value == "rad/s") params.gyro_unit = proto::GyroUnit::radps;
      else bad(key, "must be \"rad/s\" or \"deg/s\"");
    } else if (key == "step_scale") {
      if (!value.is_number() || value.get<double>() < proto::kMinStepScale ||
          value.get<double>() > proto::kMaxStepScale) {
        bad(key, "must be a number in 0.3 .. 3 (1: the model's step length)");
      }
      params.settings.handheld.length.device_scale = value.get<double>();
    } else {
      bad(key, "is not a setting (mode, calibration, output_rate_hz, step_scale)");
    }
  }
}

SessionParams stored_session_params(const storage::SessionInfo& info) {
  SessionParams params;
  params.session_id = info.id;
  params.device_id = info.device_id;
  params.sample_rate_hz = info.sample_rate_hz;
  params.placement = proto::placement_from_string(info.placement).value_or(proto::Placement::foot);
  apply_settings_json(params, info.settings_json);
  return params;
}

std::string calibration_json(const CalibrationResult& c) {
  const json j{{"status", to_string(c.status)},
               {"gyro_bias_radps", {c.gyro_bias_radps.x, c.gyro_bias_radps.y, c.gyro_bias_radps.z}},
               {"gravity_mps2", c.gravity_mps2},
               {"sample_rate_hz", c.sample_rate_hz},
               {"roll_rad", c.roll_rad},
               {"pitch_rad", c.pitch_rad}};
  return j.dump();
}

}  // namespace pdr::server
