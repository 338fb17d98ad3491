#include "pdr/wsclient/connection.h"

#include <algorithm>
#include <deque>
#include <optional>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

namespace pdr::wsclient {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

struct Outgoing {
  std::shared_ptr<const std::string> payload;
  bool binary = false;
};

enum class State { idle, connecting, open, closing, closed };

}  // namespace

struct Connection::Impl : std::enable_shared_from_this<Impl> {
  Impl(asio::any_io_executor connection_executor, ConnectOptions connect_options,
       Events connection_events)
      : options(std::move(connect_options)),
        events(std::move(connection_events)),
        executor(std::move(connection_executor)),
        resolver(executor),
        ws(executor) {}

  ConnectOptions options;
  Events events;
  asio::any_io_executor executor;  // a strand of its own, or the caller's serial executor
  tcp::resolver resolver;
  websocket::stream<beast::tcp_stream> ws;
  beast::flat_buffer read_buffer;
  websocket::response_type upgrade_response;
  std::deque<Outgoing> queue;
  std::optional<websocket::close_reason> pending_close;
  State state = State::idle;
  CloseInfo info;
  std::uint64_t bytes_sent = 0;

  void start();
  void on_resolve(error_code ec, const tcp::resolver::results_type& results);
  void on_connect(error_code ec);
  void on_handshake(error_code ec);
  void do_read();
  void on_read(error_code ec, std::size_t bytes);
  bool send(Outgoing message);
  void do_write();
  void on_write(error_code ec, std::size_t bytes);
  void close(websocket::close_reason reason);
  void do_close();
  void drop();
  void finish(error_code ec);
};

void Connection::Impl::start() {
  if (state != State::idle) return;
  state = State::connecting;
  error_code parse_error;
  const asio::ip::address address = asio::ip::make_address(options.endpoint.host, parse_error);
  if (!parse_error) {
    // A literal address needs no resolver round trip (thousands of loadgen connections).
    const auto port = static_cast<unsigned short>(std::stoul(options.endpoint.port));
    beast::get_lowest_layer(ws).expires_after(options.handshake_timeout);
    beast::get_lowest_layer(ws).async_connect(
        tcp::endpoint(address, port),
        beast::bind_front_handler(&Impl::on_connect, shared_from_this()));
    return;
  }
  resolver.async_resolve(options.endpoint.host, options.endpoint.port,
                         beast::bind_front_handler(&Impl::on_resolve, shared_from_this()));
}

void Connection::Impl::on_resolve(error_code ec, const tcp::resolver::results_type& results) {
  if (ec) return finish(ec);
  if (state != State::connecting) return;
  beast::get_lowest_layer(ws).expires_after(options.handshake_timeout);
  beast::get_lowest_layer(ws).async_connect(
      results, [self = shared_from_this()](error_code connect_ec, const tcp::endpoint&) {
        self->on_connect(connect_ec);
      });
}

void Connection::Impl::on_connect(error_code ec) {
  if (ec) return finish(ec);
  if (state != State::connecting) return;
  beast::tcp_stream& stream = beast::get_lowest_layer(ws);
  stream.expires_never();  // the websocket layer's own timeout takes over from here
  error_code ignored;
  stream.socket().set_option(tcp::no_delay(true), ignored);  // latency is measured per frame
  websocket::stream_base::timeout timeouts{};
  timeouts.handshake_timeout = options.handshake_timeout;
  timeouts.idle_timeout = websocket::stream_base::none();
  timeouts.keep_alive_pings = false;
  ws.set_option(timeouts);
  ws.set_option(websocket::stream_base::decorator(
      [headers = options.headers](websocket::request_type& request) {
        request.set(beast::http::field::user_agent, "pdr-wsclient");
        for (const auto& [name, value] : headers) request.set(name, value);
      }));
  ws.read_message_max(options.max_message_bytes);
  ws.auto_fragment(false);
  ws.async_handshake(upgrade_response, options.endpoint.host + ":" + options.endpoint.port,
                     options.endpoint.target,
                     beast::bind_front_handler(&Impl::on_handshake, shared_from_this()));
}

void Connection::Impl::on_handshake(error_code ec) {
  if (ec) {
    // Only a refusal carries a status: when no response came (a timeout, a reset), Beast's
    // preset 500 is not the server's answer.
    if (ec == websocket::error::upgrade_declined) {
      info.http_status = upgrade_response.result_int();
      info.http_body = upgrade_response.body();
    }
    return finish(ec);
  }
  if (state != State::connecting) return;
  state = State::open;
  do_read();
  if (events.on_open) events.on_open();
}

