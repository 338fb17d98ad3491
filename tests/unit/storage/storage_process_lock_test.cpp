// One serving store per data directory (SqliteOptions::exclusive_process): a second one is
// refused with busy and a message naming the file and the holder; tools that open without the
// option (token create while the server runs) still can; the lock ends with the store.
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "pdr/storage/sqlite_store.h"
#include "temp_dir.h"

namespace pdr::storage {
namespace {

SqliteOptions serving() {
  SqliteOptions options;
  options.exclusive_process = true;
  return options;
}

TEST(StorageProcessLock, ASecondServingStoreOnTheSameDirectoryIsRefusedWithBusy) {
  pdr::test::TempDir dir;
  const auto first = open_sqlite_store(dir.path(), serving());
  try {
    open_sqlite_store(dir.path(), serving());
    FAIL() << "a second serving store opened";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.code(), Errc::busy);
    const std::string message = e.what();
    EXPECT_NE(message.find("pdr.sqlite3 is in use by another process"), std::string::npos) << message;
    EXPECT_NE(message.find(std::to_string(::getpid())), std::string::npos) << message;
  }
  EXPECT_NO_THROW(open_sqlite_store(dir.path(), SqliteOptions{}));  // a tool beside the server
}

TEST(StorageProcessLock, TheLockEndsWithTheStore) {
  pdr::test::TempDir dir;
  open_sqlite_store(dir.path(), serving()).reset();
  EXPECT_NO_THROW(open_sqlite_store(dir.path(), serving()));
}

TEST(StorageProcessLock, AReadOnlyStoreTakesNoLock) {
  pdr::test::TempDir dir;
  open_sqlite_store(dir.path(), SqliteOptions{}).reset();  // creates the file
  const auto server = open_sqlite_store(dir.path(), serving());
  SqliteOptions read_only = serving();
  read_only.read_only = true;
  EXPECT_NO_THROW(open_sqlite_store(dir.path(), read_only));
}

}  // namespace
}  // namespace pdr::storage
