// Opening and failing: migrations are idempotent, newer/garbage files are refused with stable
// codes, and read-only or full databases refuse writes (read_only / disk_full) while reads keep
// working and nothing committed is damaged.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <limits>
#include <thread>
#include <vector>

#include "pdr/storage/sqlite_store.h"
#include "store_fixtures.h"
#include "temp_dir.h"

namespace pdr::storage {
namespace {

namespace fs = std::filesystem;

using pdr::test::committed;
using pdr::test::plain_session;
using pdr::test::TempDir;

std::vector<ImuSample> batch(std::int64_t seq, std::size_t samples = 10) {
  std::vector<ImuSample> out(samples);
  for (std::size_t i = 0; i < samples; ++i) {
    out[i].t_us = (seq * static_cast<std::int64_t>(samples) + static_cast<std::int64_t>(i)) * 10'000;
    out[i].accel_mps2 = {std::sin(static_cast<double>(i)), 0.5, 9.81};
  }
  return out;
}

std::error_code append(Store& store, const std::string& id, std::int64_t seq, std::size_t samples = 10) {
  return committed([&](CommitCallback cb) { return store.append_samples(id, seq, batch(seq, samples), cb); });
}

SqliteOptions fast_options() {
  SqliteOptions options;
  options.sample_linger_ms = 0;
  options.commit_interval_ms = 1;
  options.write_retry_ms = 50;
  return options;
}

/// A store with session "s1" holding batches 1..3, closed again.
void make_database(const fs::path& dir) {
  auto store = open_sqlite_store(dir, fast_options());
  ASSERT_FALSE(committed([&](CommitCallback cb) { return store->create_session(plain_session("s1"), cb); }));
  for (std::int64_t seq = 1; seq <= 3; ++seq) ASSERT_FALSE(append(*store, "s1", seq));
}

std::int64_t header_user_version(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char bytes[4] = {};
  in.seekg(60);  // SQLite file header: user_version, 4 bytes big-endian at offset 60
  in.read(reinterpret_cast<char*>(bytes), 4);
  return (std::int64_t{bytes[0]} << 24) | (bytes[1] << 16) | (bytes[2] << 8) | bytes[3];
}

void expect_code(Errc want, const std::function<void()>& call) {
  try {
    call();
    ADD_FAILURE() << "expected StorageError " << to_string(want);
  } catch (const StorageError& error) {
    EXPECT_EQ(error.code(), want) << error.what();
  }
}

TEST(StorageErrors, OpeningTwiceKeepsSchemaAndData) {
  TempDir dir;
  make_database(dir.path());
  make_database(dir.path() / "other");
  auto again = open_sqlite_store(dir.path(), fast_options());
  EXPECT_EQ(again->last_sequence("s1"), 3);
  const fs::path file = again->path();
  again.reset();
  auto third = open_sqlite_store(dir.path(), fast_options());
  third.reset();
  EXPECT_EQ(header_user_version(file), sqlite_schema_version());
  EXPECT_FALSE(fs::exists(fs::path(file).concat("-wal"))) << "clean close checkpoints the WAL";
}

TEST(StorageErrors, NewerSchemaIsRefused) {
  TempDir dir;
  make_database(dir.path());
  {
    std::fstream file(dir.path() / "pdr.sqlite3", std::ios::binary | std::ios::in | std::ios::out);
    file.seekp(60);
    const char version_99[4] = {0, 0, 0, 99};
    file.write(version_99, 4);
  }
  expect_code(Errc::schema_too_new, [&] { open_sqlite_store(dir.path(), fast_options()); });
}

TEST(StorageErrors, GarbageFileIsCorrupt) {
  TempDir dir;
  {
    std::ofstream file(dir.path() / "pdr.sqlite3", std::ios::binary);
    for (int i = 0; i < 4096; ++i) file.put(static_cast<char>(i * 37));
  }
  expect_code(Errc::corrupt, [&] { open_sqlite_store(dir.path(), fast_options()); });
}

TEST(StorageErrors, BadArgumentsAreRefusedBeforeQueueing) {
  TempDir dir;
  auto store = open_sqlite_store(dir.path(), fast_options());
  const auto invalid = make_error_code(Errc::invalid_argument);
  EXPECT_EQ(store->append_samples("", 1, batch(1), {}), invalid);
  EXPECT_EQ(store->append_samples("s1", 1, {}, {}), invalid);
  EXPECT_EQ(store->append_samples("s1", -1, batch(1), {}), invalid);
  NewSession no_rate = plain_session("s1");
  no_rate.sample_rate_hz = 0.0;
  EXPECT_EQ(store->create_session(no_rate, {}), invalid);
  EXPECT_EQ(store->append_poses("s1", kLiveRevision, {}, {}), invalid);
  SqliteOptions bad;
  bad.read_connections = 0;
  expect_code(Errc::invalid_argument, [&] { open_sqlite_store(dir.path() / "x", bad); });
}

TEST(StorageErrors, ReadOnlyOpenServesReadsAndRefusesWrites) {
  TempDir dir;
  make_database(dir.path());
  SqliteOptions options = fast_options();
  options.read_only = true;
  auto store = open_sqlite_store(dir.path(), options);
  EXPECT_FALSE(store->stats().writable);
  EXPECT_EQ(store->stats().write_error, "read_only");
  EXPECT_EQ(store->last_sequence("s1"), 3);
  EXPECT_EQ(store->append_samples("s1", 4, batch(4), {}), make_error_code(Errc::read_only));
  EXPECT_EQ(store->create_session(plain_session("s2"), {}), make_error_code(Errc::read_only));
  expect_code(Errc::read_only, [&] { store->delete_session("s1"); });
  expect_code(Errc::read_only, [&] { store->create_token({}); });
  EXPECT_EQ(store->integrity_check(), "ok");
}

TEST(StorageErrors, ReadOnlyOpenOfAMissingFileIsNotFound) {
  TempDir dir;
  SqliteOptions options;
  options.read_only = true;
  expect_code(Errc::not_found, [&] { open_sqlite_store(dir.path(), options); });
}

TEST(StorageErrors, QueryOnlyAtRuntimeFailsWritesAsReadOnlyAndRecovers) {
  TempDir dir;
  auto store = open_sqlite_store(dir.path(), fast_options());
  ASSERT_FALSE(committed([&](CommitCallback cb) { return store->create_session(plain_session("s1"), cb); }));
  ASSERT_FALSE(append(*store, "s1", 1));

  // WHEN the file turns read-only under a running store (as a remount would)
  store->set_query_only(true);
  EXPECT_EQ(append(*store, "s1", 2), make_error_code(Errc::read_only));
  // THEN ingest is refused at once with the stable code, and reads go on
  EXPECT_EQ(store->append_samples("s1", 2, batch(2), {}), make_error_code(Errc::read_only));
  EXPECT_FALSE(store->stats().writable);
  EXPECT_EQ(store->stats().write_error, "read_only");
  EXPECT_EQ(store->last_sequence("s1"), 1);
  EXPECT_EQ(store->integrity_check(), "ok");

  // ... and once it is writable again, the next attempt after write_retry succeeds.
  store->set_query_only(false);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(append(*store, "s1", 2));
  EXPECT_TRUE(store->stats().writable);
  EXPECT_EQ(store->last_sequence("s1"), 2);
}

TEST(StorageErrors, DiskFullRefusesWritesKeepsDataAndRecoversWhenSpaceReturns) {
  TempDir dir;
  SqliteOptions options = fast_options();
  options.max_page_count = 200;  // 800 KiB: a quota that the test fills
  auto store = open_sqlite_store(dir.path(), options);
  ASSERT_FALSE(committed([&](CommitCallback cb) { return store->create_session(plain_session("filler"), cb); }));
  ASSERT_FALSE(committed([&](CommitCallback cb) { return store->create_session(plain_session("s1"), cb); }));
  for (std::int64_t seq = 1; seq <= 100; ++seq)
    ASSERT_FALSE(append(*store, "filler", seq, 50)) << "the quota filled too early, at " << seq;

  // GIVEN a stream that runs into the quota
  std::int64_t acked = 0;
  std::error_code failure;
  for (std::int64_t seq = 1; seq <= 10'000 && !failure; ++seq) {
    failure = append(*store, "s1", seq, 50);
    if (!failure) acked = seq;
  }
  // THEN the failing batch reports disk_full, the next ones are refused up front, and the
  // store says why.
  ASSERT_EQ(failure, make_error_code(Errc::disk_full));
  EXPECT_EQ(store->append_samples("s1", acked + 1, batch(acked + 1, 50), {}),
            make_error_code(Errc::disk_full));
  EXPECT_FALSE(store->stats().writable);
  EXPECT_EQ(store->stats().write_error, "disk_full");
  // Reads work, and everything acknowledged is there, undamaged.
  EXPECT_EQ(store->last_sequence("s1"), acked);
  EXPECT_EQ(store->integrity_check(), "ok");
  std::printf("quota of %lld pages full after %lld acknowledged batches of s1\n",
              static_cast<long long>(options.max_page_count), static_cast<long long>(acked));

  // WHEN space is freed (deleting a session is still accepted) THEN writes resume.
  EXPECT_TRUE(store->delete_session("filler"));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!store->stats().writable && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(store->stats().writable) << "the probe did not see the freed space";
  EXPECT_FALSE(append(*store, "s1", acked + 1, 50));
  EXPECT_EQ(store->last_sequence("s1"), acked + 1);
}

/// Makes `dir` and its database read-only for everyone (root ignores this).
void make_read_only(const fs::path& dir) {
  fs::permissions(dir / "pdr.sqlite3", fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                           fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
}

/// The checks of a real read-only directory; returns the number of failures (for a child).
int check_read_only_dir(const fs::path& dir) {
  int failures = 0;
  try {
    auto store = open_sqlite_store(dir, fast_options());
    failures += store->stats().writable;
    failures += store->stats().write_error != "read_only";
    failures += store->last_sequence("s1") != 3;
    failures += store->append_samples("s1", 4, batch(4), {}) != make_error_code(Errc::read_only);
    failures += store->read_samples("s1", 0, 100).size() != 3;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "read-only open failed: %s\n", error.what());
    return 100;
  }
  return failures;
}

TEST(StorageErrors, RealReadOnlyDirectoryOpensForReading) {
  if (::geteuid() == 0)
    GTEST_SKIP() << "running as root: chmod does not stop root's writes (see the next test, "
                    "which drops to nobody, and QueryOnlyAtRuntime..., which simulates it)";
  TempDir dir;
  make_database(dir.path());
  make_read_only(dir.path());
  EXPECT_EQ(check_read_only_dir(dir.path()), 0);
}

TEST(StorageErrors, RealReadOnlyDirectoryAsAnUnprivilegedChild) {
  if (::geteuid() != 0) GTEST_SKIP() << "not root: the previous test covers this directly";
  TempDir dir;
  make_database(dir.path());
  fs::permissions(dir.path(), fs::perms::all);
  make_read_only(dir.path());
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(200);  // nobody
    ::_exit(check_read_only_dir(dir.path()));
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 200) GTEST_SKIP() << "cannot drop privileges to nobody here";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "failed checks as nobody (100: open threw)";
}

}  // namespace
}  // namespace pdr::storage
