// The PostgreSQL read side: each read is one statement, or several inside one REPEATABLE READ
// READ ONLY transaction (one snapshot). A connection lost since the last read is re-opened
// before the next (at most once per reconnect_min_ms); while the database is away, reads fail
// with io_error (the REST API answers 503).
// Thread safety: a connection belongs to the thread that leased it from the ReaderPool.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "pdr/storage/postgres_store.h"
#include "pg.h"
#include "reader.h"

namespace pdr::storage::detail {

class PgReadConnection final : public ReadConnection {
 public:
  PgReadConnection(pg::Connection connection, const PostgresOptions& options);

  std::optional<SessionInfo> get_session(const std::string& session_id) override;
  SessionPage list_sessions(const SessionFilter& filter) override;
  std::vector<SampleChunk> read_samples(const std::string& session_id, std::int64_t from_seq,
                                        std::int64_t max_samples) override;
  std::optional<std::int64_t> last_sequence(const std::string& session_id) override;
  Trajectory read_trajectory(const TrajectoryQuery& query) override;
  std::optional<Pose> latest_pose(const std::string& session_id,
                                  std::optional<std::int32_t> revision) override;
  std::vector<Step> read_steps(const std::string& session_id, std::optional<std::int32_t> revision,
                               std::optional<std::int64_t> from_t_us,
                               std::optional<std::int64_t> to_t_us) override;
  std::vector<RevisionInfo> list_revisions(const std::string& session_id) override;
  std::optional<TokenInfo> token_by_hash(std::string_view secret_sha256) override;
  std::vector<TokenInfo> list_tokens() override;

 private:
  struct SessionKey {
    std::int64_t pk = 0;
    std::int32_t revision = 0;  ///< current
  };
  /// Reconnects first if the connection was lost (throws io_error while it cannot).
  pg::Connection& conn();
  std::optional<SessionKey> key_of(const std::string& session_id);
  SessionKey resolve(const std::string& session_id, std::optional<std::int32_t> revision);
  /// Runs `read` in one snapshot; always ends the transaction.
  template <typename F>
  auto snapshot(F&& read);

  pg::Connection conn_;
  const PostgresOptions options_;
  std::chrono::steady_clock::time_point next_attempt_{};
};

}  // namespace pdr::storage::detail
