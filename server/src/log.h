// The server's event log: one line per event on stderr (or a sink a test installs), levelled,
// in logfmt (`key=value`, values quoted when they need it), so that both a person and a log
// shipper (journald, Loki, Vector) read it without a parser of our own:
//
//   2026-12-22T15:04:05.123Z warn storage_failed session=4f1c device=left-shoe code=disk_full
//
// Why our own ~100 lines and not spdlog (Debian's libspdlog-dev): what we need is a level gate,
// a key=value line and one mutex; spdlog brings fmt, pattern formatting and async sinks we would
// not use, and its structured (key=value) output would still be ours to write.
//
// Rules for callers: an event name is snake_case and stable (operators alert on it); ids and
// codes are fields; tokens and secrets are never a field (not even hashed).
//
// Thread safety: any thread. A line is written whole under one mutex.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace pdr::server::log {

enum class Level { debug, info, warn, error, off };

std::optional<Level> level_from_string(std::string_view text);  ///< "debug" ... "off"
std::string_view to_string(Level level);

/// Events below `level` are dropped before they are formatted. Default: info.
void set_level(Level level);
Level level();
inline bool enabled(Level at) { return at >= level() && at != Level::off; }

/// Where whole lines go (each ends in '\n'). Default: stderr. Null restores stderr.
using Sink = std::function<void(std::string_view line)>;
void set_sink(Sink sink);

/// One event, written when it goes out of scope:
///   log::Event(log::Level::warn, "storage_failed").field("session", id).field("code", code);
class Event {
 public:
  Event(Level level, std::string_view name);
  ~Event();
  Event(const Event&) = delete;
  Event& operator=(const Event&) = delete;

  Event& field(std::string_view key, std::string_view value);
  Event& field(std::string_view key, const char* value) { return field(key, std::string_view(value)); }
  Event& field(std::string_view key, const std::string& value) { return field(key, std::string_view(value)); }
  Event& field(std::string_view key, std::int64_t value);
  Event& field(std::string_view key, std::uint64_t value);
  Event& field(std::string_view key, int value) { return field(key, static_cast<std::int64_t>(value)); }
  Event& field(std::string_view key, double value);

 private:
  bool on_;
  std::string line_;
};

inline Event debug(std::string_view name) { return Event(Level::debug, name); }
inline Event info(std::string_view name) { return Event(Level::info, name); }
inline Event warn(std::string_view name) { return Event(Level::warn, name); }
inline Event error(std::string_view name) { return Event(Level::error, name); }

}  // namespace pdr::server::log
