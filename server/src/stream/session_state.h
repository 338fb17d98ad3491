// The state machine of one streaming session, without sockets or threads: sequence numbers
// (apply once, acknowledge again, refuse gaps), unit conversion, the estimator, pose selection
// at the output rate, calibration changes and per-frame warnings.
// Not thread-safe: the server drives it from the session's strand only.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pdr/core/estimator.h"
#include "pdr/core/settings.h"
#include "pdr/proto/stream_messages.h"
#include "stream/session_store.h"

namespace pdr::server {

struct SessionParams {
  std::string session_id;
  std::string device_id;
  double sample_rate_hz = 100.0;
  proto::Placement placement = proto::Placement::foot;
  proto::AccelUnit accel_unit = proto::AccelUnit::mps2;
  proto::GyroUnit gyro_unit = proto::GyroUnit::radps;
  EstimatorSettings settings;
  double output_rate_hz = 10.0;  ///< 0 = every estimator output
};

/// Parameters of a new session from its hello (estimator settings as pdr-track's options).
SessionParams session_params(const proto::Hello& hello, std::string session_id,
                             double default_output_rate_hz);

/// Measured rate further than this fraction from the declared one gives rate_mismatch.
inline constexpr double kRateMismatchFraction = 0.25;
/// Span of device time over which the rate is measured once, s.
inline constexpr double kRateCheckSpanS = 2.0;

class SessionState {
 public:
  enum class FrameKind {
    applied,    ///< seq == accepted + 1: fed to the estimator
    duplicate,  ///< seq <= accepted: already applied, acknowledge again
    gap,        ///< seq > accepted + 1: refused (sequence_gap)
  };

  struct Warning {
    proto::ErrorCode code;
    std::string message;
  };

  struct FrameOutput {
    FrameKind kind = FrameKind::applied;
    std::uint32_t seq = 0;
    std::uint32_t expected_seq = 0;  ///< accepted + 1
    std::vector<ImuSample> samples;  ///< applied: in SI units, as the estimator consumed them
    std::vector<Pose> poses;         ///< selected at the output rate
    std::vector<Step> steps;
    std::optional<CalibrationResult> calibration_changed;
    std::vector<Warning> warnings;   ///< at most one per code
  };

  explicit SessionState(SessionParams params);

  /// Applies one decoded frame; `batch.samples` are taken (moved from) when applied.
  FrameOutput apply(proto::SampleBatch&& batch);

  /// Rebuilds the state from storage (after a restart, for reprocessing, for an upload): feeds
  /// stored samples (SI units, batches up to `last_seq`) through the estimator as apply() did
  /// and counts them as accepted and committed. Frame boundaries do not matter: the estimator
  /// and the output-rate selection work per sample. Returns the poses and steps (no warnings).
  FrameOutput replay(std::uint32_t last_seq, std::vector<ImuSample> samples);

  /// Storage committed `seq` (commits arrive in order). Returns the acknowledged seq.
  std::uint32_t commit(std::uint32_t seq);

  std::uint32_t accepted_seq() const { return accepted_seq_; }
  std::uint32_t acked_seq() const { return acked_seq_; }
  bool all_committed() const { return acked_seq_ == accepted_seq_; }

  /// The session's last pose if it was not among the selected poses (then marked as sent):
  /// so that the final position always reaches the device and subscribers.
  std::optional<Pose> take_unsent_last_pose();

  proto::Welcome welcome(bool resumed, const proto::Limits& limits) const;
  proto::LiveMessage live_message() const;
  proto::EndedMessage ended_message() const;
  SessionSummary summary(bool ended_by_device) const;
  SessionStart info(std::int64_t started_unix_ms) const;
  const SessionParams& params() const { return params_; }
  std::uint64_t samples_applied() const { return samples_applied_; }

 private:
  void convert_units(std::vector<ImuSample>& samples) const;
  void run_estimator(FrameOutput& out);
  bool select(const Pose& pose);
  std::size_t poses_at_most(std::size_t samples) const;
  void check_rate(FrameOutput& out);

  SessionParams params_;
  Estimator estimator_;
  std::uint32_t accepted_seq_ = 0;
  std::uint32_t acked_seq_ = 0;
  std::uint64_t samples_applied_ = 0;
  CalibrationStatus calibration_status_;
  // Output-rate selection: the interval index of the last selected pose (device time).
  std::optional<std::int64_t> first_t_us_;
  double last_interval_ = -1.0;
  std::optional<Pose> last_pose_;
  bool last_pose_sent_ = false;
  // Rate check, once per session.
  std::uint64_t rate_check_samples_ = 0;
  bool rate_checked_ = false;
};

}  // namespace pdr::server
