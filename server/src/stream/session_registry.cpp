#include "stream/session_registry.h"

#include <chrono>
#include <random>

#include "stream/session.h"

namespace pdr::server {

std::string new_session_id() {
  thread_local std::random_device device;  // the OS's entropy source
  constexpr std::string_view kHex = "0123456789abcdef";
  std::string id;
  id.reserve(32);
  for (int word = 0; word < 4; ++word) {
    std::uint32_t bits = device();
    for (int nibble = 0; nibble < 8; ++nibble, bits >>= 4) id += kHex[bits & 0xF];
  }
  return id;
}

std::shared_ptr<Session> SessionRegistry::create(ServerContext& context, asio::io_context& io,
                                                 const proto::Hello& hello) {
  const auto started_unix_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count();
  std::shared_ptr<Session> session;
  {
    std::lock_guard lock(mutex_);
    if (sessions_.size() >= context.config.max_sessions) return nullptr;
    std::string id = new_session_id();
    while (sessions_.count(id) != 0) id = new_session_id();
    session = std::make_shared<Session>(
        context, io, session_params(hello, id, context.config.output_rate_hz), started_unix_ms);
    sessions_.emplace(id, session);
  }
  session->start();
  return session;
}

std::shared_ptr<Session> SessionRegistry::adopt(const ServerContext& context,
                                                std::shared_ptr<Session> session) {
  std::lock_guard lock(mutex_);
  if (const auto it = sessions_.find(session->id()); it != sessions_.end()) return it->second;
  if (sessions_.size() >= context.config.max_sessions) return nullptr;
  sessions_.emplace(session->id(), session);
  return session;
}

std::shared_ptr<Session> SessionRegistry::find(const std::string& session_id) const {
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(session_id);
  return it == sessions_.end() ? nullptr : it->second;
}

void SessionRegistry::remove(const std::string& session_id) {
  std::shared_ptr<Session> removed;  // destroyed outside the lock
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(session_id);
  if (it == sessions_.end()) return;
  removed = std::move(it->second);
  sessions_.erase(it);
}

std::vector<std::shared_ptr<Session>> SessionRegistry::snapshot() const {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Session>> sessions;
  sessions.reserve(sessions_.size());
  for (const auto& [id, session] : sessions_) sessions.push_back(session);
  return sessions;
}

std::size_t SessionRegistry::size() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

}  // namespace pdr::server
