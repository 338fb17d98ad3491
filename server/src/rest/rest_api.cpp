#include "rest/rest_api.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "rest/openapi_document.h"
#include "pdr/proto/json_codec.h"
#include "pdr/server/http_target.h"
#include "pdr/server/time_text.h"
#include "stream/session.h"
#include "stream/sensor_logger_push.h"
#include "stream/session_registry.h"

namespace pdr::server {

namespace {

constexpr std::size_t kMaxIdBytes = 128;

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> parts;
  while (!path.empty()) {
    const auto slash = path.find('/');
    parts.emplace_back(path.substr(0, slash));
    if (slash == std::string_view::npos) break;
    path.remove_prefix(slash + 1);
  }
  return parts;
}

// Ids are what the server generates (hex) or a token id: letters, digits, '-' and '_'.
void check_id(const std::string& id, std::string_view what) {
  const bool ok = !id.empty() && id.size() <= kMaxIdBytes &&
                  std::all_of(id.begin(), id.end(), [](char c) {
                    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
                  });
  if (!ok) throw ApiError(400, "bad_id", std::string(what) + " id must be 1-128 letters, digits, '-' or '_'");
}

std::pair<unsigned, std::string> storage_status(storage::Errc code) {
  using storage::Errc;
  switch (code) {
    case Errc::not_found: return {404, "not_found"};
    case Errc::conflict: return {409, "conflict"};
    case Errc::invalid_argument: return {400, "bad_request"};
    case Errc::too_large: return {413, "too_large"};
    case Errc::disk_full:
    case Errc::read_only:
    case Errc::busy:
    case Errc::io_error:
    case Errc::queue_full:
    case Errc::closed: return {503, "storage_unavailable"};
    default: return {500, "storage_error"};
  }
}

bool origin_allowed(const std::string& allowed, const std::string& origin) {
  if (origin.empty() || allowed.empty()) return false;
  std::string_view list = allowed;
  while (!list.empty()) {
    const auto comma = list.find(',');
    std::string_view item = list.substr(0, comma);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (item == "*" || item == origin) return true;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return false;
}

RestResponse readyz(const ServerContext& context) {
  if (context.database == nullptr) return json_response(200, R"({"status":"ready","database":"none"})");
  const storage::StoreStats stats = context.database->stats();
  if (stats.writable && !context.stopping) {
    return json_response(200, R"({"status":"ready","database":"writable"})");
  }
  std::string body = R"({"status":"not_ready","database":)";
  proto::append_json_string(body, stats.writable ? "writable" : stats.write_error);
  body += context.stopping ? R"(,"reason":"stopping"})" : R"(,"reason":"the database does not accept writes"})";
  return json_response(503, std::move(body));
}

}  // namespace

bool is_rest_path(std::string_view path) {
  if (path == "/readyz") return true;
  if (path.substr(0, 4) != "/v1/" || path == "/v1/stream") return false;
  return !live_session_id(path).has_value();
}

std::vector<std::pair<std::string, std::string>> query_params(std::string_view query,
                                                              std::initializer_list<std::string_view> allowed) {
  std::vector<std::pair<std::string, std::string>> params;
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    if (!pair.empty()) {
      const auto equals = pair.find('=');
      const std::string key(pair.substr(0, equals));
      std::optional<std::string> value = query_value(pair, key);
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string names;
        for (const std::string_view name : allowed) names += (names.empty() ? "" : ", ") + std::string(name);
        throw ApiError(400, "unknown_parameter",
                       "unknown query parameter \"" + key + "\"" +
                           (names.empty() ? std::string(" (this endpoint takes none)") : " (expected: " + names + ")"));
      }
      for (const auto& [seen, unused] : params) {
        if (seen == key) throw ApiError(400, "bad_parameter", "query parameter \"" + key + "\" given twice");
      }
      params.emplace_back(key, value.value_or(""));
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return params;
}

RestResponse json_response(unsigned status, std::string body) {
  RestResponse response;
  response.status = status;
  response.body = std::move(body);
  return response;
}

RestResponse error_response(unsigned status, std::string_view code, std::string_view message) {
  std::string body = "{\"code\":";
  proto::append_json_string(body, code);
  body += ",\"message\":";
  proto::append_json_string(body, message);
  body += '}';
  return json_response(status, std::move(body));
}

nlohmann::json require_json_body(const RestRequest& request) {
  if (request.body.find_first_not_of(" \t\r\n") == std::string::npos) return nlohmann::json::object();
  nlohmann::json body = nlohmann::json::parse(request.body, nullptr, false);
  if (body.is_discarded() || !body.is_object()) {
    throw ApiError(400, "bad_body", "the request body must be one JSON object");
  }
  return body;
}

double number_param(const std::string& name, const std::string& value, double min, double max) {
  double number = 0.0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc() || end != value.data() + value.size() || !std::isfinite(number) ||
      number < min || number > max) {
    std::string range = std::to_string(min) + " .. " + std::to_string(max);
    throw ApiError(400, "bad_parameter", "\"" + name + "\" must be a number in " + range + ", got \"" + value + "\"");
  }
  return number;
}

