#include "sqlite_writer_sql.h"

#include <sqlite3.h>

#include "codec.h"

namespace pdr::storage::detail {

SqliteWriterSql::SqliteWriterSql(std::unique_ptr<Database> db)
    : db_(std::move(db)),
      insert_device_(*db_,
                     "INSERT INTO devices (id, created_unix_us) VALUES (?1, ?2) "
                     "ON CONFLICT (id) DO NOTHING"),
      insert_session_(*db_,
                      "INSERT INTO sessions (id, device_id, started_unix_us, status,"
                      " sample_rate_hz, placement, estimator_mode, settings_json,"
                      " anchor_lat_deg, anchor_lon_deg, anchor_alt_m, anchor_heading_rad)"
                      " VALUES (?1, ?2, ?3, 'active', ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)"),
      insert_live_revision_(*db_,
                            "INSERT INTO trajectory_revisions (session_pk, revision,"
                            " created_unix_us, estimator_mode, settings_json)"
                            " VALUES (?1, 1, ?2, ?3, ?4)"),
      // One statement for every partial update: a NULL parameter keeps the column.
      update_session_(*db_,
                      "UPDATE sessions SET status = COALESCE(?2, status),"
                      " ended_unix_us = COALESCE(?3, ended_unix_us),"
                      " calibration_json = COALESCE(?4, calibration_json),"
                      " anchor_lat_deg = COALESCE(?5, anchor_lat_deg),"
                      " anchor_lon_deg = COALESCE(?6, anchor_lon_deg),"
                      " anchor_alt_m = COALESCE(?7, anchor_alt_m),"
                      " anchor_heading_rad = COALESCE(?8, anchor_heading_rad),"
                      " clock_offset_us = COALESCE(?9, clock_offset_us) WHERE pk = ?1"),
      session_pk_(*db_, "SELECT pk FROM sessions WHERE id = ?1"),
      delete_session_(*db_, "DELETE FROM sessions WHERE pk = ?1"),
      last_sample_seq_(*db_,
                       "SELECT last_seq FROM sample_chunks WHERE session_pk = ?1"
                       " ORDER BY first_seq DESC LIMIT 1"),
      insert_sample_chunk_(*db_,
                           "INSERT INTO sample_chunks (session_pk, first_seq, last_seq,"
                           " first_t_us, last_t_us, data) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"),
      revision_exists_(*db_,
                       "SELECT 1 FROM trajectory_revisions WHERE session_pk = ?1"
                       " AND revision = ?2"),
      last_pose_t_(*db_,
                   "SELECT last_t_us FROM pose_chunks WHERE session_pk = ?1 AND revision = ?2"
                   " ORDER BY first_t_us DESC LIMIT 1"),
      insert_pose_chunk_(*db_,
                         "INSERT INTO pose_chunks (session_pk, revision, first_t_us,"
                         " last_t_us, pose_count, data) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"),
      insert_step_(*db_,
                   "INSERT INTO steps (session_pk, revision, step_index, t_us, x_m, y_m, z_m,"
                   " length_m) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)"
                   " ON CONFLICT DO NOTHING"),
      max_revision_(*db_,
                    "SELECT COALESCE(MAX(revision), 0) FROM trajectory_revisions"
                    " WHERE session_pk = ?1"),
      insert_revision_(*db_,
                       "INSERT INTO trajectory_revisions (session_pk, revision,"
                       " created_unix_us, estimator_mode, settings_json)"
                       " VALUES (?1, ?2, ?3, ?4, ?5)"),
      set_revision_(*db_, "UPDATE sessions SET revision = ?2 WHERE pk = ?1"),
      current_revision_(*db_, "SELECT revision FROM sessions WHERE pk = ?1"),
      delete_revision_(*db_,
                       "DELETE FROM trajectory_revisions WHERE session_pk = ?1"
                       " AND revision = ?2"),
      ended_before_(*db_,
                    "SELECT pk, id FROM sessions WHERE status != 'active'"
                    " AND COALESCE(ended_unix_us, started_unix_us) < ?1 LIMIT ?2"),
      raw_before_(*db_,
                  "SELECT pk, id FROM sessions WHERE status != 'active'"
                  " AND raw_purged_unix_us IS NULL"
                  " AND COALESCE(ended_unix_us, started_unix_us) < ?1 LIMIT ?2"),
      delete_raw_(*db_, "DELETE FROM sample_chunks WHERE session_pk = ?1"),
      mark_purged_(*db_, "UPDATE sessions SET raw_purged_unix_us = ?2 WHERE pk = ?1"),
      insert_token_(*db_,
                    "INSERT INTO tokens (id, secret_sha256, scope, device_id, label,"
                    " created_unix_us) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"),
      revoke_token_(*db_,
                    "UPDATE tokens SET revoked_unix_us = ?2 WHERE id = ?1"
                    " AND revoked_unix_us IS NULL"),
      probe_insert_(*db_, "INSERT INTO write_probe (filler) VALUES (zeroblob(4000))"),
      probe_delete_(*db_, "DELETE FROM write_probe") {}

std::int64_t SqliteWriterSql::insert_session(const NewSession& s) {
  insert_device_.use().bind(1, s.device_id).bind(2, s.started_unix_us).run();
  auto q = insert_session_.use();
  q.bind(1, s.id).bind(2, s.device_id).bind(3, s.started_unix_us).bind(4, s.sample_rate_hz);
  q.bind(5, s.placement).bind(6, s.estimator_mode).bind(7, s.settings_json);
  if (s.anchor) {
    q.bind(8, s.anchor->lat_deg).bind(9, s.anchor->lon_deg);
    q.bind(10, s.anchor->alt_m).bind(11, s.anchor->heading_rad);
  }
  q.run();
  const std::int64_t pk = db_->last_insert_rowid();
  insert_live_revision_.use()
      .bind(1, pk)
      .bind(2, s.started_unix_us)
      .bind(3, s.estimator_mode)
      .bind(4, s.settings_json)
      .run();
  return pk;
}

bool SqliteWriterSql::update_session(std::int64_t pk, const SessionUpdate& u) {
  auto q = update_session_.use();
  q.bind(1, pk);
  if (u.status) q.bind(2, std::string_view(to_string(*u.status)));
  q.bind(3, u.ended_unix_us).bind(4, u.calibration_json).bind(9, u.clock_offset_us);
  if (u.anchor) {
    q.bind(5, u.anchor->lat_deg).bind(6, u.anchor->lon_deg);
    q.bind(7, u.anchor->alt_m).bind(8, u.anchor->heading_rad);
  }
  q.run();
  return db_->changes() > 0;
}

std::optional<std::int64_t> SqliteWriterSql::session_pk(const std::string& session_id) {
  auto q = session_pk_.use();
  q.bind(1, session_id);
  if (!q.step()) return std::nullopt;
  return q.int64(0);
}

bool SqliteWriterSql::delete_session(std::int64_t pk) {
  delete_session_.use().bind(1, pk).run();
  return db_->changes() > 0;
}

std::optional<std::int64_t> SqliteWriterSql::last_sample_seq(std::int64_t pk) {
  auto q = last_sample_seq_.use();
  q.bind(1, pk);
  if (!q.step()) return std::nullopt;
  return q.int64(0);
}

void SqliteWriterSql::insert_sample_chunk(std::int64_t pk, std::int64_t first_seq,
                                    std::int64_t last_seq,
                                    std::span<const std::vector<ImuSample>> batches) {
  encode_samples(batches, blob_);
  insert_sample_chunk_.use()
      .bind(1, pk)
      .bind(2, first_seq)
      .bind(3, last_seq)
      .bind(4, batches.front().front().t_us)
      .bind(5, batches.back().back().t_us)
      .bind_blob(6, blob_)
      .run();
}

bool SqliteWriterSql::revision_exists(std::int64_t pk, std::int32_t revision) {
  auto q = revision_exists_.use();
  q.bind(1, pk).bind(2, revision);
  return q.step();
}

std::optional<std::int64_t> SqliteWriterSql::last_pose_t_us(std::int64_t pk, std::int32_t revision) {
  auto q = last_pose_t_.use();
  q.bind(1, pk).bind(2, revision);
  if (!q.step()) return std::nullopt;
  return q.int64(0);
}

void SqliteWriterSql::insert_pose_chunk(std::int64_t pk, std::int32_t revision,
                                  std::span<const Pose> poses) {
  encode_poses(poses, blob_);
  insert_pose_chunk_.use()
      .bind(1, pk)
      .bind(2, revision)
      .bind(3, poses.front().t_us)
      .bind(4, poses.back().t_us)
      .bind(5, static_cast<std::int64_t>(poses.size()))
      .bind_blob(6, blob_)
      .run();
}

std::int64_t SqliteWriterSql::insert_steps(std::int64_t pk, std::int32_t revision,
                                     std::span<const Step> steps) {
  std::int64_t inserted = 0;
  for (const Step& step : steps) {
    insert_step_.use()
        .bind(1, pk)
        .bind(2, revision)
        .bind(3, std::int64_t{step.index})
        .bind(4, step.t_us)
        .bind(5, step.p_nav_m.x)
        .bind(6, step.p_nav_m.y)
        .bind(7, step.p_nav_m.z)
        .bind(8, step.length_m)
        .run();
    inserted += db_->changes();
  }
  return inserted;
}

std::int32_t SqliteWriterSql::insert_revision(std::int64_t pk, std::int64_t created_unix_us,
                                        const std::string& estimator_mode,
                                        const std::string& settings_json) {
  std::int64_t highest = 0;
  {
    auto q = max_revision_.use();
    q.bind(1, pk);
    if (q.step()) highest = q.int64(0);
  }
  const auto revision = static_cast<std::int32_t>(highest + 1);
  insert_revision_.use()
      .bind(1, pk)
      .bind(2, revision)
      .bind(3, created_unix_us)
      .bind(4, estimator_mode)
      .bind(5, settings_json)
      .run();
  return revision;
}

void SqliteWriterSql::set_current_revision(std::int64_t pk, std::int32_t revision) {
  set_revision_.use().bind(1, pk).bind(2, revision).run();
}

std::int32_t SqliteWriterSql::current_revision(std::int64_t pk) {
  auto q = current_revision_.use();
  q.bind(1, pk);
  return q.step() ? static_cast<std::int32_t>(q.int64(0)) : kLiveRevision;
}

bool SqliteWriterSql::delete_revision(std::int64_t pk, std::int32_t revision) {
  delete_revision_.use().bind(1, pk).bind(2, revision).run();
  return db_->changes() > 0;
}

namespace {

std::vector<RetentionCandidate> candidates(Statement& statement, std::int64_t cutoff_unix_us,
                                           std::int64_t limit) {
  std::vector<RetentionCandidate> out;
  auto q = statement.use();
  q.bind(1, cutoff_unix_us).bind(2, limit);
  while (q.step()) out.push_back({q.int64(0), q.text(1)});
  return out;
}

}  // namespace

std::vector<RetentionCandidate> SqliteWriterSql::sessions_ended_before(std::int64_t cutoff_unix_us,
                                                                 std::int64_t limit) {
  return candidates(ended_before_, cutoff_unix_us, limit);
}

std::vector<RetentionCandidate> SqliteWriterSql::raw_to_purge_before(std::int64_t cutoff_unix_us,
                                                               std::int64_t limit) {
  return candidates(raw_before_, cutoff_unix_us, limit);
}

void SqliteWriterSql::purge_raw(std::int64_t pk, std::int64_t now_unix_us) {
  delete_raw_.use().bind(1, pk).run();
  mark_purged_.use().bind(1, pk).bind(2, now_unix_us).run();
}

void SqliteWriterSql::insert_token(const TokenInfo& info, std::span<const std::uint8_t> secret_sha256) {
  const std::string_view hash(reinterpret_cast<const char*>(secret_sha256.data()),
                              secret_sha256.size());
  insert_token_.use()
      .bind(1, info.id)
      .bind_blob(2, hash)
      .bind(3, std::string_view(to_string(info.scope)))
      .bind(4, info.device_id)
      .bind(5, info.label)
      .bind(6, info.created_unix_us)
      .run();
}

bool SqliteWriterSql::revoke_token(const std::string& token_id, std::int64_t now_unix_us) {
  revoke_token_.use().bind(1, token_id).bind(2, now_unix_us).run();
  return db_->changes() > 0;
}

void SqliteWriterSql::probe() {
  probe_insert_.use().run();
  probe_delete_.use().run();
}

void SqliteWriterSql::rollback_to_savepoint() noexcept {
  // Leaves the enclosing transaction open; only the item's own changes are undone.
  if (db_->in_transaction()) {
    sqlite3_exec(db_->handle(), "ROLLBACK TO item", nullptr, nullptr, nullptr);
    sqlite3_exec(db_->handle(), "RELEASE item", nullptr, nullptr, nullptr);
  }
}

void SqliteWriterSql::begin() {
  // IMMEDIATE takes the write lock now, so busy shows up here, not halfway through.
  db_->exec("BEGIN IMMEDIATE");
}

void SqliteWriterSql::commit() { db_->exec("COMMIT"); }

void SqliteWriterSql::rollback() noexcept {
  // SQLite may already have rolled back by itself (SQLITE_FULL, IOERR, BUSY during commit).
  if (db_->in_transaction()) sqlite3_exec(db_->handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void SqliteWriterSql::set_query_only(bool query_only) {
  db_->exec(query_only ? "PRAGMA query_only = 1" : "PRAGMA query_only = 0");
}

}  // namespace pdr::storage::detail
