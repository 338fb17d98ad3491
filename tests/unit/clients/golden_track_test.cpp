// Golden output: pdr-track's trajectory of a real recording (xio-short-walk, 400 Hz, ekf with
// calibration, and seed) against rows committed in tests/data/golden/. Any change to the
// estimator's numbers shows up here first; when the change is intended, regenerate with
//   PDR_UPDATE_GOLDEN=1 build/dev/tests/pdr_unit_tests --gtest_filter='GoldenTrack.*'
// and review the diff of the golden files (and the accuracy table) in the same commit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "datasets.h"
#include "pdr/track/track.h"

namespace {

namespace fs = std::filesystem;

// Every 100th row (and the last) is kept: 0.25 s apart, small enough to review in a diff.
constexpr std::size_t kKeepEvery = 100;
// Same compiler and flags give bit-identical numbers; the margin only absorbs printing.
constexpr double kTolerance = 1e-9;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<double> fields_of(const std::string& row) {
  std::vector<double> fields;
  std::istringstream in(row);
  for (std::string field; std::getline(in, field, ',');) fields.push_back(std::stod(field));
  return fields;
}

// The header, then the kept rows of the trajectory.
std::vector<std::string> sampled(const std::vector<std::string>& csv) {
  std::vector<std::string> kept{csv.front()};
  for (std::size_t i = 1; i < csv.size(); ++i) {
    if ((i - 1) % kKeepEvery == 0 || i + 1 == csv.size()) kept.push_back(csv[i]);
  }
  return kept;
}

void check_against_golden(const std::vector<std::string>& args, const std::string& golden_name) {
  PDR_REQUIRE_DATASETS();
  std::ostringstream out;
  std::ostringstream err;
  ASSERT_EQ(pdr::track::run(args, out, err), pdr::track::kExitOk) << err.str();
  const std::vector<std::string> actual = sampled(lines_of(out.str()));
  const fs::path golden = fs::path(PDR_TEST_DATA_DIR) / "golden" / golden_name;

  if (std::getenv("PDR_UPDATE_GOLDEN")) {
    fs::create_directories(golden.parent_path());
    std::ofstream file(golden);
    for (const std::string& line : actual) file << line << '\n';
    ASSERT_TRUE(file.flush()) << "cannot write " << golden;
    GTEST_SKIP() << "wrote " << golden;
  }
  std::ifstream file(golden);
  ASSERT_TRUE(file) << "missing " << golden << " (PDR_UPDATE_GOLDEN=1 writes it)";
  std::stringstream text;
  text << file.rdbuf();
  const std::vector<std::string> expected = lines_of(text.str());

  ASSERT_EQ(actual.size(), expected.size()) << "row count differs";
  EXPECT_EQ(actual.front(), expected.front()) << "header differs";
  for (std::size_t row = 1; row < expected.size(); ++row) {
    const std::vector<double> want = fields_of(expected[row]);
    const std::vector<double> got = fields_of(actual[row]);
    ASSERT_EQ(got.size(), want.size()) << "row " << row;
    for (std::size_t col = 0; col < want.size(); ++col) {
      ASSERT_NEAR(got[col], want[col], kTolerance)
          << "row " << row << " column " << col << "\n  golden: " << expected[row]
          << "\n  actual: " << actual[row];
    }
  }
}

TEST(GoldenTrack, EkfOnARealRecordingMatchesTheCommittedTrajectory) {
  check_against_golden({pdr::test::dataset("xio-short-walk.csv")}, "xio-short-walk.ekf.csv");
}

TEST(GoldenTrack, SeedOnARealRecordingMatchesTheCommittedTrajectory) {
  check_against_golden({"--mode", "seed", pdr::test::dataset("xio-short-walk.csv")},
                       "xio-short-walk.seed.csv");
}

TEST(GoldenTrack, ResampledTo100HzMatchesTheCommittedTrajectory) {
  check_against_golden({"--resample", "100", pdr::test::dataset("xio-short-walk.csv")},
                       "xio-short-walk.ekf-100hz.csv");
}

}  // namespace
