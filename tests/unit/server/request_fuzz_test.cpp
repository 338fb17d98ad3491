// Hostile input for the pure parsers that see every HTTP request before any route runs: the
// request target, its query values, the bearer token and the REST API's time parameters. Fixed
// seed; none may throw (they return nullopt or the text as it is), and a time that parses must
// be one the API can hand on (ASan/UBSan builds also catch overflow in the arithmetic).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "net/http_target.h"
#include "rest/time_text.h"

namespace {

using pdr::server::bearer_token;
using pdr::server::format_time_iso;
using pdr::server::live_session_id;
using pdr::server::parse_target;
using pdr::server::parse_time_us;
using pdr::server::query_value;

std::string mutated(const std::vector<std::string>& seeds, std::mt19937_64& rng, int iteration) {
  static const std::string kInteresting = "0123456789%+-.:TZ?&=/ \t\xff";
  std::string input;
  if (iteration % 4 == 0) {
    input.resize(rng() % 80);
    for (char& c : input) c = static_cast<char>(rng());
    return input;
  }
  input = seeds[rng() % seeds.size()];
  const std::size_t edits = 1 + rng() % 4;
  for (std::size_t e = 0; e < edits; ++e) {
    const std::size_t at = input.empty() ? 0 : rng() % input.size();
    const char c = rng() % 2 ? kInteresting[rng() % kInteresting.size()] : static_cast<char>(rng());
    switch (rng() % 4) {
      case 0: if (!input.empty()) input[at] = c; break;
      case 1: input.erase(at, 1 + rng() % 6); break;
      case 2: input.insert(at, 1 + rng() % 12, c); break;  // long digit runs: overflow paths
      default: input.resize(at); break;
    }
  }
  return input;
}

TEST(RequestFuzz, TargetsQueriesAndTokensNeverThrow) {
  const std::vector<std::string> seeds{
      "/v1/sessions/ab%20c/live?x=1&token=t%2Bk+n", "/v1/sessions?device=d&from=2026-12-14T23:05:00Z&cursor=abc",
      "/v1/sessions/s-1/trajectory?format=geojson&max_points=1000", "Bearer abc.def-ghi", "%zz%2", "/healthz"};
  std::mt19937_64 rng(1215);
  std::size_t live = 0;
  for (int iteration = 0; iteration < 40000; ++iteration) {
    const std::string input = mutated(seeds, rng, iteration);
    const pdr::server::Target target = parse_target(input);
    // The path never carries the query, and a live id is never empty and never has a '/'.
    EXPECT_EQ(target.path.find('?'), std::string::npos) << input;
    if (const auto id = live_session_id(target.path)) {
      ++live;
      EXPECT_FALSE(id->empty()) << input;
      EXPECT_EQ(id->find('/'), std::string::npos) << input;
    }
    (void)query_value(target.query, "token");
    (void)query_value(input, "");
    if (const auto token = bearer_token(input)) {
      EXPECT_FALSE(token->empty()) << input;
    }
  }
  std::cout << "targets: " << live << " of 40000 mutated inputs named a live session\n";
}

TEST(RequestFuzz, TimeParametersNeverThrowAndParsedTimesFormatBack) {
  const std::vector<std::string> seeds{"2026-12-14T23:05:00Z", "2026-12-14T23:05:00.250+01:00",
                                       "1797289500", "1797289500.25", "1970-01-01T00:00:00-23:59",
                                       "9999-12-31T23:59:59.999999Z"};
  std::mt19937_64 rng(42);
  std::size_t parsed = 0;
  for (int iteration = 0; iteration < 40000; ++iteration) {
    const std::string input = mutated(seeds, rng, iteration);
    const auto t_us = parse_time_us(input);
    if (!t_us) continue;
    ++parsed;
    // What parses must format (the API echoes times back) and parse again to the same
    // millisecond: a value wrapped by overflow would not survive this.
    const std::string iso = format_time_iso(*t_us);
    const auto again = parse_time_us(iso);
    ASSERT_TRUE(again.has_value()) << input << " -> " << *t_us << " -> " << iso;
    EXPECT_LT(std::llabs(*again - *t_us), 1000) << input << " -> " << *t_us << " -> " << iso;
  }
  std::cout << "times: " << parsed << " of 40000 mutated inputs parsed\n";
}

TEST(TimeText, EpochSecondsOutsideTheIsoYearsAreRefusedNotWrapped) {
  // Found by the loop above: 9999999999991 s is 1e19 us, past int64, and came back as a time in
  // the year -290308.
  EXPECT_FALSE(parse_time_us("9999999999991").has_value());
  EXPECT_FALSE(parse_time_us("-9999999999991").has_value());
  EXPECT_FALSE(parse_time_us("253402300800").has_value());  // 10000-01-01T00:00:00Z
  EXPECT_FALSE(parse_time_us("1e300").has_value());
  ASSERT_TRUE(parse_time_us("253402300799").has_value());
  EXPECT_EQ(format_time_iso(*parse_time_us("253402300799")), "9999-12-31T23:59:59.000Z");
  EXPECT_EQ(format_time_iso(*parse_time_us("-62167219200")), "0000-01-01T00:00:00.000Z");
  EXPECT_EQ(*parse_time_us("1797289500.25"), 1797289500250000);
}

}  // namespace
