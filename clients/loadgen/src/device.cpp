#include "device.h"

#include <cmath>
#include <variant>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>

#include "hot_messages.h"
#include "pdr/proto/binary_frame.h"
#include "pdr/proto/json_codec.h"

namespace pdr::loadgen {

namespace {

thread_local LatencyHistogram* t_histogram = nullptr;
thread_local LatencyHistogram* t_ack_histogram = nullptr;

// A device may get ahead of a slow server by this many frames before send() refuses.
constexpr std::size_t kMaxQueuedFrames = 256;
// After `end`, the server's close must come within this; then the socket is dropped.
constexpr std::chrono::seconds kCloseGrace{10};

wsclient::ConnectOptions connect_options(const LoadPlan& plan) {
  wsclient::ConnectOptions options;
  options.endpoint = plan.endpoint;
  options.max_queued_writes = kMaxQueuedFrames;
  options.handshake_timeout = std::chrono::seconds(30);  // connect storms queue in the backlog
  return options;
}

std::string hello_text(const LoadPlan& plan, std::uint32_t index) {
  proto::Hello hello;
  hello.device_id = "loadgen-" + std::to_string(index);
  hello.token = plan.token;
  hello.sample_rate_hz = plan.rate_hz;
  hello.encoding = plan.binary ? proto::Encoding::binary : proto::Encoding::json;
  if (plan.output_rate_hz >= 0.0) hello.output_rate_hz = plan.output_rate_hz;
  if (plan.ack_interval_ms >= 0) hello.ack_interval_ms = static_cast<std::uint32_t>(plan.ack_interval_ms);
  return proto::encode_hello(hello);
}

}  // namespace

void set_thread_histograms(LatencyHistogram* to_pose, LatencyHistogram* to_ack) {
  t_histogram = to_pose;
  t_ack_histogram = to_ack;
}

Device::Device(boost::asio::io_context& io, Pacer& pacer, const LoadPlan& plan,
               std::uint32_t index)
    : plan_(plan),
      pacer_(pacer),
      index_(index),
      connection_(io.get_executor(), connect_options(plan),
                  wsclient::Events{
                      [this] { on_open(); },
                      [this](std::string_view payload, bool binary) { on_message(payload, binary); },
                      [this](const wsclient::CloseInfo& info) { on_closed(info); },
                  }),
      timer_(connection_.executor()),
      frame_(plan.batch),
      // Left unwritten: a device touches only the slots of the frames it sends (32 KiB each,
      // zeroing them was most of the start-up cost at thousands of devices).
      sent_at_(std::make_unique_for_overwrite<Clock::rep[]>(kSendTimeRing)),
      period_(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(plan.batch / plan.rate_hz))),
      // Devices replay the same walk from different places, so their motion differs.
      walk_offset_((std::size_t{index} * 7919u) % plan.walk.size()) {}

void Device::start() {
  boost::asio::post(connection_.executor(), [this] { connection_.start(); });
}

void Device::on_open() { connection_.send(hello_text(plan_, index_), false); }

void Device::on_message(std::string_view payload, bool binary) {
  if (binary) return;  // v1 servers send text only
  if (const std::optional<HotMessage> hot = scan_hot_message(payload)) {
    switch (hot->kind) {
      case HotMessage::Kind::ack: return on_ack(hot->seq);
      case HotMessage::Kind::poses: return on_poses(hot->seq, hot->pose_count);
      case HotMessage::Kind::step: return;  // steps are not counted
    }
  }
  on_text(payload);
}

void Device::on_text(std::string_view payload) {
  proto::Result<proto::ServerMessage> decoded = proto::decode_server_text(payload);
  if (!decoded) return plan_.counters->count_error("undecodable_message");
  const proto::ServerMessage& message = decoded.value();
  if (std::holds_alternative<proto::Welcome>(message)) {
    plan_.counters->sessions_opened.fetch_add(1, std::memory_order_relaxed);
    const Clock::time_point now = Clock::now();
    streaming_ = true;
    next_due_ = now + period_;
    stream_end_ = now + std::chrono::duration_cast<Clock::duration>(plan_.stream_duration);
    pacer_.add(*this, plan_.idle ? stream_end_ : next_due_);
  } else if (const auto* error = std::get_if<proto::ErrorMessage>(&message)) {
    plan_.counters->count_error(error->code);
  } else if (const auto* ack = std::get_if<proto::Ack>(&message)) {
    on_ack(ack->seq);
  } else if (const auto* poses = std::get_if<proto::PosesMessage>(&message)) {
    on_poses(poses->seq, static_cast<std::uint32_t>(poses->poses.size()));
  } else if (std::holds_alternative<proto::EndedMessage>(message)) {
    ended_ = true;
    plan_.counters->sessions_ended.fetch_add(1, std::memory_order_relaxed);
  }
}

void Device::on_ack(std::uint32_t seq) {
  plan_.counters->acks_received.fetch_add(1, std::memory_order_relaxed);
  if (seq <= acked_seq_) return;
  record_ack_latency(seq);
  plan_.counters->samples_acked.fetch_add(std::uint64_t{seq - acked_seq_} * plan_.batch,
                                          std::memory_order_relaxed);
  acked_seq_ = seq;
  if (!streaming_) maybe_end();
}

