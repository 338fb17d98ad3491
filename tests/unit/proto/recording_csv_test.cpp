// pdr::proto recording and trajectory CSV: parsing rules, malformed input, exact round trip,
// block-average resampling.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "datasets.h"
#include "pdr/proto/recording_csv.h"

namespace {

using pdr::ImuSample;
using pdr::Vec3;
using pdr::proto::parse_recording_csv;
using pdr::proto::Recording;
using pdr::proto::RecordingError;

// Bit-exact comparison: the writer promises read(write(x)) == x, not "close".
bool same(const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

::testing::AssertionResult same_recording(const Recording& a, const Recording& b) {
  if (a.samples.size() != b.samples.size() || a.mag_uT.size() != b.mag_uT.size() ||
      a.truth_p_m.size() != b.truth_p_m.size()) {
    return ::testing::AssertionFailure() << "sizes differ: " << a.samples.size() << " vs "
                                         << b.samples.size() << " samples";
  }
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const ImuSample& x = a.samples[i];
    const ImuSample& y = b.samples[i];
    const bool mag_ok = a.mag_uT.empty() || same(a.mag_uT[i], b.mag_uT[i]);
    const bool truth_ok = a.truth_p_m.empty() || same(a.truth_p_m[i], b.truth_p_m[i]);
    if (x.t_us != y.t_us || !same(x.accel_mps2, y.accel_mps2) || !same(x.gyro_radps, y.gyro_radps) ||
        !mag_ok || !truth_ok) {
      return ::testing::AssertionFailure() << "sample " << i << " differs (t_us " << x.t_us
                                           << " vs " << y.t_us << ")";
    }
  }
  return ::testing::AssertionSuccess();
}

Recording round_trip(const Recording& recording) {
  std::stringstream text;
  pdr::proto::write_recording_csv(text, recording);
  return pdr::proto::read_recording_csv(text);
}

// Parses text expected to be malformed; returns the error message ("" if it parsed).
std::string error_of(const std::string& text) {
  try {
    const Recording r = parse_recording_csv(text);
    ADD_FAILURE() << "parsed " << r.samples.size() << " samples from malformed input:\n" << text;
  } catch (const RecordingError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kHeader = "t,ax,ay,az,gx,gy,gz\n";

// --- accepted input -------------------------------------------------------------------------

TEST(RecordingCsv, ParsesSecondsToRoundedMicrosecondsAndValuesInColumnOrder) {
  // GIVEN a header with the gyro before the accelerometer
  const std::string text = "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.004,0.5,-0.25,1e-3,9.81,0,-1\n";
  // WHEN it is parsed
  const Recording r = parse_recording_csv(text);
  // THEN values land in the named fields and time is in whole microseconds
  ASSERT_EQ(r.samples.size(), 2u);
  EXPECT_EQ(r.samples[1].t_us, 4000);
  EXPECT_TRUE(same(r.samples[0].gyro_radps, {1, 2, 3}));
  EXPECT_TRUE(same(r.samples[0].accel_mps2, {4, 5, 6}));
  EXPECT_TRUE(same(r.samples[1].gyro_radps, {0.5, -0.25, 1e-3}));
  EXPECT_TRUE(r.mag_uT.empty());
  EXPECT_TRUE(r.truth_p_m.empty());
}

TEST(RecordingCsv, ReadsOptionalMagnetometerAndTruthColumns) {
  const std::string text = "t,ax,ay,az,gx,gy,gz,px,py,pz,mx,my,mz\n0,0,0,9.8,0,0,0,1,2,3,40,5,-30\n";
  const Recording r = parse_recording_csv(text);
  ASSERT_EQ(r.mag_uT.size(), 1u);
  ASSERT_EQ(r.truth_p_m.size(), 1u);
  EXPECT_TRUE(same(r.mag_uT[0], {40, 5, -30}));
  EXPECT_TRUE(same(r.truth_p_m[0], {1, 2, 3}));
  // The reading also travels with its sample (what the estimator and the stream encoders take)
  EXPECT_TRUE(r.samples[0].has_mag);
  EXPECT_TRUE(same(r.samples[0].mag_uT, {40, 5, -30}));
  EXPECT_FALSE(parse_recording_csv("t,ax,ay,az,gx,gy,gz\n0,0,0,9.8,0,0,0\n").samples[0].has_mag);
}

TEST(RecordingCsv, AcceptsEqualConsecutiveTimestamps) {
  // GIVEN two samples sharing a timestamp (xio recordings have ~1% of these)
  const std::string text = std::string(kHeader) + "0.1,0,0,9.8,0,0,0\n0.1,0,0,9.8,0,0,0\n";
  const Recording r = parse_recording_csv(text);
  ASSERT_EQ(r.samples.size(), 2u);
  EXPECT_EQ(r.samples[0].t_us, r.samples[1].t_us);
}

TEST(RecordingCsv, AcceptsCrlfLineEndings) {
  const Recording r = parse_recording_csv("t,ax,ay,az,gx,gy,gz\r\n0,1,2,3,4,5,6\r\n1,1,2,3,4,5,7\r\n");
  ASSERT_EQ(r.samples.size(), 2u);
  EXPECT_EQ(r.samples[1].gyro_radps.z, 7.0) << "the \\r must not stick to the last field";
}

TEST(RecordingCsv, AcceptsAMissingFinalNewline) {
  const Recording r = parse_recording_csv(std::string(kHeader) + "0,1,2,3,4,5,6\n1,1,2,3,4,5,6");
  EXPECT_EQ(r.samples.size(), 2u);
}

TEST(RecordingCsv, AcceptsTrailingBlankLines) {
  const Recording r = parse_recording_csv(std::string(kHeader) + "0,1,2,3,4,5,6\n\n\r\n");
  EXPECT_EQ(r.samples.size(), 1u);
}

// --- malformed input: each names the line and the problem -----------------------------------

TEST(RecordingCsvErrors, EmptyFile) {
  EXPECT_NE(error_of("").find("line 1: empty file"), std::string::npos) << error_of("");
  EXPECT_NE(error_of(" \n\r\n").find("empty file"), std::string::npos) << error_of(" \n\r\n");
}

TEST(RecordingCsvErrors, HeaderOnly) {
  const std::string message = error_of(kHeader);
  EXPECT_NE(message.find("line 2: no samples"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, MissingColumn) {
  const std::string message = error_of("t,ax,ay,az,gx,gz\n0,1,2,3,4,5\n");
  EXPECT_NE(message.find("line 1: missing column gy"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, HeaderNotStartingWithTime) {
  const std::string message = error_of("ax,ay,az,gx,gy,gz,t\n1,2,3,4,5,6,0\n");
  EXPECT_NE(message.find("line 1: header must start with column t"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, IncompleteOptionalGroup) {
  const std::string message = error_of("t,ax,ay,az,gx,gy,gz,mx,mz\n0,1,2,3,4,5,6,7,8\n");
  EXPECT_NE(message.find("line 1: missing column my"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, DuplicateColumn) {
  const std::string message = error_of("t,ax,ay,az,gx,gy,gz,ax\n0,1,2,3,4,5,6,7\n");
  EXPECT_NE(message.find("line 1: duplicate column ax"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, TooFewFields) {
  const std::string message = error_of(std::string(kHeader) + "0,1,2,3,4,5,6\n1,1,2,3,4,5\n");
  EXPECT_NE(message.find("line 3: wrong number of fields: 6, the header has 7"), std::string::npos)
      << message;
}

TEST(RecordingCsvErrors, TooManyFields) {
  const std::string message = error_of(std::string(kHeader) + "0,1,2,3,4,5,6,7\n");
  EXPECT_NE(message.find("line 2: wrong number of fields: 8"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, NonNumber) {
  const std::string message = error_of(std::string(kHeader) + "0,1,2,3,4,abc,6\n");
  EXPECT_NE(message.find("line 2: not a number in column gy: \"abc\""), std::string::npos) << message;
}

TEST(RecordingCsvErrors, NumberWithTrailingGarbage) {
  const std::string message = error_of(std::string(kHeader) + "0,1,2,3.5x,4,5,6\n");
  EXPECT_NE(message.find("line 2: not a number in column az"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, EmptyField) {
  const std::string message = error_of(std::string(kHeader) + "0,1,,3,4,5,6\n");
  EXPECT_NE(message.find("line 2: empty field in column ay"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, NaN) {
  const std::string message = error_of(std::string(kHeader) + "0,1,2,3,4,5,6\n1,nan,2,3,4,5,6\n");
  EXPECT_NE(message.find("line 3: NaN or infinity in column ax"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, Infinity) {
  const std::string message = error_of(std::string(kHeader) + "0,1,2,3,4,5,-inf\n");
  EXPECT_NE(message.find("line 2: NaN or infinity in column gz"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, OverflowingNumber) {
  const std::string message = error_of(std::string(kHeader) + "0,1e400,2,3,4,5,6\n");
  EXPECT_NE(message.find("line 2: number out of range in column ax"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, TimeGoingBackwards) {
  const std::string message =
      error_of(std::string(kHeader) + "0,1,2,3,4,5,6\n0.5,1,2,3,4,5,6\n0.25,1,2,3,4,5,6\n");
  EXPECT_NE(message.find("line 4: time goes backwards: t=0.25 s after t=0.5 s"), std::string::npos)
      << message;
}

TEST(RecordingCsvErrors, BlankLineInsideTheData) {
  const std::string message = error_of(std::string(kHeader) + "0,1,2,3,4,5,6\n\n1,1,2,3,4,5,6\n");
  EXPECT_NE(message.find("line 3: empty line"), std::string::npos) << message;
}

TEST(RecordingCsvErrors, FileErrorsNameThePath) {
  const std::string path = std::string(PDR_TEST_DATA_DIR) + "/recording_nan.csv";
  try {
    pdr::proto::read_recording_csv_file(path);
    FAIL() << "no error for " << path;
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": line 3: NaN"), std::string::npos) << e.what();
  }
  EXPECT_THROW(pdr::proto::read_recording_csv_file(path + ".absent"), RecordingError);
}

// --- writer ---------------------------------------------------------------------------------

TEST(RecordingCsvWriter, RoundTripIsBitExact) {
  // GIVEN values with no short decimal form, extremes, negative zero and repeated times
  Recording r;
  const double third = 1.0 / 3.0;
  r.samples = {{0, {third, -0.0, 1e-300}, {0.1, 0.2, 0.30000000000000004}},
               {2'500, {9.80665, -2.5e10, std::numeric_limits<double>::denorm_min()}, {1, 2, 3}},
               {2'500, {std::nextafter(1.0, 2.0), 0, 0}, {-1e-9, 7, 8}},
               {123'456'789'012, {1, 1, 1}, {std::numeric_limits<double>::max(), 0, 0}}};
  r.mag_uT = {{40.125, 1, 2}, {third, 0, 0}, {0, 0, 0}, {-1, -2, -3}};
  r.truth_p_m = {{0, 0, 0}, {0.001, 0.002, 0.003}, {third, third, third}, {1e5, 2e5, 3e5}};
  // WHEN written and read back THEN every field is identical
  EXPECT_TRUE(same_recording(round_trip(r), r));
}

TEST(RecordingCsvWriter, WritesOnlyTheColumnsPresent) {
  Recording r;
  r.samples = {{1'500'000, {1, 2, 3}, {0.5, 0.25, 0.125}}};
  std::stringstream text;
  pdr::proto::write_recording_csv(text, r);
  EXPECT_EQ(text.str(), "t,ax,ay,az,gx,gy,gz\n1.5,1,2,3,0.5,0.25,0.125\n");
}

TEST(RecordingCsvWriter, RejectsMismatchedOptionalColumns) {
  Recording r;
  r.samples = {{0, {}, {}}, {1, {}, {}}};
  r.mag_uT = {{}};
  std::stringstream text;
  EXPECT_THROW(pdr::proto::write_recording_csv(text, r), std::invalid_argument);
}

// --- trajectory CSV ---------------------------------------------------------------------------

TEST(TrajectoryCsv, HeaderAndRowInShortestForm) {
  pdr::Pose pose;
  pose.t_us = 1'234'567;
  pose.p_nav_m = {0.1, -2, 1.0 / 3.0};
  pose.v_nav_mps = {0, 0.5, -0.0};
  pose.q_nav_from_body = {1, 0, 0, 0};
  pose.stance = true;
  std::stringstream out;
  pdr::proto::write_trajectory_header(out);
  pdr::proto::write_trajectory_row(out, pose);
  EXPECT_EQ(out.str(),
            "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,stance\n"
            "1.234567,0.1,-2,0.3333333333333333,0,0.5,-0,1,0,0,0,1\n");
  EXPECT_EQ(pdr::proto::trajectory_row(pose) + "\n", out.str().substr(out.str().find('\n') + 1));
  std::string appended = "x\n";
  pdr::proto::append_trajectory_row(appended, pose);
  EXPECT_EQ(appended, "x\n" + pdr::proto::trajectory_row(pose) + "\n");
}

// --- resampling -------------------------------------------------------------------------------

TEST(ResampleBlockAverage, AveragesEachBlockIncludingTimeAndSkipsEmptyBlocks) {
  // GIVEN samples at 0, 2, 4 ms (block 0), 10, 16 ms (block 1), nothing in block 2, 35 ms (block 3)
  Recording r;
  r.samples = {{0, {1, 0, 0}, {0, 3, 0}},      {2'000, {2, 0, 0}, {0, 3, 0}},
               {4'000, {6, 0, 0}, {0, 6, 0}},  {10'000, {4, 1, 0}, {0, 0, 1}},
               {16'000, {8, 3, 0}, {0, 0, 3}}, {35'000, {5, 5, 5}, {7, 7, 7}}};
  r.mag_uT = {{3, 0, 0}, {6, 0, 0}, {9, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 0, 4}};
  r.truth_p_m = {{0, 0, 0}, {0, 0, 0}, {0, 0, 3}, {1, 1, 1}, {3, 3, 3}, {9, 9, 9}};
  // WHEN block-averaged to 100 Hz (10 ms blocks)
  const Recording out = pdr::proto::resample_block_average(r, 100.0);
  // THEN three samples: the means of each non-empty block, time included
  ASSERT_EQ(out.samples.size(), 3u);
  EXPECT_EQ(out.samples[0].t_us, 2'000);
  EXPECT_TRUE(same(out.samples[0].accel_mps2, {3, 0, 0}));
  EXPECT_TRUE(same(out.samples[0].gyro_radps, {0, 4, 0}));
  EXPECT_TRUE(same(out.mag_uT[0], {6, 0, 0}));
  EXPECT_TRUE(same(out.truth_p_m[0], {0, 0, 1}));
  EXPECT_EQ(out.samples[1].t_us, 13'000);
  EXPECT_TRUE(same(out.samples[1].accel_mps2, {6, 2, 0}));
  EXPECT_TRUE(same(out.samples[1].gyro_radps, {0, 0, 2}));
  EXPECT_TRUE(same(out.mag_uT[1], {1.5, 0, 0}));
  EXPECT_TRUE(same(out.truth_p_m[1], {2, 2, 2}));
  EXPECT_EQ(out.samples[2].t_us, 35'000);
  EXPECT_TRUE(same(out.samples[2].gyro_radps, {7, 7, 7}));
}

TEST(ResampleBlockAverage, SampleOnABoundaryOpensTheNextBlockAndTimeMeanRounds) {
  // GIVEN samples at 0 and 1 us, then one exactly at t0 + 1/rate
  Recording r;
  r.samples = {{0, {}, {}}, {1, {}, {}}, {10'000, {}, {}}};
  const Recording out = pdr::proto::resample_block_average(r, 100.0);
  ASSERT_EQ(out.samples.size(), 2u);
  EXPECT_EQ(out.samples[0].t_us, 1) << "mean 0.5 us rounds half away from zero";
  EXPECT_EQ(out.samples[1].t_us, 10'000);
}

TEST(ResampleBlockAverage, RejectsNonPositiveRate) {
  const Recording r;
  EXPECT_THROW(pdr::proto::resample_block_average(r, 0.0), std::invalid_argument);
  EXPECT_THROW(pdr::proto::resample_block_average(r, -5.0), std::invalid_argument);
  EXPECT_THROW(pdr::proto::resample_block_average(r, std::nan("")), std::invalid_argument);
}

// --- shared recordings ------------------------------------------------------------------------

TEST(RecordingCsvShared, ReadsTheManifestSampleCountQuickly) {
  PDR_REQUIRE_DATASETS();
  const auto start = std::chrono::steady_clock::now();
  const Recording r = pdr::proto::read_recording_csv_file(pdr::test::dataset("openshoe-loop-02.csv"));
  const auto elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.samples.size(), 16420u) << "manifest.json says 16420";
  // Generous bound (sanitizer builds); an optimised build takes a few ms.
  EXPECT_LT(elapsed_ms, 500.0) << "parsing took " << elapsed_ms << " ms";
  EXPECT_TRUE(same_recording(round_trip(r), r));
}

TEST(RecordingCsvShared, ResamplesAt250HzRecordingTo100Hz) {
  PDR_REQUIRE_DATASETS();
  const Recording r = pdr::proto::read_recording_csv_file(pdr::test::dataset("openshoe-loop-02.csv"));
  const Recording out = pdr::proto::resample_block_average(r, 100.0);
  const double duration_s = pdr::seconds_from_us(out.samples.back().t_us - out.samples.front().t_us);
  const double rate_hz = static_cast<double>(out.samples.size() - 1) / duration_s;
  EXPECT_NEAR(rate_hz, 100.0, 2.0) << out.samples.size() << " samples over " << duration_s << " s";
}

}  // namespace
