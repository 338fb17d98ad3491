#include "pdr/proto/stream_messages.h"

namespace pdr::proto {

namespace {

struct CodeInfo {
  ErrorCode code;
  std::string_view name;
  std::uint16_t close;  ///< 0: a warning
};

// One row per ErrorCode, in enum order (checked by a static_assert below).
constexpr std::array<CodeInfo, kErrorCodeCount> kCodes{{
    {ErrorCode::bad_hello, "bad_hello", close_code::protocol_error},
    {ErrorCode::unsupported_protocol, "unsupported_protocol", close_code::protocol_error},
    {ErrorCode::unsupported_placement, "unsupported_placement", close_code::protocol_error},
    {ErrorCode::unsupported_units, "unsupported_units", close_code::protocol_error},
    {ErrorCode::bad_sample_rate, "bad_sample_rate", close_code::protocol_error},
    {ErrorCode::unauthorized, "unauthorized", close_code::unauthorized},
    {ErrorCode::device_mismatch, "device_mismatch", close_code::forbidden},
    {ErrorCode::unknown_session, "unknown_session", close_code::unknown_session},
    {ErrorCode::handshake_timeout, "handshake_timeout", close_code::handshake_timeout},
    {ErrorCode::session_taken_over, "session_taken_over", close_code::taken_over},
    {ErrorCode::too_many_sessions, "too_many_sessions", close_code::server_full},
    {ErrorCode::too_many_subscribers, "too_many_subscribers", close_code::server_full},
    {ErrorCode::subscriber_too_slow, "subscriber_too_slow", close_code::too_slow},
    {ErrorCode::hello_expected, "hello_expected", close_code::protocol_error},
    {ErrorCode::unexpected_hello, "unexpected_hello", close_code::protocol_error},
    {ErrorCode::malformed_json, "malformed_json", close_code::protocol_error},
    {ErrorCode::unknown_type, "unknown_type", close_code::protocol_error},
    {ErrorCode::missing_field, "missing_field", close_code::protocol_error},
    {ErrorCode::wrong_type, "wrong_type", close_code::protocol_error},
    {ErrorCode::bad_number, "bad_number", close_code::protocol_error},
    {ErrorCode::empty_batch, "empty_batch", close_code::protocol_error},
    {ErrorCode::too_many_samples, "too_many_samples", close_code::protocol_error},
    {ErrorCode::truncated, "truncated", close_code::protocol_error},
    {ErrorCode::bad_magic, "bad_magic", close_code::protocol_error},
    {ErrorCode::unsupported_version, "unsupported_version", close_code::protocol_error},
    {ErrorCode::bad_flags, "bad_flags", close_code::protocol_error},
    {ErrorCode::count_mismatch, "count_mismatch", close_code::protocol_error},
    {ErrorCode::sequence_gap, "sequence_gap", close_code::protocol_error},
    {ErrorCode::internal_error, "internal_error", close_code::internal_error},
    {ErrorCode::storage_unavailable, "storage_unavailable", close_code::try_again_later},
    {ErrorCode::sample_nonfinite, "sample_nonfinite", 0},
    {ErrorCode::time_backwards, "time_backwards", 0},
    {ErrorCode::time_gap, "time_gap", 0},
    {ErrorCode::rate_mismatch, "rate_mismatch", 0},
    {ErrorCode::sample_out_of_range, "sample_out_of_range", 0},
}};

constexpr bool table_in_enum_order() {
  for (std::size_t i = 0; i < kCodes.size(); ++i) {
    if (static_cast<std::size_t>(kCodes[i].code) != i) return false;
  }
  return true;
}
static_assert(table_in_enum_order(), "kCodes must list every ErrorCode in enum order");

const CodeInfo& info(ErrorCode code) {
  const auto index = static_cast<std::size_t>(code);
  return kCodes[index < kCodes.size() ? index
                                      : static_cast<std::size_t>(ErrorCode::internal_error)];
}

}  // namespace

std::string_view to_string(ErrorCode code) {
  return info(code).name;
}

std::optional<ErrorCode> error_code_from_string(std::string_view text) {
  for (const CodeInfo& row : kCodes) {
    if (row.name == text) return row.code;
  }
  return std::nullopt;
}

bool is_fatal(ErrorCode code) {
  return info(code).close != 0;
}

std::uint16_t close_code_for(ErrorCode code) {
  return info(code).close;
}

std::string_view to_string(Placement placement) {
  return placement == Placement::foot ? "foot" : "handheld";
}

std::string_view to_string(Encoding encoding) {
  return encoding == Encoding::json ? "json" : "binary";
}

std::string_view mode_name(Mode mode) {
  return mode == Mode::ekf ? "ekf" : "seed";
}

std::optional<Placement> placement_from_string(std::string_view text) {
  if (text == "foot") return Placement::foot;
  if (text == "handheld") return Placement::handheld;
  return std::nullopt;
}

std::optional<Mode> mode_from_string(std::string_view text) {
  if (text == "ekf") return Mode::ekf;
  if (text == "seed") return Mode::seed;
  return std::nullopt;
}

std::optional<CalibrationStatus> calibration_status_from_string(std::string_view text) {
  for (CalibrationStatus status :
       {CalibrationStatus::waiting, CalibrationStatus::calibrated,
        CalibrationStatus::no_still_window, CalibrationStatus::disabled}) {
    if (text == to_string(status)) return status;
  }
  return std::nullopt;
}

}  // namespace pdr::proto
