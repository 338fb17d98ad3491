// BatchingOptions::on_transaction on both backends: one report per transaction, made on the
// writer thread before that transaction's callbacks run, counting what it committed, or the
// code it failed with. The server logs slow and failed commits from it.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <mutex>
#include <vector>

#include "store_backends.h"
#include "store_fixtures.h"

namespace pdr::storage {
namespace {

using pdr::test::committed;

std::vector<ImuSample> batch(std::int64_t seq) {
  std::vector<ImuSample> out(10);
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i].t_us = (seq - 1) * 100'000 + static_cast<std::int64_t>(i) * 10'000;
  return out;
}

/// Every report the store made, thread-safe (the writer thread adds, the test reads).
class Reports {
 public:
  void add(const TransactionReport& report) {
    std::lock_guard lock(mutex_);
    all_.push_back(report);
  }
  std::vector<TransactionReport> all() const {
    std::lock_guard lock(mutex_);
    return all_;
  }
  std::int64_t committed_samples() const {
    std::lock_guard lock(mutex_);
    std::int64_t sum = 0;
    for (const auto& r : all_) sum += r.samples;
    return sum;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<TransactionReport> all_;
};

void set_query_only(Store& store, bool query_only) {
  if (auto* sqlite = dynamic_cast<SqliteStore*>(&store)) return sqlite->set_query_only(query_only);
  dynamic_cast<PostgresStore&>(store).set_query_only(query_only);
}

class StorageTransactionReport : public pdr::test::StoreBackendTest {
 protected:
  BatchingOptions reporting_options() {
    BatchingOptions options;
    options.sample_linger_ms = 5;
    options.pose_linger_ms = 5;
    options.commit_interval_ms = 1;
    options.write_retry_ms = 50;
    options.on_transaction = [this](const TransactionReport& r) { reports_.add(r); };
    return options;
  }
  Reports reports_;  ///< declared before any store of the test: outlives its writer
};

TEST_P(StorageTransactionReport, CommitsReportWhatTheyWroteBeforeTheirCallbacksRun) {
  auto store = open(reporting_options());
  ASSERT_FALSE(committed([&](CommitCallback cb) {
    return store->create_session(pdr::test::plain_session("s1"), cb);
  }));
  constexpr std::int64_t kBatches = 30;
  std::mutex mutex;
  std::map<std::int64_t, std::int64_t> reported_at_ack;  // seq -> samples reported by then
  std::map<std::int64_t, std::error_code> ack_error;
  for (std::int64_t seq = 1; seq <= kBatches; ++seq) {
    ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), [&, seq](std::error_code ec) {
      const std::int64_t reported = reports_.committed_samples();
      std::lock_guard lock(mutex);
      reported_at_ack[seq] = reported;
      ack_error[seq] = ec;
    }));
  }
  std::vector<Pose> poses(5);
  for (std::size_t i = 0; i < poses.size(); ++i) poses[i].t_us = static_cast<std::int64_t>(i) * 100'000;
  ASSERT_FALSE(store->append_poses("s1", kLiveRevision, poses, {}));
  store->flush();

  ASSERT_EQ(reported_at_ack.size(), static_cast<std::size_t>(kBatches));
  for (std::int64_t seq = 1; seq <= kBatches; ++seq) {
    EXPECT_FALSE(ack_error[seq]) << seq;
    // Batches 1..seq are committed when seq is acknowledged, and the report came first.
    EXPECT_GE(reported_at_ack[seq], seq * 10) << "batch " << seq << " acknowledged before its report";
  }
  std::int64_t samples = 0, pose_count = 0;
  std::size_t completions = 0;
  const auto all = reports_.all();
  for (const TransactionReport& r : all) {
    EXPECT_EQ(r.error, Errc::ok);
    EXPECT_GE(r.duration.count(), 0);
    samples += r.samples;
    pose_count += r.poses;
    completions += r.completions;
  }
  EXPECT_EQ(samples, kBatches * 10);
  EXPECT_EQ(pose_count, 5);
  EXPECT_GE(completions, static_cast<std::size_t>(kBatches + 1));  // + the session's creation
  EXPECT_EQ(static_cast<std::int64_t>(all.size()), store->stats().transactions);
}

TEST_P(StorageTransactionReport, AFailedTransactionReportsItsCodeAndNothingWritten) {
  auto store = open(reporting_options());
  ASSERT_FALSE(committed([&](CommitCallback cb) {
    return store->create_session(pdr::test::plain_session("s1"), cb);
  }));
  set_query_only(*store, true);
  EXPECT_EQ(committed([&](CommitCallback cb) { return store->append_samples("s1", 1, batch(1), cb); }),
            make_error_code(Errc::read_only));
  set_query_only(*store, false);

  std::int64_t failed = 0;
  for (const TransactionReport& r : reports_.all()) {
    if (r.error == Errc::ok) continue;
    ++failed;
    EXPECT_EQ(r.error, Errc::read_only);
    EXPECT_EQ(r.samples, 0);
    EXPECT_EQ(r.poses, 0);
  }
  EXPECT_GE(failed, 1);
  EXPECT_EQ(failed, store->stats().failed_transactions);
}

PDR_INSTANTIATE_BACKENDS(StorageTransactionReport);

}  // namespace
}  // namespace pdr::storage
