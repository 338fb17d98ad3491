// The REST API over real sockets against a real pdr-server on a real SQLite file: every
// endpoint, auth (CLI and REST tokens, scopes), CORS, and the error paths with their codes.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "pdr/core/estimator.h"
#include "pdr/proto/recording_csv.h"
#include "protocol_client.h"
#include "rest_support.h"

namespace pdr::test {
namespace {

class Rest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = new ServerProcess({"--cors-origins", "https://app.example"});
    ASSERT_TRUE(server_->started()) << server_->transcript();
    admin_ = cli_token(server_->data_dir(), "admin");
    read_ = cli_token(server_->data_dir(), "read");
    session_ = stream_session(server_->port(), "rest-dev", short_walk());
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  HttpClient client(const std::string& token) { return HttpClient(server_->port(), token); }
  std::string path(const std::string& rest = "") { return "/v1/sessions/" + session_ + rest; }

  static ServerProcess* server_;
  static std::string admin_;
  static std::string read_;
  static std::string session_;
};

ServerProcess* Rest::server_ = nullptr;
std::string Rest::admin_;
std::string Rest::read_;
std::string Rest::session_;

TEST_F(Rest, TokenCommandValidatesItsArguments) {
  const std::string dir = server_->data_dir().string();
  const RunResult bad_scope = run_process(PDR_SERVER_EXE, {"token", "create", "--scope", "root", "--data-dir", dir});
  EXPECT_EQ(bad_scope.status.exit_code, 2) << bad_scope.err;
  EXPECT_NE(bad_scope.err.find("--scope"), std::string::npos) << bad_scope.err;
  const RunResult no_dir = run_process(PDR_SERVER_EXE, {"token", "create", "--scope", "read"}, 60s,
                                       {{"PDR_DATA_DIR", ""}});
  EXPECT_EQ(no_dir.status.exit_code, 2);
  const RunResult device_on_read =
      run_process(PDR_SERVER_EXE, {"token", "create", "--scope", "read", "--device", "x", "--data-dir", dir});
  EXPECT_EQ(device_on_read.status.exit_code, 2);
}

TEST_F(Rest, AuthIsBearerWithScopes) {
  HttpClient anonymous(server_->port());
  const HttpResponse missing = anonymous.get("/v1/sessions");
  EXPECT_EQ(missing.status, 401u);
  EXPECT_EQ(missing.code(), "unauthorized");
  EXPECT_EQ(missing.header("www-authenticate"), "Bearer");
  HttpClient wrong = client("not-a-token");
  EXPECT_EQ(wrong.get("/v1/sessions").status, 401u);
  HttpClient reader = client(read_);
  EXPECT_EQ(reader.get("/v1/sessions").status, 200u);
  const HttpResponse forbidden = reader.request("POST", "/v1/tokens", R"({"scope":"read"})", "application/json");
  EXPECT_EQ(forbidden.status, 403u);
  EXPECT_EQ(forbidden.code(), "forbidden");
  EXPECT_EQ(reader.request("DELETE", path()).status, 403u);
  HttpClient legacy = client(ServerProcess::kToken);  // --token: ingest + read
  EXPECT_EQ(legacy.get("/v1/sessions").status, 200u);
  EXPECT_EQ(legacy.get("/v1/tokens").status, 403u);
}

TEST_F(Rest, TokensCreatedOverRestWorkAndRevocationIsImmediate) {
  HttpClient admin = client(admin_);
  const HttpResponse created = admin.request("POST", "/v1/tokens", R"({"scope":"read","label":"lbs app"})", "application/json");
  ASSERT_EQ(created.status, 201u) << created.body;
  const auto token = created.json();
  ASSERT_TRUE(token.contains("token"));
  HttpClient reader = client(token["token"].get<std::string>());
  EXPECT_EQ(reader.get("/v1/sessions").status, 200u);
  const HttpResponse listed = admin.get("/v1/tokens");
  ASSERT_EQ(listed.status, 200u);
  EXPECT_EQ(listed.body.find(token["token"].get<std::string>()), std::string::npos) << "secrets are never listed";
  EXPECT_EQ(admin.request("DELETE", "/v1/tokens/" + token["id"].get<std::string>()).status, 204u);
  EXPECT_EQ(reader.get("/v1/sessions").status, 401u);
  EXPECT_EQ(admin.request("DELETE", "/v1/tokens/" + token["id"].get<std::string>()).code(), "token_not_found");
  for (const char* body : {R"({"scope":"root"})", R"({})", R"({"scope":"read","device_id":"d"})", "[1]",
                           R"({"scope":"ingest","colour":"red"})"}) {
    const HttpResponse bad = admin.request("POST", "/v1/tokens", body, "application/json");
    EXPECT_EQ(bad.status, 400u) << body;
    EXPECT_FALSE(bad.json()["message"].get<std::string>().empty());
  }
}

TEST_F(Rest, IngestTokensAreTiedToTheirDevice) {
  const std::string ingest = cli_token(server_->data_dir(), "ingest", "phone-7");
  proto::Hello hello = make_hello("phone-8", 10.0);
  hello.token = ingest;
  TestDevice other(server_->port());
  EXPECT_FALSE(other.open(hello));
  ASSERT_FALSE(other.errors().empty());
  EXPECT_EQ(other.errors().back().code, "device_mismatch");
  hello.device_id = "phone-7";
  TestDevice own(server_->port());
  EXPECT_TRUE(own.open(hello));
  EXPECT_TRUE(own.end_session());
  HttpClient device_client = client(ingest);
  EXPECT_EQ(device_client.get("/v1/sessions").status, 403u) << "ingest tokens do not read";
}

TEST_F(Rest, SessionsListFiltersAndPaginates) {
  const std::string second = stream_session(server_->port(), "rest-page", std::span(short_walk()).first(200));
  const std::string third = stream_session(server_->port(), "rest-page", std::span(short_walk()).first(200));
  HttpClient reader = client(read_);
  const auto by_device = reader.get("/v1/sessions?device=rest-page").json();
  ASSERT_EQ(by_device["sessions"].size(), 2u);
  EXPECT_EQ(by_device["sessions"][0]["id"], third) << "newest first";
  EXPECT_EQ(by_device["sessions"][0]["status"], "closed");
  const auto first_page = reader.get("/v1/sessions?device=rest-page&limit=1").json();
  ASSERT_EQ(first_page["sessions"].size(), 1u);
  ASSERT_TRUE(first_page["next_cursor"].is_string());
  const auto second_page =
      reader.get("/v1/sessions?device=rest-page&limit=1&cursor=" + first_page["next_cursor"].get<std::string>()).json();
  ASSERT_EQ(second_page["sessions"].size(), 1u);
  EXPECT_EQ(second_page["sessions"][0]["id"], second);
  EXPECT_TRUE(reader.get("/v1/sessions?device=nobody").json()["sessions"].empty());
  EXPECT_EQ(reader.get("/v1/sessions?status=closed&from=2000-01-01T00:00:00Z&to=4102444800").status, 200u);
  EXPECT_TRUE(reader.get("/v1/sessions?to=946684800").json()["sessions"].empty()) << "nothing before 2000";
  for (const char* bad : {"?status=sleeping", "?limit=0", "?limit=x", "?from=yesterday", "?colour=red",
                          "?cursor=%%%", "?from=2030-01-01T00:00:00Z&to=2020-01-01T00:00:00Z", "?limit=1&limit=2"}) {
    const HttpResponse response = reader.get(std::string("/v1/sessions") + bad);
    EXPECT_EQ(response.status, 400u) << bad << ": " << response.body;
  }
}

TEST_F(Rest, OneSessionAndItsPosition) {
  HttpClient reader = client(read_);
  const HttpResponse got = reader.get(path());
  ASSERT_EQ(got.status, 200u) << got.body;
  const auto session = got.json();
  EXPECT_EQ(session["device_id"], "rest-dev");
  EXPECT_EQ(session["sample_rate_hz"], 100.0);
  EXPECT_EQ(session["settings"]["mode"], "ekf");
  EXPECT_FALSE(session["live"].get<bool>());
  EXPECT_TRUE(session["clock_offset_us"].is_number());
  const auto position = reader.get(path("/position")).json();
  ASSERT_TRUE(position.contains("pose")) << position.dump();
  const auto last = poses_of(reader.get(path("/trajectory")).json()).back();
  EXPECT_EQ(position["pose"]["x"].get<double>(), last.p_nav_m.x);
  EXPECT_EQ(reader.get("/v1/sessions/0123456789abcdef0123456789abcdef").code(), "session_not_found");
  EXPECT_EQ(reader.get("/v1/sessions/bad$id").code(), "bad_id");
  EXPECT_EQ(reader.get(path("/nothing")).status, 404u);
  EXPECT_EQ(reader.request("POST", path()).code(), "method_not_allowed");
}

TEST_F(Rest, TrajectoryFormatsAndRanges) {
  HttpClient reader = client(read_);
  const HttpResponse json_response = reader.get(path("/trajectory"));
  ASSERT_EQ(json_response.status, 200u) << json_response.body;
  const auto doc = json_response.json();
  const std::vector<Pose> poses = poses_of(doc);
  ASSERT_GT(poses.size(), 50u);
  EXPECT_EQ(doc["total_poses"].get<std::size_t>(), poses.size());

  const HttpResponse csv = reader.get(path("/trajectory?format=csv"));
  EXPECT_EQ(csv.header("content-type"), "text/csv");
  EXPECT_EQ(csv.body.rfind("t,x,y,z", 0), 0u) << csv.body.substr(0, 40);
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), static_cast<long>(poses.size() + 1));

  const auto small = reader.get(path("/trajectory?max_points=10")).json();
  const std::vector<Pose> kept = poses_of(small);
  ASSERT_EQ(kept.size(), 10u);
  EXPECT_EQ(kept.front().t_us, poses.front().t_us);
  EXPECT_EQ(kept.back().t_us, poses.back().t_us);

  // A window in wall-clock time: the middle third, as epoch seconds and as ISO-8601.
  const double t0 = doc["poses"][0]["t_unix"].get<double>();
  const double t1 = doc["poses"][poses.size() - 1]["t_unix"].get<double>();
  const double from = t0 + (t1 - t0) / 3, to = t0 + 2 * (t1 - t0) / 3;
  std::ostringstream epoch_query;
  epoch_query.precision(17);
  epoch_query << "/trajectory?from=" << from << "&to=" << to;
  const auto window = poses_of(reader.get(path(epoch_query.str())).json());
  ASSERT_FALSE(window.empty());
  EXPECT_LT(window.size(), poses.size() / 2);
  const auto everything = poses_of(reader.get(path("/trajectory?from=2000-01-01T00:00:00Z&to=2100-01-01T00:00:00%2B01:00")).json());
  EXPECT_EQ(everything.size(), poses.size());

  const HttpResponse no_anchor = reader.get(path("/trajectory?format=geojson"));
  EXPECT_EQ(no_anchor.status, 409u);
  EXPECT_EQ(no_anchor.code(), "anchor_required");
  for (const char* bad : {"?format=kml", "?from=noon", "?max_points=1", "?max_points=ten", "?revision=0",
                          "?from=2030-01-01T00:00:00Z&to=2020-01-01T00:00:00Z", "?t=1"}) {
    const HttpResponse response = reader.get(path(std::string("/trajectory") + bad));
    EXPECT_EQ(response.status, 400u) << bad << ": " << response.body;
    EXPECT_NE(response.code(), "");
  }
  EXPECT_EQ(reader.get(path("/trajectory?revision=9")).code(), "revision_not_found");
}

