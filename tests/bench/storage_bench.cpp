// Storage benchmarks (Google Benchmark). Run by hand, e.g.
//   pdr_bench --benchmark_filter=Storage --benchmark_repetitions=3
//             --benchmark_report_aggregates_only=true
// and read the medians. Databases go to $TMPDIR (default /tmp) and are deleted afterwards.
//
// - BM_StorageIngestUnpaced: 5,000 sessions, 10-sample batches + one pose per batch (10 Hz at
//   100 Hz), appended as fast as the store accepts them; chunk sizes capped to what the
//   default linger yields at real-time pace (20 samples, 10 poses), so rows/s are realistic.
// - BM_StorageIngestPaced: the same 5,000 sessions in real time (500k samples/s, 50k poses/s)
//   with default options: does the writer keep up, how long do acks take, how long does an
//   append call block the caller (it must not wait on disk).
// - BM_StorageTrajectoryQuery: one session-hour at 10 Hz (36,000 poses), all of it or reduced
//   to 1,000 points, from live-sized (10-pose) or bulk (256-pose) chunks.
// - BM_StorageSizePerSessionHour: bytes of one session-hour at 100 Hz (raw, poses, steps).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "pdr/storage/sqlite_store.h"
#include "storage_bench_data.h"
#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;
using namespace pdr;
using namespace pdr::storage;
using Clock = std::chrono::steady_clock;

using pdr::test::TempDir;
/// Databases go to $TMPDIR/pdr-storage-bench-XXXXXX, as storage_load.sh names its own.
constexpr const char* kTempDirPrefix = "pdr-storage-bench";

using bench::kSamplesPerBatch;
using bench::make_batch;
using bench::make_pose;

void create_sessions(Store& store, int count) {
  std::atomic<int> done{0};
  for (int s = 0; s < count; ++s) {
    NewSession session;
    session.id = "session-" + std::to_string(s);
    session.device_id = "device-" + std::to_string(s);
    session.started_unix_us = 1'700'000'000'000'000 + s;
    session.sample_rate_hz = 100.0;
    session.placement = "foot";
    session.estimator_mode = "ekf";
    while (store.create_session(session, [&](std::error_code) { ++done; }))
      std::this_thread::yield();
  }
  store.flush();
}

/// Appends, retrying while the queue says queue_full; returns how long the caller was held.
template <typename Append>
Clock::duration append_with_backpressure(Append&& append) {
  const auto start = Clock::now();
  while (append()) std::this_thread::sleep_for(std::chrono::microseconds(200));
  return Clock::now() - start;
}

/// CPU seconds of the whole process (producer, writer and readers), user + system.
double process_cpu_s() {
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

/// Bytes this process has written with write/pwrite so far (/proc/self/io "wchar").
double process_written_bytes() {
  std::FILE* io = std::fopen("/proc/self/io", "r");
  if (!io) return 0.0;
  char key[64];
  unsigned long long value = 0;
  double written = 0.0;
  while (std::fscanf(io, "%63s %llu", key, &value) == 2)
    if (std::string(key) == "wchar:") written = static_cast<double>(value);
  std::fclose(io);
  return written;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(p * static_cast<double>(values.size() - 1))];
}

