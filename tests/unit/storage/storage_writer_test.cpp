// The writer thread's contract: callbacks only after commit, in queue order, batched into few
// transactions and chunks; a bounded queue that refuses when full; nothing acknowledged is
// lost to kill -9 (a forked child is killed mid-stream and the parent reopens the file).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "store_backends.h"
#include "store_fixtures.h"

namespace pdr::storage {
namespace {

namespace fs = std::filesystem;


ImuSample sample_at(std::int64_t i) {
  const double x = static_cast<double>(i);
  ImuSample s;
  s.t_us = i * 10'000;
  s.accel_mps2 = {std::sin(x), std::cos(x), 9.81 + 1e-3 * std::sin(7 * x)};
  s.gyro_radps = {1e-3 * std::cos(x), 1e-4 * x, -std::exp(-x / 1000)};
  return s;
}

std::vector<ImuSample> batch(std::int64_t seq) {
  std::vector<ImuSample> out;
  for (std::int64_t i = 0; i < 10; ++i) out.push_back(sample_at((seq - 1) * 10 + i));
  return out;
}

std::error_code create(Store& store, const std::string& id) {
  return pdr::test::committed(
      [&](CommitCallback cb) { return store.create_session(pdr::test::plain_session(id), cb); });
}

/// Collects (session, seq, error) from callbacks, thread-safe.
class Acks {
 public:
  CommitCallback make(const std::string& session, std::int64_t seq) {
    return [this, session, seq](std::error_code ec) {
      std::lock_guard lock(mutex_);
      log_.push_back({session, seq, ec});
      changed_.notify_all();
    };
  }
  void wait_for(std::size_t count) {
    std::unique_lock lock(mutex_);
    ASSERT_TRUE(changed_.wait_for(lock, std::chrono::seconds(30), [&] { return log_.size() >= count; }))
        << "only " << log_.size() << " of " << count << " callbacks ran";
  }
  struct Entry {
    std::string session;
    std::int64_t seq;
    std::error_code ec;
  };
  std::vector<Entry> log() {
    std::lock_guard lock(mutex_);
    return log_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Entry> log_;
};

class StorageWriter : public pdr::test::StoreBackendTest {};

TEST_P(StorageWriter, CallbackRunsOnlyOnceTheBatchIsReadable) {
  auto store = open();
  ASSERT_FALSE(create(*store, "s1"));
  std::atomic<int> not_visible{0};
  std::atomic<int> done{0};
  for (std::int64_t seq = 1; seq <= 50; ++seq) {
    ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), [&, seq](std::error_code ec) {
      // A reader on another connection must already see it: the commit came first.
      const auto last = store->last_sequence("s1");
      if (ec || !last || *last < seq) ++not_visible;
      ++done;
    }));
  }
  store->flush();
  EXPECT_EQ(done.load(), 50);
  EXPECT_EQ(not_visible.load(), 0);
}

TEST_P(StorageWriter, ManyBatchesBecomeFewChunksAndTransactions) {
  BatchingOptions options;
  options.sample_linger_ms = 60'000;  // only the size bound closes a chunk here
  options.max_chunk_samples = 500;
  auto store = open(options);
  ASSERT_FALSE(create(*store, "s1"));
  const std::int64_t before = store->stats().transactions;
  for (std::int64_t seq = 1; seq <= 1000; ++seq)
    ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), {}));
  store->flush();

  const auto chunks = store->read_samples("s1", 0, 1'000'000);
  EXPECT_EQ(chunks.size(), 20u) << "10,000 samples in chunks of at most 500";
  for (const auto& chunk : chunks) EXPECT_LE(chunk.samples.size(), 500u);
  const std::int64_t transactions = store->stats().transactions - before;
  EXPECT_LT(transactions, 100) << "1000 appends took " << transactions << " transactions";
  EXPECT_EQ(store->stats().samples_committed, 10'000);
}

TEST_P(StorageWriter, LingeringChunkIsWrittenWithoutFurtherTraffic) {
  BatchingOptions options;
  options.sample_linger_ms = 30;
  auto store = open(options);
  ASSERT_FALSE(create(*store, "s1"));
  Acks acks;
  const auto start = std::chrono::steady_clock::now();
  ASSERT_FALSE(store->append_samples("s1", 1, batch(1), acks.make("s1", 1)));
  acks.wait_for(1);
  const auto waited = std::chrono::steady_clock::now() - start;
  EXPECT_FALSE(acks.log()[0].ec);
  EXPECT_GE(waited, std::chrono::milliseconds(25));
  EXPECT_LT(waited, std::chrono::seconds(2));
}

