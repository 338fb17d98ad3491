// Storage errors: one stable code per failure class, shared by exceptions (synchronous calls)
// and by the std::error_code handed to commit callbacks (queued writes).
// The code names (to_string) are part of the API: the server and REST layer put them on the
// wire, so they never change meaning.
#pragma once

#include <stdexcept>
#include <string>
#include <system_error>

namespace pdr::storage {

enum class Errc {
  ok = 0,
  disk_full,         ///< SQLITE_FULL: no space (disk, quota or max_page_count); nothing written
  read_only,         ///< database opened read-only, read-only file/dir/mount, or query_only
  corrupt,           ///< not a database, damaged pages or an undecodable chunk
  busy,              ///< another process held the write lock longer than busy_timeout
  io_error,          ///< the OS failed a read/write/open, or the database connection was lost
  not_found,         ///< unknown session, revision or token
  conflict,          ///< id already exists, or the revision is the current one
  sequence_gap,      ///< batch sequence number > last stored + 1 (the stream would have a hole)
  invalid_argument,  ///< bad input: empty id, non-finite sample, malformed cursor, ...
  queue_full,        ///< the writer's bounded queue is full: back off and retry (backpressure)
  too_large,         ///< a query would return more than the configured limit
  schema_too_new,    ///< the file was written by a newer pdr (unknown schema version)
  closed,            ///< the store is shutting down
  internal,          ///< any other SQLite failure (a bug: misuse, constraint, ...)
};

/// Stable wire name, e.g. "disk_full".
const char* to_string(Errc code);

const std::error_category& storage_category();
std::error_code make_error_code(Errc code);
/// Errc of an error_code from this category (Errc::internal for foreign categories).
Errc errc_of(const std::error_code& ec);

/// Thrown by synchronous calls and by open. Carries the stable code and a human message that
/// names the file or the operation. Thread-safe to copy (immutable).
class StorageError : public std::runtime_error {
 public:
  StorageError(Errc code, const std::string& message);
  Errc code() const noexcept { return code_; }
  const char* code_name() const noexcept { return to_string(code_); }
  std::error_code error_code() const { return make_error_code(code_); }

 private:
  Errc code_;
};

}  // namespace pdr::storage

template <>
struct std::is_error_code_enum<pdr::storage::Errc> : std::true_type {};
