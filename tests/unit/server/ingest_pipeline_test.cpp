// The frames -> storage -> cumulative-ack pipeline as a plain state machine: no strands, no
// clocks. Storage is driven by calls, as the session's plumbing drives it: what append_frame
// answered (ok, busy, unavailable), then the commits storage reports (one call per
// transaction). Times are numbers (ms).
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "stream/ingest_pipeline.h"

namespace pdr::server {
namespace {

constexpr std::int64_t kPeriodUs = 10'000;  // 100 Hz
constexpr std::size_t kBatch = 10;
constexpr std::int64_t kWallUs = 1'700'000'000'000'000;

SessionParams params() {
  SessionParams p;
  p.session_id = "s1";
  p.device_id = "d1";
  p.sample_rate_hz = 100.0;
  return p;
}

// Frame `seq` of a still device: samples (seq-1)*kBatch .. seq*kBatch-1.
proto::SampleBatch frame(std::uint32_t seq) {
  proto::SampleBatch batch{seq, {}};
  for (std::size_t i = 0; i < kBatch; ++i) {
    const auto index = static_cast<std::int64_t>((seq - 1) * kBatch + i);
    batch.samples.push_back({index * kPeriodUs, {0.0, 0.0, 9.81}, {0.001, 0.0, 0.0}});
  }
  return batch;
}

// What storage was handed, and what it answers next.
struct StorageCalls {
  std::vector<std::uint32_t> seqs;
  std::vector<std::optional<std::int64_t>> clock_offsets_us;
  std::vector<std::size_t> sample_counts;
  std::size_t poses = 0;
  std::vector<StoreResult> answers;  ///< consumed front to back; ok when empty

  IngestPipeline::WriteFrame writer() {
    return [this](const FrameRecord& record) {
      StoreResult answer = StoreResult::ok;
      if (!answers.empty()) {
        answer = answers.front();
        answers.erase(answers.begin());
      }
      if (answer != StoreResult::busy) {
        seqs.push_back(record.seq);
        clock_offsets_us.push_back(record.clock_offset_us);
        sample_counts.push_back(record.samples.size());
        poses += record.poses.size();
      }
      return answer;
    };
  }
};

void apply_frames(IngestPipeline& pipeline, std::uint32_t first, std::uint32_t last) {
  for (std::uint32_t seq = first; seq <= last; ++seq) {
    ASSERT_EQ(pipeline.apply(frame(seq), kWallUs).kind, SessionState::FrameKind::applied) << seq;
  }
}

TEST(IngestPipeline, InOrderCommitsAcknowledgeTheHighestCommittedSeqOnly) {
  // GIVEN a new session whose row storage committed, and three applied frames handed to storage
  IngestPipeline pipeline(params(), false);
  pipeline.on_row_committed();
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 3);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  EXPECT_EQ(storage.seqs, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(storage.sample_counts, (std::vector<std::size_t>{kBatch, kBatch, kBatch}));

  // WHEN nothing is committed yet THEN no ack is due
  EXPECT_EQ(pipeline.take_ack(0), 0u);
  EXPECT_EQ(pipeline.uncommitted_frames(), 3u);

  // WHEN storage commits through 2, then through 3 THEN each ack names the highest committed
  pipeline.on_committed(2);
  EXPECT_EQ(pipeline.take_ack(1), 2u);
  EXPECT_EQ(pipeline.take_ack(2), 0u) << "an ack is sent once";
  pipeline.on_committed(3);
  EXPECT_EQ(pipeline.take_ack(3), 3u);
  EXPECT_TRUE(pipeline.all_committed());
  EXPECT_EQ(pipeline.queued_frames(), 0u);
}

TEST(IngestPipeline, TheEstimatesArePublishedAndThenStored) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  std::size_t published_poses = 0;
  std::size_t published_samples = 0;
  for (std::uint32_t seq = 1; seq <= 30; ++seq) {
    const auto out = pipeline.apply(frame(seq), kWallUs, [&](const SessionState::FrameOutput& applied) {
      published_poses += applied.poses.size();
      published_samples += applied.samples.size();
    });
    ASSERT_EQ(out.kind, SessionState::FrameKind::applied);
  }
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  EXPECT_EQ(published_samples, 30 * kBatch) << "publish sees the frame before it moves to storage";
  EXPECT_GT(published_poses, 0u);
  EXPECT_EQ(storage.poses, published_poses) << "storage gets every published pose";
}

TEST(IngestPipeline, OneCommitCallPerTransactionGivesOneAckForAllItsFrames) {
  IngestPipeline pipeline(params(), false);
  pipeline.on_row_committed();
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 20);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);

  // WHEN one transaction commits the 20 frames (storage reports its last one)
  pipeline.on_committed(20);

  // THEN one ack covers them all
  EXPECT_EQ(pipeline.take_ack(0), 20u);
  EXPECT_EQ(pipeline.take_ack(0), 0u);
}

