// Decoding of device text frames (hello, samples, end). Runs on the server's network threads
// for every JSON frame, so it never throws and checks each type before reading a value.
#include <algorithm>

#include "json_reader.h"
#include "json_samples_fast.h"
#include "pdr/proto/json_codec.h"

namespace pdr::proto {

namespace {

using namespace detail;

constexpr std::size_t kValuesPerSample = 7;  // t_us, ax, ay, az, gx, gy, gz
constexpr std::size_t kValuesPerMagSample = 10;  // ... then mx, my, mz (microtesla)

Error hello_error(std::string message) {
  return make_error(ErrorCode::bad_hello, std::move(message));
}

bool valid_device_id(std::string_view id) {
  if (id.empty() || id.size() > kMaxDeviceIdBytes) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == ':' || c == '-';
  });
}

// A hello field error as bad_hello (the generic readers say missing_field / wrong_type).
template <class T>
Result<T> as_hello_field(Result<T> field) {
  if (field) return field;
  return hello_error(field.error().message);
}

std::optional<Error> read_identity(const Json& object, Hello& hello) {
  Result<std::int64_t> protocol = read_integer(object, "protocol", 0, 1'000'000);
  if (!protocol) return hello_error(protocol.error().message);
  if (protocol.value() != kProtocolVersion) {
    return make_error(ErrorCode::unsupported_protocol,
                      "protocol " + std::to_string(protocol.value()) +
                          " is not supported (this server speaks 1)");
  }
  hello.protocol = static_cast<int>(protocol.value());
  Result<std::string> device_id = as_hello_field(read_string(object, "device_id"));
  if (!device_id) return device_id.error();
  if (!valid_device_id(device_id.value())) {
    return hello_error("device_id must be 1..128 characters of A-Z a-z 0-9 . _ : -");
  }
  hello.device_id = std::move(device_id).value();
  Result<std::string> token = as_hello_field(read_string(object, "token"));
  if (!token) return token.error();
  if (token.value().size() > kMaxTokenBytes) return hello_error("token is longer than 256 bytes");
  hello.token = std::move(token).value();
  return std::nullopt;
}

std::optional<Error> read_sample_rate(const Json& object, Hello& hello) {
  Result<double> rate = read_double(object, "sample_rate_hz");
  if (!rate || rate.value() < kMinSampleRateHz || rate.value() > kMaxSampleRateHz) {
    return make_error(ErrorCode::bad_sample_rate, "sample_rate_hz must be a number in 1 .. 10000");
  }
  hello.sample_rate_hz = rate.value();
  return std::nullopt;
}

std::optional<Error> read_placement(const Json& object, Hello& hello) {
  Result<std::string> placement = as_hello_field(read_string(object, "placement"));
  if (!placement) return placement.error();
  const std::optional<Placement> known = placement_from_string(placement.value());
  if (!known) {
    return make_error(ErrorCode::unsupported_placement,
                      "placement must be \"foot\" or \"handheld\"");
  }
  hello.placement = *known;
  return std::nullopt;
}

std::optional<Error> read_units(const Json& object, Hello& hello) {
  const Json* units = find(object, "units");
  if (units == nullptr) return std::nullopt;
  if (!units->is_object()) return hello_error("units must be an object");
  const auto unit = [&](std::string_view key) -> std::optional<std::string> {
    const Json* value = find(*units, key);
    if (value == nullptr) return std::string();
    if (!value->is_string()) return std::nullopt;
    return value->get<std::string>();
  };
  const auto time = unit("time");
  const auto accel = unit("accel");
  const auto gyro = unit("gyro");
  if (!time || !accel || !gyro)
    return hello_error("units.time, units.accel and units.gyro must be strings");
  const auto fail = [] {
    return make_error(
        ErrorCode::unsupported_units,
        "supported units: time \"us\"; accel \"m/s^2\" or \"g\"; gyro \"rad/s\" or \"deg/s\"");
  };
  if (!time->empty() && *time != "us") return fail();
  if (accel->empty() || *accel == "m/s^2") {
    hello.accel_unit = AccelUnit::mps2;
  } else if (*accel == "g") {
    hello.accel_unit = AccelUnit::g;
  } else {
    return fail();
  }
  if (gyro->empty() || *gyro == "rad/s") {
    hello.gyro_unit = GyroUnit::radps;
  } else if (*gyro == "deg/s") {
    hello.gyro_unit = GyroUnit::degps;
  } else {
    return fail();
  }
  return std::nullopt;
}

std::optional<Error> read_estimator_options(const Json& object, Hello& hello) {
  if (const Json* mode = find(object, "mode")) {
    const std::optional<Mode> known =
        mode->is_string() ? mode_from_string(mode->get<std::string>()) : std::nullopt;
    if (!known) return hello_error("mode must be \"ekf\" or \"seed\"");
    hello.mode = *known;
  }
  if (find(object, "calibration") != nullptr) {
    Result<bool> calibration = as_hello_field(read_bool(object, "calibration"));
    if (!calibration) return calibration.error();
    hello.calibration = calibration.value();
  }
  if (find(object, "output_rate_hz") != nullptr) {
    Result<double> rate = read_double(object, "output_rate_hz");
    if (!rate || rate.value() < 0.0 || rate.value() > kMaxOutputRateHz) {
      return hello_error("output_rate_hz must be a number in 0 .. 1000 (0: every sample)");
    }
    hello.output_rate_hz = rate.value();
  }
  if (find(object, "ack_interval_ms") != nullptr) {
    Result<std::int64_t> interval = read_integer(object, "ack_interval_ms", 0, kMaxAckIntervalMs);
    if (!interval) return hello_error("ack_interval_ms must be an integer in 0 .. 10000 (0: an ack per frame)");
    hello.ack_interval_ms = static_cast<std::uint32_t>(interval.value());
  }
  if (find(object, "step_scale") != nullptr) {
    Result<double> scale = read_double(object, "step_scale");
    if (!scale || scale.value() < kMinStepScale || scale.value() > kMaxStepScale) {
      return hello_error("step_scale must be a number in 0.3 .. 3 (1: the model's step length)");
    }
    hello.step_scale = scale.value();
  }
  if (find(object, "gyroscope") != nullptr) {
    Result<bool> gyroscope = as_hello_field(read_bool(object, "gyroscope"));
    if (!gyroscope) return gyroscope.error();
    hello.gyroscope = gyroscope.value();
  }
  if (!hello.gyroscope && hello.placement == Placement::foot) {
    return hello_error("gyroscope false needs placement \"handheld\": foot tracking integrates the rates");
  }
  return std::nullopt;
}

