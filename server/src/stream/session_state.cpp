#include "pdr/server/session_state.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pdr::server {

namespace {

constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;

std::string count_text(std::size_t count, std::string_view what) {
  return std::to_string(count) + (count == 1 ? " sample " : " samples ") + std::string(what);
}

// The estimator follows the session's placement, whichever path built the params (hello,
// restore, reprocess, upload): placement is stored beside the settings, not inside them.
EstimatorSettings estimator_settings(const SessionParams& params) {
  EstimatorSettings settings = params.settings;
  settings.placement = params.placement;
  return settings;
}

}  // namespace

SessionParams session_params(const proto::Hello& hello, std::string session_id,
                             double default_output_rate_hz) {
  SessionParams params;
  params.session_id = std::move(session_id);
  params.device_id = hello.device_id;
  params.sample_rate_hz = hello.sample_rate_hz;
  params.placement = hello.placement;
  params.accel_unit = hello.accel_unit;
  params.gyro_unit = hello.gyro_unit;
  params.settings.mode = hello.mode;  // as pdr-track's estimator_settings(): defaults otherwise
  params.settings.calibration.enabled = hello.calibration;
  params.output_rate_hz = hello.output_rate_hz.value_or(default_output_rate_hz);
  if (hello.step_scale) params.settings.handheld.length.device_scale = *hello.step_scale;
  params.settings.handheld.gyroscope = hello.gyroscope;
  return params;
}

SessionState::SessionState(SessionParams params)
    : params_(std::move(params)),
      estimator_(estimator_settings(params_)),
      calibration_status_(estimator_.calibration().status) {}

SessionState::FrameOutput SessionState::apply(proto::SampleBatch&& batch) {
  FrameOutput out;
  out.seq = batch.seq;
  out.expected_seq = accepted_seq_ + 1;
  if (batch.seq <= accepted_seq_) {
    out.kind = FrameKind::duplicate;
    return out;
  }
  if (batch.seq != accepted_seq_ + 1) {
    out.kind = FrameKind::gap;
    return out;
  }
  out.kind = FrameKind::applied;
  accepted_seq_ = batch.seq;
  out.samples = std::move(batch.samples);
  convert_units(out.samples);
  run_estimator(out);
  check_rate(out);
  samples_applied_ += out.samples.size();
  return out;
}

SessionState::FrameOutput SessionState::replay(std::uint32_t last_seq, std::vector<ImuSample> samples) {
  FrameOutput out;
  out.kind = FrameKind::applied;
  out.seq = last_seq;
  out.samples = std::move(samples);
  run_estimator(out);
  check_rate(out);
  out.warnings.clear();  // they were sent (or not) when the frames first arrived
  samples_applied_ += out.samples.size();
  accepted_seq_ = std::max(accepted_seq_, last_seq);
  acked_seq_ = accepted_seq_;
  return out;
}

void SessionState::convert_units(std::vector<ImuSample>& samples) const {
  if (params_.accel_unit == proto::AccelUnit::g) {
    for (ImuSample& s : samples) {
      s.accel_mps2 = {s.accel_mps2.x * proto::kStandardGravityMps2,
                      s.accel_mps2.y * proto::kStandardGravityMps2,
                      s.accel_mps2.z * proto::kStandardGravityMps2};
    }
  }
  if (params_.gyro_unit == proto::GyroUnit::degps) {
    for (ImuSample& s : samples) {
      s.gyro_radps = {s.gyro_radps.x * kRadiansPerDegree, s.gyro_radps.y * kRadiansPerDegree,
                      s.gyro_radps.z * kRadiansPerDegree};
    }
  }
}

void SessionState::run_estimator(FrameOutput& out) {
  out.poses.reserve(poses_at_most(out.samples.size()));  // one allocation, not one per doubling
  std::size_t nonfinite = 0;
  std::size_t out_of_range = 0;
  std::size_t backwards = 0;
  std::size_t gaps = 0;
  std::size_t bad_mag = 0;
  for (ImuSample& sample : out.samples) {
    // A magnetometer reading, where the device sends one, is used (hand-held heading) and stored
    // with the sample, so a restart's rebuild and a reprocess see it too. A non-finite one is
    // no reading: the sample keeps its motion, and nothing non-finite is stored or exported.
    if (sample.has_mag && !is_finite(sample.mag_uT)) {
      sample.has_mag = false;
      sample.mag_uT = {};
      ++bad_mag;
    }
    const EstimatorOutput result = estimator_.update(sample);
    nonfinite += result.status == SampleStatus::rejected_nonfinite;
    out_of_range += result.status == SampleStatus::rejected_out_of_range;
    backwards += result.status == SampleStatus::rejected_time_backwards;
    gaps += result.status == SampleStatus::gap;
    if (!is_rejected(result.status)) {
      if (!first_t_us_) first_t_us_ = sample.t_us;
      ++rate_check_samples_;
    }
    if (select(result.pose)) out.poses.push_back(result.pose);
    if (result.step) out.steps.push_back(*result.step);
    const CalibrationStatus status = estimator_.calibration().status;
    if (status != calibration_status_) {
      calibration_status_ = status;
      out.calibration_changed = estimator_.calibration();
    }
  }
  // One warning per code and frame: dropped samples and dropped magnetometer readings share one.
  if (nonfinite > 0 || bad_mag > 0) {
    std::string text = nonfinite > 0 ? count_text(nonfinite, "with NaN or infinity ignored") : "";
    if (bad_mag > 0) {
      if (!text.empty()) text += "; ";
      text += count_text(bad_mag, "with a NaN or infinite magnetometer reading kept without it");
    }
    out.warnings.push_back({proto::ErrorCode::sample_nonfinite, std::move(text)});
  }
  if (out_of_range > 0) {
    static const std::string kBeyond =
        "beyond any IMU's range (an axis over " + std::to_string(static_cast<int>(kMaxAccelMps2)) +
        " m/s^2 or " + std::to_string(static_cast<int>(kMaxGyroRadps)) + " rad/s) ignored";
    out.warnings.push_back({proto::ErrorCode::sample_out_of_range, count_text(out_of_range, kBeyond)});
  }
  if (backwards > 0) {
    out.warnings.push_back({proto::ErrorCode::time_backwards,
                            count_text(backwards, "earlier than the previous one ignored")});
  }
  if (gaps > 0) {
    out.warnings.push_back({proto::ErrorCode::time_gap,
                            count_text(gaps, "after a time gap too long to integrate across")});
  }
}

