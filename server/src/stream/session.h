// Internal to pdr::server: one streaming session at run time. It owns the SessionState and
// runs on its own strand, so estimator work never runs on a connection's strand; connections
// reach it only by posting (every public member function is thread-safe and returns at once).
// It talks back through DeviceLink / Subscriber, which post onto the connection's strand.
//
// Lifetime: held by the registry until it ends, and by the connections attached to it. It holds
// its attached device connection in turn (a cycle broken at detach, takeover and end): a
// connection paused for backpressure has no read or write in flight to keep it alive.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server_context.h"
#include "pdr/proto/stream_messages.h"
#include "stream/session_state.h"

namespace pdr::server {

/// What a session hands to its device connection in one go (keeps the posts per frame low).
struct Delivery {
  std::vector<std::shared_ptr<const std::string>> messages;  ///< in order
  std::uint32_t ack_seq = 0;    ///< 0: no ack in this delivery
  std::size_t frames_done = 0;  ///< frames of this connection the session has consumed
  std::uint32_t unacked_frames = 0;  ///< applied, not yet committed: the connection's read gate
  bool attached = false;        ///< the session accepted this connection (welcome included)
  std::optional<std::pair<std::uint16_t, std::string>> close;  ///< close code and reason, last
};

class DeviceLink {
 public:
  virtual ~DeviceLink() = default;
  virtual void deliver(Delivery delivery) = 0;  ///< thread-safe
};

class Subscriber {
 public:
  virtual ~Subscriber() = default;
  virtual void deliver_live(std::shared_ptr<const std::string> message) = 0;  ///< thread-safe
  /// The session is over (or refused the subscriber): send `last` if set, then close.
  virtual void close_live(std::uint16_t code, std::shared_ptr<const std::string> last) = 0;
};

/// A fresh epoch for a device link (unique in the process; 0 means "none").
std::uint64_t next_connection_epoch();

class Session : public std::enable_shared_from_this<Session> {
 public:
  /// `io`: where its strand runs (its first connection's, so that frames stay on one thread).
  /// `restored`: the session exists in storage already (a resume after a restart).
  Session(ServerContext& context, asio::io_context& io, SessionParams params, std::int64_t started_unix_ms,
          bool restored = false);
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  const std::string& id() const { return id_; }
  const std::string& device_id() const { return device_id_; }

  /// Once, right after construction: registers the session with storage.
  void start();
  /// Before the session is shared (any thread): feeds the stored frames through the estimator.
  /// Returns the poses and steps that produced, for storage to fill in what it lost.
  SessionState::FrameOutput restore(std::uint32_t last_seq, std::vector<ImuSample> samples);
  /// The latest pose (thread-safe snapshot), if any.
  std::optional<Pose> latest_pose() const;
  /// A device connection (new, or resuming with `resumed`) wants this session; its welcome
  /// names the connection's ack interval (0: an ack per frame).
  void attach(std::weak_ptr<DeviceLink> link, std::uint64_t epoch, bool resumed,
              std::uint32_t ack_interval_ms = 0);
  void submit(std::uint64_t epoch, proto::SampleBatch batch, proto::Encoding encoding);
  void end(std::uint64_t epoch);
  /// The connection with `epoch` must close (bad input): `closing` (its error message and close)
  /// goes to `link` after the acks of every frame the session accepted from it before.
  void fail(std::uint64_t epoch, std::shared_ptr<DeviceLink> link, Delivery closing);
  /// The connection with `epoch` is gone: linger for a resume.
  void detach(std::uint64_t epoch);
  void subscribe(std::weak_ptr<Subscriber> subscriber, std::uint64_t subscriber_id);
  void unsubscribe(std::uint64_t subscriber_id);
  /// Server shutdown: everything posted before is applied; then close with 1001.
  void shutdown();

 private:
  enum class Phase { open, ending, closed };
  enum class Gauge { none, active, lingering };

  template <class Handler>
  void post(Handler&& handler) {
    asio::post(strand_, std::forward<Handler>(handler));
  }

  void do_attach(const std::weak_ptr<DeviceLink>& link, std::uint64_t epoch, bool resumed,
                 std::uint32_t ack_interval_ms);
  void do_submit(std::uint64_t epoch, proto::SampleBatch& batch, proto::Encoding encoding);
  void publish(SessionState::FrameOutput& out, Delivery& delivery);
  void store_frame(SessionState::FrameOutput& out, Delivery& delivery);
  bool try_store(const FrameRecord& record);
  void retry_pending(error_code ec);
  void on_committed(std::uint32_t seq, StoreResult result);
  void on_committed_elsewhere(std::uint32_t seq, StoreResult result);
  void fail_storage(std::uint32_t seq);
  void do_end(std::uint64_t epoch);
  void do_fail(std::uint64_t epoch, const std::shared_ptr<DeviceLink>& link, Delivery& closing);
  void deliver_pending_close();
  void finish_end();
  void do_detach(std::uint64_t epoch);
  void on_linger_expired(error_code ec);
  void terminate(std::uint16_t close_code, std::shared_ptr<const std::string> last_message,
                 bool ended_by_device, bool end_stored = false);
  void broadcast(const std::shared_ptr<const std::string>& message);
  void deliver(Delivery delivery);
  std::shared_ptr<const std::string> count(SentType type, std::string text);
  void set_gauge(Gauge gauge);

  ServerContext& context_;
  Strand strand_;
  asio::steady_timer linger_timer_;
  const std::string id_;
  const std::string device_id_;
  SessionState state_;
  std::int64_t started_unix_ms_;
  Phase phase_ = Phase::open;
  Gauge gauge_ = Gauge::none;
  std::shared_ptr<DeviceLink> device_;  ///< the attached connection (see Lifetime)
  std::uint64_t device_epoch_ = 0;  ///< 0: no device attached
  std::vector<std::pair<std::uint64_t, std::weak_ptr<Subscriber>>> subscribers_;
  Delivery* building_ = nullptr;  ///< the delivery of the frame being applied (inline commits)
  std::optional<Delivery> pending_close_;  ///< a fail() waiting for storage to commit

  // Frames storage refused with `busy` (queue full), retried in order; the connection stops
  // reading once max_unacked_frames are uncommitted, so this stays bounded.
  struct PendingFrame {
    std::uint32_t seq = 0;
    std::vector<ImuSample> samples;
    std::vector<Pose> poses;
    std::vector<Step> steps;
    std::optional<std::int64_t> clock_offset_us;
    std::optional<CalibrationResult> calibration;
  };
  std::deque<PendingFrame> pending_;
  asio::steady_timer retry_timer_;
  // Commits reported from storage's thread: the highest seq committed, and whether a post to
  // the strand that will acknowledge it is on its way (one post, and one ack, for all the
  // frames of a session that one transaction committed).
  std::atomic<std::uint32_t> committed_through_{0};
  std::atomic<bool> commit_post_queued_{false};
  bool clock_offset_stored_ = false;
  bool end_requested_ = false;  ///< finish_end ran: waiting for storage to commit the end
  mutable std::mutex latest_mutex_;
  std::optional<Pose> latest_pose_;  ///< guarded by latest_mutex_ (read by the REST threads)
};

}  // namespace pdr::server
