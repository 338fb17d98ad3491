# pdr::storage: sessions, raw samples, trajectories and tokens, in one SQLite file (embedded
# default) or one PostgreSQL database shared by several nodes (libpq, Debian's libpq-dev).
# sqlite3.h and libpq-fe.h stay private: public headers speak pdr types only.
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)

add_library(pdr_storage
  src/error.cpp
  src/random.cpp
  src/sha256.cpp
  src/downsample.cpp
  src/codec.cpp
  src/sqlite.cpp
  src/schema.cpp
  src/write_queue.cpp
  src/writer.cpp
  src/process_lock.cpp
  src/reader_pool.cpp
  src/queued_store.cpp
  src/queued_store_sync.cpp
  src/sqlite_writer_sql.cpp
  src/sqlite_reader.cpp
  src/sqlite_store.cpp
  src/pg.cpp
  src/pg_schema.cpp
  src/pg_writer_sql.cpp
  src/pg_reader.cpp
  src/pg_leases.cpp
  src/database_url.cpp
  src/pg_store.cpp
)
add_library(pdr::storage ALIAS pdr_storage)
target_include_directories(pdr_storage PUBLIC include PRIVATE src)
target_link_libraries(pdr_storage PUBLIC pdr::core PRIVATE SQLite::SQLite3 PkgConfig::LIBPQ Threads::Threads)
