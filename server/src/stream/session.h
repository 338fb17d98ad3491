// Internal to pdr::server: one streaming session at run time: the plumbing around its
// IngestPipeline (frames -> storage -> cumulative acks, ingest_pipeline.h). It runs on its own
// strand, so estimator work never runs on a connection's strand; connections reach it only by
// posting (every public member function is thread-safe and returns at once). It talks back
// through DeviceLink / Subscriber, which post onto the connection's strand. With an ack
// interval it holds the device's estimates until the ack that covers them (docs/protocol.md).
//
// Lifetime: held by the registry until it ends, and by the connections attached to it. It holds
// its attached device connection in turn (a cycle broken at detach, takeover and end): a
// connection paused for backpressure has no read or write in flight to keep it alive.
#pragma once

#include <cstdint>
#include <mutex>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server_context.h"
#include "pdr/proto/stream_messages.h"
#include "stream/ingest_pipeline.h"
#include "stream/session_state.h"

namespace pdr::server {

/// What a session hands to its device connection in one go (keeps the posts per frame low).
struct Delivery {
  std::vector<std::shared_ptr<const std::string>> messages;  ///< in order
  std::uint32_t ack_seq = 0;    ///< 0: no ack in this delivery
  std::size_t frames_done = 0;  ///< frames of this connection the session has consumed
  std::uint32_t unacked_frames = 0;  ///< applied, not yet committed: the connection's read gate
  std::size_t held_messages = 0;  ///< estimates the session holds for the next ack (read gate)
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
  /// Server shutdown: everything posted before is applied and, once storage has committed it,
  /// acknowledged; then close with 1001.
  void shutdown();

 private:
  enum class Phase { open, ending, closed };
  enum class Gauge { none, active, lingering };
  /// How the session ends (one teardown for every way).
  struct Teardown {
    std::shared_ptr<const std::string> last_message;  ///< to the device and subscribers, or null
    std::pair<std::uint16_t, std::string> device_close;
    std::uint16_t subscriber_close = 0;
  };

  template <class Handler>
  void post(Handler&& handler) {
    asio::post(strand_, std::forward<Handler>(handler));
  }

  void on_row_committed(StoreResult result);
  void do_attach(const std::weak_ptr<DeviceLink>& link, std::uint64_t epoch, bool resumed,
                 std::uint32_t ack_interval_ms);
  void do_submit(std::uint64_t epoch, proto::SampleBatch& batch, proto::Encoding encoding);
  void publish(const SessionState::FrameOutput& out, Delivery& delivery);
  void write_frames();
  void retry_frames(error_code ec);
  void on_committed(std::uint32_t seq, StoreResult result);
  void send_with_due_ack(Delivery delivery);
  void arm_ack_timer();
  void on_ack_timer(error_code ec);
  void fail_storage(std::uint32_t seq);
  void do_end(std::uint64_t epoch);
  void do_fail(std::uint64_t epoch, const std::shared_ptr<DeviceLink>& link, Delivery& closing);
  void deliver_pending_close();
  void finish_end();
  void do_shutdown();
  void do_detach(std::uint64_t epoch);
  void on_linger_expired(error_code ec);
  void terminate(std::uint16_t close_code, std::shared_ptr<const std::string> last_message,
                 bool ended_by_device, bool end_stored = false);
  bool tear_down(Teardown how);
  void flush_with_final_ack();
  void broadcast(const std::shared_ptr<const std::string>& message);
  void deliver(Delivery delivery);
  std::shared_ptr<const std::string> count(SentType type, std::string text);
  void set_gauge(Gauge gauge);

  ServerContext& context_;
  Strand strand_;
  asio::steady_timer linger_timer_;
  asio::steady_timer retry_timer_;  ///< storage said busy: hand the queued frames again
  asio::steady_timer ack_timer_;    ///< the next ack the interval holds back, when armed
  const std::string id_;
  const std::string device_id_;
  IngestPipeline pipeline_;
  std::int64_t started_unix_ms_;
  Phase phase_ = Phase::open;
  Gauge gauge_ = Gauge::none;
  std::shared_ptr<DeviceLink> device_;  ///< the attached connection (see Lifetime)
  std::uint64_t device_epoch_ = 0;  ///< 0: no device attached
  std::vector<std::pair<std::uint64_t, std::weak_ptr<Subscriber>>> subscribers_;
  std::optional<Delivery> pending_close_;  ///< a fail() waiting for storage to commit
  std::optional<Delivery> held_welcome_;   ///< waiting for storage to commit the session's row
  std::vector<std::shared_ptr<const std::string>> held_;  ///< estimates waiting for their ack
  bool ack_timer_armed_ = false;
  bool committing_inline_ = false;  ///< inside write_frames: a commit's ack joins that delivery
  bool end_requested_ = false;  ///< finish_end ran: waiting for storage to commit the end
  bool shutting_down_ = false;  ///< server shutdown: close once what was applied is committed
  mutable std::mutex latest_mutex_;
  std::optional<Pose> latest_pose_;  ///< guarded by latest_mutex_ (read by the REST threads)
};

}  // namespace pdr::server
