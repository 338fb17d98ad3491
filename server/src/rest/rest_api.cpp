#include "rest/rest_api.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "pdr/proto/json_codec.h"
#include "pdr/server/http_target.h"

namespace pdr::server {

namespace {

constexpr std::size_t kMaxIdBytes = 128;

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

}  // namespace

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

std::string error_body(std::string_view code, std::string_view message) {
  std::string body = "{\"code\":";
  proto::append_json_string(body, code);
  body += ",\"message\":";
  proto::append_json_string(body, message);
  body += '}';
  return body;
}

RestResponse error_response(unsigned status, std::string_view code, std::string_view message) {
  return json_response(status, error_body(code, message));
}

void check_id(const std::string& id, std::string_view what) {
  const bool ok = !id.empty() && id.size() <= kMaxIdBytes && std::all_of(id.begin(), id.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  });
  if (!ok) throw ApiError(400, "bad_id", std::string(what) + " id must be 1-128 letters, digits, '-' or '_'");
}

const std::string& RestCall::param(std::string_view name) const {
  static const std::string kNone;
  for (const auto& [key, value] : params) {
    if (key == name) return value;
  }
  return kNone;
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

const std::string& session_id_param(const RestCall& call) {
  const std::string& id = call.param("id");
  check_id(id, "session");
  return id;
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
    response = route(request);
  } catch (const ApiError& e) {
    response = error_response(e.status(), e.code(), e.what());
    response.headers = e.headers();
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

// 404, then 405, then 401, then 403, the same for every row; the handler runs only after all.
RestResponse RestApi::route(const RestRequest& request) const {
  const RouteMatch match = match_route(request.method, request.path);
  if (!match.path_known) throw ApiError(404, "not_found", "no such path: " + request.path);
  if (request.method == "OPTIONS") return preflight(request);
  if (match.route == nullptr) {
    throw ApiError(405, "method_not_allowed", request.method + " is not allowed here (allowed: " + match.allow + ")",
                   {{"Allow", match.allow}});
  }
  const Route& row = *match.route;
  Principal principal;  // no scope: what Scope::none handlers see
  if (row.scope != Scope::none) {
    principal = authenticate(request, row);
    if (context_.database == nullptr) {
      throw ApiError(503, "storage_disabled",
                     "the server runs without a database (no --data-dir, or --storage memory)");
    }
    if (!has_scope(principal, row.scope)) {
      throw ApiError(403, "forbidden", "this request needs a token with scope " + std::string(scope_text(row.scope)));
    }
  }
  return row.handler(RestCall{context_, request, principal, match.params});
}

Principal RestApi::authenticate(const RestRequest& request, const Route& route) const {
  std::optional<std::string> token = bearer_token(request.authorization);
  if (!token && (route.flags & kTokenInQuery) != 0) token = query_value(request.query, "token");
  std::optional<Principal> principal;
  if (token) principal = context_.auth.authenticate(*token);
  else if (context_.auth.open_mode()) principal = context_.auth.authenticate("");
  if (!principal) {
    throw ApiError(401, "unauthorized",
                   token ? "the bearer token is not valid" : "an Authorization: Bearer TOKEN header is required",
                   {{"WWW-Authenticate", "Bearer"}});
  }
  return std::move(*principal);
}

}  // namespace pdr::server
