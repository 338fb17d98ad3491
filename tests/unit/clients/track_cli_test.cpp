// pdr-track: option parsing in-process, and the real executable on shared and malformed files.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "datasets.h"
#include "pdr/track/track.h"

namespace {

namespace fs = std::filesystem;
using pdr::track::parse_track_options;
using pdr::track::UsageError;

struct Result {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::size_t count_lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

std::string first_data_row(const std::string& csv) {
  const std::size_t start = csv.find('\n') + 1;
  return csv.substr(start, csv.find('\n', start) - start);
}

// Runs the real executable with stdout and stderr captured in a private temporary folder.
class PdrTrackExe : public ::testing::Test {
 protected:
  void SetUp() override {
#ifndef PDR_TRACK_EXE
    GTEST_SKIP() << "pdr-track executable not built";
#endif
    dir_ = fs::temp_directory_path() / ("pdr-track-cli-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }

  Result run(const std::vector<std::string>& args) const {
    std::string command;
#ifdef PDR_TRACK_EXE
    command = quoted(PDR_TRACK_EXE);
#endif
    for (const std::string& arg : args) command += " " + quoted(arg);
    command += " >" + quoted((dir_ / "out").string()) + " 2>" + quoted((dir_ / "err").string());
    Result result;
    const int status = std::system(command.c_str());
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.out = read_text(dir_ / "out");
    result.err = read_text(dir_ / "err");
    return result;
  }

  std::string write_file(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return (dir_ / name).string();
  }

  static std::string fixture(const std::string& name) {
    return std::string(PDR_TEST_DATA_DIR) + "/" + name;
  }

  fs::path dir_;
};

// --- the executable on a real recording -------------------------------------------------------

TEST_F(PdrTrackExe, TracksASharedRecordingOneRowPerSample) {
  PDR_REQUIRE_DATASETS();
  // GIVEN openshoe-loop-02 (16420 samples per manifest.json)
  // WHEN pdr-track replays it with the defaults
  const Result r = run({pdr::test::dataset("openshoe-loop-02.csv")});
  // THEN it succeeds with a trajectory row per sample, starting at the origin
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("t,x,y,z,", 0), 0u) << r.out.substr(0, 80);
  EXPECT_EQ(count_lines(r.out), 16420u + 1) << "rows plus the header";
  EXPECT_EQ(first_data_row(r.out).rfind("0,0,0,0,", 0), 0u) << first_data_row(r.out);
  // AND the one-line summary ends with the step count and distance
  static const std::regex kSummaryTail(R"(steps=\d+ distance_m=\d+\.\d+\n$)");
  EXPECT_TRUE(std::regex_search(r.err, kSummaryTail)) << r.err;
  EXPECT_EQ(count_lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("samples=16420 "), std::string::npos) << r.err;
}

TEST_F(PdrTrackExe, ExecutableMatchesInProcessRunByteForByte) {
  PDR_REQUIRE_DATASETS();
  const std::vector<std::string> args = {"--mode", "seed", "--calibration", "off",
                                         pdr::test::dataset("openshoe-loop-02.csv")};
  const Result exe = run(args);
  std::ostringstream out;
  std::ostringstream err;
  const int code = pdr::track::run(args, out, err);
  EXPECT_EQ(code, exe.exit_code) << err.str();
  EXPECT_TRUE(out.str() == exe.out) << "stdout differs: " << out.str().size() << " vs "
                                    << exe.out.size() << " bytes";
  EXPECT_EQ(err.str(), exe.err);
  EXPECT_NE(err.str().find("mode=seed calibration=disabled"), std::string::npos) << err.str();
}

TEST_F(PdrTrackExe, ResampleFeedsTheBlockAveragedSamples) {
  PDR_REQUIRE_DATASETS();
  // GIVEN a 250 Hz recording WHEN block-averaged to 100 Hz first
  const Result r = run({"--resample", "100", pdr::test::dataset("openshoe-loop-02.csv")});
  // THEN about 100 rows per second of recording (65.7 s) and the summary says the new rate
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::size_t rows = count_lines(r.out) - 1;
  EXPECT_NEAR(static_cast<double>(rows), 6575.0, 30.0) << r.err;
  EXPECT_NE(r.err.find("rate_hz=100."), std::string::npos) << r.err;
}

TEST_F(PdrTrackExe, PedometerLogCountsStepsAndStepScaleScalesTheDistance) {
  PDR_REQUIRE_DATASETS();
  const std::string log = pdr::test::dataset("phone-pedometer/iPhoneShort1.log");
  if (!fs::exists(log)) GTEST_SKIP() << log << " not found";
  // GIVEN the iPhone recording (32 counted steps) WHEN replayed hand-held, as is and x1.1
  const Result plain = run({"--placement", "handheld", "--format", "pedometer-log", log});
  const Result scaled =
      run({"--placement", "handheld", "--format", "pedometer-log", "--step-scale", "1.1", log});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  ASSERT_EQ(scaled.exit_code, 0) << scaled.err;
  // THEN the summary shows the truth and the steps; the scale multiplies only the distance
  static const std::regex kTail(
      R"(truth_steps=32 truth_distance_m=29\.76 steps=(\d+) distance_m=(\d+\.\d+)\n$)");
  std::smatch a;
  std::smatch b;
  ASSERT_TRUE(std::regex_search(plain.err, a, kTail)) << plain.err;
  ASSERT_TRUE(std::regex_search(scaled.err, b, kTail)) << scaled.err;
  EXPECT_EQ(a[1].str(), b[1].str());
  EXPECT_NEAR(std::stod(b[2].str()), 1.1 * std::stod(a[2].str()), 0.02) << plain.err << scaled.err;
  EXPECT_NE(plain.err.find("mode=handheld"), std::string::npos) << plain.err;
}

// --- the executable on malformed files --------------------------------------------------------

struct MalformedCase {
  std::string fixture;
  std::string expected_message;
};

TEST_F(PdrTrackExe, MalformedFilesFailWithExitOneAndNameTheProblem) {
  const std::vector<MalformedCase> cases = {
      {"recording_nan.csv", "line 3: NaN or infinity in column ax"},
      {"recording_missing_column.csv", "line 1: missing column gy"},
      {"recording_wrong_field_count.csv", "line 3: wrong number of fields: 5"},
      {"recording_time_backwards.csv", "line 4: time goes backwards"},
      {"recording_header_only.csv", "no samples"},
      {"does-not-exist.csv", "cannot open"},
  };
  for (const MalformedCase& c : cases) {
    const Result r = run({fixture(c.fixture)});
    EXPECT_EQ(r.exit_code, 1) << c.fixture << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected_message), std::string::npos) << c.fixture << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.fixture << " wrote " << r.out.size() << " bytes to stdout";
  }
}

TEST_F(PdrTrackExe, EmptyFileFailsWithExitOne) {
  const Result r = run({write_file("empty.csv", "")});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("empty file"), std::string::npos) << r.err;
}

