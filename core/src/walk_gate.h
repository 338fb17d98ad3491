// Walking is a run of steps (internal to pdr::core). A phone turned over in a pocket, put down
// or picked up gives single peaks that pass the step detector; walking gives a run of them, each
// soon after the last. Detections are held until steps_to_confirm of them came in a row (each
// within max_interval_s of the previous); then the whole run is released, oldest first, and
// every later detection of the same walk is released at once. A longer pause ends the walk and
// drops the detections not yet confirmed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "pdr/core/handheld_settings.h"

namespace pdr::detail {

template <typename Item>  // Item has `std::int64_t t_us`
class WalkGate {
 public:
  explicit WalkGate(const WalkGateSettings& settings)
      : steps_to_confirm_(static_cast<std::size_t>(settings.steps_to_confirm < 1
                                                       ? 1
                                                       : settings.steps_to_confirm)),
        max_interval_us_(static_cast<std::int64_t>(settings.max_interval_s * 1e6)) {
    held_.reserve(steps_to_confirm_);
  }

  /// One detection (times not decreasing).
  void push(const Item& item) {
    if (last_t_us_ && item.t_us - *last_t_us_ > max_interval_us_) {
      held_.clear();
      walking_ = false;
    }
    last_t_us_ = item.t_us;
    if (walking_) {
      released_.push_back(item);
      return;
    }
    held_.push_back(item);
    if (held_.size() < steps_to_confirm_) return;
    released_.insert(released_.end(), held_.begin(), held_.end());
    held_.clear();
    walking_ = true;
  }

  /// The oldest released step not taken yet.
  std::optional<Item> pop() {
    if (released_.empty()) return std::nullopt;
    Item item = released_.front();
    released_.pop_front();
    return item;
  }

  bool walking() const { return walking_; }
  std::size_t held() const { return held_.size(); }

 private:
  std::size_t steps_to_confirm_;
  std::int64_t max_interval_us_;
  std::vector<Item> held_;     // detections of a run not confirmed yet
  std::deque<Item> released_;  // confirmed, not taken yet
  std::optional<std::int64_t> last_t_us_;
  bool walking_ = false;
};

}  // namespace pdr::detail
