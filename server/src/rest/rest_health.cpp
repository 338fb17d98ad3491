// GET /healthz, GET /readyz, GET /v1/openapi.json: no token needed.
#include <array>
#include <charconv>

#include "pdr/proto/json_codec.h"
#include "rest/openapi_document.h"
#include "rest/rest_api.h"
#include "stream/session_registry.h"

namespace pdr::server {

namespace {

std::string number_text(double value) {
  std::array<char, 32> buffer{};
  const auto end = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value).ptr;
  return std::string(buffer.data(), end);
}

}  // namespace

// Runs on the network thread (kInPlace): a health check answers while the pool is busy.
RestResponse healthz(const RestCall& call) {
  const ServerContext& context = call.context;
  const bool stopping = context.stopping;
  return json_response(stopping ? 503 : 200,
                       std::string("{\"status\":\"") + (stopping ? "stopping" : "ok") +
                           "\",\"protocol\":1,\"sessions\":" + std::to_string(context.registry.size()) +
                           ",\"connections\":" + std::to_string(context.connections.size()) +
                           ",\"uptime_s\":" + number_text(context.metrics.uptime_s()) + "}");
}

RestResponse readyz(const RestCall& call) {
  const ServerContext& context = call.context;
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

RestResponse openapi_document(const RestCall&) { return json_response(200, std::string(kOpenApiJson)); }

}  // namespace pdr::server
