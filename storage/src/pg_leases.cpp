#include "pg_leases.h"

namespace pdr::storage::detail {
namespace {

// The database's wall clock in microseconds: one clock for every node.
#define PDR_DB_NOW_US "(extract(epoch FROM clock_timestamp()) * 1000000)::bigint"

void check_ttl(std::int32_t ttl_ms) {
  if (ttl_ms < 1) throw StorageError(Errc::invalid_argument, "lease ttl must be >= 1 ms");
}

}  // namespace

pg::Connection& PgLeases::conn() {
  if (!conn_.ok()) conn_.reconnect();
  return conn_;
}

LeaseState PgLeases::acquire(const std::string& session_id, const std::string& owner,
                             std::int32_t ttl_ms) {
  check_ttl(ttl_ms);
  if (owner.empty()) throw StorageError(Errc::invalid_argument, "empty lease owner");
  std::lock_guard lock(mutex_);
  const std::int64_t ttl_us = std::int64_t{ttl_ms} * 1000;
  const pg::Result taken = conn().query(
      "INSERT INTO session_leases AS l (session_id, owner, acquired_unix_us, expires_unix_us)"
      " SELECT $1, $2, now_us, now_us + $3 FROM (SELECT " PDR_DB_NOW_US " AS now_us) n"
      " ON CONFLICT (session_id) DO UPDATE SET owner = EXCLUDED.owner,"
      "   expires_unix_us = EXCLUDED.expires_unix_us,"
      "   acquired_unix_us = CASE WHEN l.owner = EXCLUDED.owner THEN l.acquired_unix_us"
      "                           ELSE EXCLUDED.acquired_unix_us END"
      " WHERE l.owner = EXCLUDED.owner OR l.expires_unix_us <= EXCLUDED.acquired_unix_us"
      " RETURNING owner",
      pg::Params().add(session_id).add(owner).add(ttl_us));
  if (taken.rows() == 1) return {true, owner, ttl_ms};
  const pg::Result holder = conn().query(
      "SELECT owner, (expires_unix_us - " PDR_DB_NOW_US ") / 1000 FROM session_leases"
      " WHERE session_id = $1",
      pg::Params().add(session_id));
  if (holder.rows() == 0) return {false, "", 0};  // released between the two statements
  return {false, holder.text(0, 0), holder.int64(0, 1)};
}

std::vector<std::string> PgLeases::renew(const std::string& owner, std::int32_t ttl_ms) {
  check_ttl(ttl_ms);
  std::lock_guard lock(mutex_);
  const pg::Result renewed = conn().query(
      "UPDATE session_leases SET expires_unix_us = n.now_us + $2"
      " FROM (SELECT " PDR_DB_NOW_US " AS now_us) n"
      " WHERE owner = $1 AND expires_unix_us > n.now_us RETURNING session_id",
      pg::Params().add(owner).add(std::int64_t{ttl_ms} * 1000));
  std::vector<std::string> held;
  for (int i = 0; i < renewed.rows(); ++i) held.push_back(renewed.text(i, 0));
  return held;
}

bool PgLeases::release(const std::string& session_id, const std::string& owner) {
  std::lock_guard lock(mutex_);
  return conn()
             .query("DELETE FROM session_leases WHERE session_id = $1 AND owner = $2",
                    pg::Params().add(session_id).add(owner))
             .affected() > 0;
}

}  // namespace pdr::storage::detail
