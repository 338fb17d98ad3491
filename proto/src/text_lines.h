// Reading text formats line by line (recording CSV, pedometer logs). Internal to pdr::proto.
#pragma once

#include <cstddef>
#include <string_view>

namespace pdr::proto {

/// Splits off the next line (without its '\n' or "\r\n"); `rest` keeps what follows.
inline std::string_view next_line(std::string_view& rest) {
  const std::size_t newline = rest.find('\n');
  std::string_view line = rest.substr(0, newline);
  rest = newline == std::string_view::npos ? std::string_view{} : rest.substr(newline + 1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

}  // namespace pdr::proto
