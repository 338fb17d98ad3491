// One serving process per database file: an exclusive flock(2) on DIR/pdr.sqlite3.lock, held
// for the store's life. SQLite's own locks let two processes write the same WAL database in
// turn, which for two servers means two writers of the same sessions; this refuses the second.
// flock locks are released by the kernel when the process dies (kill -9 included).
#pragma once

#include <filesystem>

namespace pdr::storage::detail {

class ProcessLock {
 public:
  /// Takes the lock on `lock_file` (created if missing) or throws StorageError(busy) naming
  /// `database` and the holder's pid.
  ProcessLock(const std::filesystem::path& lock_file, const std::filesystem::path& database);
  ~ProcessLock();
  ProcessLock(const ProcessLock&) = delete;
  ProcessLock& operator=(const ProcessLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace pdr::storage::detail
