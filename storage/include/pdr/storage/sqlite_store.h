// The embedded default backend: one SQLite file, `<data_dir>/pdr.sqlite3`, in WAL mode.
//
// Why WAL + synchronous=NORMAL: one writer and many readers run concurrently (readers see the
// last commit and never block the writer, nor it them), and a commit is an append to the WAL
// without an fsync; fsync happens at checkpoints. What that gives:
// - an acknowledged write (callback with a null error) is committed to the WAL: it survives a
//   process crash or kill -9 at any moment, because the data is in the OS page cache;
// - on power loss or a kernel crash, the last transactions before the most recent checkpoint
//   fsync may roll back (the file stays consistent, never corrupt). Deployments that must keep
//   every acknowledged sample through power loss set `durability = power_loss`
//   (synchronous=FULL: one fsync per batched transaction, i.e. ~50/s, not one per sample).
//
// Threads: one writer thread owns the only write connection and drains one bounded queue,
// many items per transaction; reads use a pool of separate read-only connections.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>

#include "pdr/storage/batching.h"
#include "pdr/storage/store.h"

namespace pdr::storage {

enum class Durability {
  process_crash,  ///< synchronous=NORMAL: acked data survives kill -9 (default)
  power_loss,     ///< synchronous=FULL: acked data also survives power loss
};

struct SqliteOptions : BatchingOptions {
  bool read_only = false;          ///< open SQLITE_OPEN_READONLY: reads only, writes refused
  /// Hold FILE.lock (DIR/pdr.sqlite3.lock) exclusively (the serving process): a second store with
  /// this set on the same file fails to open with busy. Tools that only add a token leave it off.
  bool exclusive_process = false;
  Durability durability = Durability::process_crash;
  std::int32_t busy_timeout_ms = 5000;   ///< wait this long for another process's lock
  std::int64_t max_page_count = 0;       ///< >0: cap the file (pages of 4 KiB): a quota
  std::int32_t wal_autocheckpoint_pages = 4096;  ///< checkpoint when the WAL passes ~16 MiB
};

/// Thread safety: as Store. Destruction stops the writer after it has committed (or failed)
/// everything queued, so every callback has run when the destructor returns.
class SqliteStore : public Store {
 public:
  /// The database file (`<data_dir>/pdr.sqlite3` unless opened with open_sqlite_file).
  virtual std::filesystem::path path() const = 0;
  /// Maintenance switch on the write connection (PRAGMA query_only): writes then fail with
  /// read_only exactly as on a read-only mount. Also how tests reach that path as root.
  virtual void set_query_only(bool query_only) = 0;
  /// "ok" or the first line of PRAGMA integrity_check's complaint.
  virtual std::string integrity_check() const = 0;
};

/// Creates data_dir if needed, opens or creates the database, applies pending migrations.
/// A data directory or file that is not writable opens read-only (stats().writable false).
/// Throws StorageError: corrupt (not a database), schema_too_new, read_only (a migration is
/// needed but the file is read-only), io_error, invalid_argument (bad options).
std::unique_ptr<SqliteStore> open_sqlite_store(const std::filesystem::path& data_dir,
                                               const SqliteOptions& options = {});
/// The same for a database file of any name (`--database sqlite:PATH`); its folder is created
/// if needed.
std::unique_ptr<SqliteStore> open_sqlite_file(const std::filesystem::path& file,
                                              const SqliteOptions& options = {});

/// The schema version this build writes (migrations 1..N).
std::int32_t sqlite_schema_version();

}  // namespace pdr::storage
