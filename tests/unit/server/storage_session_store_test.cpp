// The server's store on a real SQLite file: a session's row commits before `opened` runs, and the
// frames one transaction commits are answered once (the last frame's callback), so the session
// sends one ack for them.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <vector>

#include "pdr/storage/sqlite_store.h"
#include "stream/storage_session_store.h"
#include "temp_dir.h"

namespace pdr::server {
namespace {

// Callbacks from storage's thread, collected.
class Answers {
 public:
  CommitCallback make(std::uint32_t seq) {
    return [this, seq](StoreResult result) {
      std::lock_guard lock(mutex_);
      log_.push_back({seq, result});
      changed_.notify_all();
    };
  }
  bool wait_for(std::size_t count) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, std::chrono::seconds(30), [&] { return log_.size() >= count; });
  }
  std::vector<std::pair<std::uint32_t, StoreResult>> log() {
    std::lock_guard lock(mutex_);
    return log_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::pair<std::uint32_t, StoreResult>> log_;
};

SessionStart start_of(const std::string& id) {
  SessionStart start;
  start.session_id = id;
  start.device_id = "dev";
  start.sample_rate_hz = 100.0;
  start.started_unix_ms = 1'700'000'000'000;
  return start;
}

std::vector<ImuSample> samples_of(std::uint32_t seq) {
  std::vector<ImuSample> samples;
  for (std::int64_t i = 0; i < 10; ++i) {
    samples.push_back({(static_cast<std::int64_t>(seq - 1) * 10 + i) * 10'000, {0.0, 0.0, 9.81}, {0.0, 0.0, 0.0}});
  }
  return samples;
}

TEST(StorageSessionStore, TheRowIsCommittedWhenOpenedRuns) {
  pdr::test::TempDir dir;
  auto database = std::shared_ptr<storage::Store>(storage::open_sqlite_store(dir.path(), {}));
  StorageSessionStore store(database);
  Answers opened;
  store.open_session(start_of("0123456789abcdef0123456789abcdef"), opened.make(0));
  ASSERT_TRUE(opened.wait_for(1));
  EXPECT_EQ(opened.log().front().second, StoreResult::ok);
  EXPECT_TRUE(database->get_session("0123456789abcdef0123456789abcdef")) << "readable once opened ran";
}

TEST(StorageSessionStore, FramesCommittedInOneTransactionGetOneAnswer) {
  // GIVEN a session whose samples linger a minute in one open chunk
  pdr::test::TempDir dir;
  storage::SqliteOptions options;
  options.sample_linger_ms = 60'000;
  auto database = std::shared_ptr<storage::Store>(storage::open_sqlite_store(dir.path(), options));
  StorageSessionStore store(database);
  const std::string id = "fedcba9876543210fedcba9876543210";
  Answers opened;
  store.open_session(start_of(id), opened.make(0));
  ASSERT_TRUE(opened.wait_for(1));

  // WHEN 20 frames are appended and one transaction commits them
  Answers answers;
  std::vector<std::vector<ImuSample>> frames;
  for (std::uint32_t seq = 1; seq <= 20; ++seq) {
    frames.push_back(samples_of(seq));
    const FrameRecord record{id, seq, frames.back(), {}, {}, {}, {}};
    ASSERT_EQ(store.append_frame(record, answers.make(seq)), StoreResult::ok) << seq;
  }
  database->flush();

  // THEN one callback runs, the last frame's, with ok: all 20 are stored
  ASSERT_TRUE(answers.wait_for(1));
  const auto log = answers.log();
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log.front().first, 20u);
  EXPECT_EQ(log.front().second, StoreResult::ok);
  EXPECT_EQ(database->last_sequence(id), 20);
}

}  // namespace
}  // namespace pdr::server
