// How a backend's writer thread batches queued writes, and the read limits. Shared by every
// backend (SqliteOptions, PostgresOptions extend it), so the batching contract is one thing.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>

#include "pdr/storage/error.h"

namespace pdr::storage {

/// What one write transaction did, for the server's log (slow commits, failures). The same
/// for every backend: the shared writer thread makes it.
struct TransactionReport {
  std::chrono::microseconds duration{0};  ///< BEGIN to COMMIT, or to the failure
  std::int64_t samples = 0;               ///< samples written (0 when it failed)
  std::int64_t poses = 0;
  std::size_t completions = 0;            ///< write callbacks it ran (acks it makes possible)
  Errc error = Errc::ok;                  ///< ok: committed
};

struct BatchingOptions {
  std::int32_t read_connections = 4;     ///< concurrent readers; more callers wait their turn
  std::int64_t max_queued_records = 1'000'000;  ///< queue bound (samples+poses+steps+items)
  std::int32_t max_transaction_ms = 20;  ///< stop adding items to a transaction after this
  std::int32_t commit_interval_ms = 5;   ///< at least this between commits: larger batches
  std::int32_t sample_linger_ms = 200;   ///< merge a session's batches for up to this long
  std::int32_t max_chunk_samples = 512;  ///< ... or until a chunk holds this many samples
  std::int32_t pose_linger_ms = 1000;    ///< same for poses (derived data, not acknowledged)
  std::int32_t max_chunk_poses = 256;
  std::int32_t write_retry_ms = 1000;    ///< after a failed write, refuse writes this long
  std::int64_t max_query_poses = 2'000'000;  ///< read_trajectory beyond this: too_large
  /// Called on the writer thread after every transaction (committed or failed), before its
  /// callbacks run. Keep it short: the next transaction waits for it. Empty: not called.
  std::function<void(const TransactionReport&)> on_transaction;
};

}  // namespace pdr::storage
