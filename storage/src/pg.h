// RAII over libpq (private: the only header that includes libpq-fe.h). Every query sends its
// parameters and gets its results in binary, so doubles and blobs cross the wire bit for bit
// and nothing is parsed from text. Every failure becomes a StorageError with a stable code.
//
// Thread safety: none. A Connection and its Results belong to one thread at a time (the
// writer thread, or a reader that leased the connection from the pool).
#pragma once

#include <libpq-fe.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/storage/error.h"

namespace pdr::storage::detail::pg {

/// Our stable code for a SQLSTATE (five characters; null: no server answer).
Errc errc_from_sqlstate(const char* sqlstate);

/// Query parameters, each with its type, sent in binary.
class Params {
 public:
  Params& add(std::int64_t value);
  Params& add(std::int32_t value);
  Params& add(double value);
  Params& add(std::string_view text);
  Params& add(const std::string& text) { return add(std::string_view(text)); }
  Params& add(const char* text) { return add(std::string_view(text)); }
  Params& add_bytea(std::string_view bytes);
  Params& add_null_int64();
  Params& add_null_double();
  Params& add_null_text();
  Params& add(const std::optional<std::int64_t>& v) { return v ? add(*v) : add_null_int64(); }
  Params& add(const std::optional<double>& v) { return v ? add(*v) : add_null_double(); }
  Params& add(const std::optional<std::string>& v) { return v ? add(*v) : add_null_text(); }
  int size() const { return static_cast<int>(types_.size()); }
  void clear();

  const Oid* types() const { return types_.data(); }
  std::vector<const char*> values() const;
  const int* lengths() const { return lengths_.data(); }
  const int* formats() const { return formats_.data(); }

 private:
  void push(Oid type, std::string_view bytes, bool null);
  std::string storage_;               ///< every value's bytes, back to back
  std::vector<std::size_t> offsets_;  ///< into storage_; SIZE_MAX for NULL
  std::vector<Oid> types_;
  std::vector<int> lengths_;
  std::vector<int> formats_;
};

/// A query result in binary format. Column accessors check the column's type.
class Result {
 public:
  explicit Result(PGresult* result) : result_(result) {}
  int rows() const { return PQntuples(result_.get()); }
  bool is_null(int row, int column) const;
  std::int64_t int64(int row, int column) const;  ///< int2, int4 or int8
  double real(int row, int column) const;         ///< float8
  bool boolean(int row, int column) const;
  std::string text(int row, int column) const;
  std::span<const std::byte> bytes(int row, int column) const;  ///< valid while this lives
  std::optional<std::int64_t> opt_int64(int row, int column) const;
  std::optional<double> opt_real(int row, int column) const;
  std::optional<std::string> opt_text(int row, int column) const;
  /// Rows changed by an INSERT/UPDATE/DELETE.
  std::int64_t affected() const;

 private:
  struct Clear {
    void operator()(PGresult* r) const noexcept { PQclear(r); }
  };
  std::unique_ptr<PGresult, Clear> result_;
};

/// One connection. A lost connection shows as io_error; reconnect() tries again.
class Connection {
 public:
  /// `url`: postgresql:// URL or conninfo. Connects now; throws io_error if that fails.
  Connection(std::string url, std::int32_t connect_timeout_s, std::string application_name);

  bool ok() const { return conn_ && PQstatus(conn_.get()) == CONNECTION_OK; }
  /// A new session (the old socket is closed). Throws io_error.
  void reconnect();
  bool in_transaction() const;

  /// A statement without parameters (may hold several; text results).
  void exec(std::string_view sql);
  /// One statement with binary parameters and results.
  Result query(const std::string& sql, const Params& params);
  Result query(const std::string& sql) { return query(sql, Params()); }
  /// COPY sql FROM STDIN with `data` (already in the COPY format the statement names).
  void copy_in(const std::string& sql, std::string_view data);

  PGconn* raw() const { return conn_.get(); }

 private:
  void connect();
  /// Throws the StorageError for a failed result (or a lost connection).
  [[noreturn]] void fail(PGresult* result, std::string_view context) const;
  void check(PGresult* result, std::string_view context) const;

  struct Finish {
    void operator()(PGconn* c) const noexcept { PQfinish(c); }
  };
  const std::string url_;
  const std::string connect_timeout_s_;
  const std::string application_name_;
  std::unique_ptr<PGconn, Finish> conn_;
};

/// The URL with any password replaced by "***" (for logs and errors).
std::string redact(const std::string& url);

}  // namespace pdr::storage::detail::pg
