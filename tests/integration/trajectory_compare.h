// Comparing trajectory CSVs (pdr-track's columns) in the integration tests: the server's
// output against pdr-track's for the same samples.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace pdr::test {

std::vector<std::string> lines_of(const std::string& text);
/// Comma-separated numbers; a field that is not a number is NaN.
std::vector<double> fields_of(const std::string& line);
std::string read_file(const std::filesystem::path& path);

/// Same header, same number of rows, every field within `tolerance` (gtest failures).
void expect_same_trajectory(const std::string& expected_csv, const std::string& actual_csv, double tolerance);

}  // namespace pdr::test
