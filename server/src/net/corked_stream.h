// Internal to pdr::server: the byte stream under a connection's WebSocket. While corked, what
// Beast writes is gathered in memory and leaves in one TCP send on uncork: a delivery's poses
// and its ack, or every message queued behind a slow socket, cost one system call instead of
// one each (the send is the largest single cost per frame on this machine:
// tests/bench/frame_cost.sh). Uncorked, writes go out at once (pings, pongs, close frames).
//
// Bounded: once kMaxBufferedBytes wait, a write's completion is held until the send in flight
// finishes, so the connection's own queue fills and its backpressure policy applies as before.
// Beast writes one frame at a time, so at most one completion is ever held.
//
// Thread safety: none; every call runs on the connection's strand, as Beast's operations do.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <utility>

#include <boost/asio/buffer.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/core/buffers_range.hpp>
#include <boost/beast/core/role.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/websocket/teardown.hpp>

namespace pdr::server {

class CorkedStream {
 public:
  using executor_type = boost::beast::tcp_stream::executor_type;
  using next_layer_type = boost::beast::tcp_stream;
  using error_code = boost::system::error_code;

  /// Past this many buffered bytes a write waits for the send in flight.
  static constexpr std::size_t kMaxBufferedBytes = 64 * 1024;

  explicit CorkedStream(boost::beast::tcp_stream&& stream) : next_(std::move(stream)) {}

  executor_type get_executor() noexcept { return next_.get_executor(); }
  next_layer_type& next_layer() noexcept { return next_; }
  const next_layer_type& next_layer() const noexcept { return next_; }

  /// The object whose lifetime the stream's own sends extend (the connection), like the
  /// handlers of Beast's operations do. Set once, before the first write.
  void set_owner(std::weak_ptr<void> owner) { owner_ = std::move(owner); }
  /// Gather writes from now on.
  void cork() { corked_ = true; }
  /// Send what was gathered (one system call), and pass later writes through.
  void uncork() {
    corked_ = false;
    start_send();
  }

  template <class MutableBuffers, class Token>
  auto async_read_some(const MutableBuffers& buffers, Token&& token) {
    return next_.async_read_some(buffers, std::forward<Token>(token));
  }

  template <class ConstBuffers, class Token>
  auto async_write_some(const ConstBuffers& buffers, Token&& token) {
    return boost::asio::async_initiate<Token, void(error_code, std::size_t)>(
        [this](auto handler, const ConstBuffers& data) { write(std::move(handler), data); }, token,
        buffers);
  }

  /// Runs `handler(error)` once everything buffered has been sent (or the send failed).
  template <class Handler>
  void async_flush(Handler&& handler) {
    if (!sending_ && (pending_.empty() || failed_)) {
      post_completion(std::forward<Handler>(handler), failed_);
      return;
    }
    corked_ = false;
    flushed_ = hold<false>(std::forward<Handler>(handler));
    start_send();
  }

 private:
  // A completion handler kept for later (Beast's are move-only, so not a std::function):
  // a write's takes (error, bytes), a flush's (error).
  struct Held {
    virtual ~Held() = default;
    virtual void complete(CorkedStream& stream, error_code ec) = 0;
  };
  template <class Handler, bool kWithBytes>
  struct HeldHandler final : Held {
    HeldHandler(Handler&& h, std::size_t n) : handler(std::move(h)), bytes(n) {}
    void complete(CorkedStream& stream, error_code ec) override {
      if constexpr (kWithBytes) {
        stream.post_completion(std::move(handler), ec, ec ? std::size_t{0} : bytes);
      } else {
        stream.post_completion(std::move(handler), ec);
      }
    }
    Handler handler;
    std::size_t bytes;
  };
  template <bool kWithBytes, class Handler>
  static std::unique_ptr<Held> hold(Handler&& handler, std::size_t bytes = 0) {
    return std::make_unique<HeldHandler<std::decay_t<Handler>, kWithBytes>>(
        std::forward<Handler>(handler), bytes);
  }

  template <class Handler, class ConstBuffers>
  void write(Handler handler, const ConstBuffers& data) {
    const std::size_t bytes = boost::asio::buffer_size(data);
    if (failed_) return post_completion(std::move(handler), failed_, std::size_t{0});
    // Appended piece by piece: a resize first would zero the bytes it then overwrites.
    for (const boost::asio::const_buffer piece : boost::beast::buffers_range_ref(data)) {
      pending_.append(static_cast<const char*>(piece.data()), piece.size());
    }
    if (pending_.size() > kMaxBufferedBytes) {
      // Enough gathered: it goes out now even while corked, and this write completes when a
      // send has finished (the connection's queue waits meanwhile).
      held_write_ = hold<true>(std::move(handler), bytes);
      start_send(true);
      return;
    }
    post_completion(std::move(handler), error_code{}, bytes);
    start_send();
  }

  template <class Handler, class... Args>
  void post_completion(Handler&& handler, Args... args) {
    boost::asio::post(get_executor(),
                      boost::beast::bind_front_handler(std::forward<Handler>(handler), args...));
  }

  /// Starts a send of what is gathered unless one is in flight or (unless `even_corked`) corked.
  void start_send(bool even_corked = false);
  void on_sent(error_code ec);

  boost::beast::tcp_stream next_;
  std::weak_ptr<void> owner_;
  std::string pending_;    ///< gathered, not yet handed to the socket
  std::string in_flight_;  ///< the bytes of the send in progress
  bool corked_ = false;
  bool sending_ = false;
  error_code failed_;  ///< the first failed send: every later write fails with it
  std::unique_ptr<Held> held_write_;  ///< a write past the bound, completed after the send
  std::unique_ptr<Held> flushed_;  ///< async_flush's handler
};

/// Beast's close handshake ends with a teardown: first send what is still gathered (the close
/// frame may be in the buffer), then shut the socket down as for a plain TCP stream.
template <class Handler>
void async_teardown(boost::beast::role_type role, CorkedStream& stream, Handler&& handler) {
  stream.async_flush([&stream, role, handler = std::forward<Handler>(handler)](
                         CorkedStream::error_code) mutable {
    boost::beast::websocket::async_teardown(role, stream.next_layer().socket(), std::move(handler));
  });
}

}  // namespace pdr::server
