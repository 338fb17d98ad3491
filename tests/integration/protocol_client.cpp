#include "protocol_client.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <variant>

#include "pdr/core/estimator.h"
#include "pdr/proto/binary_frame.h"
#include "pdr/proto/json_codec.h"
#include "pdr/sim/foot_walk.h"
#include "process.h"

namespace pdr::test {

const std::vector<ImuSample>& short_walk() {
  static const std::vector<ImuSample> samples = [] {
    sim::FootWalkSettings settings;
    settings.still_start_s = 3.0;
    settings.still_end_s = 1.0;
    settings.leg_m = 4.2;
    return sim::simulate_foot_walk(settings).samples;
  }();
  return samples;
}

std::vector<Pose> reference_poses(std::span<const ImuSample> samples) {
  Estimator estimator;
  std::vector<Pose> poses;
  poses.reserve(samples.size());
  for (const ImuSample& sample : samples) poses.push_back(estimator.update(sample).pose);
  return poses;
}

proto::Hello make_hello(const std::string& device_id, std::optional<double> output_rate_hz) {
  proto::Hello hello;
  hello.device_id = device_id;
  hello.token = std::string(ServerProcess::kToken);  // not operator=(const char*): GCC 12 -Wrestrict false positive
  hello.sample_rate_hz = 100.0;
  hello.output_rate_hz = output_rate_hz;
  return hello;
}

std::span<const ImuSample> frame_samples(std::span<const ImuSample> samples, std::uint32_t seq,
                                         std::size_t batch) {
  const std::size_t first = std::size_t{seq - 1} * batch;
  return samples.subspan(first, std::min(batch, samples.size() - first));
}

namespace {

wsclient::ConnectOptions device_options(unsigned short port, std::string target,
                                        std::vector<std::pair<std::string, std::string>> headers) {
  wsclient::ConnectOptions options;
  options.endpoint = {"127.0.0.1", std::to_string(port), std::move(target)};
  options.headers = std::move(headers);
  options.handshake_timeout = std::chrono::seconds(30);
  return options;
}

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};

}  // namespace

TestDevice::TestDevice(unsigned short port, std::string target,
                       std::vector<std::pair<std::string, std::string>> headers)
    : client_(device_options(port, std::move(target), std::move(headers))) {}

std::optional<proto::Welcome> TestDevice::open(const proto::Hello& hello) {
  if (client_.connect()) return std::nullopt;
  if (client_.send_text(proto::encode_hello(hello))) return std::nullopt;
  while (!welcome_ && read_one()) {
  }
  return welcome_;
}

wsclient::error_code TestDevice::send_frame(std::uint32_t seq, std::span<const ImuSample> samples,
                                            proto::Encoding encoding) {
  if (encoding == proto::Encoding::binary) {
    return client_.send_binary(proto::encode_binary_frame(seq, samples));
  }
  return client_.send_text(proto::encode_samples_json(seq, samples));
}

void TestDevice::send_frames(std::span<const ImuSample> samples, std::size_t batch,
                             std::uint32_t first_seq, proto::Encoding encoding) {
  const auto frames = static_cast<std::uint32_t>((samples.size() + batch - 1) / batch);
  for (std::uint32_t seq = first_seq; seq <= frames; ++seq) {
    if (send_frame(seq, frame_samples(samples, seq, batch), encoding)) return;
  }
}

bool TestDevice::read_one() {
  wsclient::Message message;
  if (client_.receive(message)) return false;
  if (message.binary) return true;  // not in v1; ignored like an unknown type
  proto::Result<proto::ServerMessage> decoded = proto::decode_server_text(message.payload);
  if (!decoded) {
    ADD_FAILURE() << "undecodable server message: " << decoded.error().message << "\n"
                  << message.payload;
    return false;
  }
  record(decoded.value());
  return true;
}

