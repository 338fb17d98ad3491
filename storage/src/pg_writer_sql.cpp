#include "pg_writer_sql.h"

#include <endian.h>

#include <algorithm>

#include "codec.h"

namespace pdr::storage::detail {
namespace {

/// Rows per multi-row INSERT: 6 parameters a row, far below libpq's 65,535.
constexpr std::size_t kRowsPerInsert = 1000;
/// Buffered rows that force a flush before the tick ends (bounds the buffer's memory).
constexpr std::size_t kMaxBufferedRows = 4000;

constexpr const char* kSampleColumns = "session_pk, first_seq, last_seq, first_t_us, last_t_us, data";
constexpr const char* kPoseColumns = "session_pk, revision, first_t_us, last_t_us, pose_count, data";

void put_be16(std::string& out, std::int16_t v) {
  const std::uint16_t be = htobe16(static_cast<std::uint16_t>(v));
  out.append(reinterpret_cast<const char*>(&be), sizeof be);
}
void put_be32(std::string& out, std::int32_t v) {
  const std::uint32_t be = htobe32(static_cast<std::uint32_t>(v));
  out.append(reinterpret_cast<const char*>(&be), sizeof be);
}
void put_be64(std::string& out, std::int64_t v) {
  const std::uint64_t be = htobe64(static_cast<std::uint64_t>(v));
  out.append(reinterpret_cast<const char*>(&be), sizeof be);
}

}  // namespace

PgWriterSql::PgWriterSql(pg::Connection connection, const PostgresOptions& options)
    : conn_(std::move(connection)),
      options_(options),
      backoff_(options.reconnect_min_ms) {}

void PgWriterSql::ensure_connected() {
  if (conn_.ok()) return;
  const Clock::time_point now = Clock::now();
  if (now < next_attempt_)
    throw StorageError(Errc::io_error, "database connection lost; reconnecting in " +
                                           std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(next_attempt_ - now).count()) + " ms");
  try {
    conn_.reconnect();
    if (query_only_) conn_.exec("SET default_transaction_read_only = on");
    backoff_ = std::chrono::milliseconds(options_.reconnect_min_ms);
  } catch (const StorageError&) {
    next_attempt_ = now + backoff_;
    backoff_ = std::min(backoff_ * 2, std::chrono::milliseconds(options_.reconnect_max_ms));
    throw;
  }
}

void PgWriterSql::begin() {
  ensure_connected();
  try {
    conn_.exec("BEGIN");
  } catch (const StorageError& error) {
    // A socket that died while idle (database restart) shows only now; nothing was sent in
    // this transaction yet, so one fresh connection may safely try again.
    if (error.code() != Errc::io_error || conn_.ok()) throw;
    next_attempt_ = {};
    ensure_connected();
    conn_.exec("BEGIN");
  }
}

void PgWriterSql::commit() {
  flush_pending();
  conn_.exec("COMMIT");
}

void PgWriterSql::rollback() noexcept {
  sample_rows_.clear();
  pose_rows_.clear();
  step_rows_.clear();
  if (!conn_.in_transaction()) return;
  try {
    conn_.exec("ROLLBACK");
  } catch (...) {
    // the server ends the transaction by itself when the connection goes
  }
}

void PgWriterSql::set_query_only(bool query_only) {
  query_only_ = query_only;
  ensure_connected();
  conn_.exec(query_only ? "SET default_transaction_read_only = on"
                        : "SET default_transaction_read_only = off");
}

pg::Result PgWriterSql::run(const std::string& sql, const pg::Params& params) {
  flush_pending();
  return conn_.query(sql, params);
}

// ---- buffered rows --------------------------------------------------------------------------

void PgWriterSql::flush_pending() {
  if (!sample_rows_.empty()) flush_chunks("sample_chunks", kSampleColumns, false, sample_rows_);
  if (!pose_rows_.empty()) flush_chunks("pose_chunks", kPoseColumns, true, pose_rows_);
  if (!step_rows_.empty()) flush_steps();
}

void PgWriterSql::flush_chunks(const char* table, const char* columns, bool int4_at_1_and_4,
                               std::vector<ChunkRow>& rows) {
  if (options_.bulk_write == BulkWrite::copy)
    copy_chunks(table, columns, int4_at_1_and_4, rows);
  else
    insert_chunks(table, columns, rows);
  rows.clear();
}

