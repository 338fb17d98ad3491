#include "stream/storage_session_store.h"

#include <chrono>
#include <utility>
#include <vector>

#include "stream/stored_settings.h"

namespace pdr::server {

namespace {

using storage::Errc;

// Immediate refusals: a full queue is backpressure (retry), the rest means "not writable".
StoreResult admission_of(const std::error_code& ec) {
  if (!ec) return StoreResult::ok;
  return storage::errc_of(ec) == Errc::queue_full ? StoreResult::busy : StoreResult::unavailable;
}

StoreResult commit_of(const std::error_code& ec) {
  if (!ec) return StoreResult::ok;
  switch (storage::errc_of(ec)) {
    case Errc::disk_full:
    case Errc::read_only:
    case Errc::io_error:
    case Errc::busy:
    case Errc::closed: return StoreResult::unavailable;
    default: return StoreResult::failed;
  }
}

}  // namespace

std::int64_t unix_now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Lives on storage's writer thread only (the callbacks and the hook run there): no lock.
class StorageSessionStore::Gatherer {
 public:
  /// A frame's commit: an ok replaces the session's earlier ok of this transaction (a later
  /// frame covers it); failures are all kept, in order.
  void add(const std::string& session_id, CommitCallback callback, StoreResult result) {
    Answer& answer = answers_[session_id];
    if (result == StoreResult::ok) {
      answer.ok = std::move(callback);
    } else {
      answer.failures.emplace_back(std::move(callback), result);
    }
  }
  /// The transaction's callbacks have all run: answer each session once (its ok, then failures).
  void deliver() {
    if (answers_.empty()) return;
    std::unordered_map<std::string, Answer> answers;
    answers.swap(answers_);
    for (auto& [id, answer] : answers) {
      if (answer.ok) answer.ok(StoreResult::ok);
      for (auto& [callback, result] : answer.failures) callback(result);
    }
  }

 private:
  struct Answer {
    CommitCallback ok;
    std::vector<std::pair<CommitCallback, StoreResult>> failures;
  };
  std::unordered_map<std::string, Answer> answers_;
};

StorageSessionStore::StorageSessionStore(std::shared_ptr<storage::Store> store)
    : store_(std::move(store)) {
  auto gatherer = std::make_shared<Gatherer>();
  if (store_->set_after_callbacks([gatherer] { gatherer->deliver(); })) gatherer_ = std::move(gatherer);
}

void StorageSessionStore::open_session(const SessionStart& info, CommitCallback opened) {
  storage::NewSession session;
  session.id = info.session_id;
  session.device_id = info.device_id;
  session.started_unix_us = info.started_unix_ms * 1000;
  session.sample_rate_hz = info.sample_rate_hz;
  session.placement = std::string(proto::to_string(info.placement));
  session.estimator_mode = std::string(proto::mode_name(info.settings.mode));
  SessionParams params;
  params.settings = info.settings;
  params.placement = info.placement;
  params.output_rate_hz = info.output_rate_hz;
  params.accel_unit = info.accel_unit;
  params.gyro_unit = info.gyro_unit;
  session.settings_json = settings_json(params);
  // The welcome waits for this commit: a device welcomed before it could find its session
  // unknown after a crash.
  const auto ec = store_->create_session(
      std::move(session), [opened](std::error_code result) { opened(commit_of(result)); });
  if (ec) opened(StoreResult::unavailable);  // refused (even `queue_full`): the device retries later
}

StoreResult StorageSessionStore::append_frame(const FrameRecord& frame, CommitCallback committed) {
  // The id is copied once per item queued (the store takes it by value); the last item, the
  // samples, takes this one.
  std::string id(frame.session_id);
  if (frame.clock_offset_us || frame.calibration) {
    storage::SessionUpdate update;
    update.clock_offset_us = frame.clock_offset_us;
    if (frame.calibration) update.calibration_json = calibration_json(*frame.calibration);
    if (const auto ec = store_->update_session(id, std::move(update), {})) return admission_of(ec);
  }
  // Estimates first: a retry after `busy` re-sends them, and the store drops what it has.
  if (!frame.poses.empty()) {
    std::vector<Pose> poses(frame.poses.begin(), frame.poses.end());
    if (const auto ec = store_->append_poses(id, storage::kLiveRevision, std::move(poses), {})) {
      return admission_of(ec);
    }
  }
  if (!frame.steps.empty()) {
    std::vector<Step> steps(frame.steps.begin(), frame.steps.end());
    if (const auto ec = store_->append_steps(id, storage::kLiveRevision, std::move(steps), {})) {
      return admission_of(ec);
    }
  }
  std::vector<ImuSample> samples(frame.samples.begin(), frame.samples.end());
  storage::CommitCallback done;
  if (gatherer_) {
    done = [gatherer = gatherer_, id = std::string(frame.session_id),
            committed = std::move(committed)](std::error_code result) mutable {
      gatherer->add(id, std::move(committed), commit_of(result));
    };
  } else {
    done = [committed = std::move(committed)](std::error_code result) { committed(commit_of(result)); };
  }
  const auto ec = store_->append_samples(std::move(id), frame.seq, std::move(samples), std::move(done));
  return admission_of(ec);
}

void StorageSessionStore::close_session(const std::string& session_id, const SessionSummary& summary) {
  close_session_then(session_id, summary, [] {});
}

void StorageSessionStore::close_session_then(const std::string& session_id, const SessionSummary&,
                                             std::function<void()> committed) {
  storage::SessionUpdate update;
  update.status = storage::SessionStatus::closed;
  update.ended_unix_us = unix_now_us();
  // The update is ordered after the session's open chunks, which the writer commits with it.
  const auto ec = store_->update_session(session_id, std::move(update),
                                         [committed](std::error_code) { committed(); });
  if (ec) committed();  // refused: the session ends anyway (a restart marks it interrupted)
}

void StorageSessionStore::commit_soon(const std::string& session_id) {
  // An update of the session (here an empty one) makes the writer write its open chunks in
  // the next transaction, instead of after their linger.
  (void)store_->update_session(session_id, storage::SessionUpdate{}, {});
}

std::string StorageSessionStore::write_error() const {
  return store_->stats().write_error;
}

}  // namespace pdr::server
