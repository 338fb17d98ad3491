#include "net/http_session.h"

#include <algorithm>

#include "pdr/server/http_target.h"
#include "rest/rest_api.h"
#include "rest/routes.h"
#include "stream/device_connection.h"
#include "stream/live_connection.h"
#include "stream/session_registry.h"
#include "web_assets.h"

namespace pdr::server {

namespace {

constexpr std::uint32_t kHeaderLimitBytes = 8 * 1024;
constexpr std::uint64_t kBodyLimitBytes = 1024 * 1024;

// Upgrades beyond this many open WebSockets are refused (503): sessions plus room for
// resumes that overlap their old connection and for live subscribers.
std::size_t max_connections(const ServerConfig& config) {
  return config.max_sessions + config.max_sessions / 4 + 64;
}

// What this session answers itself: Prometheus, the viewer's files, and the WebSocket paths
// asked without an upgrade. Everything else is the REST router's, unknown paths included.
bool served_here(const std::string& path) {
  return path == "/metrics" || path == "/v1/stream" || live_session_id(path).has_value() ||
         web::find_asset(path) != nullptr;
}

}  // namespace

// The storage writer's figures, in the same exposition format.
std::string HttpSession::storage_metrics() const {
  if (context_.database == nullptr) return {};
  const storage::StoreStats s = context_.database->stats();
  std::string text;
  const auto line = [&](const char* name, const char* type, std::int64_t value) {
    text += std::string("# TYPE ") + name + ' ' + type + '\n' + name + ' ' + std::to_string(value) + '\n';
  };
  line("pdr_storage_writable", "gauge", s.writable ? 1 : 0);
  line("pdr_storage_queue_records", "gauge", s.queued_records);
  line("pdr_storage_queue_records_peak", "gauge", context_.storage_queue_peak.load());
  line("pdr_storage_queue_records_max", "gauge", s.max_queued_records);
  line("pdr_storage_transactions_total", "counter", s.transactions);
  line("pdr_storage_failed_transactions_total", "counter", s.failed_transactions);
  line("pdr_storage_samples_committed_total", "counter", s.samples_committed);
  line("pdr_storage_poses_committed_total", "counter", s.poses_committed);
  return text;
}

HttpSession::HttpSession(tcp::socket&& socket, ServerContext& context)
    : stream_(std::move(socket)), context_(context) {}

void HttpSession::run() {
  asio::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
}

void HttpSession::do_read() {
  parser_.emplace();
  parser_->header_limit(kHeaderLimitBytes);
  // Beast checks Content-Length against the limit while parsing the header: start with the
  // upload limit, then hold every other path to kBodyLimitBytes in on_header.
  parser_->body_limit(std::max<std::uint64_t>(context_.config.max_upload_bytes, kBodyLimitBytes));
  stream_.expires_after(to_duration(context_.config.handshake_timeout_s));
  http::async_read_header(stream_, buffer_, *parser_,
                          beast::bind_front_handler(&HttpSession::on_header, shared_from_this()));
}

void HttpSession::on_header(error_code ec, std::size_t bytes) {
  if (ec) return on_read(ec, bytes);
  const auto& header = parser_->get();
  const std::string path = parse_target(header.target()).path;
  if (path != "/v1/recordings" && path != "/v1/sensor-logger") {
    if (parser_->content_length().value_or(0) > kBodyLimitBytes) {
      Response response = json_error(http::status::payload_too_large, "too_large",
                                     "request bodies are limited to 1 MiB (uploads and pushes: --max-upload-bytes)",
                                     Request(header.method(), header.target(), header.version()));
      response.keep_alive(false);
      response.prepare_payload();
      return respond(std::move(response));
    }
    parser_->body_limit(kBodyLimitBytes);  // chunked bodies
  }
  if (parser_->is_done()) return on_read(ec, bytes);
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
}

void HttpSession::on_read(error_code ec, std::size_t) {
  if (ec == http::error::end_of_stream) {
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    return;
  }
  if (ec) return;  // timeout, reset, or a request beyond the limits: just drop the connection
  Request request = parser_->release();
  if (websocket::is_upgrade(request)) {
    upgrade(std::move(request));
    return;
  }
  add(context_.metrics.http_requests);
  if (served_here(parse_target(request.target()).path)) return route(std::move(request));
  serve_rest(std::move(request));
}

void HttpSession::serve_rest(Request&& request) {
  const Target target = parse_target(request.target());
  const RouteMatch match = match_route(request.method_string(), target.path);
  const bool in_place = match.route != nullptr && (match.route->flags & kInPlace) != 0;
  RestRequest rest{std::string(request.method_string()),
                   target.path,
                   target.query,
                   std::string(request[http::field::authorization]),
                   std::string(request[http::field::origin]),
                   std::string(request[http::field::content_type]),
                   std::move(request.body())};
  const unsigned version = request.version();
  const bool keep_alive = request.keep_alive();
  const bool head = request.method() == http::verb::head;
  if (in_place) return respond(rest_response(RestApi(context_).handle(rest), version, keep_alive, head));
  stream_.expires_never();  // the handler may take a while (an upload, a reprocess)
  asio::post(context_.blocking_pool, [self = shared_from_this(), rest = std::move(rest), version, keep_alive,
                                      head]() mutable {
    RestResponse result = RestApi(self->context_).handle(rest);
    asio::post(self->stream_.get_executor(), [self, result = std::move(result), version, keep_alive, head]() mutable {
      self->respond(self->rest_response(std::move(result), version, keep_alive, head));
    });
  });
}

HttpSession::Response HttpSession::rest_response(RestResponse&& result, unsigned version, bool keep_alive,
                                                 bool head) const {
  Response response{static_cast<http::status>(result.status), version};
  if (!result.content_type.empty()) response.set(http::field::content_type, result.content_type);
  for (const auto& [name, value] : result.headers) response.set(name, value);
  response.set(http::field::server, "pdr-server");
  response.body() = std::move(result.body);
  response.keep_alive(keep_alive && !context_.stopping);
  if (head) response.body().clear();
  response.prepare_payload();
  return response;
}

HttpSession::Response HttpSession::json_error(http::status status, std::string_view code,
                                              std::string_view message, const Request& request) const {
  Response response{status, request.version()};
  response.set(http::field::content_type, "application/json");
  response.body() = error_body(code, message);
  return response;
}

void HttpSession::route(Request&& request) {
  const Target target = parse_target(request.target());
  const web::Asset* asset = web::find_asset(target.path);
  Response response;
  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    response = json_error(http::status::method_not_allowed, "method_not_allowed",
                          std::string(request.method_string()) + " is not allowed here (allowed: GET, HEAD)", request);
    response.set(http::field::allow, "GET, HEAD");
  } else if (asset != nullptr) {
    // The viewer: static bytes built into the binary. The token stays in the page (query or
    // local storage), so the files themselves need none and may be cached briefly.
    response = Response{http::status::ok, request.version()};
    response.set(http::field::content_type, asset->content_type);
    response.set(http::field::cache_control, "no-cache");
    response.set("X-Content-Type-Options", "nosniff");
    response.body() = std::string(asset->body);
  } else if (target.path == "/metrics") {
    response = Response{http::status::ok, request.version()};
    response.set(http::field::content_type, "text/plain; version=0.0.4");
    response.body() = context_.metrics.render_prometheus() + storage_metrics();
  } else {
    response = json_error(http::status::upgrade_required, "upgrade_required",
                          "this endpoint speaks WebSocket only", request);
    response.set(http::field::upgrade, "websocket");
  }
  response.set(http::field::server, "pdr-server");
  response.keep_alive(request.keep_alive() && !context_.stopping);
  if (request.method() == http::verb::head) response.body().clear();
  response.prepare_payload();
  respond(std::move(response));
}