void PgWriterSql::insert_chunks(const char* table, const char* columns,
                                std::vector<ChunkRow>& rows) {
  for (std::size_t at = 0; at < rows.size(); at += kRowsPerInsert) {
    const std::size_t n = std::min(kRowsPerInsert, rows.size() - at);
    std::string sql = std::string("INSERT INTO ") + table + " (" + columns + ") VALUES ";
    params_.clear();
    for (std::size_t r = 0; r < n; ++r) {
      const ChunkRow& row = rows[at + r];
      const std::size_t p = r * 6;
      sql += r == 0 ? "(" : ",(";
      for (std::size_t c = 1; c <= 6; ++c) sql += (c > 1 ? ",$" : "$") + std::to_string(p + c);
      sql += ')';
      for (const std::int64_t key : row.key) params_.add(key);
      params_.add_bytea(row.data);
    }
    conn_.query(sql, params_);
  }
}

void PgWriterSql::copy_chunks(const char* table, const char* columns, bool int4_at_1_and_4,
                              std::vector<ChunkRow>& rows) {
  // COPY's binary format: signature, flags, header extension; per row the field count and
  // each field as length + big-endian value; a -1 trailer.
  buffer_.assign("PGCOPY\n\377\r\n\0", 11);
  put_be32(buffer_, 0);
  put_be32(buffer_, 0);
  for (const ChunkRow& row : rows) {
    put_be16(buffer_, 6);
    for (int c = 0; c < 5; ++c) {
      if (int4_at_1_and_4 && (c == 1 || c == 4)) {
        put_be32(buffer_, 4);
        put_be32(buffer_, static_cast<std::int32_t>(row.key[c]));
      } else {
        put_be32(buffer_, 8);
        put_be64(buffer_, row.key[c]);
      }
    }
    put_be32(buffer_, static_cast<std::int32_t>(row.data.size()));
    buffer_ += row.data;
  }
  put_be16(buffer_, -1);
  conn_.copy_in(std::string("COPY ") + table + " (" + columns + ") FROM STDIN (FORMAT binary)",
                buffer_);
}

void PgWriterSql::flush_steps() {
  for (std::size_t at = 0; at < step_rows_.size(); at += kRowsPerInsert) {
    const std::size_t n = std::min(kRowsPerInsert, step_rows_.size() - at);
    std::string sql =
        "INSERT INTO steps (session_pk, revision, step_index, t_us, x_m, y_m, z_m, length_m)"
        " VALUES ";
    params_.clear();
    for (std::size_t r = 0; r < n; ++r) {
      const StepRow& row = step_rows_[at + r];
      sql += r == 0 ? "(" : ",(";
      for (std::size_t c = 1; c <= 8; ++c) sql += (c > 1 ? ",$" : "$") + std::to_string(r * 8 + c);
      sql += ')';
      params_.add(row.pk).add(row.revision).add(std::int64_t{row.step.index}).add(row.step.t_us);
      params_.add(row.step.p_nav_m.x).add(row.step.p_nav_m.y).add(row.step.p_nav_m.z);
      params_.add(row.step.length_m);
    }
    // A re-sent step index is skipped (also a duplicate within this statement).
    conn_.query(sql + " ON CONFLICT DO NOTHING", params_);
  }
  step_rows_.clear();
}

void PgWriterSql::insert_sample_chunk(std::int64_t pk, std::int64_t first_seq,
                                      std::int64_t last_seq,
                                      std::span<const std::vector<ImuSample>> batches) {
  ChunkRow row{{pk, first_seq, last_seq, batches.front().front().t_us, batches.back().back().t_us},
               {}};
  encode_samples(batches, row.data);
  sample_rows_.push_back(std::move(row));
  if (sample_rows_.size() >= kMaxBufferedRows) flush_pending();
}

void PgWriterSql::insert_pose_chunk(std::int64_t pk, std::int32_t revision,
                                    std::span<const Pose> poses) {
  ChunkRow row{{pk, revision, poses.front().t_us, poses.back().t_us,
                static_cast<std::int64_t>(poses.size())},
               {}};
  encode_poses(poses, row.data);
  pose_rows_.push_back(std::move(row));
  if (pose_rows_.size() >= kMaxBufferedRows) flush_pending();
}

std::int64_t PgWriterSql::insert_steps(std::int64_t pk, std::int32_t revision,
                                       std::span<const Step> steps) {
  for (const Step& step : steps) step_rows_.push_back({pk, revision, step});
  if (step_rows_.size() >= kMaxBufferedRows) flush_pending();
  return static_cast<std::int64_t>(steps.size());
}

// ---- sessions -------------------------------------------------------------------------------

