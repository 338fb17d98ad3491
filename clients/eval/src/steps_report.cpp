// pdr-eval's phone tables (truth kind `steps`): formatting and the means over groups only.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "pdr/eval/steps.h"

namespace pdr::eval {
namespace {

struct GroupSummary {
  std::size_t recordings = 0;
  double median_abs_error_percent = 0.0;
  double mean_abs_error_percent = 0.0;
  double worst_error_percent = 0.0;  ///< signed, the largest in magnitude
  std::size_t within_3_percent = 0;
  std::size_t true_steps = 0;        ///< in the steps files
  std::size_t matched = 0;
};

GroupSummary summarize(const std::vector<const StepsResult*>& group) {
  GroupSummary s;
  std::vector<double> abs_errors;
  for (const StepsResult* r : group) {
    abs_errors.push_back(std::abs(r->error_percent));
    s.mean_abs_error_percent += std::abs(r->error_percent);
    if (std::abs(r->error_percent) > std::abs(s.worst_error_percent))
      s.worst_error_percent = r->error_percent;
    s.within_3_percent += std::abs(r->error_percent) <= 3.0;
    s.true_steps += r->true_in_file;
    s.matched += r->matched;
  }
  s.recordings = group.size();
  if (group.empty()) return s;
  s.mean_abs_error_percent /= static_cast<double>(group.size());
  std::sort(abs_errors.begin(), abs_errors.end());
  const std::size_t n = abs_errors.size();
  s.median_abs_error_percent =
      n % 2 == 1 ? abs_errors[n / 2] : 0.5 * (abs_errors[n / 2 - 1] + abs_errors[n / 2]);
  return s;
}

double matched_percent(std::size_t matched, std::size_t total) {
  return total > 0 ? 100.0 * static_cast<double>(matched) / static_cast<double>(total) : 0.0;
}

using KeyOf = std::function<std::string(const StepsResult&)>;

std::map<std::string, std::vector<const StepsResult*>> group_by(
    const std::vector<StepsResult>& results, const KeyOf& key_of) {
  std::map<std::string, std::vector<const StepsResult*>> groups;
  for (const StepsResult& r : results) groups[key_of(r)].push_back(&r);
  return groups;
}

std::string half_name(const StepsResult& r) {
  return std::string("half ") + steps_half(r.info.name) + (steps_half(r.info.name) == 'A'
                                                                ? " (tuning)"
                                                                : " (held out)");
}

void write_row(std::ostream& out, const std::string& label, const GroupSummary& s) {
  char line[256];
  std::snprintf(line, sizeof line, "| %s | %zu | %.2f %% | %.2f %% | %+.1f %% | %zu | %.1f %% |\n",
                label.c_str(), s.recordings, s.median_abs_error_percent, s.mean_abs_error_percent,
                s.worst_error_percent, s.within_3_percent,
                matched_percent(s.matched, s.true_steps));
  out << line;
}

void write_group_table(std::ostream& out, const std::string& title,
                       const std::map<std::string, std::vector<const StepsResult*>>& groups) {
  out << "\n| " << title << " | traces | median abs error | mean abs error | worst | within 3 % | "
         "matched within 0.3 s |\n|---|---|---|---|---|---|---|\n";
  for (const auto& [label, group] : groups) write_row(out, label, summarize(group));
}

void write_recording_table(std::ostream& out, const std::vector<StepsResult>& results) {
  out << "| recording | half | placement | phone | rate Hz | true | counted | error | matched "
         "within 0.3 s | carry mode | heading |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const StepsResult& r : results) {
    char line[384];
    std::snprintf(line, sizeof line, "| %s | %c | %s | %s | %.0f | %u | %u | %+.1f %% | %.1f %% | %s | %s |\n",
                  r.info.name.c_str(), steps_half(r.info.name), r.info.placement.c_str(),
                  r.info.phone.c_str(), r.info.rate_hz, r.info.true_steps, r.counted,
                  r.error_percent, matched_percent(r.matched, r.true_in_file),
                  to_string(r.carry_mode), r.heading_degraded ? "degraded" : "ok");
    out << line;
  }
}

void write_carry_table(std::ostream& out, const std::vector<StepsResult>& results) {
  const auto groups = group_by(results, [](const StepsResult& r) { return r.info.placement; });
  out << "\n| placement | expected mode | hand | pocket | bag | swinging | unknown | heading "
         "degraded |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& [placement, group] : groups) {
    std::map<CarryMode, std::size_t> found;
    std::size_t degraded = 0;
    for (const StepsResult* r : group) {
      ++found[r->carry_mode];
      degraded += r->heading_degraded;
    }
    out << "| " << placement << " | " << to_string(expected_carry_mode(placement));
    for (const CarryMode mode : {CarryMode::hand, CarryMode::pocket, CarryMode::bag,
                                 CarryMode::swinging, CarryMode::unknown}) {
      out << " | " << found[mode];
    }
    out << " | " << degraded << " of " << group.size() << " |\n";
  }
}

