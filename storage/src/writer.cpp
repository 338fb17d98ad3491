#include "writer.h"

#include <algorithm>

namespace pdr::storage::detail {
namespace {

constexpr std::size_t kItemsPerTimeCheck = 64;
constexpr auto kSweepInterval = std::chrono::seconds(60);
constexpr auto kIdleSessionAge = std::chrono::minutes(5);

/// Errors that belong to one item; anything else fails the whole transaction.
bool is_item_error(Errc code) {
  return code == Errc::not_found || code == Errc::conflict || code == Errc::invalid_argument ||
         code == Errc::sequence_gap || code == Errc::too_large;
}

/// Failures that say "the file cannot take writes now": refuse new ones for a while.
bool trips_health(Errc code) {
  return code == Errc::disk_full || code == Errc::read_only || code == Errc::io_error ||
         code == Errc::corrupt;
}

}  // namespace

Errc WriteHealth::refusal(Clock::time_point now) const {
  const auto code = static_cast<Errc>(error_.load());
  if (code == Errc::ok) return Errc::ok;
  if (permanent_.load()) return code;
  return now.time_since_epoch().count() < refuse_until_.load() ? code : Errc::ok;
}

void WriteHealth::set_permanent(Errc code) {
  permanent_ = true;
  error_ = static_cast<int>(code);
}

void WriteHealth::on_failure(Errc code, Clock::time_point retry_at) {
  refuse_until_ = retry_at.time_since_epoch().count();
  error_ = static_cast<int>(code);
}

void WriteHealth::on_success(Clock::time_point now) {
  if (!permanent_.load() && now.time_since_epoch().count() >= refuse_until_.load()) error_ = 0;
}

std::optional<Clock::time_point> WriteHealth::probe_at() const {
  if (error_.load() == 0 || permanent_.load()) return std::nullopt;
  return Clock::time_point(Clock::duration(refuse_until_.load()));
}

Writer::Writer(std::unique_ptr<WriterSql> sql, WriteQueue& queue, const WriterSettings& settings,
               WriteHealth& health, WriterCounters& counters)
    : sql_(std::move(sql)),
      queue_(queue),
      settings_(settings),
      health_(health),
      counters_(counters),
      next_sweep_(Clock::now() + kSweepInterval),
      thread_([this] { run(); }) {}

Writer::~Writer() { stop(); }

void Writer::stop() {
  queue_.stop();
  if (thread_.joinable()) thread_.join();
}

void Writer::set_query_only(bool query_only) {
  std::future<void> applied;
  {
    std::lock_guard lock(request_mutex_);
    query_only_request_.emplace(query_only, std::promise<void>());
    applied = query_only_request_->second.get_future();
  }
  queue_.interrupt();
  applied.get();
}

void Writer::set_after_callbacks(std::function<void()> hook) {
  std::lock_guard lock(request_mutex_);
  after_callbacks_ = std::make_shared<const std::function<void()>>(std::move(hook));
}

void Writer::apply_query_only_request() {
  std::lock_guard lock(request_mutex_);
  if (!query_only_request_) return;
  try {
    sql_->set_query_only(query_only_request_->first);
    query_only_request_->second.set_value();
  } catch (...) {
    query_only_request_->second.set_exception(std::current_exception());
  }
  query_only_request_.reset();
}

void Writer::run() {
  thread_id_ = std::this_thread::get_id();
  Clock::time_point last_commit = Clock::now() - settings_.commit_interval;
  for (;;) {
    // Items left over from a transaction that ran out of time go first, without waiting.
    if (next_item_ >= batch_.size() && !queue_.wait(next_deadline())) break;
    apply_query_only_request();
    // Pacing: let items gather for a moment, so that a transaction carries many.
    const Clock::time_point earliest = last_commit + settings_.commit_interval;
    if (Clock::now() < earliest && !queue_.stopped()) std::this_thread::sleep_until(earliest);
    run_transaction();
    last_commit = Clock::now();
    if (auto probe = health_.probe_at(); probe && Clock::now() >= *probe) run_probe();
    sweep_idle(Clock::now());
  }
  // Stopped and drained: write what still lingers, so every callback runs before we exit.
  apply_query_only_request();
  txn_start_ = Clock::now();
  try {
    WriteTransaction transaction(*sql_);
    flush_all();
    transaction.commit();
    commit_succeeded();
  } catch (const StorageError& error) {
    fail_everything(error.code());
  } catch (const std::exception&) {
    fail_everything(Errc::internal);
  }
}

void Writer::run_transaction() {
  const Clock::time_point start = Clock::now();
  if (next_item_ >= batch_.size()) {
    queue_.pop_all(batch_);
    next_item_ = 0;
  }
  if (batch_.empty() && !anything_due(start)) return;
  txn_start_ = start;
  try {
    WriteTransaction transaction(*sql_);
    apply_items(start + settings_.max_transaction);
    flush_due(queue_.stopped() ? Clock::time_point::max() : Clock::now());
    transaction.commit();
  } catch (const StorageError& error) {
    fail_everything(error.code());
    return;
  } catch (const std::exception&) {
    fail_everything(Errc::internal);
    return;
  }
  commit_succeeded();
}

void Writer::apply_items(Clock::time_point deadline) {
  for (std::size_t applied = 0;; ++applied) {
    if (next_item_ >= batch_.size()) {
      queue_.pop_all(batch_);
      next_item_ = 0;
      if (batch_.empty()) return;
    }
    if (applied % kItemsPerTimeCheck == 0 && applied > 0 && Clock::now() >= deadline) return;
    WriteItem& item = batch_[next_item_++];
    applied_records_ += item.records;
    const auto* task = std::get_if<TaskOp>(&item.op);
    const bool ends = task && task->ends_transaction;
    apply(item);
    if (ends) return;
  }
}

void Writer::apply(WriteItem& item) {
  // The completion is registered before any SQL runs, so a failure anywhere reaches it.
  const std::size_t slot = work_.size();
  work_.push_back({item.ticket, std::move(item.done), {}});
  if (auto* samples = std::get_if<SamplesOp>(&item.op)) return apply_samples(item, *samples, slot);
  if (auto* poses = std::get_if<PosesOp>(&item.op)) return apply_poses(item, *poses, slot);
  if (auto* steps = std::get_if<StepsOp>(&item.op)) return apply_steps(item, *steps, slot);
  apply_control(item, slot);
}

void Writer::apply_samples(WriteItem& item, SamplesOp& op, std::size_t slot) {
  SessionState* state = state_of(item.session_id);
  if (!state) {
    work_[slot].result = make_error_code(Errc::not_found);
    return;
  }
  OpenSamples& open = state->samples;
  const std::optional<std::int64_t> tail = tail_seq(*state);
  if (tail && op.seq <= *tail) {
    // A re-send: acknowledge it together with the batch that holds it.
    if (open.generation != 0 && op.seq >= open.first_seq)
      open.completions.push_back(std::move(work_[slot]));
    return;
  }
  if (tail && op.seq != *tail + 1) {
    work_[slot].result = make_error_code(Errc::sequence_gap);
    return;
  }
  if (open.generation != 0 && open.sample_count + op.samples.size() > settings_.max_chunk_samples)
    write_samples(*state);
  if (open.generation == 0) {
    open.first_seq = op.seq;
    open.generation = next_generation_++;
    due_samples_.push_back({Clock::now() + settings_.sample_linger,
                            sessions_.find(item.session_id)->second, 0, open.generation});
  }
  open.last_seq = op.seq;
  open.sample_count += op.samples.size();
  open.batches.push_back(std::move(op.samples));
  open.completions.push_back(std::move(work_[slot]));
  if (open.sample_count >= settings_.max_chunk_samples) write_samples(*state);
}

void Writer::apply_poses(WriteItem& item, PosesOp& op, std::size_t slot) {
  SessionState* state = state_of(item.session_id);
  PoseStream* stream = state ? pose_stream(*state, op.revision) : nullptr;
  if (!stream) {
    work_[slot].result = make_error_code(Errc::not_found);
    return;
  }
  const std::size_t before = stream->open.size();
  for (const Pose& pose : op.poses) {
    if (stream->last_t_us && pose.t_us <= *stream->last_t_us) continue;  // re-sent
    stream->open.push_back(pose);
    stream->last_t_us = pose.t_us;
  }
  if (stream->open.size() == before) return;  // nothing new: done when this commits
  if (stream->generation == 0) {
    stream->generation = next_generation_++;
    due_poses_.push_back({Clock::now() + settings_.pose_linger,
                          sessions_.find(item.session_id)->second, op.revision,
                          stream->generation});
  }
  stream->completions.push_back(std::move(work_[slot]));
  if (stream->open.size() >= settings_.max_chunk_poses) write_poses(*state, op.revision, *stream);
}

void Writer::apply_steps(WriteItem& item, StepsOp& op, std::size_t slot) {
  SessionState* state = state_of(item.session_id);
  if (!state || !pose_stream(*state, op.revision)) {
    work_[slot].result = make_error_code(Errc::not_found);
    return;
  }
  sql_->insert_steps(state->pk, op.revision, op.steps);
}

void Writer::apply_control(WriteItem& item, std::size_t slot) {
  FlushScope flush = FlushScope::session;
  if (const auto* task = std::get_if<TaskOp>(&item.op)) flush = task->flush;
  if (flush == FlushScope::all) flush_all();
  if (flush == FlushScope::session && !item.session_id.empty())
    if (SessionState* state = state_of(item.session_id)) flush_session(*state);
  // A savepoint undoes just this item if it fails on its own (unknown id, duplicate, ...).
  sql_->savepoint();
  try {
    run_control(item);
    sql_->release();
  } catch (const StorageError& error) {
    if (!is_item_error(error.code())) throw;
    sql_->rollback_to_savepoint();
    work_[slot].result = error.error_code();
  }
}

void Writer::run_control(WriteItem& item) {
  if (auto* create = std::get_if<CreateSessionOp>(&item.op)) {
    auto state = std::make_shared<SessionState>();
    state->pk = sql_->insert_session(*create->session);
    state->last_used = Clock::now();
    state->poses[kLiveRevision] = PoseStream{};
    sessions_[item.session_id] = std::move(state);
    return;
  }
  if (auto* update = std::get_if<UpdateSessionOp>(&item.op)) {
    if (!sql_->update_session(session_pk(item.session_id), *update->update))
      throw StorageError(Errc::not_found, "session " + item.session_id);
    // A finished session takes no more appends: free its cache entry now.
    if (update->update->status && *update->update->status == SessionStatus::closed)
      forget_session(item.session_id);
    return;
  }
  std::get<TaskOp>(item.op).run(*this);
}

void Writer::commit_succeeded() {
  queue_.release(applied_records_);
  applied_records_ = 0;
  counters_.transactions += 1;
  counters_.samples += txn_samples_;
  counters_.poses += txn_poses_;
  report_transaction(Errc::ok, work_.size());
  txn_samples_ = txn_poses_ = 0;
  health_.on_success(Clock::now());
  invoke(work_);
}

void Writer::report_transaction(Errc code, std::size_t completions) const {
  if (!settings_.on_transaction) return;
  TransactionReport report;
  report.duration = std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - txn_start_);
  report.samples = code == Errc::ok ? txn_samples_ : 0;
  report.poses = code == Errc::ok ? txn_poses_ : 0;
  report.completions = completions;
  report.error = code;
  settings_.on_transaction(report);
}