std::int64_t PgWriterSql::insert_session(const NewSession& s) {
  run("INSERT INTO devices (id, created_unix_us) VALUES ($1, $2) ON CONFLICT (id) DO NOTHING",
      pg::Params().add(s.device_id).add(s.started_unix_us));
  pg::Params p;
  p.add(s.id).add(s.device_id).add(s.started_unix_us).add(s.sample_rate_hz);
  p.add(s.placement).add(s.estimator_mode).add(s.settings_json);
  if (s.anchor)
    p.add(s.anchor->lat_deg).add(s.anchor->lon_deg).add(s.anchor->alt_m).add(s.anchor->heading_rad);
  else
    p.add_null_double().add_null_double().add_null_double().add_null_double();
  const std::int64_t pk =
      run("INSERT INTO sessions (id, device_id, started_unix_us, status, sample_rate_hz,"
          " placement, estimator_mode, settings_json, anchor_lat_deg, anchor_lon_deg,"
          " anchor_alt_m, anchor_heading_rad)"
          " VALUES ($1, $2, $3, 'active', $4, $5, $6, $7, $8, $9, $10, $11) RETURNING pk",
          p)
          .int64(0, 0);
  run("INSERT INTO trajectory_revisions (session_pk, revision, created_unix_us, estimator_mode,"
      " settings_json) VALUES ($1, 1, $2, $3, $4)",
      pg::Params().add(pk).add(s.started_unix_us).add(s.estimator_mode).add(s.settings_json));
  return pk;
}

bool PgWriterSql::update_session(std::int64_t pk, const SessionUpdate& u) {
  pg::Params p;
  p.add(pk);
  if (u.status)
    p.add(to_string(*u.status));
  else
    p.add_null_text();
  p.add(u.ended_unix_us).add(u.calibration_json);
  if (u.anchor)
    p.add(u.anchor->lat_deg).add(u.anchor->lon_deg).add(u.anchor->alt_m).add(u.anchor->heading_rad);
  else
    p.add_null_double().add_null_double().add_null_double().add_null_double();
  p.add(u.clock_offset_us);
  // One statement for every partial update: a NULL parameter keeps the column.
  return run("UPDATE sessions SET status = COALESCE($2, status),"
             " ended_unix_us = COALESCE($3, ended_unix_us),"
             " calibration_json = COALESCE($4, calibration_json),"
             " anchor_lat_deg = COALESCE($5, anchor_lat_deg),"
             " anchor_lon_deg = COALESCE($6, anchor_lon_deg),"
             " anchor_alt_m = COALESCE($7, anchor_alt_m),"
             " anchor_heading_rad = COALESCE($8, anchor_heading_rad),"
             " clock_offset_us = COALESCE($9, clock_offset_us) WHERE pk = $1",
             p)
             .affected() > 0;
}

std::optional<std::int64_t> PgWriterSql::session_pk(const std::string& session_id) {
  const pg::Result r = run("SELECT pk FROM sessions WHERE id = $1", pg::Params().add(session_id));
  if (r.rows() == 0) return std::nullopt;
  return r.int64(0, 0);
}

bool PgWriterSql::delete_session(std::int64_t pk) {
  return run("DELETE FROM sessions WHERE pk = $1", pg::Params().add(pk)).affected() > 0;
}

std::optional<std::int64_t> PgWriterSql::last_sample_seq(std::int64_t pk) {
  const pg::Result r = run(
      "SELECT last_seq FROM sample_chunks WHERE session_pk = $1 ORDER BY first_seq DESC LIMIT 1",
      pg::Params().add(pk));
  if (r.rows() == 0) return std::nullopt;
  return r.int64(0, 0);
}

// ---- revisions ------------------------------------------------------------------------------

bool PgWriterSql::revision_exists(std::int64_t pk, std::int32_t revision) {
  return run("SELECT 1 FROM trajectory_revisions WHERE session_pk = $1 AND revision = $2",
             pg::Params().add(pk).add(revision))
             .rows() > 0;
}

std::optional<std::int64_t> PgWriterSql::last_pose_t_us(std::int64_t pk, std::int32_t revision) {
  const pg::Result r = run(
      "SELECT last_t_us FROM pose_chunks WHERE session_pk = $1 AND revision = $2"
      " ORDER BY first_t_us DESC LIMIT 1",
      pg::Params().add(pk).add(revision));
  if (r.rows() == 0) return std::nullopt;
  return r.int64(0, 0);
}

