#include "stream/sensor_logger_push.h"

#include <algorithm>

#include "pdr/proto/sensor_logger.h"
#include "stream/session.h"
#include "stream/session_registry.h"

namespace pdr::server {

namespace sl = proto::sensor_logger;

// One app session's feed. Its mutex orders everything: two pushes of one phone may be handled
// on two pool threads at once, and frames must reach the Session in sequence order.
class PushFeed : public DeviceLink, public std::enable_shared_from_this<PushFeed> {
 public:
  PushFeed(ServerContext& context, PushRegistry& registry, std::string key, proto::Hello hello)
      : context_(context), registry_(registry), key_(std::move(key)), hello_(std::move(hello)),
        idle_timer_(context.io) {}

  struct Taken {
    bool duplicate = false;
    std::string session_id;  ///< empty until the first samples were built
    std::uint64_t samples = 0;
  };

  /// Takes one decoded message; throws ApiError when it cannot (nothing taken then).
  Taken take(const sl::PushMessage& message) {
    std::lock_guard lock(mutex_);
    if (ended_) throw ApiError(409, "push_session_ended", "this feed just ended; push again");
    // Backpressure: the storage writer is behind on this session's frames. Refusing now keeps
    // memory bounded and loses nothing that was acknowledged.
    if (unacked_frames_.load() >= context_.config.max_unacked_frames) {
      throw ApiError(503, "busy", "the server is behind on this session; the message was not taken");
    }
    Taken taken;
    taken.duplicate = !assembler_.add(message);
    if (!taken.duplicate) submit(assembler_.take_ready());
    arm_idle_timer();
    taken.session_id = session_ ? session_->id() : std::string();
    taken.samples = assembler_.diagnostics().samples;
    return taken;
  }

  void deliver(Delivery delivery) override {
    unacked_frames_.store(delivery.unacked_frames);
    if (delivery.close) {
      std::lock_guard lock(mutex_);
      end_locked(false);
    }
  }

  void stop() {
    std::lock_guard lock(mutex_);
    idle_timer_.cancel();
  }

 private:
  void arm_idle_timer() {
    idle_timer_.expires_after(to_duration(context_.config.idle_timeout_s));
    idle_timer_.async_wait([weak = weak_from_this()](error_code ec) {
      if (ec) return;
      if (auto self = weak.lock()) self->on_idle();
    });
  }

  void on_idle() {
    std::lock_guard lock(mutex_);
    if (ended_ || idle_timer_.expiry() > std::chrono::steady_clock::now()) return;  // re-armed since
    submit(assembler_.flush());
    end_locked(true);
  }

  // Samples in time order, to the session as frames of at most max_samples_per_frame.
  void submit(std::vector<ImuSample> samples) {
    if (samples.empty()) return;
    held_.insert(held_.end(), samples.begin(), samples.end());
    if (!session_ && !open_session()) return;  // held until a session can be opened
    const std::size_t per_frame = std::max<std::size_t>(1, context_.config.max_samples_per_frame);
    for (std::size_t first = 0; first < held_.size(); first += per_frame) {
      const std::size_t count = std::min(per_frame, held_.size() - first);
      proto::SampleBatch batch;
      batch.seq = ++seq_;
      batch.samples.assign(held_.begin() + static_cast<std::ptrdiff_t>(first),
                           held_.begin() + static_cast<std::ptrdiff_t>(first + count));
      session_->submit(epoch_, std::move(batch), proto::Encoding::json);
    }
    held_.clear();
  }

  // The app does not say its rate: the first built samples measure it (the hello's rate only
  // feeds the rate_mismatch warning; the estimator measures its own).
  bool open_session() {
    if (held_.size() < 2) return false;
    const double span_s = static_cast<double>(held_.back().t_us - held_.front().t_us) * 1e-6;
    if (span_s <= 0.0) return false;
    hello_.sample_rate_hz = std::clamp(static_cast<double>(held_.size() - 1) / span_s, proto::kMinSampleRateHz,
                                       proto::kMaxSampleRateHz);
    session_ = context_.registry.create(context_, context_.next_io(), hello_);
    if (!session_) throw ApiError(503, "too_many_sessions", "the server has max_sessions open; samples are held");
    epoch_ = next_connection_epoch();
    session_->attach(std::static_pointer_cast<DeviceLink>(shared_from_this()), epoch_, false);
    return true;
  }

