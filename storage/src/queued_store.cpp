#include "queued_store.h"

#include <cmath>
#include <system_error>

#include "pdr/storage/postgres_store.h"
#include "pdr/storage/sha256.h"
#include "pdr/storage/sqlite_store.h"

namespace pdr::storage::detail {
namespace {

std::error_code refuse(Errc code) { return make_error_code(code); }

constexpr std::size_t kMaxIdBytes = 128;

bool valid_id(const std::string& id) { return !id.empty() && id.size() <= kMaxIdBytes; }

}  // namespace

void validate(const BatchingOptions& o) {
  const bool ok = o.read_connections >= 1 && o.read_connections <= 64 &&
                  o.max_queued_records >= 1 && o.max_transaction_ms >= 1 &&
                  o.commit_interval_ms >= 0 && o.sample_linger_ms >= 0 &&
                  o.max_chunk_samples >= 1 && o.pose_linger_ms >= 0 && o.max_chunk_poses >= 1 &&
                  o.write_retry_ms >= 0 && o.max_query_poses >= 1;
  if (!ok) throw StorageError(Errc::invalid_argument, "storage batching options out of range");
}

WriterSettings writer_settings(const BatchingOptions& o) {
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

template <class Interface>
QueuedStore<Interface>::QueuedStore(const BatchingOptions& options)
    : settings_((validate(options), writer_settings(options))),
      queue_(options.max_queued_records) {}

template <class Interface>
QueuedStore<Interface>::~QueuedStore() {
  close();
}

template <class Interface>
void QueuedStore<Interface>::close() {
  // Order matters: callbacks may still read while the writer drains; then the read
  // connections close; the write connection closes last (SQLite: so that it checkpoints and
  // removes the WAL, which a read-only connection cannot, leaving one self-contained file).
  if (writer_) writer_->stop();
  readers_.reset();
  writer_.reset();
}

template <class Interface>
void QueuedStore<Interface>::start(std::unique_ptr<ReaderPool> readers,
                                   std::unique_ptr<WriterSql> sql) {
  readers_ = std::move(readers);
  if (!sql) {
    health_.set_permanent(Errc::read_only);
    return;
  }
  writer_ = std::make_unique<Writer>(std::move(sql), queue_, settings_, health_, counters_);
}

template <class Interface>
std::error_code QueuedStore<Interface>::admit(WriteItem item, bool data) {
  if (!writer_) return refuse(Errc::read_only);
  if (data)
    if (const Errc refusal = health_.refusal(Clock::now()); refusal != Errc::ok)
      return refuse(refusal);
  const Errc pushed = queue_.push(item);
  return pushed == Errc::ok ? std::error_code() : refuse(pushed);
}

template <class Interface>
std::error_code QueuedStore<Interface>::create_session(NewSession session, CommitCallback done) {
  if (!valid_id(session.id) || !valid_id(session.device_id) ||
      !(session.sample_rate_hz > 0.0 && std::isfinite(session.sample_rate_hz)))
    return refuse(Errc::invalid_argument);
  std::string id = session.id;
  WriteItem item{std::move(id), CreateSessionOp{std::make_unique<NewSession>(std::move(session))},
                 std::move(done)};
  return admit(std::move(item), false);
}

template <class Interface>
std::error_code QueuedStore<Interface>::update_session(std::string session_id, SessionUpdate update,
                                                CommitCallback done) {
  if (!valid_id(session_id)) return refuse(Errc::invalid_argument);
  WriteItem item{std::move(session_id),
                 UpdateSessionOp{std::make_unique<SessionUpdate>(std::move(update))},
                 std::move(done)};
  return admit(std::move(item), false);
}

template <class Interface>
std::error_code QueuedStore<Interface>::append_samples(std::string session_id, std::int64_t seq,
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

template <class Interface>
std::error_code QueuedStore<Interface>::append_poses(std::string session_id, std::int32_t revision,
                                              std::vector<Pose> poses, CommitCallback done) {
  if (!valid_id(session_id) || poses.empty()) return refuse(Errc::invalid_argument);
  const auto records = static_cast<std::int64_t>(poses.size());
  WriteItem item{std::move(session_id), PosesOp{revision, std::move(poses)}, std::move(done), 0,
                 records};
  return admit(std::move(item), true);
}

template <class Interface>
std::error_code QueuedStore<Interface>::append_steps(std::string session_id, std::int32_t revision,
                                              std::vector<Step> steps, CommitCallback done) {
  if (!valid_id(session_id) || steps.empty()) return refuse(Errc::invalid_argument);
  const auto records = static_cast<std::int64_t>(steps.size());
  WriteItem item{std::move(session_id), StepsOp{revision, std::move(steps)}, std::move(done), 0,
                 records};
  return admit(std::move(item), true);
}

template <class Interface>
std::optional<SessionInfo> QueuedStore<Interface>::get_session(const std::string& session_id) const {
  return with_reader([&](ReadConnection& c) { return c.get_session(session_id); });
}

template <class Interface>
SessionPage QueuedStore<Interface>::list_sessions(const SessionFilter& filter) const {
  return with_reader([&](ReadConnection& c) { return c.list_sessions(filter); });
}

template <class Interface>
std::vector<SampleChunk> QueuedStore<Interface>::read_samples(const std::string& session_id,
                                                       std::int64_t from_seq,
                                                       std::int64_t max_samples) const {
  return with_reader(
      [&](ReadConnection& c) { return c.read_samples(session_id, from_seq, max_samples); });
}

template <class Interface>
std::optional<std::int64_t> QueuedStore<Interface>::last_sequence(const std::string& session_id) const {
  return with_reader([&](ReadConnection& c) { return c.last_sequence(session_id); });
}

template <class Interface>
Trajectory QueuedStore<Interface>::read_trajectory(const TrajectoryQuery& query) const {
  return with_reader([&](ReadConnection& c) { return c.read_trajectory(query); });
}

template <class Interface>
std::optional<Pose> QueuedStore<Interface>::latest_pose(const std::string& session_id,
                                                 std::optional<std::int32_t> revision) const {
  return with_reader([&](ReadConnection& c) { return c.latest_pose(session_id, revision); });
}

template <class Interface>
std::vector<Step> QueuedStore<Interface>::read_steps(const std::string& session_id,
                                              std::optional<std::int32_t> revision,
                                              std::optional<std::int64_t> from_t_us,
                                              std::optional<std::int64_t> to_t_us) const {
  return with_reader(
      [&](ReadConnection& c) { return c.read_steps(session_id, revision, from_t_us, to_t_us); });
}

template <class Interface>
std::vector<RevisionInfo> QueuedStore<Interface>::list_revisions(const std::string& session_id) const {
  return with_reader([&](ReadConnection& c) { return c.list_revisions(session_id); });
}

template <class Interface>
std::optional<TokenInfo> QueuedStore<Interface>::authenticate(std::string_view secret) const {
  if (secret.empty()) return std::nullopt;
  const Sha256Digest digest = sha256(secret);
  const std::string_view hash(reinterpret_cast<const char*>(digest.data()), digest.size());
  auto token = with_reader([&](ReadConnection& c) { return c.token_by_hash(hash); });
  if (token && token->revoked_unix_us) return std::nullopt;
  return token;
}

template <class Interface>
std::vector<TokenInfo> QueuedStore<Interface>::list_tokens() const {
  return with_reader([&](ReadConnection& c) { return c.list_tokens(); });
}

template <class Interface>
StoreStats QueuedStore<Interface>::stats() const {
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

template <class Interface>
bool QueuedStore<Interface>::set_after_callbacks(std::function<void()> hook) {
  if (!writer_) return false;  // read-only: no writes, no callbacks
  writer_->set_after_callbacks(std::move(hook));
  return true;
}

template class QueuedStore<SqliteStore>;
template class QueuedStore<PostgresStore>;

}  // namespace pdr::storage::detail
