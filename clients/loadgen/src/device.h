// One simulated device of the load test: hello, a frame every batch period (real-time paced by
// its thread's Pacer), acks and poses counted, then `end` and the server's close.
//
// Thread safety: a device, its connection and its Pacer run on one io_context that a single
// thread runs (no strand: nothing else touches them); start() posts onto it.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/steady_timer.hpp>

#include "pdr/core/types.h"
#include "pdr/wsclient/connection.h"
#include "pacer.h"
#include "stats.h"

namespace boost::asio {
class io_context;
}

namespace pdr::loadgen {

/// What every device shares: read-only while the load runs, except the counters.
struct LoadPlan {
  wsclient::Endpoint endpoint;
  std::vector<ImuSample> walk;      ///< sample values replayed in a loop (their t_us unused)
  double rate_hz = 100.0;
  std::uint32_t batch = 10;
  bool binary = true;
  bool compact = false;             ///< binary float32 records
  bool idle = false;                ///< open the session, send no frames
  std::string token;
  double output_rate_hz = -1.0;     ///< < 0: not in the hello
  std::int64_t ack_interval_ms = -1;  ///< < 0: not in the hello
  std::chrono::nanoseconds stream_duration{};
  std::chrono::steady_clock::time_point drain_deadline;  ///< give up waiting for acks
  Counters* counters = nullptr;
  std::atomic<bool>* measuring = nullptr;  ///< latencies are recorded while true
  std::atomic<std::uint64_t>* finished = nullptr;  ///< devices done, whatever the outcome
};

/// Where the calling I/O thread records latencies (each thread owns its histograms): frame
/// sent to its first pose, and frame sent to the ack that covers it.
void set_thread_histograms(LatencyHistogram* to_pose, LatencyHistogram* to_ack);

class Device {
 public:
  /// `io` is run by one thread; `pacer` runs on it too.
  Device(boost::asio::io_context& io, Pacer& pacer, const LoadPlan& plan, std::uint32_t index);
  void start();  ///< from any thread
  /// From the Pacer once the next frame is due: sends it; returns when the next one is due,
  /// nothing once streaming is over (or the connection is gone).
  std::optional<std::chrono::steady_clock::time_point> on_due(
      std::chrono::steady_clock::time_point now);

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr std::size_t kSendTimeRing = 4096;  // frames in flight we can time

  void on_open();
  void on_message(std::string_view payload, bool binary);
  void on_text(std::string_view payload);
  void on_ack(std::uint32_t seq);
  void on_poses(std::uint32_t seq, std::uint32_t count);
  void record_ack_latency(std::uint32_t seq);
  void on_closed(const wsclient::CloseInfo& info);
  void send_frame();
  void maybe_end();
  void finish();

  const LoadPlan& plan_;
  Pacer& pacer_;
  std::uint32_t index_;
  wsclient::Connection connection_;
  boost::asio::steady_timer timer_;  // drain and close deadlines only (frames: pacer_)
  std::vector<ImuSample> frame_;    // reused: one frame's samples
  // One frame's bytes, reused once the connection has written them (use_count 1: only we hold
  // it), so a frame costs no allocation while the server keeps up.
  std::shared_ptr<std::string> frame_bytes_;
  // Send times by seq % kSendTimeRing, as Clock ticks (a time_point would be zeroed on creation).
  std::unique_ptr<Clock::rep[]> sent_at_;
  Clock::duration period_{};
  Clock::time_point next_due_{};
  Clock::time_point stream_end_{};
  std::uint64_t sample_index_ = 0;  // samples sent so far = the device clock's tick
  std::uint32_t last_sent_seq_ = 0;
  std::uint32_t acked_seq_ = 0;
  std::size_t walk_offset_ = 0;
  bool streaming_ = false;
  bool end_sent_ = false;
  bool ended_ = false;
  bool done_ = false;
};

}  // namespace pdr::loadgen
