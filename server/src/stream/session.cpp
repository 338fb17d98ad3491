#include "stream/session.h"

#include <algorithm>
#include <atomic>
#include <chrono>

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

/// The clock of ack intervals (the pipeline takes time as a number).
std::int64_t steady_now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

Session::Session(ServerContext& context, asio::io_context& io, SessionParams params,
                 std::int64_t started_unix_ms, bool restored)
    : context_(context),
      strand_(asio::make_strand(io)),
      linger_timer_(strand_),
      retry_timer_(strand_),
      ack_timer_(strand_),
      id_(params.session_id),
      device_id_(params.device_id),
      pipeline_(std::move(params), restored),
      started_unix_ms_(started_unix_ms) {}

void Session::start() {
  post([self = shared_from_this()] {
    std::weak_ptr<Session> weak = self;
    self->context_.store.open_session(self->pipeline_.state().info(self->started_unix_ms_),
                                      [weak](StoreResult result) {
                                        const auto session = weak.lock();
                                        if (!session) return;
                                        asio::dispatch(session->strand_, [session, result] {
                                          session->on_row_committed(result);
                                        });
                                      });
  });
}

SessionState::FrameOutput Session::restore(std::uint32_t last_seq, std::vector<ImuSample> samples) {
  SessionState::FrameOutput out = pipeline_.state().replay(last_seq, std::move(samples));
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
    live->deliver_live(self->count(SentType::live, proto::encode_live(self->pipeline_.state().live_message())));
  });
}

void Session::unsubscribe(std::uint64_t subscriber_id) {
  post([self = shared_from_this(), subscriber_id] {
    std::erase_if(self->subscribers_, [&](const auto& entry) { return entry.first == subscriber_id; });
  });
}

void Session::shutdown() {
  post([self = shared_from_this()] { self->do_shutdown(); });
}

// ---- on the strand ---------------------------------------------------------------------------

// The session's row is committed (or refused): a welcome waiting for it may go now.
void Session::on_row_committed(StoreResult result) {
  if (phase_ == Phase::closed) return;
  if (result != StoreResult::ok) return fail_storage(0);
  pipeline_.on_row_committed();
  if (!held_welcome_) return;
  Delivery welcome = std::move(*held_welcome_);
  held_welcome_.reset();
  if (device_) device_->deliver(std::move(welcome));
}

void Session::do_attach(const std::weak_ptr<DeviceLink>& link, std::uint64_t epoch, bool resumed,
                        std::uint32_t ack_interval_ms) {
  const auto device = link.lock();
  if (!device) return;
  if (phase_ != Phase::open || shutting_down_) {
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
  held_.clear();           // estimates held for the old connection are lost with it
  device_ = device;
  device_epoch_ = epoch;
  linger_timer_.cancel();
  set_gauge(Gauge::active);
  pipeline_.attach(ack_interval_ms);
  Delivery welcome;
  welcome.attached = true;
  proto::Welcome wire = pipeline_.state().welcome(resumed, wire_limits(context_.config));
  wire.ack_interval_ms = ack_interval_ms;
  welcome.messages.push_back(count(SentType::welcome, proto::encode_welcome(wire)));
  // A new session's welcome waits for its row: welcomed, a device may rely on resuming it.
  if (!pipeline_.row_committed()) {
    held_welcome_ = std::move(welcome);
    return;
  }
  held_welcome_.reset();
  device->deliver(std::move(welcome));
}

void Session::do_submit(std::uint64_t epoch, proto::SampleBatch& batch, proto::Encoding encoding) {
  add(context_.metrics.queued_frames, -1);
  if (phase_ != Phase::open || epoch != device_epoch_) return;  // a stale or finished connection
  if (shutting_down_) {
    // Read after the signal: not applied, so the close is not held up by its commit; the device
    // resends it after resume_seq.
    Delivery skipped;
    skipped.frames_done = 1;
    return deliver(std::move(skipped));
  }
  const std::size_t sample_count = batch.samples.size();
  Delivery delivery;
  delivery.frames_done = 1;
  const SessionState::FrameOutput out = pipeline_.apply(
      std::move(batch), unix_now_us(), [&](const SessionState::FrameOutput& applied) { publish(applied, delivery); });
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
      add(context_.metrics.duplicate_frames);  // the pipeline owes the committed point's ack
      break;
    case SessionState::FrameKind::applied:
      add(encoding == proto::Encoding::json ? context_.metrics.frames_json : context_.metrics.frames_binary);
      add(context_.metrics.samples_total, sample_count);
      write_frames();
      if (phase_ == Phase::closed) return;  // storage refused it: torn down
      break;
  }
  send_with_due_ack(std::move(delivery));
  if (refusal) do_fail(epoch, device_, *refusal);
}