TEST_P(StorageWriter, CallbacksKeepQueueOrderPerSession) {
  BatchingOptions options;
  options.sample_linger_ms = 5;
  options.max_chunk_samples = 30;
  auto store = open(options);
  const std::vector<std::string> ids = {"a", "b", "c"};
  for (const auto& id : ids) ASSERT_FALSE(create(*store, id));
  Acks acks;
  for (std::int64_t seq = 1; seq <= 200; ++seq)
    for (const auto& id : ids) ASSERT_FALSE(store->append_samples(id, seq, batch(seq), acks.make(id, seq)));
  acks.wait_for(600);

  std::map<std::string, std::int64_t> last;
  for (const auto& entry : acks.log()) {
    EXPECT_FALSE(entry.ec) << entry.session << " " << entry.seq;
    EXPECT_EQ(entry.seq, last[entry.session] + 1) << "session " << entry.session;
    last[entry.session] = entry.seq;
  }
}

TEST_P(StorageWriter, FullQueueRefusesWithBackpressureThenDrains) {
  BatchingOptions options;
  options.max_queued_records = 100;
  options.sample_linger_ms = 0;
  auto store = open(options);
  ASSERT_FALSE(create(*store, "s1"));

  // GIVEN a writer held inside a callback (a stand-in for a slow disk)
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> entered;
  ASSERT_FALSE(store->append_samples("s1", 1, batch(1), [&, released](std::error_code) {
    entered.set_value();
    released.wait();
  }));
  entered.get_future().wait();

  // WHEN more than the bound is queued THEN the excess is refused at once, not buffered
  Acks acks;
  std::int64_t accepted = 0;
  std::error_code refused;
  for (std::int64_t seq = 2; seq <= 30 && !refused; ++seq) {
    refused = store->append_samples("s1", seq, batch(seq), acks.make("s1", seq));
    if (!refused) ++accepted;
  }
  EXPECT_EQ(refused, make_error_code(Errc::queue_full));
  EXPECT_EQ(accepted, 10) << "100 records of room, 10 samples per batch";
  EXPECT_EQ(store->stats().queued_records, 100);

  // ... and once the writer moves on, every accepted batch commits.
  release.set_value();
  acks.wait_for(static_cast<std::size_t>(accepted));
  for (const auto& entry : acks.log()) EXPECT_FALSE(entry.ec);
  store->flush();
  EXPECT_EQ(store->last_sequence("s1"), accepted + 1);
}

TEST_P(StorageWriter, BlockingCallFromACallbackThrowsInsteadOfDeadlocking) {
  auto store = open();
  ASSERT_FALSE(create(*store, "s1"));
  std::promise<Errc> code;
  ASSERT_FALSE(store->append_samples("s1", 1, batch(1), [&](std::error_code) {
    try {
      store->flush();
      code.set_value(Errc::ok);
    } catch (const StorageError& error) {
      code.set_value(error.code());
    }
  }));
  EXPECT_EQ(code.get_future().get(), Errc::internal);
}

TEST_P(StorageWriter, TheAfterCallbacksHookRunsOnceAfterATransactionsCallbacks) {
  // GIVEN a store whose hook marks the callback log, and 20 batches lingering in one chunk
  BatchingOptions options;
  options.sample_linger_ms = 60'000;
  auto store = open(options);
  Acks acks;
  const CommitCallback marker = acks.make("hook", -1);
  ASSERT_TRUE(store->set_after_callbacks([marker] { marker({}); }));
  ASSERT_FALSE(create(*store, "s1"));
  for (std::int64_t seq = 1; seq <= 20; ++seq)
    ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), acks.make("s1", seq)));

  // WHEN one transaction commits them (flush writes what lingers)
  store->flush();

  // THEN their 20 callbacks run back to back, and the hook right after the last of them (it may
  // run just after flush() returned: flush's own callback is one of the transaction's)
  std::vector<std::int64_t> after_create;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (after_create.size() < 21 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    after_create.clear();
    bool past_create = false;
    for (const auto& entry : acks.log()) {
      if (entry.session == "s1") past_create = true;
      if (past_create) after_create.push_back(entry.seq);
    }
  }
  ASSERT_GE(after_create.size(), 21u);
  for (std::int64_t seq = 1; seq <= 20; ++seq) EXPECT_EQ(after_create[static_cast<std::size_t>(seq - 1)], seq);
  EXPECT_EQ(after_create[20], -1) << "the hook follows the transaction's callbacks";
}