// GIVEN the streamed walk WHEN its JSON trajectory is read THEN it lists every step the
// estimator found on those samples (same index, time, rest position and length), and a time
// window keeps only the steps whose stance began inside it.
TEST_F(Rest, TrajectoryJsonListsTheSteps) {
  Estimator estimator;
  std::vector<Step> expected;
  for (const ImuSample& sample : short_walk()) {
    if (const auto step = estimator.update(sample).step) expected.push_back(*step);
  }
  ASSERT_GT(expected.size(), 4u) << "the walk has steps";

  HttpClient reader = client(read_);
  const auto doc = reader.get(path("/trajectory")).json();
  ASSERT_TRUE(doc.contains("steps")) << doc.dump().substr(0, 200);
  const auto& steps = doc["steps"];
  ASSERT_EQ(steps.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(steps[i]["index"].get<std::uint32_t>(), expected[i].index);
    EXPECT_EQ(std::llround(steps[i]["t"].get<double>() * 1e6), expected[i].t_us);
    EXPECT_NEAR(steps[i]["x"].get<double>(), expected[i].p_nav_m.x, 1e-9);
    EXPECT_NEAR(steps[i]["y"].get<double>(), expected[i].p_nav_m.y, 1e-9);
    EXPECT_NEAR(steps[i]["z"].get<double>(), expected[i].p_nav_m.z, 1e-9);
    EXPECT_NEAR(steps[i]["length_m"].get<double>(), expected[i].length_m, 1e-9);
    EXPECT_TRUE(steps[i].contains("t_unix"));
  }

  // From the wall-clock time of the third step to the end: the first two are left out.
  std::ostringstream query;
  query.precision(17);
  query << "/trajectory?from=" << steps[2]["t_unix"].get<double>();
  const auto window = reader.get(path(query.str())).json();
  ASSERT_EQ(window["steps"].size(), expected.size() - 2);
  EXPECT_EQ(window["steps"][0]["index"].get<std::uint32_t>(), expected[2].index);
}

