// No open door by default, tried as a new user would: a real pdr-server started with no token
// at all creates an admin token at its first start, prints it once and requires tokens
// everywhere; --no-auth exists for local development and is refused beside a network address;
// a token that rides in a query string never reaches the log.
#include <gtest/gtest.h>

#include <signal.h>

#include <regex>

#include "http_client.h"
#include "process.h"
#include "sensor_logger_files.h"

namespace pdr::test {
namespace {

// pdr-server with exactly `args` (no --token, unlike ServerProcess), and its port.
struct BareServer {
  explicit BareServer(std::vector<std::string> args) : child(PDR_SERVER_EXE, std::move(args)) {
    const std::string prefix = "listening on 127.0.0.1:";
    if (const auto line = child.wait_for_stdout_line(prefix, 60s)) port = static_cast<unsigned short>(std::stoul(line->substr(prefix.size())));
  }
  ~BareServer() {
    child.send_signal(SIGTERM);
    child.wait(30s);
  }
  // The admin token the first start printed ("... (shown once, stored hashed): SECRET"), or "".
  std::string printed_admin_token() {
    std::smatch match;
    const std::string out = child.stdout_text();
    static const std::regex line(R"(created admin token \S+ \(shown once, stored hashed\): (\S+))");
    return std::regex_search(out, match, line) ? match[1].str() : std::string();
  }
  ChildProcess child;
  unsigned short port = 0;
};

TEST(NoOpenDoor, AServerWithNoTokenCreatesAnAdminTokenOnceAndRequiresTokensEverywhere) {
  // GIVEN a fresh data directory and no token configured anywhere
  TempDir data;
  std::string token;
  {
    BareServer first({"--listen", "127.0.0.1:0", "--data-dir", data.path().string()});
    ASSERT_NE(first.port, 0) << first.child.stderr_text();
    token = first.printed_admin_token();
    ASSERT_FALSE(token.empty()) << first.child.stdout_text();

    // THEN nothing is served without it: reads, admin routes, a forged token
    HttpClient anonymous(first.port);
    EXPECT_EQ(anonymous.get("/v1/sessions").status, 401u);
    EXPECT_EQ(anonymous.get("/v1/tokens").status, 401u);
    HttpClient forged(first.port, "anything");
    EXPECT_EQ(forged.get("/v1/sessions").status, 401u);
    // ... and with it everything is, the admin routes included
    HttpClient admin(first.port, token);
    EXPECT_EQ(admin.get("/v1/sessions").status, 200u);
    EXPECT_EQ(admin.get("/v1/tokens").status, 200u);
    EXPECT_EQ(anonymous.get("/healthz").status, 200u);  // health stays open for load balancers
  }

  // WHEN the server starts again on the same directory
  BareServer second({"--listen", "127.0.0.1:0", "--data-dir", data.path().string()});
  ASSERT_NE(second.port, 0) << second.child.stderr_text();

  // THEN no second token is made or printed, and the first still works (it was stored)
  EXPECT_TRUE(second.printed_admin_token().empty()) << second.child.stdout_text();
  HttpClient admin(second.port, token);
  EXPECT_EQ(admin.get("/v1/sessions").status, 200u);
  HttpClient anonymous(second.port);
  EXPECT_EQ(anonymous.get("/v1/sessions").status, 401u);
}

TEST(NoOpenDoor, NoAuthIsRefusedOnANetworkAddressAndOpenOnLoopback) {
  TempDir data;
  // GIVEN --no-auth with an address other machines reach: the server does not start
  const RunResult refused = run_process(PDR_SERVER_EXE, {"--no-auth", "--listen", "0.0.0.0:0", "--data-dir",
                                                         data.path().string()}, 30s);
  EXPECT_EQ(refused.status.exit_code, 2) << refused.err;
  EXPECT_NE(refused.err.find("not a loopback address"), std::string::npos) << refused.err;
  EXPECT_EQ(refused.out.find("listening"), std::string::npos) << refused.out;

  // GIVEN --no-auth on loopback: every request is admitted, and the log says so
  BareServer open({"--no-auth", "--listen", "127.0.0.1:0", "--data-dir", data.path().string()});
  ASSERT_NE(open.port, 0) << open.child.stderr_text();
  HttpClient anonymous(open.port);
  EXPECT_EQ(anonymous.get("/v1/sessions").status, 200u);
  EXPECT_TRUE(open.printed_admin_token().empty());
  EXPECT_NE(open.child.stderr_text().find(" warn open_access "), std::string::npos) << open.child.stderr_text();
}

TEST(NoOpenDoor, ATokenInAQueryStringNeverReachesTheLog) {
  // GIVEN a server at the most verbose level
  TempDir data;
  BareServer server({"--listen", "127.0.0.1:0", "--data-dir", data.path().string(), "--log-level", "debug",
                     "--token", "the-real-one"});
  ASSERT_NE(server.port, 0) << server.child.stderr_text();

  // WHEN a Sensor Logger push and a viewer request carry wrong tokens in their URLs
  const std::string secret = "query-token-3b9e51";
  HttpClient app(server.port);
  const std::vector<std::string> bodies = sensor_logger_push_bodies(std::vector<ImuSample>(20), 100, "sl-1", "phone");
  const HttpResponse pushed = app.request("POST", "/v1/sensor-logger?token=" + secret, bodies.front(), "application/json");
  EXPECT_EQ(pushed.status, 401u) << pushed.body;
  EXPECT_EQ(app.get("/v1/sessions?token=" + secret).status, 401u);
  server.child.send_signal(SIGTERM);
  server.child.wait(30s);
  server.child.join_output();

  // THEN the secret is in neither stream
  EXPECT_EQ(server.child.stderr_text().find(secret), std::string::npos) << server.child.stderr_text();
  EXPECT_EQ(server.child.stdout_text().find(secret), std::string::npos);
}

}  // namespace
}  // namespace pdr::test
