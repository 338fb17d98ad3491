// pdr-server as a library: WebSocket ingest, live estimators, live subscribers, /healthz and
// /metrics on one port (docs/protocol.md). No Boost header here: Beast is compiled once, inside.
//
// Threads: run() runs config.threads io_contexts, one thread each; a connection goes to one of
// them (round robin) and the session it opens lives there too; each connection and each
// session has its own strand. start(), run() and request_stop() may be called from any
// thread; request_stop() is also what SIGINT/SIGTERM do when start(handle_signals=true).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "config.h"
#include "metrics.h"
#include "stream/session_store.h"
#include "pdr/storage/store.h"

namespace pdr::server {

class Server {
 public:
  /// With a `database`, sessions, samples and estimates go there and the REST API serves them;
  /// without one, an InMemorySessionStore keeps counts only (and REST answers 503).
  /// Sessions found active in the database (a crash) are marked interrupted: resumable.
  explicit Server(ServerConfig config, std::shared_ptr<storage::Store> database = nullptr);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds and listens; returns the bound port (the OS's choice for port 0). With
  /// `handle_signals`, SIGINT/SIGTERM from now on request the graceful stop.
  /// Throws std::system_error if the address cannot be bound, ConfigError for a bad address.
  std::uint16_t start(bool handle_signals = true);
  /// "ADDR:PORT" actually bound (after start()).
  std::string local_endpoint() const;
  /// Serves until a graceful stop (a signal, see start(), or request_stop()):
  /// stop accepting, let sessions apply what they already read, flush estimates and acks,
  /// close every WebSocket with 1001; returns once the threads are done (at most
  /// config.shutdown_grace_s after the stop began).
  void run();
  /// Begins the graceful stop (thread-safe, idempotent).
  void request_stop();

  const Metrics& metrics() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pdr::server