void check_device_id_param(const std::string& name, const std::string& value) {
  if (value.empty() || value.size() > proto::kMaxDeviceIdBytes) {
    throw ApiError(400, "bad_parameter", "\"" + name + "\" must be 1-128 bytes");
  }
}

proto::Placement placement_param(const std::string& name, const std::string& value) {
  const std::optional<proto::Placement> placement = proto::placement_from_string(value);
  if (!placement) throw ApiError(400, "bad_parameter", "\"" + name + "\" must be foot or handheld");
  return *placement;
}

void require_scope(const Principal& principal, bool has_scope, std::string_view scope) {
  if (!has_scope) {
    throw ApiError(403, "forbidden", "this request needs a token with scope " + std::string(scope));
  }
  (void)principal;
}

storage::SessionInfo require_session(const RestCall& call, const std::string& id) {
  check_id(id, "session");
  std::optional<storage::SessionInfo> info = call.context.database->get_session(id);
  if (!info) throw ApiError(404, "session_not_found", "no session with id " + id);
  return std::move(*info);
}

RestResponse RestApi::handle(const RestRequest& request) const {
  RestResponse response;
  try {
    response = request.method == "OPTIONS" ? preflight(request) : route(request);
  } catch (const ApiError& e) {
    response = error_response(e.status(), e.code(), e.what());
    if (e.status() == 401) response.headers.emplace_back("WWW-Authenticate", "Bearer");
  } catch (const storage::StorageError& e) {
    const auto [status, code] = storage_status(e.code());
    response = error_response(status, code, std::string(e.code_name()) + ": " + e.what());
  } catch (const std::exception& e) {
    response = error_response(500, "internal_error", e.what());
  }
  add_cors(request, response);
  return response;
}

void RestApi::add_cors(const RestRequest& request, RestResponse& response) const {
  if (!origin_allowed(context_.config.cors_origins, request.origin)) return;
  response.headers.emplace_back("Access-Control-Allow-Origin", request.origin);
  response.headers.emplace_back("Vary", "Origin");
}

RestResponse RestApi::preflight(const RestRequest& request) const {
  if (!origin_allowed(context_.config.cors_origins, request.origin)) {
    throw ApiError(403, "origin_not_allowed", "this origin is not in the server's --cors-origins");
  }
  RestResponse response;
  response.status = 204;
  response.content_type.clear();
  response.headers = {{"Access-Control-Allow-Methods", "GET, POST, PUT, DELETE, OPTIONS"},
                      {"Access-Control-Allow-Headers", "Authorization, Content-Type"},
                      {"Access-Control-Max-Age", "600"}};
  return response;
}

