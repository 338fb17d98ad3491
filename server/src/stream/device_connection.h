// Internal to pdr::server: a device's WebSocket (`/v1/stream`). Waits for the hello (with a
// deadline), attaches to a new or resumed session, decodes sample frames on its own strand and
// hands them to the session. Backpressure: it stops reading while the session has
// max_queued_frames of its frames queued or its write queue holds max_write_queue messages.
// Ack interval (hello `ack_interval_ms`, docs/protocol.md section 2): the session's estimates
// and acks are held and leave together, in one write, at most once per interval; errors,
// welcomes and closes go at once, after whatever was held.
#pragma once

#include <chrono>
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
  void hold(Delivery& delivery);
  void release_held();
  void on_ack_timer(error_code ec);
  std::shared_ptr<DeviceConnection> self();
  void hold_while_paused();

  asio::steady_timer hello_timer_;
  asio::steady_timer ack_timer_;     ///< the next release of held messages, when armed
  std::chrono::milliseconds ack_interval_{0};  ///< from the hello; 0: nothing is held
  std::chrono::steady_clock::time_point last_ack_at_{};  ///< when the last ack was queued
  std::vector<std::shared_ptr<const std::string>> held_;  ///< estimates waiting for their ack
  std::uint32_t held_ack_ = 0;       ///< the ack waiting (0: none)
  bool ack_timer_armed_ = false;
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
