#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <boost/asio/io_context.hpp>

#include "pdr/proto/recording_csv.h"
#include "pdr/replay/replay.h"
#include "pdr/wsclient/url.h"
#include "stream_session.h"

namespace pdr::replay {

namespace {

constexpr const char* kStreamPath = "/v1/stream";

double measured_rate_hz(const std::vector<ImuSample>& samples) {
  if (samples.size() < 2) return 100.0;
  const double duration_s = seconds_from_us(samples.back().t_us - samples.front().t_us);
  if (duration_s <= 0.0) return 100.0;
  const double rate_hz = static_cast<double>(samples.size() - 1) / duration_s;
  return std::clamp(std::round(rate_hz), proto::kMinSampleRateHz, proto::kMaxSampleRateHz);
}

StreamSettings stream_settings(const ReplayOptions& options,
                               const std::vector<ImuSample>& samples) {
  StreamSettings settings;
  settings.endpoint = wsclient::parse_ws_url(options.server_url);
  if (settings.endpoint.target == "/") settings.endpoint.target = kStreamPath;
  settings.hello.device_id = options.device_id;
  settings.hello.token = options.token;
  settings.hello.sample_rate_hz = options.sample_rate_hz.value_or(measured_rate_hz(samples));
  settings.hello.mode = options.mode;
  settings.hello.calibration = options.calibration;
  settings.hello.placement = options.placement;
  settings.hello.step_scale = options.step_scale;
  settings.hello.output_rate_hz = options.output_rate_hz;
  settings.hello.ack_interval_ms = options.ack_interval_ms;
  if (!options.output_rate_hz && options.output_path) settings.hello.output_rate_hz = 0.0;
  settings.encoding =
      options.encoding == Encoding::json ? proto::Encoding::json : proto::Encoding::binary;
  settings.hello.encoding = settings.encoding;
  settings.batch = options.batch;
  settings.speed = options.speed;
  settings.max_in_flight = options.max_in_flight;
  settings.reconnect_window = std::chrono::milliseconds(
      static_cast<std::int64_t>(options.reconnect_window_s * 1000.0));
  settings.drop_after_frames = options.drop_after_frames;
  settings.progress = !options.quiet;
  return settings;
}

// One row per pose, in frame order; false when the file cannot be written.
bool write_output(const std::string& path, const StreamResult& result) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) return false;
  proto::write_trajectory_header(file);
  std::string rows;
  for (const auto& [seq, poses] : result.poses_by_seq) {
    for (const Pose& pose : poses) proto::append_trajectory_row(rows, pose);
  }
  file.write(rows.data(), static_cast<std::streamsize>(rows.size()));
  file.close();
  return static_cast<bool>(file);
}

std::optional<Pose> final_pose(const StreamResult& result) {
  if (result.ended && result.ended->pose) return result.ended->pose;
  if (!result.poses_by_seq.empty() && !result.poses_by_seq.rbegin()->second.empty()) {
    return result.poses_by_seq.rbegin()->second.back();
  }
  return std::nullopt;
}

// The stdout line scripts parse: `t_s=... x_m=... y_m=... z_m=...` then the session totals.
void print_final(std::ostream& out, const StreamResult& result) {
  std::ostringstream line;
  line << std::setprecision(9);
  if (const std::optional<Pose> pose = final_pose(result)) {
    line << "t_s=" << seconds_from_us(pose->t_us) << " x_m=" << pose->p_nav_m.x
         << " y_m=" << pose->p_nav_m.y << " z_m=" << pose->p_nav_m.z;
  } else {
    line << "no pose received";
  }
  if (result.ended) {
    line << " samples=" << result.ended->samples << " steps=" << result.ended->steps
         << " distance_m=" << result.ended->distance_m;
  }
  out << line.str() << '\n';
}

std::uint64_t pose_count(const StreamResult& result) {
  std::uint64_t count = 0;
  for (const auto& entry : result.poses_by_seq) count += entry.second.size();
  return count;
}

int replay(const ReplayOptions& options, std::ostream& out, std::ostream& err) {
  const proto::Recording recording = proto::read_recording_csv_file(options.input_path);
  boost::asio::io_context io(1);
  StreamSession session(io, stream_settings(options, recording.samples), recording.samples, err);
  session.start();
  io.run();
  const StreamResult& result = session.result();
  if (!result.ok) {
    err << "pdr-replay: " << result.failure << '\n';
    return kExitFailed;
  }
  if (options.output_path && !write_output(*options.output_path, result)) {
    err << "pdr-replay: cannot write " << *options.output_path << '\n';
    return kExitFailed;
  }
  err << "pdr-replay: done: " << result.frames << " frames, " << result.frames_sent
      << " sent, " << pose_count(result) << " poses, " << result.reconnects << " resumes\n";
  print_final(out, result);
  return kExitOk;
}

}  // namespace

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
        const char* env_token) {
  try {
    const ReplayOptions options = parse_replay_options(args, env_token);
    if (options.help) {
      out << usage();
      return kExitOk;
    }
    return replay(options, out, err);
  } catch (const UsageError& error) {
    err << "pdr-replay: " << error.what() << "\n(try --help)\n";
    return kExitUsage;
  } catch (const wsclient::UrlError& error) {
    err << "pdr-replay: " << error.what() << '\n';
    return kExitUsage;
  } catch (const std::exception& error) {
    err << "pdr-replay: " << error.what() << '\n';
    return kExitFailed;
  }
}

}  // namespace pdr::replay
