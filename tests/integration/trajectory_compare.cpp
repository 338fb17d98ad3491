#include "trajectory_compare.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace pdr::test {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<double> fields_of(const std::string& line) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= line.size()) {
    const std::size_t comma = std::min(line.find(',', start), line.size());
    double value = std::numeric_limits<double>::quiet_NaN();
    std::from_chars(line.data() + start, line.data() + comma, value);
    values.push_back(value);
    start = comma + 1;
  }
  return values;
}

// Same header, same number of rows, every field within `tolerance`.
void expect_same_trajectory(const std::string& expected_csv, const std::string& actual_csv,
                            double tolerance) {
  const std::vector<std::string> expected = lines_of(expected_csv);
  const std::vector<std::string> actual = lines_of(actual_csv);
  ASSERT_FALSE(expected.empty());
  ASSERT_FALSE(actual.empty());
  EXPECT_EQ(actual[0], expected[0]);
  ASSERT_EQ(actual.size(), expected.size()) << "rows (header included)";
  for (std::size_t row = 1; row < expected.size(); ++row) {
    const std::vector<double> want = fields_of(expected[row]);
    const std::vector<double> got = fields_of(actual[row]);
    ASSERT_EQ(got.size(), want.size()) << "row " << row;
    for (std::size_t i = 0; i < want.size(); ++i) {
      ASSERT_LE(std::abs(got[i] - want[i]), tolerance)
          << "row " << row << " column " << i << ": pdr-track " << expected[row]
          << "\n                 server    " << actual[row];
    }
  }
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace pdr::test
