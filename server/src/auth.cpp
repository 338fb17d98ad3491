#include "auth.h"

#include <random>

#include "pdr/storage/sha256.h"

namespace pdr::server {

namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kCacheTtl = std::chrono::seconds(5);  // a revoked token stops working within this
constexpr std::size_t kRunTokenBytes = 24;  // 192 bits, as hex: as strong as a stored token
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

std::string random_hex(std::size_t bytes) {
  std::random_device source;  // the kernel's getrandom(): fit for secrets
  std::string out;
  constexpr char kDigits[] = "0123456789abcdef";
  for (std::size_t i = 0; i < bytes; ++i) {
    const unsigned byte = source() & 0xffu;
    out += kDigits[byte >> 4];
    out += kDigits[byte & 0xf];
  }
  return out;
}

}  // namespace

std::optional<StartupToken> create_startup_token(ServerConfig& config, storage::Store* store) {
  if (config.no_auth || !config.token.empty()) return std::nullopt;
  if (store == nullptr) {
    config.token = random_hex(kRunTokenBytes);
    return StartupToken{config.token, "ingest and read", ""};
  }
  if (!store->list_tokens().empty()) return std::nullopt;
  storage::NewToken admin;
  admin.scope = storage::TokenScope::admin;
  admin.label = "created at first start";
  const storage::CreatedToken created = store->create_token(admin);
  return StartupToken{created.secret, "admin", created.info.id};
}

Authenticator::Authenticator(const ServerConfig& config, const storage::Store* store)
    : config_(config), store_(store) {}

void Authenticator::clear_cache() const {
  std::lock_guard lock(mutex_);
  cache_.clear();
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
