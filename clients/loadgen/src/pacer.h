// Real-time pacing for the devices of one I/O thread: one timer for all of them, not one each.
//
// The devices wait in a queue ordered by the time their next frame is due; one steady_timer
// wakes at the earliest due time, but at most once per tick, and lets every device that is due
// send. A timer per device cost a wakeup, a completion handler and a timerfd update per frame
// (10,000 a second at 1,000 devices), more than encoding the frame. A frame leaves at most one
// tick after it is due (latency is measured from when it left, so it is not affected).
//
// Thread safety: none. A Pacer and its devices run on one single-threaded executor.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <queue>
#include <vector>

#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/steady_timer.hpp>

namespace pdr::loadgen {

class Device;

class Pacer {
 public:
  using Clock = std::chrono::steady_clock;

  /// `tick`: the shortest time between two wakeups (frames due within it leave together).
  Pacer(boost::asio::any_io_executor executor, Clock::duration tick);
  Pacer(const Pacer&) = delete;
  Pacer& operator=(const Pacer&) = delete;

  /// Calls device.on_due(now) once `due` has passed; the device returns when it is due next,
  /// or nothing to leave the queue.
  void add(Device& device, Clock::time_point due);

 private:
  struct Entry {
    Clock::time_point due;
    Device* device = nullptr;
    bool operator>(const Entry& other) const { return due > other.due; }
  };

  void arm();
  void on_wake();

  boost::asio::steady_timer timer_;
  Clock::duration tick_;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> due_;  // earliest on top
  Clock::time_point last_wake_{};
  Clock::time_point armed_at_{};
  bool armed_ = false;
  std::uint64_t generation_ = 0;  // a re-armed wait's stale completion is ignored
};

}  // namespace pdr::loadgen
