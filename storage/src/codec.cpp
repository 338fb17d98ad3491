#include "codec.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "pdr/storage/error.h"

namespace pdr::storage::detail {
namespace {

constexpr std::uint8_t kFormatV1 = 1;
constexpr std::uint8_t kFormatWithMag = 2;

// Samples gained a magnetometer reading (handheld placement); detected at compile time so the
// codec builds against core's ImuSample with or without it.
template <typename S>
constexpr bool kHasMag = requires(S s) {
  s.mag_uT;
  s.has_mag;
};

template <typename S>
bool any_mag(std::span<const std::vector<S>> batches) {
  if constexpr (kHasMag<S>) {
    for (const auto& batch : batches)
      for (const S& s : batch)
        if (s.has_mag) return true;
  }
  return false;
}

std::uint64_t to_little_endian(std::uint64_t value) {
  if constexpr (std::endian::native == std::endian::little) return value;
  std::uint64_t swapped = 0;
  for (int i = 0; i < 8; ++i) swapped |= ((value >> (8 * i)) & 0xff) << (8 * (7 - i));
  return swapped;
}

void put_u64(std::string& out, std::uint64_t value) {
  const std::uint64_t le = to_little_endian(value);
  char bytes[8];
  std::memcpy(bytes, &le, 8);
  out.append(bytes, 8);
}

void put_i64(std::string& out, std::int64_t value) {
  put_u64(out, static_cast<std::uint64_t>(value));
}

void put_f64(std::string& out, double value) { put_u64(out, std::bit_cast<std::uint64_t>(value)); }

void put_vec3(std::string& out, const Vec3& v) {
  put_f64(out, v.x);
  put_f64(out, v.y);
  put_f64(out, v.z);
}

/// Reads consecutive little-endian fields from one record.
class Reader {
 public:
  explicit Reader(const std::byte* at) : at_(at) {}
  std::uint64_t u64() {
    std::uint64_t le = 0;
    std::memcpy(&le, at_, 8);
    at_ += 8;
    return to_little_endian(le);
  }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64() { return std::bit_cast<double>(u64()); }
  Vec3 vec3() {
    const double x = f64();
    const double y = f64();
    return {x, y, f64()};
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(*at_++); }

 private:
  const std::byte* at_;
};

std::size_t record_count(std::span<const std::byte> blob, std::size_t record_bytes,
                         const char* what, std::uint8_t format = kFormatV1) {
  if (blob.empty() || static_cast<std::uint8_t>(blob[0]) != format ||
      (blob.size() - 1) % record_bytes != 0)
    throw StorageError(Errc::corrupt, std::string("undecodable ") + what + " chunk of " +
                                          std::to_string(blob.size()) + " bytes");
  return (blob.size() - 1) / record_bytes;
}

Pose read_pose(Reader& in) {
  Pose pose;
  pose.t_us = in.i64();
  pose.p_nav_m = in.vec3();
  pose.v_nav_mps = in.vec3();
  pose.q_nav_from_body.w = in.f64();
  pose.q_nav_from_body.x = in.f64();
  pose.q_nav_from_body.y = in.f64();
  pose.q_nav_from_body.z = in.f64();
  pose.stance = (in.u8() & 1u) != 0;
  return pose;
}

template <typename S>
void put_mag(std::string& out, const S& s) {
  if constexpr (kHasMag<S>) {
    put_vec3(out, s.mag_uT);
    out.push_back(static_cast<char>(s.has_mag ? 1 : 0));
  }
}

template <typename S>
void read_mag(Reader& in, S& s) {
  [[maybe_unused]] const Vec3 mag_uT = in.vec3();
  [[maybe_unused]] const bool has_mag = (in.u8() & 1u) != 0;
  if constexpr (kHasMag<S>) {
    s.mag_uT = mag_uT;
    s.has_mag = has_mag;
  }
}

}  // namespace

void encode_samples(std::span<const std::vector<ImuSample>> batches, std::string& out) {
  const bool with_mag = any_mag(batches);
  out.clear();  // keeps its capacity: the writer reuses one buffer for every chunk
  out.push_back(static_cast<char>(with_mag ? kFormatWithMag : kFormatV1));
  for (const auto& batch : batches) {
    for (const ImuSample& s : batch) {
      put_i64(out, s.t_us);
      put_vec3(out, s.accel_mps2);
      put_vec3(out, s.gyro_radps);
      if (with_mag) put_mag(out, s);
    }
  }
}

void encode_poses(std::span<const Pose> poses, std::string& out) {
  out.clear();
  out.push_back(static_cast<char>(kFormatV1));
  for (const Pose& p : poses) {
    put_i64(out, p.t_us);
    put_vec3(out, p.p_nav_m);
    put_vec3(out, p.v_nav_mps);
    put_f64(out, p.q_nav_from_body.w);
    put_f64(out, p.q_nav_from_body.x);
    put_f64(out, p.q_nav_from_body.y);
    put_f64(out, p.q_nav_from_body.z);
    out.push_back(static_cast<char>(p.stance ? 1 : 0));
  }
}

void decode_samples(std::span<const std::byte> blob, std::vector<ImuSample>& out) {
  const bool with_mag = !blob.empty() && static_cast<std::uint8_t>(blob[0]) == kFormatWithMag;
  const std::size_t count =
      with_mag ? record_count(blob, kMagSampleRecordBytes, "sample", kFormatWithMag)
               : record_count(blob, kSampleRecordBytes, "sample");
  // No reserve(size + count): callers append chunk after chunk, and an exact reserve each
  // time would defeat geometric growth (quadratic copying over a long trajectory).
  Reader in(blob.data() + 1);
  for (std::size_t i = 0; i < count; ++i) {
    ImuSample s;
    s.t_us = in.i64();
    s.accel_mps2 = in.vec3();
    s.gyro_radps = in.vec3();
    if (with_mag) read_mag(in, s);
    out.push_back(s);
  }
}

void decode_poses(std::span<const std::byte> blob, std::vector<Pose>& out) {
  const std::size_t count = record_count(blob, kPoseRecordBytes, "pose");
  // Room for the chunk with geometric growth (an exact reserve per chunk would copy the
  // whole trajectory every chunk), then decoded in place: no push_back bookkeeping per pose.
  const std::size_t first = out.size();
  if (out.capacity() < first + count) out.reserve(std::max(first + count, 2 * out.capacity()));
  out.resize(first + count);
  Reader in(blob.data() + 1);
  for (std::size_t i = 0; i < count; ++i) out[first + i] = read_pose(in);
}

Pose decode_last_pose(std::span<const std::byte> blob) {
  const std::size_t count = record_count(blob, kPoseRecordBytes, "pose");
  if (count == 0) throw StorageError(Errc::corrupt, "empty pose chunk");
  Reader in(blob.data() + 1 + (count - 1) * kPoseRecordBytes);
  return read_pose(in);
}

}  // namespace pdr::storage::detail
