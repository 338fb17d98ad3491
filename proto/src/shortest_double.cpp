// Shortest round-trip digits by exact integer arithmetic. A finite double is m * 2^e; every
// decimal inside its rounding interval (half an ulp either side, ends included when m is even,
// as round-to-nearest-even reads them back) parses to it. Scaled by 10^q0 the interval becomes
// [y_low, y_high] over integers of ~18 digits; the shortest text is the coarsest power of ten
// with a multiple in it, and of those multiples the one nearest the value (ties: even), which
// is what std::to_chars chooses. 10^q0 = 5^q0 * 2^q0 keeps the products within 128 bits.
#include "pdr/proto/shortest_double.h"

#include <array>
#include <bit>
#include <charconv>
#include <cstdint>

namespace pdr::proto {
namespace {

__extension__ typedef unsigned __int128 Uint128;  // GCC/Clang; __extension__: -Wpedantic

constexpr int kMaxPow5 = 27;  // 5^27 < 2^63

constexpr std::array<std::uint64_t, kMaxPow5 + 1> kPow5 = [] {
  std::array<std::uint64_t, kMaxPow5 + 1> table{};
  table[0] = 1;
  for (std::size_t i = 1; i < table.size(); ++i) table[i] = table[i - 1] * 5;
  return table;
}();

constexpr std::array<std::uint64_t, 20> kPow10 = [] {
  std::array<std::uint64_t, 20> table{};
  table[0] = 1;
  for (std::size_t i = 1; i < table.size(); ++i) table[i] = table[i - 1] * 10;
  return table;
}();

char* fallback(char* first, double value) {
  return std::to_chars(first, first + kShortestDoubleChars, value).ptr;
}

/// The shortest decimal digits * 10^exponent10 of a positive double, when the fast method
/// applies. Digits carry no trailing zero.
struct Decimal {
  std::uint64_t digits = 0;
  int exponent10 = 0;
};

bool shortest_decimal(std::uint64_t bits, Decimal& out) {
  const std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1);
  const int biased = static_cast<int>(bits >> 52);
  if (biased == 0 || biased == 0x7ff) return false;  // zero, subnormal, inf, NaN
  const int e2 = biased - 1023;                       // value in [2^e2, 2^(e2+1))
  if (e2 > 52) return false;                          // integers beyond 2^53: no fraction bits
  const int k_estimate = (e2 * 78913) >> 18;          // floor(e2 * log10(2)), +-1 is fine
  const int q0 = 17 - k_estimate;                     // value * 10^q0 has ~18 digits
  const int shift = 37 - e2 + k_estimate;             // (54 - e2) - q0: 2^-shift after 5^q0
  if (q0 < 0 || q0 > kMaxPow5 || shift < 1 || shift > 120) return false;

  const std::uint64_t m = fraction | (std::uint64_t{1} << 52);
  // In units of a quarter ulp: value 4m, upper end 4m + 2, lower end 4m - 2 (4m - 1 at a
  // power of two, where the ulp below is half as large).
  const std::uint64_t lower_gap = (fraction == 0 && biased > 1) ? 1 : 2;
  const bool ends_included = (m & 1) == 0;
  const Uint128 pow5 = kPow5[static_cast<std::size_t>(q0)];
  const Uint128 high_n = static_cast<Uint128>(4 * m + 2) * pow5;
  const Uint128 low_n = static_cast<Uint128>(4 * m - lower_gap) * pow5;
  const Uint128 mid_n = static_cast<Uint128>(4 * m) * pow5;
  const Uint128 mask = (Uint128{1} << shift) - 1;

  Uint128 y_high = high_n >> shift;
  if (!ends_included && (high_n & mask) == 0) --y_high;
  Uint128 y_low = (low_n >> shift) + ((low_n & mask) != 0 ? 1 : 0);
  if (!ends_included && (low_n & mask) == 0) ++y_low;
  if (y_high >= (Uint128{1} << 63) || y_low > y_high || y_low == 0) return false;

