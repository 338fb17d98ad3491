// Every Store backend (SQLite in a temporary folder, PostgreSQL on a real server): sessions,
// raw samples, poses, steps, revisions, tokens. Each test: GIVEN a fresh store, WHEN it writes and flushes, THEN a read
// returns exactly what went in.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "expect_same.h"
#include "store_backends.h"
#include "store_fixtures.h"

namespace pdr::storage {
namespace {

namespace fs = std::filesystem;

using pdr::test::committed;
using pdr::test::expect_same;

BatchingOptions fast_options() {
  BatchingOptions options;
  options.sample_linger_ms = 10;
  options.pose_linger_ms = 10;
  options.commit_interval_ms = 1;
  return options;
}

/// Full-mantissa values, so that any rounding on the way would show.
ImuSample sample_at(std::int64_t i) {
  const double x = static_cast<double>(i);
  ImuSample s;
  s.t_us = 1'000'000 + i * 10'000;
  s.accel_mps2 = {0.1 * std::sin(x), -0.2 * std::cos(x), 9.81 + 1e-3 * std::sin(3 * x)};
  s.gyro_radps = {1e-3 * std::cos(x), std::sqrt(2.0) * 1e-4 * x, -std::exp(-x / 1000)};
  return s;
}

std::vector<ImuSample> batch(std::int64_t seq, std::int64_t samples_per_batch = 10) {
  std::vector<ImuSample> out;
  for (std::int64_t i = 0; i < samples_per_batch; ++i)
    out.push_back(sample_at((seq - 1) * samples_per_batch + i));
  return out;
}

Pose pose_at(std::int64_t i) {
  const double x = static_cast<double>(i);
  Pose p;
  p.t_us = 1'000'000 + i * 100'000;
  p.p_nav_m = {std::cos(x / 100) * 10, std::sin(x / 100) * 10, 1e-3 * x};
  p.v_nav_mps = {-std::sin(x / 100) * 0.1, std::cos(x / 100) * 0.1, 0.0};
  p.q_nav_from_body = {std::cos(x / 200), 0.0, 0.0, std::sin(x / 200)};
  p.stance = i % 3 == 0;
  return p;
}

NewSession new_session(const std::string& id, const std::string& device = "foot-01",
                       std::int64_t started_unix_us = 1'700'000'000'000'000) {
  NewSession s;
  s.id = id;
  s.device_id = device;
  s.started_unix_us = started_unix_us;
  s.sample_rate_hz = 100.0;
  s.placement = "foot";
  s.estimator_mode = "ekf";
  s.settings_json = R"({"mode":"ekf","calibration":true})";
  return s;
}

std::error_code create(Store& store, NewSession session) {
  return committed([&](CommitCallback cb) { return store.create_session(std::move(session), cb); });
}

std::vector<ImuSample> all_samples(const Store& store, const std::string& id) {
  std::vector<ImuSample> out;
  for (const SampleChunk& chunk : store.read_samples(id, 0, 1'000'000'000))
    out.insert(out.end(), chunk.samples.begin(), chunk.samples.end());
  return out;
}

class StorageStore : public pdr::test::StoreBackendTest {};

TEST_P(StorageStore, SessionRoundTrip) {
  auto store = open(fast_options());
  NewSession s = new_session("s1");
  s.anchor = GeoAnchor{48.1, 11.5, 520.0, 0.25};
  ASSERT_FALSE(create(*store, s));

  const auto info = store->get_session("s1");
  ASSERT_TRUE(info);
  EXPECT_EQ(info->device_id, "foot-01");
  EXPECT_EQ(info->started_unix_us, s.started_unix_us);
  EXPECT_EQ(info->status, SessionStatus::active);
  EXPECT_EQ(info->sample_rate_hz, 100.0);
  EXPECT_EQ(info->settings_json, s.settings_json);
  EXPECT_EQ(info->revision, kLiveRevision);
  ASSERT_TRUE(info->anchor);
  EXPECT_EQ(info->anchor->lat_deg, 48.1);
  EXPECT_EQ(info->anchor->heading_rad, 0.25);
  EXPECT_FALSE(info->ended_unix_us);
  EXPECT_FALSE(store->get_session("nope"));
}

TEST_P(StorageStore, DuplicateSessionIdIsAConflict) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  EXPECT_EQ(create(*store, new_session("s1")), make_error_code(Errc::conflict));
  EXPECT_TRUE(store->get_session("s1"));
}

TEST_P(StorageStore, UpdateChangesOnlyGivenFields) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  SessionUpdate update;
  update.calibration_json = R"({"status":"calibrated"})";
  update.clock_offset_us = 123;
  ASSERT_FALSE(committed([&](CommitCallback cb) { return store->update_session("s1", update, cb); }));
  SessionUpdate close;
  close.status = SessionStatus::closed;
  close.ended_unix_us = 1'700'000'100'000'000;
  close.anchor = GeoAnchor{1.0, 2.0, 3.0, 4.0};
  ASSERT_FALSE(committed([&](CommitCallback cb) { return store->update_session("s1", close, cb); }));

  const auto info = store->get_session("s1");
  ASSERT_TRUE(info);
  EXPECT_EQ(info->calibration_json, update.calibration_json);
  EXPECT_EQ(info->clock_offset_us, 123);
  EXPECT_EQ(info->status, SessionStatus::closed);
  EXPECT_EQ(info->ended_unix_us, close.ended_unix_us);
  ASSERT_TRUE(info->anchor);
  EXPECT_EQ(info->anchor->alt_m, 3.0);
  EXPECT_EQ(info->settings_json, new_session("s1").settings_json);
  EXPECT_EQ(committed([&](CommitCallback cb) { return store->update_session("nope", close, cb); }),
            make_error_code(Errc::not_found));
}

TEST_P(StorageStore, SamplesRoundTripExactlyInSequenceOrder) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  for (std::int64_t seq = 1; seq <= 300; ++seq)
    ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), {}));
  store->flush();

  const std::vector<ImuSample> read = all_samples(*store, "s1");
  ASSERT_EQ(read.size(), 3000u);
  for (std::size_t i = 0; i < read.size(); ++i) expect_same(read[i], sample_at(static_cast<std::int64_t>(i)));
  EXPECT_EQ(store->last_sequence("s1"), 300);

  std::int64_t expected_first = 1;
  for (const SampleChunk& chunk : store->read_samples("s1", 0, 1'000'000)) {
    EXPECT_EQ(chunk.first_seq, expected_first);
    EXPECT_EQ(static_cast<std::int64_t>(chunk.samples.size()), 10 * (chunk.last_seq - chunk.first_seq + 1));
    expected_first = chunk.last_seq + 1;
  }
  EXPECT_EQ(expected_first, 301);
}

