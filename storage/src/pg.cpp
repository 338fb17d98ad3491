#include "pg.h"

#include <endian.h>

#include <bit>
#include <cstring>
#include <limits>

namespace pdr::storage::detail::pg {
namespace {

// Type OIDs (pg_type.h is a server header; these values are fixed by PostgreSQL).
constexpr Oid kBool = 16;
constexpr Oid kBytea = 17;
constexpr Oid kInt8 = 20;
constexpr Oid kInt2 = 21;
constexpr Oid kInt4 = 23;
constexpr Oid kText = 25;
constexpr Oid kFloat8 = 701;
constexpr std::size_t kNull = std::numeric_limits<std::size_t>::max();

template <typename T>
T load_be(const char* p) {
  T raw;
  std::memcpy(&raw, p, sizeof raw);
  if constexpr (sizeof(T) == 8) return static_cast<T>(be64toh(static_cast<std::uint64_t>(raw)));
  if constexpr (sizeof(T) == 4) return static_cast<T>(be32toh(static_cast<std::uint32_t>(raw)));
  if constexpr (sizeof(T) == 2) return static_cast<T>(be16toh(static_cast<std::uint16_t>(raw)));
}

bool starts_with(const char* s, const char* prefix) {
  return s != nullptr && std::strncmp(s, prefix, std::strlen(prefix)) == 0;
}

}  // namespace

Errc errc_from_sqlstate(const char* state) {
  if (state == nullptr) return Errc::io_error;  // no answer from the server at all
  const std::string_view s(state);
  if (s == "23505") return Errc::conflict;          // unique_violation
  if (s == "23503") return Errc::not_found;         // foreign_key_violation
  if (s == "25006") return Errc::read_only;         // read_only_sql_transaction
  if (s == "53100") return Errc::disk_full;         // disk_full
  if (s == "40001" || s == "40P01" || s == "55P03" || s == "53300") return Errc::busy;
  if (s == "XX001" || s == "XX002") return Errc::corrupt;  // data/index corrupted
  if (starts_with(state, "22")) return Errc::invalid_argument;  // data exception
  // Connection exceptions, operator intervention (shutdown, restart), system I/O errors.
  if (starts_with(state, "08") || starts_with(state, "57") || starts_with(state, "58") ||
      starts_with(state, "53"))
    return Errc::io_error;
  return Errc::internal;
}

// ---- Params ---------------------------------------------------------------------------------

void Params::push(Oid type, std::string_view bytes, bool null) {
  offsets_.push_back(null ? kNull : storage_.size());
  storage_.append(bytes);
  types_.push_back(type);
  lengths_.push_back(static_cast<int>(bytes.size()));
  formats_.push_back(1);
}

Params& Params::add(std::int64_t value) {
  const std::uint64_t be = htobe64(static_cast<std::uint64_t>(value));
  push(kInt8, {reinterpret_cast<const char*>(&be), sizeof be}, false);
  return *this;
}

Params& Params::add(std::int32_t value) {
  const std::uint32_t be = htobe32(static_cast<std::uint32_t>(value));
  push(kInt4, {reinterpret_cast<const char*>(&be), sizeof be}, false);
  return *this;
}

Params& Params::add(double value) {
  const std::uint64_t be = htobe64(std::bit_cast<std::uint64_t>(value));
  push(kFloat8, {reinterpret_cast<const char*>(&be), sizeof be}, false);
  return *this;
}

Params& Params::add(std::string_view text) {
  push(kText, text, false);
  return *this;
}

Params& Params::add_bytea(std::string_view bytes) {
  push(kBytea, bytes, false);
  return *this;
}

Params& Params::add_null_int64() {
  push(kInt8, {}, true);
  return *this;
}

Params& Params::add_null_double() {
  push(kFloat8, {}, true);
  return *this;
}

Params& Params::add_null_text() {
  push(kText, {}, true);
  return *this;
}

void Params::clear() {
  storage_.clear();
  offsets_.clear();
  types_.clear();
  lengths_.clear();
  formats_.clear();
}

std::vector<const char*> Params::values() const {
  // Pointers are taken only now: storage_ may have moved while values were added.
  std::vector<const char*> out;
  out.reserve(offsets_.size());
  for (const std::size_t offset : offsets_)
    out.push_back(offset == kNull ? nullptr : storage_.data() + offset);
  return out;
}

// ---- Result ---------------------------------------------------------------------------------

bool Result::is_null(int row, int column) const {
  return PQgetisnull(result_.get(), row, column) == 1;
}

std::int64_t Result::int64(int row, int column) const {
  const char* p = PQgetvalue(result_.get(), row, column);
  switch (PQftype(result_.get(), column)) {
    case kInt8: return load_be<std::int64_t>(p);
    case kInt4: return load_be<std::int32_t>(p);
    case kInt2: return load_be<std::int16_t>(p);
    default: break;
  }
  throw StorageError(Errc::internal, "column " + std::to_string(column) + " is not an integer");
}

double Result::real(int row, int column) const {
  if (PQftype(result_.get(), column) != kFloat8)
    throw StorageError(Errc::internal, "column " + std::to_string(column) + " is not float8");
  return std::bit_cast<double>(load_be<std::uint64_t>(PQgetvalue(result_.get(), row, column)));
}

bool Result::boolean(int row, int column) const {
  if (PQftype(result_.get(), column) != kBool)
    throw StorageError(Errc::internal, "column " + std::to_string(column) + " is not boolean");
  return PQgetvalue(result_.get(), row, column)[0] != 0;
}

std::string Result::text(int row, int column) const {
  return {PQgetvalue(result_.get(), row, column),
          static_cast<std::size_t>(PQgetlength(result_.get(), row, column))};
}

std::span<const std::byte> Result::bytes(int row, int column) const {
  return {reinterpret_cast<const std::byte*>(PQgetvalue(result_.get(), row, column)),
          static_cast<std::size_t>(PQgetlength(result_.get(), row, column))};
}

std::optional<std::int64_t> Result::opt_int64(int row, int column) const {
  if (is_null(row, column)) return std::nullopt;
  return int64(row, column);
}

std::optional<double> Result::opt_real(int row, int column) const {
  if (is_null(row, column)) return std::nullopt;
  return real(row, column);
}

std::optional<std::string> Result::opt_text(int row, int column) const {
  if (is_null(row, column)) return std::nullopt;
  return text(row, column);
}

std::int64_t Result::affected() const {
  const char* n = PQcmdTuples(result_.get());
  return (n && *n) ? std::stoll(n) : 0;
}

// ---- Connection -----------------------------------------------------------------------------

Connection::Connection(std::string url, std::int32_t connect_timeout_s,
                       std::string application_name)
    : url_(std::move(url)),
      connect_timeout_s_(std::to_string(connect_timeout_s)),
      application_name_(std::move(application_name)) {
  connect();
}

void Connection::connect() {
  // The URL is expanded first; the keywords after it override what it says.
  // NOTICEs (e.g. "already exists, skipping") are noise in a server's log; warnings stay.
  const char* keywords[] = {"dbname", "connect_timeout", "application_name", "options", nullptr};
  const char* values[] = {url_.c_str(), connect_timeout_s_.c_str(), application_name_.c_str(),
                          "-c client_min_messages=warning", nullptr};
  conn_.reset(PQconnectdbParams(keywords, values, 1));
  if (!conn_) throw StorageError(Errc::io_error, "out of memory connecting to PostgreSQL");
  if (PQstatus(conn_.get()) != CONNECTION_OK) {
    std::string message = PQerrorMessage(conn_.get());
    while (!message.empty() && (message.back() == '\n' || message.back() == ' '))
      message.pop_back();
    conn_.reset();
    throw StorageError(Errc::io_error, "cannot connect to " + redact(url_) + ": " + message);
  }
}

void Connection::reconnect() { connect(); }

bool Connection::in_transaction() const {
  if (!ok()) return false;
  const PGTransactionStatusType status = PQtransactionStatus(conn_.get());
  return status == PQTRANS_INTRANS || status == PQTRANS_INERROR;
}

void Connection::fail(PGresult* result, std::string_view context) const {
  const char* state = result ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  std::string message = result ? PQresultErrorMessage(result) : "";
  if (message.empty() && conn_) message = PQerrorMessage(conn_.get());
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  const bool lost = !ok();
  if (result) PQclear(result);
  const Errc code = lost ? Errc::io_error : errc_from_sqlstate(state);
  throw StorageError(code, std::string(lost ? "database connection lost: " : "") + message +
                               " (" + std::string(context.substr(0, 80)) + ")");
}

void Connection::check(PGresult* result, std::string_view context) const {
  const ExecStatusType status = result ? PQresultStatus(result) : PGRES_FATAL_ERROR;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(result, context);
}

void Connection::exec(std::string_view sql) {
  if (!conn_) throw StorageError(Errc::io_error, "database connection lost (not reconnected)");
  const std::string statement(sql);
  PGresult* result = PQexec(conn_.get(), statement.c_str());
  check(result, sql);
  PQclear(result);
}

Result Connection::query(const std::string& sql, const Params& params) {
  if (!conn_) throw StorageError(Errc::io_error, "database connection lost (not reconnected)");
  const std::vector<const char*> values = params.values();
  PGresult* result = PQexecParams(conn_.get(), sql.c_str(), params.size(), params.types(),
                                  values.data(), params.lengths(), params.formats(), 1);
  check(result, sql);
  return Result(result);
}

void Connection::copy_in(const std::string& sql, std::string_view data) {
  if (!conn_) throw StorageError(Errc::io_error, "database connection lost (not reconnected)");
  PGresult* started = PQexec(conn_.get(), sql.c_str());
  if (!started || PQresultStatus(started) != PGRES_COPY_IN) fail(started, sql);
  PQclear(started);
  if (PQputCopyData(conn_.get(), data.data(), static_cast<int>(data.size())) != 1 ||
      PQputCopyEnd(conn_.get(), nullptr) != 1)
    fail(nullptr, sql);
  PGresult* result = PQgetResult(conn_.get());
  check(result, sql);
  PQclear(result);
  while (PGresult* extra = PQgetResult(conn_.get())) PQclear(extra);
}

std::string redact(const std::string& url) {
  // postgresql://user:secret@host/db -> postgresql://user:***@host/db
  const std::size_t scheme = url.find("://");
  if (scheme == std::string::npos) return url;
  const std::size_t at = url.find('@', scheme + 3);
  if (at == std::string::npos) return url;
  const std::size_t colon = url.find(':', scheme + 3);
  if (colon == std::string::npos || colon > at) return url;
  return url.substr(0, colon + 1) + "***" + url.substr(at);
}

}  // namespace pdr::storage::detail::pg
