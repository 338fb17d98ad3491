// The storage seam: everything the server and the REST API need, and nothing of SQL.
// A PostgreSQL backend implements this same interface; callers hold a `Store&`.
//
// Durability contract (every backend): a queued write's callback receives a null error_code
// only once the write is committed, so a server that acknowledges sequence N after the callback
// of batch N never loses an acknowledged sample to a process crash (see the backend's notes for
// power loss). A callback with an error means nothing of that item was stored.
//
// Thread safety: every member function may be called from any thread concurrently.
// Callbacks run on the backend's writer thread, after the commit: keep them short and
// non-blocking (post to a strand); never call a blocking Store function from a callback
// (that would wait for the thread that is running it; it throws Errc::internal instead).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "pdr/core/types.h"
#include "pdr/storage/error.h"
#include "pdr/storage/records.h"

namespace pdr::storage {

/// Null on commit; else the Errc (storage_category) of the failure.
using CommitCallback = std::function<void(std::error_code)>;

class Store {
 public:
  virtual ~Store() = default;

  // ---- Queued writes: never block on disk. The returned error_code is null when the item was
  // queued (its callback will run exactly once), else the item was refused and the callback
  // will not run: queue_full (backpressure: retry later, do not ack), read_only, disk_full
  // (writes failing: refused until a retry succeeds), closed, invalid_argument.
  // Per session, items commit and call back in the order they were queued.

  [[nodiscard]] virtual std::error_code create_session(NewSession session,
                                                       CommitCallback done) = 0;
  [[nodiscard]] virtual std::error_code update_session(std::string session_id,
                                                       SessionUpdate update,
                                                       CommitCallback done) = 0;
  /// Samples of batch `seq` (one protocol frame; seq >= 0, +1 per batch). seq <= the last
  /// stored batch: a duplicate, not stored again, and `done` runs once the original is
  /// committed. seq > last + 1: Errc::sequence_gap in `done`. The first batch of a session may
  /// have any seq.
  [[nodiscard]] virtual std::error_code append_samples(std::string session_id, std::int64_t seq,
                                                       std::vector<ImuSample> samples,
                                                       CommitCallback done) = 0;
  /// Poses of a revision, in time order. A pose not later than the last stored pose of that
  /// revision is a re-send (after a replay) and is dropped.
  [[nodiscard]] virtual std::error_code append_poses(std::string session_id,
                                                     std::int32_t revision,
                                                     std::vector<Pose> poses,
                                                     CommitCallback done) = 0;
  /// Steps of a revision; a step index already stored is a re-send and is dropped.
  [[nodiscard]] virtual std::error_code append_steps(std::string session_id,
                                                     std::int32_t revision,
                                                     std::vector<Step> steps,
                                                     CommitCallback done) = 0;

  // ---- Blocking writes: return once committed; throw StorageError (queue_full, read_only,
  // disk_full, not_found, ...). For the REST API and admin commands, not the ingest path.

  /// Waits until everything queued before this call is committed (or has failed).
  virtual void flush() = 0;
  /// Deletes the session and everything it owns. False if it did not exist.
  virtual bool delete_session(const std::string& session_id) = 0;
  /// A new, empty trajectory revision for reprocessing; returns its number (> every other).
  virtual std::int32_t create_revision(const std::string& session_id,
                                       const std::string& estimator_mode,
                                       const std::string& settings_json) = 0;
  /// Makes `revision` the one reads return by default.
  virtual void set_current_revision(const std::string& session_id, std::int32_t revision) = 0;
  /// Deletes a revision's poses and steps. Errc::conflict for the current revision.
  virtual bool delete_revision(const std::string& session_id, std::int32_t revision) = 0;
  /// Deletes what the policy says is too old, relative to `now_unix_us`. Active sessions are
  /// never touched. Works in small transactions so that ingest goes on meanwhile.
  virtual RetentionReport apply_retention(const RetentionPolicy& policy,
                                          std::int64_t now_unix_us) = 0;
  virtual CreatedToken create_token(const NewToken& token) = 0;
  /// False if no such token (or already revoked).
  virtual bool revoke_token(const std::string& token_id) = 0;

  // ---- Reads: see committed data only; never block the writer. Throw StorageError.

  virtual std::optional<SessionInfo> get_session(const std::string& session_id) const = 0;
  virtual SessionPage list_sessions(const SessionFilter& filter) const = 0;
  /// Stored batches with seq >= from_seq, in sequence order, whole chunks, until at least
  /// max_samples samples are returned (the last chunk may pass it). Empty: nothing more.
  virtual std::vector<SampleChunk> read_samples(const std::string& session_id,
                                                std::int64_t from_seq,
                                                std::int64_t max_samples) const = 0;
  /// Highest committed batch sequence number (what may be acknowledged), nullopt if none.
  virtual std::optional<std::int64_t> last_sequence(const std::string& session_id) const = 0;
  /// Errc::not_found for an unknown session or revision.
  virtual Trajectory read_trajectory(const TrajectoryQuery& query) const = 0;
  virtual std::optional<Pose> latest_pose(const std::string& session_id,
                                          std::optional<std::int32_t> revision = {}) const = 0;
  /// Steps in index order; with bounds, only those with from_t_us <= t_us <= to_t_us (device
  /// clock, microseconds, as TrajectoryQuery's).
  virtual std::vector<Step> read_steps(const std::string& session_id,
                                       std::optional<std::int32_t> revision = {},
                                       std::optional<std::int64_t> from_t_us = {},
                                       std::optional<std::int64_t> to_t_us = {}) const = 0;
  virtual std::vector<RevisionInfo> list_revisions(const std::string& session_id) const = 0;
  /// The token's record if `secret` is a live (not revoked) token, else nullopt.
  virtual std::optional<TokenInfo> authenticate(std::string_view secret) const = 0;
  virtual std::vector<TokenInfo> list_tokens() const = 0;

  virtual StoreStats stats() const = 0;

  /// Runs `hook` on the writer thread after each batch of callbacks (those of one transaction,
  /// or of one failure), so that a caller can turn a transaction's per-item callbacks into one
  /// action. One hook per store, set before the first write. False: this backend has no such
  /// hook (callbacks stay the only signal).
  virtual bool set_after_callbacks(std::function<void()> hook) {
    (void)hook;
    return false;
  }
};

/// 128 random bits as 32 lowercase hex characters (from the OS CSPRNG).
std::string new_session_id();

}  // namespace pdr::storage
