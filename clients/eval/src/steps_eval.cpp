#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "pdr/eval/dataset.h"
#include "pdr/eval/steps.h"
#include "pdr/proto/recording_csv.h"

namespace pdr::eval {
namespace {

constexpr std::size_t kCarryModes = 5;  // CarryMode::unknown .. swinging

StepsRecordingInfo steps_info_from(const nlohmann::json& entry) {
  StepsRecordingInfo info;
  info.name = entry.at("name").get<std::string>();
  info.file = entry.at("file").get<std::string>();
  info.steps_file = entry.at("steps_file").get<std::string>();
  info.true_steps = entry.at("true_steps").get<std::uint32_t>();
  info.placement = entry.value("placement", std::string("unknown"));
  info.phone = entry.value("phone", std::string("unknown"));
  info.walker = entry.value("walker", std::string("unknown"));
  info.rate_hz = entry.value("rate_hz", 0.0);
  return info;
}

std::vector<double> step_times_of(const std::vector<Step>& steps) {
  std::vector<double> t_s;
  t_s.reserve(steps.size());
  for (const Step& step : steps) t_s.push_back(seconds_from_us(step.t_us));
  return t_s;
}

StepsResult run_one(const StepsRecordingInfo& info, const std::string& datasets_dir) {
  namespace fs = std::filesystem;
  const proto::Recording recording =
      proto::read_recording_csv_file((fs::path(datasets_dir) / info.file).string());
  const std::vector<double> true_s =
      read_step_times_file((fs::path(datasets_dir) / info.steps_file).string());
  EstimatorSettings settings;
  settings.placement = Placement::handheld;
  settings.handheld.gyroscope = recording.has_gyro;
  Estimator estimator(settings);
  std::vector<Step> steps;
  std::array<std::size_t, kCarryModes> steps_per_mode{};  // the mode reported at each step
  for (const ImuSample& sample : recording.samples) {
    if (const EstimatorOutput out = estimator.update(sample); out.step) {
      steps.push_back(*out.step);
      ++steps_per_mode[static_cast<std::size_t>(estimator.diagnostics().carry_mode)];
    }
  }
  const EstimatorDiagnostics diagnostics = estimator.diagnostics();
  StepsResult result;
  result.info = info;
  result.counted = diagnostics.steps;
  result.error_percent = info.true_steps > 0 ? 100.0 * (static_cast<double>(diagnostics.steps) -
                                                        static_cast<double>(info.true_steps)) /
                                                   static_cast<double>(info.true_steps)
                                             : 0.0;
  result.true_in_file = true_s.size();
  result.matched = count_matched_steps(true_s, step_times_of(steps), kMatchToleranceS);
  result.carry_mode = static_cast<CarryMode>(
      std::max_element(steps_per_mode.begin(), steps_per_mode.end()) - steps_per_mode.begin());
  result.heading_degraded = diagnostics.heading_degraded;
  return result;
}

}  // namespace

std::vector<StepsRecordingInfo> read_steps_manifest_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DatasetError("cannot open " + path);
  try {
    const nlohmann::json manifest = nlohmann::json::parse(in);
    std::vector<StepsRecordingInfo> recordings;
    for (const auto& entry : manifest.at("recordings")) {
      if (entry.value("truth", std::string()) == "steps") recordings.push_back(steps_info_from(entry));
    }
    return recordings;
  } catch (const nlohmann::json::exception& e) {
    throw DatasetError(path + ": " + e.what());
  }
}

std::vector<double> read_step_times_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DatasetError("cannot open " + path);
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "t") throw DatasetError(path + ": line 1: expected the header t");
  std::vector<double> times_s;
  for (std::size_t line_number = 2; std::getline(in, line); ++line_number) {
    if (line.empty() || line == "\r") continue;
    std::size_t used = 0;
    double t_s = 0.0;
    try {
      t_s = std::stod(line, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    const bool rest_blank = line.find_first_not_of(" \t\r", used) == std::string::npos;
    if (used == 0 || !rest_blank || !std::isfinite(t_s))
      throw DatasetError(path + ": line " + std::to_string(line_number) + ": expected a time");
    if (!times_s.empty() && t_s < times_s.back())
      throw DatasetError(path + ": line " + std::to_string(line_number) + ": time goes backwards");
    times_s.push_back(t_s);
  }
  return times_s;
}

std::size_t count_matched_steps(const std::vector<double>& true_s,
                                const std::vector<double>& detected_s, double tolerance_s) {
  std::size_t i = 0;
  std::size_t j = 0;
  std::size_t matched = 0;
  while (i < true_s.size() && j < detected_s.size()) {
    if (std::abs(true_s[i] - detected_s[j]) <= tolerance_s) {
      ++matched;
      ++i;
      ++j;
    } else if (detected_s[j] < true_s[i]) {
      ++j;  // a detection with no true step near: an extra
    } else {
      ++i;  // a true step with no detection near: a miss
    }
  }
  return matched;
}

char steps_half(const std::string& name) {
  const std::size_t last_digit = name.find_last_of("0123456789");
  if (last_digit == std::string::npos) return 'A';
  return (name[last_digit] - '0') % 2 == 1 ? 'A' : 'B';
}

CarryMode expected_carry_mode(const std::string& placement) {
  if (placement == "hand") return CarryMode::hand;
  if (placement == "front_pocket" || placement == "back_pocket") return CarryMode::pocket;
  if (placement == "bag" || placement == "neck_pouch" || placement == "armband")
    return CarryMode::bag;
  if (placement == "swinging_hand") return CarryMode::swinging;
  return CarryMode::unknown;
}

std::vector<StepsResult> evaluate_steps(const std::vector<StepsRecordingInfo>& recordings,
                                        const std::string& datasets_dir) {
  std::vector<StepsResult> results;
  results.reserve(recordings.size());
  for (const StepsRecordingInfo& info : recordings) results.push_back(run_one(info, datasets_dir));
  return results;
}

}  // namespace pdr::eval
