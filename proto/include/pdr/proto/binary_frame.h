// The binary sample frame of protocol v1 (docs/protocol.md section 4): a 16-byte little-endian
// header (magic "PDRB", version, type, flags, seq, count) and fixed-size records.
// Pure functions: no allocation beyond the output, no exceptions, any byte string is safe input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "pdr/core/types.h"
#include "pdr/proto/stream_messages.h"

namespace pdr::proto {

inline constexpr std::size_t kBinaryHeaderBytes = 16;
inline constexpr std::size_t kRecordBytesF64 = 56;  ///< int64 t_us + 6 x float64 (exact)
inline constexpr std::size_t kRecordBytesF32 = 32;  ///< int64 t_us + 6 x float32 (compact)
inline constexpr std::size_t kMagRecordBytesF64 = 80;  ///< with kBinaryFlagMag: + mx my mz float64
inline constexpr std::size_t kMagRecordBytesF32 = 44;  ///< with both flags: + mx my mz float32
inline constexpr std::uint8_t kBinaryVersion = 1;
inline constexpr std::uint8_t kBinaryTypeSamples = 1;
inline constexpr std::uint16_t kBinaryFlagF32 = 0x0001;
/// Every record also carries a magnetometer reading (mx my mz, microtesla, body axes).
inline constexpr std::uint16_t kBinaryFlagMag = 0x0002;
inline constexpr std::array<char, 4> kBinaryMagic{'P', 'D', 'R', 'B'};

enum class BinaryPrecision { f64, f32 };

struct BinaryHeader {
  std::uint8_t version = kBinaryVersion;
  std::uint8_t type = kBinaryTypeSamples;
  std::uint16_t flags = 0;
  std::uint32_t seq = 0;
  std::uint32_t count = 0;
};

/// Reads and checks the header only (magic, version, type, flags, seq >= 1, count within
/// limits, exact total length). Errors: truncated, bad_magic, unsupported_version,
/// unknown_type, bad_flags, bad_number (seq 0), empty_batch, too_many_samples, count_mismatch.
Result<BinaryHeader> decode_binary_header(std::string_view frame, const DecodeLimits& limits);

/// Decodes a whole frame. Values are not checked for finiteness: NaN and infinity reach the
/// caller, which reports them as warnings (the estimator ignores such samples).
Result<SampleBatch> decode_binary_frame(std::string_view frame, const DecodeLimits& limits);

/// Appends one frame for `samples` (precondition: 1 .. 2^32-1 samples, seq >= 1).
void append_binary_frame(std::string& out, std::uint32_t seq, std::span<const ImuSample> samples,
                         BinaryPrecision precision = BinaryPrecision::f64);
std::string encode_binary_frame(std::uint32_t seq, std::span<const ImuSample> samples,
                                BinaryPrecision precision = BinaryPrecision::f64);

}  // namespace pdr::proto
