#include "sensor_logger_files.h"

#include <zlib.h>

#include <cstdio>
#include <stdexcept>

namespace pdr::test {

namespace {

constexpr Vec3 kGravity_mps2{0.0, 0.0, 9.81};  // the split of specific force the app reports

// Shortest text that reads back to the same double, so assembled samples are bit-exact.
std::string number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

Vec3 linear(const ImuSample& s) {
  return {s.accel_mps2.x - kGravity_mps2.x, s.accel_mps2.y - kGravity_mps2.y, s.accel_mps2.z - kGravity_mps2.z};
}

std::string entry(const char* name, std::int64_t t_ns, const Vec3& v) {
  return std::string("{\"name\":\"") + name + "\",\"time\":" + std::to_string(t_ns) + ",\"values\":{\"z\":" +
         number(v.z) + ",\"y\":" + number(v.y) + ",\"x\":" + number(v.x) + "},\"accuracy\":3}";
}

std::string csv_row(std::int64_t t_ns, std::int64_t t0_ns, const Vec3& v) {
  return std::to_string(t_ns) + "," + number(static_cast<double>(t_ns - t0_ns) * 1e-9) + "," + number(v.z) + "," +
         number(v.y) + "," + number(v.x) + "\n";
}

void put16(std::string& out, std::uint32_t v) {
  out += static_cast<char>(v & 0xff);
  out += static_cast<char>((v >> 8) & 0xff);
}
void put32(std::string& out, std::uint32_t v) {
  put16(out, v & 0xffff);
  put16(out, v >> 16);
}

std::string raw_deflate(const std::string& data) {
  z_stream z{};
  if (deflateInit2(&z, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw std::runtime_error("deflateInit2");
  std::string out(deflateBound(&z, static_cast<uLong>(data.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&z, Z_FINISH);
  out.resize(out.size() - z.avail_out);
  deflateEnd(&z);
  if (status != Z_STREAM_END) throw std::runtime_error("deflate");
  return out;
}

}  // namespace

std::vector<std::string> sensor_logger_push_bodies(std::span<const ImuSample> samples, std::size_t per_message,
                                                   const std::string& session_id, const std::string& device_id,
                                                   std::int64_t t0_epoch_ns) {
  std::vector<std::string> bodies;
  for (std::size_t first = 0, id = 0; first < samples.size(); first += per_message, ++id) {
    std::string body = "{\"messageId\":" + std::to_string(id) + ",\"sessionId\":\"" + session_id +
                       "\",\"deviceId\":\"" + device_id + "\",\"payload\":[";
    const std::size_t last = std::min(samples.size(), first + per_message);
    for (std::size_t i = first; i < last; ++i) {
      const std::int64_t t_ns = t0_epoch_ns + samples[i].t_us * 1000;
      body += entry("accelerometer", t_ns, linear(samples[i])) + ",";
      body += entry("gravity", t_ns, kGravity_mps2) + ",";
      body += entry("gyroscope", t_ns, samples[i].gyro_radps) + ",";
    }
    body += "{\"name\":\"location\",\"time\":" + std::to_string(t0_epoch_ns + samples[first].t_us * 1000) +
            ",\"values\":{\"latitude\":51.5,\"longitude\":-0.1,\"altitude\":20}}]}";
    bodies.push_back(std::move(body));
  }
  return bodies;
}

std::map<std::string, std::string> sensor_logger_export(std::span<const ImuSample> samples, const std::string& folder,
                                                        std::int64_t t0_epoch_ns) {
  const std::string header = "time,seconds_elapsed,z,y,x\n";
  std::string accel = header, gravity = header, gyro = header;
  for (const ImuSample& s : samples) {
    const std::int64_t t_ns = t0_epoch_ns + s.t_us * 1000;
    accel += csv_row(t_ns, t0_epoch_ns, linear(s));
    gravity += csv_row(t_ns, t0_epoch_ns, kGravity_mps2);
    gyro += csv_row(t_ns, t0_epoch_ns, s.gyro_radps);
  }
  const std::string metadata =
      "version,device name,recording epoch time,platform,appVersion,sensors,sampleRateMs,standardisation\n"
      "3,Pixel 7,1698501144401,android,1.30,Accelerometer|Gravity|Gyroscope,10|10|10,false\n";
  return {{folder + "/Accelerometer.csv", accel},
          {folder + "/Gravity.csv", gravity},
          {folder + "/Gyroscope.csv", gyro},
          {folder + "/Metadata.csv", metadata}};
}

std::string make_zip(const std::map<std::string, std::string>& files, bool deflated) {
  std::string zip;
  std::string directory;
  for (const auto& [name, data] : files) {
    const std::string packed = deflated ? raw_deflate(data) : data;
    const auto crc = static_cast<std::uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size())));
    const auto offset = static_cast<std::uint32_t>(zip.size());
    const std::uint32_t method = deflated ? 8 : 0;
    // local file header: signature, version, flags, method, time/date, crc, sizes, name length
    put32(zip, 0x04034b50); put16(zip, 20); put16(zip, 0); put16(zip, method); put32(zip, 0);
    put32(zip, crc); put32(zip, static_cast<std::uint32_t>(packed.size()));
    put32(zip, static_cast<std::uint32_t>(data.size()));
    put16(zip, static_cast<std::uint32_t>(name.size())); put16(zip, 0);
    zip += name + packed;
    // central directory entry for it
    put32(directory, 0x02014b50); put16(directory, 20); put16(directory, 20); put16(directory, 0);
    put16(directory, method); put32(directory, 0); put32(directory, crc);
    put32(directory, static_cast<std::uint32_t>(packed.size()));
    put32(directory, static_cast<std::uint32_t>(data.size()));
    put16(directory, static_cast<std::uint32_t>(name.size())); put16(directory, 0); put16(directory, 0);
    put16(directory, 0); put16(directory, 0); put32(directory, 0); put32(directory, offset);
    directory += name;
  }
  const auto directory_offset = static_cast<std::uint32_t>(zip.size());
  zip += directory;
  // end of central directory
  put32(zip, 0x06054b50); put16(zip, 0); put16(zip, 0);
  put16(zip, static_cast<std::uint32_t>(files.size())); put16(zip, static_cast<std::uint32_t>(files.size()));
  put32(zip, static_cast<std::uint32_t>(directory.size())); put32(zip, directory_offset); put16(zip, 0);
  return zip;
}

}  // namespace pdr::test
