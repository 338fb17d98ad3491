// pdr-track --plot: the SVG drawn from a simulated paper walk, read back through its scale bar,
// has the extent of the trajectory pdr-track printed, and the truth beside it.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "pdr/sim/cli.h"
#include "pdr/sim/foot_walk.h"
#include "pdr/track/track.h"
#include "svg_reading.h"

namespace {

namespace fs = std::filesystem;

using pdr::test::Extent;

// x,y columns of pdr-track's trajectory CSV.
Extent trajectory_extent_m(const std::string& csv) {
  Extent e;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string t, x, y;
    std::getline(row, t, ',');
    std::getline(row, x, ',');
    std::getline(row, y, ',');
    e.add(std::stod(x), std::stod(y));
  }
  return e;
}

// The labelled polyline's extent, converted to metres with the panel's origin and the scale
// bar's length (pixels per metre as drawn).
Extent polyline_extent_m(const std::string& svg, const std::string& label) {
  const std::optional<double> scale = pdr::test::scale_bar_px_per_m(svg);
  EXPECT_TRUE(scale);
  const double px_per_m = scale.value_or(std::nan(""));
  std::smatch origin;
  EXPECT_TRUE(std::regex_search(svg, origin, std::regex(R"re(data-origin-px="([^ ]+) ([^"]+)")re")));
  const double ox = std::stod(origin[1]);
  const double oy = std::stod(origin[2]);
  const std::string points = pdr::test::polyline_points(svg, label);
  EXPECT_FALSE(points.empty()) << "no polyline labelled " << label;
  Extent e;
  for (const pdr::test::PointPx& p : pdr::test::parse_points(points))
    e.add((p.x_px - ox) / px_per_m, (oy - p.y_px) / px_per_m);
  return e;
}

class TrackPlot : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pdr-track-plot-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  fs::path dir_;
};

TEST_F(TrackPlot, SvgExtentMatchesTheTrajectoryAndShowsTheTruth) {
  // GIVEN the paper's simulated walk (50 m out, turn, 50 m back) written as a recording
  const fs::path csv = dir_ / "paper.csv";
  {
    std::ofstream out(csv);
    pdr::sim::write_foot_walk_csv(out, pdr::sim::simulate_foot_walk());
  }
  const fs::path svg_path = dir_ / "paper.svg";
  // WHEN pdr-track replays it with --plot
  std::ostringstream out;
  std::ostringstream err;
  ASSERT_EQ(pdr::track::run({"--plot", svg_path.string(), csv.string()}, out, err), 0)
      << err.str();
  std::ifstream in(svg_path);
  const std::string svg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // THEN the estimate drawn covers the trajectory printed, to within a pixel (0.5 px rounding
  // of the drawing plus 0.5 px of point thinning)
  const Extent printed = trajectory_extent_m(out.str());
  const Extent drawn = polyline_extent_m(svg, "estimate");
  const double tolerance_m = 60.0 / 560.0;  // one pixel at this scale (about 0.1 m)
  EXPECT_NEAR(drawn.min_x, printed.min_x, tolerance_m);
  EXPECT_NEAR(drawn.max_x, printed.max_x, tolerance_m);
  EXPECT_NEAR(drawn.min_y, printed.min_y, tolerance_m);
  EXPECT_NEAR(drawn.max_y, printed.max_y, tolerance_m);
  EXPECT_GT(printed.max_x - printed.min_x, 40.0) << "the walk is about 50 m long";
  // AND the truth is drawn too, 50 m long as simulated
  const Extent truth = polyline_extent_m(svg, "truth (aligned at the start)");
  EXPECT_NEAR(std::hypot(truth.max_x - truth.min_x, truth.max_y - truth.min_y), 50.0, 1.5);
  // AND the steps are marked
  EXPECT_NE(svg.find("class=\"markers\""), std::string::npos);
}

TEST_F(TrackPlot, UnwritablePlotPathIsABadInputError) {
  const fs::path csv = dir_ / "short.csv";
  {
    pdr::sim::FootWalkSettings settings;
    settings.leg_m = 5.0;
    std::ofstream out(csv);
    pdr::sim::write_foot_walk_csv(out, pdr::sim::simulate_foot_walk(settings));
  }
  std::ostringstream out;
  std::ostringstream err;
  const std::string bad = (dir_ / "no-such-dir" / "x.svg").string();
  EXPECT_EQ(pdr::track::run({"--plot", bad, csv.string()}, out, err), pdr::track::kExitBadInput);
  EXPECT_NE(err.str().find("cannot write the SVG plot"), std::string::npos) << err.str();
}

}  // namespace
