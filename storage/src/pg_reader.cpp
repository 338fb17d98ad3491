#include "pg_reader.h"

#include <algorithm>
#include <limits>

#include "codec.h"
#include "cursor.h"
#include "pdr/storage/downsample.h"

namespace pdr::storage::detail {
namespace {

constexpr std::int64_t kMinInt64 = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kMaxInt64 = std::numeric_limits<std::int64_t>::max();
/// read_samples fetches chunks in pages of this many rows until it has enough samples.
constexpr std::int64_t kChunksPerPage = 64;

#define PDR_PG_SESSION_COLUMNS                                                               \
  "id, device_id, started_unix_us, ended_unix_us, status, sample_rate_hz, placement,"        \
  " estimator_mode, settings_json, calibration_json, anchor_lat_deg, anchor_lon_deg,"        \
  " anchor_alt_m, anchor_heading_rad, clock_offset_us, revision, raw_purged_unix_us, pk"

// Keyset pagination, newest first: rows strictly before the cursor's (started, pk).
#define PDR_PG_LIST_FILTERS                                                                  \
  " (started_unix_us, pk) < ($1, $2) AND ($3::text IS NULL OR status = $3)"                  \
  " AND ($4::bigint IS NULL OR COALESCE(ended_unix_us, 9223372036854775807) >= $4)"          \
  " AND ($5::bigint IS NULL OR started_unix_us <= $5)"                                        \
  " ORDER BY started_unix_us DESC, pk DESC LIMIT $6"

SessionInfo session_from_row(const pg::Result& r, int i) {
  SessionInfo s;
  s.id = r.text(i, 0);
  s.device_id = r.text(i, 1);
  s.started_unix_us = r.int64(i, 2);
  s.ended_unix_us = r.opt_int64(i, 3);
  s.status = session_status_from_string(r.text(i, 4)).value_or(SessionStatus::active);
  s.sample_rate_hz = r.real(i, 5);
  s.placement = r.text(i, 6);
  s.estimator_mode = r.text(i, 7);
  s.settings_json = r.text(i, 8);
  s.calibration_json = r.opt_text(i, 9);
  if (!r.is_null(i, 10))
    s.anchor = GeoAnchor{r.real(i, 10), r.real(i, 11), r.real(i, 12), r.real(i, 13)};
  s.clock_offset_us = r.opt_int64(i, 14);
  s.revision = static_cast<std::int32_t>(r.int64(i, 15));
  s.raw_purged_unix_us = r.opt_int64(i, 16);
  return s;
}

TokenInfo token_from_row(const pg::Result& r, int i) {
  TokenInfo t;
  t.id = r.text(i, 0);
  t.scope = token_scope_from_string(r.text(i, 1)).value_or(TokenScope::read);
  t.device_id = r.opt_text(i, 2);
  t.label = r.text(i, 3);
  t.created_unix_us = r.int64(i, 4);
  t.revoked_unix_us = r.opt_int64(i, 5);
  return t;
}

}  // namespace

PgReadConnection::PgReadConnection(pg::Connection connection, const PostgresOptions& options)
    : conn_(std::move(connection)), options_(options) {}

pg::Connection& PgReadConnection::conn() {
  if (conn_.ok()) return conn_;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_attempt_)
    throw StorageError(Errc::io_error, "database connection lost (reconnecting)");
  next_attempt_ = now + std::chrono::milliseconds(options_.reconnect_min_ms);
  conn_.reconnect();
  return conn_;
}

template <typename F>
auto PgReadConnection::snapshot(F&& read) {
  pg::Connection& c = conn();
  c.exec("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY");
  try {
    auto result = read(c);
    c.exec("COMMIT");
    return result;
  } catch (...) {
    if (c.in_transaction()) {
      try {
        c.exec("ROLLBACK");
      } catch (const StorageError&) {
        // connection gone: the server ended the transaction
      }
    }
    throw;
  }
}

std::optional<SessionInfo> PgReadConnection::get_session(const std::string& session_id) {
  const pg::Result r = conn().query("SELECT " PDR_PG_SESSION_COLUMNS " FROM sessions WHERE id = $1",
                                    pg::Params().add(session_id));
  if (r.rows() == 0) return std::nullopt;
  return session_from_row(r, 0);
}

