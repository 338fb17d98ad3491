// Internal to pdr::server: one accepted WebSocket connection on its own strand, as in Beast's
// async server example: alive while an operation holds shared_from_this(); one read and one
// write in flight at most; a bounded write queue whose policy the derived class decides.
// Derived classes implement the hooks; every hook and protected member runs on the strand.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <string_view>

#include "net/corked_stream.h"
#include "server_context.h"
#include "pdr/proto/stream_messages.h"

namespace pdr::server {

class WsConnection : public Closable, public std::enable_shared_from_this<WsConnection> {
 public:
  WsConnection(beast::tcp_stream&& stream, ServerContext& context);
  ~WsConnection() override;
  WsConnection(const WsConnection&) = delete;
  WsConnection& operator=(const WsConnection&) = delete;

  /// Completes the upgrade of `request` (read by the HTTP session), then starts reading.
  void accept(http::request<http::string_body> request);

 protected:
  virtual void on_open() = 0;
  virtual void on_message(std::string_view payload, bool binary) = 0;
  /// Called exactly once, when the connection is finished (closed, failed or dropped).
  virtual void on_closed() = 0;
  /// Whether to read the next message now (false: backpressure, the socket is not read).
  virtual bool want_read() const = 0;
  /// A message longer than max_frame_bytes is arriving; nothing more is read. The override
  /// must close (code 1009); the close handshake then drains the rest of the message.
  virtual void on_oversized() { close(proto::close_code::too_big, "message too big"); }

  /// Queues a text message (no bound here: the derived class checks queued_messages()).
  void send(std::shared_ptr<const std::string> text);
  /// Queues an ack, merged with an ack queued last (acks are cumulative).
  void send_ack(std::uint32_t seq);
  /// Sends a fatal error message, counts it, then closes with its close code.
  void send_fatal(proto::ErrorCode code, std::string_view message, std::uint32_t seq = 0);
  /// Closes with `code` once the queued messages are written. The first close wins.
  void close(std::uint16_t code, std::string_view reason);
  /// Drops the socket at once (queued messages are lost): for peers that stopped reading.
  void drop();
  /// Empties the queue except the write in flight (for dropping a slow subscriber).
  void clear_queue();
  /// Starts a read if none is in flight, the connection is open and want_read() agrees.
  void maybe_read();
  /// Runs `handler` on this connection's strand (thread-safe).
  template <class Handler>
  void post(Handler&& handler) {
    asio::post(ws_.get_executor(), std::forward<Handler>(handler));
  }

  std::size_t queued_messages() const { return queue_.size(); }
  bool closing() const { return close_requested_ || finished_; }
  bool finished() const { return finished_; }
  ServerContext& context() { return context_; }
  const ServerConfig& config() const { return context_.config; }
  asio::any_io_executor executor() { return ws_.get_executor(); }
  /// The peer's IP address as text ("" once the socket is gone).
  std::string peer_address() const { return remote_address(ws_.next_layer().next_layer().socket()); }

 private:
  struct Outgoing {
    std::shared_ptr<const std::string> text;  ///< null for an ack entry
    std::uint32_t ack_seq = 0;
  };

  void on_accept(error_code ec);
  void do_read();
  void on_read(error_code ec, std::size_t bytes);
  void do_write();
  void on_write(error_code ec, std::size_t bytes);
  void do_close();
  void on_close(error_code ec);
  void finish();

  ServerContext& context_;
  websocket::stream<CorkedStream> ws_;  ///< writes of one turn leave in one send
  beast::flat_buffer read_buffer_;
  std::deque<Outgoing> queue_;
  std::string ack_text_;  ///< the ack being written (kept alive during the write)
  bool open_ = false;
  bool reading_ = false;
  bool oversized_ = false;  ///< a message beyond max_frame_bytes: reading stopped for good
  bool writing_ = false;
  bool close_requested_ = false;
  bool close_started_ = false;
  bool finished_ = false;
  std::uint16_t close_code_ = 0;
  std::string close_reason_;
};

}  // namespace pdr::server
