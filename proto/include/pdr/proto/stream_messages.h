// Messages of the streaming protocol v1 (docs/protocol.md) as plain values, the stable error
// codes with their close codes, and the Result type every stream codec returns.
// No JSON or network headers here: the server and clients include this cheaply.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "pdr/core/estimator.h"
#include "pdr/core/settings.h"
#include "pdr/core/types.h"

namespace pdr::proto {

inline constexpr int kProtocolVersion = 1;

/// Stable error codes (docs/protocol.md section 8). The order is the metrics index; append only.
enum class ErrorCode : std::uint8_t {
  bad_hello,
  unsupported_protocol,
  unsupported_placement,
  unsupported_units,
  bad_sample_rate,
  unauthorized,
  device_mismatch,
  unknown_session,
  handshake_timeout,
  session_taken_over,
  too_many_sessions,
  too_many_subscribers,
  subscriber_too_slow,
  hello_expected,
  unexpected_hello,
  malformed_json,
  unknown_type,
  missing_field,
  wrong_type,
  bad_number,
  empty_batch,
  too_many_samples,
  truncated,
  bad_magic,
  unsupported_version,
  bad_flags,
  count_mismatch,
  sequence_gap,
  internal_error,
  storage_unavailable,
  sample_nonfinite,
  time_backwards,
  time_gap,
  rate_mismatch,
  sample_out_of_range,
};
inline constexpr std::size_t kErrorCodeCount =
    static_cast<std::size_t>(ErrorCode::sample_out_of_range) + 1;

/// The code as written on the wire, e.g. "sequence_gap".
std::string_view to_string(ErrorCode code);
std::optional<ErrorCode> error_code_from_string(std::string_view text);
/// Fatal codes end the connection (with close_code_for); the others are warnings.
bool is_fatal(ErrorCode code);
/// WebSocket close code that follows a fatal error; 0 for warnings.
std::uint16_t close_code_for(ErrorCode code);

/// WebSocket close codes used by the server (docs/protocol.md section 8).
namespace close_code {
inline constexpr std::uint16_t normal = 1000;
inline constexpr std::uint16_t going_away = 1001;
inline constexpr std::uint16_t too_big = 1009;
inline constexpr std::uint16_t internal_error = 1011;
inline constexpr std::uint16_t try_again_later = 1013;
inline constexpr std::uint16_t protocol_error = 4400;
inline constexpr std::uint16_t unauthorized = 4401;
inline constexpr std::uint16_t forbidden = 4403;
inline constexpr std::uint16_t unknown_session = 4404;
inline constexpr std::uint16_t handshake_timeout = 4408;
inline constexpr std::uint16_t taken_over = 4409;
inline constexpr std::uint16_t too_slow = 4429;
inline constexpr std::uint16_t server_full = 4503;
}  // namespace close_code

struct Error {
  ErrorCode code = ErrorCode::internal_error;
  std::string message;  ///< one human sentence; names the field or byte offset when it can
};

/// A value or an Error; codecs return it instead of throwing.
template <class T>
class Result {
 public:
  Result(T value)
      : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error) : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT
  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }
  /// Preconditions: ok() for value(), !ok() for error().
  const T& value() const& { return std::get<0>(state_); }
  T& value() & { return std::get<0>(state_); }
  T&& value() && { return std::get<0>(std::move(state_)); }
  const Error& error() const { return std::get<1>(state_); }

 private:
  std::variant<T, Error> state_;
};

inline Error make_error(ErrorCode code, std::string message) {
  return {code, std::move(message)};
}

// ---- client to server --------------------------------------------------------------------

using pdr::Placement;  // the estimators' enum: the wire names the same two placements
enum class AccelUnit { mps2, g };      ///< "m/s^2", "g" (standard gravity 9.80665 m/s^2)
enum class GyroUnit { radps, degps };  ///< "rad/s", "deg/s"
enum class Encoding { json, binary };

inline constexpr double kStandardGravityMps2 = 9.80665;
inline constexpr double kMinSampleRateHz = 1.0;
inline constexpr double kMaxSampleRateHz = 10000.0;
inline constexpr double kMaxOutputRateHz = 1000.0;
/// Longest ack interval a hello may ask for, ms (well inside the idle timeout's pings).
inline constexpr std::uint32_t kMaxAckIntervalMs = 10'000;
/// A walker's steps against the model's: children to tall runners, not arbitrary numbers.
inline constexpr double kMinStepScale = 0.3;
inline constexpr double kMaxStepScale = 3.0;
inline constexpr std::size_t kMaxDeviceIdBytes = 128;
inline constexpr std::size_t kMaxTokenBytes = 256;
inline constexpr std::size_t kMaxSessionIdBytes = 128;
/// |t_us| must stay below this (about 73,000 years), so that differences of two device times
/// never overflow int64 anywhere downstream; decoders refuse larger values (bad_number).
inline constexpr std::int64_t kMaxAbsTimeUs = std::int64_t{1} << 61;

