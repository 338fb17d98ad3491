// Trajectory queries of a 1-hour, 100 Hz session (36,000 poses at 10 Hz) against a real
// pdr-server on this machine, over one keep-alive HTTP connection. Targets: JSON
// <= 50 ms and max_points=1000 <= 10 ms (medians). GET /healthz is the baseline: the cost of
// one HTTP round trip through the same server, so the ratio shows what the query itself costs.
//   pdr_rest_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
// It ends with each median as a ratio to /healthz's; server_cpu_ms is the server's CPU per query.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>

#include "http_client.h"
#include "pdr/proto/recording_csv.h"
#include "pdr/sim/foot_walk.h"
#include "process.h"

namespace {

using pdr::test::HttpClient;
using pdr::test::HttpResponse;

struct Fixture {
  pdr::test::TempDir data;
  std::optional<pdr::test::ChildProcess> server;
  unsigned short port = 0;
  std::string token;
  std::string session_id;
  double upload_s = 0.0;
  std::uintmax_t db_bytes = 0;
  std::size_t poses = 0;
};

Fixture& fixture() {
  // Destroyed at exit: the server is killed and the data directory removed.
  static const std::unique_ptr<Fixture> f = [] {
    auto fx = std::make_unique<Fixture>();
    const auto created = pdr::test::run_process(PDR_SERVER_EXE, {"token", "create", "--scope", "admin", "--data-dir",
                                                                 fx->data.path().string()});
    fx->token = created.out.substr(0, created.out.find('\n'));
    fx->server.emplace(PDR_SERVER_EXE, std::vector<std::string>{"--listen", "127.0.0.1:0", "--data-dir",
                                                                fx->data.path().string()});
    const std::string prefix = "listening on 127.0.0.1:";
    const auto line = fx->server->wait_for_stdout_line(prefix, std::chrono::seconds(60));
    if (!line) throw std::runtime_error("pdr-server did not start: " + fx->server->stderr_text());
    fx->port = static_cast<unsigned short>(std::stoul(line->substr(prefix.size())));
    // One hour of walking: 3,600 strides of 1.4 m out and back.
    pdr::sim::FootWalkSettings walk;
    walk.leg_m = 2518.0;
    pdr::proto::Recording recording;
    recording.samples = pdr::sim::simulate_foot_walk(walk).samples;
    std::ostringstream csv;
    pdr::proto::write_recording_csv(csv, recording);
    HttpClient client(fx->port, fx->token);
    const auto start = std::chrono::steady_clock::now();
    const HttpResponse uploaded =
        client.request("POST", "/v1/recordings?sample_rate_hz=100&output_rate_hz=10", csv.str(), "text/csv");
    fx->upload_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (uploaded.status != 201) throw std::runtime_error("upload failed: " + uploaded.body);
    fx->session_id = uploaded.json()["id"].get<std::string>();
    fx->poses = uploaded.json()["processed"]["poses"].get<std::size_t>();
    fx->db_bytes = std::filesystem::file_size(fx->data.path() / "pdr.sqlite3");
    std::cerr << "1-hour session: " << recording.samples.size() << " samples, " << fx->poses << " poses, upload+process "
              << fx->upload_s << " s, database file " << fx->db_bytes / 1048576.0 << " MiB (WAL not yet checkpointed)\n";
    return fx;
  }();
  return *f;
}

/// CPU seconds (user + system, all threads) the server process has used: the server's own cost
/// per query, which wall time on a shared 2-core machine only bounds from above.
double server_cpu_s(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));  // after "pid (comm) "
  std::string field;
  double ticks = 0.0;
  for (int i = 3; i <= 15 && fields >> field; ++i)
    if (i >= 14) ticks += std::stod(field);  // fields 14, 15: utime, stime
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

void run_query(benchmark::State& state, const std::string& target) {
  Fixture& f = fixture();
  HttpClient client(f.port, f.token);
  std::size_t bytes = 0;
  const double cpu_before_s = server_cpu_s(f.server->pid());
  for (auto _ : state) {
    const HttpResponse response = client.get(target);
    if (response.status != 200) {
      state.SkipWithError(("HTTP " + std::to_string(response.status) + " " + response.body.substr(0, 200)).c_str());
      break;
    }
    bytes = response.body.size();
    benchmark::DoNotOptimize(response.body.data());
  }
  const double server_ms = (server_cpu_s(f.server->pid()) - cpu_before_s) * 1e3;
  state.counters["server_cpu_ms"] = server_ms / static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1));
  state.counters["body_bytes"] = static_cast<double>(bytes);
  state.counters["poses"] = static_cast<double>(f.poses);
}

void BM_Healthz(benchmark::State& state) { run_query(state, "/healthz"); }
void BM_TrajectoryJson(benchmark::State& state) {
  run_query(state, "/v1/sessions/" + fixture().session_id + "/trajectory");
}
void BM_TrajectoryJsonMaxPoints1000(benchmark::State& state) {
  run_query(state, "/v1/sessions/" + fixture().session_id + "/trajectory?max_points=1000");
}
void BM_TrajectoryCsv(benchmark::State& state) {
  run_query(state, "/v1/sessions/" + fixture().session_id + "/trajectory?format=csv");
}
void BM_TrajectoryWindow10Min(benchmark::State& state) {
  // 10 minutes out of the hour, as epoch seconds (the upload started "now"): the range scan.
  const auto session = HttpClient(fixture().port, fixture().token).get("/v1/sessions/" + fixture().session_id).json();
  const double t0 = static_cast<double>(session["clock_offset_us"].get<std::int64_t>()) * 1e-6;
  std::ostringstream target;
  target.precision(15);
  target << "/v1/sessions/" << fixture().session_id << "/trajectory?from=" << t0 + 1200 << "&to=" << t0 + 1800;
  run_query(state, target.str());
}

// Real time decides the iteration count: the client mostly waits, and a CPU-time MinTime
// would repeat a 30 ms query for minutes.
BENCHMARK(BM_Healthz)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_TrajectoryJson)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_TrajectoryJsonMaxPoints1000)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_TrajectoryCsv)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_TrajectoryWindow10Min)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

/// The console report, plus each benchmark's median wall time (its only time without
/// repetitions) as a ratio to BM_Healthz's in the same process, printed at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (median || run.run_type == Run::RT_Iteration) medians_[run.run_name.function_name] = run.GetAdjustedRealTime();
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const auto baseline = medians_.find("BM_Healthz");
    if (baseline == medians_.end() || baseline->second <= 0.0) return;
    std::cout << "median wall time / BM_Healthz median (" << baseline->second << " ms):\n";
    for (const auto& [name, ms] : medians_) std::cout << "  " << name << ": " << ms / baseline->second << "\n";
  }

 private:
  std::map<std::string, double> medians_;  // ms (every benchmark here reports in ms)
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