// Poses `samples` can select at the output rate: one per new 1/rate interval, at the nominal
// sample rate, plus one for a frame that straddles an interval edge.
std::size_t SessionState::poses_at_most(std::size_t samples) const {
  if (params_.output_rate_hz <= 0.0 || params_.sample_rate_hz <= 0.0) return samples;
  const double intervals = static_cast<double>(samples) * params_.output_rate_hz / params_.sample_rate_hz;
  return std::min(samples, static_cast<std::size_t>(intervals) + 2);
}

// A pose is selected when its device time enters a new 1/rate interval counted from the
// session's first pose; doubles keep hostile time stamps free of integer overflow.
bool SessionState::select(const Pose& pose) {
  last_pose_ = pose;
  last_pose_sent_ = false;
  bool selected = true;
  if (params_.output_rate_hz > 0.0) {
    if (!first_t_us_) first_t_us_ = pose.t_us;
    const double elapsed_us = static_cast<double>(pose.t_us) - static_cast<double>(*first_t_us_);
    const double interval = std::floor(elapsed_us * params_.output_rate_hz * 1e-6);
    selected = interval > last_interval_;
    if (selected) last_interval_ = interval;
  }
  last_pose_sent_ = selected;
  return selected;
}

void SessionState::check_rate(FrameOutput& out) {
  if (rate_checked_ || !first_t_us_ || out.samples.empty()) return;
  const double span_s = (static_cast<double>(out.samples.back().t_us) -
                         static_cast<double>(*first_t_us_)) * kSecondsPerMicrosecond;
  if (span_s < kRateCheckSpanS) return;
  rate_checked_ = true;
  const double measured_hz = static_cast<double>(rate_check_samples_ - 1) / span_s;
  if (std::abs(measured_hz / params_.sample_rate_hz - 1.0) > kRateMismatchFraction) {
    out.warnings.push_back({proto::ErrorCode::rate_mismatch,
                            "measured " + std::to_string(std::lround(measured_hz)) +
                                " Hz over the first 2 s, but the hello declared " +
                                std::to_string(std::lround(params_.sample_rate_hz)) + " Hz"});
  }
}

std::uint32_t SessionState::commit(std::uint32_t seq) {
  if (seq > acked_seq_ && seq <= accepted_seq_) acked_seq_ = seq;
  return acked_seq_;
}

std::optional<Pose> SessionState::take_unsent_last_pose() {
  if (!last_pose_ || last_pose_sent_) return std::nullopt;
  last_pose_sent_ = true;
  return last_pose_;
}

proto::Welcome SessionState::welcome(bool resumed, const proto::Limits& limits) const {
  proto::Welcome w;
  w.session_id = params_.session_id;
  w.resumed = resumed;
  w.resume_seq = acked_seq_;
  w.device_id = params_.device_id;
  w.sample_rate_hz = params_.sample_rate_hz;
  w.placement = params_.placement;
  w.mode = params_.settings.mode;
  w.calibration = calibration_status_;
  w.output_rate_hz = params_.output_rate_hz;
  w.limits = limits;
  return w;
}

proto::LiveMessage SessionState::live_message() const {
  return {params_.session_id, params_.device_id, params_.output_rate_hz, params_.placement,
          params_.settings.mode, calibration_status_};
}

proto::EndedMessage SessionState::ended_message() const {
  const EstimatorDiagnostics diagnostics = estimator_.diagnostics();
  proto::EndedMessage ended{params_.session_id, acked_seq_,           samples_applied_,
                            diagnostics.steps,  diagnostics.distance_m, last_pose_};
  if (params_.placement == proto::Placement::handheld) {
    ended.carry_mode = to_string(diagnostics.carry_mode);
    ended.heading_degraded = diagnostics.heading_degraded;
  }
  return ended;
}

SessionSummary SessionState::summary(bool ended_by_device) const {
  const EstimatorDiagnostics diagnostics = estimator_.diagnostics();
  return {acked_seq_,          samples_applied_,          diagnostics.steps,
          diagnostics.distance_m, estimator_.calibration(), ended_by_device};
}

SessionStart SessionState::info(std::int64_t started_unix_ms) const {
  return {params_.session_id, params_.device_id,       params_.sample_rate_hz, params_.placement,
          params_.settings,   params_.output_rate_hz, started_unix_ms,        params_.accel_unit,
          params_.gyro_unit};
}

}  // namespace pdr::server
