// The SQLite read side: in WAL mode a reader sees the last commit before its read transaction
// began and neither blocks the writer nor waits for it.
// Thread safety: a connection belongs to the thread that leased it from the ReaderPool.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "reader.h"
#include "sqlite.h"

namespace pdr::storage::detail {

/// One SQLite read connection and its statements.
class SqliteReadConnection final : public ReadConnection {
 public:
  SqliteReadConnection(const std::string& uri, int flags, std::int32_t busy_timeout_ms,
                 const ReadLimits& limits);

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
  std::string integrity_check();

 private:
  struct SessionKey {
    std::int64_t pk = 0;
    std::int32_t revision = 0;  ///< current
  };
  std::optional<SessionKey> key_of(const std::string& session_id);
  /// The session's requested revision; throws not_found for an unknown session or revision.
  SessionKey resolve(const std::string& session_id, std::optional<std::int32_t> revision);

  Database db_;
  ReadLimits limits_;
  Statement session_by_id_;
  Statement sessions_all_;
  Statement sessions_of_device_;
  Statement key_of_;
  Statement revision_exists_;
  Statement sample_chunks_;
  Statement chunk_start_;
  Statement last_seq_;
  Statement pose_chunks_;
  Statement latest_pose_;
  Statement steps_;
  Statement revisions_;
  Statement token_by_hash_;
  Statement tokens_;
};

}  // namespace pdr::storage::detail
