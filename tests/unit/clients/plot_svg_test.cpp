// pdr::plot: the SVG is parsed back and the drawn extent, read through the scale bar as a
// person would read it, is compared with the trajectory's extent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "pdr/plot/svg_plot.h"
#include "svg_reading.h"

namespace {

using pdr::plot::Figure;
using pdr::plot::Panel;
using pdr::plot::PointM;
using pdr::plot::Series;

using pdr::test::Extent;

std::vector<std::string> all_matches(const std::string& text, const std::regex& pattern) {
  std::vector<std::string> found;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), pattern);
       it != std::sregex_iterator(); ++it) {
    found.push_back((*it)[1].str());
  }
  return found;
}

// Pixel extent of every polyline's points.
std::vector<Extent> polyline_extents_px(const std::string& svg) {
  std::vector<Extent> extents;
  for (const std::string& points : pdr::test::all_polyline_points(svg))
    extents.push_back(pdr::test::points_extent_px(points));
  return extents;
}

// Pixels per metre as the scale bar shows it: its drawn length over its label in metres.
double scale_bar_px_per_m(const std::string& svg) {
  const std::optional<double> px_per_m = pdr::test::scale_bar_px_per_m(svg);
  EXPECT_TRUE(px_per_m) << "no scale bar";
  return px_per_m.value_or(std::nan(""));
}

std::vector<PointM> l_shaped_walk() {
  std::vector<PointM> path;
  for (int i = 0; i <= 500; ++i) path.push_back({0.1 * i, 0.0});        // 50 m east
  for (int i = 1; i <= 200; ++i) path.push_back({50.0, 0.1 * i});       // 20 m north
  return path;
}

TEST(PlotSvg, DrawnExtentMatchesTheTrajectoryThroughTheScaleBar) {
  // GIVEN an L-shaped 50 m x 20 m walk
  Figure figure;
  figure.title = "test";
  figure.panels.push_back(Panel{"walk", {Series{"estimate", l_shaped_walk(), {}}}, {}, {}});
  // WHEN it is drawn
  const std::string svg = pdr::plot::render_svg(figure);
  // THEN the polyline measured with the scale bar is 50 m wide and 20 m tall (to 1 px)
  const std::vector<Extent> px = polyline_extents_px(svg);
  ASSERT_EQ(px.size(), 1u);
  const double s = scale_bar_px_per_m(svg);
  EXPECT_NEAR(px[0].width() / s, 50.0, 1.0 / s);
  EXPECT_NEAR(px[0].height() / s, 20.0, 1.0 / s);
  // AND it fills the panel's width (560 px by default) less the padding, not a corner of it
  EXPECT_GT(px[0].width(), 0.8 * figure.settings.panel_width_px) << "px/m " << s;
}

TEST(PlotSvg, NorthIsUpAndEastIsRight) {
  // GIVEN the same walk: its end (50, 20) is right of and above its start (0, 0)
  Figure figure;
  figure.panels.push_back(Panel{"walk", {Series{"estimate", l_shaped_walk(), {}}}, {}, {}});
  const std::string svg = pdr::plot::render_svg(figure);
  std::smatch start;
  std::smatch end;
  ASSERT_TRUE(std::regex_search(svg, start, std::regex(R"re(class="start" cx="([^"]+)" cy="([^"]+)")re")));
  ASSERT_TRUE(std::regex_search(svg, end, std::regex(R"re(class="end" x="([^"]+)" y="([^"]+)")re")));
  // THEN the end mark is to the right and higher on the page (smaller pixel y)
  EXPECT_GT(std::stod(end[1]) + 5.0, std::stod(start[1]) + 100.0);
  EXPECT_LT(std::stod(end[2]) + 5.0, std::stod(start[2]) - 100.0);
}

TEST(PlotSvg, EqualScaleOnBothAxesForATallPath) {
  // GIVEN a 3 m wide, 30 m tall rectangle outline
  const std::vector<PointM> path = {{0, 0}, {3, 0}, {3, 30}, {0, 30}, {0, 0}};
  Figure figure;
  figure.panels.push_back(Panel{"tall", {Series{"estimate", path, {}}}, {}, {}});
  const std::string svg = pdr::plot::render_svg(figure);
  const Extent px = polyline_extents_px(svg).at(0);
  // THEN its drawn aspect ratio is 1:10 and its height is 30 m on the scale bar
  EXPECT_NEAR(px.height() / px.width(), 10.0, 0.05);
  EXPECT_NEAR(px.height() / scale_bar_px_per_m(svg), 30.0, 0.05);
}

TEST(PlotSvg, TwoPanelsEachToTheirOwnScale) {
  // GIVEN a 100 m path and a 10 m path in two panels (a before/after pair)
  Figure figure;
  figure.panels.push_back(Panel{"a", {Series{"a", {{0, 0}, {100, 0}}, {}}}, {}, {}});
  figure.panels.push_back(Panel{"b", {Series{"b", {{0, 0}, {10, 0}}, {}}}, {}, {}});
  const std::string svg = pdr::plot::render_svg(figure);
  const std::vector<Extent> px = polyline_extents_px(svg);
  ASSERT_EQ(px.size(), 2u);
  const std::vector<std::string> scales =
      all_matches(svg, std::regex(R"re(class="panel" data-px-per-m="([^"]+)")re"));
  ASSERT_EQ(scales.size(), 2u);
  EXPECT_NEAR(px[0].width() / std::stod(scales[0]), 100.0, 0.05);
  EXPECT_NEAR(px[1].width() / std::stod(scales[1]), 10.0, 0.05);
  // AND the second panel is drawn to the right of the first
  EXPECT_GT(px[1].min_x, px[0].max_x);
}

TEST(PlotSvg, NonFinitePointsAndEmptyInputDoNotBreakTheDocument) {
  Figure figure;
  figure.title = "a <b> & \"c\"";
  const double nan = std::nan("");
  figure.panels.push_back(Panel{"p", {Series{"x", {{0, 0}, {nan, 1}, {4, 0}}, {}}}, {}, {}});
  figure.panels.push_back(Panel{"empty", {Series{"none", {}, {}}}, 1.0, {}});
  const std::string svg = pdr::plot::render_svg(figure);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_NE(svg.find("a &lt;b&gt; &amp; &quot;c&quot;"), std::string::npos);
  EXPECT_NE(svg.find("class=\"north-arrow\""), std::string::npos);
  EXPECT_NEAR(polyline_extents_px(svg).at(0).width() / scale_bar_px_per_m(svg), 4.0, 0.05);
  EXPECT_NE(svg.rfind("</svg>"), std::string::npos);
}

TEST(PlotSvg, GridStepIsRound) {
  // GIVEN a 73 m walk, WHEN drawn, THEN the scale bar is a 1, 2 or 5 times 10^k metres
  Figure figure;
  figure.panels.push_back(Panel{"p", {Series{"x", {{0, 0}, {73, 0}}, {}}}, {}, {}});
  const std::string svg = pdr::plot::render_svg(figure);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex(R"re(data-length-m="([^"]+)")re")));
  const double step = std::stod(m[1]);
  const double mantissa = step / std::pow(10.0, std::floor(std::log10(step)));
  EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
              std::abs(mantissa - 5) < 1e-9)
      << step;
  EXPECT_GE(73.0 / step, 3.0);
  EXPECT_LE(73.0 / step, 20.0);
}

}  // namespace
