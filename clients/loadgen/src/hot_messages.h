// A fast path for the three messages a loaded client receives most: ack, poses and step.
// At 10,000 sessions acks and poses arrive 200,000 times a second (steps 20,000) on a box the
// server shares, so the loadgen must not spend a full JSON parse on each
// (proto::decode_server_text stays the fallback for everything else, including any spelling
// this scanner does not expect).
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace pdr::loadgen {

struct HotMessage {
  enum class Kind { ack, poses, step } kind = Kind::ack;
  std::uint32_t seq = 0;
  std::uint32_t pose_count = 0;  ///< poses in a poses message
};

/// Recognises `{"type":"ack","seq":N...`, `{"type":"poses","seq":N,"poses":[[...],...]}` and
/// `{"type":"step","seq":N...` as proto::encode_ack / encode_poses / encode_step write them;
/// nothing for any other text.
std::optional<HotMessage> scan_hot_message(std::string_view text);

}  // namespace pdr::loadgen