TEST(IngestPipeline, ACommitBeyondWhatWasAppliedAcknowledgesNothingUnapplied) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 2);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  pipeline.on_committed(1);
  pipeline.on_committed(7);
  EXPECT_EQ(pipeline.take_ack(0), 1u) << "only what was applied and committed";
}

TEST(IngestPipeline, DuplicateFramesAreAcknowledgedAgainAndNotStoredTwice) {
  // GIVEN frames 1..3 applied and committed through 3, acked
  IngestPipeline pipeline(params(), false);
  pipeline.on_row_committed();
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 3);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  pipeline.on_committed(3);
  ASSERT_EQ(pipeline.take_ack(0), 3u);

  // WHEN the device resumes and resends 2 and 3 (docs/protocol.md: it may resend older frames)
  pipeline.attach(0);
  EXPECT_EQ(pipeline.apply(frame(2), kWallUs).kind, SessionState::FrameKind::duplicate);
  EXPECT_EQ(pipeline.apply(frame(3), kWallUs).kind, SessionState::FrameKind::duplicate);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);

  // THEN they are answered with the committed point, not handed to storage again
  EXPECT_EQ(pipeline.take_ack(1), 3u);
  EXPECT_EQ(storage.seqs, (std::vector<std::uint32_t>{1, 2, 3}));

  // AND frame 4 carries on
  EXPECT_EQ(pipeline.apply(frame(4), kWallUs).kind, SessionState::FrameKind::applied);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  EXPECT_EQ(storage.seqs.back(), 4u);
}

TEST(IngestPipeline, ADuplicateBeforeAnyCommitOwesNoAck) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 1);
  EXPECT_EQ(pipeline.apply(frame(1), kWallUs).kind, SessionState::FrameKind::duplicate);
  EXPECT_EQ(pipeline.take_ack(0), 0u) << "seq 1 is not committed: nothing to acknowledge";
}

TEST(IngestPipeline, AResumeAfterARestartStartsFromTheStoredPoint) {
  // GIVEN a session rebuilt from storage with frames through 5 (its row and clock offset stored)
  IngestPipeline pipeline(params(), true);
  std::vector<ImuSample> stored;
  for (std::uint32_t seq = 1; seq <= 5; ++seq) {
    const auto batch = frame(seq);
    stored.insert(stored.end(), batch.samples.begin(), batch.samples.end());
  }
  pipeline.state().replay(5, stored);
  EXPECT_TRUE(pipeline.row_committed());

  // WHEN the device resumes from its own last ack, 3
  pipeline.attach(0);
  StorageCalls storage;
  EXPECT_EQ(pipeline.apply(frame(4), kWallUs).kind, SessionState::FrameKind::duplicate);
  EXPECT_EQ(pipeline.take_ack(0), 5u) << "the committed point, beyond the device's";
  EXPECT_EQ(pipeline.apply(frame(5), kWallUs).kind, SessionState::FrameKind::duplicate);
  apply_frames(pipeline, 6, 6);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);

  // THEN only new frames reach storage, without a new clock offset
  EXPECT_EQ(storage.seqs, (std::vector<std::uint32_t>{6}));
  EXPECT_FALSE(storage.clock_offsets_us.front().has_value());
}

TEST(IngestPipeline, AGapIsRefusedAndNothingOfItIsStored) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 1);
  const auto out = pipeline.apply(frame(3), kWallUs);
  EXPECT_EQ(out.kind, SessionState::FrameKind::gap);
  EXPECT_EQ(out.expected_seq, 2u);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  EXPECT_EQ(storage.seqs, (std::vector<std::uint32_t>{1}));
}