TEST_P(StorageStore, ReadSamplesPagesByWholeChunks) {
  BatchingOptions options = fast_options();
  options.max_chunk_samples = 50;
  auto store = open(options);
  ASSERT_FALSE(create(*store, new_session("s1")));
  for (std::int64_t seq = 1; seq <= 100; ++seq)
    ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), {}));
  store->flush();

  std::vector<ImuSample> paged;
  std::int64_t from_seq = 0;
  int pages = 0;
  for (;;) {
    const auto page = store->read_samples("s1", from_seq, 120);
    if (page.empty()) break;
    ++pages;
    for (const auto& chunk : page) paged.insert(paged.end(), chunk.samples.begin(), chunk.samples.end());
    from_seq = page.back().last_seq + 1;
  }
  EXPECT_EQ(paged.size(), 1000u);
  EXPECT_GE(pages, 7);
  for (std::size_t i = 0; i < paged.size(); ++i) EXPECT_EQ(paged[i].t_us, sample_at(static_cast<std::int64_t>(i)).t_us);
  // A from_seq inside a chunk returns that whole chunk (it starts at or before from_seq).
  const auto middle = store->read_samples("s1", 7, 1);
  ASSERT_FALSE(middle.empty());
  EXPECT_LE(middle.front().first_seq, 7);
  EXPECT_GE(middle.front().last_seq, 7);
  EXPECT_EQ(store->read_samples("s1", 101, 100).size(), 0u);
}

