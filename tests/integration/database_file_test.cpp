// The database file at start: held by another pdr-server, truncated, or with a corrupt header.
// Each time pdr-server says so in one line on stderr, exits non-zero, and leaves the file as
// it was; `pdr-server check` runs SQLite's integrity check and says what it found.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "process.h"
#include "protocol_client.h"
#include "rest_support.h"

namespace pdr::test {
namespace {

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

std::vector<std::string> nonempty_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

// A data dir holding one short stored session, the server stopped cleanly (WAL checkpointed).
void make_database(const std::filesystem::path& dir) {
  ServerProcess writer(ExistingDataDir{dir});
  ASSERT_TRUE(writer.started()) << writer.transcript();
  stream_session(writer.port(), "file-device", std::span(short_walk()).first(300));
  ASSERT_EQ(writer.terminate().exit_code, 0);
}

RunResult start_server(const std::filesystem::path& dir) {
  return run_process(PDR_SERVER_EXE, {"--listen", "127.0.0.1:0", "--data-dir", dir.string(), "--token", "T"}, 60s);
}

// The server must not start: exit non-zero (not killed at our deadline), one line on stderr
// naming the file, and the file byte-identical afterwards.
void expect_refused_start(const std::filesystem::path& dir, const std::string& words) {
  const std::filesystem::path file = dir / "pdr.sqlite3";
  const std::string before = file_bytes(file);
  const RunResult run = start_server(dir);
  EXPECT_FALSE(run.status.timed_out) << "it served on a broken file:\n" << run.out << run.err;
  ASSERT_TRUE(run.status.exit_code.has_value());
  EXPECT_NE(*run.status.exit_code, 0);
  const std::vector<std::string> lines = nonempty_lines(run.err);
  ASSERT_EQ(lines.size(), 1u) << run.err;
  EXPECT_NE(lines[0].find("pdr.sqlite3"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find(words), std::string::npos) << lines[0];
  EXPECT_EQ(file_bytes(file), before) << "the file was changed";
}

TEST(DatabaseFile, HeldByAnotherServerRefusesToStartAndTheFirstKeepsServing) {
  TempDir data;
  make_database(data.path());
  ServerProcess first(ExistingDataDir{data.path()});
  ASSERT_TRUE(first.started()) << first.transcript();

  const RunResult second = start_server(data.path());
  EXPECT_FALSE(second.status.timed_out) << "a second server served the same file:\n" << second.out;
  ASSERT_TRUE(second.status.exit_code.has_value());
  EXPECT_NE(*second.status.exit_code, 0);
  const std::vector<std::string> lines = nonempty_lines(second.err);
  ASSERT_EQ(lines.size(), 1u) << second.err;
  EXPECT_NE(lines[0].find("in use by another process"), std::string::npos) << lines[0];
  EXPECT_TRUE(serves_a_session(first.port()));
}

TEST(DatabaseFile, TruncatedFileRefusesToStartAndIsLeftAsItWas) {
  TempDir data;
  make_database(data.path());
  const std::filesystem::path file = data.path() / "pdr.sqlite3";
  std::filesystem::resize_file(file, std::filesystem::file_size(file) / 2);
  expect_refused_start(data.path(), "malformed");
}

TEST(DatabaseFile, CorruptHeaderRefusesToStartAndIsLeftAsItWas) {
  TempDir data;
  make_database(data.path());
  const std::filesystem::path file = data.path() / "pdr.sqlite3";
  {
    std::fstream out(file, std::ios::binary | std::ios::in | std::ios::out);
    out.write("not a database!!", 16);  // the 16-byte "SQLite format 3" magic
  }
  expect_refused_start(data.path(), "not a database");
}

TEST(DatabaseFile, CheckRunsTheIntegrityCheckAndSaysWhatItFound) {
  TempDir data;
  make_database(data.path());
  const RunResult good = run_process(PDR_SERVER_EXE, {"check", "--data-dir", data.path().string()}, 60s);
  EXPECT_TRUE(good.exited_ok()) << good.out << good.err;
  EXPECT_NE(good.out.find("ok"), std::string::npos) << good.out;

  // A page in the middle overwritten with garbage: the integrity check finds it
  const std::filesystem::path file = data.path() / "pdr.sqlite3";
  const std::uintmax_t size = std::filesystem::file_size(file);
  ASSERT_GT(size, 8u * 4096u);
  {
    std::fstream out(file, std::ios::binary | std::ios::in | std::ios::out);
    out.seekp(static_cast<std::streamoff>(size / 4096 / 2 * 4096));
    const std::string garbage(4096, '\x5a');
    out.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  const std::string before = file_bytes(file);
  const RunResult bad = run_process(PDR_SERVER_EXE, {"check", "--data-dir", data.path().string()}, 60s);
  ASSERT_TRUE(bad.status.exit_code.has_value());
  EXPECT_NE(*bad.status.exit_code, 0) << bad.out;
  EXPECT_FALSE((bad.out + bad.err).empty());
  EXPECT_EQ(file_bytes(file), before) << "check changed the file";
}

}  // namespace
}  // namespace pdr::test
