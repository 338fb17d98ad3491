// Bearer-token authentication for ingest, live and REST. Tokens come from storage (created
// with `pdr-server token create` or POST /v1/tokens, stored as SHA-256) or, for compatibility,
// from --token / PDR_TOKEN (scopes ingest and read).
// Open mode (a warning at start): no --token and no stored token: every request is admitted
// with every scope, as the server did before tokens existed.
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
  /// No --token and no stored token (re-checked at most once a second).
  bool open_mode() const;

 private:
  struct Cached {
    Principal principal;
    std::chrono::steady_clock::time_point expires;
  };
  const ServerConfig& config_;
  const storage::Store* store_;
  mutable std::mutex mutex_;
  mutable std::unordered_map<std::string, Cached> cache_;  ///< by SHA-256 hex of the token
  mutable std::chrono::steady_clock::time_point open_checked_{};
  mutable bool open_ = false;
};

}  // namespace pdr::server