void HttpSession::upgrade(Request&& request) {
  const Target target = parse_target(request.target());
  const auto refuse = [&](http::status status, std::string_view code, std::string_view message) {
    Response response = json_error(status, code, message, request);
    response.keep_alive(false);
    response.prepare_payload();
    respond(std::move(response));
  };
  if (context_.stopping) return refuse(http::status::service_unavailable, "shutting_down", "the server is stopping");
  if (context_.connections.size() >= max_connections(context_.config)) {
    return refuse(http::status::service_unavailable, "too_many_connections", "the server is full");
  }
  if (target.path == "/v1/stream") {
    std::make_shared<DeviceConnection>(std::move(stream_), context_)->accept(std::move(request));
    return;
  }
  const std::optional<std::string> id = live_session_id(target.path);
  if (!id) return refuse(http::status::not_found, "not_found", "no such path");
  std::optional<std::string> token = bearer_token(request[http::field::authorization]);
  if (!token) token = query_value(target.query, "token");
  std::optional<Principal> principal;
  try {
    principal = context_.auth.authenticate(token.value_or(""));
  } catch (const std::exception&) {
    return refuse(http::status::service_unavailable, "storage_unavailable", "cannot check the token");
  }
  if (!principal || !principal->read) {
    return refuse(http::status::unauthorized, "unauthorized", "a valid token with scope read is required");
  }
  std::shared_ptr<Session> session = context_.registry.find(*id);
  if (!session) return refuse(http::status::not_found, "not_found", "no live session with this id");
  std::make_shared<LiveConnection>(std::move(stream_), context_, std::move(session))->accept(std::move(request));
}

void HttpSession::respond(Response&& response) {
  response_ = std::make_shared<Response>(std::move(response));
  const bool keep_alive = response_->keep_alive();
  http::async_write(stream_, *response_,
                    beast::bind_front_handler(&HttpSession::on_write, shared_from_this(), keep_alive));
}

void HttpSession::on_write(bool keep_alive, error_code ec, std::size_t) {
  response_.reset();
  if (ec) return;
  if (!keep_alive) {
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    return;
  }
  do_read();
}

}  // namespace pdr::server
