// Internal to pdr::server: the frames -> storage -> cumulative-ack pipeline of one session, as a
// plain state machine: no threads, no clocks (times are passed in), no sockets. Session drives
// it from its strand and keeps the plumbing (posts, timers, deliveries to connections).
//
// - Frames: apply() runs a decoded frame through the SessionState (the seq rules of
//   docs/protocol.md section 2) and queues an applied one for storage; write_pending() hands
//   the queue to storage in seq order and stops at `busy` (retry later: backpressure).
// - Commits: on_committed(seq) raises the committed point (storage commits in seq order, so it
//   covers every earlier frame); on_store_failed() stops the pipeline for good.
// - Acks: take_ack(now) names the cumulative ack due now: the highest committed seq, never an
//   uncommitted one, at most one per ack interval on the current connection (the first at
//   once); a duplicate frame owes an ack of the committed point again. take_final_ack() is the
//   ack before a close, whatever the interval.
// - Session row: a new session's welcome may go only once storage committed its row.
// - Teardown: begin_teardown() says yes once (a storage failure, an end, a shutdown or a linger
//   expiry: whichever comes first tears down, the others find it done).
// Not thread-safe: one owner (the session's strand).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stream/session_state.h"
#include "stream/session_store.h"

namespace pdr::server {

class IngestPipeline {
 public:
  /// Hands one frame to storage: SessionStore::append_frame's answer (ok, busy, unavailable).
  using WriteFrame = std::function<StoreResult(const FrameRecord&)>;
  enum class Written {
    all,     ///< every queued frame was taken by storage
    busy,    ///< storage's queue is full: the rest stays queued, retry later
    failed,  ///< storage refused a frame: the pipeline has failed (failed_seq())
  };

  /// `restored`: the session's row is in storage already (a resume after a restart), and its
  /// clock offset too.
  IngestPipeline(SessionParams params, bool restored);

  SessionState& state() { return state_; }
  const SessionState& state() const { return state_; }
  const std::string& session_id() const { return state_.params().session_id; }

  // ---- the session's row
  bool row_committed() const { return row_committed_; }
  void on_row_committed() { row_committed_ = true; }

  // ---- the device connection
  /// A (new or resuming) connection asks for acks every `ack_interval_ms` (0: every commit).
  /// Its welcome names the committed point, so acks start after it, the first one at once.
  void attach(std::uint32_t ack_interval_ms);
  std::uint32_t ack_interval_ms() const { return ack_interval_ms_; }

  // ---- frames
  /// Applies one decoded frame. An applied one is shown to `publish(const FrameOutput&)` (the
  /// estimates for the device and subscribers), then its samples and estimates move to the
  /// storage queue (write_pending()): the returned output keeps kind, seqs and warnings.
  /// `now_unix_us`: wall clock, only read for the session's first frame (its clock offset).
  template <class Publish>
  SessionState::FrameOutput apply(proto::SampleBatch&& batch, std::int64_t now_unix_us, Publish&& publish) {
    SessionState::FrameOutput out = state_.apply(std::move(batch));
    if (out.kind == SessionState::FrameKind::applied) publish(static_cast<const SessionState::FrameOutput&>(out));
    queue(out, now_unix_us);
    return out;
  }
  SessionState::FrameOutput apply(proto::SampleBatch&& batch, std::int64_t now_unix_us) {
    return apply(std::move(batch), now_unix_us, [](const SessionState::FrameOutput&) {});
  }
  /// Hands the queued frames to `write` in seq order (see Written). `write` may report a
  /// commit at once (on_committed() from inside it, as the in-memory store does).
  Written write_pending(const WriteFrame& write);
  std::size_t queued_frames() const { return queue_.size(); }

  // ---- storage's answers (one call per transaction, or per frame: both are right)
  void on_committed(std::uint32_t seq);
  /// Storage lost frame `seq` (and so every later one): nothing more is committed or acked.
  void on_store_failed(std::uint32_t seq);
  bool failed() const { return failed_seq_.has_value(); }
  std::uint32_t failed_seq() const { return failed_seq_.value_or(0); }
  bool all_committed() const { return state_.all_committed(); }
  /// Applied, not yet committed (the connection's read gate).
  std::uint32_t uncommitted_frames() const { return state_.accepted_seq() - state_.acked_seq(); }

  // ---- acks
  /// The ack due at `now_ms` (any monotonic clock, ms), 0 if none: the committed point if it
  /// is later than the last ack sent (or a duplicate asked for it) and the connection's
  /// interval since the last ack has passed.
  std::uint32_t take_ack(std::int64_t now_ms);
  /// An ack is waiting for its interval; when it is due (the timer to set).
  std::optional<std::int64_t> next_ack_due_ms() const;
  /// Before a close: the committed point if the connection has not heard it, at once.
  std::uint32_t take_final_ack();
  std::uint32_t last_ack_sent() const { return sent_ack_; }

  // ---- teardown
  /// True the first time only; drops the frames storage has not taken.
  bool begin_teardown();
  bool torn_down() const { return torn_down_; }

 private:
  // An applied frame storage has not taken yet (queued, or refused `busy`).
  struct QueuedFrame {
    std::uint32_t seq = 0;
    std::vector<ImuSample> samples;
    std::vector<Pose> poses;
    std::vector<Step> steps;
    std::optional<std::int64_t> clock_offset_us;
    std::optional<CalibrationResult> calibration;
  };

  /// After apply(): a duplicate owes an ack; an applied frame moves to the queue.
  void queue(SessionState::FrameOutput& out, std::int64_t now_unix_us);
  bool ack_owed() const;

  SessionState state_;
  std::deque<QueuedFrame> queue_;
  bool row_committed_ = false;
  bool clock_offset_stored_ = false;
  std::optional<std::uint32_t> failed_seq_;
  bool torn_down_ = false;
  // Acks on the current connection.
  std::uint32_t ack_interval_ms_ = 0;
  std::uint32_t sent_ack_ = 0;                ///< the last ack sent (or the welcome's point)
  std::optional<std::int64_t> last_ack_at_ms_;  ///< none yet on this connection: the next goes at once
  bool reack_ = false;                        ///< a duplicate frame asked for the committed point
};

}  // namespace pdr::server
