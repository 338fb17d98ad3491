// Bearer-token authentication for ingest, live and REST. Tokens come from storage (created
// with `pdr-server token create` or POST /v1/tokens, stored as SHA-256) or, for compatibility,
// from --token / PDR_TOKEN (scopes ingest and read).
// No open door by default: a server with no --token and no stored token creates an admin token
// at its first start (create_startup_token) and prints it once. Open mode, where every request
// is admitted with every scope, exists only with --no-auth, which config refuses unless the
// server listens on a loopback address.
// Thread safety: every member may be called from any thread. Successful look-ups are cached
// for a few seconds so that a hello rarely reads the database.
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "pdr/server/config.h"
#include "pdr/storage/store.h"

namespace pdr::server {

struct Principal {
  bool ingest = false;  ///< may stream samples and upload recordings
  bool read = false;    ///< may read sessions, trajectories, raw data, live estimates
  bool admin = false;   ///< everything, tokens included
  std::optional<std::string> device_id;  ///< an ingest token tied to one device
  std::string token_id;                  ///< stored token id; "" for --token or open mode
};

class Authenticator {
 public:
  /// `store` may be null (no data dir): then only --token (or open mode) applies.
  Authenticator(const ServerConfig& config, const storage::Store* store);

  /// nullopt when the token is not valid. Reads the store on a cache miss (may throw
  /// StorageError: the caller answers 503).
  std::optional<Principal> authenticate(std::string_view token) const;
  /// Forgets cached look-ups (after a revocation: it takes effect at once).
  void clear_cache() const;
  /// --no-auth: every request is admitted with every scope.
  bool open_mode() const { return config_.no_auth; }

 private:
  struct Cached {
    Principal principal;
    std::chrono::steady_clock::time_point expires;
  };
  const ServerConfig& config_;
  const storage::Store* store_;
  mutable std::mutex mutex_;
  mutable std::unordered_map<std::string, Cached> cache_;  ///< by SHA-256 hex of the token
};

/// A token made at start because nothing else would admit anyone.
struct StartupToken {
  std::string secret;  ///< printed once; stored hashed (or, without a store, kept in config.token)
  std::string scope;   ///< "admin" when stored; "ingest and read" without a store
  std::string id;      ///< the stored token's id; "" without a store
};

/// With no --token, no --no-auth and no stored token: creates one admin token in `store`, or,
/// without a store (no data directory), a random --token for this run. Nothing otherwise.
/// Throws StorageError when the store cannot take it (e.g. read-only).
std::optional<StartupToken> create_startup_token(ServerConfig& config, storage::Store* store);

}  // namespace pdr::server
