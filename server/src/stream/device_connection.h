// Internal to pdr::server: a device's WebSocket (`/v1/stream`). Waits for the hello (with a
// deadline), attaches to a new or resumed session, decodes sample frames on its own strand and
// hands them to the session. Backpressure: it stops reading while the session has
// max_queued_frames of its frames queued or its write queue holds max_write_queue messages.
// Ack interval (hello `ack_interval_ms`, docs/protocol.md section 2): passed to the session,
// which holds estimates and acks and delivers them together at most once per interval; this
// connection writes each delivery in one turn, so it leaves in one send.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "pdr/proto/stream_messages.h"
#include "stream/session.h"
#include "net/ws_connection.h"

namespace pdr::server {

class DeviceConnection final : public WsConnection, public DeviceLink {
 public:
  DeviceConnection(beast::tcp_stream&& stream, ServerContext& context);

  void deliver(Delivery delivery) override;
  void shutdown() override;

 private:
  enum class State { awaiting_hello, attaching, attached };

  void on_open() override;
  void on_message(std::string_view payload, bool binary) override;
  void on_closed() override;
  bool want_read() const override;
  void on_oversized() override;

  void on_hello_timeout(error_code ec);
  void handle_first_message(std::string_view payload, bool binary);
  void refuse(const proto::Hello& hello, proto::ErrorCode code, std::string_view message);
  void handle_hello(const proto::Hello& hello);
  std::shared_ptr<Session> find_or_create(const proto::Hello& hello);
  void attach_to(std::shared_ptr<Session> session, bool resumed);
  void handle_frame(std::string_view payload, bool binary);
  void fail_frame(proto::ErrorCode code, std::string_view message, std::uint32_t seq = 0);
  void close_after_acks(std::shared_ptr<const std::string> error, std::uint16_t code,
                        std::string_view reason);
  void on_delivery(Delivery& delivery);
  std::shared_ptr<DeviceConnection> self();
  void hold_while_paused();

  asio::steady_timer hello_timer_;
  std::uint32_t ack_interval_ms_ = 0;  ///< from the hello; 0: an ack per commit
  std::size_t held_messages_ = 0;      ///< estimates the session holds for this connection
  State state_ = State::awaiting_hello;
  std::shared_ptr<Session> session_;
  std::uint64_t epoch_ = 0;
  std::size_t queued_frames_ = 0;  ///< posted to the session, not yet consumed
  std::uint32_t unacked_frames_ = 0;  ///< the session's applied but uncommitted frames
  bool paused_ = false;            ///< for counting backpressure pauses once per pause
  bool failing_ = false;           ///< bad input: waiting for the session to flush, then close
  bool opened_ = false;            ///< the upgrade completed
  /// While reads are paused (backpressure) no operation holds this connection: it holds
  /// itself, until a delivery from its session (there always is one: an ack or a close)
  /// lets reading resume. Without it the socket would close with frames unread (a reset).
  std::shared_ptr<DeviceConnection> paused_hold_;
};

}  // namespace pdr::server
