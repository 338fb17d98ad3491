#include "pdr/proto/binary_frame.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>

namespace pdr::proto {

namespace {

// Byte-wise little-endian access: correct on any host, and compiles to plain moves on x86.
template <class U>
U load_le(const char* p) {
  U value = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i) {
    value |= static_cast<U>(static_cast<unsigned char>(p[i])) << (8 * i);
  }
  return value;
}

template <class U>
void store_le(char* p, U value) {
  for (std::size_t i = 0; i < sizeof(U); ++i) {
    p[i] = static_cast<char>(static_cast<unsigned char>(value >> (8 * i)));
  }
}

// A double beyond float range is undefined behaviour to convert: saturate to infinity instead.
float to_f32(double value) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (value > kMax) return std::numeric_limits<float>::infinity();
  if (value < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(value);
}

double load_f64(const char* p) {
  return std::bit_cast<double>(load_le<std::uint64_t>(p));
}
double load_f32(const char* p) {
  return static_cast<double>(std::bit_cast<float>(load_le<std::uint32_t>(p)));
}

std::size_t record_bytes(std::uint16_t flags) {
  const bool compact = (flags & kBinaryFlagF32) != 0;
  if ((flags & kBinaryFlagMag) != 0) return compact ? kMagRecordBytesF32 : kMagRecordBytesF64;
  return compact ? kRecordBytesF32 : kRecordBytesF64;
}

Error header_error(ErrorCode code, std::string message) {
  return make_error(code, std::move(message));
}

}  // namespace

Result<BinaryHeader> decode_binary_header(std::string_view frame, const DecodeLimits& limits) {
  if (frame.size() < kBinaryHeaderBytes) {
    return header_error(ErrorCode::truncated, "binary frame of " + std::to_string(frame.size()) +
                                                  " bytes is shorter than its 16-byte header");
  }
  if (std::memcmp(frame.data(), kBinaryMagic.data(), kBinaryMagic.size()) != 0) {
    return header_error(ErrorCode::bad_magic, "binary frame does not start with magic PDRB");
  }
  BinaryHeader header;
  header.version = static_cast<std::uint8_t>(frame[4]);
  header.type = static_cast<std::uint8_t>(frame[5]);
  header.flags = load_le<std::uint16_t>(frame.data() + 6);
  header.seq = load_le<std::uint32_t>(frame.data() + 8);
  header.count = load_le<std::uint32_t>(frame.data() + 12);
  if (header.version != kBinaryVersion) {
    return header_error(ErrorCode::unsupported_version,
                        "binary frame version " + std::to_string(header.version) + " (expected 1)");
  }
  if (header.type != kBinaryTypeSamples) {
    return header_error(ErrorCode::unknown_type,
                        "binary frame type " + std::to_string(header.type) + " is not 1 (samples)");
  }
  if ((header.flags & ~(kBinaryFlagF32 | kBinaryFlagMag)) != 0) {
    return header_error(ErrorCode::bad_flags, "reserved flag bits set in flags " +
                                                  std::to_string(header.flags) +
                                                  " (only bits 0 and 1 are defined)");
  }
  if (header.seq == 0) return header_error(ErrorCode::bad_number, "seq must be at least 1");
  if (header.count == 0) return header_error(ErrorCode::empty_batch, "binary frame has no samples");
  if (header.count > limits.max_samples_per_frame) {
    return header_error(ErrorCode::too_many_samples,
                        std::to_string(header.count) + " samples in one frame (limit " +
                            std::to_string(limits.max_samples_per_frame) + ")");
  }
  // count <= max_samples_per_frame keeps this product far from overflow.
  const std::size_t expected = kBinaryHeaderBytes + header.count * record_bytes(header.flags);
  if (frame.size() != expected) {
    return header_error(ErrorCode::count_mismatch,
                        "binary frame of " + std::to_string(frame.size()) + " bytes, but " +
                            std::to_string(header.count) + " samples need " +
                            std::to_string(expected));
  }
  return header;
}

