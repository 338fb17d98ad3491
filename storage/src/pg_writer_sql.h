// The PostgreSQL write connection. Chunk rows and steps of one writer tick are buffered and
// sent together (one multi-row INSERT, or COPY, per table) just before the next other
// statement or the COMMIT, so a tick costs a handful of round trips however many sessions it
// carries. A lost connection fails the transaction with io_error; the next begin() reconnects,
// at most once per backoff interval (doubling from reconnect_min to reconnect_max).
// Thread safety: writer thread only (it owns the connection).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "pdr/storage/postgres_store.h"
#include "pg.h"
#include "writer_sql.h"

namespace pdr::storage::detail {

class PgWriterSql final : public WriterSql {
 public:
  PgWriterSql(pg::Connection connection, const PostgresOptions& options);

  void begin() override;
  void commit() override;
  void rollback() noexcept override;
  void set_query_only(bool query_only) override;

  std::int64_t insert_session(const NewSession& session) override;
  bool update_session(std::int64_t pk, const SessionUpdate& update) override;
  std::optional<std::int64_t> session_pk(const std::string& session_id) override;
  bool delete_session(std::int64_t pk) override;

  std::optional<std::int64_t> last_sample_seq(std::int64_t pk) override;
  void insert_sample_chunk(std::int64_t pk, std::int64_t first_seq, std::int64_t last_seq,
                           std::span<const std::vector<ImuSample>> batches) override;

  bool revision_exists(std::int64_t pk, std::int32_t revision) override;
  std::optional<std::int64_t> last_pose_t_us(std::int64_t pk, std::int32_t revision) override;
  void insert_pose_chunk(std::int64_t pk, std::int32_t revision,
                         std::span<const Pose> poses) override;
  /// Buffered like chunks: returns the number of steps queued for this transaction.
  std::int64_t insert_steps(std::int64_t pk, std::int32_t revision,
                            std::span<const Step> steps) override;

  std::int32_t insert_revision(std::int64_t pk, std::int64_t created_unix_us,
                               const std::string& estimator_mode,
                               const std::string& settings_json) override;
  void set_current_revision(std::int64_t pk, std::int32_t revision) override;
  std::int32_t current_revision(std::int64_t pk) override;
  bool delete_revision(std::int64_t pk, std::int32_t revision) override;

  std::vector<RetentionCandidate> sessions_ended_before(std::int64_t cutoff_unix_us,
                                                        std::int64_t limit) override;
  std::vector<RetentionCandidate> raw_to_purge_before(std::int64_t cutoff_unix_us,
                                                      std::int64_t limit) override;
  void purge_raw(std::int64_t pk, std::int64_t now_unix_us) override;

  void insert_token(const TokenInfo& info,
                    std::span<const std::uint8_t> secret_sha256) override;
  bool revoke_token(const std::string& token_id, std::int64_t now_unix_us) override;

  void probe() override;

  void savepoint() override;
  void release() override;
  void rollback_to_savepoint() noexcept override;

 private:
  using Clock = std::chrono::steady_clock;
  /// One buffered chunk row: five integers and the encoded blob (both chunk tables' shape).
  struct ChunkRow {
    std::int64_t key[5];
    std::string data;
  };
  struct StepRow {
    std::int64_t pk;
    std::int32_t revision;
    Step step;
  };

  /// Every statement but the buffered ones goes through here: pending rows go first.
  pg::Result run(const std::string& sql, const pg::Params& params = {});
  void flush_pending();
  void flush_chunks(const char* table, const char* columns, bool int4_at_1_and_4,
                    std::vector<ChunkRow>& rows);
  void insert_chunks(const char* table, const char* columns, std::vector<ChunkRow>& rows);
  void copy_chunks(const char* table, const char* columns, bool int4_at_1_and_4,
                   std::vector<ChunkRow>& rows);
  void flush_steps();
  void ensure_connected();

  pg::Connection conn_;
  const PostgresOptions options_;
  bool query_only_ = false;
  std::vector<ChunkRow> sample_rows_;
  std::vector<ChunkRow> pose_rows_;
  std::vector<StepRow> step_rows_;
  std::string buffer_;  ///< COPY data, reused
  pg::Params params_;   ///< multi-row INSERT parameters, reused
  std::chrono::milliseconds backoff_;
  Clock::time_point next_attempt_{};
};

}  // namespace pdr::storage::detail