TEST_P(StorageStore, ResentBatchIsAcknowledgedNotStoredTwice) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  for (std::int64_t seq = 1; seq <= 5; ++seq)
    ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), {}));
  // GIVEN batches 1..5 WHEN 3 and 5 come again (a resume) THEN both are acknowledged
  EXPECT_FALSE(committed([&](CommitCallback cb) { return store->append_samples("s1", 3, batch(3), cb); }));
  EXPECT_FALSE(committed([&](CommitCallback cb) { return store->append_samples("s1", 5, batch(5), cb); }));
  // ... and the stream goes on from 6, nothing doubled.
  EXPECT_FALSE(committed([&](CommitCallback cb) { return store->append_samples("s1", 6, batch(6), cb); }));
  EXPECT_EQ(all_samples(*store, "s1").size(), 60u);
  EXPECT_EQ(store->last_sequence("s1"), 6);
}

TEST_P(StorageStore, GapAndUnknownSessionAreRefusedInTheCallback) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  ASSERT_FALSE(committed([&](CommitCallback cb) { return store->append_samples("s1", 1, batch(1), cb); }));
  EXPECT_EQ(committed([&](CommitCallback cb) { return store->append_samples("s1", 3, batch(3), cb); }),
            make_error_code(Errc::sequence_gap));
  EXPECT_EQ(committed([&](CommitCallback cb) { return store->append_samples("zz", 1, batch(1), cb); }),
            make_error_code(Errc::not_found));
  EXPECT_EQ(store->last_sequence("s1"), 1);
  EXPECT_THROW(store->last_sequence("zz"), StorageError);
}

TEST_P(StorageStore, FirstBatchMayStartAtAnySequence) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  EXPECT_FALSE(store->last_sequence("s1"));
  ASSERT_FALSE(committed([&](CommitCallback cb) { return store->append_samples("s1", 41, batch(41), cb); }));
  EXPECT_EQ(store->last_sequence("s1"), 41);
}

TEST_P(StorageStore, PosesRoundTripAndTimeRange) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  std::vector<Pose> sent;
  for (std::int64_t i = 0; i < 3600; ++i) sent.push_back(pose_at(i));
  for (std::size_t at = 0; at < sent.size(); at += 10)
    ASSERT_FALSE(store->append_poses("s1", kLiveRevision, {sent.begin() + at, sent.begin() + at + 10}, {}));
  store->flush();

  const Trajectory all = store->read_trajectory({"s1", {}, {}, {}, 0});
  ASSERT_EQ(all.poses.size(), sent.size());
  EXPECT_EQ(all.total_poses, 3600);
  for (std::size_t i = 0; i < sent.size(); ++i) expect_same(all.poses[i], sent[i]);

  // GIVEN a range ending mid-chunk THEN exactly the poses inside it, both ends inclusive.
  const Trajectory part = store->read_trajectory({"s1", {}, sent[1005].t_us, sent[2003].t_us, 0});
  ASSERT_EQ(part.poses.size(), 999u);
  EXPECT_EQ(part.poses.front().t_us, sent[1005].t_us);
  EXPECT_EQ(part.poses.back().t_us, sent[2003].t_us);

  const Trajectory reduced = store->read_trajectory({"s1", {}, {}, {}, 100});
  EXPECT_EQ(reduced.poses.size(), 100u);
  EXPECT_EQ(reduced.total_poses, 3600);
  EXPECT_EQ(reduced.poses.back().t_us, sent.back().t_us);

  const auto latest = store->latest_pose("s1");
  ASSERT_TRUE(latest);
  expect_same(*latest, sent.back());
}