TEST_P(StorageWriter, ClosingTheStoreCommitsEverythingQueued) {
  BatchingOptions options;
  options.sample_linger_ms = 60'000;
  options.pose_linger_ms = 60'000;
  Acks acks;
  {
    auto store = open(options);
    ASSERT_FALSE(create(*store, "s1"));
    for (std::int64_t seq = 1; seq <= 100; ++seq)
      ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), acks.make("s1", seq)));
    Pose pose;
    pose.t_us = 5;
    ASSERT_FALSE(store->append_poses("s1", kLiveRevision, {pose}, acks.make("s1", 0)));
  }
  EXPECT_EQ(acks.log().size(), 101u) << "every callback ran before the destructor returned";
  for (const auto& entry : acks.log()) EXPECT_FALSE(entry.ec);
  auto reopened = open(options);
  EXPECT_EQ(reopened->last_sequence("s1"), 100);
  EXPECT_TRUE(reopened->latest_pose("s1"));
}

// ---- kill -9 -------------------------------------------------------------------------------

class StorageDurability : public pdr::test::StoreBackendTest {
 protected:
  [[noreturn]] void stream_until_killed(int ack_fd);
};

/// Child: streams batches forever, writing each acknowledged seq to `ack_fd`.
void StorageDurability::stream_until_killed(int ack_fd) {
  try {
    BatchingOptions options;
    options.sample_linger_ms = 20;
    auto store = open(options);
    if (create(*store, "s1")) ::_exit(2);
    for (std::int64_t seq = 1;; ++seq) {
      auto ack = [ack_fd, seq](std::error_code ec) {
        if (!ec) {
          const ssize_t written = ::write(ack_fd, &seq, sizeof seq);
          (void)written;
        }
      };
      while (store->append_samples("s1", seq, batch(seq), ack))
        std::this_thread::sleep_for(std::chrono::milliseconds(1));  // backpressure: retry
      if (seq % 20 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  } catch (...) {
    ::_exit(3);
  }
}

TEST_P(StorageDurability, KillNineLosesNothingAcknowledged) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    stream_until_killed(fds[1]);
  }
  ::close(fds[1]);

  // GIVEN a child that has been acknowledged at least 300 batches
  std::int64_t max_acked = 0;
  std::int64_t acks = 0;
  std::int64_t seq = 0;
  while (acks < 300 && ::read(fds[0], &seq, sizeof seq) == sizeof seq) {
    max_acked = std::max(max_acked, seq);
    ++acks;
  }
  // WHEN it is killed mid-stream (its writer thread is still committing)
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited early with " << WEXITSTATUS(status);
  while (::read(fds[0], &seq, sizeof seq) == sizeof seq) max_acked = std::max(max_acked, seq);
  ::close(fds[0]);
  ASSERT_GE(max_acked, 300);

  // THEN every acknowledged batch is in the file, bit for bit, with nothing after a hole.
  auto store = open();
  EXPECT_EQ(integrity(*store), "ok");
  const std::optional<std::int64_t> last = store->last_sequence("s1");
  ASSERT_TRUE(last);
  EXPECT_GE(*last, max_acked) << "acknowledged " << max_acked << ", stored " << *last;
  std::int64_t expected_seq = 1;
  std::int64_t index = 0;
  for (const auto& chunk : store->read_samples("s1", 0, 1'000'000'000)) {
    EXPECT_EQ(chunk.first_seq, expected_seq);
    expected_seq = chunk.last_seq + 1;
    for (const auto& s : chunk.samples) {
      const ImuSample want = sample_at(index++);
      ASSERT_EQ(s.t_us, want.t_us);
      ASSERT_EQ(s.accel_mps2.z, want.accel_mps2.z);
      ASSERT_EQ(s.gyro_radps.z, want.gyro_radps.z);
    }
  }
  EXPECT_EQ(index, *last * 10);
  std::printf("kill -9 after %lld acks: acknowledged up to %lld, stored up to %lld\n",
              static_cast<long long>(acks), static_cast<long long>(max_acked),
              static_cast<long long>(*last));
}

PDR_INSTANTIATE_BACKENDS(StorageWriter);
PDR_INSTANTIATE_BACKENDS(StorageDurability);

}  // namespace
}  // namespace pdr::storage
