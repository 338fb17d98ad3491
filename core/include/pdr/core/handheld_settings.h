// Settings of the hand-held (phone) step-and-heading estimator, with units beside every field.
// The defaults are the one setting used for every phone and recording (nothing tuned per file).
//
// Assumption of the hand-held mode: the phone is held in front of the walker, screen roughly up
// (reading posture, anywhere from flat to upright), its top edge pointing where the walker goes.
// The walking direction is then the phone's heading: the horizontal part of its top-edge axis
// (flat phone) plus that of its camera axis (upright phone), so neither posture is singular.
// Steps and their lengths hold in any placement (pocket, bag, armband, swinging hand); where the
// carry mode says the phone is not in front of the walker, the heading is reported degraded.
#pragma once

#include "pdr/core/types.h"

namespace pdr {

/// Steps from the low-passed |f| measured from its slow mean. The thresholds adapt: each is a
/// fraction of the recent peak (or valley) envelope, never below min_threshold_mps2, so a phone
/// held still in the hand (steps of +-0.5 m/s^2) and one bouncing in a pocket (+-8 m/s^2) are
/// both counted with one setting. Chosen on half A of phone-steps (docs/estimator.md).
struct StepDetectorSettings {
  double low_pass_hz = 3.0;              ///< cutoff of the 2nd-order Butterworth on |f|, Hz
  double level_time_constant_s = 2.5;    ///< slow mean of |f| that peaks are measured from, s
  double min_threshold_mps2 = 0.4;       ///< peak and valley thresholds never go below this, m/s^2
  double envelope_fraction = 0.3;        ///< thresholds follow this fraction of the envelope
  double envelope_time_constant_s = 1.5; ///< the peak/valley envelope decays with this, s
  double min_step_interval_s = 0.3;      ///< peaks closer than this are one step (about 3.3 Hz), s
  double max_step_interval_s = 2.0;      ///< no step for this long: the walker is standing, s
};

/// A walk is confirmed by a run of regular steps: a phone turned over in a pocket or put in a bag
/// makes single peaks, walking makes a run. The run's steps are counted once it is confirmed.
struct WalkGateSettings {
  int steps_to_confirm = 4;          ///< steps in a row, each within max_interval_s of the last
  double max_interval_s = 1.2;       ///< a longer pause ends the walk (slow walking: ~0.75 s), s
};

/// Carry mode from the accelerometer: how much the gravity direction swings in the phone's axes
/// while walking (tilt swing, RMS), how flat the phone lies and how hard it bounces (std of |f|).
/// Only `hand` has a known orientation to the walking direction; elsewhere the heading is
/// reported degraded. Thresholds read off half A of phone-steps (docs/estimator.md).
struct CarryModeSettings {
  double fast_time_constant_s = 0.1;     ///< the specific force direction, smoothed, s
  double gravity_time_constant_s = 3.0;  ///< the slow (gravity) direction it swings about, s
  double feature_time_constant_s = 4.0;  ///< swing and bounce are means over about this, s
  double max_feature_period_s = 0.02;    ///< features use a sample at least this often (50 Hz), s
  double hand_max_tilt_swing_rad = 0.165;   ///< hand: swings less than 9.5 deg RMS
  double hand_min_flatness = 0.7;           ///< and lies within 45 deg of flat (|g_z| / g)
  double swinging_min_swing_per_bounce = 0.11;  ///< swinging: tilt swing (rad) per m/s^2 of
                                                ///< |f| std above this (6.3 deg per m/s^2)
  double swinging_min_tilt_swing_rad = 0.21;    ///< and over 12 deg RMS
  double pocket_min_tilt_swing_rad = 0.185;     ///< pocket: over 10.6 deg RMS
  double pocket_min_uprightness = 0.85;         ///< and upright (|g_y| / g)
  int steps_to_change = 3;               ///< a new mode is reported after this many steps agree
};

struct StepLengthSettings {
  /// Weinberg's constant: length = k * (a_max - a_min)^(1/4), a in m/s^2 (low-passed |f|).
  /// One value for every phone, fitted on the 2 phone-pedometer recordings (HuaweiLong1,
  /// iPhoneShort1): it minimises the larger of their distance errors (+7.4 % and -7.4 %). Their
  /// gait signals are alike but their walkers' steps differ by 16 %, which no one constant can
  /// follow: device_scale is the per-user correction.
  double weinberg_k = 0.48;
  double device_scale = 1.0;   ///< per-user/per-device factor on every step length (1 = none)
  double min_length_m = 0.2;   ///< lengths are clamped to [min, max]: one bad peak stays bounded
  double max_length_m = 1.6;
};

struct AttitudeSettings {
  double tilt_time_constant_s = 2.0;      ///< accelerometer pulls roll/pitch with this lag, s
  double accel_gate_mps2 = 3.0;           ///< no tilt correction when ||f| - g| exceeds this
  double mag_time_constant_s = 5.0;       ///< an accepted magnetometer pulls yaw with this lag, s
  double mag_reference_s = 1.0;           ///< the start reference averages this much field, s
  double mag_magnitude_tolerance_uT = 4.0;///< reject a field whose |m| is off the reference by this
  double mag_dip_tolerance_rad = 0.07;    ///< or whose dip is off by this (4 degrees), rad
};

struct HandheldSettings {
  StepDetectorSettings steps;
  WalkGateSettings walk;
  CarryModeSettings carry;
  StepLengthSettings length;
  AttitudeSettings attitude;
  Vec3 top_axis_body{0.0, 1.0, 0.0};      ///< the phone's top edge, body axes (unit vector)
  Vec3 camera_axis_body{0.0, 0.0, -1.0};  ///< out of the back of the phone, body axes (unit)
  double max_gap_s = 0.5;                 ///< a longer time step restarts the sample clock, s
  /// The still-window wait ends (tracking starts) once |f| is this far from g: a phone held in
  /// front walks with |f| within +-1 m/s^2, under the foot's 2 m/s^2, and a wait to the 15-s
  /// timeout lost up to 9 % of a walk's steps (phone-steps, Samsung at 100 Hz), m/s^2.
  double calibration_motion_accel_mps2 = 0.5;
  /// The phone sends angular rates. false (an accelerometer-only phone): the rates are ignored,
  /// the attitude is tilt from gravity only and the heading is reported degraded.
  bool gyroscope = true;
};

}  // namespace pdr
