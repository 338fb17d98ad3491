// Opening (pragmas, migrations, read-only fallback), admission of queued writes, and reads.
#include <unistd.h>

#include <cmath>
#include <system_error>

#include "pdr/storage/sha256.h"
#include "schema.h"
#include "sqlite_store_impl.h"

namespace pdr::storage {
namespace detail {
namespace {

constexpr const char* kDatabaseFile = "pdr.sqlite3";
constexpr std::int64_t kJournalSizeLimitBytes = 64 << 20;

/// file: URI with the characters SQLite's URI parser treats specially percent-encoded.
std::string uri_of(const std::filesystem::path& path, const char* parameters) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string uri = "file:";
  for (unsigned char c : path.string()) {
    if (c == '%' || c == '?' || c == '#' || c <= ' ' || c >= 0x7f) {
      uri += '%';
      uri += kHex[c >> 4];
      uri += kHex[c & 0xf];
    } else {
      uri += static_cast<char>(c);
    }
  }
  return uri + parameters;
}

void validate(const SqliteOptions& o) {
  const bool ok = o.busy_timeout_ms >= 0 && o.read_connections >= 1 &&
                  o.read_connections <= 64 && o.max_queued_records >= 1 &&
                  o.max_transaction_ms >= 1 && o.commit_interval_ms >= 0 &&
                  o.sample_linger_ms >= 0 && o.max_chunk_samples >= 1 && o.pose_linger_ms >= 0 &&
                  o.max_chunk_poses >= 1 && o.write_retry_ms >= 0 && o.max_page_count >= 0 &&
                  o.max_query_poses >= 1 && o.wal_autocheckpoint_pages >= 0;
  if (!ok) throw StorageError(Errc::invalid_argument, "SqliteOptions out of range");
}

/// Whether this process may write the file and create the -wal/-shm files beside it.
/// access() also answers EROFS for a read-only mount, even as root.
bool writable(const std::filesystem::path& file) {
  const std::filesystem::path dir = file.parent_path();
  if (::access(dir.c_str(), W_OK) != 0) return false;
  return !std::filesystem::exists(file) || ::access(file.c_str(), W_OK) == 0;
}

std::unique_ptr<Database> open_writer(const std::filesystem::path& file, const SqliteOptions& o) {
  auto db = std::make_unique<Database>(uri_of(file, ""), SQLITE_OPEN_READWRITE |
                                                             SQLITE_OPEN_CREATE |
                                                             SQLITE_OPEN_NOMUTEX);
  db->exec("PRAGMA busy_timeout = " + std::to_string(o.busy_timeout_ms));
  if (db->query_text("PRAGMA journal_mode = WAL") != "wal")
    throw StorageError(Errc::io_error, file.string() + ": cannot switch to WAL journal mode");
  db->exec(o.durability == Durability::power_loss ? "PRAGMA synchronous = FULL"
                                                  : "PRAGMA synchronous = NORMAL");
  db->exec("PRAGMA foreign_keys = ON");
  // The writer walks the tails of a few large B-trees; keep their pages in memory instead of
  // re-reading them from the WAL/file on every transaction.
  // db->exec("PRAGMA cache_size = -65536");
  db->exec("PRAGMA wal_autocheckpoint = " + std::to_string(o.wal_autocheckpoint_pages));
  db->exec("PRAGMA journal_size_limit = " + std::to_string(kJournalSizeLimitBytes));
  if (o.max_page_count > 0) db->exec("PRAGMA max_page_count = " + std::to_string(o.max_page_count));
  migrate(*db);
  return db;
}

/// Read-only opens: mode=ro first; a WAL file in a directory we cannot write has no -shm we
/// could create, so fall back to immutable=1 (then changes by other processes are not seen).
std::string read_only_uri(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file))
    throw StorageError(Errc::not_found, file.string() + " does not exist (read-only open)");
  for (const char* parameters : {"?mode=ro", "?mode=ro&immutable=1"}) {
    try {
      Database probe(uri_of(file, parameters), SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX);
      probe.query_int("PRAGMA user_version");
      return uri_of(file, parameters);
    } catch (const StorageError& error) {
      if (error.code() != Errc::io_error && error.code() != Errc::read_only) throw;
    }
  }
  throw StorageError(Errc::io_error, file.string() + ": cannot open read-only");
}

WriterSettings writer_settings(const SqliteOptions& o) {
  using std::chrono::milliseconds;
  WriterSettings s;
  s.max_transaction = milliseconds(o.max_transaction_ms);
  s.commit_interval = milliseconds(o.commit_interval_ms);
  s.sample_linger = milliseconds(o.sample_linger_ms);
  s.max_chunk_samples = static_cast<std::size_t>(o.max_chunk_samples);
  s.pose_linger = milliseconds(o.pose_linger_ms);
  s.max_chunk_poses = static_cast<std::size_t>(o.max_chunk_poses);
  s.write_retry = milliseconds(o.write_retry_ms);
  s.on_transaction = o.on_transaction;
  return s;
}


