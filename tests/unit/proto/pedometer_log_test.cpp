// The phone pedometer log reader: truth line, batched millisecond times spread evenly, and a
// clear error naming the line for every malformed file.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "datasets.h"
#include "pdr/proto/pedometer_log.h"

namespace {

using pdr::ImuSample;
using pdr::proto::parse_pedometer_log;
using pdr::proto::PedometerLog;
using pdr::proto::RecordingError;

std::vector<std::int64_t> times_us(const PedometerLog& log) {
  std::vector<std::int64_t> t;
  for (const ImuSample& s : log.recording.samples) t.push_back(s.t_us);
  return t;
}

TEST(PedometerLog, ReadsTruthAndSamplesWithTimeFromTheFirst) {
  const PedometerLog log = parse_pedometer_log(
      "32 0.93\n1533317639576 -1.5 1.25 10.5 \n1533317639586 0.5 -2 9.75\n");
  EXPECT_EQ(log.true_steps, 32u);
  EXPECT_DOUBLE_EQ(log.true_step_length_m, 0.93);
  ASSERT_EQ(log.recording.samples.size(), 2u);
  EXPECT_EQ(times_us(log), (std::vector<std::int64_t>{0, 10000}));
  const ImuSample& s = log.recording.samples[0];
  EXPECT_EQ(s.accel_mps2.x, -1.5);
  EXPECT_EQ(s.accel_mps2.y, 1.25);
  EXPECT_EQ(s.accel_mps2.z, 10.5);
  EXPECT_EQ(s.gyro_radps.x, 0.0) << "no gyroscope in this layout";
  EXPECT_FALSE(s.has_mag);
  EXPECT_EQ(log.repaired_samples, 0u);
}

TEST(PedometerLog, SpreadsABatchEvenlyUpToTheNextTime) {
  // GIVEN three samples delivered at 100 ms, then one at 130 ms
  const PedometerLog log = parse_pedometer_log(
      "1 0.8\n100 0 0 9.8\n100 0 0 9.8\n100 0 0 9.8\n130 0 0 9.8\n");
  // THEN the batch is spread at 10 ms and two samples count as repaired
  EXPECT_EQ(times_us(log), (std::vector<std::int64_t>{0, 10000, 20000, 30000}));
  EXPECT_EQ(log.repaired_samples, 2u);
}

TEST(PedometerLog, LastBatchContinuesAtTheMeanPeriod) {
  // GIVEN 0, 20 ms (mean period 10 ms over the first two gaps) and a final batch of three at 20
  const PedometerLog log =
      parse_pedometer_log("1 0.8\n0 0 0 9.8\n10 0 0 9.8\n20 0 0 9.8\n20 0 0 9.8\n");
  EXPECT_EQ(times_us(log), (std::vector<std::int64_t>{0, 10000, 20000, 30000}));
}

TEST(PedometerLog, AcceptsCrlfBlankLinesTabsAndAByteOrderMark) {
  const PedometerLog log =
      parse_pedometer_log("\xEF\xBB\xBF" "2 0.7\r\n\r\n0\t1 2 3\r\n\n5 4 5 6\r\n");
  EXPECT_EQ(log.true_steps, 2u);
  ASSERT_EQ(log.recording.samples.size(), 2u);
  EXPECT_EQ(log.recording.samples[1].accel_mps2.z, 6.0);
}

struct Malformed {
  std::string text;
  std::string message;
};

TEST(PedometerLog, MalformedFilesThrowNamingTheLine) {
  const std::vector<Malformed> cases = {
      {"", "line 1: empty file"},
      {"32\n0 0 0 9.8\n", "line 1: expected the truth"},
      {"32 -0.9\n0 0 0 9.8\n", "line 1: expected the truth"},
      {"32 0.9 7\n0 0 0 9.8\n", "line 1: expected the truth"},
      {"32 0.9\n0 0 9.8\n", "line 2: expected `EPOCH_MS AX AY AZ`, got 3 fields"},
      {"32 0.9\n0 0 0 9.8\n10.5 0 0 9.8\n", "line 3: time is not whole milliseconds"},
      {"32 0.9\n0 0 nan 9.8\n", "line 2: NaN or infinity"},
      {"32 0.9\n0 0 x 9.8\n", "line 2: not a number"},
      {"32 0.9\n10 0 0 9.8\n5 0 0 9.8\n", "line 3: time goes backwards"},
      {"32 0.9\n\n", "no samples after the truth line"},
      {"32 0.9\n7 0 0 9.8\n7 0 0 9.8\n", "every sample has the same time"},
      // Found by UploadFuzz under UBSan: the span in microseconds overflowed int64.
      {"32 0.9\n0 0 0 9.8\n149998500000000180 0 0 9.8\n", "line 3: time jumps by more than"},
      {"32 0.9\n-5 0 0 9.8\n", "line 2: time is before 1970"},
  };
  for (const Malformed& c : cases) {
    try {
      parse_pedometer_log(c.text);
      ADD_FAILURE() << "no error for: " << c.text;
    } catch (const RecordingError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos)
          << "text: " << c.text << "\nerror: " << e.what();
    }
  }
}

TEST(PedometerLog, MissingFileNamesThePath) {
  EXPECT_THROW(pdr::proto::read_pedometer_log_file("/nonexistent/walk.log"), RecordingError);
}

TEST(PedometerLog, SharedRecordingsReadWithIncreasingTimesAtThePhoneRate) {
  PDR_REQUIRE_DATASETS();
  const std::string path = pdr::test::dataset("phone-pedometer/HuaweiLong1.log");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found";
  // GIVEN the Huawei recording (385 steps of 0.8 m, ~87 Hz, many batched timestamps)
  const PedometerLog log = pdr::proto::read_pedometer_log_file(path);
  EXPECT_EQ(log.true_steps, 385u);
  EXPECT_DOUBLE_EQ(log.true_step_length_m, 0.8);
  EXPECT_EQ(log.recording.samples.size(), 19349u);
  EXPECT_GT(log.repaired_samples, 0u);
  // THEN times strictly increase after the repair
  const std::vector<std::int64_t> t = times_us(log);
  for (std::size_t k = 1; k < t.size(); ++k) ASSERT_LT(t[k - 1], t[k]) << "sample " << k;
  const double rate_hz = static_cast<double>(t.size() - 1) / (1e-6 * static_cast<double>(t.back()));
  EXPECT_NEAR(rate_hz, 86.8, 0.5);
}

}  // namespace