TEST(IngestPipeline, OnlyTheFirstFrameCarriesTheClockOffset) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 2);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  ASSERT_EQ(storage.clock_offsets_us.size(), 2u);
  EXPECT_EQ(storage.clock_offsets_us[0], kWallUs - 0) << "unix_us = t_us + offset, first sample t_us 0";
  EXPECT_FALSE(storage.clock_offsets_us[1].has_value());
}

TEST(IngestPipeline, BusyStorageKeepsTheFramesQueuedInOrderAndAcknowledgesNothing) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 3);

  // WHEN storage takes frame 1, then says busy
  storage.answers = {StoreResult::ok, StoreResult::busy};
  EXPECT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::busy);
  EXPECT_EQ(pipeline.queued_frames(), 2u);
  pipeline.on_committed(1);
  EXPECT_EQ(pipeline.take_ack(0), 1u);

  // THEN a retry hands 2 and 3 once each, in order
  EXPECT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  EXPECT_EQ(storage.seqs, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(pipeline.take_ack(0), 0u) << "2 and 3 are not committed";
}

TEST(IngestPipeline, AStorageRefusalFailsThePipelineAndAcknowledgesOnlyWhatWasCommitted) {
  // GIVEN frames 1..4, of which storage takes 1 and 2 and refuses 3 (disk full)
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 4);
  storage.answers = {StoreResult::ok, StoreResult::ok, StoreResult::unavailable};

  // WHEN it is handed the frames
  EXPECT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::failed);

  // THEN the pipeline has failed at 3, frame 4 never reaches storage, and a commit report that
  // comes after the failure acknowledges nothing (the session closes with storage_unavailable)
  EXPECT_TRUE(pipeline.failed());
  EXPECT_EQ(pipeline.failed_seq(), 3u);
  EXPECT_EQ(storage.seqs, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(pipeline.queued_frames(), 0u);
  pipeline.on_committed(2);
  EXPECT_EQ(pipeline.take_ack(0), 0u);
  EXPECT_EQ(pipeline.take_final_ack(), 0u);
  apply_frames(pipeline, 5, 5);
  EXPECT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::failed);
  EXPECT_EQ(storage.seqs.size(), 3u) << "nothing more goes to storage";
}

TEST(IngestPipeline, AFailedCommitAfterEarlierCommitsKeepsTheirAckAndNoMore) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  apply_frames(pipeline, 1, 3);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  pipeline.on_committed(1);

  // WHEN the transaction with 2 and 3 fails (storage reports the failure of 2)
  pipeline.on_store_failed(2);
  pipeline.on_committed(3);

  // THEN the final ack before the close is 1: committed, and nothing after it
  EXPECT_EQ(pipeline.take_final_ack(), 1u);
  EXPECT_EQ(pipeline.failed_seq(), 2u);
}