void BM_StorageIngestUnpaced(benchmark::State& state) {
  const int sessions = static_cast<int>(state.range(0));
  constexpr int kRounds = 20;  // batches per session per iteration
  SqliteOptions options;
  options.max_chunk_samples = static_cast<std::int32_t>(state.range(1));
  options.max_chunk_poses = 10;
  TempDir dir(kTempDirPrefix);
  auto store = open_sqlite_store(dir.path(), options);
  create_sessions(*store, sessions);
  std::vector<std::string> ids;
  for (int s = 0; s < sessions; ++s) ids.push_back("session-" + std::to_string(s));
  std::int64_t seq = 0;
  std::atomic<std::int64_t> acked{0};
  std::int64_t samples = 0;
  const double cpu_start_s = process_cpu_s();
  const double written_start = process_written_bytes();
  for (auto _ : state) {
    const auto start = Clock::now();
    for (int round = 0; round < kRounds; ++round) {
      ++seq;
      const std::vector<ImuSample> batch = make_batch(seq);
      for (const std::string& id : ids) {
        append_with_backpressure(
            [&] { return store->append_samples(id, seq, batch, [&](std::error_code) { ++acked; }); });
        append_with_backpressure(
            [&] { return store->append_poses(id, kLiveRevision, {make_pose(seq)}, {}); });
      }
    }
    store->flush();
    state.SetIterationTime(std::chrono::duration<double>(Clock::now() - start).count());
    samples += std::int64_t{kRounds} * sessions * kSamplesPerBatch;
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.counters["poses_per_s"] = benchmark::Counter(static_cast<double>(samples / kSamplesPerBatch), benchmark::Counter::kIsRate);
  state.counters["acked"] = static_cast<double>(acked.load());
  // Load-independent: CPU the whole process spent per million samples (with their poses).
  state.counters["cpu_s_per_M_samples"] = (process_cpu_s() - cpu_start_s) / (1e-6 * static_cast<double>(samples));
  // WAL + checkpoint writes per sample, against the 56 bytes a sample is worth.
  state.counters["written_B_per_sample"] = (process_written_bytes() - written_start) / static_cast<double>(samples);
}
BENCHMARK(BM_StorageIngestUnpaced)
    ->ArgNames({"sessions", "samples_per_chunk"})
    ->Args({5000, 20})
    ->Args({5000, 50})
    ->Args({5000, 100})
    ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);

struct PacedResult {
  std::vector<double> ack_ms;
  std::vector<double> call_us;
  std::int64_t max_queue = 0;
  std::int64_t refused = 0;
};

void BM_StorageIngestPaced(benchmark::State& state) {
  const int sessions = static_cast<int>(state.range(0));
  constexpr int kSeconds = 5;
  constexpr int kBatchesPerSecond = 10;  // 100 Hz in 10-sample batches
  TempDir dir(kTempDirPrefix);
  auto store = open_sqlite_store(dir.path());
  create_sessions(*store, sessions);
  std::vector<std::string> ids;
  for (int s = 0; s < sessions; ++s) ids.push_back("session-" + std::to_string(s));
  PacedResult result;
  std::mutex ack_mutex;
  const double cpu_start_s = process_cpu_s();
  double busy_s = 0.0;
  for (auto _ : state) {
    const auto start = Clock::now();
    const std::int64_t first_seq = 1 + std::int64_t{kSeconds} * kBatchesPerSecond * state.iterations();
    for (std::int64_t tick = 0; tick < kSeconds * kBatchesPerSecond; ++tick) {
      // Every 100 ms each session sends one batch; spread over the interval like real devices.
      const std::int64_t seq = first_seq + tick;
      const std::vector<ImuSample> batch = make_batch(seq);
      const auto tick_start = start + std::chrono::milliseconds(100 * tick);
      for (int s = 0; s < sessions; ++s) {
        std::this_thread::sleep_until(tick_start + std::chrono::microseconds(100'000LL * s / sessions));
        const auto sent = Clock::now();
        auto ack = [&, sent](std::error_code) {
          const double ms = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
          std::lock_guard lock(ack_mutex);
          result.ack_ms.push_back(ms);
        };
        const auto call_start = Clock::now();
        if (store->append_samples(ids[s], seq, batch, ack)) ++result.refused;
        if (store->append_poses(ids[s], kLiveRevision, {make_pose(seq)}, {})) ++result.refused;
        result.call_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - call_start).count());
        if (s % 256 == 0) result.max_queue = std::max(result.max_queue, store->stats().queued_records);
      }
    }
    const auto sent_all = Clock::now();
    store->flush();
    busy_s += std::chrono::duration<double>(sent_all - start).count();
    state.SetIterationTime(std::chrono::duration<double>(sent_all - start).count());
  }
  // Share of one core the process used (producer + writer) while streaming in real time.
  state.counters["cpu_cores"] = (process_cpu_s() - cpu_start_s) / busy_s;
  state.counters["samples_per_s"] = benchmark::Counter(
      static_cast<double>(std::int64_t{sessions} * kSeconds * kBatchesPerSecond * kSamplesPerBatch * state.iterations()),
      benchmark::Counter::kIsRate);
  std::lock_guard lock(ack_mutex);
  state.counters["ack_p50_ms"] = percentile(result.ack_ms, 0.50);
  state.counters["ack_p99_ms"] = percentile(result.ack_ms, 0.99);
  state.counters["append_call_p99_us"] = percentile(result.call_us, 0.99);
  state.counters["append_call_max_us"] = percentile(result.call_us, 1.0);
  state.counters["max_queued_records"] = static_cast<double>(result.max_queue);
  state.counters["refused"] = static_cast<double>(result.refused);
}
BENCHMARK(BM_StorageIngestPaced)->Arg(5000)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);

