// What the writer thread asks of a backend's write connection: the statements of every queued
// item and blocking task, and the transaction around them. One implementation per backend
// (SqliteWriterSql, PgWriterSql); the Writer's batching, ordering and failure handling are
// shared. Thread safety: writer thread only (it owns the connection).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pdr/storage/records.h"

namespace pdr::storage::detail {

struct RetentionCandidate {
  std::int64_t pk = 0;
  std::string id;
};

class WriterSql {
 public:
  virtual ~WriterSql() = default;

  /// Starts the writer's transaction (taking the write lock where the backend has one).
  virtual void begin() = 0;
  /// Throws StorageError; after a throw nothing of the transaction is committed *as far as
  /// the caller knows* (a lost connection during COMMIT leaves it unknown: see PgWriterSql).
  virtual void commit() = 0;
  /// Undoes the transaction if one is still open (also after a failed commit); never throws.
  virtual void rollback() noexcept = 0;
  /// Refuse writes (read_only) until switched back; applied between transactions.
  virtual void set_query_only(bool query_only) = 0;

  /// Inserts the device if new, the session, and its live revision. Returns the session pk.
  virtual std::int64_t insert_session(const NewSession& session) = 0;
  /// False if no such session.
  virtual bool update_session(std::int64_t pk, const SessionUpdate& update) = 0;
  virtual std::optional<std::int64_t> session_pk(const std::string& session_id) = 0;
  virtual bool delete_session(std::int64_t pk) = 0;

  virtual std::optional<std::int64_t> last_sample_seq(std::int64_t pk) = 0;
  /// One row for consecutive batches first_seq .. last_seq (none of them empty).
  virtual void insert_sample_chunk(std::int64_t pk, std::int64_t first_seq,
                                   std::int64_t last_seq,
                                   std::span<const std::vector<ImuSample>> batches) = 0;

  virtual bool revision_exists(std::int64_t pk, std::int32_t revision) = 0;
  virtual std::optional<std::int64_t> last_pose_t_us(std::int64_t pk, std::int32_t revision) = 0;
  virtual void insert_pose_chunk(std::int64_t pk, std::int32_t revision,
                                 std::span<const Pose> poses) = 0;
  /// Number of steps inserted (re-sent indices are skipped).
  virtual std::int64_t insert_steps(std::int64_t pk, std::int32_t revision,
                                    std::span<const Step> steps) = 0;

  /// The next revision number (highest + 1), empty.
  virtual std::int32_t insert_revision(std::int64_t pk, std::int64_t created_unix_us,
                                       const std::string& estimator_mode,
                                       const std::string& settings_json) = 0;
  virtual void set_current_revision(std::int64_t pk, std::int32_t revision) = 0;
  virtual std::int32_t current_revision(std::int64_t pk) = 0;
  virtual bool delete_revision(std::int64_t pk, std::int32_t revision) = 0;

  /// Ended sessions older than the cutoff, at most `limit`.
  virtual std::vector<RetentionCandidate> sessions_ended_before(std::int64_t cutoff_unix_us,
                                                                std::int64_t limit) = 0;
  virtual std::vector<RetentionCandidate> raw_to_purge_before(std::int64_t cutoff_unix_us,
                                                              std::int64_t limit) = 0;
  virtual void purge_raw(std::int64_t pk, std::int64_t now_unix_us) = 0;

  virtual void insert_token(const TokenInfo& info,
                            std::span<const std::uint8_t> secret_sha256) = 0;
  virtual bool revoke_token(const std::string& token_id, std::int64_t now_unix_us) = 0;

  /// Writes and removes a small row: proves the database takes writes again (disk, quota,
  /// connection).
  virtual void probe() = 0;

  /// A savepoint around one control item, so that its own failure undoes only it.
  virtual void savepoint() = 0;
  virtual void release() = 0;
  /// Leaves the enclosing transaction open; never throws.
  virtual void rollback_to_savepoint() noexcept = 0;
};

/// begin() ... commit(); rolls back in the destructor unless commit() returned.
class WriteTransaction {
 public:
  explicit WriteTransaction(WriterSql& sql) : sql_(sql) { sql_.begin(); }
  ~WriteTransaction() {
    if (!done_) sql_.rollback();
  }
  WriteTransaction(const WriteTransaction&) = delete;
  WriteTransaction& operator=(const WriteTransaction&) = delete;
  void commit() {
    sql_.commit();
    done_ = true;
  }

 private:
  WriterSql& sql_;
  bool done_ = false;
};

}  // namespace pdr::storage::detail
