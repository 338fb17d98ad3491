# pdr::storage: sessions, raw samples, trajectories and tokens in one SQLite file.
# sqlite3.h stays private: public headers speak pdr types, so another backend can replace it.
find_package(SQLite3 REQUIRED)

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
  src/writer_sql.cpp
  src/reader.cpp
  src/process_lock.cpp
  src/sqlite_store.cpp
  src/sqlite_store_sync.cpp
)
add_library(pdr::storage ALIAS pdr_storage)
target_include_directories(pdr_storage PUBLIC include PRIVATE src)
target_link_libraries(pdr_storage PUBLIC pdr::core PRIVATE SQLite::SQLite3 Threads::Threads)