SessionPage PgReadConnection::list_sessions(const SessionFilter& filter) {
  if (filter.limit < 1 || filter.limit > kMaxPageSize)
    throw StorageError(Errc::invalid_argument,
                       "limit " + std::to_string(filter.limit) + " is outside 1 .. 1000");
  const Cursor cursor = decode_cursor(filter.cursor);
  pg::Params p;
  p.add(cursor.started_unix_us).add(cursor.pk);
  if (filter.status)
    p.add(to_string(*filter.status));
  else
    p.add_null_text();
  p.add(filter.from_unix_us).add(filter.to_unix_us);
  p.add(std::int64_t{filter.limit} + 1);  // one more row says whether a next page exists
  std::string sql = "SELECT " PDR_PG_SESSION_COLUMNS " FROM sessions WHERE" PDR_PG_LIST_FILTERS;
  if (filter.device_id) {
    p.add(*filter.device_id);
    sql = "SELECT " PDR_PG_SESSION_COLUMNS
          " FROM sessions WHERE device_id = $7 AND" PDR_PG_LIST_FILTERS;
  }
  const pg::Result r = conn().query(sql, p);
  SessionPage page;
  for (int i = 0; i < r.rows(); ++i) {
    if (page.sessions.size() == static_cast<std::size_t>(filter.limit)) {
      page.next_cursor = encode_cursor(page.sessions.back().started_unix_us, r.int64(i - 1, 17));
      break;
    }
    page.sessions.push_back(session_from_row(r, i));
  }
  return page;
}

std::optional<PgReadConnection::SessionKey> PgReadConnection::key_of(
    const std::string& session_id) {
  const pg::Result r =
      conn_.query("SELECT pk, revision FROM sessions WHERE id = $1", pg::Params().add(session_id));
  if (r.rows() == 0) return std::nullopt;
  return SessionKey{r.int64(0, 0), static_cast<std::int32_t>(r.int64(0, 1))};
}

PgReadConnection::SessionKey PgReadConnection::resolve(const std::string& session_id,
                                                       std::optional<std::int32_t> revision) {
  std::optional<SessionKey> key = key_of(session_id);
  if (!key) throw StorageError(Errc::not_found, "session " + session_id);
  if (revision && *revision != key->revision) {
    const pg::Result r =
        conn_.query("SELECT 1 FROM trajectory_revisions WHERE session_pk = $1 AND revision = $2",
                    pg::Params().add(key->pk).add(*revision));
    if (r.rows() == 0)
      throw StorageError(Errc::not_found, "revision " + std::to_string(*revision) +
                                              " of session " + session_id);
    key->revision = *revision;
  }
  return *key;
}

std::vector<SampleChunk> PgReadConnection::read_samples(const std::string& session_id,
                                                        std::int64_t from_seq,
                                                        std::int64_t max_samples) {
  return snapshot([&](pg::Connection& c) {
    const std::optional<SessionKey> key = key_of(session_id);
    if (!key) throw StorageError(Errc::not_found, "session " + session_id);
    std::int64_t start = from_seq;
    {
      const pg::Result r = c.query(
          "SELECT first_seq, last_seq FROM sample_chunks WHERE session_pk = $1"
          " AND first_seq <= $2 ORDER BY first_seq DESC LIMIT 1",
          pg::Params().add(key->pk).add(from_seq));
      if (r.rows() > 0 && r.int64(0, 1) >= from_seq) start = r.int64(0, 0);  // holds from_seq
    }
    std::vector<SampleChunk> chunks;
    std::int64_t total = 0;
    while (total < max_samples) {
      const pg::Result r = c.query(
          "SELECT first_seq, last_seq, data FROM sample_chunks WHERE session_pk = $1"
          " AND first_seq >= $2 ORDER BY first_seq LIMIT $3",
          pg::Params().add(key->pk).add(start).add(kChunksPerPage));
      for (int i = 0; i < r.rows() && total < max_samples; ++i) {
        SampleChunk chunk{r.int64(i, 0), r.int64(i, 1), {}};
        decode_samples(r.bytes(i, 2), chunk.samples);
        total += static_cast<std::int64_t>(chunk.samples.size());
        start = chunk.first_seq + 1;
        chunks.push_back(std::move(chunk));
      }
      if (r.rows() < kChunksPerPage) break;
    }
    return chunks;
  });
}

std::optional<std::int64_t> PgReadConnection::last_sequence(const std::string& session_id) {
  const pg::Result r = conn().query(
      "SELECT s.pk, (SELECT c.last_seq FROM sample_chunks c WHERE c.session_pk = s.pk"
      " ORDER BY c.first_seq DESC LIMIT 1) FROM sessions s WHERE s.id = $1",
      pg::Params().add(session_id));
  if (r.rows() == 0) throw StorageError(Errc::not_found, "session " + session_id);
  return r.opt_int64(0, 1);
}

