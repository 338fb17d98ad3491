// Read side: a fixed pool of read-only connections, each with its statements prepared once.
// In WAL mode a reader sees the last commit before its read transaction began and neither
// blocks the writer nor waits for it.
//
// Thread safety: ReaderPool is thread-safe; a Lease (and its connection) belongs to the
// thread that took it until it is destroyed. With every connection leased, callers wait:
// the pool size bounds concurrent reads (backpressure for the REST API).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/storage/records.h"
#include "sqlite.h"

namespace pdr::storage::detail {

struct ReadLimits {
  std::int64_t max_query_poses = 2'000'000;
};

/// One read connection and its statements.
class ReadConnection {
 public:
  ReadConnection(const std::string& uri, int flags, std::int32_t busy_timeout_ms,
                 const ReadLimits& limits);

  std::optional<SessionInfo> get_session(const std::string& session_id);
  SessionPage list_sessions(const SessionFilter& filter);
  std::vector<SampleChunk> read_samples(const std::string& session_id, std::int64_t from_seq,
                                        std::int64_t max_samples);
  std::optional<std::int64_t> last_sequence(const std::string& session_id);
  Trajectory read_trajectory(const TrajectoryQuery& query);
  std::optional<Pose> latest_pose(const std::string& session_id,
                                  std::optional<std::int32_t> revision);
  std::vector<Step> read_steps(const std::string& session_id, std::optional<std::int32_t> revision,
                               std::optional<std::int64_t> from_t_us,
                               std::optional<std::int64_t> to_t_us);
  std::vector<RevisionInfo> list_revisions(const std::string& session_id);
  std::optional<TokenInfo> token_by_hash(std::string_view secret_sha256);
  std::vector<TokenInfo> list_tokens();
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

class ReaderPool {
 public:
  ReaderPool(const std::string& uri, int flags, std::int32_t connections,
             std::int32_t busy_timeout_ms, const ReadLimits& limits);

  class Lease {
   public:
    Lease(ReaderPool& pool, std::unique_ptr<ReadConnection> connection)
        : pool_(pool), connection_(std::move(connection)) {}
    ~Lease() { pool_.give_back(std::move(connection_)); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ReadConnection* operator->() { return connection_.get(); }

   private:
    ReaderPool& pool_;
    std::unique_ptr<ReadConnection> connection_;
  };

  Lease lease();

 private:
  void give_back(std::unique_ptr<ReadConnection> connection);

  std::mutex mutex_;
  std::condition_variable available_;
  std::vector<std::unique_ptr<ReadConnection>> idle_;
};

}  // namespace pdr::storage::detail
