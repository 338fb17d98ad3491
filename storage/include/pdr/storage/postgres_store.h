// The shared backend: one PostgreSQL database (15 or later) that any number of pdr-server
// nodes use at once. Same Store interface, same chunk layout and durability contract as the
// SQLite store:
// - a write's callback receives a null error only after its transaction's COMMIT returned
//   (synchronous_commit as the server is configured; the default, on, also survives a crash
//   of the database host);
// - one writer connection per store commits many queued items per transaction; sample and
//   pose chunks of one writer tick go in as one binary COPY (or multi-row INSERT, BulkWrite);
// - when the connection drops (database restart, network), the transaction's items fail
//   with io_error (the server answers storage_unavailable and acknowledges nothing), new
//   writes are refused for write_retry_ms, and the writer reconnects with backoff. A COMMIT
//   whose answer was lost may have committed: callers resume from last_sequence(), and
//   batches at or below it are recognised as re-sends, so nothing is stored twice.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pdr/storage/batching.h"
#include "pdr/storage/store.h"

namespace pdr::storage {

/// How a writer tick's chunk rows go in. COPY was measured 1.3-2x faster than a multi-row
/// INSERT here (tests/bench/storage_backends.sh; docs/scaling.md), hence the default.
enum class BulkWrite {
  copy,    ///< COPY ... FROM STDIN (binary) per table per writer tick (default)
  insert,  ///< one multi-row INSERT per table per writer tick
};

struct PostgresOptions : BatchingOptions {
  std::int32_t connect_timeout_s = 5;        ///< libpq connect_timeout per attempt
  std::int32_t reconnect_min_ms = 100;       ///< first wait after a failed (re)connect
  std::int32_t reconnect_max_ms = 5000;      ///< backoff doubles up to this
  BulkWrite bulk_write = BulkWrite::copy;
};

/// A session's lease as the database sees it (its clock decides expiry).
struct LeaseState {
  bool held = false;            ///< the caller holds it now
  std::string owner;            ///< who holds it ("" if nobody)
  std::int64_t remaining_ms = 0;  ///< until it expires (<= 0: expired)
};

/// Thread safety: as Store. Destruction stops the writer after it has committed (or failed)
/// everything queued, so every callback has run when the destructor returns.
class PostgresStore : public Store {
 public:
  /// The connection URL without its password.
  virtual std::string url() const = 0;
  /// Maintenance switch (default_transaction_read_only on the writer): writes then fail with
  /// read_only. Also how tests reach that path.
  virtual void set_query_only(bool query_only) = 0;

  // ---- Leases: which node runs a session's estimator. Blocking, on a connection of their own
  // (a busy writer never delays a renewal). Throw StorageError (io_error while the database
  // is away: a node then stops appending once its leases have run out).

  /// Takes the lease for `ttl_ms` if nobody holds it, it has expired, or `owner` holds it
  /// already (then it is extended). Of concurrent callers exactly one gets held = true.
  /// Errc::not_found for an unknown session. Once held, this store re-reads the session's tail
  /// (another node may have appended meanwhile), so appends go on from last_sequence().
  virtual LeaseState acquire_lease(const std::string& session_id, const std::string& owner,
                                   std::int32_t ttl_ms) = 0;
  /// Extends every unexpired lease of `owner` by ttl_ms; returns the sessions it still holds
  /// (a lease that expired before the renewal is not revived: another node may own it).
  virtual std::vector<std::string> renew_leases(const std::string& owner,
                                                std::int32_t ttl_ms) = 0;
  /// Gives the lease up at once (another node may take it without waiting for expiry).
  /// False if `owner` did not hold it.
  virtual bool release_lease(const std::string& session_id, const std::string& owner) = 0;
};

/// Connects (`postgresql://USER[:PASSWORD]@HOST:PORT/DB`, or any libpq conninfo), applies
/// pending migrations under an advisory lock (so nodes starting together apply each once).
/// Throws StorageError: io_error (cannot connect), schema_too_new, invalid_argument.
std::unique_ptr<PostgresStore> open_postgres_store(const std::string& url,
                                                   const PostgresOptions& options = {});

/// The schema version this build writes (migrations 1..N).
std::int32_t postgres_schema_version();

}  // namespace pdr::storage
