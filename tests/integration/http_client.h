// A small blocking HTTP/1.1 client for the REST tests and benchmarks (Beast; the Beast and
// Asio implementation comes compiled from pdr::wsclient; see docs/deployment.md, the build note).
// One keep-alive connection per HttpClient; not thread-safe.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace pdr::test {

struct HttpResponse {
  unsigned status = 0;  ///< 0: no response (connection failed)
  std::string body;
  std::map<std::string, std::string> headers;  ///< names lower-case
  std::string header(const std::string& lower_name) const;
  /// The body as JSON (a discarded value if it is not JSON).
  nlohmann::json json() const;
  /// The `code` of a JSON error body, "" otherwise.
  std::string code() const;
};

class HttpClient {
 public:
  explicit HttpClient(unsigned short port, std::string token = "");
  ~HttpClient();
  HttpClient(const HttpClient&) = delete;
  HttpClient& operator=(const HttpClient&) = delete;

  /// Sends one request (reconnecting if the server closed the connection) and reads the
  /// response. `token` empty: no Authorization header.
  HttpResponse request(const std::string& method, const std::string& target, const std::string& body = "",
                       const std::string& content_type = "",
                       const std::vector<std::pair<std::string, std::string>>& headers = {});
  HttpResponse get(const std::string& target) { return request("GET", target); }
  void set_token(std::string token) { token_ = std::move(token); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string token_;
};

}  // namespace pdr::test
