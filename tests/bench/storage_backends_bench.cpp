// SQLite against PostgreSQL behind the same Store interface, in one run on this machine (the
// PostgreSQL server runs here too, started by the benchmark, with fsync on as deployed).
// Run by hand (tests/bench/storage_backends.sh wraps it and prints medians):
//   pdr_bench --benchmark_filter=Backend --benchmark_repetitions=3
//
// - BM_BackendIngest/<backend>/<sessions>/<samples_per_chunk>: 10-sample batches plus one pose
//   per batch, appended as fast as the store accepts them, flushed: samples persisted per
//   second. Chunk sizes as the default linger yields at real-time pace (20 samples) or more.
//   Backends: 0 SQLite, 1 PostgreSQL multi-row INSERT, 2 PostgreSQL COPY.
// - BM_BackendTrajectoryQuery/<backend>: a 1-hour trajectory (36,000 poses at 10 Hz, in the
//   10-pose chunks live ingest writes), read whole.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pdr/storage/postgres_store.h"
#include "pdr/storage/sqlite_store.h"
#include "postgres_server.h"
#include "storage_bench_data.h"
#include "temp_dir.h"

namespace {

using namespace pdr;
using namespace pdr::storage;
using Clock = std::chrono::steady_clock;

using bench::kSamplesPerBatch;
using bench::make_batch;
using bench::make_pose;

/// One PostgreSQL server for the whole benchmark binary, fsync on.
pdr::test::PostgresServer& server() {
  static pdr::test::PostgresServer instance(true);
  return instance;
}

/// A fresh store of the backend (0 SQLite, 1 PostgreSQL INSERT, 2 PostgreSQL COPY).
struct BackendStore {
  BackendStore(std::int64_t backend, const BatchingOptions& batching) {
    if (backend == 0) {
      SqliteOptions o;
      static_cast<BatchingOptions&>(o) = batching;
      store = open_sqlite_store(dir.path(), o);
      return;
    }
    PostgresOptions o;
    static_cast<BatchingOptions&>(o) = batching;
    o.bulk_write = backend == 2 ? BulkWrite::copy : BulkWrite::insert;
    store = open_postgres_store(server().create_database(), o);
  }
  pdr::test::TempDir dir{"pdr-storage-bench"};
  std::unique_ptr<Store> store;
};

const char* backend_label(std::int64_t backend) {
  return backend == 0 ? "sqlite" : backend == 1 ? "postgres_insert" : "postgres_copy";
}

void create_sessions(Store& store, int count) {
  for (int s = 0; s < count; ++s) {
    NewSession session;
    session.id = "session-" + std::to_string(s);
    session.device_id = "device-" + std::to_string(s);
    session.started_unix_us = 1'700'000'000'000'000 + s;
    session.sample_rate_hz = 100.0;
    session.placement = "foot";
    session.estimator_mode = "ekf";
    while (store.create_session(session, {})) std::this_thread::yield();
  }
  store.flush();
}

template <typename Append>
void with_backpressure(Append&& append) {
  while (append()) std::this_thread::sleep_for(std::chrono::microseconds(200));
}

void BM_BackendIngest(benchmark::State& state) {
  if (state.range(0) > 0 && pdr::test::PostgresServer::unavailable_reason()) {
    state.SkipWithError(pdr::test::PostgresServer::unavailable_reason()->c_str());
    return;
  }
  const int sessions = static_cast<int>(state.range(1));
  constexpr int kRounds = 20;  // batches per session per iteration
  BatchingOptions batching;
  batching.max_chunk_samples = static_cast<std::int32_t>(state.range(2));
  batching.max_chunk_poses = 10;
  BackendStore backend(state.range(0), batching);
  Store& store = *backend.store;
  create_sessions(store, sessions);
  std::vector<std::string> ids;
  for (int s = 0; s < sessions; ++s) ids.push_back("session-" + std::to_string(s));
  std::int64_t seq = 0;
  std::int64_t samples = 0;
  std::atomic<std::int64_t> failed{0};
  for (auto _ : state) {
    const auto start = Clock::now();
    for (int round = 0; round < kRounds; ++round) {
      ++seq;
      const std::vector<ImuSample> batch = make_batch(seq);
      for (const std::string& id : ids) {
        with_backpressure([&] {
          return store.append_samples(id, seq, batch, [&](std::error_code ec) {
            if (ec) ++failed;
          });
        });
        with_backpressure([&] { return store.append_poses(id, kLiveRevision, {make_pose(seq)}, {}); });
      }
    }
    store.flush();  // persisted: every callback has run after its COMMIT
    state.SetIterationTime(std::chrono::duration<double>(Clock::now() - start).count());
    samples += std::int64_t{kRounds} * sessions * kSamplesPerBatch;
  }
  state.SetLabel(backend_label(state.range(0)));
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.counters["failed"] = static_cast<double>(failed.load());
  state.counters["transactions"] = static_cast<double>(store.stats().transactions);
}
BENCHMARK(BM_BackendIngest)
    ->ArgNames({"backend", "sessions", "samples_per_chunk"})
    ->ArgsProduct({{0, 1, 2}, {5000}, {20, 100}})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

void BM_BackendTrajectoryQuery(benchmark::State& state) {
  if (state.range(0) > 0 && pdr::test::PostgresServer::unavailable_reason()) {
    state.SkipWithError(pdr::test::PostgresServer::unavailable_reason()->c_str());
    return;
  }
  constexpr std::int64_t kPosesPerHour = 36'000;  // 10 Hz
  BatchingOptions batching;
  batching.max_chunk_poses = 10;  // what live ingest writes (1 s linger at 10 Hz)
  BackendStore backend(state.range(0), batching);
  Store& store = *backend.store;
  create_sessions(store, 1);
  for (std::int64_t i = 0; i < kPosesPerHour; i += 10) {
    std::vector<Pose> poses;
    for (std::int64_t k = i; k < i + 10; ++k) poses.push_back(make_pose(k));
    with_backpressure([&] { return store.append_poses("session-0", kLiveRevision, poses, {}); });
  }
  store.flush();
  TrajectoryQuery query;
  query.session_id = "session-0";
  std::size_t returned = 0;
  for (auto _ : state) {
    const Trajectory trajectory = store.read_trajectory(query);
    returned = trajectory.poses.size();
    benchmark::DoNotOptimize(trajectory.poses.data());
  }
  state.SetLabel(backend_label(state.range(0)));
  state.counters["poses_returned"] = static_cast<double>(returned);
}
BENCHMARK(BM_BackendTrajectoryQuery)->ArgName("backend")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
