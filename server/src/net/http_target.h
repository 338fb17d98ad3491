// Request-target parsing for the server's few routes (pure, no Beast).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace pdr::server {

struct Target {
  std::string path;   ///< percent-decoded, without the query
  std::string query;  ///< raw, without '?'
};

Target parse_target(std::string_view target);

/// The value of `key` in a query string (`a=1&token=x`), percent-decoded ('+' is a space).
std::optional<std::string> query_value(std::string_view query, std::string_view key);

/// `/v1/sessions/{id}/live` -> id (non-empty, no '/'); nullopt for any other path.
std::optional<std::string> live_session_id(std::string_view path);

/// The token of an `Authorization: Bearer TOKEN` header value, if it is one.
std::optional<std::string> bearer_token(std::string_view authorization);

}  // namespace pdr::server
