// One asynchronous WebSocket client connection on a caller-owned io_context.
//
// Lifecycle: start() resolves, connects and upgrades; then the connection reads until it is
// closed, handing each message to Events::on_message. send() queues a message; one write is in
// flight at a time and the queue is bounded (send() refuses when it is full, so a slow server
// shows up as backpressure, not as growth). Events::on_closed is called exactly once, whatever
// ended the connection (failed connect or upgrade, peer close, error, drop()).
//
// Thread safety: each connection runs on its own strand of the io_context, or on the executor
// it was given (whose handlers the caller keeps serial: an io_context run by one thread, or a
// strand shared by several connections). Call start(), send(), close() and drop() on that
// executor: from the connection's own handlers, from work bound to executor(), or from the only
// thread running the io_context. The handlers in Events run on it. Beast stays out of this
// header: only src/ includes it.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <boost/asio/any_io_executor.hpp>
#include <boost/system/error_code.hpp>

#include "pdr/wsclient/url.h"

namespace boost::asio {
class io_context;
}

namespace pdr::wsclient {

using error_code = boost::system::error_code;

/// How a connection ended. `error` is the first failure seen: websocket::error::closed
/// (boost::beast) for a close frame from the server, then close_code/close_reason say what it
/// sent; operation_aborted after drop(); a timeout or a socket error otherwise.
struct CloseInfo {
  error_code error;
  std::uint16_t close_code = 0;   ///< WebSocket close code from the server (0 = none)
  std::string close_reason;       ///< its reason text
  unsigned http_status = 0;       ///< status of a refused upgrade (e.g. 401), else 0
  std::string http_body;          ///< body of that refusal
  bool closed_by_us = false;      ///< close() ran and the close handshake completed
};

struct ConnectOptions {
  Endpoint endpoint;
  std::vector<std::pair<std::string, std::string>> headers;  ///< extra upgrade-request fields
  std::chrono::milliseconds handshake_timeout{10'000};  ///< TCP connect + upgrade, ms
  std::size_t max_message_bytes = std::size_t{16} << 20;  ///< larger incoming messages fail
  std::size_t max_queued_writes = 4096;  ///< send() refuses beyond this many pending messages
};

struct Events {
  std::function<void()> on_open;  ///< upgrade done; sending may start
  /// One complete message; the view is valid only during the call.
  std::function<void(std::string_view payload, bool binary)> on_message;
  std::function<void(const CloseInfo&)> on_closed;  ///< exactly once
};

class Connection {
 public:
  /// The connection gets a new strand on `io`. Nothing happens until start().
  Connection(boost::asio::io_context& io, ConnectOptions options, Events events);
  /// The connection runs on `executor` as it is: no strand of its own (a load generator puts
  /// thousands of connections on one single-threaded io_context, where a strand each is pure
  /// overhead).
  Connection(boost::asio::any_io_executor executor, ConnectOptions options, Events events);
  /// Drops the socket if still open. Handlers already queued still run on the io_context, so
  /// whatever Events refers to must outlive the io_context's run (or the io_context itself).
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  Connection(Connection&&) noexcept;
  Connection& operator=(Connection&&) noexcept;

  void start();
  /// Queues one message (text unless `binary`). False, and nothing queued, when the connection
  /// is not open or max_queued_writes messages already wait.
  bool send(std::shared_ptr<const std::string> payload, bool binary);
  bool send(std::string payload, bool binary);
  /// Starts the close handshake once queued messages are written; on_closed follows.
  void close(std::uint16_t code = 1000, std::string reason = {});
  /// Closes the TCP socket at once, without a close frame: a dropped link, as far as the
  /// server can tell.
  void drop();

  bool is_open() const;              ///< upgraded and not closing
  std::size_t queued_writes() const; ///< messages waiting, including the one in flight
  std::uint64_t bytes_sent() const;  ///< payload bytes of completed writes
  boost::asio::any_io_executor executor() const;  ///< the connection's strand or executor

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace pdr::wsclient
