// GET /v1/sessions, GET/DELETE /v1/sessions/{id}, PUT .../anchor, GET .../position,
// GET/DELETE .../revisions.
#include <cmath>
#include <numbers>
#include <thread>

#include "pdr/proto/json_codec.h"
#include "pdr/server/time_text.h"
#include "rest/trajectory_formats.h"
#include "rest/rest_api.h"
#include "stream/session.h"
#include "stream/session_registry.h"

namespace pdr::server {

namespace {

using nlohmann::json;
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

json time_or_null(const std::optional<std::int64_t>& unix_us) {
  return unix_us ? json(format_time_iso(*unix_us)) : json(nullptr);
}

json parsed_or_null(const std::optional<std::string>& text) {
  if (!text) return nullptr;
  json value = json::parse(*text, nullptr, false);
  return value.is_discarded() ? json(*text) : value;
}

json anchor_json(const std::optional<storage::GeoAnchor>& anchor) {
  if (!anchor) return nullptr;
  return {{"lat", anchor->lat_deg}, {"lon", anchor->lon_deg}, {"alt", anchor->alt_m},
          {"heading", anchor->heading_rad * kDegPerRad}};
}

std::int32_t page_limit(const std::string& value) {
  return static_cast<std::int32_t>(number_param("limit", value, 1, 1000));
}

double finite_field(const json& body, const char* key, double min, double max, std::optional<double> fallback) {
  if (!body.contains(key)) {
    if (fallback) return *fallback;
    throw ApiError(400, "bad_body", std::string("\"") + key + "\" is required");
  }
  const json& value = body[key];
  if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() < min ||
      value.get<double>() > max) {
    throw ApiError(400, "bad_body", std::string("\"") + key + "\" must be a number in " + std::to_string(min) +
                                        " .. " + std::to_string(max));
  }
  return value.get<double>();
}

}  // namespace

std::string session_json(const ServerContext& context, const storage::SessionInfo& info) {
  const json j{{"id", info.id},
               {"device_id", info.device_id},
               {"status", storage::to_string(info.status)},
               {"live", context.registry.find(info.id) != nullptr},
               {"started_at", format_time_iso(info.started_unix_us)},
               {"ended_at", time_or_null(info.ended_unix_us)},
               {"sample_rate_hz", info.sample_rate_hz},
               {"placement", info.placement},
               {"estimator_mode", info.estimator_mode},
               {"settings", parsed_or_null(info.settings_json)},
               {"calibration", parsed_or_null(info.calibration_json)},
               {"anchor", anchor_json(info.anchor)},
               {"clock_offset_us", info.clock_offset_us ? json(*info.clock_offset_us) : json(nullptr)},
               {"revision", info.revision},
               {"raw_purged_at", time_or_null(info.raw_purged_unix_us)}};
  return j.dump();
}

RestResponse list_sessions(const RestCall& call) {
  storage::SessionFilter filter;
  for (const auto& [key, value] :
       query_params(call.request.query, {"device", "status", "from", "to", "limit", "cursor"})) {
    if (key == "device") {
      filter.device_id = value;
    } else if (key == "status") {
      filter.status = storage::session_status_from_string(value);
      if (!filter.status) throw ApiError(400, "bad_parameter", "\"status\" must be active, closed or interrupted");
    } else if (key == "from" || key == "to") {
      const std::optional<std::int64_t> t = parse_time_us(value);
      if (!t) throw ApiError(400, "bad_parameter", "\"" + key + "\" must be ISO-8601 (with a zone) or epoch seconds");
      (key == "from" ? filter.from_unix_us : filter.to_unix_us) = t;
    } else if (key == "limit") {
      filter.limit = page_limit(value);
    } else {
      filter.cursor = value;
    }
  }
  if (filter.from_unix_us && filter.to_unix_us && *filter.from_unix_us > *filter.to_unix_us) {
    throw ApiError(400, "bad_parameter", "\"from\" is later than \"to\"");
  }
  storage::SessionPage page;
  try {
    page = call.context.database->list_sessions(filter);
  } catch (const storage::StorageError& e) {
    if (e.code() == storage::Errc::invalid_argument) throw ApiError(400, "bad_cursor", e.what());
    throw;
  }
  std::string body = "{\"sessions\":[";
  for (std::size_t i = 0; i < page.sessions.size(); ++i) {
    if (i > 0) body += ',';
    body += session_json(call.context, page.sessions[i]);
  }
  body += "],\"next_cursor\":";
  if (page.next_cursor.empty()) body += "null";
  else proto::append_json_string(body, page.next_cursor);
  body += '}';
  return json_response(200, std::move(body));
}

RestResponse get_session(const RestCall& call) {
  const std::string& id = session_id_param(call);
  query_params(call.request.query, {});
  return json_response(200, session_json(call.context, require_session(call, id)));
}