Result<SampleBatch> decode_binary_frame(std::string_view frame, const DecodeLimits& limits) {
  Result<BinaryHeader> header = decode_binary_header(frame, limits);
  if (!header) return header.error();
  const bool compact = (header.value().flags & kBinaryFlagF32) != 0;
  const bool mag = (header.value().flags & kBinaryFlagMag) != 0;
  const std::size_t stride = record_bytes(header.value().flags);
  const std::size_t value_bytes = compact ? 4 : 8;
  SampleBatch batch;
  batch.seq = header.value().seq;
  batch.samples.resize(header.value().count);
  const char* p = frame.data() + kBinaryHeaderBytes;
  for (std::size_t index = 0; index < batch.samples.size(); ++index) {
    ImuSample& sample = batch.samples[index];
    sample.t_us = static_cast<std::int64_t>(load_le<std::uint64_t>(p));
    if (sample.t_us <= -kMaxAbsTimeUs || sample.t_us >= kMaxAbsTimeUs) {
      return make_error(ErrorCode::bad_number,
                        "sample " + std::to_string(index) + ": t_us beyond +-2^61 microseconds");
    }
    std::array<double, 9> v{};
    const std::size_t values = mag ? 9 : 6;
    for (std::size_t i = 0; i < values; ++i) {
      const char* q = p + 8 + i * value_bytes;
      v[i] = compact ? load_f32(q) : load_f64(q);
    }
    sample.accel_mps2 = {v[0], v[1], v[2]};
    sample.gyro_radps = {v[3], v[4], v[5]};
    sample.mag_uT = {v[6], v[7], v[8]};
    sample.has_mag = mag;
    p += stride;
  }
  return batch;
}

void append_binary_frame(std::string& out, std::uint32_t seq, std::span<const ImuSample> samples,
                         BinaryPrecision precision) {
  const bool compact = precision == BinaryPrecision::f32;
  // A frame carries the magnetometer only if every one of its samples has a reading.
  const bool mag = !samples.empty() && std::all_of(samples.begin(), samples.end(),
                                                   [](const ImuSample& s) { return s.has_mag; });
  const std::uint16_t flags = static_cast<std::uint16_t>((compact ? kBinaryFlagF32 : 0) |
                                                         (mag ? kBinaryFlagMag : 0));
  const std::size_t stride = record_bytes(flags);
  const std::size_t start = out.size();
  out.resize(start + kBinaryHeaderBytes + samples.size() * stride);
  char* p = out.data() + start;
  std::memcpy(p, kBinaryMagic.data(), kBinaryMagic.size());
  p[4] = static_cast<char>(kBinaryVersion);
  p[5] = static_cast<char>(kBinaryTypeSamples);
  store_le<std::uint16_t>(p + 6, flags);
  store_le<std::uint32_t>(p + 8, seq);
  store_le<std::uint32_t>(p + 12, static_cast<std::uint32_t>(samples.size()));
  p += kBinaryHeaderBytes;
  for (const ImuSample& s : samples) {
    store_le<std::uint64_t>(p, static_cast<std::uint64_t>(s.t_us));
    const std::array<double, 9> v{s.accel_mps2.x, s.accel_mps2.y, s.accel_mps2.z,
                                  s.gyro_radps.x,  s.gyro_radps.y,  s.gyro_radps.z,
                                  s.mag_uT.x,      s.mag_uT.y,      s.mag_uT.z};
    for (std::size_t i = 0; i < (mag ? 9u : 6u); ++i) {
      if (compact) {
        store_le<std::uint32_t>(p + 8 + 4 * i, std::bit_cast<std::uint32_t>(to_f32(v[i])));
      } else {
        store_le<std::uint64_t>(p + 8 + 8 * i, std::bit_cast<std::uint64_t>(v[i]));
      }
    }
    p += stride;
  }
}

std::string encode_binary_frame(std::uint32_t seq, std::span<const ImuSample> samples,
                                BinaryPrecision precision) {
  std::string out;
  append_binary_frame(out, seq, samples, precision);
  return out;
}

}  // namespace pdr::proto