std::optional<Error> read_session_options(const Json& object, Hello& hello) {
  if (const Json* encoding = find(object, "encoding")) {
    const std::string text = encoding->is_string() ? encoding->get<std::string>() : std::string();
    if (text == "json") {
      hello.encoding = Encoding::json;
    } else if (text == "binary") {
      hello.encoding = Encoding::binary;
    } else {
      return hello_error("encoding must be \"json\" or \"binary\"");
    }
  }
  if (find(object, "session_id") != nullptr) {
    Result<std::string> id = as_hello_field(read_string(object, "session_id"));
    if (!id) return id.error();
    if (id.value().empty() || id.value().size() > kMaxSessionIdBytes) {
      return hello_error("session_id must be 1..128 bytes");
    }
    hello.session_id = std::move(id).value();
  }
  return std::nullopt;
}

Result<ClientMessage> decode_hello(const Json& object) {
  Hello hello;
  for (auto* reader : {read_identity, read_sample_rate, read_placement, read_units,
                       read_estimator_options, read_session_options}) {
    if (std::optional<Error> error = reader(object, hello)) return *std::move(error);
  }
  return ClientMessage{std::move(hello)};
}

// One sample: 7 numbers, or 10 with a magnetometer reading; the first an integer.
std::optional<Error> decode_sample(const Json& row, std::size_t index, ImuSample& sample) {
  const auto where = [&] { return "sample " + std::to_string(index); };
  if (!row.is_array() || (row.size() != kValuesPerSample && row.size() != kValuesPerMagSample)) {
    return make_error(ErrorCode::wrong_type, where() + " must be an array of 7 numbers (10 with mx, my, mz)");
  }
  if (!row[0].is_number())
    return make_error(ErrorCode::wrong_type, where() + ": t_us must be a number");
  const std::optional<std::int64_t> t_us = as_int64(row[0]);
  if (!t_us || *t_us <= -kMaxAbsTimeUs || *t_us >= kMaxAbsTimeUs)
    return make_error(ErrorCode::bad_number, where() + ": t_us must be an integer within +-2^61");
  std::array<double, kValuesPerMagSample - 1> v{};
  for (std::size_t i = 0; i + 1 < row.size(); ++i) {
    const Json& value = row[i + 1];
    if (!value.is_number()) {
      return make_error(ErrorCode::wrong_type,
                        where() + ": value " + std::to_string(i + 1) + " is not a number");
    }
    v[i] = value.get<double>();
  }
  sample = {*t_us, {v[0], v[1], v[2]}, {v[3], v[4], v[5]}, {v[6], v[7], v[8]},
            row.size() == kValuesPerMagSample};
  return std::nullopt;
}

Result<ClientMessage> decode_samples(const Json& object, const DecodeLimits& limits) {
  Result<std::uint32_t> seq = read_seq(object);
  if (!seq) return seq.error();
  const Json* rows = find(object, "samples");
  if (rows == nullptr) return missing("samples");
  if (!rows->is_array()) return wrong("samples", "an array of samples");
  if (rows->empty()) return make_error(ErrorCode::empty_batch, "samples is empty");
  if (rows->size() > limits.max_samples_per_frame) {
    return make_error(ErrorCode::too_many_samples,
                      std::to_string(rows->size()) + " samples in one frame (limit " +
                          std::to_string(limits.max_samples_per_frame) + ")");
  }
  SampleBatch batch;
  batch.seq = seq.value();
  batch.samples.resize(rows->size());
  for (std::size_t i = 0; i < rows->size(); ++i) {
    if (std::optional<Error> error = decode_sample((*rows)[i], i, batch.samples[i]))
      return *std::move(error);
  }
  return ClientMessage{std::move(batch)};
}

}  // namespace

Result<ClientMessage> detail::decode_client_text_dom(std::string_view text,
                                                     const DecodeLimits& limits) {
  Result<Json> parsed = parse_object(text);
  if (!parsed) return parsed.error();
  const Json& object = parsed.value();
  Result<std::string> type = read_string(object, "type");
  if (!type) return type.error();
  if (type.value() == "samples") return decode_samples(object, limits);
  if (type.value() == "hello") return decode_hello(object);
  if (type.value() == "end") return ClientMessage{EndMessage{}};
  return make_error(ErrorCode::unknown_type,
                    "unknown message type \"" + type.value().substr(0, 64) + "\"");
}

Result<ClientMessage> decode_client_text(std::string_view text, const DecodeLimits& limits) {
  // Nearly every text frame of a session is a plain samples message: those skip the DOM.
  if (std::optional<SampleBatch> batch = detail::decode_samples_fast(text, limits))
    return ClientMessage{*std::move(batch)};
  return detail::decode_client_text_dom(text, limits);
}

}  // namespace pdr::proto
