// The event log's line format and level gate (server/src/log.h), through a sink that collects
// the lines.
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include "log.h"

namespace pdr::server {
namespace {

class EventLogFormat : public ::testing::Test {
 protected:
  void SetUp() override {
    log::set_sink([this](std::string_view line) { lines_.emplace_back(line); });
    log::set_level(log::Level::info);
  }
  void TearDown() override {
    log::set_sink(nullptr);
    log::set_level(log::Level::info);
  }
  std::vector<std::string> lines_;
};

TEST_F(EventLogFormat, IsOneLineOfTimeLevelEventAndFields) {
  log::warn("storage_failed").field("session", "4f1c").field("samples", 120).field("ms", 12.5);
  ASSERT_EQ(lines_.size(), 1u);
  const std::regex shape(R"(^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z warn storage_failed session=4f1c samples=120 ms=12\.5\n$)");
  EXPECT_TRUE(std::regex_match(lines_[0], shape)) << lines_[0];
}

TEST_F(EventLogFormat, QuotesValuesWithSpacesQuotesOrControlBytesSoAnEventStaysOneLine) {
  log::info("e").field("reason", "disk full").field("device", "a\"b\\c").field("id", "x\ny\tz").field("empty", "");
  ASSERT_EQ(lines_.size(), 1u);
  const std::string& line = lines_[0];
  EXPECT_NE(line.find(R"( reason="disk full")"), std::string::npos) << line;
  EXPECT_NE(line.find(R"( device="a\"b\\c")"), std::string::npos) << line;
  EXPECT_NE(line.find(R"( id="x\ny\x09z")"), std::string::npos) << line;
  EXPECT_NE(line.find(R"( empty="")"), std::string::npos) << line;
  EXPECT_EQ(line.find('\n'), line.size() - 1) << line;
}

TEST_F(EventLogFormat, EventsBelowTheLevelAreDropped) {
  log::set_level(log::Level::warn);
  log::debug("d");
  log::info("i");
  log::warn("w");
  log::error("e");
  ASSERT_EQ(lines_.size(), 2u);
  EXPECT_NE(lines_[0].find(" warn w"), std::string::npos);
  EXPECT_NE(lines_[1].find(" error e"), std::string::npos);
  log::set_level(log::Level::off);
  log::error("e");
  EXPECT_EQ(lines_.size(), 2u);
}

TEST(EventLogLevel, NamesRoundTripAndUnknownNamesAreRefused) {
  for (const log::Level level : {log::Level::debug, log::Level::info, log::Level::warn, log::Level::error, log::Level::off}) {
    EXPECT_EQ(log::level_from_string(log::to_string(level)), level);
  }
  EXPECT_FALSE(log::level_from_string("verbose"));
  EXPECT_FALSE(log::level_from_string("INFO"));
}

}  // namespace
}  // namespace pdr::server
