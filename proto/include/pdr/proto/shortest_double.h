// The text std::to_chars(first, last, double) writes (shortest round-trip digits, fixed or
// scientific whichever is shorter, fixed on a tie), computed faster for the magnitudes a
// trajectory holds: a 36,000-pose JSON document has ~470,000 numbers, and libstdc++'s general
// routine took ~60 ns each (most of the query's time). Same bytes, so documents stay identical.
#pragma once

#include <cstddef>

namespace pdr::proto {

/// Room write_shortest needs: "-2.2250738585072014e-308" and more.
inline constexpr std::size_t kShortestDoubleChars = 32;

/// Writes `value` at `first` exactly as std::to_chars(first, first + kShortestDoubleChars,
/// value) does and returns the end. An exact integer method handles 1e-10 <= |value| < 2^53;
/// zero, subnormals, inf, NaN and other magnitudes go to std::to_chars itself.
/// Precondition: kShortestDoubleChars bytes writable from `first`.
char* write_shortest(char* first, double value);

}  // namespace pdr::proto
