// Steps of a hand-held phone from the magnitude of its specific force (internal to pdr::core).
// |f| is low-passed (2nd-order Butterworth), measured from its own slow mean (so a scale error
// of the accelerometer does not matter), and every walking step shows as one peak then one
// valley. A step is a peak above the peak threshold followed by a fall below minus the valley
// threshold (hysteresis: noise around the mean never counts), at least min_step_interval_s after
// the previous step. Each threshold is a fraction of a decaying envelope of the recent peaks (or
// valleys), never below min_threshold_mps2: it follows a weak hand-held gait and a strong pocket
// one alike, and a vigorous step's ringing stays under it. Its range a_max - a_min (this peak minus the valley before it) feeds
// Weinberg's step length model. Works at any rate: the filter follows the measured period.
#pragma once

#include <cstdint>
#include <optional>

#include "pdr/core/handheld_settings.h"

namespace pdr::detail {

/// Direct form I biquad; designed for a cutoff and a sample period, restarted at steady state.
class LowPassBiquad {
 public:
  void design(double cutoff_hz, double period_s);
  void reset(double value);
  double update(double x);
  double designed_period_s() const { return period_s_; }

 private:
  double b0_ = 1.0, b1_ = 0.0, b2_ = 0.0, a1_ = 0.0, a2_ = 0.0;
  double x1_ = 0.0, x2_ = 0.0, y1_ = 0.0, y2_ = 0.0;
  double period_s_ = 0.0;
};

/// Weinberg (2002): length = k * (a_max - a_min)^(1/4) times the device scale, clamped.
double weinberg_step_length_m(const StepLengthSettings& settings, double range_mps2);

class StepDetector {
 public:
  struct Detection {
    std::int64_t peak_t_us = 0;  ///< time of the peak (heel strike), device clock
    double range_mps2 = 0.0;     ///< a_max - a_min of the low-passed |f| over the step
  };

  StepDetector(const StepDetectorSettings& settings, double gravity_mps2);

  /// Feeds |f| (m/s^2) of one sample at t_us; period_s is the current sample period (0 if not
  /// known yet: the sample is then only used to settle the filter). Returns a detection on the
  /// sample where a step's peak is confirmed (about a quarter step after the peak).
  std::optional<Detection> update(std::int64_t t_us, double accel_norm_mps2, double period_s);

  /// Low-passed |f| minus its slow mean, m/s^2 (the quantity the thresholds apply to).
  double signal_mps2() const { return signal_mps2_; }

 private:
  void follow_period(double period_s);
  std::optional<Detection> on_signal(std::int64_t t_us);
  void follow_envelope();

  StepDetectorSettings settings_;
  LowPassBiquad low_pass_;
  double level_mps2_;     // slow mean of the low-passed |f|
  double signal_mps2_ = 0.0;
  double envelope_decay_ = 1.0;   // per-sample factor of the envelope, for the designed period
  double peak_envelope_mps2_ = 0.0;
  double valley_envelope_mps2_ = 0.0;
  bool filter_started_ = false;
  bool in_peak_ = false;
  double peak_mps2_ = 0.0;
  std::int64_t peak_t_us_ = 0;
  double valley_mps2_ = 0.0;  // lowest signal since the last step (or the start)
  std::int64_t min_interval_us_;
  std::optional<std::int64_t> last_step_t_us_;
};

}  // namespace pdr::detail
