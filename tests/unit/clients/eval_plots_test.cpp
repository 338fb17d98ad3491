// pdr-eval --plots: the paper's Figures 2-3 pair from the simulated paper walk, and a plot per
// recording; drawn extents read back through each panel's scale.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "datasets.h"
#include "pdr/eval/plots.h"
#include "svg_reading.h"

namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Horizontal span (diagonal of the extent) of the labelled polyline, metres, with the first
// panel's scale.
double drawn_span_m(const std::string& svg, const std::string& label) {
  std::smatch scale;
  EXPECT_TRUE(std::regex_search(svg, scale, std::regex(R"re(data-px-per-m="([^"]+)")re")));
  const std::string points = pdr::test::polyline_points(svg, label);
  EXPECT_FALSE(points.empty()) << label;
  if (points.empty() || scale.empty()) return std::nan("");
  const pdr::test::Extent px = pdr::test::points_extent_px(points);
  return std::hypot(px.width(), px.height()) / std::stod(scale[1]);
}

class EvalPlots : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pdr-eval-plots-test-" + std::to_string(::getpid()));
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  fs::path dir_;
};

TEST_F(EvalPlots, PaperFiguresShowTheCorrectionShrinkingTheError) {
  // GIVEN the simulated paper walk, WHEN the figures are written
  const pdr::eval::PaperFigures figures = pdr::eval::write_paper_figures(dir_.string());
  // THEN there are three files and calibration cuts the start-to-end error several times, as
  // in the paper (8.05 m before, 1.28 m after)
  ASSERT_EQ(figures.files.size(), 3u);
  for (const std::string& file : figures.files) EXPECT_TRUE(fs::exists(file)) << file;
  EXPECT_GT(figures.before_calibration_m, 4.0);
  EXPECT_LT(figures.after_calibration_m, 2.0);
  EXPECT_GT(figures.before_calibration_m, 3.0 * figures.after_calibration_m);
  // AND Fig. 2 draws the 50-m truth to scale beside the estimate
  const std::string fig2 = read_text(dir_ / "fig2-before-calibration.svg");
  EXPECT_NEAR(drawn_span_m(fig2, "truth (50 m out and back)"), 50.0, 0.5);
  EXPECT_NE(fig2.find("data-label=\"seed, calibration off\""), std::string::npos);
  // AND the pair holds both panels
  const std::string pair = read_text(dir_ / "fig2-3-calibration.svg");
  EXPECT_NE(pair.find("seed, calibration off"), std::string::npos);
  EXPECT_NE(pair.find("seed, calibration on"), std::string::npos);
}

TEST_F(EvalPlots, OnePlotPerRecordingWithItsTruth) {
  PDR_REQUIRE_DATASETS();
  // GIVEN one recording of each truth kind
  const auto all = pdr::eval::read_manifest_file(pdr::test::dataset("manifest.json"));
  std::vector<pdr::eval::RecordingInfo> chosen;
  for (const auto& info : all) {
    if (info.name == "openshoe-loop-02" || info.name == "walk-31" ||
        info.name == "vicon-2017-11-22-11-22-03")
      chosen.push_back(info);
  }
  ASSERT_EQ(chosen.size(), 3u);
  pdr::eval::EvaluationOptions options;
  options.datasets_dir = pdr::test::datasets_dir().string();
  // WHEN the plots are written
  const auto files = pdr::eval::write_recording_plots(chosen, options, dir_.string());
  // THEN each has its truth series and an estimate of a plausible size
  ASSERT_EQ(files.size(), 3u);
  const std::string loop = read_text(dir_ / "openshoe-loop-02.svg");
  EXPECT_NE(loop.find("truth: end = start"), std::string::npos);
  EXPECT_GT(drawn_span_m(loop, "estimate (ekf, calibration on)"), 5.0);
  const std::string walk = read_text(dir_ / "walk-31.svg");
  EXPECT_GT(drawn_span_m(walk, "truth (footprints)"), 1.0);
  const std::string vicon = read_text(dir_ / "vicon-2017-11-22-11-22-03.svg");
  const double truth_span_m = drawn_span_m(vicon, "truth (motion capture)");
  EXPECT_GT(truth_span_m, 0.5);
  EXPECT_LT(truth_span_m, 6.0) << "a 3 x 3 m capture area";
}

}  // namespace