Trajectory PgReadConnection::read_trajectory(const TrajectoryQuery& query) {
  if (query.max_points < 0)
    throw StorageError(Errc::invalid_argument, "max_points must not be negative");
  const std::int64_t from_t_us = query.from_t_us.value_or(kMinInt64);
  const std::int64_t to_t_us = query.to_t_us.value_or(kMaxInt64);
  Trajectory out = snapshot([&](pg::Connection& c) {
    const SessionKey key = resolve(query.session_id, query.revision);
    Trajectory t;
    t.revision = key.revision;
    const pg::Result r = c.query(
        "SELECT data FROM pose_chunks WHERE session_pk = $1 AND revision = $2"
        " AND first_t_us <= $4 AND last_t_us >= $3 ORDER BY first_t_us",
        pg::Params().add(key.pk).add(key.revision).add(from_t_us).add(to_t_us));
    for (int i = 0; i < r.rows(); ++i) {
      const std::size_t before = t.poses.size();
      decode_poses(r.bytes(i, 0), t.poses);
      if (t.poses.size() == before) continue;
      // Only the chunks at either end of the range can hold poses outside it.
      if (t.poses[before].t_us < from_t_us || t.poses.back().t_us > to_t_us)
        std::erase_if(t.poses,
                      [&](const Pose& p) { return p.t_us < from_t_us || p.t_us > to_t_us; });
      if (static_cast<std::int64_t>(t.poses.size()) > options_.max_query_poses)
        throw StorageError(Errc::too_large, "more than " +
                                                std::to_string(options_.max_query_poses) +
                                                " poses in the range: narrow it");
    }
    return t;
  });
  out.total_poses = static_cast<std::int64_t>(out.poses.size());
  if (query.max_points > 0)
    out.poses = downsample_keep_shape(out.poses, static_cast<std::size_t>(query.max_points));
  return out;
}

std::optional<Pose> PgReadConnection::latest_pose(const std::string& session_id,
                                                  std::optional<std::int32_t> revision) {
  return snapshot([&](pg::Connection& c) -> std::optional<Pose> {
    const SessionKey key = resolve(session_id, revision);
    const pg::Result r = c.query(
        "SELECT data FROM pose_chunks WHERE session_pk = $1 AND revision = $2"
        " ORDER BY first_t_us DESC LIMIT 1",
        pg::Params().add(key.pk).add(key.revision));
    if (r.rows() == 0) return std::nullopt;
    return decode_last_pose(r.bytes(0, 0));
  });
}

std::vector<Step> PgReadConnection::read_steps(const std::string& session_id,
                                               std::optional<std::int32_t> revision,
                                               std::optional<std::int64_t> from_t_us,
                                               std::optional<std::int64_t> to_t_us) {
  return snapshot([&](pg::Connection& c) {
    const SessionKey key = resolve(session_id, revision);
    const pg::Result r = c.query(
        "SELECT step_index, t_us, x_m, y_m, z_m, length_m FROM steps"
        " WHERE session_pk = $1 AND revision = $2 AND t_us BETWEEN $3 AND $4"
        " ORDER BY step_index",
        pg::Params().add(key.pk).add(key.revision).add(from_t_us.value_or(kMinInt64))
            .add(to_t_us.value_or(kMaxInt64)));
    std::vector<Step> steps;
    for (int i = 0; i < r.rows(); ++i) {
      Step step;
      step.index = static_cast<std::uint32_t>(r.int64(i, 0));
      step.t_us = r.int64(i, 1);
      step.p_nav_m = {r.real(i, 2), r.real(i, 3), r.real(i, 4)};
      step.length_m = r.real(i, 5);
      steps.push_back(step);
    }
    return steps;
  });
}

std::vector<RevisionInfo> PgReadConnection::list_revisions(const std::string& session_id) {
  return snapshot([&](pg::Connection& c) {
    const std::optional<SessionKey> key = key_of(session_id);
    if (!key) throw StorageError(Errc::not_found, "session " + session_id);
    const pg::Result r = c.query(
        "SELECT r.revision, r.created_unix_us, r.estimator_mode, r.settings_json,"
        " r.revision = s.revision FROM trajectory_revisions r"
        " JOIN sessions s ON s.pk = r.session_pk WHERE r.session_pk = $1 ORDER BY r.revision",
        pg::Params().add(key->pk));
    std::vector<RevisionInfo> revisions;
    for (int i = 0; i < r.rows(); ++i)
      revisions.push_back({static_cast<std::int32_t>(r.int64(i, 0)), r.int64(i, 1), r.text(i, 2),
                           r.text(i, 3), r.boolean(i, 4)});
    return revisions;
  });
}

std::optional<TokenInfo> PgReadConnection::token_by_hash(std::string_view secret_sha256) {
  const pg::Result r = conn().query(
      "SELECT id, scope, device_id, label, created_unix_us, revoked_unix_us FROM tokens"
      " WHERE secret_sha256 = $1",
      pg::Params().add_bytea(secret_sha256));
  if (r.rows() == 0) return std::nullopt;
  return token_from_row(r, 0);
}

std::vector<TokenInfo> PgReadConnection::list_tokens() {
  const pg::Result r = conn().query(
      "SELECT id, scope, device_id, label, created_unix_us, revoked_unix_us FROM tokens"
      " ORDER BY created_unix_us, id");
  std::vector<TokenInfo> tokens;
  for (int i = 0; i < r.rows(); ++i) tokens.push_back(token_from_row(r, i));
  return tokens;
}

}  // namespace pdr::storage::detail
