#include <nlohmann/json.hpp>
#include <ostream>
#include <variant>

#include "pdr/eval/report.h"

namespace pdr::eval {
namespace {

using nlohmann::json;

json vec3(const Vec3& v) { return json::array({v.x, v.y, v.z}); }

json fit_json(const HorizontalFit& fit) {
  return {{"alignment", to_string(fit.alignment)}, {"yaw_rad", fit.yaw_rad}};
}

json lever_arm_json(const LeverArmFit& l) {
  return {{"observable", l.observable},
          {"lever_body_m", vec3(l.lever_body_m)},
          {"fit", fit_json(l.fit)},
          {"rmse_3d_m", l.rmse_3d_m},
          {"rmse_horizontal_m", l.rmse_horizontal_m},
          {"held_out_rmse_3d_m", l.held_out_rmse_3d_m},
          {"held_out_plain_rmse_3d_m", l.held_out_plain_rmse_3d_m},
          {"lever_first_half_body_m", vec3(l.lever_first_half_body_m)},
          {"lever_second_half_body_m", vec3(l.lever_second_half_body_m)}};
}

json metric_json(const Metric& metric) {
  if (const auto* e = std::get_if<ClosedLoopError>(&metric))
    return {{"kind", "closed_loop"},
            {"horizontal_m", e->horizontal_m},
            {"distance_3d_m", e->distance_3d_m},
            {"path_length_m", e->path_length_m},
            {"horizontal_percent", e->horizontal_percent},
            {"distance_3d_percent", e->distance_3d_percent}};
  if (const auto* e = std::get_if<TrajectoryError>(&metric)) {
    json j = {{"kind", "trajectory"},
              {"rmse_3d_m", e->rmse_3d_m},
              {"rmse_horizontal_m", e->rmse_horizontal_m},
              {"samples", e->samples},
              {"fit", fit_json(e->fit)}};
    if (e->lever_arm) j["lever_arm"] = lever_arm_json(*e->lever_arm);
    return j;
  }
  if (const auto* e = std::get_if<CheckpointError>(&metric))
    return {{"kind", "checkpoints"},
            {"mean_m", e->mean_m},
            {"final_m", e->final_m},
            {"max_m", e->max_m},
            {"errors_m", e->errors_m},
            {"fit", fit_json(e->fit)}};
  return nullptr;
}

json calibration_json(const CalibrationResult& c) {
  return {{"status", to_string(c.status)},
          {"gyro_bias_radps", vec3(c.gyro_bias_radps)},
          {"accel_mean_mps2", vec3(c.accel_mean_mps2)},
          {"gravity_mps2", c.gravity_mps2},
          {"accel_noise_mps2", c.accel_noise_mps2},
          {"gyro_noise_radps", c.gyro_noise_radps},
          {"roll_rad", c.roll_rad},
          {"pitch_rad", c.pitch_rad},
          {"window_start_s", seconds_from_us(c.window_start_us)},
          {"window_end_s", seconds_from_us(c.window_end_us)}};
}

json diagnostics_json(const EstimatorDiagnostics& d) {
  return {{"samples_accepted", d.samples_accepted},
          {"samples_rejected", d.samples_rejected},
          {"gaps", d.gaps},
          {"steps", d.steps},
          {"distance_m", d.distance_m},
          {"gyro_bias_radps", vec3(d.gyro_bias_radps)},
          {"accel_bias_mps2", vec3(d.accel_bias_mps2)}};
}

json run_json(const RunResult& run) {
  return {{"rate_hz", run.rate_hz},
          {"resampled", run.resampled},
          {"mode", mode_name(run.config.mode)},
          {"calibration_enabled", run.config.calibration_enabled},
          {"samples", run.samples},
          {"metric", metric_json(run.metric)},
          {"calibration", calibration_json(run.calibration)},
          {"diagnostics", diagnostics_json(run.diagnostics)}};
}

json summary_json(const LoopSummary& s) {
  return {{"resampled", s.resampled},
          {"mode", mode_name(s.config.mode)},
          {"calibration_enabled", s.config.calibration_enabled},
          {"recordings", s.recordings},
          {"mean_horizontal_m", s.mean_horizontal_m},
          {"mean_3d_m", s.mean_3d_m}};
}

}  // namespace

void write_json(std::ostream& out, const std::vector<RecordingResult>& results) {
  json recordings = json::array();
  for (const RecordingResult& recording : results) {
    json runs = json::array();
    for (const RunResult& run : recording.runs) runs.push_back(run_json(run));
    recordings.push_back({{"name", recording.info.name},
                          {"truth", recording.info.truth_name},
                          {"rate_hz", recording.info.rate_hz},
                          {"truth_samples_held", recording.truth_samples_held},
                          {"runs", std::move(runs)}});
  }
  json openshoe = json::array();
  for (const LoopSummary& s : summarize_openshoe(results)) openshoe.push_back(summary_json(s));
  const json document = {{"recordings", std::move(recordings)},
                         {"summary", {{"openshoe", std::move(openshoe)}}}};
  out << document.dump(1) << "\n";
}

}  // namespace pdr::eval
