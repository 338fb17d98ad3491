// Internal to pdr::server: the REST API (docs/openapi.json) without sockets. HttpSession
// parses a request, runs RestApi::handle on the blocking pool (handlers read and write the
// database synchronously) and writes the response back on its strand.
// Errors are JSON `{"code": "...", "message": "..."}` with a stable code (docs/openapi.json).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "server_context.h"
#include "pdr/proto/stream_messages.h"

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

struct RestResponse {
  unsigned status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

/// Thrown inside handlers; becomes a JSON error response.
class ApiError : public std::runtime_error {
 public:
  ApiError(unsigned status, std::string code, const std::string& message)
      : std::runtime_error(message), status_(status), code_(std::move(code)) {}
  unsigned status() const { return status_; }
  const std::string& code() const { return code_; }

 private:
  unsigned status_;
  std::string code_;
};

/// Whether `path` is served by RestApi (everything under /v1/ but the WebSocket endpoints,
/// and /readyz).
bool is_rest_path(std::string_view path);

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
  void add_cors(const RestRequest& request, RestResponse& response) const;
  RestResponse preflight(const RestRequest& request) const;

  ServerContext& context_;
};

// Handlers, one file per area (rest_sessions.cpp, rest_trajectory.cpp, rest_data.cpp,
// rest_tokens.cpp). `segments` are the path's parts after /v1/.
struct RestCall {
  ServerContext& context;
  const RestRequest& request;
  const Principal& principal;
  const std::vector<std::string>& segments;
};

RestResponse list_sessions(const RestCall& call);
RestResponse get_session(const RestCall& call, const std::string& id);
RestResponse delete_session(const RestCall& call, const std::string& id);
RestResponse put_anchor(const RestCall& call, const std::string& id);
RestResponse get_position(const RestCall& call, const std::string& id);
RestResponse list_revisions(const RestCall& call, const std::string& id);
RestResponse delete_revision(const RestCall& call, const std::string& id, const std::string& revision);
RestResponse get_trajectory(const RestCall& call, const std::string& id);
RestResponse get_raw(const RestCall& call, const std::string& id);
RestResponse post_reprocess(const RestCall& call, const std::string& id);
RestResponse post_recording(const RestCall& call);
RestResponse create_token(const RestCall& call);
RestResponse list_tokens(const RestCall& call);
RestResponse revoke_token(const RestCall& call, const std::string& id);

// Shared helpers (rest_api.cpp).
RestResponse json_response(unsigned status, std::string body);
RestResponse error_response(unsigned status, std::string_view code, std::string_view message);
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