std::int32_t PgWriterSql::insert_revision(std::int64_t pk, std::int64_t created_unix_us,
                                          const std::string& estimator_mode,
                                          const std::string& settings_json) {
  const std::int64_t highest =
      run("SELECT COALESCE(MAX(revision), 0) FROM trajectory_revisions WHERE session_pk = $1",
          pg::Params().add(pk))
          .int64(0, 0);
  const auto revision = static_cast<std::int32_t>(highest + 1);
  run("INSERT INTO trajectory_revisions (session_pk, revision, created_unix_us, estimator_mode,"
      " settings_json) VALUES ($1, $2, $3, $4, $5)",
      pg::Params().add(pk).add(revision).add(created_unix_us).add(estimator_mode).add(settings_json));
  return revision;
}

void PgWriterSql::set_current_revision(std::int64_t pk, std::int32_t revision) {
  run("UPDATE sessions SET revision = $2 WHERE pk = $1", pg::Params().add(pk).add(revision));
}

std::int32_t PgWriterSql::current_revision(std::int64_t pk) {
  const pg::Result r = run("SELECT revision FROM sessions WHERE pk = $1", pg::Params().add(pk));
  return r.rows() > 0 ? static_cast<std::int32_t>(r.int64(0, 0)) : kLiveRevision;
}

bool PgWriterSql::delete_revision(std::int64_t pk, std::int32_t revision) {
  return run("DELETE FROM trajectory_revisions WHERE session_pk = $1 AND revision = $2",
             pg::Params().add(pk).add(revision))
             .affected() > 0;
}

// ---- retention, tokens, probe ---------------------------------------------------------------

namespace {

std::vector<RetentionCandidate> candidates(const pg::Result& r) {
  std::vector<RetentionCandidate> out;
  for (int i = 0; i < r.rows(); ++i) out.push_back({r.int64(i, 0), r.text(i, 1)});
  return out;
}

}  // namespace

std::vector<RetentionCandidate> PgWriterSql::sessions_ended_before(std::int64_t cutoff_unix_us,
                                                                   std::int64_t limit) {
  return candidates(run("SELECT pk, id FROM sessions WHERE status <> 'active'"
                        " AND COALESCE(ended_unix_us, started_unix_us) < $1 LIMIT $2",
                        pg::Params().add(cutoff_unix_us).add(limit)));
}

std::vector<RetentionCandidate> PgWriterSql::raw_to_purge_before(std::int64_t cutoff_unix_us,
                                                                 std::int64_t limit) {
  return candidates(run("SELECT pk, id FROM sessions WHERE status <> 'active'"
                        " AND raw_purged_unix_us IS NULL"
                        " AND COALESCE(ended_unix_us, started_unix_us) < $1 LIMIT $2",
                        pg::Params().add(cutoff_unix_us).add(limit)));
}

void PgWriterSql::purge_raw(std::int64_t pk, std::int64_t now_unix_us) {
  run("DELETE FROM sample_chunks WHERE session_pk = $1", pg::Params().add(pk));
  run("UPDATE sessions SET raw_purged_unix_us = $2 WHERE pk = $1",
      pg::Params().add(pk).add(now_unix_us));
}

void PgWriterSql::insert_token(const TokenInfo& info,
                               std::span<const std::uint8_t> secret_sha256) {
  const std::string_view hash(reinterpret_cast<const char*>(secret_sha256.data()),
                              secret_sha256.size());
  pg::Params p;
  p.add(info.id).add_bytea(hash).add(to_string(info.scope)).add(info.device_id);
  p.add(info.label).add(info.created_unix_us);
  run("INSERT INTO tokens (id, secret_sha256, scope, device_id, label, created_unix_us)"
      " VALUES ($1, $2, $3, $4, $5, $6)",
      p);
}

bool PgWriterSql::revoke_token(const std::string& token_id, std::int64_t now_unix_us) {
  return run("UPDATE tokens SET revoked_unix_us = $2 WHERE id = $1 AND revoked_unix_us IS NULL",
             pg::Params().add(token_id).add(now_unix_us))
             .affected() > 0;
}

void PgWriterSql::probe() {
  run("INSERT INTO write_probe (filler) VALUES ($1)", pg::Params().add_bytea("probe"));
  run("DELETE FROM write_probe");
}

void PgWriterSql::savepoint() { run("SAVEPOINT item"); }

void PgWriterSql::release() { run("RELEASE SAVEPOINT item"); }

void PgWriterSql::rollback_to_savepoint() noexcept {
  if (!conn_.in_transaction()) return;
  try {
    conn_.exec("ROLLBACK TO SAVEPOINT item; RELEASE SAVEPOINT item");
  } catch (...) {
    // the enclosing transaction fails at its next statement, which reports the cause
  }
}

}  // namespace pdr::storage::detail