TEST_F(Rest, AnchorGivesGeoJsonAndGpx) {
  HttpClient admin = client(admin_);
  const std::string id = stream_session(server_->port(), "rest-anchor", short_walk());
  const auto path = [&](const std::string& rest) { return "/v1/sessions/" + id + rest; };
  for (const char* bad : {R"({"lat":91,"lon":0})", R"({"lon":0})", R"({"lat":"x","lon":0})", R"({"lat":1,"lon":2,"h":3})", "nope"}) {
    EXPECT_EQ(admin.request("PUT", path("/anchor"), bad, "application/json").status, 400u) << bad;
  }
  EXPECT_EQ(client(read_).request("PUT", path("/anchor"), R"({"lat":1,"lon":2})", "application/json").status, 403u);
  const HttpResponse put = admin.request("PUT", path("/anchor"), R"({"lat":48.2,"lon":16.37,"alt":200,"heading":90})",
                                         "application/json");
  ASSERT_EQ(put.status, 200u) << put.body;
  EXPECT_EQ(put.json()["anchor"]["lat"], 48.2);
  HttpClient reader = client(read_);
  const auto trajectory = reader.get(path("/trajectory")).json();
  const auto geo = reader.get(path("/trajectory?format=geojson")).json();
  EXPECT_EQ(geo["type"], "Feature");
  EXPECT_EQ(geo["geometry"]["type"], "LineString");
  const auto& coordinates = geo["geometry"]["coordinates"];
  ASSERT_EQ(coordinates.size(), trajectory["poses"].size());
  // Heading 90 deg: nav +x points east, so x metres move the longitude, not the latitude.
  const auto& last = trajectory["poses"][trajectory["poses"].size() - 1];
  const double x_m = last["x"].get<double>(), y_m = last["y"].get<double>();
  const auto& end = coordinates[coordinates.size() - 1];
  EXPECT_NEAR((end[0].get<double>() - 16.37) * 111320.0 * std::cos(48.2 * M_PI / 180), x_m, 0.05 + 0.01 * std::abs(x_m));
  EXPECT_NEAR((end[1].get<double>() - 48.2) * 111200.0, y_m, 0.05 + 0.01 * std::abs(y_m)) << "nav +y points north";
  const HttpResponse gpx = reader.get(path("/trajectory?format=gpx"));
  EXPECT_EQ(gpx.header("content-type"), "application/gpx+xml");
  EXPECT_NE(gpx.body.find("<trkpt lat=\"48.2"), std::string::npos) << gpx.body.substr(0, 300);
  EXPECT_NE(gpx.body.find("<time>20"), std::string::npos);
  const auto position = reader.get(path("/position")).json();
  EXPECT_TRUE(position.contains("lat"));
}