  // Drop digits while a multiple of the next power of ten still lies in [y_low, y_high]. The
  // value's own digits go along: the last one dropped (and whether anything after it was
  // non-zero) says whether the value is nearer the next multiple up.
  std::uint64_t below = static_cast<std::uint64_t>(y_low) - 1;  // floor((y_low - 1) / 10^t)
  std::uint64_t above = static_cast<std::uint64_t>(y_high);      // floor(y_high / 10^t)
  std::uint64_t mid = static_cast<std::uint64_t>(mid_n >> shift);
  const Uint128 mid_remainder = mid_n & mask;  // value = mid + mid_remainder / 2^shift
  std::uint64_t last_dropped = 0;
  bool rest_zero = mid_remainder == 0;
  int t = 0;
  // Two at a time first: times such as 1234.5 s drop a dozen digits.
  while (above / 100 > below / 100) {
    const std::uint64_t dropped = mid % 100;
    rest_zero = rest_zero && last_dropped == 0 && dropped % 10 == 0;
    last_dropped = dropped / 10;
    mid /= 100;
    below /= 100;
    above /= 100;
    t += 2;
  }
  while (above / 10 > below / 10) {
    rest_zero = rest_zero && last_dropped == 0;
    last_dropped = mid % 10;
    mid /= 10;
    below /= 10;
    above /= 10;
    ++t;
  }
  // Candidates k * 10^t with below < k <= above; mid and mid + 1 bracket the value.
  bool round_up = false;
  if (t == 0) {
    const Uint128 half = Uint128{1} << (shift - 1);
    round_up = mid_remainder > half || (mid_remainder == half && (mid & 1) != 0);
  } else {
    round_up = last_dropped > 5 || (last_dropped == 5 && (!rest_zero || (mid & 1) != 0));  // ties: even
  }
  std::uint64_t k = mid + (round_up ? 1 : 0);
  if (mid <= below) k = mid + 1;   // mid itself is outside the interval
  if (mid + 1 > above) k = mid;
  if (k == 0 || !(k > below && k <= above)) return false;
  out.digits = k;
  out.exponent10 = t - q0;
  return true;
}

char* write_exponent(char* p, int exponent) {
  *p++ = 'e';
  *p++ = exponent < 0 ? '-' : '+';
  const int magnitude = exponent < 0 ? -exponent : exponent;
  if (magnitude < 10) *p++ = '0';  // printf's %e: at least two exponent digits
  return std::to_chars(p, p + 4, magnitude).ptr;
}

constexpr std::array<char, 200> kDigitPairs = [] {
  std::array<char, 200> pairs{};
  for (std::size_t i = 0; i < 100; ++i) {
    pairs[2 * i] = static_cast<char>('0' + i / 10);
    pairs[2 * i + 1] = static_cast<char>('0' + i % 10);
  }
  return pairs;
}();

/// Decimal digits of v >= 1: log10 from the bit width (1233 / 4096 ~ log10(2)), then one
/// comparison to correct it.
int digit_count(std::uint64_t v) {
  const int estimate = (static_cast<int>(std::bit_width(v)) * 1233) >> 12;
  return estimate + (v >= kPow10[static_cast<std::size_t>(estimate)] ? 1 : 0);
}

void put_pair(char* at, std::uint32_t v) {
  at[0] = kDigitPairs[2 * v];
  at[1] = kDigitPairs[2 * v + 1];
}

/// Exactly 8 digits of v < 10^8 (leading zeros included): 4 independent pairs, no long chain.
void put_eight(char* at, std::uint32_t v) {
  const std::uint32_t high = v / 10000;
  const std::uint32_t low = v % 10000;
  put_pair(at, high / 100);
  put_pair(at + 2, high % 100);
  put_pair(at + 4, low / 100);
  put_pair(at + 6, low % 100);
}

/// The n decimal digits of v at [at, at + n): blocks of eight from the right, then pairs.
void put_digits(char* at, std::uint64_t v, int n) {
  constexpr std::uint64_t kBlock = 100'000'000;
  while (n > 8) {
    put_eight(at + n - 8, static_cast<std::uint32_t>(v % kBlock));
    v /= kBlock;
    n -= 8;
  }
  auto rest = static_cast<std::uint32_t>(v);
  char* p = at + n;
  while (rest >= 100) {
    p -= 2;
    put_pair(p, rest % 100);
    rest /= 100;
  }
  if (rest >= 10) {
    put_pair(p - 2, rest);
  } else {
    p[-1] = static_cast<char>('0' + rest);
  }
}

/// printf-style %f or %e text of digits * 10^exponent10, whichever is shorter (%f on a tie).
/// Digits are written straight to their place; a decimal point moves the ones before it.
char* write_decimal(char* p, const Decimal& d) {
  const int n = digit_count(d.digits);
  const int exponent_sci = n - 1 + d.exponent10;
  const int magnitude = exponent_sci < 0 ? -exponent_sci : exponent_sci;
  const int sci_len = n + (n > 1 ? 1 : 0) + 2 + (magnitude >= 100 ? 3 : 2);
  int fixed_len = 0;
  if (d.exponent10 >= 0) {
    fixed_len = n + d.exponent10;
  } else if (exponent_sci >= 0) {
    fixed_len = n + 1;
  } else {
    fixed_len = 2 - d.exponent10;
  }
  if (fixed_len > sci_len) {
    put_digits(p + 1, d.digits, n);
    p[0] = p[1];
    if (n == 1) return write_exponent(p + 1, exponent_sci);
    p[1] = '.';
    return write_exponent(p + n + 1, exponent_sci);
  }
  if (d.exponent10 >= 0) {
    put_digits(p, d.digits, n);
    p += n;
    for (int i = 0; i < d.exponent10; ++i) *p++ = '0';
    return p;
  }
  if (exponent_sci >= 0) {
    const int whole = exponent_sci + 1;
    put_digits(p + 1, d.digits, n);
    for (int i = 0; i < whole; ++i) p[i] = p[i + 1];
    p[whole] = '.';
    return p + n + 1;
  }
  const int zeros = -exponent_sci - 1;
  *p++ = '0';
  *p++ = '.';
  for (int i = 0; i < zeros; ++i) *p++ = '0';
  put_digits(p, d.digits, n);
  return p + n;
}

}  // namespace

char* write_shortest(char* first, double value) {
  const auto bits = std::bit_cast<std::uint64_t>(value);
  Decimal decimal;
  if (!shortest_decimal(bits & ~(std::uint64_t{1} << 63), decimal)) return fallback(first, value);
  char* p = first;
  if ((bits >> 63) != 0) *p++ = '-';
  return write_decimal(p, decimal);
}

}  // namespace pdr::proto
