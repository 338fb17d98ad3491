#include "hot_messages.h"

#include <algorithm>
#include <charconv>

namespace pdr::loadgen {

namespace {

constexpr std::string_view kAckPrefix = R"({"type":"ack","seq":)";
constexpr std::string_view kPosesPrefix = R"({"type":"poses","seq":)";
constexpr std::string_view kStepPrefix = R"({"type":"step","seq":)";

std::optional<std::uint32_t> leading_seq(std::string_view text) {
  std::uint32_t seq = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), seq);
  if (ec != std::errc{} || ptr == text.data()) return std::nullopt;
  return seq;
}

}  // namespace

std::optional<HotMessage> scan_hot_message(std::string_view text) {
  HotMessage message;
  std::string_view rest;
  if (text.starts_with(kAckPrefix)) {
    message.kind = HotMessage::Kind::ack;
    rest = text.substr(kAckPrefix.size());
  } else if (text.starts_with(kPosesPrefix)) {
    message.kind = HotMessage::Kind::poses;
    rest = text.substr(kPosesPrefix.size());
  } else if (text.starts_with(kStepPrefix)) {
    message.kind = HotMessage::Kind::step;
    rest = text.substr(kStepPrefix.size());
  } else {
    return std::nullopt;
  }
  const std::optional<std::uint32_t> seq = leading_seq(rest);
  if (!seq) return std::nullopt;
  message.seq = *seq;
  if (message.kind == HotMessage::Kind::poses) {
    // Poses are flat arrays of numbers inside one outer array: one '[' each, plus the outer.
    const auto brackets = std::count(rest.begin(), rest.end(), '[');
    if (brackets < 1) return std::nullopt;
    message.pose_count = static_cast<std::uint32_t>(brackets - 1);
  }
  return message;
}

}  // namespace pdr::loadgen
