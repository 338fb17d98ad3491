// Internal to pdr::server: the REST API as one table of {method, pattern, scope, handler} rows
// (routes.cpp) and the matching that RestApi::route runs on it. Patterns are spelt as the paths
// of docs/openapi.json ("/v1/sessions/{id}/trajectory"); a unit test keeps the two equal.
// Pure: no Boost, no server context, so tests read the table without a server.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pdr::server {

struct RestCall;
struct RestResponse;
struct Principal;

/// What a token must carry. The router checks it before the handler runs.
enum class Scope {
  none,    ///< no token at all (health, readiness, the OpenAPI document)
  read,    ///< sessions, trajectories, raw samples
  ingest,  ///< uploads and pushes (admin tokens have it too)
  device,  ///< admin, or ingest; the handler then holds ingest to the session's device
  admin,   ///< deletes, reprocessing, tokens
};

/// The scope as docs/openapi.json's summaries state it ("(scope read)"), and as the 403 says it.
std::string_view scope_text(Scope scope);
/// Whether `principal` carries `scope` (Scope::device: admin or ingest).
bool has_scope(const Principal& principal, Scope scope);

using RestHandler = RestResponse (*)(const RestCall&);

/// Route::flags
inline constexpr unsigned kTokenInQuery = 1;  ///< `?token=` is taken when there is no header
inline constexpr unsigned kInPlace = 2;       ///< cheap: runs on the network thread, not the pool

struct Route {
  std::string_view method;   ///< "GET" rows answer HEAD too
  std::string_view pattern;  ///< literal segments and `{name}` segments (one path segment each)
  Scope scope;
  RestHandler handler;
  unsigned flags = 0;
};

/// Every REST route, in matching order.
std::span<const Route> rest_routes();

using PathParams = std::vector<std::pair<std::string, std::string>>;

struct RouteMatch {
  const Route* route = nullptr;  ///< the row for this method and path; null: 404 or 405
  bool path_known = false;       ///< some row's pattern matches the path (null route: 405)
  std::string allow;             ///< the path's methods for a 405's Allow: "GET, HEAD, DELETE"
  PathParams params;             ///< `{name}` -> the path's segment (not validated)
};

/// The row of `routes` whose pattern matches `path` (percent-decoded) and whose method is
/// `method`; the first such row when several match.
RouteMatch match_route(std::string_view method, std::string_view path, std::span<const Route> routes = rest_routes());

}  // namespace pdr::server
