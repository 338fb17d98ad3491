#include "pdr/eval/cli.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <ostream>
#include <stdexcept>

#include "pdr/eval/evaluation.h"
#include "pdr/eval/plots.h"
#include "pdr/eval/report.h"
#include "pdr/eval/steps.h"

#ifndef PDR_DATASETS_DIR
#define PDR_DATASETS_DIR ""
#endif

namespace pdr::eval {
namespace {

namespace fs = std::filesystem;

constexpr const char* kUsage =
    "usage: pdr-eval [--datasets DIR] [--manifest FILE] [--only NAME]... [--format markdown|json]\n"
    "                [--jobs N] [--plots DIR]\n"
    "Runs the estimator (seed and ekf, calibration on and off, native rate and 100 Hz) over\n"
    "every recording of the manifest and prints the accuracy against each one's truth.\n"
    "Default manifest: $PDR_DATASETS/manifest.json, ../shared/datasets/manifest.json, then\n"
    "the build-time folder. --plots DIR also writes DIR/<recording>.svg (ekf estimate with its\n"
    "truth, seen from above) and the paper's Figs. 2-3 (fig2-*.svg, fig3-*.svg: the seed\n"
    "pipeline on the simulated paper walk, calibration off and on).\n"
    "Recordings whose truth is `steps` (phone-steps/manifest.json) run through the hand-held\n"
    "estimator instead and are scored on their step count and step times (phone tables).\n";

OutputFormat format_from(const std::string& name) {
  if (name == "markdown") return OutputFormat::markdown;
  if (name == "json") return OutputFormat::json;
  throw std::invalid_argument("--format must be markdown or json, not '" + name + "'");
}

unsigned jobs_from(const std::string& text) {
  constexpr unsigned long kMaxJobs = 64;
  const std::invalid_argument bad("--jobs must be a whole number from 0 to 64, not '" + text + "'");
  std::size_t used = 0;
  unsigned long jobs = 0;
  try {
    jobs = std::stoul(text, &used);
  } catch (const std::logic_error&) {
    throw bad;
  }
  if (used != text.size() || text.front() == '-' || jobs > kMaxJobs) throw bad;
  return static_cast<unsigned>(jobs);
}

std::vector<RecordingInfo> select(const std::vector<RecordingInfo>& all,
                                  const std::vector<std::string>& only) {
  if (only.empty()) return all;
  std::vector<RecordingInfo> selected;
  for (const std::string& name : only) {
    const auto found = std::find_if(all.begin(), all.end(),
                                    [&](const RecordingInfo& info) { return info.name == name; });
    if (found == all.end()) throw DatasetError("--only " + name + ": not in the manifest");
    selected.push_back(*found);
  }
  return selected;
}

void write_plots(const std::string& dir, const std::vector<RecordingInfo>& recordings,
                 const EvaluationOptions& evaluation, std::ostream& err) {
  const PaperFigures paper = write_paper_figures(dir);
  const std::vector<std::string> files = write_recording_plots(recordings, evaluation, dir);
  err << "pdr-eval: wrote " << files.size() + paper.files.size() << " plots to " << dir
      << " (paper walk, seed: start-to-end " << paper.before_calibration_m
      << " m before calibration, " << paper.after_calibration_m << " m after)\n";
}

void evaluate_and_print(const CliOptions& options, std::ostream& out, std::ostream& err) {
  const std::string manifest_path = resolve_manifest_path(options);
  EvaluationOptions evaluation;
  evaluation.datasets_dir = options.datasets_dir.empty()
                                ? fs::path(manifest_path).parent_path().string()
                                : options.datasets_dir;
  evaluation.jobs = options.jobs;
  const auto listed = select(read_manifest_file(manifest_path), options.only);
  // Phones with step truth go to the hand-held evaluation; the rest as before.
  std::vector<RecordingInfo> recordings;
  std::vector<std::string> phone_names;
  for (const RecordingInfo& info : listed) {
    if (info.truth_name == "steps") phone_names.push_back(info.name);
    else recordings.push_back(info);
  }
  if (!phone_names.empty()) {
    std::vector<StepsRecordingInfo> phones;
    for (const StepsRecordingInfo& info : read_steps_manifest_file(manifest_path)) {
      if (std::find(phone_names.begin(), phone_names.end(), info.name) != phone_names.end())
        phones.push_back(info);
    }
    const std::vector<StepsResult> phone_results = evaluate_steps(phones, evaluation.datasets_dir);
    err << "pdr-eval: " << phone_results.size() << " phone recordings (steps truth)\n";
    if (options.format == OutputFormat::json) write_steps_json(out, phone_results);
    else write_steps_markdown(out, phone_results);
    if (recordings.empty()) return;
    if (options.format == OutputFormat::json) {
      err << "pdr-eval: JSON holds one kind of truth at a time: the phones were written, pass "
             "--only to run the other recordings\n";
      return;
    }
    out << '\n';
  }

  const auto start = std::chrono::steady_clock::now();
  const auto results = evaluate_all(recordings, evaluation);
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  std::size_t runs = 0;
  for (const RecordingResult& result : results) runs += result.runs.size();
  err << "pdr-eval: " << runs << " runs over " << results.size() << " recordings in "
      << elapsed.count() << " s\n";

  if (options.format == OutputFormat::json)
    write_json(out, results);
  else
    write_markdown(out, results);
  if (!options.plots_dir.empty()) write_plots(options.plots_dir, recordings, evaluation, err);
}

}  // namespace

CliOptions parse_cli(const std::vector<std::string>& args) {
  CliOptions options;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h" || arg == "--help") {
      options.help = true;
      continue;
    }
    if (i + 1 >= args.size()) throw std::invalid_argument(arg + ": unknown or missing its value");
    const std::string& value = args[++i];
    if (arg == "--datasets") options.datasets_dir = value;
    else if (arg == "--manifest") options.manifest_path = value;
    else if (arg == "--plots") options.plots_dir = value;
    else if (arg == "--only") options.only.push_back(value);
    else if (arg == "--format") options.format = format_from(value);
    else if (arg == "--jobs") options.jobs = jobs_from(value);
    else throw std::invalid_argument(arg + ": unknown option");
  }
  return options;
}

std::string resolve_manifest_path(const CliOptions& options) {
  if (!options.manifest_path.empty()) return options.manifest_path;
  if (!options.datasets_dir.empty())
    return (fs::path(options.datasets_dir) / "manifest.json").string();
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("PDR_DATASETS"); env && *env)
    candidates.push_back(fs::path(env) / "manifest.json");
  candidates.push_back(fs::path("..") / "shared" / "datasets" / "manifest.json");
  if (*PDR_DATASETS_DIR) candidates.push_back(fs::path(PDR_DATASETS_DIR) / "manifest.json");
  std::string tried;
  for (const fs::path& candidate : candidates) {
    if (fs::exists(candidate)) return candidate.string();
    tried += " " + candidate.string();
  }
  throw std::runtime_error("no manifest.json found; tried" + tried + " (use --manifest FILE)");
}

int run_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CliOptions options;
  try {
    options = parse_cli(args);
  } catch (const std::exception& e) {
    err << "pdr-eval: " << e.what() << "\n" << kUsage;
    return 2;
  }
  if (options.help) {
    out << kUsage;
    return 0;
  }
  try {
    evaluate_and_print(options, out, err);
  } catch (const std::exception& e) {
    err << "pdr-eval: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace pdr::eval
