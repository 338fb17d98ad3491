#include "rest/trajectory_formats.h"

#include <array>
#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string_view>

#include "pdr/proto/json_codec.h"
#include "pdr/proto/recording_csv.h"
#include "pdr/proto/shortest_double.h"
#include "rest/time_text.h"

namespace pdr::server {

namespace {

constexpr double kWgs84A = 6378137.0;             // semi-major axis, m
constexpr double kWgs84E2 = 6.69437999014e-3;     // first eccentricity squared
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

void append_int(std::string& out, std::int64_t value) {
  std::array<char, 24> buffer{};
  const auto end = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value).ptr;
  out.append(buffer.data(), end);
}

// One pose object: keys, punctuation and the stance flag (88 chars), 13 numbers.
constexpr std::size_t kMaxPoseJsonChars = 96 + 13 * proto::kShortestDoubleChars;
using PoseJsonBuffer = std::array<char, kMaxPoseJsonChars>;

/// `key` then the number, JSON null for NaN/inf.
template <std::size_t N>
char* put_key_number(char* p, const char (&key)[N], double value) {
  for (std::size_t i = 0; i + 1 < N; ++i) *p++ = key[i];
  if (!std::isfinite(value)) {
    for (const char c : {'n', 'u', 'l', 'l'}) *p++ = c;
    return p;
  }
  return proto::write_shortest(p, value);
}

double unix_seconds(std::int64_t t_us, std::int64_t offset_us) {
  return static_cast<double>(t_us + offset_us) * 1e-6;
}

// Formats into a stack buffer and appends once: a string append per key and number cost as
// much as the numbers.
std::size_t format_pose_json(PoseJsonBuffer& buffer, const Pose& pose, std::optional<std::int64_t> clock_offset_us) {
  char* p = put_key_number(buffer.data(), "{\"t\":", seconds_from_us(pose.t_us));
  if (clock_offset_us) p = put_key_number(p, ",\"t_unix\":", unix_seconds(pose.t_us, *clock_offset_us));
  p = put_key_number(p, ",\"x\":", pose.p_nav_m.x);
  p = put_key_number(p, ",\"y\":", pose.p_nav_m.y);
  p = put_key_number(p, ",\"z\":", pose.p_nav_m.z);
  p = put_key_number(p, ",\"vx\":", pose.v_nav_mps.x);
  p = put_key_number(p, ",\"vy\":", pose.v_nav_mps.y);
  p = put_key_number(p, ",\"vz\":", pose.v_nav_mps.z);
  p = put_key_number(p, ",\"qw\":", pose.q_nav_from_body.w);
  p = put_key_number(p, ",\"qx\":", pose.q_nav_from_body.x);
  p = put_key_number(p, ",\"qy\":", pose.q_nav_from_body.y);
  p = put_key_number(p, ",\"qz\":", pose.q_nav_from_body.z);
  const std::string_view stance = pose.stance ? ",\"stance\":true}" : ",\"stance\":false}";
  for (const char c : stance) *p++ = c;
  return static_cast<std::size_t>(p - buffer.data());
}

}  // namespace

void append_number(std::string& out, double value) {
  if (!std::isfinite(value)) {
    out += "null";
    return;
  }
  std::array<char, proto::kShortestDoubleChars> buffer{};
  out.append(buffer.data(), proto::write_shortest(buffer.data(), value));
}

GeoPoint to_geo(const storage::GeoAnchor& anchor, const Vec3& p) {
  const double north_m = p.x * std::cos(anchor.heading_rad) + p.y * std::sin(anchor.heading_rad);
  const double east_m = p.x * std::sin(anchor.heading_rad) - p.y * std::cos(anchor.heading_rad);
  const double lat0 = anchor.lat_deg / kDegPerRad;
  const double s = std::sin(lat0);
  const double w = std::sqrt(1.0 - kWgs84E2 * s * s);
  const double meridian_m = kWgs84A * (1.0 - kWgs84E2) / (w * w * w);  // radius of curvature N-S
  const double normal_m = kWgs84A / w;                                  // E-W
  return {anchor.lat_deg + north_m / (meridian_m + anchor.alt_m) * kDegPerRad,
          anchor.lon_deg + east_m / ((normal_m + anchor.alt_m) * std::cos(lat0)) * kDegPerRad,
          anchor.alt_m + p.z};
}

void append_pose_json(std::string& out, const Pose& pose, std::optional<std::int64_t> clock_offset_us) {
  PoseJsonBuffer buffer;
  out.append(buffer.data(), format_pose_json(buffer, pose, clock_offset_us));
}

