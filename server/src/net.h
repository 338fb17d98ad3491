// Internal to pdr::server: Boost.Asio/Beast declarations and the shared server context.
// Beast and Asio are compiled once (beast_impl.cpp, BOOST_*_SEPARATE_COMPILATION), and no
// public header includes this file.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "pdr/server/auth.h"
#include "pdr/server/config.h"
#include "pdr/server/metrics.h"
#include "pdr/server/session_store.h"
#include "pdr/storage/store.h"

namespace pdr::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using error_code = boost::system::error_code;
using Strand = asio::strand<asio::io_context::executor_type>;

class SessionRegistry;
class PushRegistry;

inline std::chrono::milliseconds to_duration(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

/// Something that can be told to shut down (open WebSocket connections).
class Closable {
 public:
  virtual ~Closable() = default;
  /// Thread-safe: posts onto the object's own strand.
  virtual void shutdown() = 0;
};

/// Weak references to every open WebSocket connection, for shutdown. Thread-safe.
class ConnectionSet {
 public:
  void insert(const std::shared_ptr<Closable>& connection) {
    std::lock_guard lock(mutex_);
    connections_.emplace(connection.get(), connection);
  }
  void erase(Closable* connection) {
    std::lock_guard lock(mutex_);
    connections_.erase(connection);
  }
  /// Shuts down every connection still alive (snapshot under the lock, calls outside it).
  void shutdown_all() {
    std::vector<std::weak_ptr<Closable>> snapshot;
    {
      std::lock_guard lock(mutex_);
      for (const auto& [key, weak] : connections_) snapshot.push_back(weak);
    }
    for (const auto& weak : snapshot) {
      if (auto connection = weak.lock()) connection->shutdown();
    }
  }
  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return connections_.size();
  }

 private:
  mutable std::mutex mutex_;
  std::unordered_map<Closable*, std::weak_ptr<Closable>> connections_;
};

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

/// Everything a connection or session needs from the server. Lives as long as the io_contexts.
/// One io_context per network thread: a connection and the session it opens share one, so a
/// frame goes socket -> estimator -> socket on one thread without waking another (a shared
/// io_context run by two threads woke the idle one for most posts: futex and epoll_ctl calls,
/// which cost a microsecond or more each on this VM).
struct ServerContext {
  asio::io_context& io;  ///< the control context (acceptor, signals, server timers); io_pool[0]
  const std::vector<std::unique_ptr<PoolContext>>& io_pool;  ///< one per thread
  const ServerConfig& config;
  Metrics& metrics;
  SessionStore& store;
  SessionRegistry& registry;
  ConnectionSet& connections;
  const Authenticator& auth;
  storage::Store* database;          ///< null without a data dir (REST answers 503)
  asio::thread_pool& blocking_pool;  ///< database reads, REST handlers, session restores
  std::atomic<bool> stopping{false};
  std::atomic<std::int64_t> storage_queue_peak{0};  ///< records, sampled once a second
  PushRegistry* pushes = nullptr;  ///< Sensor Logger push feeds (set by the server)
  std::atomic<std::size_t> next_io_index{0};

  /// The io_context for a new connection or a session that has none: round robin.
  asio::io_context& next_io() { return *io_pool[next_io_index.fetch_add(1, std::memory_order_relaxed) % io_pool.size()]; }
};

}  // namespace pdr::server
