#include "net/ws_connection.h"

#include "pdr/proto/json_codec.h"

namespace pdr::server {

WsConnection::WsConnection(beast::tcp_stream&& stream, ServerContext& context)
    : context_(context), ws_(std::move(stream)) {}

WsConnection::~WsConnection() {
  add(context_.metrics.write_queue_messages, -static_cast<std::int64_t>(queue_.size()));
}

void WsConnection::accept(http::request<http::string_body> request) {
  const ServerConfig& config = context_.config;
  ws_.next_layer().set_owner(shared_from_this());
  // The WebSocket layer owns timeouts from here: handshake, then idle with keep-alive pings.
  beast::get_lowest_layer(ws_).expires_never();
  websocket::stream_base::timeout timeout{};
  timeout.handshake_timeout = to_duration(config.handshake_timeout_s);
  timeout.idle_timeout = to_duration(config.idle_timeout_s);
  timeout.keep_alive_pings = true;
  ws_.set_option(timeout);
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& response) { response.set(http::field::server, "pdr-server"); }));
  // No limit inside Beast: it would fail the connection at once (close frame, then the socket
  // closed with the peer's data unread, a TCP reset that can destroy the close frame before
  // the peer reads it, and the acks still on their way). do_read enforces max_frame_bytes.
  ws_.read_message_max(0);
  ws_.async_accept(request, beast::bind_front_handler(&WsConnection::on_accept, shared_from_this()));
}

void WsConnection::on_accept(error_code ec) {
  if (ec) {
    finish();
    return;
  }
  open_ = true;
  on_open();
  if (close_requested_) do_write();  // closed by on_open or before the upgrade finished
  maybe_read();
}

void WsConnection::maybe_read() {
  if (!open_ || reading_ || oversized_ || close_requested_ || finished_ || !want_read()) return;
  do_read();
}

// Reads a piece of the current message, never more than one byte beyond the frame limit, so
// an oversized message costs max_frame_bytes of memory at most.
void WsConnection::do_read() {
  reading_ = true;
  const std::size_t limit = config().max_frame_bytes + 1 - read_buffer_.size();
  ws_.async_read_some(read_buffer_, limit,
                      beast::bind_front_handler(&WsConnection::on_read, shared_from_this()));
}

void WsConnection::on_read(error_code ec, std::size_t) {
  reading_ = false;
  if (ec) {
    // closed (peer's close frame), eof, timeout, reset: all end here.
    finish();
    return;
  }
  if (read_buffer_.size() > config().max_frame_bytes) {
    oversized_ = true;
    read_buffer_.consume(read_buffer_.size());
    if (!close_requested_) on_oversized();
    return;
  }
  if (!ws_.is_message_done()) {
    maybe_read();  // the rest of this message
    return;
  }
  const auto data = read_buffer_.cdata();
  const std::string_view payload(static_cast<const char*>(data.data()), data.size());
  if (!close_requested_) on_message(payload, ws_.got_binary());
  read_buffer_.consume(read_buffer_.size());
  maybe_read();
}

void WsConnection::send(std::shared_ptr<const std::string> text) {
  if (!open_ || finished_ || close_requested_) return;
  queue_.push_back({std::move(text), 0});
  add(context_.metrics.write_queue_messages, 1);
  do_write();
}

void WsConnection::send_ack(std::uint32_t seq) {
  if (!open_ || finished_ || close_requested_) return;
  // Merge into an ack queued last, never into one behind other messages: every estimate of
  // frame N stays ahead of the ack that covers N.
  if (!queue_.empty() && !queue_.back().text && !(writing_ && queue_.size() == 1)) {
    queue_.back().ack_seq = std::max(queue_.back().ack_seq, seq);
    return;
  }
  queue_.push_back({nullptr, seq});
  add(context_.metrics.write_queue_messages, 1);
  context_.metrics.count_sent(SentType::ack);
  do_write();
}

void WsConnection::send_fatal(proto::ErrorCode code, std::string_view message, std::uint32_t seq) {
  context_.metrics.count_error(code);
  context_.metrics.count_sent(SentType::error);
  send(std::make_shared<const std::string>(proto::encode_error(code, message, seq)));
  close(proto::close_code_for(code), proto::to_string(code));
}

void WsConnection::close(std::uint16_t code, std::string_view reason) {
  if (close_requested_ || finished_) return;
  close_requested_ = true;
  close_code_ = code;
  close_reason_ = std::string(reason.substr(0, 120));  // a close frame's reason is <= 123 bytes
  if (!open_) return;  // the upgrade is still running: on_accept will see close_requested_
  if (!writing_) do_write();
}

void WsConnection::drop() {
  if (finished_) return;
  error_code ignored;
  beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ignored);
  beast::get_lowest_layer(ws_).close();  // pending operations complete with operation_aborted
}

void WsConnection::clear_queue() {
  const std::size_t keep = writing_ ? 1 : 0;  // the buffer of the write in flight must live on
  if (queue_.size() <= keep) return;
  add(context_.metrics.write_queue_messages, -static_cast<std::int64_t>(queue_.size() - keep));
  queue_.resize(keep);
}

void WsConnection::do_write() {
  if (writing_ || finished_ || !open_) return;
  if (queue_.empty()) {
    ws_.next_layer().uncork();  // what the queue held leaves in one send
    if (close_requested_ && !close_started_) do_close();
    return;
  }
  writing_ = true;
  ws_.next_layer().cork();
  Outgoing& next = queue_.front();
  const std::string* text = next.text.get();
  if (text == nullptr) {
    ack_text_.clear();  // keeps its capacity: acks are the most frequent message
    proto::append_ack(ack_text_, next.ack_seq);
    text = &ack_text_;
  }
  ws_.text(true);
  ws_.async_write(asio::buffer(*text),
                  beast::bind_front_handler(&WsConnection::on_write, shared_from_this()));
}

void WsConnection::on_write(error_code ec, std::size_t) {
  writing_ = false;
  if (!queue_.empty()) {
    queue_.pop_front();
    add(context_.metrics.write_queue_messages, -1);
  }
  if (ec) {
    finish();
    return;
  }
  do_write();
  maybe_read();  // a shorter queue may lift backpressure
}

void WsConnection::do_close() {
  close_started_ = true;
  ws_.async_close(websocket::close_reason(static_cast<websocket::close_code>(close_code_), close_reason_),
                  beast::bind_front_handler(&WsConnection::on_close, shared_from_this()));
}

void WsConnection::on_close(error_code) {
  // Either way the connection is over; a read still in flight completes with an error.
  finish();
  drop();
}

void WsConnection::finish() {
  if (finished_) return;
  finished_ = true;
  on_closed();
}

}  // namespace pdr::server
