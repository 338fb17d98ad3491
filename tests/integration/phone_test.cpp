// Phones as clients of a real pdr-server: a hand-held session streamed over WebSocket (the
// estimator chosen by the declared placement), Sensor Logger's HTTP push (out of order,
// duplicated, truncated), and a Sensor Logger export uploaded as a zip.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "pdr/core/estimator.h"
#include "pdr/proto/recording_csv.h"
#include "pdr/proto/sensor_logger.h"
#include "pdr/sim/handheld_walk.h"
#include "rest_support.h"
#include "sensor_logger_files.h"
#include "trajectory_compare.h"

namespace pdr::test {
namespace {

namespace sl = proto::sensor_logger;
using namespace std::chrono_literals;

// A short hand-held walk: still, 12 m with one turn, still (about 20 s at 100 Hz).
const sim::HandheldWalk& short_phone_walk() {
  static const sim::HandheldWalk walk = [] {
    sim::HandheldWalkSettings settings;
    settings.legs_m = {6.0, 6.0};
    settings.turns_rad = {1.2};
    return sim::simulate_handheld_walk(settings);
  }();
  return walk;
}

std::vector<Pose> handheld_reference(std::span<const ImuSample> samples, double step_scale = 1.0) {
  EstimatorSettings settings;
  settings.placement = Placement::handheld;
  settings.handheld.length.device_scale = step_scale;
  Estimator estimator(settings);
  std::vector<Pose> poses;
  for (const ImuSample& sample : samples) poses.push_back(estimator.update(sample).pose);
  return poses;
}

// Positions equal to 1e-9 m, row for row (times are epoch-sized here: compared to 2 us).
::testing::AssertionResult same_path(const std::vector<Pose>& expected, const std::vector<Pose>& actual) {
  if (expected.size() != actual.size()) {
    return ::testing::AssertionFailure() << expected.size() << " poses expected, got " << actual.size();
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const Vec3& a = expected[i].p_nav_m;
    const Vec3& b = actual[i].p_nav_m;
    if (std::abs(a.x - b.x) > 1e-9 || std::abs(a.y - b.y) > 1e-9 || std::abs(a.z - b.z) > 1e-9 ||
        std::llabs(expected[i].t_us - actual[i].t_us) > 2) {
      return ::testing::AssertionFailure() << "pose " << i << " differs: expected (" << a.x << ", " << a.y << ") at "
                                           << expected[i].t_us << " us, got (" << b.x << ", " << b.y << ") at "
                                           << actual[i].t_us;
    }
  }
  return ::testing::AssertionSuccess();
}

std::string write_walk_csv(const TempDir& dir, std::span<const ImuSample> samples) {
  proto::Recording recording;
  recording.samples.assign(samples.begin(), samples.end());
  const std::string path = (dir.path() / "phone-walk.csv").string();
  std::ofstream out(path);
  proto::write_recording_csv(out, recording);
  return path;
}

// The one session of `device`, once it has `status` (polls: sessions end asynchronously).
nlohmann::json wait_for_session(HttpClient& reader, const std::string& device, const std::string& status) {
  for (int i = 0; i < 300; ++i) {
    const auto list = reader.get("/v1/sessions?device=" + device).json();
    if (list.contains("sessions") && list["sessions"].size() == 1 && list["sessions"][0]["status"] == status) {
      return list["sessions"][0];
    }
    std::this_thread::sleep_for(100ms);
  }
  ADD_FAILURE() << "no " << status << " session of " << device << ": " << reader.get("/v1/sessions").body;
  return {};
}

// The poses of a new revision recomputed from the stored samples (the current one is kept).
std::vector<Pose> reprocessed_poses(HttpClient& rest, const std::string& id) {
  const HttpResponse again = rest.request("POST", "/v1/sessions/" + id + "/reprocess", "{\"make_current\":false}",
                                          "application/json");
  EXPECT_EQ(again.status, 201u) << again.body;
  if (again.status != 201u) return {};
  const std::string revision = std::to_string(again.json()["revision"].get<int>());
  return poses_of(rest.get("/v1/sessions/" + id + "/trajectory?revision=" + revision).json());
}

TEST(Phone, AHandheldStreamIsPdrTracksHandheldTrajectoryAndReprocessKeepsThePlacement) {
  // GIVEN a server, a simulated hand-held walk and pdr-track's hand-held trajectory for it
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  const std::string admin = cli_token(server.data_dir(), "admin");
  TempDir dir;
  const std::string csv = write_walk_csv(dir, short_phone_walk().samples);
  const RunResult track = run_process(PDR_TRACK_EXE, {"--placement", "handheld", "--step-scale", "1.1", csv});
  ASSERT_TRUE(track.exited_ok()) << track.err;

  // WHEN pdr-replay streams it declaring placement handheld (JSON frames)
  const std::string received = (dir.path() / "received.csv").string();
  const RunResult replay = run_process(
      PDR_REPLAY_EXE, {"--server", server.url(), "--token", ServerProcess::kToken, "--encoding", "json", "--speed",
                       "max", "--quiet", "--device", "phone-1", "--placement", "handheld", "--step-scale", "1.1",
                       "--output", received, csv});

  // THEN the server ran the hand-held estimator: pdr-track's rows, to 1e-9
  ASSERT_TRUE(replay.exited_ok()) << replay.err;
  expect_same_trajectory(track.out, read_file(received), 1e-9);
  EXPECT_NE(track.err.find("steps="), std::string::npos) << track.err;
  // AND the session is stored as hand-held with its step scale
  HttpClient rest(server.port(), admin);
  const auto session = wait_for_session(rest, "phone-1", "closed");
  ASSERT_TRUE(session.is_object());
  EXPECT_EQ(session["placement"], "handheld");
  EXPECT_EQ(session["settings"]["step_scale"], 1.1);
  // AND a reprocess with other settings keeps the hand-held estimator (same path, steps rescaled)
  const std::string id = session["id"].get<std::string>();
  EXPECT_TRUE(same_trajectory(poses_of(rest.get("/v1/sessions/" + id + "/trajectory").json()),
                              reprocessed_poses(rest, id)));
  const HttpResponse scaled = rest.request("POST", "/v1/sessions/" + id + "/reprocess",
                                           "{\"step_scale\":0.9,\"make_current\":false}", "application/json");
  ASSERT_EQ(scaled.status, 201u) << scaled.body;
  EXPECT_EQ(scaled.json()["settings"]["step_scale"], 0.9);
  EXPECT_EQ(rest.request("POST", "/v1/sessions/" + id + "/reprocess", "{\"step_scale\":7}", "application/json").code(),
            "bad_settings");
}

// A hand-held walk with a magnetometer (about 20 s at 100 Hz).
const sim::HandheldWalk& magnetometer_walk() {
  static const sim::HandheldWalk walk = [] {
    sim::HandheldWalkSettings settings;
    settings.legs_m = {6.0, 6.0};
    settings.turns_rad = {1.2};
    settings.magnetometer = true;
    return sim::simulate_handheld_walk(settings);
  }();
  return walk;
}

std::string write_recording(const TempDir& dir, const std::string& name, const proto::Recording& recording) {
  const std::string path = (dir.path() / name).string();
  std::ofstream out(path);
  proto::write_recording_csv(out, recording);
  return path;
}

class PhoneMagnetometer : public ::testing::TestWithParam<std::string> {};

TEST_P(PhoneMagnetometer, IsUsedLiveStoredAndExportedSoThatRebuildsAgree) {
  // GIVEN a server and a hand-held walk whose samples carry a magnetometer reading, and
  // pdr-track's trajectory of it, which the field changes (against the same file without it)
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  const std::string admin = cli_token(server.data_dir(), "admin");
  TempDir dir;
  proto::Recording with_mag;
  with_mag.samples = magnetometer_walk().samples;
  for (const ImuSample& sample : with_mag.samples) with_mag.mag_uT.push_back(sample.mag_uT);
  proto::Recording without_mag = with_mag;
  without_mag.mag_uT.clear();
  const std::string csv = write_recording(dir, "mag-walk.csv", with_mag);
  const RunResult track = run_process(PDR_TRACK_EXE, {"--placement", "handheld", csv});
  const RunResult track_no_mag =
      run_process(PDR_TRACK_EXE, {"--placement", "handheld", write_recording(dir, "no-mag.csv", without_mag)});
  ASSERT_TRUE(track.exited_ok() && track_no_mag.exited_ok()) << track.err << track_no_mag.err;
  ASSERT_NE(track.out, track_no_mag.out);

  // WHEN pdr-replay streams the file (10-number JSON rows, or binary frames with the MAG flag)
  const std::string received = (dir.path() / "received.csv").string();
  const RunResult replay = run_process(
      PDR_REPLAY_EXE, {"--server", server.url(), "--token", ServerProcess::kToken, "--encoding", GetParam(),
                       "--speed", "max", "--quiet", "--device", "mag-phone", "--placement", "handheld",
                       "--output", received, csv});

  // THEN the live trajectory is pdr-track's with the field, to 1e-9
  ASSERT_TRUE(replay.exited_ok()) << replay.err;
  expect_same_trajectory(track.out, read_file(received), 1e-9);
  // AND the stored raw samples export with mx,my,mz, equal to what was sent
  HttpClient rest(server.port(), admin);
  const auto session = wait_for_session(rest, "mag-phone", "closed");
  ASSERT_TRUE(session.is_object());
  const std::string id = session["id"].get<std::string>();
  const HttpResponse raw = rest.get("/v1/sessions/" + id + "/raw");
  ASSERT_EQ(raw.status, 200u) << raw.body;
  const proto::Recording exported = proto::parse_recording_csv(raw.body);
  ASSERT_EQ(exported.mag_uT.size(), with_mag.samples.size());
  for (std::size_t i = 0; i < exported.mag_uT.size(); ++i) {
    ASSERT_EQ(exported.mag_uT[i].x, with_mag.mag_uT[i].x) << "sample " << i;
    ASSERT_EQ(exported.mag_uT[i].z, with_mag.mag_uT[i].z) << "sample " << i;
  }
  // AND a reprocess from the stored samples gives the live trajectory
  EXPECT_TRUE(same_trajectory(poses_of(rest.get("/v1/sessions/" + id + "/trajectory").json()),
                              reprocessed_poses(rest, id)));
}

INSTANTIATE_TEST_SUITE_P(Encodings, PhoneMagnetometer, ::testing::Values("json", "binary"));

class SensorLoggerPush : public ::testing::Test {
 protected:
  // Sessions end 1 s after their last push, so the test need not wait long.
  ServerProcess server_{{"--idle-timeout-s", "1"}};
};

TEST_F(SensorLoggerPush, OutOfOrderDuplicatedAndTruncatedPushesBecomeOneOrderedSession) {
  ASSERT_TRUE(server_.started()) << server_.transcript();
  const std::string reader_token = cli_token(server_.data_dir(), "read");
  // GIVEN a phone's walk as 1-s push messages (100 samples each), and what pdr's assembler
  // makes of them in order
  const std::vector<ImuSample>& samples = short_phone_walk().samples;
  const std::vector<std::string> bodies = sensor_logger_push_bodies(samples, 100, "sl-walk-1", "6f1c-phone");
  sl::Assembler offline;
  std::vector<ImuSample> expected;
  for (const std::string& body : bodies) {
    ASSERT_TRUE(offline.add(sl::decode_push(body).value()));
    for (const ImuSample& s : offline.take_ready()) expected.push_back(s);
  }
  for (const ImuSample& s : offline.flush()) expected.push_back(s);
  ASSERT_EQ(expected.size(), samples.size());

  // WHEN they are pushed as the app may deliver them: pairs swapped, one sent twice, one cut
  // short and then sent whole (token in the URL, as the app's settings allow)
  HttpClient app(server_.port());
  const std::string url = "/v1/sensor-logger?token=" + std::string(ServerProcess::kToken) + "&output_rate_hz=0";
  for (std::size_t i = 0; i < bodies.size(); i += 2) {
    for (const std::size_t k : {i + 1, i}) {
      if (k >= bodies.size()) continue;
      if (k == 6) {
        const HttpResponse cut = app.request("POST", url, bodies[k].substr(0, bodies[k].size() / 2), "application/json");
        EXPECT_EQ(cut.status, 400u) << cut.body;
        EXPECT_EQ(cut.code(), "malformed_json") << cut.body;
      }
      const HttpResponse pushed = app.request("POST", url, bodies[k], "application/json");
      ASSERT_EQ(pushed.status, 200u) << pushed.body;
      EXPECT_TRUE(pushed.json()["taken"].get<bool>());
      if (k == 4) {
        const HttpResponse twice = app.request("POST", url, bodies[k], "application/json");
        EXPECT_TRUE(twice.json()["duplicate"].get<bool>()) << twice.body;
      }
    }
  }
  // AND the app stops pushing
  HttpClient reader(server_.port(), reader_token);
  const auto session = wait_for_session(reader, "sensor-logger-6f1c-phone", "closed");
  ASSERT_TRUE(session.is_object());

  // THEN one hand-held session holds every sample once, in order, as built from the messages
  EXPECT_EQ(session["placement"], "handheld");
  const std::string id = session["id"].get<std::string>();
  const HttpResponse raw = reader.get("/v1/sessions/" + id + "/raw");
  ASSERT_EQ(raw.status, 200u) << raw.body;
  const proto::Recording stored = proto::parse_recording_csv(raw.body);
  ASSERT_EQ(stored.samples.size(), expected.size());
  const std::int64_t t0_us = std::stoll(raw.header("x-pdr-t0-us"));
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(stored.samples[i].t_us + t0_us, expected[i].t_us) << "sample " << i;
    ASSERT_NEAR(stored.samples[i].accel_mps2.z, expected[i].accel_mps2.z, 1e-12) << "sample " << i;
    ASSERT_NEAR(stored.samples[i].gyro_radps.z, expected[i].gyro_radps.z, 1e-12) << "sample " << i;
  }
  // AND its trajectory is the hand-held estimator's on those samples
  const auto trajectory = reader.get("/v1/sessions/" + id + "/trajectory").json();
  EXPECT_TRUE(same_path(handheld_reference(expected), poses_of(trajectory)));
  // AND the stored samples hold the walk's steps (a reprocess counts them)
  HttpClient admin(server_.port(), cli_token(server_.data_dir(), "admin"));
  const HttpResponse counted =
      admin.request("POST", "/v1/sessions/" + id + "/reprocess", "{\"make_current\":false}", "application/json");
  ASSERT_EQ(counted.status, 201u) << counted.body;
  EXPECT_NEAR(counted.json()["steps"].get<double>(), short_phone_walk().step_count, 2.0) << counted.body;
}

TEST_F(SensorLoggerPush, BadTokensAndBadBodiesAreRefusedWithCodes) {
  ASSERT_TRUE(server_.started()) << server_.transcript();
  const std::string reader_token = cli_token(server_.data_dir(), "read");
  const std::vector<std::string> bodies =
      sensor_logger_push_bodies(std::span(short_phone_walk().samples).first(300), 100, "sl-bad", "dev-bad");
  HttpClient app(server_.port());
  EXPECT_EQ(app.request("POST", "/v1/sensor-logger", bodies[0], "application/json").status, 401u);
  EXPECT_EQ(app.request("POST", "/v1/sensor-logger?token=wrong", bodies[0], "application/json").status, 401u);
  HttpClient reader(server_.port(), reader_token);
  EXPECT_EQ(reader.request("POST", "/v1/sensor-logger", bodies[0], "application/json").status, 403u)
      << "a read token may not ingest";
  const std::string url = "/v1/sensor-logger?token=" + std::string(ServerProcess::kToken);
  EXPECT_EQ(app.request("POST", url, "{\"messageId\":1}", "application/json").code(), "missing_field");
  EXPECT_EQ(app.request("POST", url + "&placement=pocket", bodies[0], "application/json").code(), "bad_parameter");
  EXPECT_EQ(app.request("GET", url).status, 405u);
  // The token may come in the Authorization header instead
  HttpClient header_app(server_.port(), ServerProcess::kToken);
  EXPECT_EQ(header_app.request("POST", "/v1/sensor-logger", bodies[0], "application/json").status, 200u);
}

TEST(SensorLoggerExport, AZipUploadIsAHandheldSessionWithTheExportsStartTime) {
  // GIVEN a Sensor Logger export of a phone walk, zipped as the app shares it
  ServerProcess server;
  ASSERT_TRUE(server.started()) << server.transcript();
  const std::string admin = cli_token(server.data_dir(), "admin");
  const std::vector<ImuSample>& samples = short_phone_walk().samples;
  const std::string zip = make_zip(sensor_logger_export(samples, "2023-10-28_13-52-24"), true);
  TempDir dir;
  const std::string zip_path = (dir.path() / "export.zip").string();
  std::ofstream(zip_path, std::ios::binary) << zip;

  // WHEN it is uploaded to POST /v1/recordings (format detected from the bytes)
  HttpClient rest(server.port(), admin);
  const HttpResponse uploaded =
      rest.request("POST", "/v1/recordings?device_id=kims-phone&output_rate_hz=0", zip, "application/zip");

  // THEN it is a closed hand-held session starting at the export's time, every sample in
  ASSERT_EQ(uploaded.status, 201u) << uploaded.body;
  const auto session = uploaded.json();
  EXPECT_EQ(session["placement"], "handheld");
  EXPECT_EQ(session["started_at"], "2023-10-28T13:52:24.401Z");
  EXPECT_EQ(session["processed"]["samples"], samples.size());
  // AND its trajectory is what pdr-track makes of the same zip
  const RunResult track =
      run_process(PDR_TRACK_EXE, {"--placement", "handheld", "--format", "sensor-logger", zip_path});
  ASSERT_TRUE(track.exited_ok()) << track.err;
  const HttpResponse csv = rest.get("/v1/sessions/" + session["id"].get<std::string>() + "/trajectory?format=csv");
  ASSERT_EQ(csv.status, 200u) << csv.body;
  const std::vector<std::string> want = lines_of(track.out);
  const std::vector<std::string> got = lines_of(csv.body);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t row = 1; row < want.size(); ++row) {
    const std::vector<double> a = fields_of(want[row]);
    const std::vector<double> b = fields_of(got[row]);
    for (std::size_t column = 1; column <= 3; ++column) {  // x, y, z
      ASSERT_NEAR(a[column], b[column], 1e-9) << "row " << row << ": " << want[row] << " vs " << got[row];
    }
  }
  // AND a broken zip or an unknown format is a 400 naming the problem
  const HttpResponse cut = rest.request("POST", "/v1/recordings", zip.substr(0, zip.size() / 2), "application/zip");
  EXPECT_EQ(cut.status, 400u);
  EXPECT_NE(cut.body.find("Sensor Logger export"), std::string::npos) << cut.body;
  EXPECT_EQ(rest.request("POST", "/v1/recordings?format=gpx", zip, "application/zip").code(), "bad_parameter");
}

}  // namespace
}  // namespace pdr::test
