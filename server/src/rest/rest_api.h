// Internal to pdr::server: the REST API (docs/openapi.json) without sockets. HttpSession
// parses a request, runs RestApi::handle on the blocking pool (handlers read and write the
// database synchronously; rows marked kInPlace run on the network thread) and writes the
// response back on its strand. The routes are one table (rest/routes.h): the router answers
// 404, 405 (with Allow), 401 and 403 for every row alike before a handler runs.
// Errors are JSON `{"code": "...", "message": "..."}` with a stable code (docs/openapi.json).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "pdr/proto/stream_messages.h"
#include "rest/routes.h"
#include "server_context.h"

namespace pdr::server {

struct RestRequest {
  std::string method;  ///< "GET", "PUT", ...
  std::string path;    ///< percent-decoded
  std::string query;   ///< raw
  std::string authorization;
  std::string origin;
  std::string content_type;
  std::string body;
};

using HeaderList = std::vector<std::pair<std::string, std::string>>;

struct RestResponse {
  unsigned status = 200;
  std::string content_type = "application/json";
  std::string body;
  HeaderList headers;
};

/// Thrown inside the router and the handlers; RestApi::handle turns it into the JSON error
/// response (with `headers`, such as a 405's Allow).
class ApiError : public std::runtime_error {
 public:
  ApiError(unsigned status, std::string code, const std::string& message, HeaderList headers = {})
      : std::runtime_error(message), status_(status), code_(std::move(code)), headers_(std::move(headers)) {}
  unsigned status() const { return status_; }
  const std::string& code() const { return code_; }
  const HeaderList& headers() const { return headers_; }

 private:
  unsigned status_;
  std::string code_;
  HeaderList headers_;
};

/// The query string as (key, value) pairs, percent-decoded; ApiError 400 for a key not in
/// `allowed` or given twice.
std::vector<std::pair<std::string, std::string>> query_params(std::string_view query,
                                                              std::initializer_list<std::string_view> allowed);

class RestApi {
 public:
  explicit RestApi(ServerContext& context) : context_(context) {}
  /// Never throws: every failure is an error response.
  RestResponse handle(const RestRequest& request) const;

 private:
  RestResponse route(const RestRequest& request) const;
  Principal authenticate(const RestRequest& request, const Route& route) const;
  void add_cors(const RestRequest& request, RestResponse& response) const;
  RestResponse preflight(const RestRequest& request) const;

  ServerContext& context_;
};

// Handlers, one file per area (rest_health.cpp, rest_sessions.cpp, rest_trajectory.cpp,
// rest_data.cpp, rest_tokens.cpp), each a row of the table in routes.cpp. The router has
// checked the method and the scope; the handler checks everything else.
struct RestCall {
  ServerContext& context;
  const RestRequest& request;
  const Principal& principal;  ///< no scope at all on Scope::none routes
  const PathParams& params;    ///< the pattern's `{name}` segments
  /// The `{name}` segment of the path ("" if the pattern has none).
  const std::string& param(std::string_view name) const;
};

RestResponse healthz(const RestCall& call);
RestResponse readyz(const RestCall& call);
RestResponse openapi_document(const RestCall& call);
RestResponse list_sessions(const RestCall& call);
RestResponse get_session(const RestCall& call);
RestResponse delete_session(const RestCall& call);
RestResponse put_anchor(const RestCall& call);
RestResponse get_position(const RestCall& call);
RestResponse list_revisions(const RestCall& call);
RestResponse delete_revision(const RestCall& call);
RestResponse get_trajectory(const RestCall& call);
RestResponse get_raw(const RestCall& call);
RestResponse post_reprocess(const RestCall& call);
RestResponse post_recording(const RestCall& call);
RestResponse create_token(const RestCall& call);
RestResponse list_tokens(const RestCall& call);
RestResponse revoke_token(const RestCall& call);

// Shared helpers (rest_api.cpp).
RestResponse json_response(unsigned status, std::string body);
/// The one error body of the server, REST or not: `{"code":"...","message":"..."}`.
std::string error_body(std::string_view code, std::string_view message);
RestResponse error_response(unsigned status, std::string_view code, std::string_view message);
/// Ids are what the server generates (hex) or a token id: 1-128 letters, digits, '-' and '_'
/// (ApiError 400 bad_id naming `what` otherwise).
void check_id(const std::string& id, std::string_view what);
/// The path's `{id}`, checked as a session id first thing (ApiError 400 bad_id).
const std::string& session_id_param(const RestCall& call);
/// The stored session or ApiError 404.
storage::SessionInfo require_session(const RestCall& call, const std::string& id);
/// The session as JSON (one object).
std::string session_json(const ServerContext& context, const storage::SessionInfo& info);
/// Parses a JSON request body (ApiError 400 if it is not a JSON object; empty: {}).
nlohmann::json require_json_body(const RestRequest& request);
/// A query parameter as a number in [min, max] (ApiError 400 naming it otherwise).
double number_param(const std::string& name, const std::string& value, double min, double max);
/// A device id parameter: 1-128 bytes (ApiError 400 naming it otherwise).
void check_device_id_param(const std::string& name, const std::string& value);
/// "foot" or "handheld" (ApiError 400 naming the parameter otherwise).
proto::Placement placement_param(const std::string& name, const std::string& value);
/// The Principal must have the scope (ApiError 403 otherwise).
void require_scope(const Principal& principal, bool has_scope, std::string_view scope);

}  // namespace pdr::server