TEST_P(StorageStore, ResentPosesAndStepsAreDropped) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  ASSERT_FALSE(store->append_poses("s1", kLiveRevision, {pose_at(0), pose_at(1), pose_at(2)}, {}));
  // A replay after a restart sends everything again, plus what is new.
  ASSERT_FALSE(store->append_poses("s1", kLiveRevision, {pose_at(1), pose_at(2), pose_at(3)}, {}));
  Step step;
  step.index = 1;
  step.t_us = 5;
  step.p_nav_m = {0.7, 0.1, 0.0};
  step.length_m = 0.71;
  ASSERT_FALSE(store->append_steps("s1", kLiveRevision, {step}, {}));
  Step again = step;
  again.length_m = 99.0;
  Step second = step;
  second.index = 2;
  second.t_us = 9;
  ASSERT_FALSE(store->append_steps("s1", kLiveRevision, {again, second}, {}));
  store->flush();

  EXPECT_EQ(store->read_trajectory({"s1", {}, {}, {}, 0}).poses.size(), 4u);
  const std::vector<Step> steps = store->read_steps("s1");
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[0].length_m, 0.71);
  EXPECT_EQ(steps[1].index, 2u);
  EXPECT_EQ(steps[0].p_nav_m.x, 0.7);
  // A time range keeps the steps within it, bounds included
  EXPECT_EQ(store->read_steps("s1", {}, 6, {}).size(), 1u);
  EXPECT_EQ(store->read_steps("s1", {}, {}, 5).size(), 1u);
  EXPECT_EQ(store->read_steps("s1", {}, 5, 9).size(), 2u);
  EXPECT_TRUE(store->read_steps("s1", {}, 6, 8).empty());
}

TEST_P(StorageStore, ReprocessingCreatesANewRevisionAndKeepsTheOld) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  ASSERT_FALSE(store->append_poses("s1", kLiveRevision, {pose_at(0), pose_at(1)}, {}));
  const std::int32_t revision = store->create_revision("s1", "seed", R"({"mode":"seed"})");
  EXPECT_EQ(revision, 2);
  ASSERT_FALSE(committed([&](CommitCallback cb) {
    return store->append_poses("s1", revision, {pose_at(0), pose_at(1), pose_at(2)}, cb);
  }));
  store->flush();

  EXPECT_EQ(store->read_trajectory({"s1", {}, {}, {}, 0}).poses.size(), 2u);
  EXPECT_EQ(store->read_trajectory({"s1", revision, {}, {}, 0}).poses.size(), 3u);
  store->set_current_revision("s1", revision);
  EXPECT_EQ(store->get_session("s1")->revision, revision);
  EXPECT_EQ(store->read_trajectory({"s1", {}, {}, {}, 0}).revision, revision);

  const auto revisions = store->list_revisions("s1");
  ASSERT_EQ(revisions.size(), 2u);
  EXPECT_FALSE(revisions[0].current);
  EXPECT_TRUE(revisions[1].current);
  EXPECT_EQ(revisions[1].estimator_mode, "seed");

  try {
    store->delete_revision("s1", revision);
    ADD_FAILURE() << "deleting the current revision must fail";
  } catch (const StorageError& error) {
    EXPECT_EQ(error.code(), Errc::conflict) << error.what();
  }
  store->set_current_revision("s1", kLiveRevision);
  EXPECT_TRUE(store->delete_revision("s1", revision));
  EXPECT_THROW(store->read_trajectory({"s1", revision, {}, {}, 0}), StorageError);
  EXPECT_EQ(committed([&](CommitCallback cb) {
              return store->append_poses("s1", 7, {pose_at(5)}, cb);
            }),
            make_error_code(Errc::not_found));
}

