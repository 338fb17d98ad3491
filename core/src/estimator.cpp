#include "pdr/core/estimator.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "calibration.h"
#include "error_state_ekf.h"
#include "handheld_tracker.h"
#include "rotation.h"
#include "seed_tracker.h"
#include "step_counter.h"
#include "zero_velocity_detector.h"

namespace pdr {

const char* to_string(CalibrationStatus status) {
  switch (status) {
    case CalibrationStatus::waiting: return "waiting";
    case CalibrationStatus::calibrated: return "calibrated";
    case CalibrationStatus::no_still_window: return "no_still_window";
    case CalibrationStatus::disabled: return "disabled";
  }
  return "unknown";
}

const char* to_string(SampleStatus status) {
  switch (status) {
    case SampleStatus::ok: return "ok";
    case SampleStatus::calibrating: return "calibrating";
    case SampleStatus::rejected_nonfinite: return "rejected_nonfinite";
    case SampleStatus::rejected_time_backwards: return "rejected_time_backwards";
    case SampleStatus::gap: return "gap";
    case SampleStatus::rejected_out_of_range: return "rejected_out_of_range";
  }
  return "unknown";
}

const char* to_string(CarryMode mode) {
  switch (mode) {
    case CarryMode::unknown: return "unknown";
    case CarryMode::hand: return "hand";
    case CarryMode::pocket: return "pocket";
    case CarryMode::bag: return "bag";
    case CarryMode::swinging: return "swinging";
  }
  return "unknown";
}

namespace {
// Branch-free (& on bools): every sample takes this test.
bool within(const Vec3& v, double limit) {
  return (std::abs(v.x) <= limit) & (std::abs(v.y) <= limit) & (std::abs(v.z) <= limit);
}
}  // namespace

struct Estimator::Impl {
  explicit Impl(const EstimatorSettings& s) : settings(s), calibration(calibration_settings(s)) {}

  // The lead-in before walking is for the foot's heel-off; the hand-held tracker starts at the
  // first sample of motion, as it was fitted.
  static CalibrationSettings calibration_settings(const EstimatorSettings& s) {
    CalibrationSettings c = s.calibration;
    if (s.placement == Placement::handheld) {
      c.motion_lookback_s = 0.0;
      c.motion_accel_mps2 = std::min(c.motion_accel_mps2, s.handheld.calibration_motion_accel_mps2);
    }
    return c;
  }

  EstimatorOutput update(const ImuSample& sample);
  void start_tracking();
  // Runs for the first second or so only: kept out of line so that the tracking path stays
  // tight (with the lead-in inlined into update(), `seed` measured 100-102 ns a sample against
  // 82-83 ns before, builds interleaved; out of line, the same as before).
  [[gnu::noinline, gnu::cold]] EstimatorOutput calibrate(const ImuSample& sample);
  EstimatorOutput track(const ImuSample& sample);
  Pose pose(std::int64_t t_us, bool stance) const;

