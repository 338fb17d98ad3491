#include "pdr/storage/database_url.h"

#include "pg.h"

namespace pdr::storage {

DatabaseUrl parse_database_url(const std::string& text) {
  DatabaseUrl url;
  if (text.starts_with("sqlite:")) {
    url.backend = DatabaseUrl::Backend::sqlite;
    url.sqlite_file = text.substr(7);
    if (url.sqlite_file.empty() || url.sqlite_file.filename().empty())
      throw StorageError(Errc::invalid_argument,
                         "'" + text + "': sqlite: needs a file path, e.g. sqlite:/var/lib/pdr/pdr.sqlite3");
    return url;
  }
  if (text.starts_with("postgresql://") || text.starts_with("postgres://")) {
    const std::size_t rest = text.find("://") + 3;
    if (text.size() == rest)
      throw StorageError(Errc::invalid_argument,
                         "'" + text + "': postgresql:// needs at least a host, e.g. "
                                      "postgresql://pdr@db:5432/pdr");
    url.backend = DatabaseUrl::Backend::postgres;
    url.postgres_url = text;
    return url;
  }
  throw StorageError(Errc::invalid_argument,
                     "database '" + detail::pg::redact(text) +
                         "' is neither sqlite:PATH nor postgresql://USER@HOST:PORT/DB");
}

std::string describe(const DatabaseUrl& url) {
  if (url.backend == DatabaseUrl::Backend::sqlite) return "sqlite:" + url.sqlite_file.string();
  return detail::pg::redact(url.postgres_url);
}

std::unique_ptr<Store> open_store(const DatabaseUrl& url, const SqliteOptions& sqlite,
                                  const PostgresOptions& postgres) {
  if (url.backend == DatabaseUrl::Backend::sqlite) return open_sqlite_file(url.sqlite_file, sqlite);
  return open_postgres_store(url.postgres_url, postgres);
}

}  // namespace pdr::storage
