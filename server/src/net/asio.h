// Internal to pdr::server: the Boost.Asio/Beast names every network file uses, and the pool's
// io_context. Beast and Asio are compiled once (net/beast_impl.cpp,
// BOOST_*_SEPARATE_COMPILATION), and no public header includes this file.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

namespace pdr::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using error_code = boost::system::error_code;
using Strand = asio::strand<asio::io_context::executor_type>;

/// The peer's IP address as text ("" when the socket has none): bad tokens are limited per
/// address, and the log names who was refused.
inline std::string remote_address(const tcp::socket& socket) {
  error_code ec;
  const tcp::endpoint peer = socket.remote_endpoint(ec);
  return ec ? std::string() : peer.address().to_string();
}

inline std::chrono::milliseconds to_duration(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

/// An io_context of the server's pool (one per thread, told it has one thread, so Asio skips
/// waking others). shut_down() runs before any of the pool is destroyed: a handler that one
/// context destroys may hold a strand of another (a connection holding its session), whose
/// service must still exist then.
class PoolContext : public asio::io_context {
 public:
  PoolContext() : asio::io_context(1) {}
  void shut_down() { shutdown(); }
};

/// The io_context an executor of ours belongs to (a connection's strand, a socket's executor).
inline asio::io_context& io_context_of(const asio::any_io_executor& executor) {
  return static_cast<asio::io_context&>(asio::query(executor, asio::execution::context));
}

}  // namespace pdr::server