TEST(IngestPipeline, ACommitOrFailureReportedFromInsideTheWriteIsTakenAtOnce) {
  // GIVEN a store that commits inside append_frame (as the in-memory one), failing frame 2
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  apply_frames(pipeline, 1, 3);
  std::vector<std::uint32_t> written;
  const IngestPipeline::WriteFrame inline_store = [&](const FrameRecord& record) {
    written.push_back(record.seq);
    if (record.seq == 2) {
      pipeline.on_store_failed(record.seq);
    } else {
      pipeline.on_committed(record.seq);
    }
    return StoreResult::ok;
  };

  // WHEN the frames are written THEN 1 is acknowledged, 2 fails the pipeline, 3 is never written
  EXPECT_EQ(pipeline.write_pending(inline_store), IngestPipeline::Written::failed);
  EXPECT_EQ(written, (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(pipeline.failed_seq(), 2u);
  EXPECT_EQ(pipeline.take_final_ack(), 1u);
}

TEST(IngestPipeline, AnAckIntervalCoalescesAcksAndNeverDelaysOneForGood) {
  // GIVEN a connection that asked for acks at most every 250 ms
  IngestPipeline pipeline(params(), false);
  pipeline.attach(250);
  StorageCalls storage;
  apply_frames(pipeline, 1, 6);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);

  // WHEN commits come at 1000, 1010, 1100 and 1300 ms
  pipeline.on_committed(1);
  EXPECT_EQ(pipeline.take_ack(1000), 1u) << "the first ack goes at once";
  pipeline.on_committed(2);
  EXPECT_EQ(pipeline.take_ack(1010), 0u);
  pipeline.on_committed(4);
  EXPECT_EQ(pipeline.take_ack(1100), 0u);

  // THEN the held ack is due 250 ms after the last one and names the highest committed seq
  ASSERT_TRUE(pipeline.next_ack_due_ms());
  EXPECT_EQ(*pipeline.next_ack_due_ms(), 1250);
  EXPECT_EQ(pipeline.take_ack(1249), 0u);
  EXPECT_EQ(pipeline.take_ack(1250), 4u);
  EXPECT_FALSE(pipeline.next_ack_due_ms()) << "nothing waits";
  pipeline.on_committed(6);
  EXPECT_EQ(pipeline.take_ack(1300), 0u);
  EXPECT_EQ(*pipeline.next_ack_due_ms(), 1500);

  // AND before a close the final ack goes at once, whatever the interval
  EXPECT_EQ(pipeline.take_final_ack(), 6u);
  EXPECT_EQ(pipeline.take_final_ack(), 0u);
}

TEST(IngestPipeline, EachConnectionStartsItsAckIntervalAfresh) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(1000);
  StorageCalls storage;
  apply_frames(pipeline, 1, 2);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  pipeline.on_committed(1);
  ASSERT_EQ(pipeline.take_ack(0), 1u);
  pipeline.on_committed(2);
  ASSERT_EQ(pipeline.take_ack(10), 0u);

  // WHEN a resuming connection asks for no interval
  pipeline.attach(0);

  // THEN its welcome named 2 (the committed point) and no ack is owed until a new commit
  EXPECT_EQ(pipeline.last_ack_sent(), 2u);
  EXPECT_EQ(pipeline.take_ack(11), 0u);
  apply_frames(pipeline, 3, 3);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  pipeline.on_committed(3);
  EXPECT_EQ(pipeline.take_ack(12), 3u);
}

TEST(IngestPipeline, ANewSessionsRowMustCommitBeforeItsWelcome) {
  IngestPipeline fresh(params(), false);
  EXPECT_FALSE(fresh.row_committed());
  fresh.on_row_committed();
  EXPECT_TRUE(fresh.row_committed());
  const IngestPipeline restored(params(), true);
  EXPECT_TRUE(restored.row_committed()) << "a resumed session's row is stored already";
}

TEST(IngestPipeline, TeardownHappensOnceWhateverEndsTheSessionFirst) {
  // GIVEN a pipeline with a frame queued for storage
  IngestPipeline pipeline(params(), false);
  pipeline.attach(0);
  StorageCalls storage;
  storage.answers = {StoreResult::busy};
  apply_frames(pipeline, 1, 2);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::busy);

  // WHEN storage fails and then the session is terminated (or torn down twice)
  pipeline.on_store_failed(1);
  EXPECT_TRUE(pipeline.begin_teardown()) << "the first teardown runs";
  EXPECT_FALSE(pipeline.begin_teardown()) << "a second one finds it done";
  EXPECT_FALSE(pipeline.begin_teardown());

  // THEN nothing more reaches storage or the device
  EXPECT_TRUE(pipeline.torn_down());
  EXPECT_EQ(pipeline.queued_frames(), 0u);
  apply_frames(pipeline, 3, 3);
  pipeline.write_pending(storage.writer());
  EXPECT_TRUE(storage.seqs.empty());
}

TEST(IngestPipeline, TeardownWithoutAFailureStillAcknowledgesWhatWasCommitted) {
  IngestPipeline pipeline(params(), false);
  pipeline.attach(250);
  StorageCalls storage;
  apply_frames(pipeline, 1, 3);
  ASSERT_EQ(pipeline.write_pending(storage.writer()), IngestPipeline::Written::all);
  pipeline.on_committed(1);
  ASSERT_EQ(pipeline.take_ack(0), 1u);
  pipeline.on_committed(3);
  ASSERT_EQ(pipeline.take_ack(5), 0u) << "held by the interval";

  // WHEN the session ends (a shutdown) THEN the close is preceded by the ack of 3
  ASSERT_TRUE(pipeline.begin_teardown());
  EXPECT_EQ(pipeline.take_final_ack(), 3u);
  EXPECT_FALSE(pipeline.begin_teardown());
}

}  // namespace
}  // namespace pdr::server