TEST_P(StorageStore, DeleteSessionRemovesEverythingItOwns) {
  auto store = open(fast_options());
  ASSERT_FALSE(create(*store, new_session("s1")));
  ASSERT_FALSE(create(*store, new_session("s2")));
  for (std::int64_t seq = 1; seq <= 20; ++seq) {
    ASSERT_FALSE(store->append_samples("s1", seq, batch(seq), {}));
    ASSERT_FALSE(store->append_samples("s2", seq, batch(seq), {}));
  }
  ASSERT_FALSE(store->append_poses("s1", kLiveRevision, {pose_at(0)}, {}));
  store->flush();
  EXPECT_TRUE(store->delete_session("s1"));
  EXPECT_FALSE(store->delete_session("s1"));

  EXPECT_FALSE(store->get_session("s1"));
  EXPECT_THROW(store->read_samples("s1", 0, 10), StorageError);
  // A new session under the same id starts empty: no orphaned chunks came back.
  ASSERT_FALSE(create(*store, new_session("s1")));
  EXPECT_TRUE(all_samples(*store, "s1").empty());
  EXPECT_FALSE(store->latest_pose("s1"));
  EXPECT_EQ(all_samples(*store, "s2").size(), 200u);
  EXPECT_EQ(integrity(*store), "ok");
}

TEST_P(StorageStore, ListSessionsFiltersAndPaginatesNewestFirst) {
  auto store = open(fast_options());
  const std::int64_t t0 = 1'700'000'000'000'000;
  const std::int64_t hour_us = 3'600'000'000;
  for (int i = 0; i < 25; ++i) {
    // Two sessions share each start time, so the pk tie-break is exercised.
    // (std::string + to_string trips a GCC 12 -O3 -Wrestrict false positive; append does not.)
    NewSession s = new_session(std::string("s").append(std::to_string(i)), i % 2 ? "dev-b" : "dev-a",
                               t0 + (i / 2) * hour_us);
    ASSERT_FALSE(create(*store, s));
    if (i % 5 == 0) {
      SessionUpdate close;
      close.status = SessionStatus::closed;
      close.ended_unix_us = s.started_unix_us + hour_us / 2;
      ASSERT_FALSE(committed([&](CommitCallback cb) { return store->update_session(s.id, close, cb); }));
    }
  }

  SessionFilter filter;
  filter.limit = 10;
  std::vector<SessionInfo> seen;
  int pages = 0;
  do {
    const SessionPage page = store->list_sessions(filter);
    seen.insert(seen.end(), page.sessions.begin(), page.sessions.end());
    filter.cursor = page.next_cursor;
    ++pages;
  } while (!filter.cursor.empty());
  EXPECT_EQ(pages, 3);
  ASSERT_EQ(seen.size(), 25u);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    ids.insert(seen[i].id);
    if (i > 0) {
      EXPECT_GE(seen[i - 1].started_unix_us, seen[i].started_unix_us);
    }
  }
  EXPECT_EQ(ids.size(), 25u) << "a page repeated or skipped a session";

  SessionFilter by_device;
  by_device.device_id = "dev-b";
  EXPECT_EQ(store->list_sessions(by_device).sessions.size(), 12u);
  SessionFilter closed;
  closed.status = SessionStatus::closed;
  EXPECT_EQ(store->list_sessions(closed).sessions.size(), 5u);
  // Overlapping hours [3.6, 5.2]: the 9 still-active sessions started by 5 h, and s10
  // (closed, 5 .. 5.5 h); s0 and s5 ended before 3.6 h.
  SessionFilter window;
  window.from_unix_us = t0 + 36 * hour_us / 10;
  window.to_unix_us = t0 + 52 * hour_us / 10;
  EXPECT_EQ(store->list_sessions(window).sessions.size(), 10u);
}

TEST_P(StorageStore, BadListArgumentsAreInvalid) {
  auto store = open(fast_options());
  SessionFilter filter;
  filter.cursor = "garbage";
  try {
    store->list_sessions(filter);
    ADD_FAILURE() << "a malformed cursor must be refused";
  } catch (const StorageError& error) {
    EXPECT_EQ(error.code(), Errc::invalid_argument);
  }
  filter.cursor.clear();
  filter.limit = 0;
  EXPECT_THROW(store->list_sessions(filter), StorageError);
}