// Estimates go to the device and every subscriber (one shared string each), warnings to the
// device only; the order is the one docs/protocol.md promises: poses, steps, calibration, warnings.
void Session::publish(const SessionState::FrameOutput& out, Delivery& delivery) {
  if (!out.poses.empty()) {
    std::lock_guard lock(latest_mutex_);
    latest_pose_ = out.poses.back();
  }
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

// Hands the pipeline's queued frames to storage; at `busy` tries again shortly (backpressure:
// nothing is acknowledged meanwhile, and the device's reads stop).
void Session::write_frames() {
  std::weak_ptr<Session> weak = weak_from_this();
  committing_inline_ = true;
  const IngestPipeline::Written written = pipeline_.write_pending([&](const FrameRecord& record) {
    const std::uint32_t seq = record.seq;
    return context_.store.append_frame(record, [weak, seq](StoreResult result) {
      const auto self = weak.lock();
      if (!self) return;
      // (The strand test first: committing_inline_ belongs to the strand.)
      if (self->strand_.running_in_this_thread() && self->committing_inline_) {
        // The in-memory store commits inside append_frame: the caller's delivery takes the ack.
        if (result == StoreResult::ok) return self->pipeline_.on_committed(seq);
        return self->pipeline_.on_store_failed(seq);
      }
      // Storage's thread: one call per transaction (session_store.h), so one post and one ack.
      asio::post(self->strand_, [self, seq, result] { self->on_committed(seq, result); });
    });
  });
  committing_inline_ = false;
  if (written == IngestPipeline::Written::failed) return fail_storage(pipeline_.failed_seq());
  if (written == IngestPipeline::Written::busy) {
    retry_timer_.expires_after(kStoreRetryPeriod);
    retry_timer_.async_wait([self = shared_from_this()](error_code ec) { self->retry_frames(ec); });
  }
}

void Session::retry_frames(error_code ec) {
  if (ec || phase_ == Phase::closed) return;
  write_frames();
  if (phase_ != Phase::closed && pipeline_.next_ack_due_ms()) send_with_due_ack({});  // an inline commit's
}

void Session::on_committed(std::uint32_t seq, StoreResult result) {
  if (phase_ == Phase::closed) return;
  if (result != StoreResult::ok) return fail_storage(seq);
  pipeline_.on_committed(seq);
  if (shutting_down_ && pipeline_.all_committed()) {
    return terminate(proto::close_code::going_away, nullptr, false);  // its final ack covers all
  }
  send_with_due_ack({});
  deliver_pending_close();
  if (phase_ == Phase::ending && pipeline_.all_committed()) finish_end();
}

// The pipeline decides whether an ack is due now; with an ack interval the estimates wait for it
// (docs/protocol.md section 2), and a held-back ack gets a timer.
void Session::send_with_due_ack(Delivery delivery) {
  const bool holding = pipeline_.ack_interval_ms() != 0;
  if (holding) {
    for (auto& message : delivery.messages) held_.push_back(std::move(message));
    delivery.messages.clear();
  }
  delivery.ack_seq = pipeline_.take_ack(steady_now_ms());
  if (delivery.ack_seq == 0) {
    arm_ack_timer();
  } else if (holding) {
    // What waited leaves with its ack, in one delivery (one send). An armed timer stays:
    // firing early it finds nothing due, or re-arms.
    delivery.messages = std::move(held_);
    held_.clear();
  }
  deliver(std::move(delivery));
}

void Session::arm_ack_timer() {
  const std::optional<std::int64_t> due_ms = pipeline_.next_ack_due_ms();
  if (!due_ms || ack_timer_armed_) return;
  ack_timer_armed_ = true;
  ack_timer_.expires_at(std::chrono::steady_clock::time_point(std::chrono::milliseconds(*due_ms)));
  ack_timer_.async_wait([self = shared_from_this()](error_code ec) { self->on_ack_timer(ec); });
}

void Session::on_ack_timer(error_code ec) {
  ack_timer_armed_ = false;
  if (ec || phase_ == Phase::closed) return;
  send_with_due_ack({});
}

// Before a close: the held estimates and the ack of everything committed, whatever the interval.
void Session::flush_with_final_ack() {
  Delivery delivery;
  delivery.messages = std::move(held_);
  held_.clear();
  delivery.ack_seq = pipeline_.take_final_ack();
  if (!delivery.messages.empty() || delivery.ack_seq != 0) deliver(std::move(delivery));
}

// Every frame the connection sent before its bad one was applied before this runs (one strand,
// posted in order); only their commits may still be on the way.
void Session::do_fail(std::uint64_t epoch, const std::shared_ptr<DeviceLink>& link, Delivery& closing) {
  if (phase_ != Phase::closed && epoch == device_epoch_ && !pipeline_.all_committed()) {
    pending_close_ = std::move(closing);
    return;
  }
  if (phase_ != Phase::closed && epoch == device_epoch_) {
    // Committed: the held estimates and the last ack go before the error and the close.
    flush_with_final_ack();
  }
  // Committed, or a stale connection (taken over, or the session is over): close it now.
  if (link) link->deliver(std::move(closing));
}

void Session::deliver_pending_close() {
  if (!pending_close_ || !pipeline_.all_committed()) return;
  Delivery closing = std::move(*pending_close_);
  pending_close_.reset();
  do_fail(device_epoch_, device_, closing);
}

// Storage refuses writes (disk full, read-only, ...): the device gets storage_unavailable and
// the session leaves memory without being marked closed, so that a later resume rebuilds it
// from what was committed (and acknowledged).
void Session::fail_storage(std::uint32_t seq) {
  if (pipeline_.torn_down()) return;
  const proto::ErrorCode code = proto::ErrorCode::storage_unavailable;
  const std::string reason = context_.store.write_error();
  auto message = count(SentType::error,
                       proto::encode_error(code,
                                           "the database does not accept writes" +
                                               (reason.empty() ? std::string() : " (" + reason + ")") +
                                               "; frame not acknowledged, resume later",
                                           seq));
  context_.metrics.count_error(code);
  tear_down({message, close_for(code), proto::close_code::try_again_later});
}

void Session::do_end(std::uint64_t epoch) {
  if (phase_ != Phase::open || epoch != device_epoch_) return;
  phase_ = Phase::ending;
  if (pipeline_.all_committed()) finish_end();
}

void Session::finish_end() {
  if (end_requested_) return;
  end_requested_ = true;
  SessionState& state = pipeline_.state();
  if (const std::optional<Pose> last = state.take_unsent_last_pose()) {
    const std::vector<Pose> poses{*last};
    auto message = count(SentType::poses, proto::encode_poses(state.accepted_seq(), poses));
    broadcast(message);
    Delivery delivery;
    delivery.messages.push_back(std::move(message));
    send_with_due_ack(std::move(delivery));
  }
  // `ended` goes out once storage has committed the end (and every estimate before it).
  std::weak_ptr<Session> weak = weak_from_this();
  context_.store.close_session_then(id_, state.summary(true), [weak] {
    const auto self = weak.lock();
    if (!self) return;
    asio::dispatch(self->strand_, [self] {
      if (self->phase_ == Phase::closed) return;
      self->terminate(proto::close_code::normal,
                      self->count(SentType::ended, proto::encode_ended(self->pipeline_.state().ended_message())),
                      true, true);
    });
  });
}

// Server shutdown: a device still waiting for commits gets them acknowledged before the close
// (on_committed closes once all are in); storage is asked not to linger over them.
void Session::do_shutdown() {
  if (phase_ == Phase::closed || shutting_down_) return;
  shutting_down_ = true;
  held_welcome_.reset();  // not welcomed yet: nothing of it to acknowledge
  if (device_ && !pipeline_.all_committed()) {
    context_.store.commit_soon(id_);
    return;
  }
  terminate(proto::close_code::going_away, nullptr, false);
}

// Ends the session for good: the device and the subscribers get `last_message` (if any) and
// `close_code`, storage gets the summary, the registry forgets the id.
void Session::terminate(std::uint16_t close_code, std::shared_ptr<const std::string> last_message,
                        bool ended_by_device, bool end_stored) {
  const std::string reason = close_code == proto::close_code::normal ? "session ended" : "server shutdown";
  if (!tear_down({last_message, {close_code, reason}, close_code})) return;
  // A shutdown leaves the session open in storage: after the restart the device may resume it.
  if (!end_stored && (ended_by_device || !context_.stopping)) {
    context_.store.close_session(id_, pipeline_.state().summary(ended_by_device));
  }
}

// The one teardown (storage failure, end, linger expiry, shutdown; the first wins): the device
// gets its held estimates and the ack of everything committed, then `last_message` and the
// close; subscribers get `last_message` and their close; the registry forgets the id.
bool Session::tear_down(Teardown how) {
  if (!pipeline_.begin_teardown()) return false;
  // Forget the id before anyone hears of the end: a device told `ended` may start a new
  // session at once (max_sessions), and REST must no longer call this one live.
  const std::shared_ptr<Session> keep = shared_from_this();
  context_.registry.remove(id_);
  phase_ = Phase::closed;
  linger_timer_.cancel();
  retry_timer_.cancel();
  ack_timer_.cancel();
  pending_close_.reset();  // the close below replaces it
  held_welcome_.reset();   // never welcomed: the close alone
  flush_with_final_ack();
  Delivery closing;
  if (how.last_message) closing.messages.push_back(how.last_message);
  closing.close = std::move(how.device_close);
  deliver(std::move(closing));
  for (const auto& [subscriber_id, weak] : subscribers_) {
    if (auto subscriber = weak.lock()) subscriber->close_live(how.subscriber_close, how.last_message);
  }
  subscribers_.clear();
  device_.reset();
  device_epoch_ = 0;
  set_gauge(Gauge::none);
  return true;
}

void Session::do_detach(std::uint64_t epoch) {
  if (epoch != device_epoch_ || epoch == 0) return;
  pending_close_.reset();
  held_welcome_.reset();
  held_.clear();  // lost with the link (docs/protocol.md section 2)
  device_.reset();
  device_epoch_ = 0;
  if (shutting_down_) return terminate(proto::close_code::going_away, nullptr, false);
  if (phase_ != Phase::open) return;  // ending: finishes when storage catches up
  set_gauge(Gauge::lingering);
  linger_timer_.expires_after(to_duration(context_.config.linger_s));
  linger_timer_.async_wait(
      [self = shared_from_this()](error_code ec) { self->on_linger_expired(ec); });
}

void Session::on_linger_expired(error_code ec) {
  if (ec || phase_ != Phase::open || device_epoch_ != 0) return;  // cancelled or resumed
  terminate(proto::close_code::normal,
            count(SentType::ended, proto::encode_ended(pipeline_.state().ended_message())), false);
}

void Session::broadcast(const std::shared_ptr<const std::string>& message) {
  for (const auto& [subscriber_id, weak] : subscribers_) {
    if (auto subscriber = weak.lock()) subscriber->deliver_live(message);
  }
}

void Session::deliver(Delivery delivery) {
  delivery.unacked_frames = pipeline_.uncommitted_frames();
  delivery.held_messages = held_.size();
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
