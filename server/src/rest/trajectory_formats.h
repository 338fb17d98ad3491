// Trajectory documents of GET /v1/sessions/{id}/trajectory: JSON (local metres), GeoJSON
// (RFC 7946, lon/lat), GPX 1.1 and CSV (pdr-track's header). Pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pdr/core/types.h"
#include "pdr/storage/records.h"

namespace pdr::server {

struct TrajectoryDocument {
  std::string session_id;
  std::int32_t revision = 1;
  std::int64_t total_poses = 0;                 ///< in the time range, before downsampling
  std::optional<std::int64_t> clock_offset_us;  ///< unix_us = t_us + offset
  std::optional<storage::GeoAnchor> anchor;
  std::vector<Pose> poses;
  std::vector<Step> steps;  ///< in the time range, never downsampled (JSON only)
};

struct GeoPoint {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;
};

/// The nav-frame position on the WGS-84 ellipsoid: a local tangent plane at the anchor (exact
/// enough for walking distances: the error at 10 km is centimetres). Nav +x points at the
/// anchor's heading (clockwise from north), +y 90 degrees counter-clockwise from it, z up.
GeoPoint to_geo(const storage::GeoAnchor& anchor, const Vec3& p_nav_m);

/// Poses, then the steps of the same time range ("steps": t, index, x, y, z, length_m).
std::string trajectory_json(const TrajectoryDocument& doc);
/// Precondition: doc.anchor set.
std::string trajectory_geojson(const TrajectoryDocument& doc);
/// Precondition: doc.anchor set. Times only when the clock offset is known.
std::string trajectory_gpx(const TrajectoryDocument& doc);
std::string trajectory_csv(const TrajectoryDocument& doc);

/// Shortest round-trip text of a double (JSON has no NaN/inf: they become null).
void append_number(std::string& out, double value);
/// One pose as a JSON object: t (s, device clock), t_unix (s, if known), x..z, vx..vz,
/// qw..qz, stance.
void append_pose_json(std::string& out, const Pose& pose, std::optional<std::int64_t> clock_offset_us);

}  // namespace pdr::server
