// Opening the SQLite file: pragmas, migrations, the read-only fallback.
#include <unistd.h>

#include <cmath>
#include <system_error>

#include "schema.h"
#include "sqlite_reader.h"
#include "sqlite_store_impl.h"
#include "sqlite_writer_sql.h"

namespace pdr::storage {
namespace detail {
namespace {

constexpr const char* kDatabaseFile = "pdr.sqlite3";
constexpr std::int64_t kJournalSizeLimitBytes = 64 << 20;

/// file: URI with the characters SQLite's URI parser treats specially percent-encoded.
std::string uri_of(const std::filesystem::path& path, const char* parameters) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string uri = "file:";
  for (unsigned char c : path.string()) {
    if (c == '%' || c == '?' || c == '#' || c <= ' ' || c >= 0x7f) {
      uri += '%';
      uri += kHex[c >> 4];
      uri += kHex[c & 0xf];
    } else {
      uri += static_cast<char>(c);
    }
  }
  return uri + parameters;
}

void validate_sqlite(const SqliteOptions& o) {
  if (o.busy_timeout_ms < 0 || o.max_page_count < 0 || o.wal_autocheckpoint_pages < 0)
    throw StorageError(Errc::invalid_argument, "SqliteOptions out of range");
}

/// Whether this process may write the file and create the -wal/-shm files beside it.
/// access() also answers EROFS for a read-only mount, even as root.
bool writable(const std::filesystem::path& file) {
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : ".";  // bare name
  if (::access(dir.c_str(), W_OK) != 0) return false;
  return !std::filesystem::exists(file) || ::access(file.c_str(), W_OK) == 0;
}

std::unique_ptr<Database> open_writer(const std::filesystem::path& file, const SqliteOptions& o) {
  auto db = std::make_unique<Database>(uri_of(file, ""), SQLITE_OPEN_READWRITE |
                                                             SQLITE_OPEN_CREATE |
                                                             SQLITE_OPEN_NOMUTEX);
  db->exec("PRAGMA busy_timeout = " + std::to_string(o.busy_timeout_ms));
  if (db->query_text("PRAGMA journal_mode = WAL") != "wal")
    throw StorageError(Errc::io_error, file.string() + ": cannot switch to WAL journal mode");
  db->exec(o.durability == Durability::power_loss ? "PRAGMA synchronous = FULL"
                                                  : "PRAGMA synchronous = NORMAL");
  db->exec("PRAGMA foreign_keys = ON");
  // The writer walks the tails of a few large B-trees; keep their pages in memory instead of
  // re-reading them from the WAL/file on every transaction.
  // db->exec("PRAGMA cache_size = -65536");
  db->exec("PRAGMA wal_autocheckpoint = " + std::to_string(o.wal_autocheckpoint_pages));
  db->exec("PRAGMA journal_size_limit = " + std::to_string(kJournalSizeLimitBytes));
  if (o.max_page_count > 0) db->exec("PRAGMA max_page_count = " + std::to_string(o.max_page_count));
  migrate(*db);
  return db;
}

/// Read-only opens: mode=ro first; a WAL file in a directory we cannot write has no -shm we
/// could create, so fall back to immutable=1 (then changes by other processes are not seen).
std::string read_only_uri(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file))
    throw StorageError(Errc::not_found, file.string() + " does not exist (read-only open)");
  for (const char* parameters : {"?mode=ro", "?mode=ro&immutable=1"}) {
    try {
      Database probe(uri_of(file, parameters), SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX);
      probe.query_int("PRAGMA user_version");
      return uri_of(file, parameters);
    } catch (const StorageError& error) {
      if (error.code() != Errc::io_error && error.code() != Errc::read_only) throw;
    }
  }
  throw StorageError(Errc::io_error, file.string() + ": cannot open read-only");
}

std::unique_ptr<ReaderPool> open_readers(const std::string& uri, const SqliteOptions& o) {
  const ReadLimits limits{o.max_query_poses};
  return std::make_unique<ReaderPool>(
      [&] {
        return std::make_unique<SqliteReadConnection>(
            uri, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, o.busy_timeout_ms, limits);
      },
      o.read_connections);
}

/// Runs `open`; a StorageError that does not name `file` is rethrown naming it (same code), so
/// that "file is not a database" says which file.
template <typename F>
auto naming_file(const std::filesystem::path& file, F&& open) {
  try {
    return open();
  } catch (const StorageError& e) {
    const std::string what = e.what();
    if (what.find(file.string()) != std::string::npos) throw;
    const std::string prefix = std::string(to_string(e.code())) + ": ";
    throw StorageError(e.code(), file.string() + ": " + (what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what));
  }
}

}  // namespace

SqliteStoreImpl::SqliteStoreImpl(const std::filesystem::path& file, const SqliteOptions& options)
    : QueuedStore<SqliteStore>(options), path_(file), options_(options) {
  validate_sqlite(options_);
  std::error_code ignored;
  // A read-only folder may exist already; "" is the working directory.
  if (!path_.parent_path().empty()) std::filesystem::create_directories(path_.parent_path(), ignored);
  if (options_.exclusive_process && !options_.read_only && writable(path_)) {  // read-only: no writer to exclude
    std::filesystem::path lock_file = path_;
    lock_file += ".lock";
    lock_.emplace(lock_file, path_);
  }
  if (!options_.read_only && writable(path_)) {
    auto db = naming_file(path_, [&] { return open_writer(path_, options_); });
    start(open_readers(uri_of(path_, ""), options_),
          std::make_unique<SqliteWriterSql>(std::move(db)));
    return;
  }
  const std::string uri = naming_file(path_, [&] {
    std::string ro_uri = read_only_uri(path_);
    Database probe(ro_uri, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX);
    require_current_schema(probe);
    return ro_uri;
  });
  start(open_readers(uri, options_), nullptr);
}

std::string SqliteStoreImpl::integrity_check() const {
  return with_reader([&](ReadConnection& c) {
    return static_cast<SqliteReadConnection&>(c).integrity_check();
  });
}

}  // namespace detail

std::unique_ptr<SqliteStore> open_sqlite_store(const std::filesystem::path& data_dir,
                                               const SqliteOptions& options) {
  return std::make_unique<detail::SqliteStoreImpl>(data_dir / detail::kDatabaseFile, options);
}

std::unique_ptr<SqliteStore> open_sqlite_file(const std::filesystem::path& file,
                                              const SqliteOptions& options) {
  if (file.empty() || file.filename().empty())
    throw StorageError(Errc::invalid_argument, "empty SQLite database file name");
  return std::make_unique<detail::SqliteStoreImpl>(file, options);
}

std::int32_t sqlite_schema_version() { return detail::latest_schema_version(); }

}  // namespace pdr::storage
