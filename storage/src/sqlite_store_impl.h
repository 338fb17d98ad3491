// SqliteStore: opening the file (pragmas, migrations, read-only fallback) and the SQLite-only
// extras; everything else is QueuedStore's. Thread safety: as Store.
#pragma once

#include <filesystem>
#include <optional>

#include "pdr/storage/sqlite_store.h"
#include "process_lock.h"
#include "queued_store.h"

namespace pdr::storage::detail {

class SqliteStoreImpl final : public QueuedStore<SqliteStore> {
 public:
  SqliteStoreImpl(const std::filesystem::path& file, const SqliteOptions& options);
  /// Closes the file before lock_ goes: the next holder never sees it still open.
  ~SqliteStoreImpl() override { close(); }

  std::filesystem::path path() const override { return path_; }
  std::string integrity_check() const override;

 private:
  std::optional<ProcessLock> lock_;  ///< first: taken before the file opens, released after it closes
  const std::filesystem::path path_;
  const SqliteOptions options_;
};

}  // namespace pdr::storage::detail
