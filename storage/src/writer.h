// The writer thread: owns the only write connection, drains the WriteQueue, and writes many
// items per transaction.
//
// Batching: an append does not become a row by itself. A session's consecutive sample batches
// collect into one open chunk that is written when it holds max_chunk_samples, when it has
// lingered sample_linger, or when a control item of that session needs ordering; poses alike
// per revision. So rows/s stay far below SQLite's per-row wall while commits stay frequent.
// Callbacks of everything a transaction wrote run after its COMMIT, in queue order, followed by
// the after-callbacks hook (Store::set_after_callbacks) once.
//
// Failure: if a transaction fails (disk full, read-only, I/O, busy, lost connection), everything not yet
// committed - the transaction's items and every open chunk - fails with that code, and the
// session cache is dropped (it is reloaded from the database). Nothing half-written remains: the
// transaction rolled back. Disk-full/read-only/I-O failures also trip WriteHealth so that new
// appends are refused for write_retry, after which a probe (or the next append) retries.
//
// Thread safety: all members run on the writer thread, except the constructor, destructor
// (which stops, drains and joins) and on_writer_thread().
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "pdr/storage/batching.h"
#include "write_queue.h"
#include "writer_sql.h"

namespace pdr::storage::detail {

using Clock = std::chrono::steady_clock;

struct WriterSettings {
  std::chrono::milliseconds max_transaction{20};
  std::chrono::milliseconds commit_interval{5};  ///< at most ~200 commits/s: bigger batches
  std::chrono::milliseconds sample_linger{200};
  std::size_t max_chunk_samples = 512;
  std::chrono::milliseconds pose_linger{1000};
  std::size_t max_chunk_poses = 256;
  std::chrono::milliseconds write_retry{1000};
  std::function<void(const TransactionReport&)> on_transaction;  ///< BatchingOptions::on_transaction
};

/// Shared between the writer (which updates it) and admission on any thread (which reads it).
class WriteHealth {
 public:
  /// ok if new writes are admitted now; else the code to refuse them with.
  Errc refusal(Clock::time_point now) const;
  Errc last_error() const { return static_cast<Errc>(error_.load()); }
  bool permanent() const { return permanent_.load(); }
  void set_permanent(Errc code);
  void on_failure(Errc code, Clock::time_point retry_at);
  /// A commit succeeded at `now`. Inside the refusal window the refusal stands: a small write
  /// admitted before the failure may still fit a full disk, which says little about the next.
  void on_success(Clock::time_point now);
  std::optional<Clock::time_point> probe_at() const;

 private:
  std::atomic<int> error_{0};
  std::atomic<Clock::rep> refuse_until_{0};
  std::atomic<bool> permanent_{false};
};

struct WriterCounters {
  std::atomic<std::int64_t> transactions{0};
  std::atomic<std::int64_t> failed_transactions{0};
  std::atomic<std::int64_t> samples{0};
  std::atomic<std::int64_t> poses{0};
};

class Writer : private TaskContext {
 public:
  Writer(std::unique_ptr<WriterSql> sql, WriteQueue& queue, const WriterSettings& settings,
         WriteHealth& health, WriterCounters& counters);
  ~Writer() override;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  bool on_writer_thread() const { return std::this_thread::get_id() == thread_id_.load(); }
  /// Drains the queue, writes what lingers, runs every callback and joins. Idempotent.
  void stop();
  /// WriterSql::set_query_only on the write connection, applied between transactions (SQLite
  /// refuses BEGIN IMMEDIATE itself under query_only). Blocks until applied.
  void set_query_only(bool query_only);
  /// Runs after every invoke() of a batch of callbacks (Store::set_after_callbacks).
  void set_after_callbacks(std::function<void()> hook);