void Writer::fail_everything(Errc code) {
  counters_.failed_transactions += 1;
  report_transaction(code, work_.size());
  txn_samples_ = txn_poses_ = 0;
  if (trips_health(code)) health_.on_failure(code, Clock::now() + settings_.write_retry);
  // Everything not committed fails: this transaction's items, every open chunk, and the rest
  // of the popped batch (retrying it at once would spin on a BEGIN that keeps failing).
  const std::error_code error = make_error_code(code);
  std::vector<Completion> failed = std::move(work_);
  work_.clear();
  for (auto& [id, state] : sessions_) {
    for (auto& c : state->samples.completions) failed.push_back(std::move(c));
    for (auto& [revision, stream] : state->poses)
      for (auto& c : stream.completions) failed.push_back(std::move(c));
  }
  for (; next_item_ < batch_.size(); ++next_item_) {
    applied_records_ += batch_[next_item_].records;
    failed.push_back({batch_[next_item_].ticket, std::move(batch_[next_item_].done), {}});
  }
  queue_.release(applied_records_);
  applied_records_ = 0;
  for (auto& c : failed) c.result = error;
  // The cache may describe rows that just rolled back: rebuild it from the file on demand.
  sessions_.clear();
  due_samples_.clear();
  due_poses_.clear();
  invoke(failed);
}