RestResponse delete_session(const RestCall& call) {
  const std::string& id = session_id_param(call);
  query_params(call.request.query, {});
  require_session(call, id);
  if (call.context.registry.find(id)) {
    throw ApiError(409, "session_active", "the session is streaming (or waiting for a resume); delete it once it ended");
  }
  if (!call.context.database->delete_session(id)) throw ApiError(404, "session_not_found", "no session with id " + id);
  RestResponse response = json_response(204, "");
  response.content_type.clear();
  return response;
}

RestResponse put_anchor(const RestCall& call) {
  const std::string& id = session_id_param(call);
  query_params(call.request.query, {});
  const storage::SessionInfo info = require_session(call, id);
  const Principal& p = call.principal;
  const bool own_device = p.ingest && p.device_id && *p.device_id == info.device_id;
  require_scope(p, p.admin || own_device, "admin (or ingest for this session's device)");
  const json body = require_json_body(call.request);
  for (const auto& [key, value] : body.items()) {
    if (key != "lat" && key != "lon" && key != "alt" && key != "heading") {
      throw ApiError(400, "bad_body", "unknown field \"" + key + "\" (expected lat, lon, alt, heading)");
    }
  }
  storage::GeoAnchor anchor;
  anchor.lat_deg = finite_field(body, "lat", -90, 90, std::nullopt);
  anchor.lon_deg = finite_field(body, "lon", -180, 180, std::nullopt);
  anchor.alt_m = finite_field(body, "alt", -11000, 100000, 0.0);
  anchor.heading_rad = finite_field(body, "heading", -360, 360, 0.0) / kDegPerRad;
  storage::SessionUpdate update;
  update.anchor = anchor;
  std::error_code ec;
  while ((ec = call.context.database->update_session(id, update, {})) &&
         storage::errc_of(ec) == storage::Errc::queue_full) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (ec) throw storage::StorageError(storage::errc_of(ec), "cannot store the anchor");
  call.context.database->flush();
  return json_response(200, session_json(call.context, require_session(call, id)));
}

RestResponse get_position(const RestCall& call) {
  const std::string& id = session_id_param(call);
  query_params(call.request.query, {});
  const storage::SessionInfo info = require_session(call, id);
  std::optional<Pose> pose;
  const auto live = call.context.registry.find(id);
  if (live) pose = live->latest_pose();  // fresher than storage (poses linger before a write)
  if (!pose) pose = call.context.database->latest_pose(id);
  if (!pose) throw ApiError(404, "no_position", "the session has no estimate yet");
  std::string body = "{\"session_id\":";
  proto::append_json_string(body, id);
  body += live ? ",\"live\":true" : ",\"live\":false";
  body += ",\"pose\":";
  append_pose_json(body, *pose, info.clock_offset_us);
  if (info.anchor) {
    const GeoPoint g = to_geo(*info.anchor, pose->p_nav_m);
    body += ",\"lat\":";
    append_number(body, g.lat_deg);
    body += ",\"lon\":";
    append_number(body, g.lon_deg);
    body += ",\"alt\":";
    append_number(body, g.alt_m);
  }
  if (info.clock_offset_us) {
    body += ",\"time\":";
    proto::append_json_string(body, format_time_iso(pose->t_us + *info.clock_offset_us));
  }
  body += '}';
  return json_response(200, std::move(body));
}

RestResponse list_revisions(const RestCall& call) {
  const std::string& id = session_id_param(call);
  query_params(call.request.query, {});
  require_session(call, id);
  json revisions = json::array();
  for (const storage::RevisionInfo& r : call.context.database->list_revisions(id)) {
    revisions.push_back({{"revision", r.revision},
                         {"created_at", format_time_iso(r.created_unix_us)},
                         {"estimator_mode", r.estimator_mode},
                         {"settings", parsed_or_null(r.settings_json)},
                         {"current", r.current}});
  }
  return json_response(200, json{{"session_id", id}, {"revisions", revisions}}.dump());
}

RestResponse delete_revision(const RestCall& call) {
  const std::string& id = session_id_param(call);
  const std::string& revision = call.param("revision");
  query_params(call.request.query, {});
  require_session(call, id);
  const auto number = static_cast<std::int32_t>(number_param("revision", revision, 1, 1e9));
  if (number == storage::kLiveRevision && call.context.registry.find(id)) {
    throw ApiError(409, "session_active", "the live revision of a streaming session cannot be deleted");
  }
  try {
    if (!call.context.database->delete_revision(id, number)) {
      throw ApiError(404, "revision_not_found", "the session has no revision " + revision);
    }
  } catch (const storage::StorageError& e) {
    if (e.code() == storage::Errc::conflict) {
      throw ApiError(409, "revision_current", "revision " + revision + " is the current one: make another current first");
    }
    if (e.code() == storage::Errc::not_found) throw ApiError(404, "revision_not_found", e.what());
    throw;
  }
  RestResponse response = json_response(204, "");
  response.content_type.clear();
  return response;
}

}  // namespace pdr::server
