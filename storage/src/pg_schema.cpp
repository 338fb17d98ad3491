#include "pg_schema.h"

#include <chrono>
#include <string>
#include <vector>

namespace pdr::storage::detail::pg {
namespace {

struct Migration {
  std::int32_t version;
  const char* description;
  const char* sql;
};

// An arbitrary constant: the advisory lock key that serialises migrations across nodes.
constexpr std::int64_t kMigrationLockKey = 0x7064725f6d696772;  // "pdr_migr"

// Same layout as SQLite's version 1; BIGINT where SQLite says INTEGER, BYTEA for BLOB.
constexpr const char* kV1 = R"sql(
CREATE TABLE devices (
  id              TEXT PRIMARY KEY,
  created_unix_us BIGINT NOT NULL
);

CREATE TABLE sessions (
  pk                  BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  id                  TEXT NOT NULL UNIQUE,
  device_id           TEXT NOT NULL REFERENCES devices(id),
  started_unix_us     BIGINT NOT NULL,
  ended_unix_us       BIGINT,
  status              TEXT NOT NULL CHECK (status IN ('active', 'closed', 'interrupted')),
  sample_rate_hz      DOUBLE PRECISION NOT NULL,
  placement           TEXT NOT NULL,
  estimator_mode      TEXT NOT NULL,
  settings_json       TEXT NOT NULL,
  calibration_json    TEXT,
  anchor_lat_deg      DOUBLE PRECISION,
  anchor_lon_deg      DOUBLE PRECISION,
  anchor_alt_m        DOUBLE PRECISION,
  anchor_heading_rad  DOUBLE PRECISION,
  clock_offset_us     BIGINT,
  revision            INTEGER NOT NULL DEFAULT 1,
  raw_purged_unix_us  BIGINT
);
CREATE INDEX sessions_by_start ON sessions (started_unix_us, pk);
CREATE INDEX sessions_by_device ON sessions (device_id, started_unix_us, pk);
CREATE INDEX sessions_by_status ON sessions (status, started_unix_us);

CREATE TABLE sample_chunks (
  session_pk  BIGINT NOT NULL REFERENCES sessions(pk) ON DELETE CASCADE,
  first_seq   BIGINT NOT NULL,
  last_seq    BIGINT NOT NULL,
  first_t_us  BIGINT NOT NULL,
  last_t_us   BIGINT NOT NULL,
  data        BYTEA NOT NULL,
  PRIMARY KEY (session_pk, first_seq)
);
-- IEEE doubles hardly compress: skip TOAST's pglz attempt on every chunk (CPU on insert).
ALTER TABLE sample_chunks ALTER COLUMN data SET STORAGE EXTERNAL;

CREATE TABLE trajectory_revisions (
  session_pk      BIGINT NOT NULL REFERENCES sessions(pk) ON DELETE CASCADE,
  revision        INTEGER NOT NULL,
  created_unix_us BIGINT NOT NULL,
  estimator_mode  TEXT NOT NULL,
  settings_json   TEXT NOT NULL,
  PRIMARY KEY (session_pk, revision)
);

CREATE TABLE pose_chunks (
  session_pk  BIGINT NOT NULL,
  revision    INTEGER NOT NULL,
  first_t_us  BIGINT NOT NULL,
  last_t_us   BIGINT NOT NULL,
  pose_count  INTEGER NOT NULL,
  data        BYTEA NOT NULL,
  FOREIGN KEY (session_pk, revision)
    REFERENCES trajectory_revisions (session_pk, revision) ON DELETE CASCADE
);
CREATE INDEX pose_chunks_by_time ON pose_chunks (session_pk, revision, first_t_us, last_t_us);
ALTER TABLE pose_chunks ALTER COLUMN data SET STORAGE EXTERNAL;

CREATE TABLE steps (
  session_pk  BIGINT NOT NULL,
  revision    INTEGER NOT NULL,
  step_index  BIGINT NOT NULL,
  t_us        BIGINT NOT NULL,
  x_m         DOUBLE PRECISION NOT NULL,
  y_m         DOUBLE PRECISION NOT NULL,
  z_m         DOUBLE PRECISION NOT NULL,
  length_m    DOUBLE PRECISION NOT NULL,
  PRIMARY KEY (session_pk, revision, step_index),
  FOREIGN KEY (session_pk, revision)
    REFERENCES trajectory_revisions (session_pk, revision) ON DELETE CASCADE
);

CREATE TABLE tokens (
  id              TEXT PRIMARY KEY,
  secret_sha256   BYTEA NOT NULL UNIQUE,
  scope           TEXT NOT NULL CHECK (scope IN ('ingest', 'read', 'admin')),
  device_id       TEXT,
  label           TEXT NOT NULL DEFAULT '',
  created_unix_us BIGINT NOT NULL,
  revoked_unix_us BIGINT
);

CREATE TABLE write_probe (filler BYTEA);
)sql";

// Which node runs a session's estimator when several share the database. Expiry is on the
// database's clock, so the nodes' clocks never matter.
constexpr const char* kV2 = R"sql(
CREATE TABLE session_leases (
  session_id       TEXT PRIMARY KEY REFERENCES sessions(id) ON DELETE CASCADE,
  owner            TEXT NOT NULL,
  acquired_unix_us BIGINT NOT NULL,
  expires_unix_us  BIGINT NOT NULL
);
CREATE INDEX session_leases_by_owner ON session_leases (owner);
)sql";

const std::vector<Migration>& migrations() {
  static const std::vector<Migration> all = {
      {1, "devices, sessions, sample and pose chunks, steps, revisions, tokens", kV1},
      {2, "session leases (one node runs a session's estimator at a time)", kV2},
  };
  return all;
}

std::int64_t now_unix_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

std::int32_t latest_schema_version() { return migrations().back().version; }

void migrate(Connection& c) {
  c.exec("BEGIN");
  try {
    c.query("SELECT pg_advisory_xact_lock($1)", Params().add(kMigrationLockKey));
    c.exec(
        "CREATE TABLE IF NOT EXISTS schema_migrations ("
        " version INTEGER PRIMARY KEY, description TEXT NOT NULL,"
        " applied_unix_us BIGINT NOT NULL)");
    const std::int64_t version =
        c.query("SELECT COALESCE(MAX(version), 0)::bigint FROM schema_migrations").int64(0, 0);
    if (version > latest_schema_version())
      throw StorageError(Errc::schema_too_new,
                         "database schema version " + std::to_string(version) +
                             " is newer than this build's " +
                             std::to_string(latest_schema_version()) +
                             ": upgrade pdr-server (or point it at another database)");
    for (const Migration& migration : migrations()) {
      if (migration.version <= version) continue;
      c.exec(migration.sql);
      c.query(
          "INSERT INTO schema_migrations (version, description, applied_unix_us)"
          " VALUES ($1, $2, $3)",
          Params().add(migration.version).add(migration.description).add(now_unix_us()));
    }
    c.exec("COMMIT");
  } catch (...) {
    if (c.in_transaction()) {
      try {
        c.exec("ROLLBACK");
      } catch (const StorageError&) {
        // the connection is gone: the server rolled back by itself
      }
    }
    throw;
  }
}

}  // namespace pdr::storage::detail::pg