  EstimatorSettings settings;
  detail::StationaryCalibration calibration;
  std::optional<detail::ZeroVelocityDetector> detector;
  std::optional<detail::ErrorStateEkf> ekf;
  std::optional<detail::SeedTracker> seed;
  std::optional<detail::HandheldTracker> handheld;  // placement == handheld: replaces the above
  detail::StepCounter steps{0.0};
  double gravity_mps2 = 0.0;
  ImuSample previous;
  bool have_previous = false;
  EstimatorDiagnostics diagnostics;
};

EstimatorOutput Estimator::Impl::update(const ImuSample& sample) {
  // NaN fails every comparison, so the range test also catches non-finite readings: one test
  // on the accepted path, the two causes told apart only for a rejected sample.
  if (!(within(sample.accel_mps2, kMaxAccelMps2) & within(sample.gyro_radps, kMaxGyroRadps))) {
    ++diagnostics.samples_rejected;
    const bool finite = is_finite(sample.accel_mps2) && is_finite(sample.gyro_radps);
    return {finite ? SampleStatus::rejected_out_of_range : SampleStatus::rejected_nonfinite,
            pose(have_previous ? previous.t_us : sample.t_us, false), std::nullopt};
  }
  if (have_previous && sample.t_us < previous.t_us) {
    ++diagnostics.samples_rejected;
    return {SampleStatus::rejected_time_backwards, pose(previous.t_us, false), std::nullopt};
  }
  ++diagnostics.samples_accepted;
  // Each branch builds its whole output at once (guaranteed elision into the caller's), rather
  // than a default output that is then overwritten: that cleared 160 bytes per sample.
  EstimatorOutput out = calibration.finished() ? track(sample) : calibrate(sample);
  previous = sample;
  have_previous = true;
  return out;
}

EstimatorOutput Estimator::Impl::calibrate(const ImuSample& sample) {
  // After start_tracking() the held pose carries the initial attitude.
  const auto calibrating = [&] {
    return EstimatorOutput{SampleStatus::calibrating, pose(sample.t_us, true), std::nullopt};
  };
  // A clock jump inside the still window would make one window of samples an hour apart (a
  // "sample rate" of 0.0003 Hz for the detector): the window starts again after the jump.
  const double max_gap_s =
      settings.placement == Placement::handheld ? settings.handheld.max_gap_s : settings.ekf.max_gap_s;
  if (have_previous && seconds_from_us(sample.t_us - previous.t_us) > max_gap_s) {
    calibration = detail::StationaryCalibration(calibration_settings(settings));
    ++diagnostics.gaps;
    calibration.update(sample);  // the new window's first sample: it cannot finish on its own
    return {SampleStatus::gap, pose(sample.t_us, true), std::nullopt};
  }
  if (!calibration.update(sample)) return calibrating();
  start_tracking();
  const std::vector<ImuSample>& lead_in = calibration.lead_in();
  if (lead_in.empty()) return calibrating();
  // Walking ended the calibration: tracking starts shortly before it began. The lead-in's poses
  // went out at the origin already; integrated now, their motion is in this sample's pose.
  previous = lead_in.front();
  std::optional<Step> lead_in_step;
  for (std::size_t i = 1; i < lead_in.size(); ++i) {
    const EstimatorOutput out = track(lead_in[i]);
    if (out.step) lead_in_step = out.step;
    previous = lead_in[i];
  }
  EstimatorOutput out = track(sample);
  if (!out.step) out.step = lead_in_step;
  return out;
}

void Estimator::Impl::start_tracking() {
  const CalibrationResult& cal = calibration.result();
  if (settings.placement == Placement::handheld) {
    const bool calibrated = cal.status == CalibrationStatus::calibrated;
    handheld.emplace(settings.handheld, cal,
                     calibrated ? cal.gravity_mps2 : settings.nominal_gravity_mps2);
    return;
  }
  // Tracking uses nominal gravity in both modes. The measured magnitude (reported in the
  // calibration result) also contains the accelerometer's bias and scale error, which the
  // filter's bias states estimate; subtracting it as gravity made 3-D errors worse on every
  // openshoe loop (0.33 -> 0.40 m mean) and made calibration on worse than off.
  gravity_mps2 = settings.nominal_gravity_mps2;
  detector.emplace(settings.detector, cal.sample_rate_hz);
  steps = detail::StepCounter(settings.detector.min_swing_s);
  const Eigen::Quaterniond q0 = detail::attitude_from_gravity(detail::to_eigen(cal.accel_mean_mps2));
  const Eigen::Vector3d bias = detail::to_eigen(cal.gyro_bias_radps);
  if (settings.mode == Mode::ekf) {
    detail::NavState nav;
    nav.q_nav_from_body = q0;
    detail::ErrorStateEkf::Prior prior{bias, cal.status == CalibrationStatus::calibrated
                                                 ? settings.ekf.initial_gyro_bias_std_radps
                                                 : settings.ekf.uncalibrated_gyro_bias_std_radps};
    ekf.emplace(settings.ekf, nav, prior, gravity_mps2);
  } else {
    seed.emplace(q0.toRotationMatrix(), bias, gravity_mps2);
  }
}

EstimatorOutput Estimator::Impl::track(const ImuSample& sample) {
  if (handheld) {
    EstimatorOutput out;
    handheld->update(sample, out);
    if (out.status == SampleStatus::gap) ++diagnostics.gaps;
    return out;
  }
  SampleStatus status = SampleStatus::ok;
  const double dt_s = seconds_from_us(sample.t_us - previous.t_us);
  const Eigen::Vector3d gyro = detail::to_eigen(sample.gyro_radps);
  const Eigen::Vector3d accel = detail::to_eigen(sample.accel_mps2);
  if (dt_s > settings.ekf.max_gap_s) {
    // Integrating across a gap would turn one sample into seconds of motion: skip it.
    ++diagnostics.gaps;
    status = SampleStatus::gap;
  } else if (dt_s > 0.0) {
    const Eigen::Vector3d gyro_mean = 0.5 * (gyro + detail::to_eigen(previous.gyro_radps));
    const Eigen::Vector3d accel_mean = 0.5 * (accel + detail::to_eigen(previous.accel_mps2));
    if (ekf) ekf->propagate(gyro_mean, accel_mean, dt_s);
    else seed->propagate(gyro_mean, accel_mean, dt_s);
  }
  const Eigen::Vector3d bias = ekf ? ekf->gyro_bias_radps() : seed->gyro_bias_radps();
  const bool stance = detector->update(accel, gyro - bias, gravity_mps2);
  diagnostics.detector_statistic = detector->statistic();
  if (stance) {
    if (ekf) {
      // Samples near the detector's threshold are the stance's edges, where the foot may still
      // be rolling: trust their zero velocity less.
      const double edge = detector->statistic() / settings.detector.threshold;
      ekf->update_zero_velocity(1.0 + settings.ekf.zupt_edge_variance_gain * edge * edge);
      ekf->update_zero_angular_rate(gyro);
    } else {
      seed->reset_velocity();
    }
  }
  const Pose p = pose(sample.t_us, stance);
  return {status, p, steps.update(sample.t_us, stance, p.p_nav_m)};
}

Pose Estimator::Impl::pose(std::int64_t t_us, bool stance) const {
  if (handheld) return handheld->pose(t_us);
  Pose p;
  p.t_us = t_us;
  p.stance = stance;
  if (ekf) {
    p.p_nav_m = detail::to_vec3(ekf->nav().p_nav_m);
    p.v_nav_mps = detail::to_vec3(ekf->nav().v_nav_mps);
    p.q_nav_from_body = detail::to_quat(ekf->nav().q_nav_from_body);
  } else if (seed) {
    p.p_nav_m = detail::to_vec3(seed->p_nav_m());
    p.v_nav_mps = detail::to_vec3(seed->v_nav_mps());
    p.q_nav_from_body = detail::to_quat(detail::quat_from_rotation(seed->r_nav_from_body()));
  }
  return p;
}

Estimator::Estimator(const EstimatorSettings& settings) : impl_(std::make_unique<Impl>(settings)) {}
Estimator::~Estimator() = default;
Estimator::Estimator(Estimator&&) noexcept = default;
Estimator& Estimator::operator=(Estimator&&) noexcept = default;

EstimatorOutput Estimator::update(const ImuSample& sample) { return impl_->update(sample); }
const EstimatorSettings& Estimator::settings() const { return impl_->settings; }
const CalibrationResult& Estimator::calibration() const { return impl_->calibration.result(); }

EstimatorDiagnostics Estimator::diagnostics() const {
  EstimatorDiagnostics d = impl_->diagnostics;
  d.steps = impl_->steps.count();
  d.distance_m = impl_->steps.distance_m();
  if (impl_->ekf) {
    d.gyro_bias_radps = detail::to_vec3(impl_->ekf->gyro_bias_radps());
    d.accel_bias_mps2 = detail::to_vec3(impl_->ekf->accel_bias_mps2());
  } else if (impl_->seed) {
    d.gyro_bias_radps = detail::to_vec3(impl_->seed->gyro_bias_radps());
  } else if (impl_->handheld) {
    d.steps = impl_->handheld->step_count();
    d.distance_m = impl_->handheld->distance_m();
    d.gyro_bias_radps = detail::to_vec3(impl_->handheld->gyro_bias_radps());
    d.detector_statistic = impl_->handheld->step_signal_mps2();
    d.carry_mode = impl_->handheld->carry_mode();
    d.heading_degraded = impl_->handheld->heading_degraded();
  }
  return d;
}

}  // namespace pdr
