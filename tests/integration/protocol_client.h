// A test device speaking protocol v1 over pdr::wsclient::Client, plus reference data: a short
// synthetic walk and the poses pdr::Estimator gives for it in-process.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pdr/core/types.h"
#include "pdr/proto/stream_messages.h"
#include "pdr/wsclient/client.h"

namespace pdr::test {

/// Samples of a short simulated foot-mounted walk (still start, a few strides), 100 Hz.
const std::vector<ImuSample>& short_walk();
/// Poses of pdr::Estimator with default settings, one per sample (what output_rate_hz 0 gives).
std::vector<Pose> reference_poses(std::span<const ImuSample> samples);

/// A hello that the test server accepts (token ServerProcess::kToken, 100 Hz, foot).
proto::Hello make_hello(const std::string& device_id, std::optional<double> output_rate_hz = 0.0);

/// Samples [first, first + count) of `samples` as frame `seq`.
std::span<const ImuSample> frame_samples(std::span<const ImuSample> samples, std::uint32_t seq,
                                         std::size_t batch);

class TestDevice {
 public:
  explicit TestDevice(unsigned short port, std::string target = "/v1/stream",
                      std::vector<std::pair<std::string, std::string>> headers = {});

  wsclient::Client& ws() { return client_; }
  /// Connects, sends `hello` and waits for the welcome (nothing when refused).
  std::optional<proto::Welcome> open(const proto::Hello& hello);
  wsclient::error_code send_frame(std::uint32_t seq, std::span<const ImuSample> samples,
                                  proto::Encoding encoding);
  /// Sends every frame of `samples` from `first_seq` on (batch samples each).
  void send_frames(std::span<const ImuSample> samples, std::size_t batch, std::uint32_t first_seq,
                   proto::Encoding encoding);
  /// Reads and records messages until an ack >= seq. False on error, close or timeout.
  bool wait_for_ack(std::uint32_t seq);
  /// Reads until an error message arrives; then waits for the close. Nothing if none came.
  std::optional<proto::ErrorMessage> wait_for_error();
  /// Sends `end`, reads until `ended` and the close.
  std::optional<proto::EndedMessage> end_session();
  /// Reads one message and records it; false on error, close or timeout.
  bool read_one();

  std::uint32_t acked_seq() const { return acked_seq_; }
  std::size_t acks() const { return acks_; }  ///< ack messages received
  const std::map<std::uint32_t, std::vector<Pose>>& poses_by_seq() const { return poses_by_seq_; }
  std::vector<Pose> all_poses() const;
  std::uint64_t pose_messages_for_known_seq() const { return repeated_pose_seqs_; }
  const std::vector<proto::ErrorMessage>& errors() const { return errors_; }
  std::uint16_t close_code() const { return client_.close_info().close_code; }
  /// Acked seq, how the connection ended and the errors received: for failure messages.
  std::string describe() const;

 private:
  void record(const proto::ServerMessage& message);

  wsclient::Client client_;
  std::uint32_t acked_seq_ = 0;
  std::size_t acks_ = 0;
  std::map<std::uint32_t, std::vector<Pose>> poses_by_seq_;
  std::uint64_t repeated_pose_seqs_ = 0;  // poses for a seq that already had some: doubles
  std::vector<proto::ErrorMessage> errors_;
  std::optional<proto::Welcome> welcome_;
  std::optional<proto::EndedMessage> ended_;
};

/// A fresh session on the server streams a few frames and gets them acknowledged: the check
/// that a server is still healthy after a test threw bad input at it.
::testing::AssertionResult serves_a_session(unsigned short port);

/// Every field of two poses within `tolerance` (t_us exactly); a readable difference if not.
::testing::AssertionResult poses_near(const Pose& expected, const Pose& actual, double tolerance);

}  // namespace pdr::test
