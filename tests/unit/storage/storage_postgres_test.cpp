// PostgreSQL-only storage behaviour, on a real server this test starts: versioned migrations
// (applied once, a newer schema refused with a clear error), an unreachable database, and
// the database going away mid-stream and coming back (nothing acknowledged lost, nothing
// stored twice, reads failing with io_error meanwhile, the writer reconnecting by itself).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <latch>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "pdr/storage/postgres_store.h"
#include "postgres_server.h"
#include "store_backends.h"
#include "store_fixtures.h"

namespace pdr::storage {
namespace {

using namespace std::chrono_literals;
using pdr::test::committed;
using pdr::test::shared_postgres;

ImuSample sample_at(std::int64_t i) {
  ImuSample s;
  s.t_us = i * 10'000;
  s.accel_mps2 = {std::sin(static_cast<double>(i)), 0.25, 9.81};
  s.gyro_radps = {1e-3, -1e-3, std::cos(static_cast<double>(i))};
  return s;
}

std::vector<ImuSample> batch(std::int64_t seq) {
  std::vector<ImuSample> out;
  for (std::int64_t i = 0; i < 10; ++i) out.push_back(sample_at((seq - 1) * 10 + i));
  return out;
}

PostgresOptions fast_options() {
  PostgresOptions o;
  o.sample_linger_ms = 5;
  o.commit_interval_ms = 1;
  o.write_retry_ms = 50;
  o.reconnect_min_ms = 20;
  o.reconnect_max_ms = 200;
  return o;
}

class StoragePostgres : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const auto reason = pdr::test::PostgresServer::unavailable_reason()) GTEST_SKIP() << *reason;
    url_ = shared_postgres().create_database();
  }
  /// Runs one SQL statement with psql against this test's database.
  void psql(const std::string& sql) {
    const std::string command = "psql -q -v ON_ERROR_STOP=1 '" + url_ + "' -c \"" + sql + "\"";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }
  std::string url_;
};

TEST_F(StoragePostgres, MigrationsApplyOnceAndANewerSchemaIsRefused) {
  {
    auto store = open_postgres_store(url_, fast_options());
    ASSERT_FALSE(committed([&](CommitCallback cb) {
      return store->create_session(pdr::test::plain_session("s1"), cb);
    }));
  }
  // Opening again keeps data and schema (no second migration).
  auto again = open_postgres_store(url_, fast_options());
  EXPECT_TRUE(again->get_session("s1"));
  again.reset();
  EXPECT_EQ(postgres_schema_version(), 2);

  // GIVEN a database written by a newer pdr WHEN this build opens it THEN a clear refusal
  psql("INSERT INTO schema_migrations VALUES (99, 'from the future', 0)");
  try {
    open_postgres_store(url_, fast_options());
    ADD_FAILURE() << "a newer schema must be refused";
  } catch (const StorageError& error) {
    EXPECT_EQ(error.code(), Errc::schema_too_new);
    EXPECT_NE(std::string(error.what()).find("99"), std::string::npos) << error.what();
  }
}

TEST_F(StoragePostgres, InsertAndCopyStoreTheSameRows) {
  // The conformance suite runs the default (COPY); the multi-row INSERT path must agree.
  for (const BulkWrite mode : {BulkWrite::copy, BulkWrite::insert}) {
    PostgresOptions o = fast_options();
    o.bulk_write = mode;
    o.max_chunk_samples = 30;
    auto store = open_postgres_store(url_, o);
    const std::string id = mode == BulkWrite::copy ? "copy" : "insert";
    ASSERT_FALSE(committed([&](CommitCallback cb) {
      return store->create_session(pdr::test::plain_session(id), cb);
    }));
    for (std::int64_t seq = 1; seq <= 40; ++seq)
      ASSERT_FALSE(store->append_samples(id, seq, batch(seq), {}));
    Pose pose;
    pose.t_us = 7;
    pose.p_nav_m = {1.0 / 3.0, 2.0, 3.0};
    ASSERT_FALSE(store->append_poses(id, kLiveRevision, {pose}, {}));
    store->flush();
    std::vector<ImuSample> all;
    for (const SampleChunk& chunk : store->read_samples(id, 0, 1'000'000))
      all.insert(all.end(), chunk.samples.begin(), chunk.samples.end());
    ASSERT_EQ(all.size(), 400u);
    for (std::size_t i = 0; i < all.size(); ++i)
      ASSERT_EQ(all[i].gyro_radps.z, sample_at(static_cast<std::int64_t>(i)).gyro_radps.z);
    const auto latest = store->latest_pose(id);
    ASSERT_TRUE(latest);
    EXPECT_EQ(latest->p_nav_m.x, 1.0 / 3.0);
  }
}

TEST_F(StoragePostgres, UnreachableDatabaseIsAnIoErrorAtOpen) {
  PostgresOptions o = fast_options();
  o.connect_timeout_s = 2;
  try {
    // A port nothing listens on (the server's port + 1 is not guaranteed free, 1 is).
    open_postgres_store("postgresql://pdr@127.0.0.1:1/none", o);
    ADD_FAILURE() << "connecting to nothing must fail";
  } catch (const StorageError& error) {
    EXPECT_EQ(error.code(), Errc::io_error) << error.what();
  }
}

