// The opaque page cursor of list_sessions (keyset pagination on (started_unix_us, pk)), the
// same for every backend, and the page-size bound.
#pragma once

#include <charconv>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "pdr/storage/error.h"

namespace pdr::storage::detail {

inline constexpr std::int32_t kMaxPageSize = 1000;

struct Cursor {
  std::int64_t started_unix_us = std::numeric_limits<std::int64_t>::max();
  std::int64_t pk = std::numeric_limits<std::int64_t>::max();
};

inline std::string encode_cursor(std::int64_t started_unix_us, std::int64_t pk) {
  return "c1." + std::to_string(started_unix_us) + "." + std::to_string(pk);
}

inline bool parse_int(std::string_view text, std::int64_t& out) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
  return error == std::errc() && end == text.data() + text.size() && !text.empty();
}

inline Cursor decode_cursor(const std::string& cursor) {
  Cursor parsed;
  if (cursor.empty()) return parsed;
  const std::string_view text(cursor);
  const std::size_t dot = text.find('.', 3);
  if (!text.starts_with("c1.") || dot == std::string_view::npos ||
      !parse_int(text.substr(3, dot - 3), parsed.started_unix_us) ||
      !parse_int(text.substr(dot + 1), parsed.pk))
    throw StorageError(Errc::invalid_argument, "malformed cursor '" + cursor + "'");
  return parsed;
}

}  // namespace pdr::storage::detail
