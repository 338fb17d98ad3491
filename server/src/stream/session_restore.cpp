// Rebuilding a session from storage after a restart (see restore_session()).
#include <thread>

#include "stream/stored_settings.h"
#include "stream/storage_session_store.h"
#include "stream/session.h"
#include "stream/session_registry.h"

namespace pdr::server {

namespace {

constexpr std::int64_t kReplayChunkSamples = 100'000;  // memory bound while replaying
constexpr auto kBusyRetry = std::chrono::milliseconds(5);

proto::Error error(proto::ErrorCode code, std::string message) { return {code, std::move(message)}; }

// Queued writes on a pool thread: a full queue is waited out (this is not the ingest path).
template <class Append>
std::error_code append_waiting(Append append) {
  for (;;) {
    const std::error_code ec = append();
    if (storage::errc_of(ec) != storage::Errc::queue_full) return ec;
    std::this_thread::sleep_for(kBusyRetry);
  }
}

std::variant<std::shared_ptr<Session>, proto::Error> rebuild(ServerContext& context, asio::io_context& io,
                                                             const proto::Hello& hello) {
  storage::Store& db = *context.database;
  const std::optional<storage::SessionInfo> info = db.get_session(*hello.session_id);
  if (!info || info->status == storage::SessionStatus::closed) {
    return error(proto::ErrorCode::unknown_session, "no session with this id (ended or expired)");
  }
  if (info->device_id != hello.device_id) {
    return error(proto::ErrorCode::device_mismatch, "the session belongs to another device_id");
  }
  if (info->raw_purged_unix_us) {
    return error(proto::ErrorCode::unknown_session, "the session's raw samples were removed by retention");
  }
  auto session = std::make_shared<Session>(context, io, stored_session_params(*info), info->started_unix_us / 1000, true);
  std::int64_t from_seq = 0;
  for (;;) {
    std::vector<storage::SampleChunk> chunks = db.read_samples(info->id, from_seq, kReplayChunkSamples);
    if (chunks.empty()) break;
    for (storage::SampleChunk& chunk : chunks) {
      from_seq = chunk.last_seq + 1;
      SessionState::FrameOutput out = session->restore(static_cast<std::uint32_t>(chunk.last_seq),
                                                       std::move(chunk.samples));
      // What a kill -9 may have lost of the derived data: storage drops what it already has.
      if (!out.poses.empty()) {
        append_waiting([&] { return db.append_poses(info->id, storage::kLiveRevision, out.poses, {}); });
      }
      if (!out.steps.empty()) {
        append_waiting([&] { return db.append_steps(info->id, storage::kLiveRevision, out.steps, {}); });
      }
    }
  }
  storage::SessionUpdate update;
  update.status = storage::SessionStatus::active;
  append_waiting([&] { return db.update_session(info->id, update, {}); });
  return session;
}

}  // namespace

void restore_session(ServerContext& context, asio::io_context& io, const proto::Hello& hello, RestoreDone done) {
  asio::post(context.blocking_pool, [&context, &io, hello, done = std::move(done)] {
    if (context.database == nullptr) {
      done(nullptr, error(proto::ErrorCode::unknown_session, "no session with this id (ended or expired)"));
      return;
    }
    try {
      auto rebuilt = rebuild(context, io, hello);
      if (auto* failure = std::get_if<proto::Error>(&rebuilt)) return done(nullptr, *failure);
      auto session = context.registry.adopt(context, std::get<std::shared_ptr<Session>>(std::move(rebuilt)));
      if (!session) return done(nullptr, error(proto::ErrorCode::too_many_sessions, "the server has the most sessions it allows"));
      done(std::move(session), std::nullopt);
    } catch (const std::exception& e) {
      done(nullptr, error(proto::ErrorCode::storage_unavailable, std::string("cannot restore the session: ") + e.what()));
    }
  });
}

}  // namespace pdr::server
