// The SQLite write connection's statements, prepared once when the writer starts.
// Thread safety: writer thread only (it owns the connection).
#pragma once

#include <memory>
#include <string>

#include "sqlite.h"
#include "writer_sql.h"

namespace pdr::storage::detail {

class SqliteWriterSql final : public WriterSql {
 public:
  explicit SqliteWriterSql(std::unique_ptr<Database> db);

  void begin() override;
  void commit() override;
  void rollback() noexcept override;
  void set_query_only(bool query_only) override;

  /// Inserts the device if new, the session, and its live revision. Returns the session pk.
  std::int64_t insert_session(const NewSession& session) override;
  /// False if no such session.
  bool update_session(std::int64_t pk, const SessionUpdate& update) override;
  std::optional<std::int64_t> session_pk(const std::string& session_id) override;
  bool delete_session(std::int64_t pk) override;

  std::optional<std::int64_t> last_sample_seq(std::int64_t pk) override;
  /// One row for consecutive batches first_seq .. last_seq (none of them empty).
  void insert_sample_chunk(std::int64_t pk, std::int64_t first_seq, std::int64_t last_seq,
                           std::span<const std::vector<ImuSample>> batches) override;

  bool revision_exists(std::int64_t pk, std::int32_t revision) override;
  std::optional<std::int64_t> last_pose_t_us(std::int64_t pk, std::int32_t revision) override;
  void insert_pose_chunk(std::int64_t pk, std::int32_t revision,
                         std::span<const Pose> poses) override;
  /// Number of steps inserted (re-sent indices are skipped).
  std::int64_t insert_steps(std::int64_t pk, std::int32_t revision,
                            std::span<const Step> steps) override;

  /// The next revision number (highest + 1), empty.
  std::int32_t insert_revision(std::int64_t pk, std::int64_t created_unix_us,
                               const std::string& estimator_mode,
                               const std::string& settings_json) override;
  void set_current_revision(std::int64_t pk, std::int32_t revision) override;
  std::int32_t current_revision(std::int64_t pk) override;
  bool delete_revision(std::int64_t pk, std::int32_t revision) override;

  /// Ended sessions older than the cutoff, at most `limit`.
  std::vector<RetentionCandidate> sessions_ended_before(std::int64_t cutoff_unix_us,
                                                        std::int64_t limit) override;
  std::vector<RetentionCandidate> raw_to_purge_before(std::int64_t cutoff_unix_us,
                                                      std::int64_t limit) override;
  void purge_raw(std::int64_t pk, std::int64_t now_unix_us) override;

  void insert_token(const TokenInfo& info,
                    std::span<const std::uint8_t> secret_sha256) override;
  bool revoke_token(const std::string& token_id, std::int64_t now_unix_us) override;

  /// Writes and removes one page-sized row: proves the file can grow (disk, quota).
  void probe() override;

  void savepoint() override { db_->exec("SAVEPOINT item"); }
  void release() override { db_->exec("RELEASE item"); }
  void rollback_to_savepoint() noexcept override;

 private:
  std::unique_ptr<Database> db_;
  std::string blob_;  ///< encoding buffer, reused
  Statement insert_device_;
  Statement insert_session_;
  Statement insert_live_revision_;
  Statement update_session_;
  Statement session_pk_;
  Statement delete_session_;
  Statement last_sample_seq_;
  Statement insert_sample_chunk_;
  Statement revision_exists_;
  Statement last_pose_t_;
  Statement insert_pose_chunk_;
  Statement insert_step_;
  Statement max_revision_;
  Statement insert_revision_;
  Statement set_revision_;
  Statement current_revision_;
  Statement delete_revision_;
  Statement ended_before_;
  Statement raw_before_;
  Statement delete_raw_;
  Statement mark_purged_;
  Statement insert_token_;
  Statement revoke_token_;
  Statement probe_insert_;
  Statement probe_delete_;
};

}  // namespace pdr::storage::detail
