// Decode cost of one 10-sample frame, as pdr-server pays it for every frame a device sends:
// the JSON samples message through the nlohmann-json DOM, through the one-pass fast
// path, and through decode_client_text() (fast path first, as the server calls it), with the
// binary float64 frame as the baseline. One iteration is one frame.
//   build/release/tests/bench/pdr_bench --benchmark_filter=BM_ProtoDecode --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "json_samples_fast.h"
#include "pdr/proto/binary_frame.h"
#include "pdr/proto/json_codec.h"

namespace {

using namespace pdr;

// Ten samples of a foot-mounted IMU at 100 Hz: noisy readings, so the encoder writes about 17
// significant digits per value, as a real device's doubles give.
std::vector<ImuSample> ten_samples() {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<ImuSample> samples(10);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i] = {1'700'000'000'000'000 + static_cast<std::int64_t>(i) * 10'000,
                  {noise(rng), noise(rng), 9.80665 + noise(rng)},
                  {noise(rng), noise(rng), noise(rng)}};
  }
  return samples;
}

const std::vector<ImuSample> kSamples = ten_samples();
const std::string kJsonFrame = proto::encode_samples_json(1234, kSamples);
const std::string kBinaryFrame = proto::encode_binary_frame(1234, kSamples);
const proto::DecodeLimits kLimits{};

// A benchmark that decodes nothing would measure nothing: fail loudly instead.
void require(bool decoded, benchmark::State& state) {
  if (!decoded) state.SkipWithError("frame did not decode");
}

void BM_ProtoDecodeJsonDom(benchmark::State& state) {
  for (auto _ : state) {
    proto::Result<proto::ClientMessage> result =
        proto::detail::decode_client_text_dom(kJsonFrame, kLimits);
    require(result.ok(), state);
    benchmark::DoNotOptimize(result);
  }
  state.counters["bytes"] = static_cast<double>(kJsonFrame.size());
}
BENCHMARK(BM_ProtoDecodeJsonDom);

void BM_ProtoDecodeJsonFast(benchmark::State& state) {
  for (auto _ : state) {
    std::optional<proto::SampleBatch> batch = proto::detail::decode_samples_fast(kJsonFrame, kLimits);
    require(batch.has_value(), state);
    benchmark::DoNotOptimize(batch);
  }
}
BENCHMARK(BM_ProtoDecodeJsonFast);

void BM_ProtoDecodeClientText(benchmark::State& state) {
  for (auto _ : state) {
    proto::Result<proto::ClientMessage> result = proto::decode_client_text(kJsonFrame, kLimits);
    require(result.ok(), state);
    benchmark::DoNotOptimize(result);
  }
}
BENCHMARK(BM_ProtoDecodeClientText);

void BM_ProtoDecodeBinary(benchmark::State& state) {
  for (auto _ : state) {
    proto::Result<proto::SampleBatch> result = proto::decode_binary_frame(kBinaryFrame, kLimits);
    require(result.ok(), state);
    benchmark::DoNotOptimize(result);
  }
  state.counters["bytes"] = static_cast<double>(kBinaryFrame.size());
}
BENCHMARK(BM_ProtoDecodeBinary);

}  // namespace
