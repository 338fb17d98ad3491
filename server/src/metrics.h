// Server counters and gauges, updated lock-free from any thread and rendered as Prometheus
// text (docs/protocol.md section 11). Relaxed atomics: each figure is exact, a scrape is not
// a consistent snapshot across figures (Prometheus does not need one).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include "pdr/proto/stream_messages.h"

namespace pdr::server {

enum class SentType : std::uint8_t { welcome, ack, poses, step, calibration, ended, error, live };
inline constexpr std::size_t kSentTypeCount = 8;

class Metrics {
 public:
  using Counter = std::atomic<std::uint64_t>;
  using Gauge = std::atomic<std::int64_t>;

  Gauge sessions_active{0};
  Gauge sessions_lingering{0};
  Gauge connections_device{0};
  Gauge connections_live{0};
  Counter frames_json{0};
  Counter frames_binary{0};
  Counter samples_total{0};
  Counter duplicate_frames{0};
  Gauge queued_frames{0};
  Gauge write_queue_messages{0};
  Counter backpressure_pauses{0};
  Counter http_requests{0};
  std::atomic<double> samples_per_second{0.0};

  void count_error(proto::ErrorCode code) {
    errors_[static_cast<std::size_t>(code)].fetch_add(1, std::memory_order_relaxed);
  }
  void count_sent(SentType type, std::uint64_t n = 1) {
    sent_[static_cast<std::size_t>(type)].fetch_add(n, std::memory_order_relaxed);
  }
  std::uint64_t errors(proto::ErrorCode code) const {
    return errors_[static_cast<std::size_t>(code)].load(std::memory_order_relaxed);
  }

  /// Call about once a second (from one thread): updates samples_per_second.
  void tick(std::chrono::steady_clock::time_point now);

  std::string render_prometheus() const;
  double uptime_s() const;

 private:
  std::array<Counter, proto::kErrorCodeCount> errors_{};
  std::array<Counter, kSentTypeCount> sent_{};
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_tick_ = started_;
  std::uint64_t last_tick_samples_ = 0;
};

/// Adds `delta` to a gauge (relaxed).
inline void add(Metrics::Gauge& gauge, std::int64_t delta) {
  gauge.fetch_add(delta, std::memory_order_relaxed);
}
inline void add(Metrics::Counter& counter, std::uint64_t delta = 1) {
  counter.fetch_add(delta, std::memory_order_relaxed);
}

}  // namespace pdr::server
