// Internal to pdr::server: a plain HTTP/1.1 connection. Serves /healthz and /metrics (with
// keep-alive) and hands WebSocket upgrades to DeviceConnection or LiveConnection.
// Limits at the read site: header 8 KiB, body 1 MiB (max_upload_bytes for POST /v1/recordings),
// the handshake timeout per request. REST requests run on the blocking pool (rest/rest_api.h).
#pragma once

#include <memory>
#include <optional>

#include "server_context.h"

namespace pdr::server {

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
