// What pdr-sim does with either walk once simulated: the CSV to --output or the given stream,
// then the one-line summary on the error stream.
#pragma once

#include <cstdio>
#include <functional>
#include <ostream>
#include <string>

#include "pdr/core/types.h"

namespace pdr::sim {

/// "pdr-sim: <label>N samples, D s at R Hz, S steps, path P m, truth end (x, y, z) m" for a
/// FootWalk or a HandheldWalk; `label` is "" or e.g. "handheld, ".
template <typename Walk>
std::string walk_summary_line(const char* label, const Walk& walk, double rate_hz) {
  const Vec3& end = walk.p_nav_m.back();
  char line[256];
  std::snprintf(line, sizeof line,
                "pdr-sim: %s%zu samples, %.2f s at %g Hz, %u steps, path %.2f m, "
                "truth end (%.3f, %.3f, %.3f) m",
                label, walk.samples.size(), walk.duration_s, rate_hz, walk.step_count,
                walk.path_length_m, end.x, end.y, end.z);
  return line;
}

/// Writes the CSV with `write_csv` to `output_path` (`out` when empty), then `summary` and a
/// newline to `err`. Returns the exit status: 0, or 1 when the CSV could not be written.
int write_walk_output(const std::string& output_path, std::ostream& out, std::ostream& err,
                      const std::function<void(std::ostream&)>& write_csv,
                      const std::string& summary);

}  // namespace pdr::sim