std::error_code refuse(Errc code) { return make_error_code(code); }

constexpr std::size_t kMaxIdBytes = 128;

bool valid_id(const std::string& id) { return !id.empty() && id.size() <= kMaxIdBytes; }

/// Runs `open`; a StorageError that does not name `file` is rethrown naming it (same code), so
/// that "file is not a database" says which file.
template <typename F>
auto naming_file(const std::filesystem::path& file, F&& open) {
  try {
    return open();
  } catch (const StorageError& e) {
    const std::string what = e.what();
    if (what.find(file.string()) != std::string::npos) throw;
    const std::string prefix = std::string(to_string(e.code())) + ": ";
    throw StorageError(e.code(), file.string() + ": " + (what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what));
  }
}

}  // namespace

SqliteStoreImpl::SqliteStoreImpl(const std::filesystem::path& data_dir,
                                 const SqliteOptions& options)
    : path_(data_dir / kDatabaseFile), options_(options), queue_(options.max_queued_records) {
  validate(options_);
  std::error_code ignored;
  std::filesystem::create_directories(data_dir, ignored);  // a read-only dir may exist already
  if (options_.exclusive_process && !options_.read_only && writable(path_)) {  // read-only: no writer to exclude
    std::filesystem::path lock_file = path_;
    lock_file += ".lock";
    lock_.emplace(lock_file, path_);
  }
  const ReadLimits limits{options_.max_query_poses};
  if (!options_.read_only && writable(path_)) {
    auto db = naming_file(path_, [&] { return open_writer(path_, options_); });
    readers_ = std::make_unique<ReaderPool>(uri_of(path_, ""), SQLITE_OPEN_READONLY |
                                                                   SQLITE_OPEN_NOMUTEX,
                                            options_.read_connections,
                                            options_.busy_timeout_ms, limits);
    writer_ = std::make_unique<Writer>(std::move(db), queue_, writer_settings(options_), health_,
                                       counters_);
    return;
  }
  health_.set_permanent(Errc::read_only);
  const std::string uri = naming_file(path_, [&] {
    std::string ro_uri = read_only_uri(path_);
    Database probe(ro_uri, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX);
    require_current_schema(probe);
    return ro_uri;
  });
  readers_ = std::make_unique<ReaderPool>(uri,
                                          SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX,
                                          options_.read_connections, options_.busy_timeout_ms,
                                          limits);
}

SqliteStoreImpl::~SqliteStoreImpl() {
  // Order matters: callbacks may still read while the writer drains; then the read-only
  // connections close; the write connection closes last, so that it checkpoints and removes
  // the WAL (a read-only connection cannot), leaving one self-contained file.
  if (writer_) writer_->stop();
  readers_.reset();
  writer_.reset();
}

std::error_code SqliteStoreImpl::admit(WriteItem item, bool data) {
  if (!writer_) return refuse(Errc::read_only);
  if (data)
    if (const Errc refusal = health_.refusal(Clock::now()); refusal != Errc::ok)
      return refuse(refusal);
  const Errc pushed = queue_.push(item);
  return pushed == Errc::ok ? std::error_code() : refuse(pushed);
}

std::error_code SqliteStoreImpl::create_session(NewSession session, CommitCallback done) {
  if (!valid_id(session.id) || !valid_id(session.device_id) ||
      !(session.sample_rate_hz > 0.0 && std::isfinite(session.sample_rate_hz)))
    return refuse(Errc::invalid_argument);
  std::string id = session.id;
  WriteItem item{std::move(id), CreateSessionOp{std::make_unique<NewSession>(std::move(session))},
                 std::move(done)};
  return admit(std::move(item), false);
}

std::error_code SqliteStoreImpl::update_session(std::string session_id, SessionUpdate update,
                                                CommitCallback done) {
  if (!valid_id(session_id)) return refuse(Errc::invalid_argument);
  WriteItem item{std::move(session_id),
                 UpdateSessionOp{std::make_unique<SessionUpdate>(std::move(update))},
                 std::move(done)};
  return admit(std::move(item), false);
}

std::error_code SqliteStoreImpl::append_samples(std::string session_id, std::int64_t seq,
                                                std::vector<ImuSample> samples,
                                                CommitCallback done) {
  // Non-finite values are kept as sent (bit-exact in the chunk): the estimator ignores such a
  // sample, and a replay of the stored raw data must see exactly what the live one saw.
  if (!valid_id(session_id) || seq < 0 || samples.empty()) return refuse(Errc::invalid_argument);
  const auto records = static_cast<std::int64_t>(samples.size());
  WriteItem item{std::move(session_id), SamplesOp{seq, std::move(samples)}, std::move(done), 0,
                 records};
  return admit(std::move(item), true);
}