TEST_F(Rest, RawSamplesComeBackInTheRecordingLayout) {
  HttpClient reader = client(read_);
  const HttpResponse raw = reader.get(path("/raw"));
  ASSERT_EQ(raw.status, 200u);
  EXPECT_EQ(raw.body.rfind("t,ax,ay,az,gx,gy,gz\n", 0), 0u);
  const proto::Recording recording = proto::parse_recording_csv(raw.body);
  const std::vector<ImuSample>& sent = short_walk();
  ASSERT_EQ(recording.samples.size(), sent.size());
  const std::int64_t t0_us = std::stoll(raw.header("x-pdr-t0-us"));
  for (std::size_t i = 0; i < sent.size(); ++i) {
    ASSERT_EQ(recording.samples[i].t_us + t0_us, sent[i].t_us) << i;
    ASSERT_EQ(recording.samples[i].accel_mps2.z, sent[i].accel_mps2.z) << i;
    ASSERT_EQ(recording.samples[i].gyro_radps.x, sent[i].gyro_radps.x) << i;
  }
}

TEST_F(Rest, UploadedRecordingBecomesTheSameTrajectory) {
  // GIVEN the raw CSV of the streamed session
  HttpClient admin = client(admin_);
  const std::string csv = admin.get(path("/raw")).body;
  // WHEN it is uploaded as a recording
  const HttpResponse uploaded = admin.request("POST", "/v1/recordings?device_id=lab&sample_rate_hz=100&output_rate_hz=10&started_at=2026-01-02T03:04:05Z", csv, "text/csv");
  ASSERT_EQ(uploaded.status, 201u) << uploaded.body;
  const auto session = uploaded.json();
  EXPECT_EQ(session["status"], "closed");
  EXPECT_EQ(session["started_at"], "2026-01-02T03:04:05.000Z");
  EXPECT_EQ(session["processed"]["samples"], short_walk().size());
  // THEN its trajectory is the streamed one (same estimator, same samples), shifted in time
  const auto streamed = poses_of(admin.get(path("/trajectory?revision=1")).json());
  auto processed = poses_of(admin.get("/v1/sessions/" + session["id"].get<std::string>() + "/trajectory").json());
  const std::int64_t shift = streamed.front().t_us - processed.front().t_us;
  for (Pose& pose : processed) pose.t_us += shift;
  EXPECT_TRUE(same_trajectory(streamed, processed));

  const HttpResponse bad = admin.request("POST", "/v1/recordings", "t,ax\n1,2\n", "text/csv");
  EXPECT_EQ(bad.status, 400u);
  EXPECT_EQ(bad.code(), "bad_recording");
  EXPECT_NE(bad.json()["message"].get<std::string>().find("line"), std::string::npos) << bad.body;
  EXPECT_EQ(admin.request("POST", "/v1/recordings?sample_rate_hz=0", csv, "text/csv").status, 400u);
  EXPECT_EQ(client(read_).request("POST", "/v1/recordings", csv, "text/csv").status, 403u);
}

