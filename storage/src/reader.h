// Read side of every backend: a fixed pool of connections, each leased by one thread at a
// time. Each backend implements ReadConnection (SqliteReadConnection, PgReadConnection).
//
// Thread safety: ReaderPool is thread-safe; a Lease (and its connection) belongs to the
// thread that took it until it is destroyed. With every connection leased, callers wait:
// the pool size bounds concurrent reads (backpressure for the REST API).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/storage/records.h"

namespace pdr::storage::detail {

struct ReadLimits {
  std::int64_t max_query_poses = 2'000'000;
};

/// One read connection. Every read sees committed data only; throws StorageError.
class ReadConnection {
 public:
  virtual ~ReadConnection() = default;
  virtual std::optional<SessionInfo> get_session(const std::string& session_id) = 0;
  virtual SessionPage list_sessions(const SessionFilter& filter) = 0;
  virtual std::vector<SampleChunk> read_samples(const std::string& session_id,
                                                std::int64_t from_seq,
                                                std::int64_t max_samples) = 0;
  virtual std::optional<std::int64_t> last_sequence(const std::string& session_id) = 0;
  virtual Trajectory read_trajectory(const TrajectoryQuery& query) = 0;
  virtual std::optional<Pose> latest_pose(const std::string& session_id,
                                          std::optional<std::int32_t> revision) = 0;
  virtual std::vector<Step> read_steps(const std::string& session_id,
                                       std::optional<std::int32_t> revision,
                                       std::optional<std::int64_t> from_t_us,
                                       std::optional<std::int64_t> to_t_us) = 0;
  virtual std::vector<RevisionInfo> list_revisions(const std::string& session_id) = 0;
  virtual std::optional<TokenInfo> token_by_hash(std::string_view secret_sha256) = 0;
  virtual std::vector<TokenInfo> list_tokens() = 0;
};

class ReaderPool {
 public:
  using Factory = std::function<std::unique_ptr<ReadConnection>()>;
  /// Opens `connections` connections with `open` now (throws what it throws).
  ReaderPool(const Factory& open, std::int32_t connections);

  class Lease {
   public:
    Lease(ReaderPool& pool, std::unique_ptr<ReadConnection> connection)
        : pool_(pool), connection_(std::move(connection)) {}
    ~Lease() { pool_.give_back(std::move(connection_)); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ReadConnection* operator->() { return connection_.get(); }
    ReadConnection& operator*() { return *connection_; }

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
