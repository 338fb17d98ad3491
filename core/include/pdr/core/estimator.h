// The per-session estimator: stationary calibration, then tracking (seed or ekf mode).
// Pure and deterministic: the same samples always give the same poses. Not thread-safe:
// one estimator per session, driven by one thread at a time.
#pragma once

#include <memory>
#include <optional>

#include "pdr/core/settings.h"
#include "pdr/core/types.h"

namespace pdr {

enum class CalibrationStatus {
  waiting,     ///< collecting samples, no still window yet
  calibrated,  ///< a still window was found and averaged
  no_still_window,  ///< walking (or the timeout) came before a still window: no bias
  disabled,    ///< calibration switched off: attitude from gravity only, no bias
};

const char* to_string(CalibrationStatus status);

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::waiting;
  Vec3 gyro_bias_radps;            ///< mean gyro over the still window (zero otherwise)
  Vec3 accel_mean_mps2;            ///< mean specific force over the window, body axes where tracking starts
  double gravity_mps2 = 0.0;       ///< |accel_mean|: measured gravity (with scale error)
  double accel_noise_mps2 = 0.0;   ///< largest per-axis accelerometer std in the window
  double gyro_noise_radps = 0.0;   ///< largest per-axis gyro std in the window
  double roll_rad = 0.0;           ///< initial attitude from the mean accelerometer
  double pitch_rad = 0.0;
  double sample_rate_hz = 0.0;     ///< measured over the window (sets detector windows)
  std::int64_t window_start_us = 0;
  std::int64_t window_end_us = 0;
};

enum class SampleStatus {
  ok,
  calibrating,          ///< consumed by the calibration; pose held at the origin (if walking
                        ///< ends the calibration, its last motion_lookback_s are integrated
                        ///< then, into the next pose)
  rejected_nonfinite,   ///< NaN or infinity in the sample: ignored
  rejected_time_backwards,  ///< earlier than the previous sample: ignored
  gap,                  ///< accepted, but the time step was too long to integrate across
  rejected_out_of_range,  ///< a reading beyond any IMU's range (kMaxAccelMps2, kMaxGyroRadps): ignored
};

/// Readings beyond these (any one axis) are no motion a worn IMU can measure, only a glitch (a
/// flipped bit in a float, a unit mix-up): the estimator ignores such a sample, as it does NaN,
/// because one of them integrated would put every later pose out at 1e300 m. Wearable IMUs end
/// at +-16 g (+-200 g for impact sensors) and +-35 rad/s (+-70 for the fastest gyros).
inline constexpr double kMaxAccelMps2 = 4000.0;  // ~400 g
inline constexpr double kMaxGyroRadps = 200.0;   // ~11,500 deg/s

const char* to_string(SampleStatus status);

/// The estimator ignored the sample (non-finite, out of range, earlier than the previous one):
/// its pose is the held one, and it counts toward no rate or trajectory.
inline bool is_rejected(SampleStatus status) {
  return status == SampleStatus::rejected_nonfinite ||
         status == SampleStatus::rejected_out_of_range ||
         status == SampleStatus::rejected_time_backwards;
}

/// Where a hand-held phone is carried, as the estimator detects it (foot placement: unknown).
enum class CarryMode {
  unknown,   ///< not walking yet (or not a phone)
  hand,      ///< held in front, to be read: its heading is the walking direction
  pocket,    ///< in a trouser pocket: turns with the thigh
  bag,       ///< carried on the body (bag, neck pouch, armband): sways, orientation unknown
  swinging,  ///< in a hand swinging at the side
};

const char* to_string(CarryMode mode);

struct EstimatorOutput {
  SampleStatus status = SampleStatus::ok;
  Pose pose;
  std::optional<Step> step;  ///< set on the sample where a new step was detected
};

struct EstimatorDiagnostics {
  std::uint64_t samples_accepted = 0;
  std::uint64_t samples_rejected = 0;
  std::uint64_t gaps = 0;
  std::uint32_t steps = 0;
  double distance_m = 0.0;        ///< sum of step lengths (horizontal)
  Vec3 gyro_bias_radps;           ///< current estimate (ekf) or the calibrated value (seed)
  Vec3 accel_bias_mps2;           ///< current estimate (ekf), zero in seed mode
  double detector_statistic = 0.0;///< last zero-velocity test statistic
  CarryMode carry_mode = CarryMode::unknown;  ///< hand-held: where the phone is carried
  /// Hand-held: the heading is not the walking direction (the phone is not held in front, or
  /// there is no gyroscope); steps and distance stay valid. Always false for the foot.
  bool heading_degraded = false;
};

class Estimator {
 public:
  explicit Estimator(const EstimatorSettings& settings = {});
  ~Estimator();
  Estimator(Estimator&&) noexcept;
  Estimator& operator=(Estimator&&) noexcept;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  /// Feeds one sample (times must not decrease; equal times are fine).
  EstimatorOutput update(const ImuSample& sample);

  const EstimatorSettings& settings() const;
  const CalibrationResult& calibration() const;
  EstimatorDiagnostics diagnostics() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pdr
