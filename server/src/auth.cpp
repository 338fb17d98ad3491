#include "auth.h"

#include "pdr/storage/sha256.h"

namespace pdr::server {

namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kCacheTtl = std::chrono::seconds(5);  // a revoked token stops working within this
constexpr auto kOpenCheckPeriod = std::chrono::seconds(1);
constexpr std::size_t kMaxCached = 10000;

Principal from_token(const storage::TokenInfo& info) {
  Principal p;
  p.token_id = info.id;
  p.device_id = info.device_id;
  p.ingest = info.scope == storage::TokenScope::ingest || info.scope == storage::TokenScope::admin;
  p.read = info.scope == storage::TokenScope::read || info.scope == storage::TokenScope::admin;
  p.admin = info.scope == storage::TokenScope::admin;
  return p;
}

}  // namespace

Authenticator::Authenticator(const ServerConfig& config, const storage::Store* store)
    : config_(config), store_(store) {}

void Authenticator::clear_cache() const {
  std::lock_guard lock(mutex_);
  cache_.clear();
  open_checked_ = {};
}

bool Authenticator::open_mode() const {
  if (!config_.token.empty()) return false;
  if (store_ == nullptr) return true;
  std::lock_guard lock(mutex_);
  const auto now = Clock::now();
  if (now >= open_checked_) {
    open_ = store_->list_tokens().empty();
    open_checked_ = now + kOpenCheckPeriod;
  }
  return open_;
}

std::optional<Principal> Authenticator::authenticate(std::string_view token) const {
  if (!config_.token.empty() && token_accepted(config_, token)) {
    Principal legacy;
    legacy.ingest = true;
    legacy.read = true;
    return legacy;
  }
  if (store_ != nullptr && !token.empty()) {
    const std::string key = storage::sha256_hex(token);
    const auto now = Clock::now();
    {
      std::lock_guard lock(mutex_);
      if (const auto it = cache_.find(key); it != cache_.end() && it->second.expires > now) {
        return it->second.principal;
      }
    }
    if (const std::optional<storage::TokenInfo> info = store_->authenticate(token)) {
      const Principal principal = from_token(*info);
      std::lock_guard lock(mutex_);
      if (cache_.size() >= kMaxCached) cache_.clear();  // bounded; refilled on demand
      cache_[key] = {principal, now + kCacheTtl};
      return principal;
    }
  }
  if (open_mode()) {
    Principal everything;
    everything.ingest = everything.read = everything.admin = true;
    return everything;
  }
  return std::nullopt;
}

}  // namespace pdr::server
