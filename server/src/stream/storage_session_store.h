// The server's SessionStore on a pdr::storage::Store (SQLite today, any backend of that seam
// tomorrow): sessions, raw sample batches, poses and steps of the live revision.
// Thread safety: as Store (any thread); no call blocks on disk, everything is queued.
// Commits: storage runs a transaction's callbacks one by one on its writer thread; this store
// gathers a session's frame commits there and answers once per transaction (the last frame's
// callback) when storage's after-callbacks hook runs.
#pragma once

#include <memory>
#include <string>
#include <unordered_map>

#include "stream/session_store.h"
#include "pdr/storage/store.h"

namespace pdr::server {

class StorageSessionStore final : public SessionStore {
 public:
  explicit StorageSessionStore(std::shared_ptr<storage::Store> store);

  void open_session(const SessionStart& info, CommitCallback opened) override;
  StoreResult append_frame(const FrameRecord& frame, CommitCallback committed) override;
  void close_session(const std::string& session_id, const SessionSummary& summary) override;
  void close_session_then(const std::string& session_id, const SessionSummary& summary,
                          std::function<void()> committed) override;
  void commit_soon(const std::string& session_id) override;
  std::string write_error() const override;

  class Gatherer;

 private:
  std::shared_ptr<storage::Store> store_;
  /// One answer per transaction and session (session_store.h); null if the store has no
  /// after-callbacks hook (then every frame's callback runs).
  std::shared_ptr<Gatherer> gatherer_;
};

/// Wall clock now, microseconds since 1970.
std::int64_t unix_now_us();

}  // namespace pdr::server
