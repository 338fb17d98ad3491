#include <cmath>
#include <cstdio>
#include <numbers>
#include <ostream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "pdr/eval/report.h"

namespace pdr::eval {
namespace {

constexpr double kMilliPerUnit = 1e3;

std::string fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

std::string degrees(double angle_rad) {
  char text[32];
  std::snprintf(text, sizeof text, "%+.0f deg", angle_rad * 180.0 / std::numbers::pi);
  return text;
}

std::string config_label(const RunConfig& config) {
  return std::string(mode_name(config.mode)) + (config.calibration_enabled ? ", cal" : ", no cal");
}

std::string rate_label(const RunResult& run) {
  return fixed(run.rate_hz, 0) + (run.resampled ? " Hz (avg)" : " Hz");
}

template <class... Visitors>
struct Overloaded : Visitors... {
  using Visitors::operator()...;
};

std::string metric_cell(const Metric& metric) {
  return std::visit(
      Overloaded{
          [](std::monostate) { return std::string("n/a"); },
          [](const ClosedLoopError& e) {
            return fixed(e.horizontal_m, 2) + " / " + fixed(e.distance_3d_m, 2) + " (" +
                   fixed(e.horizontal_percent, 2) + "%)";
          },
          [](const TrajectoryError& e) {
            return fixed(e.rmse_3d_m, 3) + " (horiz " + fixed(e.rmse_horizontal_m, 3) + ")";
          },
          [](const CheckpointError& e) { return fixed(e.mean_m, 2) + " / " + fixed(e.final_m, 2); },
      },
      metric);
}

const HorizontalFit* fit_of(const Metric& metric) {
  if (const auto* t = std::get_if<TrajectoryError>(&metric)) return &t->fit;
  if (const auto* c = std::get_if<CheckpointError>(&metric)) return &c->fit;
  return nullptr;
}

// Runs of one recording at one rate, in report order (evaluate_recording's order).
std::vector<const RunResult*> runs_at(const RecordingResult& recording, bool resampled) {
  std::vector<const RunResult*> runs;
  for (const RunResult& run : recording.runs)
    if (run.resampled == resampled) runs.push_back(&run);
  return runs;
}

void write_config_header(std::ostream& out, const std::string& leading_columns, int leading) {
  out << "| " << leading_columns;
  for (const RunConfig& config : all_run_configs()) out << " | " << config_label(config);
  out << " |\n|";
  for (int i = 0; i < leading + static_cast<int>(all_run_configs().size()); ++i) out << "---|";
  out << "\n";
}

void write_accuracy(std::ostream& out, const std::vector<RecordingResult>& results) {
  out << "## Accuracy per recording\n\n"
         "closed_loop: `horiz m / 3-D m (horiz % of path)`; trajectory: `RMSE m` (3-D, with "
         "horizontal); checkpoints: `mean m / final m`.\n\n";
  write_config_header(out, "recording | truth | rate", 3);
  for (const RecordingResult& recording : results) {
    for (const bool resampled : {false, true}) {
      const auto runs = runs_at(recording, resampled);
      if (runs.empty()) continue;
      out << "| " << recording.info.name << " | " << recording.info.truth_name << " | "
          << rate_label(*runs.front());
      for (const RunResult* run : runs) out << " | " << metric_cell(run->metric);
      out << " |\n";
    }
  }
  for (const RecordingResult& recording : results) {
    if (recording.truth_samples_held == 0) continue;
    out << "\n" << recording.info.name << ": " << recording.truth_samples_held
        << " motion-capture samples are a held (repeated) position, marker hidden: not scored.\n";
  }
}

void write_summary(std::ostream& out, const std::vector<RecordingResult>& results) {
  const auto summaries = summarize_openshoe(results);
  if (summaries.empty()) return;
  out << "\n## openshoe loops: mean horizontal / mean 3-D error, m\n\n";
  write_config_header(out, "rate | loops", 2);
  for (const bool resampled : {false, true}) {
    std::string row;
    std::size_t loops = 0;
    for (const LoopSummary& s : summaries) {
      if (s.resampled != resampled) continue;
      row += " | " + fixed(s.mean_horizontal_m, 2) + " / " + fixed(s.mean_3d_m, 2);
      loops = s.recordings;
    }
    if (row.empty()) continue;
    out << "| " << (resampled ? "100 Hz (avg)" : "native") << " | " << loops << row << " |\n";
  }
}

void write_alignments(std::ostream& out, const std::vector<RecordingResult>& results) {
  std::string lines;
  for (const RecordingResult& recording : results) {
    for (const bool resampled : {false, true}) {
      std::string line;
      for (const RunResult* run : runs_at(recording, resampled)) {
        const HorizontalFit* fit = fit_of(run->metric);
        if (!fit) continue;
        line += (line.empty() ? "" : "; ") + config_label(run->config) + ": " +
                to_string(fit->alignment) + " " + degrees(fit->yaw_rad);
      }
      if (!line.empty())
        lines += "- " + recording.info.name + " @ " +
                 rate_label(*runs_at(recording, resampled).front()) + ": " + line + "\n";
    }
  }
  if (!lines.empty()) out << "\n## Alignment that fitted (yaw applied to the estimate)\n\n" << lines;
}

std::string centimetres(const Vec3& v_m) {
  constexpr double kCentiPerUnit = 1e2;
  return fixed(v_m.x * kCentiPerUnit, 1) + ", " + fixed(v_m.y * kCentiPerUnit, 1) + ", " +
         fixed(v_m.z * kCentiPerUnit, 1);
}

void write_lever_arms(std::ostream& out, const std::vector<RecordingResult>& results) {
  std::string rows;
  for (const RecordingResult& recording : results) {
    for (const RunResult& run : recording.runs) {
      const auto* e = std::get_if<TrajectoryError>(&run.metric);
      if (!e || !e->lever_arm) continue;
      const LeverArmFit& l = *e->lever_arm;
      rows += "| " + recording.info.name + " | " + rate_label(run) + " | " +
              config_label(run.config) + " | " + fixed(e->rmse_3d_m, 3) + " | " +
              (l.observable ? centimetres(l.lever_body_m) : std::string("not observable")) +
              " | " + fixed(l.rmse_3d_m, 3) + " (horiz " + fixed(l.rmse_horizontal_m, 3) + ") | " +
              fixed(l.held_out_plain_rmse_3d_m, 3) + " / " + fixed(l.held_out_rmse_3d_m, 3) +
              " | " + centimetres(l.lever_first_half_body_m) + " / " +
              centimetres(l.lever_second_half_body_m) + " |\n";
    }
  }
  if (rows.empty()) return;
  out << "\n## Motion-capture truth: the marker's offset from the IMU\n\n"
         "The truth is a marker's position, not the IMU's: a fixed offset in body axes (the lever "
         "arm) moves the marker relative to the IMU whenever the foot pitches or turns. Here it is "
         "fitted (3 parameters, with the heading) beside the RMSE as scored above. Held out: the "
         "offset fitted on one half of the recording scores the other half, heading refitted "
         "there; without / with the offset.\n\n"
         "| recording | rate | run | RMSE as scored, m | lever arm x, y, z, cm | RMSE with it, m "
         "| held out: without / with, m | lever arm of each half, cm |\n"
         "|---|---|---|---|---|---|---|---|\n"
      << rows;
}

std::string calibration_cell(const CalibrationResult& c) {
  std::string text = to_string(c.status);
  if (c.status != CalibrationStatus::calibrated) return text + " | - | - | -";
  return text + " | " + fixed(c.gyro_bias_radps.x * kMilliPerUnit, 2) + ", " +
         fixed(c.gyro_bias_radps.y * kMilliPerUnit, 2) + ", " +
         fixed(c.gyro_bias_radps.z * kMilliPerUnit, 2) + " | " +
         fixed(seconds_from_us(c.window_start_us), 2) + "-" +
         fixed(seconds_from_us(c.window_end_us), 2) + " | " + fixed(c.gravity_mps2, 3);
}

void write_calibrations(std::ostream& out, const std::vector<RecordingResult>& results) {
  out << "\n## Calibration (runs with calibration on)\n\n"
         "| recording | rate | modes | status | gyro bias x, y, z, mrad/s | still window, s | "
         "gravity, m/s^2 |\n|---|---|---|---|---|---|---|\n";
  for (const RecordingResult& recording : results) {
    for (const bool resampled : {false, true}) {
      std::vector<std::pair<std::string, std::string>> cells;  // (modes, calibration)
      for (const RunResult* run : runs_at(recording, resampled)) {
        if (!run->config.calibration_enabled) continue;
        const std::string cell = calibration_cell(run->calibration);
        // Modes that calibrated identically share one row.
        if (!cells.empty() && cells.back().second == cell)
          cells.back().first += ", " + std::string(mode_name(run->config.mode));
        else
          cells.emplace_back(mode_name(run->config.mode), cell);
      }
      for (const auto& [modes, cell] : cells)
        out << "| " << recording.info.name << " | "
            << rate_label(*runs_at(recording, resampled).front()) << " | " << modes << " | "
            << cell << " |\n";
    }
  }
}

}  // namespace

void write_markdown(std::ostream& out, const std::vector<RecordingResult>& results) {
  write_accuracy(out, results);
  write_summary(out, results);
  write_alignments(out, results);
  write_lever_arms(out, results);
  write_calibrations(out, results);
}

}  // namespace pdr::eval
