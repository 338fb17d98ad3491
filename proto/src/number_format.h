// Internal to pdr::proto: shortest round-trip number formatting into caller-owned buffers, so
// writers do no per-field allocation and every written double reads back bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pdr/proto/shortest_double.h"

namespace pdr::proto::detail {

/// Enough for the longest shortest-form double ("-2.2250738585072014e-308") plus a separator.
inline constexpr std::size_t kMaxNumberChars = kShortestDoubleChars;

/// Writes `value` at `first` in the shortest form that reads back as the same double.
/// Precondition: at least kMaxNumberChars bytes from `first`.
inline char* put_number(char* first, double value) {
  return write_shortest(first, value);  // std::to_chars' text, faster
}

/// Device time in microseconds as seconds (t_us / 1e6, correctly rounded), shortest form.
inline char* put_seconds(char* first, std::int64_t t_us) {
  return put_number(first, static_cast<double>(t_us) / 1e6);
}

}  // namespace pdr::proto::detail
