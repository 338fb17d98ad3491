// Internal to pdr::server: the context every connection and session shares (ServerContext), and
// the set of open WebSocket connections that shutdown closes.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "auth.h"
#include "metrics.h"
#include "net/asio.h"
#include "config.h"
#include "stream/session_store.h"
#include "pdr/storage/store.h"

namespace pdr::server {

class SessionRegistry;
class PushRegistry;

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
