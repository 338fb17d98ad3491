// The router's uniform answers over real sockets, driven by docs/openapi.json: an unknown path
// is 404, a documented path asked with another method is 405 with Allow, a secured operation
// without a token is 401 and with a token lacking its scope 403; every one with the same JSON
// error body {code, message}, decided before any handler (so the ids need not exist).
#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "rest_support.h"

namespace pdr::test {
namespace {

using nlohmann::json;

struct Operation {
  std::string method;  ///< "GET"
  std::string path;    ///< as documented: "/v1/sessions/{id}"
  json spec;
};

std::vector<Operation> documented_operations() {
  std::ifstream file(std::string(PDR_SOURCE_DIR) + "/docs/openapi.json");
  const json doc = json::parse(file, nullptr, false);
  std::vector<Operation> operations;
  if (doc.is_discarded()) return operations;
  for (const auto& [path, item] : doc["paths"].items()) {
    for (const auto& [method, spec] : item.items()) {
      if (method == "parameters") continue;
      std::string upper = method;
      for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      operations.push_back({upper, path, spec});
    }
  }
  return operations;
}

// Ids that pass the id check but name nothing: the router answers before any look-up.
std::string concrete(std::string path) {
  for (const auto& [name, value] :
       {std::pair<std::string, std::string>{"{id}", "0123456789abcdef0123456789abcdef"}, {"{revision}", "2"}}) {
    for (auto at = path.find(name); at != std::string::npos; at = path.find(name)) path.replace(at, name.size(), value);
  }
  return path;
}

bool is_secured(const Operation& op) { return !(op.spec.contains("security") && op.spec["security"].empty()); }

std::string stated_scope(const Operation& op) {
  const std::string text = op.spec.value("summary", "") + " " + op.spec.value("description", "");
  const auto at = text.find("scope ");
  return at == std::string::npos ? "" : text.substr(at + 6, text.substr(at + 6).find_first_of(");.\n"));
}

std::set<std::string> methods_of(const std::string& allow) {
  std::set<std::string> methods;
  std::stringstream list(allow);
  for (std::string method; std::getline(list, method, ',');) {
    methods.insert(method.substr(method.find_first_not_of(' ')));
  }
  return methods;
}

::testing::AssertionResult is_error(const HttpResponse& response, unsigned status, const std::string& code) {
  const json body = response.json();
  if (response.status != status || response.code() != code || response.header("content-type") != "application/json" ||
      !body.is_object() || body.size() != 2 || !body["message"].is_string()) {
    return ::testing::AssertionFailure() << "expected " << status << " " << code << ", got " << response.status << " "
                                         << response.header("content-type") << " " << response.body;
  }
  return ::testing::AssertionSuccess();
}

class RestRoutes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = new ServerProcess();
    ASSERT_TRUE(server_->started()) << server_->transcript();
    read_ = cli_token(server_->data_dir(), "read");
    ingest_ = cli_token(server_->data_dir(), "ingest");
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override {
    operations_ = documented_operations();
    ASSERT_GE(operations_.size(), 10u) << "cannot read the operations of docs/openapi.json";
  }

  static ServerProcess* server_;
  static std::string read_;
  static std::string ingest_;
  std::vector<Operation> operations_;
};

ServerProcess* RestRoutes::server_ = nullptr;
std::string RestRoutes::read_;
std::string RestRoutes::ingest_;

TEST_F(RestRoutes, AnUnknownPathIs404BeforeAnyToken) {
  HttpClient anonymous(server_->port());
  for (const char* path :
       {"/nothing", "/v1/nothing", "/v1/sessions/abc/nothing", "/v1/sessions/a/revisions/1/x", "/v1/tokens/a/b"}) {
    EXPECT_TRUE(is_error(anonymous.get(path), 404, "not_found")) << path;
    EXPECT_TRUE(is_error(anonymous.request("DELETE", path), 404, "not_found")) << path;
  }
}

TEST_F(RestRoutes, EveryDocumentedPathAskedWithAnotherMethodIs405WithItsMethodsInAllow) {
  std::map<std::string, std::set<std::string>> documented;
  for (const Operation& op : operations_) {
    documented[op.path].insert(op.method);
    if (op.method == "GET") documented[op.path].insert("HEAD");  // every GET answers HEAD
  }
  HttpClient anonymous(server_->port());  // 405 comes before the token is looked at
  for (const auto& [path, methods] : documented) {
    const HttpResponse response = anonymous.request("PATCH", concrete(path));
    EXPECT_TRUE(is_error(response, 405, "method_not_allowed")) << path;
    EXPECT_EQ(methods_of(response.header("allow")), methods) << path << ": Allow " << response.header("allow");
  }
  // The server's own paths outside the REST API answer the same way.
  const HttpResponse metrics = anonymous.request("POST", "/metrics");
  EXPECT_TRUE(is_error(metrics, 405, "method_not_allowed"));
  EXPECT_EQ(metrics.header("allow"), "GET, HEAD");
}

TEST_F(RestRoutes, EverySecuredOperationWithoutAValidTokenIs401WithAChallenge) {
  HttpClient anonymous(server_->port());
  HttpClient wrong(server_->port(), "not-a-token");
  int secured = 0;
  for (const Operation& op : operations_) {
    if (!is_secured(op)) continue;
    ++secured;
    for (HttpClient* client : {&anonymous, &wrong}) {
      const HttpResponse response = client->request(op.method, concrete(op.path), "{}", "application/json");
      EXPECT_TRUE(is_error(response, 401, "unauthorized")) << op.method << " " << op.path;
      EXPECT_EQ(response.header("www-authenticate"), "Bearer") << op.method << " " << op.path;
    }
  }
  EXPECT_GE(secured, 10);
}

TEST_F(RestRoutes, EverySecuredOperationRefusesATokenWithoutItsScopeWith403) {
  HttpClient reader(server_->port(), read_);
  HttpClient ingest(server_->port(), ingest_);
  int refused = 0;
  for (const Operation& op : operations_) {
    if (!is_secured(op)) continue;
    const std::string scope = stated_scope(op);
    ASSERT_FALSE(scope.empty()) << op.method << " " << op.path << " states no scope";
    // A read token lacks every scope but read; an ingest token lacks read.
    HttpClient& client = scope == "read" ? ingest : reader;
    const HttpResponse response = client.request(op.method, concrete(op.path), "{}", "application/json");
    EXPECT_TRUE(is_error(response, 403, "forbidden")) << op.method << " " << op.path;
    EXPECT_NE(response.json().value("message", "").find(scope), std::string::npos) << response.body;
    ++refused;
  }
  EXPECT_GE(refused, 10);
}

TEST_F(RestRoutes, UnsecuredOperationsNeedNoToken) {
  HttpClient anonymous(server_->port());
  for (const Operation& op : operations_) {
    if (is_secured(op)) continue;
    EXPECT_EQ(anonymous.request(op.method, op.path).status, 200u) << op.method << " " << op.path;
    const HttpResponse head = anonymous.request("HEAD", op.path);
    EXPECT_EQ(head.status, 200u) << "HEAD " << op.path;
    EXPECT_TRUE(head.body.empty()) << "HEAD " << op.path;
  }
}

}  // namespace
}  // namespace pdr::test