void Writer::invoke(std::vector<Completion>& completions) {
  std::sort(completions.begin(), completions.end(),
            [](const Completion& a, const Completion& b) { return a.ticket < b.ticket; });
  for (auto& c : completions) {
    if (!c.done) continue;
    try {
      c.done(c.result);
    } catch (...) {
      // A throwing callback must not take the writer (and every other session) down.
    }
  }
  completions.clear();
  std::shared_ptr<const std::function<void()>> hook;
  {
    std::lock_guard lock(request_mutex_);
    hook = after_callbacks_;
  }
  if (hook && *hook) {
    try {
      (*hook)();
    } catch (...) {
      // As a callback: the writer goes on.
    }
  }
}

void Writer::run_probe() {
  try {
    WriteTransaction transaction(*sql_);
    sql_->probe();
    transaction.commit();
    health_.on_success(Clock::now());
  } catch (const StorageError& error) {
    health_.on_failure(error.code(), Clock::now() + settings_.write_retry);
  }
}

void Writer::sweep_idle(Clock::time_point now) {
  if (now < next_sweep_) return;
  next_sweep_ = now + kSweepInterval;
  std::erase_if(sessions_, [&](const auto& entry) {
    const SessionState& state = *entry.second;
    const bool pending =
        state.samples.generation != 0 ||
        std::any_of(state.poses.begin(), state.poses.end(),
                    [](const auto& stream) { return stream.second.generation != 0; });
    return !pending && now - state.last_used > kIdleSessionAge;
  });
}