TEST_F(Rest, ReprocessMakesANewRevisionAndKeepsTheOld) {
  HttpClient admin = client(admin_);
  const std::string id = stream_session(server_->port(), "rest-reprocess", short_walk());
  const std::string base = "/v1/sessions/" + id;
  const auto live = poses_of(admin.get(base + "/trajectory").json());
  EXPECT_EQ(admin.request("POST", base + "/reprocess", R"({"mode":"fast"})", "application/json").code(), "bad_settings");
  EXPECT_EQ(admin.request("POST", base + "/reprocess", R"({"accel_unit":"g"})", "application/json").code(), "bad_settings");
  EXPECT_EQ(client(read_).request("POST", base + "/reprocess", "{}", "application/json").status, 403u);

  const HttpResponse same = admin.request("POST", base + "/reprocess", "{}", "application/json");
  ASSERT_EQ(same.status, 201u) << same.body;
  EXPECT_EQ(same.json()["revision"], 2);
  const auto again = admin.get(base + "/trajectory").json();
  EXPECT_EQ(again["revision"], 2);
  EXPECT_TRUE(same_trajectory(live, poses_of(again))) << "same settings, same samples: same trajectory";

  const HttpResponse seed = admin.request("POST", base + "/reprocess", R"({"mode":"seed","output_rate_hz":5})", "application/json");
  ASSERT_EQ(seed.status, 201u) << seed.body;
  const auto seed_doc = admin.get(base + "/trajectory").json();
  EXPECT_EQ(seed_doc["revision"], 3);
  EXPECT_LT(seed_doc["poses"].size(), live.size());
  EXPECT_TRUE(same_trajectory(live, poses_of(admin.get(base + "/trajectory?revision=1").json()))) << "old revision kept";
  const auto revisions = admin.get(base + "/revisions").json();
  ASSERT_EQ(revisions["revisions"].size(), 3u);
  EXPECT_EQ(admin.request("DELETE", base + "/revisions/3").code(), "revision_current");
  EXPECT_EQ(admin.request("DELETE", base + "/revisions/1").status, 204u);
  EXPECT_EQ(admin.get(base + "/trajectory?revision=1").code(), "revision_not_found");
  EXPECT_EQ(admin.request("DELETE", base + "/revisions/1").code(), "revision_not_found");
}