std::string trajectory_json(const TrajectoryDocument& doc) {
  std::string out;
  out.reserve(200 + doc.poses.size() * 320);  // ~306 bytes a pose with t_unix: no regrowth
  out += "{\"session_id\":";
  proto::append_json_string(out, doc.session_id);
  out += ",\"revision\":";
  append_int(out, doc.revision);
  out += ",\"frame\":\"nav\",\"units\":\"m\",\"total_poses\":";
  append_int(out, doc.total_poses);
  out += ",\"returned\":";
  append_int(out, static_cast<std::int64_t>(doc.poses.size()));
  out += ",\"poses\":[";
  PoseJsonBuffer buffer;
  for (std::size_t i = 0; i < doc.poses.size(); ++i) {
    if (i > 0) out += ',';
    out.append(buffer.data(), format_pose_json(buffer, doc.poses[i], doc.clock_offset_us));
  }
  out += "],\"steps\":[";
  for (std::size_t i = 0; i < doc.steps.size(); ++i) {
    const Step& step = doc.steps[i];
    out += i > 0 ? ",{\"t\":" : "{\"t\":";
    append_number(out, seconds_from_us(step.t_us));
    if (doc.clock_offset_us) {
      out += ",\"t_unix\":";
      append_number(out, unix_seconds(step.t_us, *doc.clock_offset_us));
    }
    out += ",\"index\":";
    append_int(out, step.index);
    out += ",\"x\":";
    append_number(out, step.p_nav_m.x);
    out += ",\"y\":";
    append_number(out, step.p_nav_m.y);
    out += ",\"z\":";
    append_number(out, step.p_nav_m.z);
    out += ",\"length_m\":";
    append_number(out, step.length_m);
    out += '}';
  }
  out += "]}";
  return out;
}

std::string trajectory_geojson(const TrajectoryDocument& doc) {
  std::string out;
  out.reserve(300 + doc.poses.size() * 80);
  out += "{\"type\":\"Feature\",\"geometry\":{\"type\":\"LineString\",\"coordinates\":[";
  for (std::size_t i = 0; i < doc.poses.size(); ++i) {
    const GeoPoint g = to_geo(*doc.anchor, doc.poses[i].p_nav_m);
    out += i > 0 ? ",[" : "[";
    append_number(out, g.lon_deg);  // RFC 7946: longitude first
    out += ',';
    append_number(out, g.lat_deg);
    out += ',';
    append_number(out, g.alt_m);
    out += ']';
  }
  out += "]},\"properties\":{\"session_id\":";
  proto::append_json_string(out, doc.session_id);
  out += ",\"revision\":";
  append_int(out, doc.revision);
  out += ",\"total_poses\":";
  append_int(out, doc.total_poses);
  out += ",\"t\":[";  // device seconds, one per coordinate
  for (std::size_t i = 0; i < doc.poses.size(); ++i) {
    if (i > 0) out += ',';
    append_number(out, seconds_from_us(doc.poses[i].t_us));
  }
  out += ']';
  if (doc.clock_offset_us) {
    out += ",\"t_unix\":[";
    for (std::size_t i = 0; i < doc.poses.size(); ++i) {
      if (i > 0) out += ',';
      append_number(out, unix_seconds(doc.poses[i].t_us, *doc.clock_offset_us));
    }
    out += ']';
  }
  out += "}}";
  return out;
}

std::string trajectory_gpx(const TrajectoryDocument& doc) {
  std::string out;
  out.reserve(300 + doc.poses.size() * 120);
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<gpx version=\"1.1\" creator=\"pdr-server\" xmlns=\"http://www.topografix.com/GPX/1/1\">\n"
         "<trk><name>";
  out += doc.session_id;  // hex id (validated by the router): nothing to escape
  out += "</name><trkseg>\n";
  for (const Pose& pose : doc.poses) {
    const GeoPoint g = to_geo(*doc.anchor, pose.p_nav_m);
    out += "<trkpt lat=\"";
    append_number(out, g.lat_deg);
    out += "\" lon=\"";
    append_number(out, g.lon_deg);
    out += "\"><ele>";
    append_number(out, g.alt_m);
    out += "</ele>";
    if (doc.clock_offset_us) {
      out += "<time>";
      out += format_time_iso(pose.t_us + *doc.clock_offset_us);
      out += "</time>";
    }
    out += "</trkpt>\n";
  }
  out += "</trkseg></trk>\n</gpx>\n";
  return out;
}

std::string trajectory_csv(const TrajectoryDocument& doc) {
  std::ostringstream header;
  proto::write_trajectory_header(header);
  std::string out = header.str();
  out.reserve(out.size() + doc.poses.size() * 200);
  for (const Pose& pose : doc.poses) proto::append_trajectory_row(out, pose);
  return out;
}

}  // namespace pdr::server
