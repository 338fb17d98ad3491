#include "pdr/proto/recording_csv.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "number_format.h"
#include "text_lines.h"

namespace pdr::proto {

namespace {

// Where a file column lands in a sample; the file may order them freely after `t`.
enum Slot : int { kT, kAx, kAy, kAz, kGx, kGy, kGz, kMx, kMy, kMz, kPx, kPy, kPz, kSlotCount };
constexpr std::array<std::string_view, kSlotCount> kSlotNames = {
    "t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz", "px", "py", "pz"};
constexpr int kIgnored = -1;  // a column we do not know: skipped, kept for forward compatibility

// Beyond this |t| the microsecond count would overflow int64 (about 292,000 years).
constexpr double kMaxAbsTimeS = 9.0e12;

struct Layout {
  std::vector<int> slot_of_column;  // one entry per header field
  bool has_gyro = false;
  bool has_mag = false;
  bool has_truth = false;
};

using Values = std::array<double, kSlotCount>;

[[noreturn]] void fail(std::size_t line_number, const std::string& what) {
  throw RecordingError("line " + std::to_string(line_number) + ": " + what);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool is_blank(std::string_view s) {
  return s.find_first_not_of(" \t\r\n") == std::string_view::npos;
}

int slot_from_name(std::string_view name) {
  for (int slot = 0; slot < kSlotCount; ++slot) {
    if (kSlotNames[slot] == name) return slot;
  }
  return kIgnored;
}

// Optional groups come whole: a lone `mx` is more likely a broken export than a choice.
bool check_group(const std::array<bool, kSlotCount>& seen, int first, std::size_t line_number) {
  const int present = int{seen[first]} + int{seen[first + 1]} + int{seen[first + 2]};
  if (present == 0) return false;
  for (int slot = first; present != 3 && slot < first + 3; ++slot) {
    if (!seen[slot]) fail(line_number, "missing column " + std::string(kSlotNames[slot]) +
                                           " (the three " + std::string(kSlotNames[first]) +
                                           ".. columns come together)");
  }
  return true;
}

Layout parse_header(std::string_view header) {
  Layout layout;
  std::array<bool, kSlotCount> seen{};
  std::string_view rest = header;
  for (bool more = true; more;) {
    const std::size_t comma = rest.find(',');
    more = comma != std::string_view::npos;
    const std::string_view name = trim(rest.substr(0, comma));
    rest = more ? rest.substr(comma + 1) : std::string_view{};
    const int slot = slot_from_name(name);
    if (layout.slot_of_column.empty() && slot != kT) {
      fail(1, "header must start with column t, found \"" + std::string(name) + "\"");
    }
    if (slot != kIgnored && seen[slot]) fail(1, "duplicate column " + std::string(name));
    if (slot != kIgnored) seen[slot] = true;
    layout.slot_of_column.push_back(slot);
  }
  for (int slot = kAx; slot <= kAz; ++slot) {
    if (!seen[slot]) fail(1, "missing column " + std::string(kSlotNames[slot]));
  }
  // A phone may have no gyroscope: t,ax,ay,az alone is a recording (for step counting).
  layout.has_gyro = check_group(seen, kGx, 1);
  layout.has_mag = check_group(seen, kMx, 1);
  layout.has_truth = check_group(seen, kPx, 1);
  return layout;
}

[[noreturn]] void fail_field(std::size_t line_number, const char* what, int slot,
                             std::string_view text) {
  fail(line_number, std::string(what) + " in column " + std::string(kSlotNames[slot]) + ": \"" +
                        std::string(text) + "\"");
}

double parse_number(std::string_view field, int slot, std::size_t line_number) {
  const std::string_view text = trim(field);
  if (text.empty()) fail(line_number, "empty field in column " + std::string(kSlotNames[slot]));
  // from_chars rejects a leading '+', which some exporters write.
  const char* first = text.data() + (text.size() > 1 && text.front() == '+' ? 1 : 0);
  const char* last = text.data() + text.size();
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range) fail_field(line_number, "number out of range", slot, text);
  if (ec != std::errc{} || ptr != last) fail_field(line_number, "not a number", slot, text);
  if (!std::isfinite(value)) fail_field(line_number, "NaN or infinity", slot, text);
  return value;
}

std::size_t count_fields(std::string_view line) {
  std::size_t commas = 0;
  for (const char c : line) commas += c == ',' ? 1 : 0;
  return commas + 1;
}

void parse_row(std::string_view line, std::size_t line_number, const Layout& layout,
               Values& values) {
  const std::size_t expected = layout.slot_of_column.size();
  if (const std::size_t found = count_fields(line); found != expected) {
    fail(line_number, "wrong number of fields: " + std::to_string(found) + ", the header has " +
                          std::to_string(expected));
  }
  std::string_view rest = line;
  for (std::size_t column = 0; column < expected; ++column) {
    const std::size_t comma = rest.find(',');
    const int slot = layout.slot_of_column[column];
    if (slot != kIgnored) values[slot] = parse_number(rest.substr(0, comma), slot, line_number);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
  }
}

std::int64_t time_us(double t_s, std::size_t line_number) {
  if (std::fabs(t_s) > kMaxAbsTimeS) fail(line_number, "time out of range");
  return std::llround(t_s * 1e6);
}

void append_row(Recording& recording, const Layout& layout, const Values& v, std::int64_t t_us) {
  ImuSample& sample = recording.samples.emplace_back();
  sample.t_us = t_us;
  sample.accel_mps2 = {v[kAx], v[kAy], v[kAz]};
  if (layout.has_gyro) sample.gyro_radps = {v[kGx], v[kGy], v[kGz]};
  if (layout.has_mag) {
    sample.mag_uT = {v[kMx], v[kMy], v[kMz]};
    sample.has_mag = true;
    recording.mag_uT.push_back(sample.mag_uT);
  }
  if (layout.has_truth) recording.truth_p_m.push_back({v[kPx], v[kPy], v[kPz]});
}

void reserve_rows(Recording& recording, const Layout& layout, std::string_view body) {
  const std::size_t lines = static_cast<std::size_t>(std::count(body.begin(), body.end(), '\n')) + 1;
  recording.samples.reserve(lines);
  if (layout.has_mag) recording.mag_uT.reserve(lines);
  if (layout.has_truth) recording.truth_p_m.reserve(lines);
}

std::string time_text(std::int64_t t_us) {
  std::array<char, detail::kMaxNumberChars> buffer{};
  return {buffer.data(), detail::put_seconds(buffer.data(), t_us)};
}

std::string slurp(std::istream& in) {
  std::string data;
  // Size the buffer once when the stream can tell its length: regrowing copies the whole file.
  if (const auto start = in.tellg(); start >= 0 && in.seekg(0, std::ios::end)) {
    data.reserve(static_cast<std::size_t>(in.tellg() - start));
    in.seekg(start);
  }
  in.clear();
  std::array<char, 1 << 16> chunk{};
  while (in.read(chunk.data(), chunk.size()) || in.gcount() > 0) {
    data.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw RecordingError("read error");
  return data;
}

}  // namespace

Recording parse_recording_csv(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
  if (is_blank(text)) fail(1, "empty file: expected a header starting with t,ax,ay,az");
  std::string_view rest = text;
  const Layout layout = parse_header(next_line(rest));
  Recording recording;
  recording.has_gyro = layout.has_gyro;
  reserve_rows(recording, layout, rest);
  Values values{};
  std::size_t line_number = 1;
  while (!rest.empty()) {
    const std::string_view line = next_line(rest);
    ++line_number;
    if (trim(line).empty()) {
      if (is_blank(rest)) break;  // trailing blank lines are harmless
      fail(line_number, "empty line inside the data");
    }
    parse_row(line, line_number, layout, values);
    const std::int64_t t_us = time_us(values[kT], line_number);
    if (!recording.samples.empty() && t_us < recording.samples.back().t_us) {
      fail(line_number, "time goes backwards: t=" + time_text(t_us) + " s after t=" +
                            time_text(recording.samples.back().t_us) + " s");
    }
    append_row(recording, layout, values, t_us);
  }
  if (recording.samples.empty()) fail(2, "no samples: the file has only a header");
  return recording;
}

Recording read_recording_csv(std::istream& in) { return parse_recording_csv(slurp(in)); }

Recording read_recording_csv_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RecordingError(path + ": cannot open: " + std::strerror(errno));
  try {
    return parse_recording_csv(slurp(in));
  } catch (const RecordingError& e) {
    throw RecordingError(path + ": " + e.what());
  }
}

void write_recording_csv(std::ostream& out, const Recording& recording) {
  const std::size_t n = recording.samples.size();
  const bool has_mag = !recording.mag_uT.empty();
  const bool has_truth = !recording.truth_p_m.empty();
  if ((has_mag && recording.mag_uT.size() != n) || (has_truth && recording.truth_p_m.size() != n)) {
    throw std::invalid_argument("write_recording_csv: mag_uT/truth_p_m must be empty or one per sample");
  }
  out << "t,ax,ay,az" << (recording.has_gyro ? ",gx,gy,gz" : "") << (has_mag ? ",mx,my,mz" : "") << (has_truth ? ",px,py,pz" : "")
      << '\n';
  std::array<char, 14 * detail::kMaxNumberChars> row{};
  for (std::size_t i = 0; i < n; ++i) {
    const ImuSample& s = recording.samples[i];
    char* p = detail::put_seconds(row.data(), s.t_us);
    const auto put3 = [&p](const Vec3& v) {
      for (const double x : {v.x, v.y, v.z}) {
        *p++ = ',';
        p = detail::put_number(p, x);
      }
    };
    put3(s.accel_mps2);
    if (recording.has_gyro) put3(s.gyro_radps);
    if (has_mag) put3(recording.mag_uT[i]);
    if (has_truth) put3(recording.truth_p_m[i]);
    *p++ = '\n';
    out.write(row.data(), static_cast<std::streamsize>(p - row.data()));
  }
}

}  // namespace pdr::proto
