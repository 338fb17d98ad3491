#include "stream/live_connection.h"

#include <atomic>

#include "pdr/proto/json_codec.h"

namespace pdr::server {

namespace {

std::uint64_t next_subscriber_id() {
  static std::atomic<std::uint64_t> counter{0};
  return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

}  // namespace

LiveConnection::LiveConnection(beast::tcp_stream&& stream, ServerContext& context,
                               std::shared_ptr<Session> session)
    : WsConnection(std::move(stream), context),
      session_(std::move(session)),
      subscriber_id_(next_subscriber_id()),
      drop_timer_(executor()) {}

std::shared_ptr<LiveConnection> LiveConnection::self() {
  return std::static_pointer_cast<LiveConnection>(shared_from_this());
}

void LiveConnection::deliver_live(std::shared_ptr<const std::string> message) {
  post([self = self(), message = std::move(message)]() mutable {
    if (self->closing()) return;
    if (self->queued_messages() >= self->config().max_write_queue) {
      self->drop_too_slow();
      return;
    }
    self->send(std::move(message));
  });
}

void LiveConnection::close_live(std::uint16_t code, std::shared_ptr<const std::string> last) {
  post([self = self(), code, last = std::move(last)]() mutable {
    if (last) self->send(std::move(last));
    self->close(code, code == proto::close_code::normal ? "session ended" : "closed");
  });
}

void LiveConnection::shutdown() {
  post([self = self()] { self->close(proto::close_code::going_away, "server shutdown"); });
}

void LiveConnection::on_open() {
  opened_ = true;
  add(context().metrics.connections_live, 1);
  context().connections.insert(shared_from_this());
  if (context().stopping) {
    close(proto::close_code::going_away, "server shutdown");
    return;
  }
  session_->subscribe(std::static_pointer_cast<Subscriber>(self()), subscriber_id_);
}

// The queue is full: forget what it holds, say why, close. If the peer does not even read
// the close (its TCP window stays shut), the socket is dropped at the handshake deadline.
void LiveConnection::drop_too_slow() {
  clear_queue();
  send_fatal(proto::ErrorCode::subscriber_too_slow, "this subscriber does not read fast enough");
  drop_timer_.expires_after(to_duration(config().handshake_timeout_s));
  drop_timer_.async_wait([self = self()](error_code ec) {
    if (!ec) self->drop();
  });
}

void LiveConnection::on_closed() {
  drop_timer_.cancel();
  if (!opened_) return;
  add(context().metrics.connections_live, -1);
  context().connections.erase(this);
  session_->unsubscribe(subscriber_id_);
}

}  // namespace pdr::server