TEST_F(StoragePostgres, UrlHidesThePassword) {
  psql("ALTER USER pdr PASSWORD 'sesame'");
  const std::string with_password = "postgresql://pdr:sesame@127.0.0.1:" +
                                    std::to_string(shared_postgres().port()) +
                                    url_.substr(url_.rfind('/'));
  auto store = open_postgres_store(with_password, fast_options());
  EXPECT_EQ(store->url().find("sesame"), std::string::npos) << store->url();
}

TEST_F(StoragePostgres, QueryOnlyRefusesWritesAsReadOnly) {
  auto store = open_postgres_store(url_, fast_options());
  ASSERT_FALSE(committed([&](CommitCallback cb) {
    return store->create_session(pdr::test::plain_session("s1"), cb);
  }));
  store->set_query_only(true);
  EXPECT_EQ(committed([&](CommitCallback cb) { return store->append_samples("s1", 1, batch(1), cb); }),
            make_error_code(Errc::read_only));
  store->set_query_only(false);
  std::this_thread::sleep_for(100ms);  // past write_retry_ms: writes are admitted again
  EXPECT_FALSE(committed([&](CommitCallback cb) { return store->append_samples("s1", 1, batch(1), cb); }));
  EXPECT_EQ(store->last_sequence("s1"), 1);
}

