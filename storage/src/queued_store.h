// The part of a Store every backend shares: admission and validation on the caller's thread,
// writes on the Writer (batched, called back after COMMIT), reads on a ReaderPool. A backend
// derives from QueuedStore<ItsInterface>, opens its connections and calls start().
// Thread safety: as Store (every member, any thread).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "pdr/storage/batching.h"
#include "reader.h"
#include "write_queue.h"
#include "writer.h"

namespace pdr::storage::detail {

/// Throws StorageError(invalid_argument) for out-of-range batching options.
void validate(const BatchingOptions& options);
WriterSettings writer_settings(const BatchingOptions& options);

template <class Interface>
class QueuedStore : public Interface {
 public:
  ~QueuedStore() override;

  // Queued writes.
  std::error_code create_session(NewSession session, CommitCallback done) override;
  std::error_code update_session(std::string session_id, SessionUpdate update,
                                 CommitCallback done) override;
  std::error_code append_samples(std::string session_id, std::int64_t seq,
                                 std::vector<ImuSample> samples, CommitCallback done) override;
  std::error_code append_poses(std::string session_id, std::int32_t revision,
                               std::vector<Pose> poses, CommitCallback done) override;
  std::error_code append_steps(std::string session_id, std::int32_t revision,
                               std::vector<Step> steps, CommitCallback done) override;

  // Blocking writes (queued_store_sync.cpp).
  void flush() override;
  bool delete_session(const std::string& session_id) override;
  std::int32_t create_revision(const std::string& session_id, const std::string& estimator_mode,
                               const std::string& settings_json) override;
  void set_current_revision(const std::string& session_id, std::int32_t revision) override;
  bool delete_revision(const std::string& session_id, std::int32_t revision) override;
  RetentionReport apply_retention(const RetentionPolicy& policy,
                                  std::int64_t now_unix_us) override;
  CreatedToken create_token(const NewToken& token) override;
  bool revoke_token(const std::string& token_id) override;
  void set_query_only(bool query_only) override;

  // Reads.
  std::optional<SessionInfo> get_session(const std::string& session_id) const override;
  SessionPage list_sessions(const SessionFilter& filter) const override;
  std::vector<SampleChunk> read_samples(const std::string& session_id, std::int64_t from_seq,
                                        std::int64_t max_samples) const override;
  std::optional<std::int64_t> last_sequence(const std::string& session_id) const override;
  Trajectory read_trajectory(const TrajectoryQuery& query) const override;
  std::optional<Pose> latest_pose(const std::string& session_id,
                                  std::optional<std::int32_t> revision) const override;
  std::vector<Step> read_steps(const std::string& session_id, std::optional<std::int32_t> revision,
                               std::optional<std::int64_t> from_t_us,
                               std::optional<std::int64_t> to_t_us) const override;
  std::vector<RevisionInfo> list_revisions(const std::string& session_id) const override;
  std::optional<TokenInfo> authenticate(std::string_view secret) const override;
  std::vector<TokenInfo> list_tokens() const override;
  StoreStats stats() const override;
  bool set_after_callbacks(std::function<void()> hook) override;

 protected:
  explicit QueuedStore(const BatchingOptions& options);
  /// Starts reads and (when `sql` is set) the writer; without one, writes are refused with
  /// read_only.
  void start(std::unique_ptr<ReaderPool> readers, std::unique_ptr<WriterSql> sql);
  /// Drains and stops the writer, then closes the read and write connections. Idempotent; the
  /// destructor calls it, and so may a backend's destructor that must outlive the connections
  /// with something of its own (SQLite's process lock).
  void close();

  template <typename F>
  auto with_reader(F&& read) const {
    auto lease = readers_->lease();
    return read(*lease);
  }
  /// Queues `item` unless writes are refused; `data` items also honour WriteHealth.
  std::error_code admit(WriteItem item, bool data);
  /// Runs `task` inside the writer's transaction and waits for its commit. Rethrows its
  /// StorageError; throws for refusal or failure of the transaction.
  void run_blocking(const std::string& session_id, FlushScope flush, bool ends_transaction,
                    std::function<void(TaskContext&)> task);

  const WriterSettings settings_;
  WriteQueue queue_;
  WriteHealth health_;
  WriterCounters counters_;
  std::unique_ptr<ReaderPool> readers_;
  std::unique_ptr<Writer> writer_;  ///< last: destroyed (drained, joined) first
};

}  // namespace pdr::storage::detail