nlohmann::json summary_json(const GroupSummary& s) {
  return {{"recordings", s.recordings},
          {"median_abs_error_percent", s.median_abs_error_percent},
          {"mean_abs_error_percent", s.mean_abs_error_percent},
          {"worst_error_percent", s.worst_error_percent},
          {"within_3_percent", s.within_3_percent},
          {"true_steps", s.true_steps},
          {"matched_within_0_3_s", s.matched}};
}

nlohmann::json groups_json(const std::vector<StepsResult>& results, const KeyOf& key_of) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [label, group] : group_by(results, key_of)) out[label] = summary_json(summarize(group));
  return out;
}

}  // namespace

void write_steps_markdown(std::ostream& out, const std::vector<StepsResult>& results) {
  out << "### Steps in any placement (hand-held estimator, defaults)\n\n"
         "Count error = (counted - true) / true. Matched = true steps with a detected step "
         "within 0.3 s (one to one). Half A (traces -1, -3) chose the settings; half B (-2, -4) "
         "is held out.\n\n";
  write_recording_table(out, results);
  std::vector<const StepsResult*> all;
  for (const StepsResult& r : results) all.push_back(&r);
  write_group_table(out, "half", group_by(results, half_name));
  write_row(out, "all", summarize(all));
  write_group_table(out, "placement", group_by(results, [](const StepsResult& r) { return r.info.placement; }));
  write_group_table(out, "phone", group_by(results, [](const StepsResult& r) { return r.info.phone; }));
  write_carry_table(out, results);
}

void write_steps_json(std::ostream& out, const std::vector<StepsResult>& results) {
  nlohmann::json recordings = nlohmann::json::array();
  std::vector<const StepsResult*> all;
  for (const StepsResult& r : results) {
    all.push_back(&r);
    recordings.push_back({{"name", r.info.name},
                          {"half", std::string(1, steps_half(r.info.name))},
                          {"placement", r.info.placement},
                          {"phone", r.info.phone},
                          {"true_steps", r.info.true_steps},
                          {"counted_steps", r.counted},
                          {"error_percent", r.error_percent},
                          {"true_steps_in_file", r.true_in_file},
                          {"matched_within_0_3_s", r.matched},
                          {"carry_mode", to_string(r.carry_mode)},
                          {"heading_degraded", r.heading_degraded}});
  }
  nlohmann::json summary = {
      {"all", summary_json(summarize(all))},
      {"half", groups_json(results, [](const StepsResult& r) { return std::string(1, steps_half(r.info.name)); })},
      {"placement", groups_json(results, [](const StepsResult& r) { return r.info.placement; })},
      {"phone", groups_json(results, [](const StepsResult& r) { return r.info.phone; })}};
  out << nlohmann::json{{"phones", {{"recordings", recordings}, {"summary", summary}}}}.dump(2)
      << '\n';
}

}  // namespace pdr::eval
