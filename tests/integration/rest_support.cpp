#include "rest_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "pdr/proto/recording_csv.h"
#include "protocol_client.h"

namespace pdr::test {

std::string cli_token(const std::filesystem::path& data_dir, const std::string& scope, const std::string& device_id) {
  std::vector<std::string> args{"token", "create", "--scope", scope, "--data-dir", data_dir.string()};
  if (!device_id.empty()) {
    args.push_back("--device");
    args.push_back(device_id);
  }
  const RunResult run = run_process(PDR_SERVER_EXE, args, 60s);
  EXPECT_TRUE(run.exited_ok()) << run.err;
  std::string token = run.out;
  while (!token.empty() && (token.back() == '\n' || token.back() == '\r')) token.pop_back();
  EXPECT_EQ(token.find('\n'), std::string::npos) << "stdout holds the token alone: " << run.out;
  return token;
}

std::string stream_session(unsigned short port, const std::string& device_id, std::span<const ImuSample> samples) {
  constexpr std::size_t kBatch = 10;
  TestDevice device(port);
  const auto welcome = device.open(make_hello(device_id, 10.0));
  EXPECT_TRUE(welcome) << "close " << device.close_code();
  if (!welcome) return "";
  device.send_frames(samples, kBatch, 1, proto::Encoding::binary);
  const auto frames = static_cast<std::uint32_t>((samples.size() + kBatch - 1) / kBatch);
  EXPECT_TRUE(device.wait_for_ack(frames));
  EXPECT_TRUE(device.end_session());
  return welcome->session_id;
}

std::vector<Pose> poses_of(const nlohmann::json& trajectory) {
  std::vector<Pose> poses;
  if (!trajectory.is_object() || !trajectory.contains("poses")) return poses;
  for (const auto& p : trajectory["poses"]) {
    Pose pose;
    pose.t_us = std::llround(p["t"].get<double>() * 1e6);
    pose.p_nav_m = {p["x"].get<double>(), p["y"].get<double>(), p["z"].get<double>()};
    pose.v_nav_mps = {p["vx"].get<double>(), p["vy"].get<double>(), p["vz"].get<double>()};
    pose.q_nav_from_body = {p["qw"].get<double>(), p["qx"].get<double>(), p["qy"].get<double>(),
                            p["qz"].get<double>()};
    pose.stance = p["stance"].get<bool>();
    poses.push_back(pose);
  }
  return poses;
}

::testing::AssertionResult same_trajectory(const std::vector<Pose>& expected, const std::vector<Pose>& actual) {
  if (expected.size() != actual.size()) {
    return ::testing::AssertionFailure() << "expected " << expected.size() << " poses, got " << actual.size();
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (auto near = poses_near(expected[i], actual[i], 1e-9); !near) return near << " (pose " << i << ")";
  }
  return ::testing::AssertionSuccess();
}

std::vector<ImuSample> stored_samples(HttpClient& client, const std::string& session_id) {
  const HttpResponse raw = client.get("/v1/sessions/" + session_id + "/raw");
  if (raw.status != 200) return {};
  // A session killed before its first chunk committed has a header and no rows.
  if (std::count(raw.body.begin(), raw.body.end(), '\n') <= 1) return {};
  std::vector<ImuSample> samples = proto::parse_recording_csv(raw.body).samples;
  const std::int64_t t0_us = std::stoll(raw.header("x-pdr-t0-us"));
  for (ImuSample& sample : samples) sample.t_us += t0_us;
  return samples;
}

}  // namespace pdr::test
