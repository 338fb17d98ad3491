// POST/GET /v1/tokens, DELETE /v1/tokens/{id} (admin).
#include "pdr/server/time_text.h"
#include "rest/rest_api.h"

namespace pdr::server {

namespace {

using nlohmann::json;

json token_json(const storage::TokenInfo& info) {
  return {{"id", info.id},
          {"scope", storage::to_string(info.scope)},
          {"device_id", info.device_id ? json(*info.device_id) : json(nullptr)},
          {"label", info.label},
          {"created_at", format_time_iso(info.created_unix_us)},
          {"revoked_at", info.revoked_unix_us ? json(format_time_iso(*info.revoked_unix_us)) : json(nullptr)}};
}

std::string string_field(const json& body, const char* key) {
  const json& value = body[key];
  if (!value.is_string()) throw ApiError(400, "bad_body", std::string("\"") + key + "\" must be a string");
  return value.get<std::string>();
}

}  // namespace

RestResponse create_token(const RestCall& call) {
  query_params(call.request.query, {});
  const json body = require_json_body(call.request);
  storage::NewToken token;
  bool has_scope = false;
  for (const auto& [key, value] : body.items()) {
    if (key == "scope") {
      const auto scope = storage::token_scope_from_string(string_field(body, "scope"));
      if (!scope) throw ApiError(400, "bad_body", "\"scope\" must be ingest, read or admin");
      token.scope = *scope;
      has_scope = true;
    } else if (key == "device_id") {
      token.device_id = string_field(body, "device_id");
      if (token.device_id->empty() || token.device_id->size() > proto::kMaxDeviceIdBytes) {
        throw ApiError(400, "bad_body", "\"device_id\" must be 1-128 bytes");
      }
    } else if (key == "label") {
      token.label = string_field(body, "label");
    } else {
      throw ApiError(400, "bad_body", "unknown field \"" + key + "\" (expected scope, device_id, label)");
    }
  }
  if (!has_scope) throw ApiError(400, "bad_body", "\"scope\" is required (ingest, read or admin)");
  if (token.device_id && token.scope != storage::TokenScope::ingest) {
    throw ApiError(400, "bad_body", "\"device_id\" applies to ingest tokens only");
  }
  const storage::CreatedToken created = call.context.database->create_token(token);
  call.context.auth.clear_cache();  // open mode ends with the first token
  json result = token_json(created.info);
  result["token"] = created.secret;  // shown once; only its SHA-256 is stored
  return json_response(201, result.dump());
}

RestResponse list_tokens(const RestCall& call) {
  query_params(call.request.query, {});
  json tokens = json::array();
  for (const storage::TokenInfo& info : call.context.database->list_tokens()) tokens.push_back(token_json(info));
  return json_response(200, json{{"tokens", tokens}}.dump());
}

RestResponse revoke_token(const RestCall& call) {
  const std::string& id = call.param("id");
  check_id(id, "token");
  query_params(call.request.query, {});
  if (!call.context.database->revoke_token(id)) throw ApiError(404, "token_not_found", "no live token with id " + id);
  call.context.auth.clear_cache();
  RestResponse response = json_response(204, "");
  response.content_type.clear();
  return response;
}

}  // namespace pdr::server
