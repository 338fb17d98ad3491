#include "stream/session_store.h"

namespace pdr::server {

void InMemorySessionStore::open_session(const SessionStart& info, CommitCallback opened) {
  {
    std::lock_guard lock(mutex_);
    Record& record = records_[info.session_id];
    record.info = info;
  }
  if (opened) opened(StoreResult::ok);  // outside the lock, as append_frame's
}

StoreResult InMemorySessionStore::append_frame(const FrameRecord& frame, CommitCallback committed) {
  {
    std::lock_guard lock(mutex_);
    Record& record = records_[std::string(frame.session_id)];
    record.sample_count += frame.samples.size();
    record.pose_count += frame.poses.size();
    record.step_count += frame.steps.size();
    record.last_seq = frame.seq;
    if (options_.keep_samples) {
      record.seqs.push_back(frame.seq);
      record.samples.insert(record.samples.end(), frame.samples.begin(), frame.samples.end());
    }
  }
  committed(StoreResult::ok);  // memory is "durable" at once; called outside the lock
  return StoreResult::ok;
}

void InMemorySessionStore::close_session(const std::string& session_id,
                                         const SessionSummary& summary) {
  std::lock_guard lock(mutex_);
  if (!options_.keep_samples) {
    records_.erase(session_id);  // counts only: nothing worth keeping once the session is over
    return;
  }
  Record& record = records_[session_id];
  record.closed = true;
  record.summary = summary;
}

InMemorySessionStore::Record InMemorySessionStore::record(const std::string& session_id) const {
  std::lock_guard lock(mutex_);
  const auto it = records_.find(session_id);
  return it == records_.end() ? Record{} : it->second;
}

std::size_t InMemorySessionStore::session_count() const {
  std::lock_guard lock(mutex_);
  return records_.size();
}

}  // namespace pdr::server
