#include "pdr/proto/pedometer_log.h"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <sstream>

#include "text_lines.h"

namespace pdr::proto {

namespace {

constexpr std::int64_t kMicrosecondsPerMillisecond = 1000;
constexpr std::size_t kSampleFields = 4;  // EPOCH_MS AX AY AZ

[[noreturn]] void fail(std::size_t line_number, const std::string& what) {
  throw RecordingError("line " + std::to_string(line_number) + ": " + what);
}

bool is_space(char c) { return c == ' ' || c == '\t'; }

// Splits on runs of spaces/tabs; returns how many fields there were (at most `fields.size()`
// are stored, so a long line cannot grow anything).
template <std::size_t N>
std::size_t split(std::string_view line, std::array<std::string_view, N>& fields) {
  std::size_t count = 0;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i == line.size()) break;
    const std::size_t begin = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (count < N) fields[count] = line.substr(begin, i - begin);
    ++count;
  }
  return count;
}

template <typename T>
bool parse_value(std::string_view text, T& value) {
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), last, value);
  return ec == std::errc{} && ptr == last;
}

double parse_accel(std::string_view text, std::size_t line_number) {
  double value = 0.0;
  if (!parse_value(text, value)) fail(line_number, "not a number: \"" + std::string(text) + "\"");
  if (!std::isfinite(value)) fail(line_number, "NaN or infinity: \"" + std::string(text) + "\"");
  return value;
}

void parse_truth(std::string_view line, PedometerLog& log) {
  std::array<std::string_view, 2> fields;
  const std::size_t count = split(line, fields);
  if (count != 2 || !parse_value(fields[0], log.true_steps) ||
      !parse_value(fields[1], log.true_step_length_m) ||
      !(log.true_step_length_m > 0.0 && std::isfinite(log.true_step_length_m))) {
    fail(1, "expected the truth `STEPS STEP_LENGTH_M` (a count and a positive length), got \"" +
                std::string(line) + "\"");
  }
}

// One sample; t_ms is the raw epoch time, kept for the backwards check and the origin.
void parse_sample(std::string_view line, std::size_t line_number, std::int64_t& t_ms,
                  ImuSample& sample) {
  std::array<std::string_view, kSampleFields> fields;
  const std::size_t count = split(line, fields);
  if (count != kSampleFields) {
    fail(line_number, "expected `EPOCH_MS AX AY AZ`, got " + std::to_string(count) + " fields");
  }
  if (!parse_value(fields[0], t_ms)) {
    fail(line_number, "time is not whole milliseconds: \"" + std::string(fields[0]) + "\"");
  }
  sample.accel_mps2 = {parse_accel(fields[1], line_number), parse_accel(fields[2], line_number),
                       parse_accel(fields[3], line_number)};
}

constexpr std::int64_t kMaxSpanMs = (std::int64_t{1} << 61) / kMicrosecondsPerMillisecond;

void parse_samples(std::string_view rest, std::size_t line_number, PedometerLog& log) {
  std::vector<ImuSample>& samples = log.recording.samples;
  std::int64_t first_ms = 0;
  std::int64_t previous_ms = 0;
  while (!rest.empty()) {
    const std::string_view line = next_line(rest);
    ++line_number;
    if (line.find_first_not_of(" \t") == std::string_view::npos) continue;
    std::int64_t t_ms = 0;
    ImuSample sample;
    parse_sample(line, line_number, t_ms, sample);
    // Epoch times are positive, and a log spans less than the stream protocol's time bound
    // (2^61 us): together they keep the microseconds below from overflowing int64.
    if (t_ms < 0) fail(line_number, "time is before 1970: not an epoch time in milliseconds");
    if (samples.empty()) first_ms = previous_ms = t_ms;
    if (t_ms < previous_ms) fail(line_number, "time goes backwards");
    if (t_ms - first_ms > kMaxSpanMs) fail(line_number, "time jumps by more than 70,000 years");
    previous_ms = t_ms;
    sample.t_us = (t_ms - first_ms) * kMicrosecondsPerMillisecond;
    samples.push_back(sample);
  }
  if (samples.empty()) fail(line_number, "no samples after the truth line");
  if (samples.size() > 1 && samples.back().t_us == samples.front().t_us) {
    fail(line_number, "every sample has the same time: no sample rate");
  }
}

}  // namespace

std::size_t spread_repeated_times(std::vector<ImuSample>& samples) {
  const std::size_t n = samples.size();
  std::size_t moved = 0;
  std::size_t run_begin = 0;
  while (run_begin < n) {
    std::size_t run_end = run_begin + 1;
    while (run_end < n && samples[run_end].t_us == samples[run_begin].t_us) ++run_end;
    const std::int64_t t0_us = samples[run_begin].t_us;
    // The last run has no next time: it continues at the mean period of the samples before it.
    const double step_us =
        run_end < n ? static_cast<double>(samples[run_end].t_us - t0_us) /
                          static_cast<double>(run_end - run_begin)
                    : (run_begin > 0 ? static_cast<double>(t0_us - samples.front().t_us) /
                                           static_cast<double>(run_begin)
                                     : 0.0);
    for (std::size_t k = run_begin + 1; k < run_end; ++k, ++moved) {
      samples[k].t_us = t0_us + std::llround(step_us * static_cast<double>(k - run_begin));
    }
    run_begin = run_end;
  }
  return moved;
}

PedometerLog parse_pedometer_log(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
  std::string_view rest = text;
  const std::string_view truth = next_line(rest);
  if (truth.find_first_not_of(" \t") == std::string_view::npos) {
    fail(1, "empty file: expected the truth `STEPS STEP_LENGTH_M`");
  }
  PedometerLog log;
  log.recording.has_gyro = false;  // accelerometer only
  parse_truth(truth, log);
  parse_samples(rest, 1, log);
  log.repaired_samples = spread_repeated_times(log.recording.samples);
  return log;
}

PedometerLog read_pedometer_log(std::istream& in) {
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw RecordingError("read error");
  return parse_pedometer_log(text.str());
}

PedometerLog read_pedometer_log_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RecordingError(path + ": cannot open");
  try {
    return read_pedometer_log(in);
  } catch (const RecordingError& e) {
    throw RecordingError(path + ": " + e.what());
  }
}

}  // namespace pdr::proto
