// Session leases on PostgreSQL (table session_leases, schema version 2). One statement per
// call, atomic under concurrency: INSERT ... ON CONFLICT DO UPDATE ... WHERE takes a free,
// expired or own lease and leaves anybody else's alone. Times come from the database clock.
// Thread safety: every member from any thread (one connection behind a mutex).
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "pdr/storage/postgres_store.h"
#include "pg.h"

namespace pdr::storage::detail {

class PgLeases {
 public:
  explicit PgLeases(pg::Connection connection) : conn_(std::move(connection)) {}

  LeaseState acquire(const std::string& session_id, const std::string& owner,
                     std::int32_t ttl_ms);
  std::vector<std::string> renew(const std::string& owner, std::int32_t ttl_ms);
  bool release(const std::string& session_id, const std::string& owner);

 private:
  /// The connection, re-opened first if it was lost (throws io_error while it cannot be).
  pg::Connection& conn();

  std::mutex mutex_;
  pg::Connection conn_;
};

}  // namespace pdr::storage::detail
