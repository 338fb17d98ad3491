// Internal to pdr::server: the sessions by id. Thread-safe (one mutex, held for map access
// only; sessions are called outside it). Holds each session until it ends.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "server_context.h"
#include "pdr/proto/stream_messages.h"

namespace pdr::server {

class Session;

class SessionRegistry {
 public:
  /// A new session for `hello`, started; nullptr when max_sessions are open (active + lingering).
  std::shared_ptr<Session> create(ServerContext& context, asio::io_context& io, const proto::Hello& hello);
  std::shared_ptr<Session> find(const std::string& session_id) const;
  /// Registers a restored session; returns the one already registered under its id if a
  /// concurrent resume won, nullptr when max_sessions are open.
  std::shared_ptr<Session> adopt(const ServerContext& context, std::shared_ptr<Session> session);
  void remove(const std::string& session_id);
  std::vector<std::shared_ptr<Session>> snapshot() const;
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::unordered_map<std::string, std::shared_ptr<Session>> sessions_;
};

/// Called on a pool thread with the session, or with the error to send to the device.
using RestoreDone = std::function<void(std::shared_ptr<Session>, std::optional<proto::Error>)>;

/// Resume of a session that is not in memory (the server restarted): on the blocking pool,
/// loads it from storage (status active or interrupted, same device), rebuilds its estimator
/// by replaying the stored raw samples (core is deterministic), stores the estimates storage
/// may have lost, registers it and calls `done`.
void restore_session(ServerContext& context, asio::io_context& io, const proto::Hello& hello, RestoreDone done);

/// 128 random bits as 32 lowercase hex digits (unguessable: the id is a resume credential
/// together with the token).
std::string new_session_id();

}  // namespace pdr::server
