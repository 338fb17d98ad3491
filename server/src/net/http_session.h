// Internal to pdr::server: a plain HTTP/1.1 connection (with keep-alive). Serves /metrics and
// the viewer's files, hands WebSocket upgrades to DeviceConnection or LiveConnection, and every
// other request to the REST router (rest/routes.h), which runs on the blocking pool but for
// the rows marked kInPlace (/healthz).
// Limits at the read site: header 8 KiB, body 1 MiB (max_upload_bytes for POST /v1/recordings),
// the handshake timeout per request.
#pragma once

#include <memory>
#include <optional>

#include "server_context.h"

namespace pdr::server {

struct RestResponse;

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, ServerContext& context);
  void run();

 private:
  using Request = http::request<http::string_body>;
  using Response = http::response<http::string_body>;

  void do_read();
  void on_header(error_code ec, std::size_t bytes);
  void on_read(error_code ec, std::size_t bytes);
  void serve_rest(Request&& request);
  Response rest_response(RestResponse&& result, unsigned version, bool keep_alive, bool head) const;
  void route(Request&& request);
  void upgrade(Request&& request);
  void respond(Response&& response);
  void on_write(bool keep_alive, error_code ec, std::size_t bytes);
  std::string storage_metrics() const;
  Response json_error(http::status status, std::string_view code, std::string_view message,
                      const Request& request) const;

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<Response> response_;  ///< the response being written
  ServerContext& context_;
};

}  // namespace pdr::server
