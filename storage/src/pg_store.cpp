// PostgresStore: connecting, migrating, and the connections of the writer and the readers;
// everything else is QueuedStore's.
#include <memory>

#include "pdr/storage/postgres_store.h"
#include "pg.h"
#include "pg_leases.h"
#include "pg_reader.h"
#include "pg_schema.h"
#include "pg_writer_sql.h"
#include "queued_store.h"

namespace pdr::storage {
namespace detail {
namespace {

constexpr const char* kApplicationName = "pdr-server";

void validate_postgres(const PostgresOptions& o) {
  if (o.connect_timeout_s < 1 || o.reconnect_min_ms < 1 || o.reconnect_max_ms < o.reconnect_min_ms)
    throw StorageError(Errc::invalid_argument, "PostgresOptions out of range");
}

class PostgresStoreImpl final : public QueuedStore<PostgresStore> {
 public:
  PostgresStoreImpl(const std::string& url, const PostgresOptions& options)
      : QueuedStore<PostgresStore>(options), url_(url), options_(options) {
    validate_postgres(options_);
    if (url_.empty()) throw StorageError(Errc::invalid_argument, "empty PostgreSQL URL");
    auto connect = [&] { return pg::Connection(url_, options_.connect_timeout_s, kApplicationName); };
    pg::Connection writer = connect();
    pg::migrate(writer);
    leases_ = std::make_unique<PgLeases>(connect());
    auto readers = std::make_unique<ReaderPool>(
        [&]() -> std::unique_ptr<ReadConnection> {
          return std::make_unique<PgReadConnection>(connect(), options_);
        },
        options_.read_connections);
    start(std::move(readers), std::make_unique<PgWriterSql>(std::move(writer), options_));
  }

  /// Drains the writer while leases_ still exists: callbacks that run during the drain may
  /// still call any member.
  ~PostgresStoreImpl() override { close(); }

  std::string url() const override { return pg::redact(url_); }

  LeaseState acquire_lease(const std::string& session_id, const std::string& owner,
                           std::int32_t ttl_ms) override {
    const LeaseState state = leases_->acquire(session_id, owner, ttl_ms);
    // Another node may have appended since this one last wrote the session: the writer's
    // cached tail (last batch, last pose) is stale, so it is dropped and re-read.
    if (state.held)
      run_blocking(session_id, FlushScope::session, false,
                   [&](TaskContext& context) { context.forget_session(session_id); });
    return state;
  }
  std::vector<std::string> renew_leases(const std::string& owner, std::int32_t ttl_ms) override {
    return leases_->renew(owner, ttl_ms);
  }
  bool release_lease(const std::string& session_id, const std::string& owner) override {
    return leases_->release(session_id, owner);
  }

 private:
  const std::string url_;
  const PostgresOptions options_;
  std::unique_ptr<PgLeases> leases_;
};

}  // namespace
}  // namespace detail

std::unique_ptr<PostgresStore> open_postgres_store(const std::string& url,
                                                   const PostgresOptions& options) {
  return std::make_unique<detail::PostgresStoreImpl>(url, options);
}

std::int32_t postgres_schema_version() { return detail::pg::latest_schema_version(); }

}  // namespace pdr::storage
