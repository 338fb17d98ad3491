#include "log.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>

namespace pdr::server::log {
namespace {

std::atomic<Level> g_level{Level::info};
std::mutex g_sink_mutex;
Sink g_sink;  // guarded by g_sink_mutex; empty: stderr

// UTC, millisecond resolution: the same instant in every node's log, whatever its time zone.
void append_time(std::string& out) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[32];
  const std::size_t n = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  out.append(text, n);
  std::snprintf(text, sizeof text, ".%03dZ", static_cast<int>(ms));
  out += text;
}

bool needs_quotes(std::string_view value) {
  if (value.empty()) return true;
  for (const char c : value) {
    if (c <= ' ' || c == '"' || c == '=' || c == '\\' || static_cast<unsigned char>(c) >= 0x7f) return true;
  }
  return false;
}

// Quoted with \" \\ \n escaped and other control bytes as \xHH: one event is always one line,
// whatever a device id or an error message holds.
void append_value(std::string& out, std::string_view value) {
  if (!needs_quotes(value)) {
    out += value;
    return;
  }
  out += '"';
  for (const char c : value) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (static_cast<unsigned char>(c) < ' ' || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", static_cast<unsigned char>(c));
      out += hex;
    } else {
      out += c;
    }
  }
  out += '"';
}

}  // namespace

std::optional<Level> level_from_string(std::string_view text) {
  for (const Level level : {Level::debug, Level::info, Level::warn, Level::error, Level::off}) {
    if (text == to_string(level)) return level;
  }
  return std::nullopt;
}

std::string_view to_string(Level level) {
  switch (level) {
    case Level::debug: return "debug";
    case Level::info: return "info";
    case Level::warn: return "warn";
    case Level::error: return "error";
    case Level::off: return "off";
  }
  return "off";
}

void set_level(Level level) { g_level.store(level, std::memory_order_relaxed); }
Level level() { return g_level.load(std::memory_order_relaxed); }

void set_sink(Sink sink) {
  std::lock_guard lock(g_sink_mutex);
  g_sink = std::move(sink);
}

Event::Event(Level level, std::string_view name) : on_(enabled(level)) {
  if (!on_) return;
  line_.reserve(128);
  append_time(line_);
  line_ += ' ';
  line_ += to_string(level);
  line_ += ' ';
  line_ += name;
}

Event& Event::field(std::string_view key, std::string_view value) {
  if (!on_) return *this;
  line_ += ' ';
  line_ += key;
  line_ += '=';
  append_value(line_, value);
  return *this;
}

Event& Event::field(std::string_view key, std::int64_t value) {
  return on_ ? field(key, std::string_view(std::to_string(value))) : *this;
}

Event& Event::field(std::string_view key, std::uint64_t value) {
  return on_ ? field(key, std::string_view(std::to_string(value))) : *this;
}

Event& Event::field(std::string_view key, double value) {
  if (!on_) return *this;
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return field(key, std::string_view(text));
}

Event::~Event() {
  if (!on_) return;
  line_ += '\n';
  std::lock_guard lock(g_sink_mutex);
  if (g_sink) {
    g_sink(line_);
  } else {
    std::fwrite(line_.data(), 1, line_.size(), stderr);
  }
}

}  // namespace pdr::server::log