std::optional<Clock::time_point> Writer::next_deadline() const {
  std::optional<Clock::time_point> deadline = health_.probe_at();
  auto consider = [&](const std::deque<Due>& due) {
    if (!due.empty() && (!deadline || due.front().at < *deadline)) deadline = due.front().at;
  };
  consider(due_samples_);
  consider(due_poses_);
  return deadline;
}

bool Writer::anything_due(Clock::time_point now) const {
  return (!due_samples_.empty() && due_samples_.front().at <= now) ||
         (!due_poses_.empty() && due_poses_.front().at <= now);
}

Writer::SessionState* Writer::state_of(const std::string& session_id) {
  auto found = sessions_.find(session_id);
  if (found == sessions_.end()) {
    const std::optional<std::int64_t> pk = sql_->session_pk(session_id);
    if (!pk) return nullptr;
    auto state = std::make_shared<SessionState>();
    state->pk = *pk;
    state->last_seq = sql_->last_sample_seq(*pk);
    found = sessions_.emplace(session_id, std::move(state)).first;
  }
  found->second->last_used = Clock::now();
  return found->second.get();
}

Writer::PoseStream* Writer::pose_stream(SessionState& state, std::int32_t revision) {
  auto found = state.poses.find(revision);
  if (found == state.poses.end()) {
    if (!sql_->revision_exists(state.pk, revision)) return nullptr;
    PoseStream stream;
    stream.last_t_us = sql_->last_pose_t_us(state.pk, revision);
    found = state.poses.emplace(revision, std::move(stream)).first;
  }
  return &found->second;
}

std::optional<std::int64_t> Writer::tail_seq(const SessionState& state) const {
  if (state.samples.generation != 0) return state.samples.last_seq;
  return state.last_seq;
}

void Writer::write_samples(SessionState& state) {
  OpenSamples& open = state.samples;
  if (open.generation == 0) return;
  sql_->insert_sample_chunk(state.pk, open.first_seq, open.last_seq, open.batches);
  txn_samples_ += static_cast<std::int64_t>(open.sample_count);
  state.last_seq = open.last_seq;
  for (auto& c : open.completions) work_.push_back(std::move(c));
  open.batches.clear();
  open.completions.clear();
  open.sample_count = 0;
  open.generation = 0;
}

void Writer::write_poses(SessionState& state, std::int32_t revision, PoseStream& stream) {
  const std::span<const Pose> all(stream.open);
  for (std::size_t at = 0; at < all.size(); at += settings_.max_chunk_poses)
    sql_->insert_pose_chunk(state.pk, revision,
                           all.subspan(at, std::min(settings_.max_chunk_poses, all.size() - at)));
  txn_poses_ += static_cast<std::int64_t>(all.size());
  for (auto& c : stream.completions) work_.push_back(std::move(c));
  stream.open.clear();
  stream.completions.clear();
  stream.generation = 0;
}

void Writer::flush_session(SessionState& state) {
  write_samples(state);
  for (auto& [revision, stream] : state.poses)
    if (stream.generation != 0) write_poses(state, revision, stream);
}

void Writer::flush_all() {
  for (auto& [id, state] : sessions_) flush_session(*state);
  due_samples_.clear();
  due_poses_.clear();
}

void Writer::flush_due(Clock::time_point now) {
  while (!due_samples_.empty() && due_samples_.front().at <= now) {
    const Due due = std::move(due_samples_.front());
    due_samples_.pop_front();
    if (auto state = due.session.lock(); state && state->samples.generation == due.generation)
      write_samples(*state);
  }
  while (!due_poses_.empty() && due_poses_.front().at <= now) {
    const Due due = std::move(due_poses_.front());
    due_poses_.pop_front();
    auto state = due.session.lock();
    if (!state) continue;
    auto stream = state->poses.find(due.revision);
    if (stream != state->poses.end() && stream->second.generation == due.generation)
      write_poses(*state, due.revision, stream->second);
  }
}

std::int64_t Writer::session_pk(const std::string& session_id) {
  if (SessionState* state = state_of(session_id)) return state->pk;
  throw StorageError(Errc::not_found, "session " + session_id);
}

void Writer::forget_session(const std::string& session_id) { sessions_.erase(session_id); }

}  // namespace pdr::storage::detail
