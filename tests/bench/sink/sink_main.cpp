// pdr-bench-sink: the floor that the transport sets under pdr-server. It accepts the connection
// and upgrade pdr-loadgen makes on any path, answers the hello with a welcome, then for every
// sample frame writes one small ack naming its sequence number, and answers `end` with `ended`
// and a close. Nothing is decoded beyond the sequence number: no estimator, no storage. One
// thread, one io_context, TCP_NODELAY, like pdr-server's network threads.
//   pdr-bench-sink [--listen 127.0.0.1:0]      prints "listening on 127.0.0.1:PORT"
#include <charconv>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "pdr/proto/json_codec.h"

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using error_code = boost::system::error_code;

// The sequence number of a sample frame: binary header bytes 8..11 (little-endian), or the
// number after "seq": in a JSON frame. 0 when there is none.
std::uint32_t frame_seq(std::string_view payload, bool binary) {
  if (binary) {
    if (payload.size() < 12) return 0;
    const auto* b = reinterpret_cast<const unsigned char*>(payload.data()) + 8;
    return std::uint32_t{b[0]} | std::uint32_t{b[1]} << 8 | std::uint32_t{b[2]} << 16 |
           std::uint32_t{b[3]} << 24;
  }
  constexpr std::string_view kKey = "\"seq\":";
  const std::size_t at = payload.find(kKey);
  if (at == std::string_view::npos) return 0;
  std::uint32_t seq = 0;
  const char* first = payload.data() + at + kKey.size();
  std::from_chars(first, payload.data() + payload.size(), seq);
  return seq;
}

class SinkConnection : public std::enable_shared_from_this<SinkConnection> {
 public:
  explicit SinkConnection(tcp::socket&& socket) : ws_(std::move(socket)) {}

  void start() {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.async_accept(beast::bind_front_handler(&SinkConnection::on_accept, shared_from_this()));
  }

 private:
  void on_accept(error_code ec) {
    if (!ec) do_read();
  }

  void do_read() {
    ws_.async_read(buffer_, beast::bind_front_handler(&SinkConnection::on_read, shared_from_this()));
  }

  void on_read(error_code ec, std::size_t) {
    if (ec) return;  // closed or failed: the connection ends with its last handler
    const auto data = buffer_.cdata();
    const std::string_view payload(static_cast<const char*>(data.data()), data.size());
    handle(payload, ws_.got_binary());
    buffer_.consume(buffer_.size());
    if (!ending_) do_read();
  }

  void handle(std::string_view payload, bool binary) {
    if (!welcomed_) {
      welcomed_ = true;
      pdr::proto::Welcome welcome;
      welcome.session_id = "sink";
      welcome.device_id = "sink";
      welcome.sample_rate_hz = 100;
      return queue_text(pdr::proto::encode_welcome(welcome));
    }
    if (!binary && payload.find("\"type\":\"end\"") != std::string_view::npos) {
      ending_ = true;
      pdr::proto::EndedMessage ended;
      ended.session_id = "sink";
      ended.last_seq = acked_seq_;
      return queue_text(pdr::proto::encode_ended(ended));
    }
    const std::uint32_t seq = frame_seq(payload, binary);
    if (seq == 0) return;
    // Acks are cumulative: one waiting behind a write in flight is replaced, never queued.
    pending_ack_ = seq;
    maybe_write();
  }

  void queue_text(std::string text) {
    other_ = std::move(text);
    maybe_write();
  }

  void maybe_write() {
    if (writing_) return;
    if (!other_.empty()) {
      out_ = std::move(other_);
      other_.clear();
    } else if (pending_ack_ != 0) {
      out_.clear();
      pdr::proto::append_ack(out_, pending_ack_);
      acked_seq_ = pending_ack_;
      pending_ack_ = 0;
    } else {
      if (ending_ && !closing_) {
        closing_ = true;
        ws_.async_close(websocket::close_code::normal,
                        [self = shared_from_this()](error_code) {});
      }
      return;
    }
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(out_),
                    beast::bind_front_handler(&SinkConnection::on_write, shared_from_this()));
  }

  void on_write(error_code ec, std::size_t) {
    writing_ = false;
    if (!ec) maybe_write();
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::string out_;    // the message being written
  std::string other_;  // a welcome or ended waiting
  std::uint32_t pending_ack_ = 0;
  std::uint32_t acked_seq_ = 0;
  bool welcomed_ = false;
  bool writing_ = false;
  bool ending_ = false;
  bool closing_ = false;
};

void do_accept(tcp::acceptor& acceptor) {
  acceptor.async_accept([&acceptor](error_code ec, tcp::socket socket) {
    if (!ec) {
      error_code ignored;
      socket.set_option(tcp::no_delay(true), ignored);
      std::make_shared<SinkConnection>(std::move(socket))->start();
    }
    do_accept(acceptor);
  });
}

}  // namespace

int main(int argc, char** argv) {
  std::string listen = "127.0.0.1:0";
  if (argc == 3 && std::strcmp(argv[1], "--listen") == 0) listen = argv[2];
  else if (argc != 1) {
    std::cerr << "usage: pdr-bench-sink [--listen HOST:PORT]\n";
    return 2;
  }
  const std::size_t colon = listen.rfind(':');
  if (colon == std::string::npos) {
    std::cerr << "pdr-bench-sink: --listen HOST:PORT\n";
    return 2;
  }
  try {
    asio::io_context io(1);
    const tcp::endpoint endpoint(asio::ip::make_address(listen.substr(0, colon)),
                                 static_cast<unsigned short>(std::stoi(listen.substr(colon + 1))));
    tcp::acceptor acceptor(io, endpoint);
    acceptor.listen(asio::socket_base::max_listen_connections);
    std::cout << "listening on " << acceptor.local_endpoint().address().to_string() << ':'
              << acceptor.local_endpoint().port() << std::endl;
    asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&io](error_code, int) { io.stop(); });
    do_accept(acceptor);
    io.run();
  } catch (const std::exception& e) {
    std::cerr << "pdr-bench-sink: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
