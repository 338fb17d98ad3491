#include "rest/routes.h"

#include "auth.h"
#include "rest/rest_api.h"
#include "stream/sensor_logger_push.h"

namespace pdr::server {

namespace {

// The whole REST API. Keep it in the order of docs/openapi.json.
// The table is read by its columns: kept aligned by hand.
// clang-format off
constexpr Route kRoutes[] = {
    {"GET",    "/readyz",                                Scope::none,   readyz},
    {"GET",    "/healthz",                               Scope::none,   healthz, kInPlace},
    {"GET",    "/v1/openapi.json",                       Scope::none,   openapi_document},
    {"GET",    "/v1/sessions",                           Scope::read,   list_sessions},
    {"GET",    "/v1/sessions/{id}",                      Scope::read,   get_session},
    {"DELETE", "/v1/sessions/{id}",                      Scope::admin,  delete_session},
    {"GET",    "/v1/sessions/{id}/trajectory",           Scope::read,   get_trajectory},
    {"PUT",    "/v1/sessions/{id}/anchor",               Scope::device, put_anchor},
    {"GET",    "/v1/sessions/{id}/position",             Scope::read,   get_position},
    {"GET",    "/v1/sessions/{id}/raw",                  Scope::read,   get_raw},
    {"GET",    "/v1/sessions/{id}/revisions",            Scope::read,   list_revisions},
    {"DELETE", "/v1/sessions/{id}/revisions/{revision}", Scope::admin,  delete_revision},
    {"POST",   "/v1/sessions/{id}/reprocess",            Scope::admin,  post_reprocess},
    {"POST",   "/v1/recordings",                         Scope::ingest, post_recording},
    // Sensor Logger's push settings take a URL and little else: its token may ride in the query.
    {"POST",   "/v1/sensor-logger",                      Scope::ingest, post_sensor_logger, kTokenInQuery},
    {"GET",    "/v1/tokens",                             Scope::admin,  list_tokens},
    {"POST",   "/v1/tokens",                             Scope::admin,  create_token},
    {"DELETE", "/v1/tokens/{id}",                        Scope::admin,  revoke_token},
};
// clang-format on

// Splits at '/' after the leading one: "/v1/a/" -> {"v1", "a", ""}.
std::vector<std::string_view> segments_of(std::string_view path) {
  std::vector<std::string_view> parts;
  if (path.empty() || path.front() != '/') return parts;
  path.remove_prefix(1);
  for (;;) {
    const auto slash = path.find('/');
    parts.push_back(path.substr(0, slash));
    if (slash == std::string_view::npos) return parts;
    path.remove_prefix(slash + 1);
  }
}

bool is_param(std::string_view segment) {
  return segment.size() > 2 && segment.front() == '{' && segment.back() == '}';
}

// A `{name}` segment takes any one segment, the empty one included: ids are the handlers' to
// check (400 bad_id), so "/v1/sessions/" is a bad id rather than an unknown path.
bool matches(std::string_view pattern, const std::vector<std::string_view>& path, PathParams* params) {
  const std::vector<std::string_view> parts = segments_of(pattern);
  if (parts.size() != path.size()) return false;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!is_param(parts[i]) && parts[i] != path[i]) return false;
  }
  if (params == nullptr) return true;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (is_param(parts[i])) params->emplace_back(parts[i].substr(1, parts[i].size() - 2), path[i]);
  }
  return true;
}

void add_allowed(std::string& allow, std::string_view method) {
  if ((", " + allow + ", ").find(", " + std::string(method) + ", ") != std::string::npos) return;
  allow += allow.empty() ? "" : ", ";
  allow += method;
}

}  // namespace

std::span<const Route> rest_routes() { return kRoutes; }

std::string_view scope_text(Scope scope) {
  switch (scope) {
    case Scope::none:
      return "none";
    case Scope::read:
      return "read";
    case Scope::ingest:
      return "ingest or admin";
    case Scope::device:
      return "admin, or ingest for the session's device";
    case Scope::admin:
      return "admin";
  }
  return "admin";
}

bool has_scope(const Principal& principal, Scope scope) {
  switch (scope) {
    case Scope::none:
      return true;
    case Scope::read:
      return principal.read;
    case Scope::ingest:
      return principal.ingest;
    case Scope::device:
      return principal.admin || principal.ingest;
    case Scope::admin:
      return principal.admin;
  }
  return false;
}

RouteMatch match_route(std::string_view method, std::string_view path, std::span<const Route> routes) {
  const std::vector<std::string_view> segments = segments_of(path);
  const std::string_view as_method = method == "HEAD" ? "GET" : method;  // HEAD is GET without a body
  RouteMatch match;
  for (const Route& route : routes) {
    if (!matches(route.pattern, segments, nullptr)) continue;
    match.path_known = true;
    add_allowed(match.allow, route.method);
    if (route.method == "GET") add_allowed(match.allow, "HEAD");
    if (match.route == nullptr && route.method == as_method) {
      match.route = &route;
      matches(route.pattern, segments, &match.params);
    }
  }
  return match;
}

}  // namespace pdr::server