constexpr std::int64_t kPosesPerHour = 36'000;  // 10 Hz

/// A store with one session-hour of poses in chunks of `poses_per_chunk`.
struct TrajectoryFixture {
  explicit TrajectoryFixture(std::int32_t poses_per_chunk) {
    SqliteOptions options;
    options.max_chunk_poses = poses_per_chunk;
    store = open_sqlite_store(dir.path(), options);
    create_sessions(*store, 1);
    for (std::int64_t i = 0; i < kPosesPerHour; i += 10) {
      std::vector<Pose> poses;
      for (std::int64_t k = i; k < i + 10; ++k) poses.push_back(make_pose(k));
      while (store->append_poses("session-0", kLiveRevision, poses, {})) std::this_thread::yield();
    }
    store->flush();
  }
  TempDir dir{kTempDirPrefix};
  std::unique_ptr<SqliteStore> store;
};

void BM_StorageTrajectoryQuery(benchmark::State& state) {
  TrajectoryFixture fixture(static_cast<std::int32_t>(state.range(0)));
  TrajectoryQuery query;
  query.session_id = "session-0";
  query.max_points = static_cast<std::int32_t>(state.range(1));
  std::size_t returned = 0;
  for (auto _ : state) {
    const Trajectory trajectory = fixture.store->read_trajectory(query);
    returned = trajectory.poses.size();
    benchmark::DoNotOptimize(trajectory.poses.data());
  }
  state.counters["poses_returned"] = static_cast<double>(returned);
}
BENCHMARK(BM_StorageTrajectoryQuery)
    ->ArgNames({"poses_per_chunk", "max_points"})
    ->Args({10, 0})
    ->Args({10, 1000})
    ->Args({256, 0})
    ->Args({256, 1000})
    ->Unit(benchmark::kMillisecond);

void BM_StorageSizePerSessionHour(benchmark::State& state) {
  constexpr std::int64_t kBatchesPerHour = 36'000;  // 360,000 samples at 100 Hz
  double megabytes = 0.0;
  for (auto _ : state) {
    TempDir dir(kTempDirPrefix);
    fs::path file;
    {
      SqliteOptions options;
      options.max_chunk_samples = static_cast<std::int32_t>(state.range(0));
      options.max_chunk_poses = static_cast<std::int32_t>(state.range(0) / kSamplesPerBatch);
      auto store = open_sqlite_store(dir.path(), options);
      file = store->path();
      create_sessions(*store, 1);
      for (std::int64_t seq = 1; seq <= kBatchesPerHour; ++seq) {
        while (store->append_samples("session-0", seq, make_batch(seq), {})) std::this_thread::yield();
        while (store->append_poses("session-0", kLiveRevision, {make_pose(seq)}, {})) std::this_thread::yield();
        if (seq % 10 == 0) {  // ~1 step per second
          Step step;
          step.index = static_cast<std::uint32_t>(seq / 10);
          step.t_us = seq * 100'000;
          step.length_m = 0.7;
          while (store->append_steps("session-0", kLiveRevision, {step}, {})) std::this_thread::yield();
        }
      }
    }  // closing checkpoints the WAL into the file
    megabytes = static_cast<double>(fs::file_size(file)) / 1e6;
  }
  state.counters["MB_per_session_hour"] = megabytes;
  state.counters["raw_MB_floor"] = 360'000.0 * 56 / 1e6;  // the samples' own bytes
}
BENCHMARK(BM_StorageSizePerSessionHour)
    ->ArgName("samples_per_chunk")
    ->Arg(20)
    ->Arg(512)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
