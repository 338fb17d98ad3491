#include "stream/session.h"

#include <algorithm>

#include "pdr/proto/json_codec.h"
#include "stream/storage_session_store.h"
#include "stream/session_registry.h"

namespace pdr::server {

std::uint64_t next_connection_epoch() {
  static std::atomic<std::uint64_t> counter{0};
  return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

namespace {

proto::Limits wire_limits(const ServerConfig& config) {
  return {config.max_frame_bytes, config.max_samples_per_frame, config.idle_timeout_s,
          config.linger_s};
}

std::pair<std::uint16_t, std::string> close_for(proto::ErrorCode code) {
  return {proto::close_code_for(code), std::string(proto::to_string(code))};
}


constexpr auto kStoreRetryPeriod = std::chrono::milliseconds(10);

}  // namespace

Session::Session(ServerContext& context, asio::io_context& io, SessionParams params,
                 std::int64_t started_unix_ms, bool restored)
    : context_(context),
      strand_(asio::make_strand(io)),
      linger_timer_(strand_),
      id_(params.session_id),
      device_id_(params.device_id),
      state_(std::move(params)),
      started_unix_ms_(started_unix_ms),
      retry_timer_(strand_),
      clock_offset_stored_(restored) {}

void Session::start() {
  post([self = shared_from_this()] { self->context_.store.open_session(self->state_.info(self->started_unix_ms_)); });
}

SessionState::FrameOutput Session::restore(std::uint32_t last_seq, std::vector<ImuSample> samples) {
  SessionState::FrameOutput out = state_.replay(last_seq, std::move(samples));
  if (!out.poses.empty()) {
    std::lock_guard lock(latest_mutex_);
    latest_pose_ = out.poses.back();
  }
  return out;
}

std::optional<Pose> Session::latest_pose() const {
  std::lock_guard lock(latest_mutex_);
  return latest_pose_;
}

void Session::attach(std::weak_ptr<DeviceLink> link, std::uint64_t epoch, bool resumed,
                     std::uint32_t ack_interval_ms) {
  post([self = shared_from_this(), link = std::move(link), epoch, resumed, ack_interval_ms] {
    self->do_attach(link, epoch, resumed, ack_interval_ms);
  });
}

void Session::submit(std::uint64_t epoch, proto::SampleBatch batch, proto::Encoding encoding) {
  post([self = shared_from_this(), epoch, batch = std::move(batch), encoding]() mutable {
    self->do_submit(epoch, batch, encoding);
  });
}

void Session::end(std::uint64_t epoch) {
  post([self = shared_from_this(), epoch] { self->do_end(epoch); });
}

void Session::fail(std::uint64_t epoch, std::shared_ptr<DeviceLink> link, Delivery closing) {
  post([self = shared_from_this(), epoch, link = std::move(link), closing = std::move(closing)]() mutable {
    self->do_fail(epoch, link, closing);
  });
}

void Session::detach(std::uint64_t epoch) {
  post([self = shared_from_this(), epoch] { self->do_detach(epoch); });
}

void Session::subscribe(std::weak_ptr<Subscriber> subscriber, std::uint64_t subscriber_id) {
  post([self = shared_from_this(), subscriber = std::move(subscriber), subscriber_id] {
    const auto live = subscriber.lock();
    if (!live) return;
    if (self->phase_ == Phase::closed) {
      live->close_live(proto::close_code::unknown_session,
                       self->count(SentType::error, proto::encode_error(proto::ErrorCode::unknown_session,
                                                                        "the session has ended")));
      return;
    }
    if (self->subscribers_.size() >= self->context_.config.max_subscribers) {
      self->context_.metrics.count_error(proto::ErrorCode::too_many_subscribers);
      live->close_live(proto::close_code::server_full,
                       self->count(SentType::error,
                                   proto::encode_error(proto::ErrorCode::too_many_subscribers,
                                                       "this session has the most live subscribers allowed")));
      return;
    }
    self->subscribers_.emplace_back(subscriber_id, subscriber);
    live->deliver_live(self->count(SentType::live, proto::encode_live(self->state_.live_message())));
  });
}

void Session::unsubscribe(std::uint64_t subscriber_id) {
  post([self = shared_from_this(), subscriber_id] {
    std::erase_if(self->subscribers_, [&](const auto& entry) { return entry.first == subscriber_id; });
  });
}

void Session::shutdown() {
  post([self = shared_from_this()] {
    if (self->phase_ == Phase::closed) return;
    self->terminate(proto::close_code::going_away, nullptr, false);
  });
}

// ---- on the strand ---------------------------------------------------------------------------

void Session::do_attach(const std::weak_ptr<DeviceLink>& link, std::uint64_t epoch, bool resumed,
                        std::uint32_t ack_interval_ms) {
  const auto device = link.lock();
  if (!device) return;
  if (phase_ != Phase::open) {
    Delivery refusal;
    if (context_.stopping) {
      refusal.close = std::pair<std::uint16_t, std::string>{proto::close_code::going_away, "server shutdown"};
    } else {
      context_.metrics.count_error(proto::ErrorCode::unknown_session);
      refusal.messages.push_back(count(
          SentType::error, proto::encode_error(proto::ErrorCode::unknown_session, "the session has ended")));
      refusal.close = close_for(proto::ErrorCode::unknown_session);
    }
    device->deliver(std::move(refusal));
    return;
  }
  if (device_ && device_epoch_ != 0 && device_epoch_ != epoch) {
    context_.metrics.count_error(proto::ErrorCode::session_taken_over);
    Delivery takeover;
    takeover.messages.push_back(count(SentType::error, proto::encode_error(proto::ErrorCode::session_taken_over,
                                                                           "another connection resumed this session")));
    takeover.close = close_for(proto::ErrorCode::session_taken_over);
    device_->deliver(std::move(takeover));
  }
  pending_close_.reset();  // the old connection's: it is closed by the takeover above
  device_ = device;
  device_epoch_ = epoch;
  linger_timer_.cancel();
  set_gauge(Gauge::active);
  Delivery welcome;
  welcome.attached = true;
  proto::Welcome wire = state_.welcome(resumed, wire_limits(context_.config));
  wire.ack_interval_ms = ack_interval_ms;
  welcome.messages.push_back(count(SentType::welcome, proto::encode_welcome(wire)));
  device->deliver(std::move(welcome));
}

void Session::do_submit(std::uint64_t epoch, proto::SampleBatch& batch, proto::Encoding encoding) {
  add(context_.metrics.queued_frames, -1);
  if (phase_ != Phase::open || epoch != device_epoch_) return;  // a stale or finished connection
  SessionState::FrameOutput out = state_.apply(std::move(batch));
  Delivery delivery;
  delivery.frames_done = 1;
  std::optional<Delivery> refusal;  // a gap ends the connection, after the acks before it
  switch (out.kind) {
    case SessionState::FrameKind::gap:
      context_.metrics.count_error(proto::ErrorCode::sequence_gap);
      refusal.emplace();
      refusal->messages.push_back(
          count(SentType::error, proto::encode_error(proto::ErrorCode::sequence_gap,
                                                     "expected seq " + std::to_string(out.expected_seq) +
                                                         ", got " + std::to_string(out.seq),
                                                     out.seq)));
      refusal->close = close_for(proto::ErrorCode::sequence_gap);
      break;
    case SessionState::FrameKind::duplicate:
      add(context_.metrics.duplicate_frames);
      delivery.ack_seq = state_.acked_seq();
      break;
    case SessionState::FrameKind::applied:
      add(encoding == proto::Encoding::json ? context_.metrics.frames_json : context_.metrics.frames_binary);
      add(context_.metrics.samples_total, out.samples.size());
      publish(out, delivery);
      store_frame(out, delivery);
      break;
  }
  deliver(std::move(delivery));
  if (refusal) do_fail(epoch, device_, *refusal);
}

// Estimates go to the device and every subscriber (one shared string each), warnings to the
// device only; the order is the one docs/protocol.md promises: poses, steps, calibration, warnings.
void Session::publish(SessionState::FrameOutput& out, Delivery& delivery) {
  const auto share = [&](SentType type, std::string text) {
    auto message = count(type, std::move(text));
    broadcast(message);
    delivery.messages.push_back(std::move(message));
  };
  if (!out.poses.empty()) share(SentType::poses, proto::encode_poses(out.seq, out.poses));
  for (const Step& step : out.steps) share(SentType::step, proto::encode_step(out.seq, step));
  if (out.calibration_changed) {
    share(SentType::calibration, proto::encode_calibration(out.seq, *out.calibration_changed));
  }
  for (const SessionState::Warning& warning : out.warnings) {
    context_.metrics.count_error(warning.code);
    delivery.messages.push_back(
        count(SentType::error, proto::encode_error(warning.code, warning.message, out.seq)));
  }
}

void Session::store_frame(SessionState::FrameOutput& out, Delivery& delivery) {
  if (!out.poses.empty()) {
    std::lock_guard lock(latest_mutex_);
    latest_pose_ = out.poses.back();
  }
  PendingFrame frame{out.seq, std::move(out.samples), std::move(out.poses), std::move(out.steps), {},
                     out.calibration_changed};
  if (!clock_offset_stored_ && !frame.samples.empty()) {
    frame.clock_offset_us = unix_now_us() - frame.samples.front().t_us;
    clock_offset_stored_ = true;
  }
  // An inline commit (the in-memory store) puts its ack into this frame's delivery.
  building_ = &delivery;
  pending_.push_back(std::move(frame));
  retry_pending({});
  building_ = nullptr;
}

// Hands the pending frames to storage in order; stops at the first `busy` and tries again
// shortly (backpressure: nothing is acknowledged meanwhile, and the device's reads stop).
void Session::retry_pending(error_code ec) {
  if (ec || phase_ == Phase::closed) return;
  while (!pending_.empty()) {
    const PendingFrame& frame = pending_.front();
    FrameRecord record{id_, frame.seq, frame.samples, frame.poses, frame.steps, frame.clock_offset_us,
                       frame.calibration};
    std::weak_ptr<Session> weak = weak_from_this();
    const std::uint32_t seq = frame.seq;
    const StoreResult result = context_.store.append_frame(record, [weak, seq](StoreResult committed) {
      const auto self = weak.lock();
      if (!self) return;
      if (self->strand_.running_in_this_thread()) return self->on_committed(seq, committed);  // inline
      self->on_committed_elsewhere(seq, committed);
    });
    if (result == StoreResult::busy) {
      retry_timer_.expires_after(kStoreRetryPeriod);
      retry_timer_.async_wait([self = shared_from_this()](error_code timer_ec) { self->retry_pending(timer_ec); });
      return;
    }
    pending_.pop_front();
    if (result != StoreResult::ok) return fail_storage(seq);
  }
}

// On storage's thread. Commits come in seq order, so a later one acknowledges every earlier
// frame too: while a post is queued, a new commit only raises committed_through_, which that
// post reads when it runs (sequentially consistent: a raise that finds the flag still set
// happens before the post clears it and then loads the seq). A failure goes on its own post.
// A commit that a queued post will cover takes no reference (it runs for every frame).
void Session::on_committed_elsewhere(std::uint32_t seq, StoreResult result) {
  if (result != StoreResult::ok) {
    asio::post(strand_, [self = shared_from_this(), seq, result] { self->on_committed(seq, result); });
    return;
  }
  std::uint32_t through = committed_through_.load();
  while (seq > through && !committed_through_.compare_exchange_weak(through, seq)) {
  }
  if (commit_post_queued_.exchange(true)) return;
  asio::post(strand_, [self = shared_from_this()] {
    self->commit_post_queued_.store(false);
    self->on_committed(self->committed_through_.load(), StoreResult::ok);
  });
}

void Session::on_committed(std::uint32_t seq, StoreResult result) {
  if (phase_ == Phase::closed) return;
  if (result != StoreResult::ok) return fail_storage(seq);
  Delivery standalone;
  Delivery& delivery = building_ != nullptr ? *building_ : standalone;
  delivery.ack_seq = state_.commit(seq);
  if (building_ == nullptr) {
    deliver(std::move(standalone));
    deliver_pending_close();
  }
  if (phase_ == Phase::ending && state_.all_committed()) finish_end();
}

// Every frame the connection sent before its bad one was applied before this runs (one strand,
// posted in order); only their commits may still be on the way.
void Session::do_fail(std::uint64_t epoch, const std::shared_ptr<DeviceLink>& link, Delivery& closing) {
  if (phase_ != Phase::closed && epoch == device_epoch_ && !state_.all_committed()) {
    pending_close_ = std::move(closing);
    return;
  }
  // Committed, or a stale connection (taken over, or the session is over): close it now.
  if (link) link->deliver(std::move(closing));
}

void Session::deliver_pending_close() {
  if (!pending_close_ || !state_.all_committed()) return;
  Delivery closing = std::move(*pending_close_);
  pending_close_.reset();
  deliver(std::move(closing));
}

// Storage refuses writes (disk full, read-only, ...): the device gets storage_unavailable and
// the session leaves memory without being marked closed, so that a later resume rebuilds it
// from what was committed (and acknowledged).
void Session::fail_storage(std::uint32_t seq) {
  if (phase_ == Phase::closed) return;
  phase_ = Phase::closed;
  const proto::ErrorCode code = proto::ErrorCode::storage_unavailable;
  context_.metrics.count_error(code);
  const std::string reason = context_.store.write_error();
  auto message = count(SentType::error,
                       proto::encode_error(code,
                                           "the database does not accept writes" +
                                               (reason.empty() ? std::string() : " (" + reason + ")") +
                                               "; frame not acknowledged, resume later",
                                           seq));
  linger_timer_.cancel();
  retry_timer_.cancel();
  pending_.clear();
  pending_close_.reset();
  Delivery delivery;
  delivery.messages.push_back(message);
  delivery.close = close_for(code);
  deliver(std::move(delivery));
  for (const auto& [subscriber_id, weak] : subscribers_) {
    if (auto subscriber = weak.lock()) subscriber->close_live(proto::close_code::try_again_later, message);
  }
  subscribers_.clear();
  device_.reset();
  device_epoch_ = 0;
  set_gauge(Gauge::none);
  context_.registry.remove(id_);
}

void Session::do_end(std::uint64_t epoch) {
  if (phase_ != Phase::open || epoch != device_epoch_) return;
  phase_ = Phase::ending;
  if (state_.all_committed()) finish_end();
}

void Session::finish_end() {
  if (end_requested_) return;
  end_requested_ = true;
  if (const std::optional<Pose> last = state_.take_unsent_last_pose()) {
    const std::vector<Pose> poses{*last};
    auto message = count(SentType::poses, proto::encode_poses(state_.accepted_seq(), poses));
    broadcast(message);
    Delivery delivery;
    delivery.messages.push_back(std::move(message));
    deliver(std::move(delivery));
  }
  // `ended` goes out once storage has committed the end (and every estimate before it).
  std::weak_ptr<Session> weak = weak_from_this();
  context_.store.close_session_then(id_, state_.summary(true), [weak] {
    const auto self = weak.lock();
    if (!self) return;
    asio::dispatch(self->strand_, [self] {
      if (self->phase_ == Phase::closed) return;
      self->terminate(proto::close_code::normal,
                      self->count(SentType::ended, proto::encode_ended(self->state_.ended_message())), true, true);
    });
  });
}

// Ends the session for good: the device and the subscribers get `last_message` (if any) and
// `close_code`, storage gets the summary, the registry forgets the id.
void Session::terminate(std::uint16_t close_code, std::shared_ptr<const std::string> last_message,
                        bool ended_by_device, bool end_stored) {
  // Forget the id before anyone hears of the end: a device told `ended` may start a new
  // session at once (max_sessions), and REST must no longer call this one live.
  const std::shared_ptr<Session> keep = shared_from_this();
  context_.registry.remove(id_);
  phase_ = Phase::closed;
  linger_timer_.cancel();
  pending_close_.reset();  // the close below replaces it
  Delivery delivery;
  if (last_message) delivery.messages.push_back(last_message);
  delivery.ack_seq = state_.acked_seq();
  delivery.close = std::pair<std::uint16_t, std::string>{
      close_code, close_code == proto::close_code::normal ? "session ended" : "server shutdown"};
  deliver(std::move(delivery));
  for (const auto& [subscriber_id, weak] : subscribers_) {
    if (auto subscriber = weak.lock()) subscriber->close_live(close_code, last_message);
  }
  subscribers_.clear();
  device_.reset();
  device_epoch_ = 0;
  set_gauge(Gauge::none);
  retry_timer_.cancel();
  // A shutdown leaves the session open in storage: after the restart the device may resume it.
  if (!end_stored && (ended_by_device || !context_.stopping)) {
    context_.store.close_session(id_, state_.summary(ended_by_device));
  }
}

void Session::do_detach(std::uint64_t epoch) {
  if (epoch != device_epoch_ || epoch == 0) return;
  pending_close_.reset();
  device_.reset();
  device_epoch_ = 0;
  if (phase_ != Phase::open) return;  // ending: finishes when storage catches up
  set_gauge(Gauge::lingering);
  linger_timer_.expires_after(to_duration(context_.config.linger_s));
  linger_timer_.async_wait(
      [self = shared_from_this()](error_code ec) { self->on_linger_expired(ec); });
}

void Session::on_linger_expired(error_code ec) {
  if (ec || phase_ != Phase::open || device_epoch_ != 0) return;  // cancelled or resumed
  terminate(proto::close_code::normal, count(SentType::ended, proto::encode_ended(state_.ended_message())),
            false);
}

void Session::broadcast(const std::shared_ptr<const std::string>& message) {
  for (const auto& [subscriber_id, weak] : subscribers_) {
    if (auto subscriber = weak.lock()) subscriber->deliver_live(message);
  }
}

void Session::deliver(Delivery delivery) {
  delivery.unacked_frames = state_.accepted_seq() - state_.acked_seq();
  if (device_) device_->deliver(std::move(delivery));
}

std::shared_ptr<const std::string> Session::count(SentType type, std::string text) {
  context_.metrics.count_sent(type);
  return std::make_shared<const std::string>(std::move(text));
}

void Session::set_gauge(Gauge gauge) {
  if (gauge == gauge_) return;
  if (gauge_ == Gauge::active) add(context_.metrics.sessions_active, -1);
  if (gauge_ == Gauge::lingering) add(context_.metrics.sessions_lingering, -1);
  if (gauge == Gauge::active) add(context_.metrics.sessions_active, 1);
  if (gauge == Gauge::lingering) add(context_.metrics.sessions_lingering, 1);
  gauge_ = gauge;
}

}  // namespace pdr::server
