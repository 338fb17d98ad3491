// The server's SessionStore on a pdr::storage::Store (SQLite today, any backend of that seam
// tomorrow): sessions, raw sample batches, poses and steps of the live revision.
// Thread safety: as Store (any thread); no call blocks on disk, everything is queued.
#pragma once

#include <memory>
#include <string>

#include "stream/session_store.h"
#include "pdr/storage/store.h"

namespace pdr::server {

class StorageSessionStore final : public SessionStore {
 public:
  explicit StorageSessionStore(std::shared_ptr<storage::Store> store);

  void open_session(const SessionStart& info) override;
  StoreResult append_frame(const FrameRecord& frame, CommitCallback committed) override;
  void close_session(const std::string& session_id, const SessionSummary& summary) override;
  void close_session_then(const std::string& session_id, const SessionSummary& summary,
                          std::function<void()> committed) override;
  std::string write_error() const override;

 private:
  std::shared_ptr<storage::Store> store_;
};

/// Wall clock now, microseconds since 1970.
std::int64_t unix_now_us();

}  // namespace pdr::server
