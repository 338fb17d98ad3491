// The --placement handheld branch of pdr-sim: simulate, write the CSV, print the summary.
#include <ostream>
#include <stdexcept>

#include "pdr/proto/recording_csv.h"
#include "pdr/sim/cli.h"
#include "walk_output.h"

namespace pdr::sim {

void write_handheld_walk_csv(std::ostream& out, const HandheldWalk& walk) {
  proto::Recording recording;
  recording.samples = walk.samples;
  recording.truth_p_m = walk.p_nav_m;
  if (!walk.samples.empty() && walk.samples.front().has_mag) {
    recording.mag_uT.reserve(walk.samples.size());
    for (const ImuSample& s : walk.samples) recording.mag_uT.push_back(s.mag_uT);
  }
  proto::write_recording_csv(out, recording);
}

std::string handheld_summary_line(const HandheldWalk& walk, double rate_hz) {
  return walk_summary_line("handheld, ", walk, rate_hz);
}

int run_handheld_sim(const SimCliOptions& options, std::ostream& out, std::ostream& err) {
  HandheldWalk walk;
  try {
    walk = simulate_handheld_walk(options.handheld);
  } catch (const std::invalid_argument& e) {
    err << "pdr-sim: " << e.what() << " (see --help)\n";
    return 2;
  }
  const auto write_csv = [&walk](std::ostream& sink) { write_handheld_walk_csv(sink, walk); };
  return write_walk_output(options.output_path, out, err, write_csv,
                           handheld_summary_line(walk, options.handheld.rate_hz));
}

}  // namespace pdr::sim
