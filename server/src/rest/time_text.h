// Wall-clock times on the REST API: ISO-8601 (RFC 3339) text or epoch seconds. Pure.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace pdr::server {

/// `2026-12-14T23:05:00Z`, `2026-12-14T23:05:00.250+01:00`, or epoch seconds (`1797289500`,
/// `1797289500.25`) to microseconds since 1970 UTC; nullopt if it is neither.
std::optional<std::int64_t> parse_time_us(std::string_view text);

/// `2026-12-14T23:05:00.250Z` (milliseconds, UTC).
std::string format_time_iso(std::int64_t unix_us);

}  // namespace pdr::server
