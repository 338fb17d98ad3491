// The storage conformance suite's backends: every storage test runs once on SQLite (a file in
// a TempDir) and once on PostgreSQL (a fresh database on a real server this process starts,
// see PostgresServer). Header-only, like store_fixtures.h: the tests that include it link
// pdr::storage themselves.
//
//   class MyTest : public pdr::test::StoreBackendTest {};
//   TEST_P(MyTest, X) { auto store = open(); ... }
//   PDR_INSTANTIATE_BACKENDS(MyTest);
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "pdr/storage/postgres_store.h"
#include "pdr/storage/sqlite_store.h"
#include "postgres_server.h"
#include "temp_dir.h"

namespace pdr::test {

enum class Backend { sqlite, postgres };

inline std::string backend_name(const ::testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::sqlite ? "sqlite" : "postgres";
}

/// One server per test process, started on first use, stopped when the process exits.
inline PostgresServer& shared_postgres() {
  static PostgresServer server;
  return server;
}

class StoreBackendTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    if (GetParam() == Backend::postgres) {
      if (const auto reason = PostgresServer::unavailable_reason()) GTEST_SKIP() << *reason;
      url_ = shared_postgres().create_database();
    }
  }

  bool postgres() const { return GetParam() == Backend::postgres; }
  /// The database URL (PostgreSQL) or folder (SQLite) every open() of this test uses.
  std::string location() const { return postgres() ? url_ : dir_.path().string(); }

  /// Opens (again) this test's database with `options`.
  std::unique_ptr<storage::Store> open(const storage::BatchingOptions& options = {}) {
    if (postgres()) {
      storage::PostgresOptions o;
      static_cast<storage::BatchingOptions&>(o) = options;
      o.reconnect_min_ms = 20;
      return storage::open_postgres_store(url_, o);
    }
    storage::SqliteOptions o;
    static_cast<storage::BatchingOptions&>(o) = options;
    return storage::open_sqlite_store(dir_.path(), o);
  }

  /// SQLite's integrity check ("ok"); PostgreSQL keeps its own consistency: "ok" by design.
  static std::string integrity(storage::Store& store) {
    if (auto* sqlite = dynamic_cast<storage::SqliteStore*>(&store)) return sqlite->integrity_check();
    return "ok";
  }

  /// Every byte the backend keeps for this test's data: the SQLite file, or a pg_dump.
  std::string raw_contents(std::unique_ptr<storage::Store> store) {
    std::string bytes;
    if (!postgres()) {
      const auto file = dynamic_cast<storage::SqliteStore&>(*store).path();
      store.reset();
      std::FILE* in = std::fopen(file.c_str(), "rb");
      for (int c; in && (c = std::fgetc(in)) != EOF;) bytes.push_back(static_cast<char>(c));
      if (in) std::fclose(in);
      return bytes;
    }
    store.reset();
    const std::string command = "pg_dump --no-owner '" + url_ + "'";
    std::FILE* dump = ::popen(command.c_str(), "r");
    for (int c; dump && (c = std::fgetc(dump)) != EOF;) bytes.push_back(static_cast<char>(c));
    if (dump) ::pclose(dump);
    return bytes;
  }

 private:
  TempDir dir_{"pdr-store"};
  std::string url_;
};

}  // namespace pdr::test

#define PDR_INSTANTIATE_BACKENDS(Suite)                                                     \
  INSTANTIATE_TEST_SUITE_P(Backends, Suite,                                                 \
                           ::testing::Values(::pdr::test::Backend::sqlite,                  \
                                             ::pdr::test::Backend::postgres),               \
                           ::pdr::test::backend_name)