/// A device's view of the stream: batch seq is acknowledged when its callback says so; after a
/// failure it resumes from the last acknowledged batch + 1, as the wire protocol does.
TEST_F(StoragePostgres, DatabaseRestartMidStreamLosesNothingAndStoresNothingTwice) {
  auto store = open_postgres_store(url_, fast_options());
  ASSERT_FALSE(committed([&](CommitCallback cb) {
    return store->create_session(pdr::test::plain_session("s1"), cb);
  }));
  std::int64_t acked = 0;
  std::int64_t failures = 0;
  bool saw_read_failure = false;
  bool saw_unwritable = false;
  const std::int64_t kBatches = 600;
  std::int64_t next = 1;
  bool crashed = false;
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  while (acked < kBatches && std::chrono::steady_clock::now() < give_up) {
    if (acked >= 200 && !crashed) {
      shared_postgres().stop(true);  // immediate shutdown: as a crash, recovery at start
      crashed = true;
    }
    if (!shared_postgres().running() && failures >= 3) {
      // While it is down: reads fail with io_error (503), writes are refused.
      try {
        store->get_session("s1");
      } catch (const StorageError& error) {
        saw_read_failure = error.code() == Errc::io_error;
      }
      saw_unwritable = saw_unwritable || !store->stats().writable;
      shared_postgres().start();
    }
    // Up to 20 batches in flight, like a device streaming ahead of its acknowledgements.
    std::vector<std::future<std::error_code>> inflight;
    const std::int64_t first = next;
    for (std::int64_t seq = next; seq < next + 20 && seq <= kBatches; ++seq) {
      auto done = std::make_shared<std::promise<std::error_code>>();
      inflight.push_back(done->get_future());
      if (const std::error_code refused = store->append_samples(
              "s1", seq, batch(seq), [done](std::error_code ec) { done->set_value(ec); }))
        done->set_value(refused);
    }
    std::int64_t seq = first;
    bool failed = false;
    for (auto& f : inflight) {
      const std::error_code ec = f.get();
      if (!ec && !failed) acked = seq;
      if (ec) {
        failed = true;
        EXPECT_TRUE(errc_of(ec) == Errc::io_error || errc_of(ec) == Errc::queue_full)
            << "batch " << seq << ": " << ec.message();
      }
      ++seq;
    }
    if (failed) {
      ++failures;
      std::this_thread::sleep_for(20ms);
    }
    next = acked + 1;  // resume after the last acknowledged batch
  }
  ASSERT_EQ(acked, kBatches) << "the stream did not recover";
  EXPECT_GE(failures, 1) << "the restart did not interrupt the stream";
  EXPECT_TRUE(saw_read_failure) << "reads while the database is down must fail with io_error";
  EXPECT_TRUE(saw_unwritable) << "stats().writable must say false while writes fail";

  // THEN every batch is stored exactly once, in order, bit for bit.
  store->flush();
  EXPECT_EQ(store->last_sequence("s1"), kBatches);
  std::int64_t expected_first = 1;
  std::int64_t index = 0;
  for (const SampleChunk& chunk : store->read_samples("s1", 0, 1'000'000'000)) {
    EXPECT_EQ(chunk.first_seq, expected_first);
    expected_first = chunk.last_seq + 1;
    for (const ImuSample& s : chunk.samples) {
      ASSERT_EQ(s.t_us, sample_at(index).t_us) << "sample " << index;
      ASSERT_EQ(s.gyro_radps.z, sample_at(index).gyro_radps.z);
      ++index;
    }
  }
  EXPECT_EQ(index, kBatches * 10) << "samples stored twice or lost";
  EXPECT_TRUE(store->stats().writable);
  std::printf("database restart: %lld failed rounds before the stream carried on\n",
              static_cast<long long>(failures));
}

TEST_F(StoragePostgres, ExpiredOrReleasedLeaseIsTakenOver) {
  auto node_a = open_postgres_store(url_, fast_options());
  auto node_b = open_postgres_store(url_, fast_options());
  ASSERT_FALSE(committed([&](CommitCallback cb) {
    return node_a->create_session(pdr::test::plain_session("s1"), cb);
  }));
  EXPECT_THROW(node_a->acquire_lease("nope", "a", 1000), StorageError);

  ASSERT_TRUE(node_a->acquire_lease("s1", "a", 300).held);
  const LeaseState refused = node_b->acquire_lease("s1", "b", 300);
  EXPECT_FALSE(refused.held);
  EXPECT_EQ(refused.owner, "a");
  EXPECT_GT(refused.remaining_ms, 0);
  EXPECT_TRUE(node_a->acquire_lease("s1", "a", 300).held) << "the owner extends its own lease";
  EXPECT_EQ(node_a->renew_leases("a", 300), std::vector<std::string>{"s1"});

  // GIVEN a's lease expires (no renewal) THEN b takes it, and a's renewal no longer has it
  std::this_thread::sleep_for(400ms);
  EXPECT_TRUE(node_b->acquire_lease("s1", "b", 300).held);
  EXPECT_TRUE(node_a->renew_leases("a", 300).empty());
  EXPECT_FALSE(node_a->acquire_lease("s1", "a", 300).held);

  // GIVEN b releases THEN a takes it at once, without waiting for expiry
  EXPECT_FALSE(node_a->release_lease("s1", "a"));
  EXPECT_TRUE(node_b->release_lease("s1", "b"));
  EXPECT_TRUE(node_a->acquire_lease("s1", "a", 60'000).held);
}

/// Two nodes race to resume one session, round after round: each takes the lease or stays
/// out; only the holder appends (from last_sequence() + 1, as the rebuild path does), tagging
/// its samples; then it releases. Exactly one wins every round, and every stored batch is the
/// round winner's: no batch from a node that did not hold the lease, none twice, none lost.
TEST_F(StoragePostgres, RacingResumesNeverAppendToOneSessionFromTwoNodes) {
  std::unique_ptr<PostgresStore> nodes[2] = {open_postgres_store(url_, fast_options()),
                                              open_postgres_store(url_, fast_options())};
  ASSERT_FALSE(committed([&](CommitCallback cb) {
    return nodes[0]->create_session(pdr::test::plain_session("s1"), cb);
  }));
  constexpr int kRounds = 20;
  constexpr std::int64_t kBatchesPerRound = 5;
  std::map<std::int64_t, int> writer_of_batch;  // seq -> node that held the lease
  int wins[2] = {0, 0};
  for (int round = 0; round < kRounds; ++round) {
    std::latch start(2);
    bool held[2] = {false, false};
    std::thread racers[2];
    for (int n = 0; n < 2; ++n)
      racers[n] = std::thread([&, n] {
        start.arrive_and_wait();
        held[n] = nodes[n]->acquire_lease("s1", "node-" + std::to_string(n), 10'000).held;
        if (!held[n]) return;
        const std::int64_t first = nodes[n]->last_sequence("s1").value_or(0) + 1;
        for (std::int64_t seq = first; seq < first + kBatchesPerRound; ++seq) {
          std::vector<ImuSample> samples = batch(seq);
          for (ImuSample& sample : samples) sample.accel_mps2.y = n;  // who wrote it
          EXPECT_FALSE(committed([&](CommitCallback cb) {
            return nodes[n]->append_samples("s1", seq, samples, cb);
          }));
        }
        EXPECT_TRUE(nodes[n]->release_lease("s1", "node-" + std::to_string(n)));
      });
    for (auto& racer : racers) racer.join();
    ASSERT_NE(held[0], held[1]) << "round " << round << ": exactly one node must win";
    const int winner = held[0] ? 0 : 1;
    ++wins[winner];
    for (std::int64_t k = 1; k <= kBatchesPerRound; ++k)
      writer_of_batch[round * kBatchesPerRound + k] = winner;
  }
  std::int64_t seq = 1;
  for (const SampleChunk& chunk : nodes[0]->read_samples("s1", 0, 1'000'000)) {
    ASSERT_EQ(chunk.first_seq, seq);
    for (std::size_t i = 0; i < chunk.samples.size(); ++i) {
      const std::int64_t batch_seq = chunk.first_seq + static_cast<std::int64_t>(i / 10);
      ASSERT_EQ(chunk.samples[i].accel_mps2.y, writer_of_batch[batch_seq])
          << "batch " << batch_seq << " written by a node without the lease";
    }
    seq = chunk.last_seq + 1;
  }
  EXPECT_EQ(seq, kRounds * kBatchesPerRound + 1);
  std::printf("lease race: node-0 won %d rounds, node-1 %d\n", wins[0], wins[1]);
}

}  // namespace
}  // namespace pdr::storage
