#include "pacer.h"

#include <algorithm>
#include <optional>

#include "device.h"

namespace pdr::loadgen {

Pacer::Pacer(boost::asio::any_io_executor executor, Clock::duration tick)
    : timer_(std::move(executor)), tick_(tick) {}

void Pacer::add(Device& device, Clock::time_point due) {
  due_.push({due, &device});
  arm();
}

// Waits for the earliest due time, no sooner than one tick after the last wakeup.
void Pacer::arm() {
  if (due_.empty()) return;
  const Clock::time_point at = std::max(due_.top().due, last_wake_ + tick_);
  if (armed_ && armed_at_ <= at) return;
  armed_ = true;
  armed_at_ = at;
  const std::uint64_t generation = ++generation_;
  timer_.expires_at(at);
  timer_.async_wait([this, generation](boost::system::error_code ec) {
    if (ec || generation != generation_) return;
    armed_ = false;
    on_wake();
  });
}

void Pacer::on_wake() {
  const Clock::time_point now = Clock::now();
  last_wake_ = now;
  // A device behind by more than a period comes back due at once and sends again (catch-up).
  while (!due_.empty() && due_.top().due <= now) {
    const Entry entry = due_.top();
    due_.pop();
    if (const std::optional<Clock::time_point> next = entry.device->on_due(now)) {
      due_.push({*next, entry.device});
    }
  }
  arm();
}

}  // namespace pdr::loadgen
