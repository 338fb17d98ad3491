#include "step_detector.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pdr::detail {

namespace {
// Redesigning costs a tan(); a 0.5 % change of rate moves the cutoff by as little.
constexpr double kRedesignFraction = 0.005;
}  // namespace

void LowPassBiquad::design(double cutoff_hz, double period_s) {
  // Bilinear transform with prewarping; Q = 1/sqrt(2) is Butterworth (flat, no overshoot).
  // A cutoff at or above Nyquist cannot be realised: it is held just below.
  const double nyquist_fraction = std::min(cutoff_hz * period_s, 0.45);
  const double w = std::tan(std::numbers::pi * nyquist_fraction);
  const double w2 = w * w;
  const double norm = 1.0 / (1.0 + std::numbers::sqrt2 * w + w2);
  b0_ = w2 * norm;
  b1_ = 2.0 * b0_;
  b2_ = b0_;
  a1_ = 2.0 * (w2 - 1.0) * norm;
  a2_ = (1.0 - std::numbers::sqrt2 * w + w2) * norm;
  period_s_ = period_s;
}

void LowPassBiquad::reset(double value) {
  x1_ = x2_ = y1_ = y2_ = value;
}

double LowPassBiquad::update(double x) {
  const double y = b0_ * x + b1_ * x1_ + b2_ * x2_ - a1_ * y1_ - a2_ * y2_;
  x2_ = x1_;
  x1_ = x;
  y2_ = y1_;
  y1_ = y;
  return y;
}

double weinberg_step_length_m(const StepLengthSettings& settings, double range_mps2) {
  const double length_m =
      settings.device_scale * settings.weinberg_k * std::sqrt(std::sqrt(std::max(0.0, range_mps2)));
  return std::clamp(length_m, settings.min_length_m, settings.max_length_m);
}

StepDetector::StepDetector(const StepDetectorSettings& settings, double gravity_mps2)
    : settings_(settings),
      level_mps2_(gravity_mps2),
      min_interval_us_(std::llround(settings.min_step_interval_s * 1e6)) {}

void StepDetector::follow_period(double period_s) {
  const double designed = low_pass_.designed_period_s();
  if (designed == 0.0 || std::abs(period_s - designed) > kRedesignFraction * designed) {
    low_pass_.design(settings_.low_pass_hz, period_s);
    envelope_decay_ = std::exp(-period_s / settings_.envelope_time_constant_s);
  }
}

void StepDetector::follow_envelope() {
  // Rises with the signal at once, decays between steps: the recent gait's strength.
  peak_envelope_mps2_ = std::max(signal_mps2_, envelope_decay_ * peak_envelope_mps2_);
  valley_envelope_mps2_ = std::max(-signal_mps2_, envelope_decay_ * valley_envelope_mps2_);
}

std::optional<StepDetector::Detection> StepDetector::update(std::int64_t t_us,
                                                            double accel_norm_mps2,
                                                            double period_s) {
  if (period_s <= 0.0) return std::nullopt;
  follow_period(period_s);
  if (!filter_started_) {
    // Start at steady state on the first value: no start-up transient that looks like a step.
    low_pass_.reset(accel_norm_mps2);
    filter_started_ = true;
  }
  const double filtered = low_pass_.update(accel_norm_mps2);
  level_mps2_ += std::min(1.0, period_s / settings_.level_time_constant_s) * (filtered - level_mps2_);
  signal_mps2_ = filtered - level_mps2_;
  follow_envelope();
  return on_signal(t_us);
}

std::optional<StepDetector::Detection> StepDetector::on_signal(std::int64_t t_us) {
  const double s = signal_mps2_;
  const double floor_mps2 = settings_.min_threshold_mps2;
  const double fraction = settings_.envelope_fraction;
  if (!in_peak_) {
    valley_mps2_ = std::min(valley_mps2_, s);
    if (s > std::max(floor_mps2, fraction * peak_envelope_mps2_)) {
      in_peak_ = true;
      peak_mps2_ = s;
      peak_t_us_ = t_us;
    }
    return std::nullopt;
  }
  if (s > peak_mps2_) {
    peak_mps2_ = s;
    peak_t_us_ = t_us;
  }
  if (s > -std::max(floor_mps2, fraction * valley_envelope_mps2_)) return std::nullopt;
  in_peak_ = false;
  // A second peak inside the minimum interval is the same step (a double-humped heel strike).
  const bool too_soon = last_step_t_us_ && peak_t_us_ - *last_step_t_us_ < min_interval_us_;
  if (too_soon) return std::nullopt;
  const Detection detection{peak_t_us_, peak_mps2_ - valley_mps2_};
  last_step_t_us_ = peak_t_us_;
  valley_mps2_ = s;
  return detection;
}

}  // namespace pdr::detail