 private:
  struct Completion {
    std::uint64_t ticket = 0;
    CommitCallback done;
    std::error_code result;
  };
  /// A session's open sample chunk; persistent, so its vectors keep their capacity.
  struct OpenSamples {
    std::int64_t first_seq = 0;
    std::int64_t last_seq = 0;
    std::size_t sample_count = 0;
    std::vector<std::vector<ImuSample>> batches;  ///< moved in from the items: no copy
    std::vector<Completion> completions;
    std::uint64_t generation = 0;  ///< 0: nothing open
  };
  struct PoseStream {
    std::optional<std::int64_t> last_t_us;  ///< newest pose written or open
    std::vector<Pose> open;
    std::vector<Completion> completions;
    std::uint64_t generation = 0;  ///< of the open chunk; 0: none open
  };
  struct SessionState {
    std::int64_t pk = 0;
    std::optional<std::int64_t> last_seq;  ///< newest batch written (this transaction included)
    OpenSamples samples;
    std::map<std::int32_t, PoseStream> poses;  ///< only revisions known to exist
    Clock::time_point last_used;
  };
  /// Linger deadline of one open chunk. The weak pointer expires if the session is dropped
  /// from the cache; the generation tells a stale entry from the chunk open now.
  struct Due {
    Clock::time_point at;
    std::weak_ptr<SessionState> session;
    std::int32_t revision = 0;
    std::uint64_t generation = 0;
  };

  void run();
  void apply_query_only_request();
  void run_transaction();
  /// Applies items of batch_ (popping more when it runs out) until the transaction's time is
  /// up or an item ends it.
  void apply_items(Clock::time_point deadline);
  void apply(WriteItem& item);
  void apply_samples(WriteItem& item, SamplesOp& op, std::size_t slot);
  void apply_poses(WriteItem& item, PosesOp& op, std::size_t slot);
  void apply_steps(WriteItem& item, StepsOp& op, std::size_t slot);
  void apply_control(WriteItem& item, std::size_t slot);
  void run_control(WriteItem& item);
  void commit_succeeded();
  void fail_everything(Errc code);
  /// Hands the transaction just ended to settings_.on_transaction (if set).
  void report_transaction(Errc code, std::size_t completions) const;
  void invoke(std::vector<Completion>& completions);
  void run_probe();
  void sweep_idle(Clock::time_point now);
  std::optional<Clock::time_point> next_deadline() const;
  bool anything_due(Clock::time_point now) const;

  SessionState* state_of(const std::string& session_id);
  PoseStream* pose_stream(SessionState& state, std::int32_t revision);
  std::optional<std::int64_t> tail_seq(const SessionState& state) const;
  void write_samples(SessionState& state);
  void write_poses(SessionState& state, std::int32_t revision, PoseStream& stream);
  void flush_session(SessionState& state);
  void flush_all();
  void flush_due(Clock::time_point now);

  // TaskContext
  WriterSql& sql() override { return *sql_; }
  std::int64_t session_pk(const std::string& session_id) override;
  void forget_session(const std::string& session_id) override;

  std::unique_ptr<WriterSql> sql_;
  WriteQueue& queue_;
  const WriterSettings settings_;
  WriteHealth& health_;
  WriterCounters& counters_;

  std::unordered_map<std::string, std::shared_ptr<SessionState>> sessions_;
  std::deque<Due> due_samples_;
  std::deque<Due> due_poses_;
  std::vector<Completion> work_;  ///< to call back once the open transaction commits
  std::vector<WriteItem> batch_;  ///< items popped from the queue, applied in order
  std::size_t next_item_ = 0;     ///< first item of batch_ not yet applied
  std::int64_t applied_records_ = 0;  ///< released to the queue after each transaction
  std::uint64_t next_generation_ = 1;
  Clock::time_point txn_start_{};  ///< BEGIN of the transaction in flight (for its report)
  std::int64_t txn_samples_ = 0;
  std::int64_t txn_poses_ = 0;
  Clock::time_point next_sweep_;

  std::mutex request_mutex_;
  std::optional<std::pair<bool, std::promise<void>>> query_only_request_;
  std::shared_ptr<const std::function<void()>> after_callbacks_;  ///< guarded by request_mutex_

  std::atomic<std::thread::id> thread_id_;
  std::thread thread_;  ///< last member: starts after everything above is built
};

}  // namespace pdr::storage::detail