// Every frame this ack newly covers waited from its send until now (with coalesced acks, the
// oldest of them the longest).
void Device::record_ack_latency(std::uint32_t seq) {
  if (!t_ack_histogram || !plan_.measuring->load(std::memory_order_relaxed)) return;
  if (seq > last_sent_seq_ || last_sent_seq_ - acked_seq_ >= kSendTimeRing) return;
  const Clock::time_point now = Clock::now();
  for (std::uint32_t covered = acked_seq_ + 1; covered <= seq; ++covered) {
    t_ack_histogram->record(now - Clock::time_point(Clock::duration(sent_at_[covered % kSendTimeRing])));
  }
}

void Device::on_poses(std::uint32_t seq, std::uint32_t count) {
  plan_.counters->poses_received.fetch_add(count, std::memory_order_relaxed);
  // Only frames we sent have a send time (seq 0 is no frame: its slot was never written).
  const bool timed = seq >= 1 && seq <= last_sent_seq_ && last_sent_seq_ - seq < kSendTimeRing;
  if (!timed || !t_histogram || !plan_.measuring->load(std::memory_order_relaxed)) return;
  const Clock::time_point sent_at(Clock::duration(sent_at_[seq % kSendTimeRing]));
  t_histogram->record(Clock::now() - sent_at);
}

std::optional<Device::Clock::time_point> Device::on_due(Clock::time_point now) {
  if (done_ || !connection_.is_open()) return std::nullopt;
  if (now >= stream_end_) {
    streaming_ = false;
    maybe_end();
    return std::nullopt;
  }
  if (plan_.idle) return stream_end_;  // nothing to send: wake once, to end
  if (now - next_due_ > period_) plan_.counters->frames_late.fetch_add(1, std::memory_order_relaxed);
  send_frame();
  next_due_ += period_;
  return next_due_;
}

void Device::send_frame() {
  const std::size_t walk_size = plan_.walk.size();
  for (ImuSample& sample : frame_) {
    sample = plan_.walk[(walk_offset_ + sample_index_) % walk_size];
    sample.t_us = std::llround(static_cast<double>(sample_index_) * 1e6 / plan_.rate_hz);
    ++sample_index_;
  }
  const std::uint32_t seq = last_sent_seq_ + 1;
  if (!frame_bytes_ || frame_bytes_.use_count() > 1) frame_bytes_ = std::make_shared<std::string>();
  frame_bytes_->clear();
  if (plan_.binary) {
    proto::append_binary_frame(*frame_bytes_, seq, frame_,
                               plan_.compact ? proto::BinaryPrecision::f32
                                             : proto::BinaryPrecision::f64);
  } else {
    proto::append_samples_json(*frame_bytes_, seq, frame_);
  }
  if (!connection_.send(frame_bytes_, plan_.binary)) {
    // The samples are lost (a time gap for the server), the sequence stays contiguous.
    plan_.counters->frames_refused.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  last_sent_seq_ = seq;
  sent_at_[seq % kSendTimeRing] = Clock::now().time_since_epoch().count();
  plan_.counters->frames_sent.fetch_add(1, std::memory_order_relaxed);
  plan_.counters->samples_sent.fetch_add(plan_.batch, std::memory_order_relaxed);
}

// After streaming: end once everything is acknowledged or the drain deadline has passed.
void Device::maybe_end() {
  if (end_sent_ || done_ || !connection_.is_open()) return;
  const bool all_acked = acked_seq_ >= last_sent_seq_;
  if (!all_acked && Clock::now() < plan_.drain_deadline) {
    timer_.expires_at(plan_.drain_deadline);
    timer_.async_wait([this](boost::system::error_code ec) {
      if (!ec) maybe_end();
    });
    return;
  }
  if (!all_acked) {
    plan_.counters->unacked_samples.fetch_add(std::uint64_t{last_sent_seq_ - acked_seq_} * plan_.batch,
                                              std::memory_order_relaxed);
  }
  end_sent_ = true;
  connection_.send(proto::encode_end(), false);
  timer_.expires_after(kCloseGrace);
  timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) connection_.drop();
  });
}

void Device::on_closed(const wsclient::CloseInfo& info) {
  if (!ended_) {
    plan_.counters->sessions_failed.fetch_add(1, std::memory_order_relaxed);
    if (info.http_status != 0) {
      plan_.counters->count_error("http_" + std::to_string(info.http_status));
    } else if (info.close_code != 0) {
      plan_.counters->count_error("close_" + std::to_string(info.close_code));
    } else {
      plan_.counters->count_error("connection: " + info.error.message());
    }
    if (!end_sent_ && acked_seq_ < last_sent_seq_) {
      plan_.counters->unacked_samples.fetch_add(
          std::uint64_t{last_sent_seq_ - acked_seq_} * plan_.batch, std::memory_order_relaxed);
    }
  }
  finish();
}

void Device::finish() {
  if (done_) return;
  done_ = true;
  timer_.cancel();
  plan_.finished->fetch_add(1, std::memory_order_relaxed);
}

}  // namespace pdr::loadgen