TEST_P(StorageStore, TokensAreStoredOnlyAsHashes) {
  auto store = open(fast_options());
  const CreatedToken ingest = store->create_token({TokenScope::ingest, "foot-01", "lab"});
  const CreatedToken admin = store->create_token({TokenScope::admin, {}, ""});
  EXPECT_NE(ingest.secret, admin.secret);
  EXPECT_GE(ingest.secret.size(), 32u);

  const auto found = store->authenticate(ingest.secret);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->id, ingest.info.id);
  EXPECT_EQ(found->scope, TokenScope::ingest);
  EXPECT_EQ(found->device_id, "foot-01");
  EXPECT_FALSE(store->authenticate("pdr_wrong"));
  EXPECT_FALSE(store->authenticate(""));
  EXPECT_EQ(store->list_tokens().size(), 2u);

  EXPECT_TRUE(store->revoke_token(ingest.info.id));
  EXPECT_FALSE(store->revoke_token(ingest.info.id));
  EXPECT_FALSE(store->authenticate(ingest.secret));
  EXPECT_TRUE(store->authenticate(admin.secret));

  // The secret itself appears nowhere in the database (the file, or a dump of it).
  const std::string bytes = raw_contents(std::move(store));
  ASSERT_GT(bytes.size(), 1000u) << "the database could not be read back";
  EXPECT_EQ(bytes.find(admin.secret), std::string::npos);
  EXPECT_EQ(bytes.find(admin.secret.substr(4)), std::string::npos);
}

TEST_P(StorageStore, RetentionDropsOldEndedDataOnly) {
  auto store = open(fast_options());
  const std::int64_t day_us = 86'400'000'000;
  const std::int64_t now_us = 1'800'000'000'000'000;
  auto add = [&](const std::string& id, std::int64_t age_days, bool close) {
    ASSERT_FALSE(create(*store, new_session(id, "d", now_us - age_days * day_us)));
    ASSERT_FALSE(store->append_samples(id, 1, batch(1), {}));
    ASSERT_FALSE(store->append_poses(id, kLiveRevision, {pose_at(0)}, {}));
    if (!close) return;
    SessionUpdate update;
    update.status = SessionStatus::closed;
    update.ended_unix_us = now_us - age_days * day_us;
    ASSERT_FALSE(committed([&](CommitCallback cb) { return store->update_session(id, update, cb); }));
  };
  add("ancient", 100, true);
  add("old", 40, true);
  add("recent", 2, true);
  add("long-active", 100, false);
  store->flush();

  const RetentionReport raw = store->apply_retention({30, {}}, now_us);
  EXPECT_EQ(raw.sessions_raw_purged, 2);
  EXPECT_TRUE(all_samples(*store, "old").empty());
  EXPECT_TRUE(store->get_session("old")->raw_purged_unix_us);
  EXPECT_TRUE(store->latest_pose("old")) << "raw retention keeps the trajectory";
  EXPECT_EQ(all_samples(*store, "recent").size(), 10u);
  EXPECT_EQ(all_samples(*store, "long-active").size(), 10u) << "active sessions are never purged";

  const RetentionReport whole = store->apply_retention({{}, 90}, now_us);
  EXPECT_EQ(whole.sessions_deleted, 1);
  EXPECT_FALSE(store->get_session("ancient"));
  EXPECT_TRUE(store->get_session("old"));
  EXPECT_TRUE(store->get_session("long-active"));
  EXPECT_EQ(integrity(*store), "ok");
}

TEST_P(StorageStore, ManyRetentionBatches) {
  auto store = open(fast_options());
  const std::int64_t day_us = 86'400'000'000;
  for (int i = 0; i < 40; ++i) {
    NewSession s = new_session("old" + std::to_string(i), "d", day_us);
    ASSERT_FALSE(create(*store, s));
    SessionUpdate update;
    update.status = SessionStatus::closed;
    ASSERT_FALSE(committed([&](CommitCallback cb) { return store->update_session(s.id, update, cb); }));
  }
  EXPECT_EQ(store->apply_retention({{}, 1}, 10 * day_us).sessions_deleted, 40);
  EXPECT_TRUE(store->list_sessions({}).sessions.empty());
}

PDR_INSTANTIATE_BACKENDS(StorageStore);

}  // namespace
}  // namespace pdr::storage
