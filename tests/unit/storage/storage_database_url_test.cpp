// --database URL: the two accepted forms, clear refusals, passwords kept out of descriptions,
// and a sqlite: file of any name opening like the default one.
#include <gtest/gtest.h>

#include <filesystem>

#include "pdr/storage/database_url.h"
#include "store_fixtures.h"
#include "temp_dir.h"

namespace pdr::storage {
namespace {

TEST(StorageDatabaseUrl, ParsesBothBackends) {
  const DatabaseUrl sqlite = parse_database_url("sqlite:/var/lib/pdr/pdr.sqlite3");
  EXPECT_EQ(sqlite.backend, DatabaseUrl::Backend::sqlite);
  EXPECT_EQ(sqlite.sqlite_file, "/var/lib/pdr/pdr.sqlite3");
  const DatabaseUrl pg = parse_database_url("postgresql://pdr:secret@db:5432/pdr");
  EXPECT_EQ(pg.backend, DatabaseUrl::Backend::postgres);
  EXPECT_EQ(pg.postgres_url, "postgresql://pdr:secret@db:5432/pdr");
  EXPECT_EQ(describe(pg), "postgresql://pdr:***@db:5432/pdr");
  EXPECT_EQ(parse_database_url("postgres://db/pdr").backend, DatabaseUrl::Backend::postgres);
}

TEST(StorageDatabaseUrl, RefusesOtherFormsNamingTheAcceptedOnes) {
  for (const char* bad : {"", "sqlite:", "sqlite:/var/lib/", "mysql://u:pw@h/db", "postgresql://",
                          "/var/lib/pdr/pdr.sqlite3"}) {
    try {
      parse_database_url(bad);
      ADD_FAILURE() << "'" << bad << "' must be refused";
    } catch (const StorageError& error) {
      EXPECT_EQ(error.code(), Errc::invalid_argument) << bad;
      EXPECT_EQ(std::string(error.what()).find("pw"), std::string::npos) << error.what();
    }
  }
}

TEST(StorageDatabaseUrl, SqliteFileOfAnyNameOpensAndKeepsData) {
  pdr::test::TempDir dir;
  const DatabaseUrl url = parse_database_url("sqlite:" + (dir.path() / "sub" / "fleet.db").string());
  {
    auto store = open_store(url);
    ASSERT_FALSE(pdr::test::committed([&](CommitCallback cb) {
      return store->create_session(pdr::test::plain_session("s1"), cb);
    }));
  }
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "sub" / "fleet.db"));
  EXPECT_TRUE(open_store(url)->get_session("s1"));
}

TEST(StorageDatabaseUrl, ABareFileNameOpensInTheWorkingDirectory) {
  // `--database sqlite:fleet.db`: the file's folder is "" (the working directory), which must
  // open writable like any other folder, not fall back to a read-only open of a missing file.
  pdr::test::TempDir dir;
  const std::filesystem::path before = std::filesystem::current_path();
  std::filesystem::current_path(dir.path());
  {
    auto store = open_store(parse_database_url("sqlite:fleet.db"));
    EXPECT_TRUE(store->stats().writable) << store->stats().write_error;
    EXPECT_FALSE(pdr::test::committed([&](CommitCallback cb) {
      return store->create_session(pdr::test::plain_session("s1"), cb);
    }));
  }
  std::filesystem::current_path(before);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "fleet.db"));
}

}  // namespace
}  // namespace pdr::storage
