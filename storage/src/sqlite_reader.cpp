#include "sqlite_reader.h"

#include <charconv>
#include <limits>

#include "codec.h"
#include "cursor.h"
#include "pdr/storage/downsample.h"

namespace pdr::storage::detail {
namespace {

constexpr std::int64_t kMaxInt64 = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kReaderMmapBytes = std::int64_t{1} << 30;  // address space, not memory

#define PDR_SESSION_COLUMNS                                                                  \
  "id, device_id, started_unix_us, ended_unix_us, status, sample_rate_hz, placement,"        \
  " estimator_mode, settings_json, calibration_json, anchor_lat_deg, anchor_lon_deg,"        \
  " anchor_alt_m, anchor_heading_rad, clock_offset_us, revision, raw_purged_unix_us, pk"

// Keyset pagination, newest first: rows strictly before the cursor's (started, pk).
#define PDR_LIST_FILTERS                                                                     \
  " (started_unix_us, pk) < (?1, ?2) AND (?3 IS NULL OR status = ?3)"                        \
  " AND (?4 IS NULL OR COALESCE(ended_unix_us, 9223372036854775807) >= ?4)"                  \
  " AND (?5 IS NULL OR started_unix_us <= ?5)"                                                \
  " ORDER BY started_unix_us DESC, pk DESC LIMIT ?6"

SessionInfo session_from_row(Statement::Use& q) {
  SessionInfo s;
  s.id = q.text(0);
  s.device_id = q.text(1);
  s.started_unix_us = q.int64(2);
  s.ended_unix_us = q.opt_int64(3);
  s.status = session_status_from_string(q.text(4)).value_or(SessionStatus::active);
  s.sample_rate_hz = q.real(5);
  s.placement = q.text(6);
  s.estimator_mode = q.text(7);
  s.settings_json = q.text(8);
  s.calibration_json = q.opt_text(9);
  if (!q.is_null(10))
    s.anchor = GeoAnchor{q.real(10), q.real(11), q.real(12), q.real(13)};
  s.clock_offset_us = q.opt_int64(14);
  s.revision = static_cast<std::int32_t>(q.int64(15));
  s.raw_purged_unix_us = q.opt_int64(16);
  return s;
}

TokenInfo token_from_row(Statement::Use& q) {
  TokenInfo t;
  t.id = q.text(0);
  t.scope = token_scope_from_string(q.text(1)).value_or(TokenScope::read);
  t.device_id = q.opt_text(2);
  t.label = q.text(3);
  t.created_unix_us = q.int64(4);
  t.revoked_unix_us = q.opt_int64(5);
  return t;
}

}  // namespace

SqliteReadConnection::SqliteReadConnection(const std::string& uri, int flags,
                                           std::int32_t busy_timeout_ms,
                                           const ReadLimits& limits)
    : db_(uri, flags),
      limits_(limits),
      session_by_id_(db_, "SELECT " PDR_SESSION_COLUMNS " FROM sessions WHERE id = ?1"),
      sessions_all_(db_, "SELECT " PDR_SESSION_COLUMNS " FROM sessions WHERE" PDR_LIST_FILTERS),
      sessions_of_device_(db_, "SELECT " PDR_SESSION_COLUMNS
                               " FROM sessions WHERE device_id = ?7 AND" PDR_LIST_FILTERS),
      key_of_(db_, "SELECT pk, revision FROM sessions WHERE id = ?1"),
      revision_exists_(db_,
                       "SELECT 1 FROM trajectory_revisions WHERE session_pk = ?1"
                       " AND revision = ?2"),
      sample_chunks_(db_,
                     "SELECT first_seq, last_seq, data FROM sample_chunks"
                     " WHERE session_pk = ?1 AND first_seq >= ?2 ORDER BY first_seq"),
      chunk_start_(db_,
                   "SELECT first_seq, last_seq FROM sample_chunks WHERE session_pk = ?1"
                   " AND first_seq <= ?2 ORDER BY first_seq DESC LIMIT 1"),
      last_seq_(db_,
                "SELECT last_seq FROM sample_chunks WHERE session_pk = ?1"
                " ORDER BY first_seq DESC LIMIT 1"),
      pose_chunks_(db_,
                   "SELECT data FROM pose_chunks WHERE session_pk = ?1 AND revision = ?2"
                   " AND first_t_us <= ?4 AND last_t_us >= ?3 ORDER BY first_t_us"),
      latest_pose_(db_,
                   "SELECT data FROM pose_chunks WHERE session_pk = ?1 AND revision = ?2"
                   " ORDER BY first_t_us DESC LIMIT 1"),
      steps_(db_,
             "SELECT step_index, t_us, x_m, y_m, z_m, length_m FROM steps"
             " WHERE session_pk = ?1 AND revision = ?2 AND t_us BETWEEN ?3 AND ?4"
             " ORDER BY step_index"),
      revisions_(db_,
                 "SELECT r.revision, r.created_unix_us, r.estimator_mode, r.settings_json,"
                 " r.revision = s.revision FROM trajectory_revisions r"
                 " JOIN sessions s ON s.pk = r.session_pk WHERE r.session_pk = ?1"
                 " ORDER BY r.revision"),
      token_by_hash_(db_,
                     "SELECT id, scope, device_id, label, created_unix_us, revoked_unix_us"
                     " FROM tokens WHERE secret_sha256 = ?1"),
      tokens_(db_,
              "SELECT id, scope, device_id, label, created_unix_us, revoked_unix_us"
              " FROM tokens ORDER BY created_unix_us, id") {
  db_.exec("PRAGMA busy_timeout = " + std::to_string(busy_timeout_ms));
  // Trajectory reads walk megabytes of overflow pages: mapped, the checkpointed file is read
  // without a pread per 4 KiB page (pages still in the WAL are read as before).
  db_.exec("PRAGMA mmap_size = " + std::to_string(kReaderMmapBytes));
  // A reader must never write, whatever the open flags allowed.
  db_.exec("PRAGMA query_only = 1");
}

std::optional<SessionInfo> SqliteReadConnection::get_session(const std::string& session_id) {
  auto q = session_by_id_.use();
  q.bind(1, session_id);
  if (!q.step()) return std::nullopt;
  return session_from_row(q);
}

SessionPage SqliteReadConnection::list_sessions(const SessionFilter& filter) {
  if (filter.limit < 1 || filter.limit > kMaxPageSize)
    throw StorageError(Errc::invalid_argument,
                       "limit " + std::to_string(filter.limit) + " is outside 1 .. 1000");
  const Cursor cursor = decode_cursor(filter.cursor);
  auto q = filter.device_id ? sessions_of_device_.use() : sessions_all_.use();
  q.bind(1, cursor.started_unix_us).bind(2, cursor.pk);
  if (filter.status) q.bind(3, std::string_view(to_string(*filter.status)));
  q.bind(4, filter.from_unix_us).bind(5, filter.to_unix_us);
  q.bind(6, std::int64_t{filter.limit} + 1);  // one more row says whether a next page exists
  if (filter.device_id) q.bind(7, *filter.device_id);
  SessionPage page;
  std::int64_t last_pk = 0;
  while (q.step()) {
    if (page.sessions.size() == static_cast<std::size_t>(filter.limit)) {
      page.next_cursor = encode_cursor(page.sessions.back().started_unix_us, last_pk);
      break;
    }
    page.sessions.push_back(session_from_row(q));
    last_pk = q.int64(17);
  }
  return page;
}

std::optional<SqliteReadConnection::SessionKey> SqliteReadConnection::key_of(const std::string& session_id) {
  auto q = key_of_.use();
  q.bind(1, session_id);
  if (!q.step()) return std::nullopt;
  return SessionKey{q.int64(0), static_cast<std::int32_t>(q.int64(1))};
}

SqliteReadConnection::SessionKey SqliteReadConnection::resolve(const std::string& session_id,
                                                   std::optional<std::int32_t> revision) {
  std::optional<SessionKey> key = key_of(session_id);
  if (!key) throw StorageError(Errc::not_found, "session " + session_id);
  if (revision && *revision != key->revision) {
    auto q = revision_exists_.use();
    q.bind(1, key->pk).bind(2, *revision);
    if (!q.step())
      throw StorageError(Errc::not_found, "revision " + std::to_string(*revision) +
                                              " of session " + session_id);
    key->revision = *revision;
  }
  return *key;
}

std::vector<SampleChunk> SqliteReadConnection::read_samples(const std::string& session_id,
                                                      std::int64_t from_seq,
                                                      std::int64_t max_samples) {
  ReadTransaction snapshot(db_);
  const std::optional<SessionKey> key = key_of(session_id);
  if (!key) throw StorageError(Errc::not_found, "session " + session_id);
  std::int64_t start = from_seq;
  {
    auto q = chunk_start_.use();
    q.bind(1, key->pk).bind(2, from_seq);
    if (q.step() && q.int64(1) >= from_seq) start = q.int64(0);  // the chunk holding from_seq
  }
  std::vector<SampleChunk> chunks;
  std::int64_t total = 0;
  auto q = sample_chunks_.use();
  q.bind(1, key->pk).bind(2, start);
  while (total < max_samples && q.step()) {
    SampleChunk chunk{q.int64(0), q.int64(1), {}};
    decode_samples(q.blob(2), chunk.samples);
    total += static_cast<std::int64_t>(chunk.samples.size());
    chunks.push_back(std::move(chunk));
  }
  return chunks;
}

std::optional<std::int64_t> SqliteReadConnection::last_sequence(const std::string& session_id) {
  ReadTransaction snapshot(db_);
  const std::optional<SessionKey> key = key_of(session_id);
  if (!key) throw StorageError(Errc::not_found, "session " + session_id);
  auto q = last_seq_.use();
  q.bind(1, key->pk);
  if (!q.step()) return std::nullopt;
  return q.int64(0);
}

Trajectory SqliteReadConnection::read_trajectory(const TrajectoryQuery& query) {
  if (query.max_points < 0)
    throw StorageError(Errc::invalid_argument, "max_points must not be negative");
  const std::int64_t from_t_us = query.from_t_us.value_or(std::numeric_limits<std::int64_t>::min());
  const std::int64_t to_t_us = query.to_t_us.value_or(kMaxInt64);
  ReadTransaction snapshot(db_);
  const SessionKey key = resolve(query.session_id, query.revision);
  Trajectory out;
  out.revision = key.revision;
  auto q = pose_chunks_.use();
  q.bind(1, key.pk).bind(2, key.revision).bind(3, from_t_us).bind(4, to_t_us);
  while (q.step()) {
    const std::size_t before = out.poses.size();
    decode_poses(q.blob(0), out.poses);
    if (out.poses.size() == before) continue;
    // Only the chunks at either end of the range can hold poses outside it.
    if (out.poses[before].t_us < from_t_us || out.poses.back().t_us > to_t_us)
      std::erase_if(out.poses, [&](const Pose& p) { return p.t_us < from_t_us || p.t_us > to_t_us; });
    if (static_cast<std::int64_t>(out.poses.size()) > limits_.max_query_poses)
      throw StorageError(Errc::too_large, "more than " + std::to_string(limits_.max_query_poses) +
                                              " poses in the range: narrow it");
  }
  out.total_poses = static_cast<std::int64_t>(out.poses.size());
  if (query.max_points > 0)
    out.poses = downsample_keep_shape(out.poses, static_cast<std::size_t>(query.max_points));
  return out;
}

std::optional<Pose> SqliteReadConnection::latest_pose(const std::string& session_id,
                                                std::optional<std::int32_t> revision) {
  ReadTransaction snapshot(db_);
  const SessionKey key = resolve(session_id, revision);
  auto q = latest_pose_.use();
  q.bind(1, key.pk).bind(2, key.revision);
  if (!q.step()) return std::nullopt;
  return decode_last_pose(q.blob(0));
}

std::vector<Step> SqliteReadConnection::read_steps(const std::string& session_id,
                                             std::optional<std::int32_t> revision,
                                             std::optional<std::int64_t> from_t_us,
                                             std::optional<std::int64_t> to_t_us) {
  ReadTransaction snapshot(db_);
  const SessionKey key = resolve(session_id, revision);
  std::vector<Step> steps;
  auto q = steps_.use();
  q.bind(1, key.pk).bind(2, key.revision);
  q.bind(3, from_t_us.value_or(std::numeric_limits<std::int64_t>::min()));
  q.bind(4, to_t_us.value_or(kMaxInt64));
  while (q.step()) {
    Step step;
    step.index = static_cast<std::uint32_t>(q.int64(0));
    step.t_us = q.int64(1);
    step.p_nav_m = {q.real(2), q.real(3), q.real(4)};
    step.length_m = q.real(5);
    steps.push_back(step);
  }
  return steps;
}

std::vector<RevisionInfo> SqliteReadConnection::list_revisions(const std::string& session_id) {
  ReadTransaction snapshot(db_);
  const std::optional<SessionKey> key = key_of(session_id);
  if (!key) throw StorageError(Errc::not_found, "session " + session_id);
  std::vector<RevisionInfo> revisions;
  auto q = revisions_.use();
  q.bind(1, key->pk);
  while (q.step())
    revisions.push_back({static_cast<std::int32_t>(q.int64(0)), q.int64(1), q.text(2), q.text(3),
                         q.int64(4) != 0});
  return revisions;
}

std::optional<TokenInfo> SqliteReadConnection::token_by_hash(std::string_view secret_sha256) {
  auto q = token_by_hash_.use();
  q.bind_blob(1, secret_sha256);
  if (!q.step()) return std::nullopt;
  return token_from_row(q);
}

std::vector<TokenInfo> SqliteReadConnection::list_tokens() {
  std::vector<TokenInfo> tokens;
  auto q = tokens_.use();
  while (q.step()) tokens.push_back(token_from_row(q));
  return tokens;
}

std::string SqliteReadConnection::integrity_check() {
  return db_.query_text("PRAGMA integrity_check");
}

}  // namespace pdr::storage::detail
