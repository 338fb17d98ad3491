#include <sys/resource.h>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <cmath>
#include <exception>
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "device.h"
#include "pdr/loadgen/loadgen.h"
#include "pdr/sim/foot_walk.h"
#include "pdr/wsclient/url.h"

namespace pdr::loadgen {

namespace {

using Clock = std::chrono::steady_clock;
using Seconds = std::chrono::duration<double>;

// Frames due within this of each other leave on one wakeup of their thread's Pacer. Longer
// ticks save a little more loadgen CPU but send bigger bursts, which the server then queues
// (2 ms raised the median latency at 1,000 sessions; 5 ms doubled it).
constexpr Clock::duration kPacingTick = std::chrono::milliseconds(1);

// Every connection is a file descriptor: 10,000 sessions need more than the usual 1024.
std::uint64_t raise_open_file_limit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return 0;
  limit.rlim_cur = limit.rlim_max;
  setrlimit(RLIMIT_NOFILE, &limit);
  getrlimit(RLIMIT_NOFILE, &limit);
  return limit.rlim_cur;
}

Clock::duration to_duration(double seconds) {
  return std::chrono::duration_cast<Clock::duration>(Seconds(seconds));
}

LoadPlan make_plan(const LoadOptions& options) {
  LoadPlan plan;
  plan.endpoint = wsclient::parse_ws_url(options.server_url);
  if (plan.endpoint.target == "/") plan.endpoint.target = "/v1/stream";
  sim::FootWalkSettings walk;
  walk.rate_hz = options.rate_hz;
  plan.walk = sim::simulate_foot_walk(walk).samples;  // one walk, replayed with offsets
  plan.rate_hz = options.rate_hz;
  plan.batch = options.batch;
  plan.binary = options.encoding == Encoding::binary;
  plan.compact = options.compact;
  plan.idle = options.idle;
  plan.token = options.token;
  plan.output_rate_hz = options.output_rate_hz;
  plan.ack_interval_ms = options.ack_interval_ms;
  plan.stream_duration = to_duration(options.duration_s);
  return plan;
}

struct Snapshot {
  Clock::time_point at;
  std::uint64_t samples_sent = 0;
  std::uint64_t samples_acked = 0;
};

Snapshot snapshot(const Counters& counters) {
  return {Clock::now(), counters.samples_sent.load(), counters.samples_acked.load()};
}

// The window in which every device streams: after the ramp, before the first device stops.
struct Window {
  Clock::time_point start;
  Clock::time_point end;
};

Window steady_window(const LoadOptions& options, Clock::time_point t0) {
  const double start_s = options.ramp_s + std::min(2.0, options.duration_s / 4.0);
  const double end_s = std::max(start_s + 1.0, options.duration_s);
  return {t0 + to_duration(start_s), t0 + to_duration(end_s)};
}

void print_progress(std::ostream& err, const Counters& counters, std::uint64_t finished) {
  std::ostringstream line;
  line << "pdr-loadgen: open " << counters.sessions_opened.load() << ", samples sent "
       << counters.samples_sent.load() << ", acked " << counters.samples_acked.load()
       << ", poses " << counters.poses_received.load() << ", finished " << finished << '\n';
  err << line.str() << std::flush;
}

struct RunState {
  Counters counters;
  std::atomic<bool> measuring{false};
  std::atomic<std::uint64_t> finished{0};
  std::optional<Snapshot> window_start;
  std::optional<Snapshot> window_end;
};

// Opens the sessions evenly over the ramp, then watches the run until every device is done.
void drive(const LoadOptions& options, std::vector<std::unique_ptr<Device>>& devices,
           RunState& state, Clock::time_point t0, std::ostream& err) {
  const Window window = steady_window(options, t0);
  const Clock::time_point give_up =
      t0 + to_duration(options.ramp_s + options.duration_s + options.drain_s + 30.0);
  Clock::time_point next_progress = t0 + std::chrono::seconds(1);
  std::size_t opened = 0;
  while (state.finished.load() < devices.size() && Clock::now() < give_up) {
    const Clock::time_point now = Clock::now();
    for (; opened < devices.size(); ++opened) {
      const double due_s =
          options.ramp_s * static_cast<double>(opened) / static_cast<double>(devices.size());
      if (t0 + to_duration(due_s) > now) break;
      devices[opened]->start();
    }
    if (!state.window_start && now >= window.start) {
      state.window_start = snapshot(state.counters);
      state.measuring = true;
    }
    if (!state.window_end && now >= window.end) {
      state.window_end = snapshot(state.counters);
      state.measuring = false;
    }
    if (now >= next_progress) {
      print_progress(err, state.counters, state.finished.load());
      next_progress += std::chrono::seconds(1);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(opened < devices.size() ? 1 : 20));
  }
}

std::string errors_text(const std::map<std::string, std::uint64_t>& errors) {
  if (errors.empty()) return "none";
  std::string text;
  for (const auto& [code, count] : errors) {
    text += (text.empty() ? "" : ",") + code + ":" + std::to_string(count);
  }
  return text;
}

void print_rates(std::ostream& out, const LoadOptions& options, const RunState& state) {
  const double target = options.sessions * options.rate_hz;
  out << "target_samples_per_s=" << target << '\n';
  if (!state.window_start || !state.window_end) {
    out << "steady_window_s=0\n";
    return;
  }
  const double span_s = Seconds(state.window_end->at - state.window_start->at).count();
  const auto rate = [&](std::uint64_t Snapshot::*field) {
    return static_cast<double>(*state.window_end.*field - *state.window_start.*field) / span_s;
  };
  out << "steady_window_s=" << span_s << '\n'
      << "sent_samples_per_s=" << rate(&Snapshot::samples_sent) << '\n'
      << "accepted_samples_per_s=" << rate(&Snapshot::samples_acked) << '\n';
}

void print_report(std::ostream& out, const LoadOptions& options, const RunState& state,
                  const LatencyHistogram& latency, const LatencyHistogram& ack_latency) {
  const Counters& c = state.counters;
  std::ostringstream report;
  report << std::fixed << std::setprecision(2);
  report << "sessions=" << options.sessions << " opened=" << c.sessions_opened.load()
         << " ended=" << c.sessions_ended.load() << " failed=" << c.sessions_failed.load() << '\n'
         << "encoding=" << (options.encoding == Encoding::json ? "json" : options.compact ? "binary-f32" : "binary")
         << " batch=" << options.batch << " rate_hz=" << options.rate_hz
         << " duration_s=" << options.duration_s << " threads=" << options.threads << '\n';
  print_rates(report, options, state);
  report << "frames_sent=" << c.frames_sent.load() << " samples_sent=" << c.samples_sent.load()
         << " samples_acked=" << c.samples_acked.load() << " acks=" << c.acks_received.load()
         << " poses=" << c.poses_received.load() << '\n'
         << "frames_refused=" << c.frames_refused.load() << " frames_late=" << c.frames_late.load()
         << '\n'
         << "unacked_samples=" << c.unacked_samples.load() << '\n'
         << "errors=" << errors_text(c.errors()) << '\n'
         << "latency_ms_p50=" << latency.quantile_ms(0.50)
         << " latency_ms_p90=" << latency.quantile_ms(0.90)
         << " latency_ms_p99=" << latency.quantile_ms(0.99) << " latency_ms_max=" << latency.max_ms()
         << " latency_samples=" << latency.count() << '\n'
         << "ack_latency_ms_p50=" << ack_latency.quantile_ms(0.50)
         << " ack_latency_ms_p99=" << ack_latency.quantile_ms(0.99)
         << " ack_latency_ms_max=" << ack_latency.max_ms()
         << " ack_latency_samples=" << ack_latency.count() << '\n';
  out << report.str() << std::flush;
}

bool clean(const LoadOptions& options, const RunState& state) {
  const Counters& c = state.counters;
  return c.sessions_ended.load() == options.sessions && c.sessions_failed.load() == 0 &&
         c.unacked_samples.load() == 0 && c.frames_refused.load() == 0 && c.errors().empty();
}

int load(const LoadOptions& options, std::ostream& out, std::ostream& err) {
  const std::uint64_t file_limit = raise_open_file_limit();
  if (file_limit != 0 && file_limit < options.sessions + 64) {
    err << "pdr-loadgen: warning: only " << file_limit << " open files allowed\n";
  }
  RunState state;
  LoadPlan plan = make_plan(options);
  plan.counters = &state.counters;
  plan.measuring = &state.measuring;
  plan.finished = &state.finished;
  const Clock::time_point t0 = Clock::now();
  plan.drain_deadline = t0 + to_duration(options.ramp_s + options.duration_s + options.drain_s);

  // One io_context per I/O thread, each run by that thread alone: a device, its connection
  // and its thread's Pacer never run concurrently, so they need no strand.
  using Work = boost::asio::executor_work_guard<boost::asio::io_context::executor_type>;
  std::vector<std::unique_ptr<boost::asio::io_context>> ios;
  std::vector<Work> work;
  std::vector<std::unique_ptr<Pacer>> pacers;
  for (std::uint32_t i = 0; i < options.threads; ++i) {
    ios.push_back(std::make_unique<boost::asio::io_context>(1));
    work.push_back(boost::asio::make_work_guard(*ios.back()));
    pacers.push_back(std::make_unique<Pacer>(ios.back()->get_executor(), kPacingTick));
  }
  std::vector<LatencyHistogram> histograms(options.threads);
  std::vector<LatencyHistogram> ack_histograms(options.threads);
  std::vector<std::unique_ptr<Device>> devices;
  devices.reserve(options.sessions);
  for (std::uint32_t i = 0; i < options.sessions; ++i) {
    const std::uint32_t thread = i % options.threads;
    devices.push_back(std::make_unique<Device>(*ios[thread], *pacers[thread], plan, i));
  }
  std::vector<std::thread> threads;
  for (std::uint32_t i = 0; i < options.threads; ++i) {
    threads.emplace_back([io = ios[i].get(), histogram = &histograms[i], acks = &ack_histograms[i]] {
      set_thread_histograms(histogram, acks);
      io->run();
    });
  }
  drive(options, devices, state, t0, err);
  work.clear();
  // Whatever is still open after the give-up time is abandoned.
  for (const auto& io : ios) io->stop();
  for (std::thread& thread : threads) thread.join();

  LatencyHistogram latency;
  LatencyHistogram ack_latency;
  for (const LatencyHistogram& histogram : histograms) latency.merge(histogram);
  for (const LatencyHistogram& histogram : ack_histograms) ack_latency.merge(histogram);
  print_report(out, options, state, latency, ack_latency);
  return clean(options, state) ? kExitOk : kExitFailed;
}

}  // namespace

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
        const char* env_token) {
  try {
    const LoadOptions options = parse_load_options(args, env_token);
    if (options.help) {
      out << usage();
      return kExitOk;
    }
    return load(options, out, err);
  } catch (const UsageError& error) {
    err << "pdr-loadgen: " << error.what() << "\n(try --help)\n";
    return kExitUsage;
  } catch (const std::exception& error) {
    err << "pdr-loadgen: " << error.what() << '\n';
    return kExitFailed;
  }
}

}  // namespace pdr::loadgen
