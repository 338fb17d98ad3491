// GET /v1/sessions/{id}/trajectory?from=&to=&max_points=&format=json|geojson|csv|gpx&revision=
#include "pdr/server/time_text.h"
#include "rest/trajectory_formats.h"
#include "rest/rest_api.h"

namespace pdr::server {

namespace {

constexpr double kMaxPoints = 1'000'000;

std::int64_t time_param(const std::string& key, const std::string& value) {
  const std::optional<std::int64_t> t = parse_time_us(value);
  if (!t) {
    throw ApiError(400, "bad_parameter",
                   "\"" + key + "\" must be ISO-8601 with a zone (2026-12-14T23:05:00Z) or epoch seconds, got \"" +
                       value + "\"");
  }
  return *t;
}

}  // namespace

RestResponse get_trajectory(const RestCall& call) {
  const std::string& id = session_id_param(call);
  std::optional<std::int64_t> from_unix_us;
  std::optional<std::int64_t> to_unix_us;
  std::string format = "json";
  storage::TrajectoryQuery query;
  query.session_id = id;
  for (const auto& [key, value] :
       query_params(call.request.query, {"from", "to", "max_points", "format", "revision"})) {
    if (key == "from") from_unix_us = time_param(key, value);
    if (key == "to") to_unix_us = time_param(key, value);
    if (key == "max_points") query.max_points = static_cast<std::int32_t>(number_param(key, value, 2, kMaxPoints));
    if (key == "revision") query.revision = static_cast<std::int32_t>(number_param(key, value, 1, 1e9));
    if (key == "format") {
      if (value != "json" && value != "geojson" && value != "csv" && value != "gpx") {
        throw ApiError(400, "bad_parameter", "\"format\" must be json, geojson, csv or gpx, got \"" + value + "\"");
      }
      format = value;
    }
  }
  if (from_unix_us && to_unix_us && *from_unix_us > *to_unix_us) {
    throw ApiError(400, "bad_parameter", "\"from\" is later than \"to\"");
  }
  const storage::SessionInfo info = require_session(call, id);
  if ((format == "geojson" || format == "gpx") && !info.anchor) {
    throw ApiError(409, "anchor_required",
                   format + " needs the session's geographic anchor: PUT /v1/sessions/" + id + "/anchor first");
  }
  TrajectoryDocument doc;
  doc.session_id = id;
  doc.clock_offset_us = info.clock_offset_us;
  doc.anchor = info.anchor;
  // Wall-clock bounds map onto the device clock; without an offset the session has no samples.
  const std::int64_t offset_us = info.clock_offset_us.value_or(0);
  if (from_unix_us) query.from_t_us = *from_unix_us - offset_us;
  if (to_unix_us) query.to_t_us = *to_unix_us - offset_us;
  try {
    storage::Trajectory trajectory = call.context.database->read_trajectory(query);
    doc.revision = trajectory.revision;
    doc.total_poses = trajectory.total_poses;
    doc.poses = std::move(trajectory.poses);
    if (format == "json") {
      doc.steps = call.context.database->read_steps(id, trajectory.revision, query.from_t_us, query.to_t_us);
    }
  } catch (const storage::StorageError& e) {
    if (e.code() == storage::Errc::not_found) throw ApiError(404, "revision_not_found", e.what());
    if (e.code() == storage::Errc::too_large) {
      throw ApiError(413, "too_large", std::string(e.what()) + ": narrow from/to or set max_points");
    }
    throw;
  }
  RestResponse response;
  if (format == "json") {
    response.body = trajectory_json(doc);
  } else if (format == "geojson") {
    response.content_type = "application/geo+json";
    response.body = trajectory_geojson(doc);
  } else if (format == "gpx") {
    response.content_type = "application/gpx+xml";
    response.body = trajectory_gpx(doc);
  } else {
    response.content_type = "text/csv";
    response.body = trajectory_csv(doc);
  }
  response.headers.emplace_back("X-Total-Poses", std::to_string(doc.total_poses));
  return response;
}

}  // namespace pdr::server