TEST_F(Rest, DeleteRemovesASessionButNotALiveOne) {
  HttpClient admin = client(admin_);
  TestDevice device(server_->port());
  const auto welcome = device.open(make_hello("rest-live", 10.0));
  ASSERT_TRUE(welcome);
  device.send_frames(std::span(short_walk()).first(100), 10, 1, proto::Encoding::binary);
  ASSERT_TRUE(device.wait_for_ack(10));
  const std::string live = "/v1/sessions/" + welcome->session_id;
  EXPECT_TRUE(admin.get(live).json()["live"].get<bool>());
  EXPECT_EQ(admin.request("DELETE", live).code(), "session_active");
  ASSERT_TRUE(device.end_session());
  EXPECT_EQ(admin.request("DELETE", live).status, 204u);
  EXPECT_EQ(admin.get(live).status, 404u);
  EXPECT_EQ(admin.request("DELETE", live).status, 404u);
}

TEST_F(Rest, CorsAllowsTheConfiguredOrigin) {
  HttpClient reader = client(read_);
  const HttpResponse allowed = reader.request("GET", "/v1/sessions", "", "", {{"Origin", "https://app.example"}});
  EXPECT_EQ(allowed.header("access-control-allow-origin"), "https://app.example");
  const HttpResponse other = reader.request("GET", "/v1/sessions", "", "", {{"Origin", "https://evil.example"}});
  EXPECT_EQ(other.header("access-control-allow-origin"), "");
  HttpClient anonymous(server_->port());
  const HttpResponse preflight = anonymous.request("OPTIONS", "/v1/sessions", "", "",
                                                   {{"Origin", "https://app.example"}, {"Access-Control-Request-Method", "GET"}});
  EXPECT_EQ(preflight.status, 204u);
  EXPECT_NE(preflight.header("access-control-allow-headers").find("Authorization"), std::string::npos);
  EXPECT_EQ(anonymous.request("OPTIONS", "/v1/sessions", "", "", {{"Origin", "https://evil.example"}}).code(),
            "origin_not_allowed");
}

TEST_F(Rest, ReadyzAndTheOpenApiDocument) {
  HttpClient anonymous(server_->port());
  const HttpResponse ready = anonymous.get("/readyz");
  EXPECT_EQ(ready.status, 200u);
  EXPECT_EQ(ready.json()["database"], "writable");
  const HttpResponse openapi = anonymous.get("/v1/openapi.json");
  ASSERT_EQ(openapi.status, 200u);
  std::ifstream file(std::string(PDR_SOURCE_DIR) + "/docs/openapi.json");
  std::stringstream expected;
  expected << file.rdbuf();
  EXPECT_EQ(openapi.body, expected.str()) << "the served document is the one in the repository";
  EXPECT_EQ(openapi.json()["openapi"].get<std::string>().rfind("3.", 0), 0u);
  EXPECT_EQ(anonymous.get("/v1/nothing").status, 404u);
}

}  // namespace
}  // namespace pdr::test
