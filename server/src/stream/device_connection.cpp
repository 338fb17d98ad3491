#include "stream/device_connection.h"

#include <atomic>

#include "log.h"
#include "pdr/proto/binary_frame.h"
#include "pdr/proto/json_codec.h"
#include "stream/session_registry.h"

namespace pdr::server {

namespace {



// Codes a refused first message keeps; any other decode error of it is reported as bad_hello.
bool is_hello_error(proto::ErrorCode code) {
  using proto::ErrorCode;
  return code == ErrorCode::bad_hello || code == ErrorCode::malformed_json ||
         code == ErrorCode::unsupported_protocol ||
         code == ErrorCode::unsupported_placement || code == ErrorCode::unsupported_units ||
         code == ErrorCode::bad_sample_rate;
}

}  // namespace

DeviceConnection::DeviceConnection(beast::tcp_stream&& stream, ServerContext& context)
    : WsConnection(std::move(stream), context), hello_timer_(executor()) {}

std::shared_ptr<DeviceConnection> DeviceConnection::self() {
  return std::static_pointer_cast<DeviceConnection>(shared_from_this());
}

void DeviceConnection::deliver(Delivery delivery) {
  post([self = self(), delivery = std::move(delivery)]() mutable { self->on_delivery(delivery); });
}

void DeviceConnection::shutdown() {
  post([self = self()] {
    // An attached connection is closed by its session, after the frames it already queued.
    if (self->state_ != State::attached) self->close(proto::close_code::going_away, "server shutdown");
  });
}

void DeviceConnection::on_open() {
  opened_ = true;
  add(context().metrics.connections_device, 1);
  context().connections.insert(shared_from_this());
  if (context().stopping) {
    close(proto::close_code::going_away, "server shutdown");
    return;
  }
  hello_timer_.expires_after(to_duration(context().config.handshake_timeout_s));
  hello_timer_.async_wait([self = self()](error_code ec) { self->on_hello_timeout(ec); });
}

void DeviceConnection::on_hello_timeout(error_code ec) {
  if (ec || state_ != State::awaiting_hello || closing()) return;
  send_fatal(proto::ErrorCode::handshake_timeout, "no hello within the handshake timeout");
}

bool DeviceConnection::want_read() const {
  if (state_ == State::attaching || failing_) return false;  // the welcome decides what comes next
  const ServerConfig& config = this->config();
  return queued_frames_ < config.max_queued_frames &&
         queued_messages() + held_messages_ < config.max_write_queue &&
         unacked_frames_ < config.max_unacked_frames;
}

void DeviceConnection::on_message(std::string_view payload, bool binary) {
  if (failing_) return;  // a read already in flight when the bad frame was found
  if (state_ == State::awaiting_hello) {
    handle_first_message(payload, binary);
  } else {
    handle_frame(payload, binary);
  }
  if (!want_read() && state_ == State::attached && !paused_) {
    paused_ = true;
    add(context().metrics.backpressure_pauses);
  }
  hold_while_paused();
}

void DeviceConnection::hold_while_paused() {
  if (!finished() && !closing() && !want_read()) {
    paused_hold_ = self();
  } else {
    paused_hold_.reset();
  }
}

void DeviceConnection::handle_first_message(std::string_view payload, bool binary) {
  if (binary) {
    send_fatal(proto::ErrorCode::hello_expected, "the first message must be a JSON hello");
    return;
  }
  proto::Result<proto::ClientMessage> message =
      proto::decode_client_text(payload, {context().config.max_samples_per_frame});
  if (!message) {
    const proto::Error& error = message.error();
    send_fatal(is_hello_error(error.code) ? error.code : proto::ErrorCode::bad_hello, error.message);
    return;
  }
  if (const auto* hello = std::get_if<proto::Hello>(&message.value())) {
    handle_hello(*hello);
  } else {
    send_fatal(proto::ErrorCode::hello_expected, "the first message must be a hello");
  }
}

// A hello that opens no session: logged (an operator sees who was turned away and why; the
// token never), counted and answered by send_fatal.
void DeviceConnection::refuse(const proto::Hello& hello, proto::ErrorCode code, std::string_view message) {
  log::Event(code == proto::ErrorCode::storage_unavailable ? log::Level::warn : log::Level::info, "session_refused")
      .field("device", hello.device_id)
      .field("session", hello.session_id.value_or(""))
      .field("address", peer_address())
      .field("code", proto::to_string(code))
      .field("reason", message);
  send_fatal(code, message);
}

void DeviceConnection::handle_hello(const proto::Hello& hello) {
  std::optional<Principal> principal;
  try {
    Authenticator::Attempt attempt = context().auth.authenticate_from(peer_address(), hello.token);
    if (attempt.retry_after.count() > 0) {
      // The wire keeps its code (a client stops on unauthorized either way); the text says why.
      refuse(hello, proto::ErrorCode::unauthorized,
             "too many invalid tokens from this address: refused for " +
                 std::to_string(attempt.retry_after.count()) + " s");
      return;
    }
    principal = std::move(attempt.principal);
  } catch (const std::exception&) {
    refuse(hello, proto::ErrorCode::storage_unavailable, "cannot check the token: the database is unavailable");
    return;
  }
  if (!principal || !principal->ingest) {
    refuse(hello, proto::ErrorCode::unauthorized, "the token is not valid for ingest");
    return;
  }
  if (principal->device_id && *principal->device_id != hello.device_id) {
    refuse(hello, proto::ErrorCode::device_mismatch, "the token belongs to another device_id");
    return;
  }
  if (const std::string refusal = context().store.write_error(); !refusal.empty()) {
    refuse(hello, proto::ErrorCode::storage_unavailable, "the database does not accept writes (" + refusal + ")");
    return;
  }
  if (context().stopping) {
    close(proto::close_code::going_away, "server shutdown");
    return;
  }
  ack_interval_ms_ = hello.ack_interval_ms.value_or(0);
  std::shared_ptr<Session> session = find_or_create(hello);
  if (session) {
    attach_to(std::move(session), hello.session_id.has_value());
    return;
  }
  if (closing() || !hello.session_id) return;  // find_or_create sent the error
  // Not in memory: the server restarted; rebuild it from storage off the network threads.
  state_ = State::attaching;
  restore_session(context(), io_context_of(executor()), hello, [self = self(), hello](std::shared_ptr<Session> restored,
                                                     std::optional<proto::Error> failure) {
    self->post([self, hello, restored = std::move(restored), failure = std::move(failure)]() mutable {
      if (self->finished() || self->closing()) return;
      if (failure) return self->refuse(hello, failure->code, failure->message);
      self->attach_to(std::move(restored), true);
    });
  });
}

void DeviceConnection::attach_to(std::shared_ptr<Session> session, bool resumed) {
  session_ = std::move(session);
  state_ = State::attaching;
  epoch_ = next_connection_epoch();
  session_->attach(std::static_pointer_cast<DeviceLink>(self()), epoch_, resumed, ack_interval_ms_);
}

std::shared_ptr<Session> DeviceConnection::find_or_create(const proto::Hello& hello) {
  if (!hello.session_id) {
    auto session = context().registry.create(context(), io_context_of(executor()), hello);
    if (!session) refuse(hello, proto::ErrorCode::too_many_sessions, "the server has the most sessions it allows");
    return session;
  }
  auto session = context().registry.find(*hello.session_id);
  if (!session) {
    if (context().database == nullptr) {
      refuse(hello, proto::ErrorCode::unknown_session, "no session with this id (ended or expired)");
    }
    return nullptr;  // with storage, handle_hello tries to restore it
  }
  if (session->device_id() != hello.device_id) {
    refuse(hello, proto::ErrorCode::device_mismatch, "the session belongs to another device_id");
    return nullptr;
  }
  return session;
}

void DeviceConnection::handle_frame(std::string_view payload, bool binary) {
  const proto::DecodeLimits limits{context().config.max_samples_per_frame};
  proto::SampleBatch batch;
  proto::Encoding encoding = proto::Encoding::binary;
  if (binary) {
    proto::Result<proto::SampleBatch> decoded = proto::decode_binary_frame(payload, limits);
    if (!decoded) {
      fail_frame(decoded.error().code, decoded.error().message);
      return;
    }
    batch = std::move(decoded).value();
  } else {
    proto::Result<proto::ClientMessage> decoded = proto::decode_client_text(payload, limits);
    if (!decoded) {
      fail_frame(decoded.error().code, decoded.error().message);
      return;
    }
    proto::ClientMessage& message = decoded.value();
    if (std::holds_alternative<proto::Hello>(message)) {
      fail_frame(proto::ErrorCode::unexpected_hello, "this connection already sent its hello");
      return;
    }
    if (std::holds_alternative<proto::EndMessage>(message)) {
      session_->end(epoch_);
      return;
    }
    batch = std::move(std::get<proto::SampleBatch>(message));
    encoding = proto::Encoding::json;
  }
  ++queued_frames_;
  add(context().metrics.queued_frames, 1);
  session_->submit(epoch_, std::move(batch), encoding);
}

// Bad input after the hello. The frames before it are already posted to the session: the
// error and the close go through the session too, so they follow those frames' acks.
void DeviceConnection::fail_frame(proto::ErrorCode code, std::string_view message, std::uint32_t seq) {
  context().metrics.count_error(code);
  context().metrics.count_sent(SentType::error);
  close_after_acks(std::make_shared<const std::string>(proto::encode_error(code, message, seq)),
                   proto::close_code_for(code), proto::to_string(code));
}

void DeviceConnection::close_after_acks(std::shared_ptr<const std::string> error, std::uint16_t code,
                                        std::string_view reason) {
  failing_ = true;
  Delivery closing;
  if (error) closing.messages.push_back(std::move(error));
  closing.close = std::pair<std::uint16_t, std::string>{code, std::string(reason)};
  session_->fail(epoch_, std::static_pointer_cast<DeviceLink>(self()), std::move(closing));
}

void DeviceConnection::on_oversized() {
  if (state_ != State::attached || failing_) {
    close(proto::close_code::too_big, "message too big");
    return;
  }
  close_after_acks(nullptr, proto::close_code::too_big, "message too big");
}

void DeviceConnection::on_delivery(Delivery& delivery) {
  if (finished()) return;
  if (delivery.attached && state_ == State::attaching) {
    state_ = State::attached;
  }
  for (auto& message : delivery.messages) send(std::move(message));
  if (delivery.ack_seq != 0) send_ack(delivery.ack_seq);
  queued_frames_ -= std::min(queued_frames_, delivery.frames_done);
  unacked_frames_ = delivery.unacked_frames;
  held_messages_ = delivery.held_messages;
  if (delivery.close) close(delivery.close->first, delivery.close->second);
  if (want_read()) paused_ = false;
  maybe_read();
  hold_while_paused();
}

void DeviceConnection::on_closed() {
  paused_hold_.reset();
  hello_timer_.cancel();
  if (!opened_) return;  // the upgrade failed: nothing was counted or registered
  add(context().metrics.connections_device, -1);
  context().connections.erase(this);
  if (session_) session_->detach(epoch_);
}

}  // namespace pdr::server
