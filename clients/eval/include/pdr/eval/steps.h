// The `steps` truth kind (phone-steps/): phones in any placement, the true time of every step.
// Each recording runs through the hand-held estimator (defaults; no gyroscope where the file has
// none) and is scored on its count (counted vs true, error %) and on its timing: the share of
// true steps matched one-to-one by a detected step within kMatchToleranceS.
//
// Split: half A = traces whose trailing number is odd (-1, -3), half B = even (-2, -4). Every
// phone, walker and placement is in both halves; the hand-held settings were chosen on half A,
// so half B is the held-out check (docs/estimator.md).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "pdr/core/estimator.h"

namespace pdr::eval {

inline constexpr double kMatchToleranceS = 0.3;

struct StepsRecordingInfo {
  std::string name;
  std::string file;        ///< relative to the manifest's folder
  std::string steps_file;  ///< `t` header, then the time of every true step, s
  std::uint32_t true_steps = 0;
  std::string placement;   ///< hand, front_pocket, back_pocket, bag, neck_pouch, armband, ...
  std::string phone;
  std::string walker;
  double rate_hz = 0.0;
};

/// Entries of a manifest whose truth is "steps" (the others are skipped). Throws DatasetError.
std::vector<StepsRecordingInfo> read_steps_manifest_file(const std::string& path);

/// Times of a steps file (`t` then one number a line, not decreasing). Throws DatasetError.
std::vector<double> read_step_times_file(const std::string& path);

/// One-to-one matches of detected to true times (both sorted) within tolerance_s: two-pointer
/// greedy, which is the largest matching for intervals on a line.
std::size_t count_matched_steps(const std::vector<double>& true_s,
                                const std::vector<double>& detected_s, double tolerance_s);

/// 'A' or 'B' (see the split above).
char steps_half(const std::string& name);

/// The carry mode a placement should be reported as (unknown for a placement with no class).
CarryMode expected_carry_mode(const std::string& placement);

struct StepsResult {
  StepsRecordingInfo info;
  std::uint32_t counted = 0;
  double error_percent = 0.0;     ///< 100 (counted - true) / true
  std::size_t true_in_file = 0;   ///< times in the steps file
  std::size_t matched = 0;        ///< true steps with a detected step within the tolerance
  CarryMode carry_mode = CarryMode::unknown;  ///< the mode reported at most of its steps
  bool heading_degraded = false;
};

/// Reads and runs every recording (files relative to datasets_dir).
std::vector<StepsResult> evaluate_steps(const std::vector<StepsRecordingInfo>& recordings,
                                        const std::string& datasets_dir);

/// Markdown: per recording, then per placement, per phone and per half (count error median,
/// mean, worst; timing matched share), then the carry modes found per placement.
void write_steps_markdown(std::ostream& out, const std::vector<StepsResult>& results);
/// {"phones": {"recordings": [...], "summary": {...}}}
void write_steps_json(std::ostream& out, const std::vector<StepsResult>& results);

}  // namespace pdr::eval
