// The viewer's files are built into the binary byte for byte, with their content types, and
// every file index.html loads is there (no internet and no files beside the server needed).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "web_assets.h"

namespace {

namespace fs = std::filesystem;

std::string source_file(const std::string& name) {
  // PDR_TEST_DATA_DIR is tests/data; the viewer's sources are server/web.
  const fs::path path = fs::path(PDR_TEST_DATA_DIR) / ".." / ".." / "server" / "web" / name;
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(WebAssets, EveryFileIsEmbeddedByteForByte) {
  for (const char* name : {"index.html", "viewer.js", "viewer.css"}) {
    const pdr::server::web::Asset* asset = pdr::server::web::find_asset(std::string("/") + name);
    ASSERT_NE(asset, nullptr) << name;
    const std::string source = source_file(name);
    ASSERT_FALSE(source.empty()) << name;
    EXPECT_TRUE(asset->body == source) << name << ": " << asset->body.size() << " vs "
                                       << source.size() << " bytes";
  }
  EXPECT_EQ(pdr::server::web::find_asset("/viewer.js")->content_type,
            "text/javascript; charset=utf-8");
  EXPECT_EQ(pdr::server::web::find_asset("/")->path, "/index.html");
  EXPECT_EQ(pdr::server::web::find_asset("/nope.js"), nullptr);
}

TEST(WebAssets, IndexLoadsOnlyEmbeddedFilesAndNothingFromOutside) {
  const std::string index(pdr::server::web::find_asset("/")->body);
  const std::regex reference(R"re((?:src|href)="([^"#]+)")re");
  int count = 0;
  for (auto it = std::sregex_iterator(index.begin(), index.end(), reference);
       it != std::sregex_iterator(); ++it) {
    const std::string target = (*it)[1];
    EXPECT_EQ(target.find("//"), std::string::npos) << "external reference " << target;
    EXPECT_NE(pdr::server::web::find_asset(target), nullptr) << target << " is not embedded";
    ++count;
  }
  EXPECT_EQ(count, 2) << "viewer.css and viewer.js";
}

}  // namespace
