#include "metrics.h"

#include <charconv>

namespace pdr::server {

namespace {

constexpr std::array<std::string_view, kSentTypeCount> kSentNames{
    "welcome", "ack", "poses", "step", "calibration", "ended", "error", "live"};

void header(std::string& out, std::string_view name, std::string_view type, std::string_view help) {
  out.append("# HELP ").append(name).append(" ").append(help).append("\n");
  out.append("# TYPE ").append(name).append(" ").append(type).append("\n");
}

template <class Number>
void sample(std::string& out, std::string_view name, std::string_view labels, Number value) {
  out.append(name);
  if (!labels.empty()) out.append("{").append(labels).append("}");
  std::array<char, 32> buffer{};
  const auto end = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value).ptr;
  out.append(" ").append(buffer.data(), end).append("\n");
}

template <class Atomic>
auto load(const Atomic& value) {
  return value.load(std::memory_order_relaxed);
}

}  // namespace

void Metrics::tick(std::chrono::steady_clock::time_point now) {
  const std::uint64_t samples = load(samples_total);
  const double elapsed_s = std::chrono::duration<double>(now - last_tick_).count();
  if (elapsed_s > 0.0) {
    samples_per_second.store(static_cast<double>(samples - last_tick_samples_) / elapsed_s,
                             std::memory_order_relaxed);
  }
  last_tick_ = now;
  last_tick_samples_ = samples;
}

double Metrics::uptime_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
}

std::string Metrics::render_prometheus() const {
  std::string out;
  out.reserve(4096);
  header(out, "pdr_sessions", "gauge", "Sessions with (active) or without (lingering) a device.");
  sample(out, "pdr_sessions", "state=\"active\"", load(sessions_active));
  sample(out, "pdr_sessions", "state=\"lingering\"", load(sessions_lingering));
  header(out, "pdr_connections", "gauge", "Open WebSocket connections.");
  sample(out, "pdr_connections", "kind=\"device\"", load(connections_device));
  sample(out, "pdr_connections", "kind=\"live\"", load(connections_live));
  header(out, "pdr_frames_total", "counter", "Sample frames applied, by encoding.");
  sample(out, "pdr_frames_total", "encoding=\"json\"", load(frames_json));
  sample(out, "pdr_frames_total", "encoding=\"binary\"", load(frames_binary));
  header(out, "pdr_samples_total", "counter", "Samples applied to estimators.");
  sample(out, "pdr_samples_total", "", load(samples_total));
  header(out, "pdr_samples_per_second", "gauge", "Samples applied during the last second.");
  sample(out, "pdr_samples_per_second", "", load(samples_per_second));
  header(out, "pdr_duplicate_frames_total", "counter", "Re-sent frames acknowledged, not applied.");
  sample(out, "pdr_duplicate_frames_total", "", load(duplicate_frames));
  header(out, "pdr_messages_sent_total", "counter", "Server messages queued for sending, by type.");
  for (std::size_t i = 0; i < kSentTypeCount; ++i) {
    sample(out, "pdr_messages_sent_total", "type=\"" + std::string(kSentNames[i]) + "\"", load(sent_[i]));
  }
  header(out, "pdr_errors_total", "counter", "Errors and warnings sent, by stable code.");
  for (std::size_t i = 0; i < proto::kErrorCodeCount; ++i) {
    const std::string labels = "code=\"" + std::string(proto::to_string(static_cast<proto::ErrorCode>(i))) + "\"";
    sample(out, "pdr_errors_total", labels, load(errors_[i]));
  }
  header(out, "pdr_queued_frames", "gauge", "Frames waiting for an estimator, all sessions.");
  sample(out, "pdr_queued_frames", "", load(queued_frames));
  header(out, "pdr_write_queue_messages", "gauge", "Messages waiting to be written, all connections.");
  sample(out, "pdr_write_queue_messages", "", load(write_queue_messages));
  header(out, "pdr_backpressure_pauses_total", "counter", "Times a socket stopped being read because a queue was full.");
  sample(out, "pdr_backpressure_pauses_total", "", load(backpressure_pauses));
  header(out, "pdr_http_requests_total", "counter", "Plain HTTP requests served.");
  sample(out, "pdr_http_requests_total", "", load(http_requests));
  header(out, "pdr_uptime_seconds", "gauge", "Seconds since the server started.");
  sample(out, "pdr_uptime_seconds", "", uptime_s());
  return out;
}

}  // namespace pdr::server
