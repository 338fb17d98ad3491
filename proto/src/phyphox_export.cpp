#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "pdr/proto/phyphox.h"
#include "pdr/proto/zip_archive.h"
#include "phyphox_table.h"

namespace pdr::proto::phyphox {

namespace {

namespace fs = std::filesystem;
using detail::Table;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A three-axis series: time and x, y, z, rows with an empty cell left out.
struct Series {
  std::vector<double> t_s;
  std::vector<Vec3> v;
};

std::optional<Series> series_of(const Table& table, const char* x, const char* y, const char* z) {
  const int t = table.find("Time (s)");
  const int ix = table.find(x), iy = table.find(y), iz = table.find(z);
  if (t < 0 || ix < 0 || iy < 0 || iz < 0) return std::nullopt;
  Series s;
  for (const std::vector<double>& row : table.rows) {
    const Vec3 value{row[ix], row[iy], row[iz]};
    if (std::isnan(row[t]) || !is_finite(value)) continue;
    s.t_s.push_back(row[t]);
    s.v.push_back(value);
  }
  return s;
}

// The magnetometer's unit is written "µT" (UTF-8) by the app; "uT" is accepted too.
std::optional<Series> field_series_of(const Table& table) {
  for (const char* unit : {"\xC2\xB5T", "uT"}) {
    const std::string x = std::string("Magnetic field x (") + unit + ")";
    const std::string y = std::string("Magnetic field y (") + unit + ")";
    const std::string z = std::string("Magnetic field z (") + unit + ")";
    if (auto s = series_of(table, x.c_str(), y.c_str(), z.c_str())) return s;
  }
  return std::nullopt;
}

void check_times(const Series& s, const std::string& source) {
  for (std::size_t i = 1; i < s.t_s.size(); ++i) {
    if (s.t_s[i] < s.t_s[i - 1]) {
      throw RecordingError(source + ": time goes backwards at row " + std::to_string(i + 2));
    }
  }
}

// Linear interpolation of `s` at t_s; nullopt outside it or across a gap longer than kMaxGapS.
std::optional<Vec3> at(const Series& s, double t_s) {
  const auto upper = std::lower_bound(s.t_s.begin(), s.t_s.end(), t_s);
  if (upper == s.t_s.end()) return std::nullopt;
  const auto j = static_cast<std::size_t>(upper - s.t_s.begin());
  if (s.t_s[j] == t_s) return s.v[j];
  if (j == 0 || s.t_s[j] - s.t_s[j - 1] > kMaxGapS) return std::nullopt;
  const double w = (t_s - s.t_s[j - 1]) / (s.t_s[j] - s.t_s[j - 1]);
  const Vec3& a = s.v[j - 1];
  const Vec3& b = s.v[j];
  return Vec3{a.x + w * (b.x - a.x), a.y + w * (b.y - a.y), a.z + w * (b.z - a.z)};
}

std::vector<LocationFix> locations_of(const Table& table) {
  const int t = table.find("Time (s)");
  const int lat = table.find("Latitude (\xC2\xB0)");
  const int lon = table.find("Longitude (\xC2\xB0)");
  if (t < 0 || lat < 0 || lon < 0) return {};
  const int height = table.find("Height (m)");
  const int accuracy = table.find("Horizontal Accuracy (m)");
  std::vector<LocationFix> fixes;
  for (const std::vector<double>& row : table.rows) {
    if (std::isnan(row[t]) || std::isnan(row[lat]) || std::isnan(row[lon])) continue;
    fixes.push_back({row[t], row[lat], row[lon], height >= 0 ? row[height] : kNaN,
                     accuracy >= 0 ? row[accuracy] : kNaN});
  }
  return fixes;
}

std::string base_name(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

bool is_csv(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower.size() > 4 && lower.substr(lower.size() - 4) == ".csv";
}

// meta/device.csv: "property","value" rows; the model, when the app wrote one.
std::string device_model_of(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    for (const char* key : {"\"deviceModel\"", "\"model\""}) {
      if (line.rfind(key, 0) != 0) continue;
      std::string value = line.substr(std::string(key).size());
      value.erase(std::remove(value.begin(), value.end(), '"'), value.end());
      value.erase(0, value.find_first_not_of(",;\t "));
      while (!value.empty() && (value.back() == '\r' || value.back() == ' ')) value.pop_back();
      return value;
    }
  }
  return {};
}

struct Tables {
  std::optional<Series> accel, gyro, field;
  bool linear_only = false;  // an acceleration table without g, and none with it
  std::vector<LocationFix> locations;
  std::string device_model;
};

void classify(const std::string& name, const std::string& text, Tables& tables) {
  if (base_name(name).rfind("._", 0) == 0) return;  // macOS resource forks in zips
  if (name.find("meta/") != std::string::npos || name.find("meta\\") != std::string::npos) {
    if (base_name(name) == "device.csv") tables.device_model = device_model_of(text);
    return;
  }
  const Table table = detail::parse_table(text, name);
  if (auto a = series_of(table, "Acceleration x (m/s^2)", "Acceleration y (m/s^2)",
                         "Acceleration z (m/s^2)")) {
    check_times(*a, name);
    tables.accel = std::move(a);
  } else if (table.find("Linear Acceleration x (m/s^2)") >= 0) {
    tables.linear_only = true;
  }
  if (auto g = series_of(table, "Gyroscope x (rad/s)", "Gyroscope y (rad/s)",
                         "Gyroscope z (rad/s)")) {
    check_times(*g, name);
    tables.gyro = std::move(g);
  }
  if (auto m = field_series_of(table)) {
    check_times(*m, name);
    tables.field = std::move(m);
  }
  if (auto fixes = locations_of(table); !fixes.empty()) tables.locations = std::move(fixes);
}

Export assemble(const Tables& tables) {
  Export out;
  const Series& accel = *tables.accel;
  out.recording.has_gyro = tables.gyro.has_value();
  const bool has_field = tables.field.has_value();
  std::optional<double> t0_s;
  for (std::size_t i = 0; i < accel.t_s.size(); ++i) {
    const double t_s = accel.t_s[i];
    ImuSample sample;
    sample.accel_mps2 = accel.v[i];
    if (tables.gyro) {
      const std::optional<Vec3> gyro = at(*tables.gyro, t_s);
      if (!gyro) {
        ++out.dropped_without_gyro;
        continue;
      }
      sample.gyro_radps = *gyro;
    }
    if (!t0_s) t0_s = t_s;
    sample.t_us = std::llround((t_s - *t0_s) * 1e6);
    if (has_field) {
      if (const std::optional<Vec3> field = at(*tables.field, t_s)) {
        sample.mag_uT = *field;
        sample.has_mag = true;
      }
    }
    out.recording.samples.push_back(sample);
  }
  for (LocationFix fix : tables.locations) {
    fix.t_s -= t0_s.value_or(0.0);
    out.locations.push_back(fix);
  }
  out.device_model = tables.device_model;
  return out;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RecordingError(path.string() + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void collect_folder(const fs::path& folder, const std::string& prefix,
                    std::map<std::string, std::string>& files) {
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(folder, ec)) {
    if (!entry.is_regular_file() || !is_csv(entry.path().filename().string())) continue;
    const std::string relative = fs::relative(entry.path(), folder).generic_string();
    files[prefix + relative] = read_file(entry.path());
  }
  if (ec) throw RecordingError(folder.string() + ": cannot list the folder: " + ec.message());
}

}  // namespace

Export parse_export(const std::map<std::string, std::string>& files) {
  Tables tables;
  for (const auto& [name, text] : files) {
    if (is_csv(name)) classify(name, text, tables);
  }
  if (!tables.accel) {
    throw RecordingError(tables.linear_only
                             ? "phyphox export: only acceleration without g (Linear "
                               "Acceleration); record with \"Acceleration with g\" or the "
                               "accelerometer raw sensor"
                             : "phyphox export: no accelerometer table (\"Time (s)\", "
                               "\"Acceleration x (m/s^2)\", ...)");
  }
  Export out = assemble(tables);
  if (out.recording.samples.empty()) {
    throw RecordingError("phyphox export: no sample: the gyroscope and accelerometer times do "
                         "not overlap");
  }
  return out;
}

Export parse_csv(const std::string& name, std::string_view text) {
  return parse_export({{name, std::string(text)}});
}

Export read_export(const std::string& path) {
  std::error_code ec;
  std::map<std::string, std::string> files;
  try {
    if (fs::is_directory(path, ec)) {
      collect_folder(path, "", files);
    } else {
      const std::string data = read_file(path);
      if (looks_like_zip(data)) files = read_zip(data);
      else files[fs::path(path).filename().string()] = data;
    }
    return parse_export(files);
  } catch (const ZipError& e) {
    throw RecordingError(path + ": " + e.what());
  } catch (const RecordingError& e) {
    throw RecordingError(path + ": " + e.what());
  }
}

}  // namespace pdr::proto::phyphox