RestResponse RestApi::route(const RestRequest& request) const {
  const std::string& method = request.method;
  const auto only = [&](std::initializer_list<std::string_view> methods) {
    for (const std::string_view allowed : methods) {
      if (method == allowed) return;
    }
    std::string list;
    for (const std::string_view allowed : methods) list += (list.empty() ? "" : ", ") + std::string(allowed);
    throw ApiError(405, "method_not_allowed", method + " is not allowed here (allowed: " + list + ")");
  };
  if (request.path == "/readyz") {
    only({"GET", "HEAD"});
    return readyz(context_);
  }
  if (request.path == "/v1/openapi.json") {
    only({"GET", "HEAD"});
    return json_response(200, std::string(kOpenApiJson));
  }
  const std::vector<std::string> segments = split_path(std::string_view(request.path).substr(4));
  const bool known = !segments.empty() && ((segments[0] == "sessions" && segments.size() <= 4) ||
                     (segments[0] == "recordings" && segments.size() == 1) ||
                     (segments[0] == "sensor-logger" && segments.size() == 1) ||
                     (segments[0] == "tokens" && segments.size() <= 2));
  if (!known) throw ApiError(404, "not_found", "no such path: " + request.path);

  std::optional<std::string> token = bearer_token(request.authorization);
  // Sensor Logger's push settings take a URL and little else: its token may ride in the query.
  if (!token && segments[0] == "sensor-logger") token = query_value(request.query, "token");
  std::optional<Principal> principal;
  if (token) principal = context_.auth.authenticate(*token);
  else if (context_.auth.open_mode()) principal = context_.auth.authenticate("");
  if (!principal) {
    throw ApiError(401, "unauthorized", token ? "the bearer token is not valid"
                                              : "an Authorization: Bearer TOKEN header is required");
  }
  if (context_.database == nullptr) {
    throw ApiError(503, "storage_disabled", "the server runs without a database (no --data-dir, or --storage memory)");
  }
  const RestCall call{context_, request, *principal, segments};
  const Principal& p = *principal;
  const std::size_t n = segments.size();
  if (segments[0] == "tokens") {
    require_scope(p, p.admin, "admin");
    if (n == 1) {
      only({"GET", "POST"});
      return method == "POST" ? create_token(call) : list_tokens(call);
    }
    only({"DELETE"});
    check_id(segments[1], "token");
    return revoke_token(call, segments[1]);
  }
  if (segments[0] == "sensor-logger") {
    only({"POST"});
    require_scope(p, p.ingest, "ingest or admin");
    return post_sensor_logger(call);
  }
  if (segments[0] == "recordings") {
    only({"POST"});
    require_scope(p, p.ingest, "ingest or admin");
    return post_recording(call);
  }
  if (n == 1) {
    only({"GET", "HEAD"});
    require_scope(p, p.read, "read");
    return list_sessions(call);
  }
  const std::string& id = segments[1];
  check_id(id, "session");
  if (n == 2) {
    only({"GET", "HEAD", "DELETE"});
    if (method == "DELETE") {
      require_scope(p, p.admin, "admin");
      return delete_session(call, id);
    }
    require_scope(p, p.read, "read");
    return get_session(call, id);
  }
  const std::string& what = segments[2];
  if (n == 3 && what == "trajectory") {
    only({"GET", "HEAD"});
    require_scope(p, p.read, "read");
    return get_trajectory(call, id);
  }
  if (n == 3 && what == "position") {
    only({"GET", "HEAD"});
    require_scope(p, p.read, "read");
    return get_position(call, id);
  }
  if (n == 3 && what == "raw") {
    only({"GET", "HEAD"});
    require_scope(p, p.read, "read");
    return get_raw(call, id);
  }
  if (n == 3 && what == "anchor") {
    only({"PUT"});
    return put_anchor(call, id);  // admin, or an ingest token of the session's device
  }
  if (n == 3 && what == "reprocess") {
    only({"POST"});
    require_scope(p, p.admin, "admin");
    return post_reprocess(call, id);
  }
  if (what == "revisions" && n == 3) {
    only({"GET", "HEAD"});
    require_scope(p, p.read, "read");
    return list_revisions(call, id);
  }
  if (what == "revisions" && n == 4) {
    only({"DELETE"});
    require_scope(p, p.admin, "admin");
    return delete_revision(call, id, segments[3]);
  }
  throw ApiError(404, "not_found", "no such path: " + request.path);
}

}  // namespace pdr::server
