// Internal to pdr::server: a live subscriber's WebSocket (`/v1/sessions/{id}/live`). Read-only:
// its messages are read (so that pings and close frames are seen) and ignored. A subscriber
// whose write queue reaches max_write_queue is dropped with subscriber_too_slow: a slow app must
// never make the server buffer without bound.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>

#include "stream/session.h"
#include "net/ws_connection.h"

namespace pdr::server {

class LiveConnection final : public WsConnection, public Subscriber {
 public:
  LiveConnection(beast::tcp_stream&& stream, ServerContext& context, std::shared_ptr<Session> session);

  void deliver_live(std::shared_ptr<const std::string> message) override;
  void close_live(std::uint16_t code, std::shared_ptr<const std::string> last) override;
  void shutdown() override;

 private:
  void on_open() override;
  void on_message(std::string_view, bool) override {}
  void on_closed() override;
  bool want_read() const override { return true; }

  void drop_too_slow();
  std::shared_ptr<LiveConnection> self();

  std::shared_ptr<Session> session_;
  std::uint64_t subscriber_id_;
  asio::steady_timer drop_timer_;  ///< hard deadline for the goodbye of a dropped subscriber
  bool opened_ = false;
};

}  // namespace pdr::server
