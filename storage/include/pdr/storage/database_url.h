// Which database a node uses, as an operator writes it (`pdr-server --database URL`,
// PDR_DATABASE, the config file): `sqlite:PATH` (one file, the embedded default) or
// `postgresql://USER[:PASSWORD]@HOST:PORT/DB` (also `postgres://`, libpq's spellings).
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "pdr/storage/postgres_store.h"
#include "pdr/storage/sqlite_store.h"

namespace pdr::storage {

struct DatabaseUrl {
  enum class Backend { sqlite, postgres };
  Backend backend = Backend::sqlite;
  std::filesystem::path sqlite_file;  ///< sqlite: the database file (relative: to the cwd)
  std::string postgres_url;           ///< postgres: the URL as given, for libpq
};

/// Throws StorageError(invalid_argument) naming the accepted forms.
DatabaseUrl parse_database_url(const std::string& text);
/// The URL without a password, for logs and /metrics.
std::string describe(const DatabaseUrl& url);

/// Opens the store `url` names; batching (and the backend's other settings) from the options
/// of that backend.
std::unique_ptr<Store> open_store(const DatabaseUrl& url, const SqliteOptions& sqlite = {},
                                  const PostgresOptions& postgres = {});

}  // namespace pdr::storage