struct Hello {
  int protocol = kProtocolVersion;
  std::string device_id;
  std::string token;
  double sample_rate_hz = 0.0;
  Placement placement = Placement::foot;
  AccelUnit accel_unit = AccelUnit::mps2;
  GyroUnit gyro_unit = GyroUnit::radps;
  Mode mode = Mode::ekf;
  bool calibration = true;
  std::optional<double> output_rate_hz;   ///< 0 = every sample; absent: the server's default
  std::optional<double> step_scale;       ///< handheld: per-user factor on step lengths (1 = none)
  /// handheld: false for a phone with no gyroscope; the frames' gx,gy,gz are then ignored (send
  /// zeros) and the heading is reported degraded. A foot session needs one (refused).
  bool gyroscope = true;
  /// Cumulative acks (and the estimates before them) at most this often, ms; absent or 0: an
  /// ack for every frame (what clients that do not ask get).
  std::optional<std::uint32_t> ack_interval_ms;
  std::optional<Encoding> encoding;       ///< informational
  std::optional<std::string> session_id;  ///< resume
};

/// One sample frame (JSON or binary): values still in the hello's units.
struct SampleBatch {
  std::uint32_t seq = 0;  ///< >= 1
  std::vector<ImuSample> samples;
};

struct EndMessage {};

using ClientMessage = std::variant<Hello, SampleBatch, EndMessage>;

/// What decoders accept; the server fills it from its limits.
struct DecodeLimits {
  std::size_t max_samples_per_frame = 1000;
};

// ---- server to client --------------------------------------------------------------------

struct Limits {
  std::size_t max_frame_bytes = 262144;
  std::size_t max_samples_per_frame = 1000;
  double idle_timeout_s = 30.0;
  double linger_s = 60.0;
};

struct Welcome {
  std::string session_id;
  bool resumed = false;
  std::uint32_t resume_seq = 0;  ///< last acknowledged sequence number
  std::string device_id;
  double sample_rate_hz = 0.0;
  Placement placement = Placement::foot;
  Mode mode = Mode::ekf;
  CalibrationStatus calibration = CalibrationStatus::waiting;
  double output_rate_hz = 0.0;  ///< effective; 0 = every sample
  Limits limits;
  std::uint32_t ack_interval_ms = 0;  ///< effective; 0 = an ack for every frame
};

struct Ack {
  std::uint32_t seq = 0;
};

struct PosesMessage {
  std::uint32_t seq = 0;
  std::vector<Pose> poses;
};

struct StepMessage {
  std::uint32_t seq = 0;
  Step step;
};

struct CalibrationMessage {
  std::uint32_t seq = 0;
  CalibrationStatus status = CalibrationStatus::waiting;
  Vec3 gyro_bias_radps;
  double gravity_mps2 = 0.0;
  double sample_rate_hz = 0.0;
};

struct EndedMessage {
  std::string session_id;
  std::uint32_t last_seq = 0;
  std::uint64_t samples = 0;
  std::uint32_t steps = 0;
  double distance_m = 0.0;
  std::optional<Pose> pose;  ///< last pose; absent if the session got no sample
  /// Hand-held sessions: where the phone was carried ("hand", "pocket", "bag", "swinging",
  /// "unknown") and whether the heading is the walking direction; absent for the foot.
  std::optional<std::string> carry_mode{};
  bool heading_degraded = false;
};

struct ErrorMessage {
  std::string code;  ///< as sent; error_code_from_string() maps it (a newer server may add codes)
  std::string message;
  std::optional<std::uint32_t> seq;
  bool fatal = false;
};

struct LiveMessage {
  std::string session_id;
  std::string device_id;
  double output_rate_hz = 0.0;
  Placement placement = Placement::foot;
  Mode mode = Mode::ekf;
  CalibrationStatus calibration = CalibrationStatus::waiting;
};

/// A server message type this client does not know (ignored by the rules of section 10).
struct UnknownMessage {
  std::string type;
};

using ServerMessage = std::variant<Welcome, Ack, PosesMessage, StepMessage, CalibrationMessage,
                                   EndedMessage, ErrorMessage, LiveMessage, UnknownMessage>;

// ---- names on the wire --------------------------------------------------------------------

std::string_view to_string(Placement placement);
std::string_view to_string(Encoding encoding);
std::string_view mode_name(Mode mode);  ///< "ekf" / "seed"
std::optional<Placement> placement_from_string(std::string_view text);
std::optional<Mode> mode_from_string(std::string_view text);
std::optional<CalibrationStatus> calibration_status_from_string(std::string_view text);

}  // namespace pdr::proto