void Connection::Impl::do_read() {
  ws.async_read(read_buffer, beast::bind_front_handler(&Impl::on_read, shared_from_this()));
}

void Connection::Impl::on_read(error_code ec, std::size_t bytes) {
  if (ec) {
    // The peer's close frame counts even when the close handshake then fails (the server may
    // reset the socket before our echo arrives, so the read ends with a reset, not `closed`).
    if (ws.reason().code != websocket::close_code::none) {
      info.close_code = static_cast<std::uint16_t>(ws.reason().code);
      info.close_reason.assign(ws.reason().reason.data(), ws.reason().reason.size());
    }
    return finish(ec);
  }
  if (state == State::closed) return;
  const auto data = read_buffer.cdata();
  const std::string_view payload(static_cast<const char*>(data.data()), data.size());
  if (events.on_message) events.on_message(payload, ws.got_binary());
  read_buffer.consume(bytes);
  if (state != State::closed) do_read();
}

bool Connection::Impl::send(Outgoing message) {
  if (state != State::open || queue.size() >= options.max_queued_writes) return false;
  queue.push_back(std::move(message));
  if (queue.size() == 1) do_write();
  return true;
}

void Connection::Impl::do_write() {
  ws.binary(queue.front().binary);
  ws.async_write(asio::buffer(*queue.front().payload),
                 beast::bind_front_handler(&Impl::on_write, shared_from_this()));
}

void Connection::Impl::on_write(error_code ec, std::size_t bytes) {
  if (ec) return finish(ec);
  if (state == State::closed) return;
  bytes_sent += bytes;
  queue.pop_front();
  if (!queue.empty()) return do_write();
  if (pending_close) do_close();
}

void Connection::Impl::close(websocket::close_reason reason) {
  if (state == State::connecting || state == State::idle) return drop();
  if (state != State::open) return;
  state = State::closing;
  pending_close = std::move(reason);
  if (queue.empty()) do_close();  // otherwise on_write closes once the queue drains
}

void Connection::Impl::do_close() {
  ws.async_close(*pending_close, [self = shared_from_this()](error_code ec) {
    if (ec) return self->finish(ec);
    self->info.closed_by_us = true;  // the read loop reports the end when the echo arrives
  });
}

void Connection::Impl::drop() {
  if (state == State::closed) return;
  if (!info.error) info.error = asio::error::operation_aborted;
  if (state == State::idle) return finish(info.error);
  resolver.cancel();
  error_code ignored;
  beast::get_lowest_layer(ws).socket().close(ignored);  // pending operations end with errors
}

void Connection::Impl::finish(error_code ec) {
  if (state == State::closed) return;
  state = State::closed;
  if (!info.error) info.error = ec;
  queue.clear();
  error_code ignored;
  beast::get_lowest_layer(ws).socket().close(ignored);
  if (events.on_closed) events.on_closed(info);
}

Connection::Connection(asio::io_context& io, ConnectOptions options, Events events)
    : Connection(asio::make_strand(io), std::move(options), std::move(events)) {}

Connection::Connection(asio::any_io_executor executor, ConnectOptions options, Events events)
    : impl_(std::make_shared<Impl>(std::move(executor), std::move(options), std::move(events))) {}

Connection::~Connection() {
  if (!impl_) return;
  impl_->events = {};  // the owner is going away: no handler may reach it any more
  impl_->drop();
}

Connection::Connection(Connection&&) noexcept = default;
Connection& Connection::operator=(Connection&&) noexcept = default;

void Connection::start() { impl_->start(); }

bool Connection::send(std::shared_ptr<const std::string> payload, bool binary) {
  return impl_->send({std::move(payload), binary});
}

bool Connection::send(std::string payload, bool binary) {
  return send(std::make_shared<const std::string>(std::move(payload)), binary);
}

void Connection::close(std::uint16_t code, std::string reason) {
  websocket::close_reason close_reason(code);
  // A close frame holds at most 123 bytes of reason.
  close_reason.reason.assign(reason.data(), std::min(reason.size(), close_reason.reason.max_size()));
  impl_->close(close_reason);
}

void Connection::drop() { impl_->drop(); }
bool Connection::is_open() const { return impl_->state == State::open; }
std::size_t Connection::queued_writes() const { return impl_->queue.size(); }
std::uint64_t Connection::bytes_sent() const { return impl_->bytes_sent; }
asio::any_io_executor Connection::executor() const { return impl_->executor; }

}  // namespace pdr::wsclient