TEST_F(PdrTrackExe, BadOptionsExitTwoWithAHint) {
  const Result r = run({"--mode", "kalman", fixture("recording_nan.csv")});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--mode: expected ekf or seed, got 'kalman'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--help"), std::string::npos) << r.err;
}

TEST_F(PdrTrackExe, HelpPrintsUsageAndSucceeds) {
  const Result r = run({"--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("Usage: pdr-track [OPTIONS] FILE.csv", 0), 0u) << r.out;
}

// --- option parsing in-process ----------------------------------------------------------------

TEST(TrackOptions, DefaultsAreEkfCalibratedFootCsv) {
  const pdr::track::TrackOptions o = parse_track_options({"walk.csv"});
  EXPECT_EQ(o.mode, pdr::Mode::ekf);
  EXPECT_TRUE(o.calibration);
  EXPECT_FALSE(o.resample_hz.has_value());
  EXPECT_EQ(o.placement, pdr::track::Placement::foot);
  EXPECT_EQ(o.format, pdr::track::InputFormat::csv);
  EXPECT_EQ(o.input_path, "walk.csv");
  EXPECT_TRUE(pdr::track::estimator_settings(o).calibration.enabled);
}

TEST(TrackOptions, AcceptsSpaceAndEqualsForms) {
  const pdr::track::TrackOptions o =
      parse_track_options({"--mode=seed", "--calibration", "off", "--resample=100", "x.csv"});
  EXPECT_EQ(o.mode, pdr::Mode::seed);
  EXPECT_FALSE(o.calibration);
  ASSERT_TRUE(o.resample_hz.has_value());
  EXPECT_EQ(*o.resample_hz, 100.0);
  EXPECT_EQ(pdr::track::estimator_settings(o).mode, pdr::Mode::seed);
  EXPECT_FALSE(pdr::track::estimator_settings(o).calibration.enabled);
}

TEST(TrackOptions, StepScaleReachesTheHandheldStepLength) {
  // GIVEN a per-user factor on the command line
  const pdr::track::TrackOptions o =
      parse_track_options({"--placement", "handheld", "--step-scale=1.08", "x.log"});
  // THEN the estimator settings carry it as the device scale of the step length
  EXPECT_EQ(o.step_scale, 1.08);
  EXPECT_EQ(pdr::track::estimator_settings(o).handheld.length.device_scale, 1.08);
  const pdr::EstimatorSettings plain = pdr::track::estimator_settings(parse_track_options({"x.log"}));
  EXPECT_EQ(plain.handheld.length.device_scale, 1.0);
}

TEST(TrackOptions, DoubleDashEndsOptions) {
  EXPECT_EQ(parse_track_options({"--", "--odd-name.csv"}).input_path, "--odd-name.csv");
}

TEST(TrackOptions, RejectsBadCommandLines) {
  const std::vector<std::vector<std::string>> bad = {
      {},  {"--mode", "x", "a.csv"}, {"--calibration", "yes", "a.csv"}, {"--resample", "0", "a.csv"},
      {"--resample", "-5", "a.csv"}, {"--resample", "fast", "a.csv"}, {"--resample", "inf", "a.csv"},
      {"--unknown", "a.csv"}, {"a.csv", "b.csv"}, {"a.csv", "--mode"}, {"--placement", "hand", "a.csv"},
      {"--format", "json", "a.csv"}, {"--step-scale", "0", "a.csv"},
      {"--step-scale", "-1", "a.csv"}, {"--step-scale", "tall", "a.csv"}};
  for (const auto& args : bad) {
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_THROW(parse_track_options(args), UsageError) << "args: " << joined;
    std::ostringstream out;
    std::ostringstream err;
    EXPECT_EQ(pdr::track::run(args, out, err), pdr::track::kExitUsage) << joined << err.str();
    EXPECT_FALSE(err.str().empty()) << joined;
  }
}

}  // namespace