  void end_locked(bool end_session) {
    if (ended_) return;
    ended_ = true;
    idle_timer_.cancel();
    if (session_ && end_session) session_->end(epoch_);
    registry_.erase(key_, this);
  }

  ServerContext& context_;
  PushRegistry& registry_;
  const std::string key_;
  proto::Hello hello_;
  std::mutex mutex_;
  sl::Assembler assembler_;
  std::vector<ImuSample> held_;  ///< built before a session could be opened
  std::shared_ptr<Session> session_;
  std::uint64_t epoch_ = 0;
  std::uint32_t seq_ = 0;
  std::atomic<std::uint32_t> unacked_frames_{0};
  bool ended_ = false;
  asio::steady_timer idle_timer_;
};

PushRegistry::~PushRegistry() { shutdown(); }

void PushRegistry::shutdown() {
  std::unordered_map<std::string, std::shared_ptr<PushFeed>> feeds;
  {
    std::lock_guard lock(mutex_);
    feeds.swap(feeds_);
  }
  for (const auto& [key, feed] : feeds) feed->stop();
}

void PushRegistry::erase(const std::string& key, const PushFeed* feed) {
  std::lock_guard lock(mutex_);
  const auto it = feeds_.find(key);
  if (it != feeds_.end() && it->second.get() == feed) feeds_.erase(it);
}

namespace {

// Device ids are [A-Za-z0-9._:-]{1,128}; the app's deviceId is a UUID, but keep to the rule.
std::string device_id_from(std::string_view app_device_id) {
  std::string id = "sensor-logger-";
  for (const char c : app_device_id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_' || c == ':' || c == '-';
    if (id.size() < proto::kMaxDeviceIdBytes) id += ok ? c : '_';
  }
  return id;
}

}  // namespace

RestResponse PushRegistry::handle(const Principal& principal, const PushOptions& options, std::string_view body) {
  proto::Result<sl::PushMessage> decoded = sl::decode_push(body);
  if (!decoded) {
    throw ApiError(400, std::string(proto::to_string(decoded.error().code)),
                   "not a Sensor Logger push message: " + decoded.error().message);
  }
  const sl::PushMessage& message = decoded.value();
  if (context_.stopping) throw ApiError(503, "shutting_down", "the server is stopping");
  if (const std::string refusal = context_.store.write_error(); !refusal.empty()) {
    throw ApiError(503, "storage_unavailable", "the database does not accept writes (" + refusal + ")");
  }
  std::string device_id = options.device_id.value_or(principal.device_id.value_or(device_id_from(message.device_id)));
  if (principal.device_id && *principal.device_id != device_id) {
    throw ApiError(403, "device_mismatch", "this ingest token belongs to device " + *principal.device_id);
  }
  const std::string key = device_id + '\n' + message.session_id;
  std::shared_ptr<PushFeed> feed;
  {
    std::lock_guard lock(mutex_);
    auto& slot = feeds_[key];
    if (!slot) {
      proto::Hello hello;
      hello.device_id = device_id;
      hello.placement = options.placement;
      hello.step_scale = options.step_scale;
      hello.output_rate_hz = options.output_rate_hz;
      slot = std::make_shared<PushFeed>(context_, *this, key, std::move(hello));
    }
    feed = slot;
  }
  const PushFeed::Taken taken = feed->take(message);
  nlohmann::json answer{{"taken", !taken.duplicate},
                        {"duplicate", taken.duplicate},
                        {"samples_built", taken.samples},
                        {"session_id", taken.session_id.empty() ? nlohmann::json() : nlohmann::json(taken.session_id)}};
  return json_response(200, answer.dump());
}

RestResponse post_sensor_logger(const RestCall& call) {
  PushOptions options;
  for (const auto& [key, value] :
       query_params(call.request.query, {"token", "device_id", "placement", "step_scale", "output_rate_hz"})) {
    if (key == "device_id") {
      check_device_id_param(key, value);
      options.device_id = value;
    } else if (key == "placement") {
      options.placement = placement_param(key, value);
    } else if (key == "step_scale") {
      options.step_scale = number_param(key, value, proto::kMinStepScale, proto::kMaxStepScale);
    } else if (key == "output_rate_hz") {
      options.output_rate_hz = number_param(key, value, 0, proto::kMaxOutputRateHz);
    }
  }
  if (call.context.pushes == nullptr) throw ApiError(503, "push_disabled", "this server takes no pushes");
  return call.context.pushes->handle(call.principal, options, call.request.body);
}

}  // namespace pdr::server
