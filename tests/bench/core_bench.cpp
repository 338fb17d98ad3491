// Estimator cost per sample (Google Benchmark). Run by hand on a release build with
//   tests/bench/core_bench.sh build/release
// which prints the medians of 5 repetitions. Targets: ekf <= 0.8 us/sample and
// seed <= 100 ns/sample on one core; pdr-track on a 16,000-sample file (parsing included)
// well under a second.
//
// The machine is shared and noisy, so every figure is also reported against a baseline run in
// the same process: BM_CoreBaselineRotation is the bare exponential-map attitude update (the
// cheapest part every mode does). One iteration is one sample, so Time is the cost per sample;
// tests/bench/core_bench.sh prints the medians and the ratios to the baseline.
//
// Input: a real recording (openshoe-loop-02, 250 Hz, 16,420 samples) when ../shared/datasets
// is there, otherwise a simulated 100 Hz walk of the same length, so that the benchmark runs
// in any clone. Samples are replayed in a loop with time shifted, so the estimator stays in
// tracking (calibrated once, then walking) for as many iterations as the library wants.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "pdr/core/estimator.h"
#include "pdr/proto/recording_csv.h"
#include "pdr/sim/foot_walk.h"
#include "pdr/track/track.h"

namespace {

const std::string kRecording = std::string(PDR_DATASETS_DIR) + "/openshoe-loop-02.csv";

const std::vector<pdr::ImuSample>& walk_samples() {
  static const std::vector<pdr::ImuSample> samples = [] {
    if (std::filesystem::exists(kRecording)) {
      return pdr::proto::read_recording_csv_file(kRecording).samples;
    }
    pdr::sim::FootWalkSettings settings;
    return pdr::sim::simulate_foot_walk(settings).samples;
  }();
  return samples;
}

// Feeds the walk again and again; each lap is shifted in time so that time never goes back.
void run_estimator(benchmark::State& state, pdr::EstimatorSettings settings) {
  const std::vector<pdr::ImuSample>& samples = walk_samples();
  const std::int64_t lap_us = samples.back().t_us - samples.front().t_us + 10'000;
  pdr::Estimator estimator(settings);
  std::size_t index = 0;
  std::int64_t offset_us = 0;
  for (auto _ : state) {
    pdr::ImuSample sample = samples[index];
    sample.t_us += offset_us;
    benchmark::DoNotOptimize(estimator.update(sample));
    if (++index == samples.size()) {
      index = 0;
      offset_us += lap_us;
    }
  }
  state.SetItemsProcessed(state.iterations());  // one iteration = one sample
}

void BM_CoreBaselineRotation(benchmark::State& state) {
  // q <- q * exp(omega dt): the floor under every mode's per-sample cost.
  Eigen::Quaterniond q_nav_from_body = Eigen::Quaterniond::Identity();
  const Eigen::Vector3d rotation_rad(1e-3, -2e-3, 5e-4);
  for (auto _ : state) {
    const double angle_rad = rotation_rad.norm();
    q_nav_from_body = q_nav_from_body * Eigen::Quaterniond(Eigen::AngleAxisd(
                                            angle_rad, rotation_rad / angle_rad));
    q_nav_from_body.normalize();
    benchmark::DoNotOptimize(q_nav_from_body);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CoreBaselineRotation);

void BM_CoreEkfPerSample(benchmark::State& state) {
  pdr::EstimatorSettings settings;
  settings.mode = pdr::Mode::ekf;
  run_estimator(state, settings);
}
BENCHMARK(BM_CoreEkfPerSample);

void BM_CoreSeedPerSample(benchmark::State& state) {
  pdr::EstimatorSettings settings;
  settings.mode = pdr::Mode::seed;
  run_estimator(state, settings);
}
BENCHMARK(BM_CoreSeedPerSample);

// The whole pdr-track run in process: parse the CSV, track, format the trajectory CSV.
void BM_TrackRecordingFile(benchmark::State& state) {
  if (!std::filesystem::exists(kRecording)) {
    state.SkipWithError("needs ../shared/datasets/openshoe-loop-02.csv");
    return;
  }
  for (auto _ : state) {
    std::ostringstream out;
    std::ostringstream err;
    benchmark::DoNotOptimize(pdr::track::run({kRecording}, out, err));
    benchmark::DoNotOptimize(out.str().size());
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(walk_samples().size()));
}
BENCHMARK(BM_TrackRecordingFile)->Unit(benchmark::kMillisecond);

}  // namespace