std::error_code SqliteStoreImpl::append_poses(std::string session_id, std::int32_t revision,
                                              std::vector<Pose> poses, CommitCallback done) {
  if (!valid_id(session_id) || poses.empty()) return refuse(Errc::invalid_argument);
  const auto records = static_cast<std::int64_t>(poses.size());
  WriteItem item{std::move(session_id), PosesOp{revision, std::move(poses)}, std::move(done), 0,
                 records};
  return admit(std::move(item), true);
}

std::error_code SqliteStoreImpl::append_steps(std::string session_id, std::int32_t revision,
                                              std::vector<Step> steps, CommitCallback done) {
  if (!valid_id(session_id) || steps.empty()) return refuse(Errc::invalid_argument);
  const auto records = static_cast<std::int64_t>(steps.size());
  WriteItem item{std::move(session_id), StepsOp{revision, std::move(steps)}, std::move(done), 0,
                 records};
  return admit(std::move(item), true);
}

std::optional<SessionInfo> SqliteStoreImpl::get_session(const std::string& session_id) const {
  return with_reader([&](ReadConnection& c) { return c.get_session(session_id); });
}

SessionPage SqliteStoreImpl::list_sessions(const SessionFilter& filter) const {
  return with_reader([&](ReadConnection& c) { return c.list_sessions(filter); });
}

std::vector<SampleChunk> SqliteStoreImpl::read_samples(const std::string& session_id,
                                                       std::int64_t from_seq,
                                                       std::int64_t max_samples) const {
  return with_reader(
      [&](ReadConnection& c) { return c.read_samples(session_id, from_seq, max_samples); });
}

std::optional<std::int64_t> SqliteStoreImpl::last_sequence(const std::string& session_id) const {
  return with_reader([&](ReadConnection& c) { return c.last_sequence(session_id); });
}

Trajectory SqliteStoreImpl::read_trajectory(const TrajectoryQuery& query) const {
  return with_reader([&](ReadConnection& c) { return c.read_trajectory(query); });
}

std::optional<Pose> SqliteStoreImpl::latest_pose(const std::string& session_id,
                                                 std::optional<std::int32_t> revision) const {
  return with_reader([&](ReadConnection& c) { return c.latest_pose(session_id, revision); });
}

std::vector<Step> SqliteStoreImpl::read_steps(const std::string& session_id,
                                              std::optional<std::int32_t> revision,
                                              std::optional<std::int64_t> from_t_us,
                                              std::optional<std::int64_t> to_t_us) const {
  return with_reader(
      [&](ReadConnection& c) { return c.read_steps(session_id, revision, from_t_us, to_t_us); });
}

std::vector<RevisionInfo> SqliteStoreImpl::list_revisions(const std::string& session_id) const {
  return with_reader([&](ReadConnection& c) { return c.list_revisions(session_id); });
}

std::optional<TokenInfo> SqliteStoreImpl::authenticate(std::string_view secret) const {
  if (secret.empty()) return std::nullopt;
  const Sha256Digest digest = sha256(secret);
  const std::string_view hash(reinterpret_cast<const char*>(digest.data()), digest.size());
  auto token = with_reader([&](ReadConnection& c) { return c.token_by_hash(hash); });
  if (token && token->revoked_unix_us) return std::nullopt;
  return token;
}

std::vector<TokenInfo> SqliteStoreImpl::list_tokens() const {
  return with_reader([&](ReadConnection& c) { return c.list_tokens(); });
}

bool SqliteStoreImpl::set_after_callbacks(std::function<void()> hook) {
  if (!writer_) return false;  // read-only: no writes, no callbacks
  writer_->set_after_callbacks(std::move(hook));
  return true;
}

std::string SqliteStoreImpl::integrity_check() const {
  return with_reader([&](ReadConnection& c) { return c.integrity_check(); });
}

StoreStats SqliteStoreImpl::stats() const {
  StoreStats s;
  const Errc error = health_.last_error();
  s.writable = writer_ != nullptr && error == Errc::ok;
  s.write_error = s.writable ? "" : to_string(writer_ ? error : Errc::read_only);
  s.queued_records = queue_.depth();
  s.max_queued_records = queue_.max_records();
  s.transactions = counters_.transactions.load();
  s.failed_transactions = counters_.failed_transactions.load();
  s.samples_committed = counters_.samples.load();
  s.poses_committed = counters_.poses.load();
  return s;
}

}  // namespace detail

std::unique_ptr<SqliteStore> open_sqlite_store(const std::filesystem::path& data_dir,
                                               const SqliteOptions& options) {
  return std::make_unique<detail::SqliteStoreImpl>(data_dir, options);
}

std::int32_t sqlite_schema_version() { return detail::latest_schema_version(); }

}  // namespace pdr::storage
