// Blocking writes: each is a task run inside the writer's transaction; the caller waits for
// its commit. They share the queue (and its bound) with ingest, so they are ordered with it.
#include <chrono>
#include <future>

#include "pdr/storage/sha256.h"
#include "random.h"
#include "pdr/storage/postgres_store.h"
#include "pdr/storage/sqlite_store.h"
#include "queued_store.h"

namespace pdr::storage::detail {
namespace {

/// Sessions handled per retention transaction: long deletes must not stall ingest.
constexpr std::int64_t kRetentionBatch = 16;
constexpr std::int64_t kMicrosecondsPerDay = 86'400'000'000;

std::int64_t now_unix_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

template <class Interface>
void QueuedStore<Interface>::run_blocking(const std::string& session_id, FlushScope flush,
                                   bool ends_transaction, std::function<void(TaskContext&)> task) {
  if (writer_ && writer_->on_writer_thread())
    throw StorageError(Errc::internal, "blocking Store call from a commit callback");
  // The task's own error keeps its message; the callback alone only knows the code.
  auto task_error = std::make_shared<std::optional<StorageError>>();
  auto committed = std::make_shared<std::promise<std::error_code>>();
  std::future<std::error_code> result = committed->get_future();
  TaskOp op{[task = std::move(task), task_error](TaskContext& context) {
              try {
                task(context);
              } catch (const StorageError& error) {
                *task_error = error;
                throw;
              }
            },
            flush, ends_transaction};
  WriteItem item{session_id, std::move(op),
                 [committed](std::error_code ec) { committed->set_value(ec); }};
  if (const std::error_code refused = admit(std::move(item), false))
    throw StorageError(errc_of(refused), "write refused");
  const std::error_code ec = result.get();
  if (!ec) return;
  if (*task_error && task_error->value().code() == errc_of(ec)) throw task_error->value();
  throw StorageError(errc_of(ec), "transaction failed");
}

template <class Interface>
void QueuedStore<Interface>::flush() {
  run_blocking("", FlushScope::all, true, [](TaskContext&) {});
}

template <class Interface>
bool QueuedStore<Interface>::delete_session(const std::string& session_id) {
  bool existed = false;
  run_blocking(session_id, FlushScope::session, false, [&](TaskContext& context) {
    const std::optional<std::int64_t> pk = context.sql().session_pk(session_id);
    if (!pk) return;
    existed = context.sql().delete_session(*pk);
    context.forget_session(session_id);
  });
  return existed;
}

template <class Interface>
std::int32_t QueuedStore<Interface>::create_revision(const std::string& session_id,
                                              const std::string& estimator_mode,
                                              const std::string& settings_json) {
  std::int32_t revision = 0;
  run_blocking(session_id, FlushScope::none, false, [&](TaskContext& context) {
    revision = context.sql().insert_revision(context.session_pk(session_id), now_unix_us(),
                                             estimator_mode, settings_json);
  });
  return revision;
}

template <class Interface>
void QueuedStore<Interface>::set_current_revision(const std::string& session_id,
                                           std::int32_t revision) {
  run_blocking(session_id, FlushScope::session, false, [&](TaskContext& context) {
    const std::int64_t pk = context.session_pk(session_id);
    if (!context.sql().revision_exists(pk, revision))
      throw StorageError(Errc::not_found, "revision " + std::to_string(revision) +
                                              " of session " + session_id);
    context.sql().set_current_revision(pk, revision);
  });
}

template <class Interface>
bool QueuedStore<Interface>::delete_revision(const std::string& session_id, std::int32_t revision) {
  bool existed = false;
  run_blocking(session_id, FlushScope::session, false, [&](TaskContext& context) {
    const std::int64_t pk = context.session_pk(session_id);
    if (context.sql().current_revision(pk) == revision)
      throw StorageError(Errc::conflict, "revision " + std::to_string(revision) +
                                             " is the current one of session " + session_id);
    existed = context.sql().delete_revision(pk, revision);
    context.forget_session(session_id);  // drops its cached pose stream of that revision
  });
  return existed;
}

template <class Interface>
RetentionReport QueuedStore<Interface>::apply_retention(const RetentionPolicy& policy,
                                                 std::int64_t now_unix_us) {
  RetentionReport report;
  bool more = policy.session_max_age_days.has_value();
  while (more) {
    const std::int64_t cutoff = now_unix_us - *policy.session_max_age_days * kMicrosecondsPerDay;
    run_blocking("", FlushScope::none, true, [&](TaskContext& context) {
      const auto doomed = context.sql().sessions_ended_before(cutoff, kRetentionBatch);
      for (const auto& session : doomed) {
        context.sql().delete_session(session.pk);
        context.forget_session(session.id);
      }
      report.sessions_deleted += static_cast<std::int64_t>(doomed.size());
      more = static_cast<std::int64_t>(doomed.size()) == kRetentionBatch;
    });
  }
  more = policy.raw_max_age_days.has_value();
  while (more) {
    const std::int64_t cutoff = now_unix_us - *policy.raw_max_age_days * kMicrosecondsPerDay;
    run_blocking("", FlushScope::none, true, [&](TaskContext& context) {
      const auto purged = context.sql().raw_to_purge_before(cutoff, kRetentionBatch);
      for (const auto& session : purged) {
        context.sql().purge_raw(session.pk, now_unix_us);
        context.forget_session(session.id);
      }
      report.sessions_raw_purged += static_cast<std::int64_t>(purged.size());
      more = static_cast<std::int64_t>(purged.size()) == kRetentionBatch;
    });
  }
  return report;
}

template <class Interface>
CreatedToken QueuedStore<Interface>::create_token(const NewToken& token) {
  if (token.device_id && token.device_id->empty())
    throw StorageError(Errc::invalid_argument, "empty device id for a token");
  CreatedToken created;
  created.secret = "pdr_" + random_hex(32);
  created.info.id = random_hex(8);
  created.info.scope = token.scope;
  created.info.device_id = token.device_id;
  created.info.label = token.label;
  created.info.created_unix_us = now_unix_us();
  const Sha256Digest hash = sha256(created.secret);
  run_blocking("", FlushScope::none, false,
               [&](TaskContext& context) { context.sql().insert_token(created.info, hash); });
  return created;
}

template <class Interface>
bool QueuedStore<Interface>::revoke_token(const std::string& token_id) {
  bool revoked = false;
  run_blocking("", FlushScope::none, false, [&](TaskContext& context) {
    revoked = context.sql().revoke_token(token_id, now_unix_us());
  });
  return revoked;
}

template <class Interface>
void QueuedStore<Interface>::set_query_only(bool query_only) {
  if (!writer_) throw StorageError(Errc::read_only, "store opened read-only");
  if (writer_->on_writer_thread())
    throw StorageError(Errc::internal, "blocking Store call from a commit callback");
  if (query_only) flush();  // what is queued before the switch still commits
  writer_->set_query_only(query_only);
}


template class QueuedStore<SqliteStore>;
template class QueuedStore<PostgresStore>;

}  // namespace pdr::storage::detail
