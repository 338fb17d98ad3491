// Bad tokens in a loop, limited per address: after max_failures failed authentications from one
// address within `window`, that address is refused for `penalty` without its tokens being
// looked at, so guessing costs at least penalty / max_failures a guess (here 1.5 s) instead of
// one round trip. Tokens the server has recently accepted still pass (Authenticator's cache):
// a device behind the same NAT as a guesser keeps streaming.
//
// Memory is bounded: at most max_addresses are tracked; past that the oldest entries go (an
// attacker with that many addresses is beyond what a per-address limit can stop).
// Thread safety: any thread (one mutex; a failure is rare next to a frame).
#pragma once

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>

namespace pdr::server {

class FailureLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  struct Settings {
    int max_failures = 20;                  ///< failed attempts per address within window
    std::chrono::seconds window{10};
    std::chrono::seconds penalty{30};       ///< refused this long once over the limit
    std::size_t max_addresses = 10'000;     ///< tracked at once
  };

  FailureLimiter() : FailureLimiter(Settings{}) {}
  explicit FailureLimiter(Settings settings) : settings_(settings) {}

  /// How long `address` is still refused at `now`; zero when it may try.
  std::chrono::seconds refused_for(std::string_view address, Clock::time_point now) const;
  /// A failed authentication from `address` at `now`.
  void failed(std::string_view address, Clock::time_point now);
  std::size_t tracked() const;
  const Settings& settings() const { return settings_; }

 private:
  struct Entry {
    Clock::time_point window_start;
    int failures = 0;
    Clock::time_point refused_until;
  };
  void evict_oldest(Clock::time_point now);  // mutex_ held

  const Settings settings_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Entry> entries_;
};

}  // namespace pdr::server
