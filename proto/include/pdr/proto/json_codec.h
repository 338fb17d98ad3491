// JSON text messages of protocol v1 (docs/protocol.md sections 3 and 5), both directions, so
// that the server and every client share one codec.
// Encoders write numbers in shortest round-trip form (doubles read back bit for bit) and escape
// every string (invalid UTF-8 is replaced, never passed on). Decoders never throw and accept any
// byte string: errors come back as Result values with a stable ErrorCode.
// nlohmann-json stays inside proto/src: this header is cheap to include.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "pdr/core/estimator.h"
#include "pdr/core/types.h"
#include "pdr/proto/stream_messages.h"

namespace pdr::proto {

// ---- client side: encode what a device sends, decode what the server sends ----------------

std::string encode_hello(const Hello& hello);
/// `{"type":"samples","seq":N,"samples":[[t_us,ax,ay,az,gx,gy,gz],...]}`
std::string encode_samples_json(std::uint32_t seq, std::span<const ImuSample> samples);
void append_samples_json(std::string& out, std::uint32_t seq, std::span<const ImuSample> samples);
std::string encode_end();

/// Any server text message. An unknown `type` gives UnknownMessage (not an error); errors:
/// malformed_json, missing_field, wrong_type, bad_number.
Result<ServerMessage> decode_server_text(std::string_view text);

// ---- server side: decode what a device sends, encode what the server sends -----------------

/// A device's text frame: hello, samples or end. Errors: malformed_json, unknown_type,
/// missing_field, wrong_type, bad_number, empty_batch, too_many_samples, and for a hello
/// bad_hello, unsupported_protocol, unsupported_placement, unsupported_units, bad_sample_rate.
/// A number beyond double range is malformed_json (the parser refuses it), so JSON samples
/// are always finite.
Result<ClientMessage> decode_client_text(std::string_view text, const DecodeLimits& limits);

std::string encode_welcome(const Welcome& welcome);
std::string encode_ack(std::uint32_t seq);
/// encode_ack into the end of `out` (a reused buffer: one ack per frame, no allocation).
void append_ack(std::string& out, std::uint32_t seq);
/// `{"type":"poses","seq":N,"poses":[[t_us,x,y,z,vx,vy,vz,qw,qx,qy,qz,stance],...]}`
std::string encode_poses(std::uint32_t seq, std::span<const Pose> poses);
std::string encode_step(std::uint32_t seq, const Step& step);
std::string encode_calibration(std::uint32_t seq, const CalibrationResult& calibration);
std::string encode_ended(const EndedMessage& ended);
/// `seq` 0 means "no frame concerned" (omitted). `fatal` follows is_fatal(code).
std::string encode_error(ErrorCode code, std::string_view message, std::uint32_t seq = 0);
std::string encode_live(const LiveMessage& live);

/// One pose as the 12-element array used in `poses` and `ended`.
void append_pose_array(std::string& out, const Pose& pose);
/// A JSON string literal (with quotes) for arbitrary bytes: control characters escaped,
/// ill-formed UTF-8 replaced by U+FFFD.
void append_json_string(std::string& out, std::string_view text);

}  // namespace pdr::proto
