// The REST route table against docs/openapi.json (one row per documented operation and no
// other, the same scope), and the matching that turns a request into a row, a 404 or a 405.
#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "rest/routes.h"

namespace pdr::server {
namespace {

using nlohmann::json;
using Operation = std::pair<std::string, std::string>;  // {"GET", "/v1/sessions/{id}"}

json openapi() {
  std::ifstream file(PDR_OPENAPI_FILE);
  EXPECT_TRUE(file) << "cannot read " << PDR_OPENAPI_FILE;
  return json::parse(file, nullptr, false);
}

std::string upper(std::string text) {
  for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}

// The document's operations: every (method, path) with the operation object.
std::map<Operation, json> documented_operations() {
  const json doc = openapi();  // kept: a temporary would die before the loop body
  std::map<Operation, json> operations;
  if (doc.is_discarded() || !doc.contains("paths")) return operations;
  for (const auto& [path, item] : doc["paths"].items()) {
    for (const auto& [method, operation] : item.items()) {
      if (method == "parameters" || method == "summary" || method == "description") continue;
      operations.emplace(Operation{upper(method), path}, operation);
    }
  }
  return operations;
}

// "List sessions (scope read)" -> "read"; "...; scope ingest or admin." -> "ingest or admin".
std::string stated_scope(const json& operation) {
  const std::string text = operation.value("summary", "") + " " + operation.value("description", "");
  const auto at = text.find("scope ");
  if (at == std::string::npos) return "";
  const std::string rest = text.substr(at + 6);
  return rest.substr(0, rest.find_first_of(");.\n"));
}

TEST(RestRoutes, EveryDocumentedOperationHasExactlyOneRowAndNoRowIsUndocumented) {
  const std::map<Operation, json> documented = documented_operations();
  ASSERT_FALSE(documented.empty()) << "no operations read from " << PDR_OPENAPI_FILE;
  std::map<Operation, int> rows;
  for (const Route& route : rest_routes()) ++rows[{std::string(route.method), std::string(route.pattern)}];
  for (const auto& [operation, unused] : documented) {
    EXPECT_EQ(rows[operation], 1) << operation.first << " " << operation.second << ": rows in routes.cpp";
  }
  for (const auto& [operation, count] : rows) {
    EXPECT_TRUE(documented.contains(operation))
        << operation.first << " " << operation.second << " is routed but not in docs/openapi.json";
  }
}

TEST(RestRoutes, EachRowHasTheScopeItsOperationStates) {
  const std::map<Operation, json> documented = documented_operations();
  std::size_t compared = 0;
  for (const Route& route : rest_routes()) {
    const auto found = documented.find({std::string(route.method), std::string(route.pattern)});
    if (found == documented.end()) continue;  // the test above names it
    ++compared;
    const json& operation = found->second;
    const std::string where = std::string(route.method) + " " + std::string(route.pattern);
    // `security: []` overrides the document's bearer default: no token at all.
    const bool open = operation.contains("security") && operation["security"].empty();
    EXPECT_EQ(open, route.scope == Scope::none) << where << ": security " << operation.value("security", json()).dump();
    if (open) continue;
    // Every secured operation says its scope in words, as docs/rest.md does.
    EXPECT_EQ(stated_scope(operation), scope_text(route.scope)) << where << ": " << operation.value("summary", "");
  }
  EXPECT_EQ(compared, rest_routes().size()) << "rows compared with a documented operation";
}

TEST(RestRoutes, AnUnknownPathIsNotKnownAndAKnownPathWithAnotherMethodListsItsMethods) {
  EXPECT_FALSE(match_route("GET", "/v1/nothing").path_known);
  EXPECT_FALSE(match_route("GET", "/v1/sessions/a/b/c/d").path_known) << "too many segments";
  EXPECT_FALSE(match_route("GET", "v1/sessions").path_known) << "no leading slash";
  const RouteMatch wrong_method = match_route("POST", "/v1/sessions/abc");
  EXPECT_TRUE(wrong_method.path_known);
  EXPECT_EQ(wrong_method.route, nullptr);
  EXPECT_EQ(wrong_method.allow, "GET, HEAD, DELETE");
  EXPECT_EQ(match_route("GET", "/v1/sensor-logger").allow, "POST");
}

TEST(RestRoutes, APatternTakesItsParametersFromThePath) {
  const RouteMatch match = match_route("DELETE", "/v1/sessions/abc/revisions/3");
  ASSERT_NE(match.route, nullptr);
  EXPECT_EQ(match.route->pattern, "/v1/sessions/{id}/revisions/{revision}");
  EXPECT_EQ(match.route->scope, Scope::admin);
  EXPECT_EQ(match.params, (PathParams{{"id", "abc"}, {"revision", "3"}}));
  const RouteMatch empty_id = match_route("GET", "/v1/sessions/");
  ASSERT_NE(empty_id.route, nullptr) << "an empty id is the handler's 400, not a 404";
  EXPECT_EQ(empty_id.params, (PathParams{{"id", ""}}));
}

TEST(RestRoutes, HeadIsAnsweredByTheGetRow) {
  const RouteMatch head = match_route("HEAD", "/v1/sessions/abc/trajectory");
  ASSERT_NE(head.route, nullptr);
  EXPECT_EQ(head.route->method, "GET");
  EXPECT_EQ(match_route("HEAD", "/v1/recordings").route, nullptr) << "no GET row, so no HEAD";
}

// The pattern with each `{name}` replaced by its parameter: the path the match came from.
std::string rebuilt(const Route& route, const PathParams& params) {
  std::string path(route.pattern);
  for (const auto& [name, value] : params) {
    const std::string brace = "{" + name + "}";
    path.replace(path.find(brace), brace.size(), value);
  }
  return path;
}

TEST(RestRoutes, MutatedPathsMatchOnlyWhatTheirRowRebuilds) {
  // GIVEN every pattern with its braces filled, mutated by a fixed-seed loop
  std::vector<std::string> seeds;
  for (const Route& route : rest_routes()) {
    std::string seed(route.pattern);
    for (auto at = seed.find('{'); at != std::string::npos; at = seed.find('{')) {
      seed.replace(at, seed.find('}') - at + 1, "x1");
    }
    seeds.push_back(seed);
  }
  std::mt19937_64 rng(1216);
  const std::string kInteresting = "/{}%?abc019-_ ";
  std::size_t matched = 0;
  for (int iteration = 0; iteration < 20000; ++iteration) {
    std::string path = seeds[rng() % seeds.size()];
    for (std::size_t edits = 1 + rng() % 3; edits > 0; --edits) {
      const std::size_t at = rng() % (path.size() + 1);
      if (rng() % 2) {
        path.insert(at, 1, kInteresting[rng() % kInteresting.size()]);
      } else if (at < path.size()) {
        path.erase(at, 1 + rng() % 4);
      }
    }
    const char* method = rng() % 2 ? "GET" : "DELETE";
    // WHEN it is matched THEN a row's parameters hold no '/' and put back give the same path
    const RouteMatch match = match_route(method, path);
    if (match.route == nullptr) {
      EXPECT_EQ(match.path_known, !match.allow.empty()) << path;
      continue;
    }
    ++matched;
    EXPECT_EQ(match.route->method, method) << path;
    for (const auto& [name, value] : match.params) EXPECT_EQ(value.find('/'), std::string::npos) << path;
    EXPECT_EQ(rebuilt(*match.route, match.params), path);
  }
  std::cout << "routes: " << matched << " of 20000 mutated paths matched a row\n";
  EXPECT_GT(matched, 0u);
}

// A row run in place blocks a network thread for its whole handler; a token in a URL ends up in
// access logs. Each is a choice for one route, not a default.
TEST(RestRoutes, OnlyTheHealthCheckRunsInPlaceAndOnlyThePushTakesAQueryToken) {
  for (const Route& route : rest_routes()) {
    EXPECT_EQ((route.flags & kInPlace) != 0, route.pattern == "/healthz") << route.pattern;
    EXPECT_EQ((route.flags & kTokenInQuery) != 0, route.pattern == "/v1/sensor-logger") << route.pattern;
  }
}

}  // namespace
}  // namespace pdr::server
