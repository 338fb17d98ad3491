#include "stream/ingest_pipeline.h"

#include <utility>

namespace pdr::server {

IngestPipeline::IngestPipeline(SessionParams params, bool restored)
    : state_(std::move(params)), row_committed_(restored), clock_offset_stored_(restored) {}

void IngestPipeline::attach(std::uint32_t ack_interval_ms) {
  ack_interval_ms_ = ack_interval_ms;
  sent_ack_ = state_.acked_seq();  // the welcome's resume_seq
  last_ack_at_ms_.reset();
  reack_ = false;
}

void IngestPipeline::queue(SessionState::FrameOutput& out, std::int64_t now_unix_us) {
  if (failed() || torn_down_) return;  // nothing more goes to storage
  if (out.kind == SessionState::FrameKind::duplicate) reack_ = true;
  if (out.kind != SessionState::FrameKind::applied) return;
  QueuedFrame frame{out.seq,  std::move(out.samples), std::move(out.poses), std::move(out.steps), {},
                    out.calibration_changed};
  // The first frame fixes the device clock's offset to the wall clock (unix_us = t_us + offset).
  if (!clock_offset_stored_ && !frame.samples.empty()) {
    frame.clock_offset_us = now_unix_us - frame.samples.front().t_us;
    clock_offset_stored_ = true;
  }
  queue_.push_back(std::move(frame));
}

IngestPipeline::Written IngestPipeline::write_pending(const WriteFrame& write) {
  while (!queue_.empty() && !failed() && !torn_down_) {
    const QueuedFrame& frame = queue_.front();
    const FrameRecord record{session_id(), frame.seq,           frame.samples,    frame.poses,
                             frame.steps,  frame.clock_offset_us, frame.calibration};
    const std::uint32_t seq = frame.seq;
    const StoreResult result = write(record);
    if (failed()) return Written::failed;  // reported from inside `write` (the queue is cleared)
    if (result == StoreResult::busy) return Written::busy;
    queue_.pop_front();
    if (result != StoreResult::ok) on_store_failed(seq);
  }
  return failed() ? Written::failed : Written::all;
}

void IngestPipeline::on_committed(std::uint32_t seq) {
  if (failed()) return;  // a failure may have lost frames before seq: acknowledge nothing more
  state_.commit(seq);
}

void IngestPipeline::on_store_failed(std::uint32_t seq) {
  if (failed()) return;
  failed_seq_ = seq;
  queue_.clear();
}

bool IngestPipeline::ack_owed() const {
  const std::uint32_t committed = state_.acked_seq();
  return committed != 0 && (committed > sent_ack_ || reack_);
}

std::uint32_t IngestPipeline::take_ack(std::int64_t now_ms) {
  if (!ack_owed()) return 0;
  if (ack_interval_ms_ != 0 && last_ack_at_ms_ && now_ms < *last_ack_at_ms_ + ack_interval_ms_) return 0;
  last_ack_at_ms_ = now_ms;
  reack_ = false;
  sent_ack_ = state_.acked_seq();
  return sent_ack_;
}

std::optional<std::int64_t> IngestPipeline::next_ack_due_ms() const {
  if (!ack_owed()) return std::nullopt;
  if (ack_interval_ms_ == 0 || !last_ack_at_ms_) return std::int64_t{0};  // due at once
  return *last_ack_at_ms_ + ack_interval_ms_;
}

std::uint32_t IngestPipeline::take_final_ack() {
  if (!ack_owed()) return 0;
  reack_ = false;
  sent_ack_ = state_.acked_seq();
  return sent_ack_;
}

bool IngestPipeline::begin_teardown() {
  if (torn_down_) return false;
  torn_down_ = true;
  queue_.clear();
  return true;
}

}  // namespace pdr::server