void TestDevice::record(const proto::ServerMessage& message) {
  std::visit(Overloaded{
                 [this](const proto::Welcome& m) { welcome_ = m; },
                 [this](const proto::Ack& m) {
                   acked_seq_ = std::max(acked_seq_, m.seq);
                   ++acks_;
                 },
                 [this](const proto::PosesMessage& m) {
                   auto& rows = poses_by_seq_[m.seq];
                   if (!rows.empty()) ++repeated_pose_seqs_;
                   rows.insert(rows.end(), m.poses.begin(), m.poses.end());
                 },
                 [this](const proto::ErrorMessage& m) { errors_.push_back(m); },
                 [this](const proto::EndedMessage& m) { ended_ = m; },
                 [](const auto&) {},
             },
             message);
}

bool TestDevice::wait_for_ack(std::uint32_t seq) {
  while (acked_seq_ < seq) {
    if (!read_one()) return false;
  }
  return true;
}

std::optional<proto::ErrorMessage> TestDevice::wait_for_error() {
  const std::size_t before = errors_.size();
  while (errors_.size() == before && read_one()) {
  }
  if (errors_.size() == before) return std::nullopt;
  client_.wait_closed();
  return errors_.back();
}

std::optional<proto::EndedMessage> TestDevice::end_session() {
  if (client_.send_text(proto::encode_end())) return std::nullopt;
  while (read_one()) {
  }
  return ended_;
}

std::string TestDevice::describe() const {
  std::ostringstream text;
  const wsclient::CloseInfo& info = client_.close_info();
  text << "acked " << acked_seq_ << "; connection "
       << (client_.ended() ? "ended: " + info.error.message() : std::string("open"))
       << ", close code " << info.close_code << " \"" << info.close_reason << "\"; errors:";
  for (const proto::ErrorMessage& error : errors_) text << ' ' << error.code << " (" << error.message << ")";
  return text.str();
}

std::vector<Pose> TestDevice::all_poses() const {
  std::vector<Pose> poses;
  for (const auto& [seq, rows] : poses_by_seq_) poses.insert(poses.end(), rows.begin(), rows.end());
  return poses;
}

::testing::AssertionResult serves_a_session(unsigned short port) {
  TestDevice device(port);
  if (!device.open(make_hello("health-check", 10.0))) {
    return ::testing::AssertionFailure() << "no welcome for a fresh session";
  }
  const std::span<const ImuSample> samples = std::span(short_walk()).first(50);
  device.send_frames(samples, 10, 1, proto::Encoding::binary);
  if (!device.wait_for_ack(5)) return ::testing::AssertionFailure() << "frames not acknowledged";
  if (!device.end_session()) return ::testing::AssertionFailure() << "no `ended` after end";
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult poses_near(const Pose& expected, const Pose& actual, double tolerance) {
  const double values_expected[] = {
      expected.p_nav_m.x, expected.p_nav_m.y, expected.p_nav_m.z, expected.v_nav_mps.x,
      expected.v_nav_mps.y, expected.v_nav_mps.z, expected.q_nav_from_body.w,
      expected.q_nav_from_body.x, expected.q_nav_from_body.y, expected.q_nav_from_body.z};
  const double values_actual[] = {
      actual.p_nav_m.x, actual.p_nav_m.y, actual.p_nav_m.z, actual.v_nav_mps.x,
      actual.v_nav_mps.y, actual.v_nav_mps.z, actual.q_nav_from_body.w,
      actual.q_nav_from_body.x, actual.q_nav_from_body.y, actual.q_nav_from_body.z};
  static constexpr const char* kNames[] = {"x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz"};
  if (expected.t_us != actual.t_us) {
    return ::testing::AssertionFailure() << "t_us " << expected.t_us << " vs " << actual.t_us;
  }
  if (expected.stance != actual.stance) {
    return ::testing::AssertionFailure() << "stance differs at t_us " << expected.t_us;
  }
  for (std::size_t i = 0; i < std::size(kNames); ++i) {
    if (!(std::abs(values_expected[i] - values_actual[i]) <= tolerance)) {
      return ::testing::AssertionFailure()
             << kNames[i] << " at t_us " << expected.t_us << ": expected " << values_expected[i]
             << ", got " << values_actual[i];
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace pdr::test
