#include "failure_limiter.h"

#include <algorithm>

namespace pdr::server {

std::chrono::seconds FailureLimiter::refused_for(std::string_view address, Clock::time_point now) const {
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(std::string(address));
  if (it == entries_.end() || it->second.refused_until <= now) return std::chrono::seconds(0);
  // Rounded up: "retry in 0 s" while still refused would invite a busy loop.
  return std::chrono::ceil<std::chrono::seconds>(it->second.refused_until - now);
}

void FailureLimiter::failed(std::string_view address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  auto it = entries_.find(std::string(address));
  if (it == entries_.end()) {
    if (entries_.size() >= settings_.max_addresses) evict_oldest(now);
    it = entries_.emplace(std::string(address), Entry{now, 0, {}}).first;
  }
  Entry& entry = it->second;
  if (now - entry.window_start >= settings_.window) {
    entry.window_start = now;
    entry.failures = 0;
  }
  if (++entry.failures >= settings_.max_failures) {
    entry.refused_until = now + settings_.penalty;
    entry.window_start = now;  // the count starts again after the penalty
    entry.failures = 0;
  }
}

std::size_t FailureLimiter::tracked() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

void FailureLimiter::evict_oldest(Clock::time_point now) {
  // Entries whose window and penalty are both over carry nothing: drop them all first.
  std::erase_if(entries_, [&](const auto& item) {
    return item.second.refused_until <= now && now - item.second.window_start >= settings_.window;
  });
  if (entries_.size() < settings_.max_addresses) return;
  const auto oldest = std::min_element(entries_.begin(), entries_.end(), [](const auto& a, const auto& b) {
    return a.second.window_start < b.second.window_start;
  });
  entries_.erase(oldest);
}

}  // namespace pdr::server
