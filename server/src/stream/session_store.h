// The storage seam of the server: what a session hands to storage, and when it may acknowledge.
// StorageSessionStore (src/stream/storage_session_store.h) puts a storage::Store behind it; the
// server never sees more.
//
// Contract:
// - Calls for one session come from that session's strand, one at a time and in order; calls
//   for different sessions may come concurrently from several threads.
// - No call may block on I/O: an implementation queues the work (to its own writer thread)
//   and returns.
// - append_frame() gets every sequence number once, in increasing order (again only after it
//   returned `busy`), with the samples in SI units as the estimator consumed them. The session
//   acknowledges `seq` to the device only after `committed(StoreResult::ok)` ran for it (or
//   for a later one): the durability contract. `committed` may run on any thread.
// - One answer per transaction: when one storage transaction commits several frames of a
//   session, only the callback of the last of them runs (with ok: that frame and every earlier
//   one are durable); the earlier ones are dropped unrun. So a session acknowledges a
//   transaction's frames with one ack. A failed frame's callback always runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/core/estimator.h"
#include "pdr/core/types.h"
#include "pdr/proto/stream_messages.h"

namespace pdr::server {

/// What a session hands storage when it opens (from the hello). Not storage::SessionInfo, the
/// stored row the REST API reads back.
struct SessionStart {
  std::string session_id;
  std::string device_id;
  double sample_rate_hz = 0.0;
  proto::Placement placement = proto::Placement::foot;
  EstimatorSettings settings;
  double output_rate_hz = 0.0;
  std::int64_t started_unix_ms = 0;  ///< wall clock at the hello
  proto::AccelUnit accel_unit = proto::AccelUnit::mps2;  ///< as declared (storage holds SI)
  proto::GyroUnit gyro_unit = proto::GyroUnit::radps;
};

struct SessionSummary {
  std::uint32_t last_seq = 0;
  std::uint64_t samples = 0;
  std::uint32_t steps = 0;
  double distance_m = 0.0;
  CalibrationResult calibration;
  bool ended_by_device = false;  ///< `end` from the device; false: linger expired or shutdown
};

/// What became of a write. append_frame() returns ok (queued: the callback runs at most once,
/// later; see "one answer per transaction" above),
/// busy (nothing queued, the store's queue is full: retry later; no callback) or unavailable
/// (refused: disk full or read-only; no callback). The callback gets ok (committed: durable),
/// unavailable or failed (nothing of the frame is durable, do not acknowledge).
enum class StoreResult { ok, busy, unavailable, failed };
using CommitCallback = std::function<void(StoreResult)>;

/// One applied frame as storage sees it.
struct FrameRecord {
  std::string_view session_id;
  std::uint32_t seq = 0;
  std::span<const ImuSample> samples;  ///< SI units
  std::span<const Pose> poses;         ///< at the session's output rate
  std::span<const Step> steps;
  std::optional<std::int64_t> clock_offset_us;    ///< first frame: unix_us = t_us + offset
  std::optional<CalibrationResult> calibration;   ///< calibration changed in this frame
};

class SessionStore {
 public:
  virtual ~SessionStore() = default;
  /// Registers a new session; `opened` runs once (any thread, or inline) when its row is
  /// committed (ok) or refused: a device is welcomed only after that.
  virtual void open_session(const SessionStart& info, CommitCallback opened) = 0;
  /// Samples and estimates of one frame. Re-appending a frame after `busy` is safe: estimates
  /// already stored are recognised by time (poses) and index (steps).
  virtual StoreResult append_frame(const FrameRecord& frame, CommitCallback committed) = 0;
  virtual void close_session(const std::string& session_id, const SessionSummary& summary) = 0;
  /// close_session, then `committed` (any thread) once the end and everything queued before it
  /// is durable (or failed): the device hears `ended` only then, so a read that follows sees
  /// the whole session. Default: close_session() and `committed` at once.
  virtual void close_session_then(const std::string& session_id, const SessionSummary& summary,
                                  std::function<void()> committed) {
    close_session(session_id, summary);
    committed();
  }
  /// Asks storage to commit what it holds of the session soon, without waiting for its usual
  /// batching delay (a graceful shutdown acknowledges everything before closing). Default: none.
  virtual void commit_soon(const std::string& session_id) { (void)session_id; }
  /// Stable code of the current write refusal ("disk_full", "read_only"), "" when writable.
  virtual std::string write_error() const { return {}; }
};

/// Keeps counts (and, if asked, the samples) in memory and commits at once (inline callback).
/// Thread-safe: one mutex, held only for map updates.
class InMemorySessionStore final : public SessionStore {
 public:
  struct Options {
    bool keep_samples = false;  ///< tests: keep every sample; the server keeps only counts
  };
  struct Record {
    SessionStart info;
    std::vector<std::uint32_t> seqs;  ///< every seq appended, in order (only with keep_samples)
    std::vector<ImuSample> samples;   ///< only with keep_samples
    std::uint64_t sample_count = 0;
    std::uint64_t pose_count = 0;
    std::uint64_t step_count = 0;
    std::uint32_t last_seq = 0;
    bool closed = false;
    SessionSummary summary;
  };

  InMemorySessionStore() : InMemorySessionStore(Options{}) {}
  explicit InMemorySessionStore(Options options) : options_(options) {}

  void open_session(const SessionStart& info, CommitCallback opened) override;
  StoreResult append_frame(const FrameRecord& frame, CommitCallback committed) override;
  void close_session(const std::string& session_id, const SessionSummary& summary) override;

  /// A copy of one session's record (empty record if unknown).
  Record record(const std::string& session_id) const;
  std::size_t session_count() const;

 private:
  Options options_;
  mutable std::mutex mutex_;
  std::map<std::string, Record> records_;  ///< closed sessions are erased unless keep_samples
};

}  // namespace pdr::server
