// Settings of the foot-mounted estimator, with physical units beside every field.
// The defaults are the one setting used for every recording (nothing tuned per file).
#pragma once

#include <cstdint>

#include "pdr/core/handheld_settings.h"
#include "pdr/core/placement.h"

namespace pdr {

enum class Mode {
  seed,  ///< the paper's pipeline: rotation matrix, 1-s gyro mean, velocity reset at stance
  ekf,   ///< error-state Kalman filter with zero-velocity and zero-angular-rate updates
};

enum class DetectorKind {
  shoe,  ///< SHOE / GLRT (Skog et al. 2010): accelerometer direction + angular rate energy
  are,   ///< angular rate energy only
  mv,    ///< accelerometer moving variance + angular rate energy
};

struct CalibrationSettings {
  bool enabled = true;              ///< off: no gyro bias is subtracted (the paper's "before")
  double window_s = 1.0;            ///< length of the still window that is averaged, s
  double max_gyro_std_radps = 0.015;///< still if each gyro axis varies less than this, rad/s
  double max_accel_std_mps2 = 0.1;  ///< and each accelerometer axis less than this, m/s^2
  double max_gyro_mean_radps = 0.1; ///< a larger mean rate is rotation, not bias, rad/s
  double motion_gyro_radps = 0.5;   ///< a rate above this is walking: stop waiting, track
  double motion_accel_mps2 = 2.0;   ///< so is |f| further than this from nominal gravity
  double timeout_s = 15.0;          ///< give up waiting for a still window after this, s
  /// Walking began before a still window came: tracking starts this long before the first
  /// sample of walking, s. The motion test (motion_gyro_radps) fires once the heel is already
  /// lifting: the rate climbs from the foot's rocking to 0.5 rad/s over the 0.04-0.1 s before
  /// (walk-33, vicon 2018-02-09); starting at the test lost the first 4 cm of vicon-2018's walk.
  /// 0: start at the first sample of walking (the hand-held tracker always does).
  double motion_lookback_s = 0.2;
};

// The detector and filter defaults below were fitted once, jointly, on all the foot-mounted
// recordings of ../shared/datasets (openshoe, xio, vicon, walk-31/33; native rate and 100 Hz)
// by a coordinate search on the summed errors: one setting for every recording and rate,
// nothing per file. The noise densities came out close to a consumer MEMS data sheet.
struct DetectorSettings {
  DetectorKind kind = DetectorKind::shoe;
  double window_s = 0.032;             ///< length of the test window, s (rounded to >= 1 sample)
  double accel_noise_mps2 = 0.0025;    ///< sigma_a of the detector's noise model, m/s^2
  double gyro_noise_radps = 0.001745;  ///< sigma_g of the detector's noise model, rad/s
  double threshold = 2.9e4;            ///< gamma: stance when the statistic is below it
  double min_swing_s = 0.2;            ///< a new step needs this much motion since the last, s
};

struct EkfSettings {
  double accel_noise_mps2_sqrt_hz = 0.0027;          ///< accelerometer white noise density
  double gyro_noise_radps_sqrt_hz = 0.00105;         ///< gyro white noise density
  double accel_bias_walk_mps3_sqrt_hz = 6.1e-4;      ///< accelerometer bias random walk
  double gyro_bias_walk_radps2_sqrt_hz = 3e-8;       ///< gyro bias random walk
  double zupt_velocity_noise_mps = 0.0019;           ///< std of the zero-velocity measurement
  /// Variance x (1 + gain (T/threshold)^2): samples near the detector's threshold (the edges of
  /// a stance, when the foot still rolls) weigh less than the flat middle.
  double zupt_edge_variance_gain = 190.0;
  double zaru_rate_noise_radps = 0.0048;             ///< std of the zero-angular-rate measurement
  double initial_attitude_std_rad = 0.0091;          ///< roll/pitch uncertainty after calibration
  double initial_yaw_std_rad = 1e-4;                 ///< heading is defined by the start: tiny
  /// Uncertainty of the calibrated gyro bias: the 1-s mean itself is good to ~0.1 mrad/s, but
  /// the bias while walking differs from the bias at rest by up to ~2 mrad/s on these sensors.
  double initial_gyro_bias_std_radps = 1e-3;
  double uncalibrated_gyro_bias_std_radps = 1.8e-3;  ///< gyro bias prior without calibration
  double initial_accel_bias_std_mps2 = 0.22;         ///< accelerometer bias prior
  double initial_accel_misalignment_std_rad = 0.036; ///< prior of each axis non-orthogonality
  double max_gap_s = 0.5;                            ///< a larger time step is a gap
};

struct EstimatorSettings {
  Mode mode = Mode::ekf;
  CalibrationSettings calibration;
  DetectorSettings detector;
  EkfSettings ekf;
  double nominal_gravity_mps2 = 9.81;  ///< used when calibration is off or in seed mode
  Placement placement = Placement::foot;  ///< handheld: `mode` and the foot settings are unused
  HandheldSettings handheld;
};

}  // namespace pdr
