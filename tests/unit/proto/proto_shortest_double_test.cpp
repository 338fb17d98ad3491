// write_shortest must write byte for byte what std::to_chars writes: trajectory documents
// (JSON, CSV, GeoJSON) are compared byte for byte by clients and tests.
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "pdr/proto/shortest_double.h"

namespace {

using pdr::proto::kShortestDoubleChars;
using pdr::proto::write_shortest;

std::string reference(double value) {
  char buffer[kShortestDoubleChars];
  return {buffer, std::to_chars(buffer, buffer + kShortestDoubleChars, value).ptr};
}

std::string fast(double value) {
  char buffer[kShortestDoubleChars];
  return {buffer, write_shortest(buffer, value)};
}

/// Checks every value and reports the first few that differ (with their bits).
void expect_same_text(const std::vector<double>& values, const char* what) {
  int mismatches = 0;
  for (const double v : values) {
    const std::string want = reference(v);
    const std::string got = fast(v);
    if (want != got && ++mismatches <= 5) {
      ADD_FAILURE() << what << ": bits 0x" << std::hex << std::bit_cast<std::uint64_t>(v) << std::dec
                    << " to_chars \"" << want << "\" write_shortest \"" << got << "\"";
    }
  }
  EXPECT_EQ(mismatches, 0) << what << ": " << mismatches << " of " << values.size() << " differ";
}

/// The value and its neighbours one and two ulps away on either side.
void add_with_neighbours(std::vector<double>& out, double v) {
  double down = v;
  double up = v;
  out.push_back(v);
  for (int i = 0; i < 2; ++i) {
    down = std::nextafter(down, -INFINITY);
    up = std::nextafter(up, INFINITY);
    out.push_back(down);
    out.push_back(up);
  }
}

TEST(ShortestDouble, MatchesToCharsOnTrajectoryLikeValues) {
  // GIVEN positions, velocities, quaternion parts and times as a trajectory holds them
  std::mt19937_64 rng(20261215);
  std::vector<double> values;
  std::uniform_real_distribution<double> metres(-5000.0, 5000.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<std::int64_t> device_us(0, 400'000'000'000);
  std::uniform_int_distribution<std::int64_t> unix_us(1'700'000'000'000'000, 1'900'000'000'000'000);
  for (int i = 0; i < 200'000; ++i) {
    values.push_back(metres(rng));
    values.push_back(unit(rng));
    values.push_back(unit(rng) * 1e-6);
    const std::int64_t t_us = device_us(rng);
    values.push_back(static_cast<double>(t_us) * 1e-6);  // JSON's t
    values.push_back(static_cast<double>(t_us) / 1e6);   // CSV's t
    values.push_back(static_cast<double>(unix_us(rng)) * 1e-6);
    values.push_back(static_cast<double>(t_us % 100'000));  // integers
  }
  // WHEN both write them THEN the texts are identical
  expect_same_text(values, "trajectory-like");
}

TEST(ShortestDouble, MatchesToCharsOnRandomBitPatterns) {
  // GIVEN doubles of every exponent (zero, subnormal, inf and NaN included via the bits)
  std::mt19937_64 rng(7);
  std::vector<double> values;
  for (int i = 0; i < 400'000; ++i) values.push_back(std::bit_cast<double>(rng()));
  // and doubles spread over the fast range's magnitudes, 1e-12 .. 1e17
  std::uniform_real_distribution<double> log10_magnitude(-12.0, 17.0);
  for (int i = 0; i < 400'000; ++i) {
    const double v = std::pow(10.0, log10_magnitude(rng));
    values.push_back(i % 2 == 0 ? v : -v);
  }
  expect_same_text(values, "random");
}

TEST(ShortestDouble, MatchesToCharsAtBoundaries) {
  // GIVEN powers of two (narrower ulp below), powers of ten, short decimals, the fixed/
  // scientific switch-over and the ends of the fast range, each with its neighbours
  std::vector<double> values;
  for (int e = -40; e <= 60; ++e) add_with_neighbours(values, std::ldexp(1.0, e));
  for (int e = -12; e <= 18; ++e) {
    const double p = std::pow(10.0, e);
    for (const double mantissa : {1.0, 1.5, 2.0, 2.5, 5.0, 9.5, 9.99, 1.25, 3.0})
      add_with_neighbours(values, mantissa * p);
  }
  for (int k = 0; k <= 20'000; ++k) {
    values.push_back(k * 0.001);
    values.push_back(k / 1000.0);
    values.push_back(k * 0.1);
    values.push_back(k * 1e-6);
  }
  for (const double v : {0.0, -0.0, 1e-10, 1.2e-10, 9007199254740991.0, 9007199254740992.0,
                         4503599627370496.0, 4503599627370495.5, 1765000000.0, 1e15, 1e16, 123456789012345.0,
                         0.1, 0.2, 0.30000000000000004, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308})
    add_with_neighbours(values, v);
  expect_same_text(values, "boundaries");
}

}  // namespace
