// GET /v1/sessions/{id}/raw, POST /v1/sessions/{id}/reprocess, POST /v1/recordings.
#include <algorithm>
#include <atomic>
#include <memory>
#include <numbers>
#include <sstream>
#include <thread>

#include "pdr/proto/recording_csv.h"
#include "stream/storage_session_store.h"
#include "stream/stored_settings.h"
#include "pdr/server/time_text.h"
#include "rest/rest_api.h"
#include "stream/session_registry.h"
#include "rest/upload_body.h"

namespace pdr::server {

namespace {

using nlohmann::json;
constexpr std::int64_t kReadChunkSamples = 100'000;
constexpr std::size_t kUploadFrameSamples = 100;  // one stored batch per 100 samples (1 s at 100 Hz)
constexpr auto kBusyRetry = std::chrono::milliseconds(5);

// Queued writes from a REST thread: wait out a full queue (not the ingest path), collect the
// first commit error, and throw for an immediate refusal.
class BlockingWriter {
 public:
  explicit BlockingWriter(storage::Store& db) : db_(db), failure_(std::make_shared<std::atomic<int>>(0)) {}

  template <class Append>
  void write(Append append) {
    for (;;) {
      const std::error_code ec = append(callback());
      if (!ec) return;
      if (storage::errc_of(ec) != storage::Errc::queue_full) {
        throw storage::StorageError(storage::errc_of(ec), "write refused");
      }
      std::this_thread::sleep_for(kBusyRetry);
    }
  }
  /// Waits for every write; throws the first commit error.
  void finish() {
    db_.flush();
    if (const int code = failure_->load()) {
      throw storage::StorageError(static_cast<storage::Errc>(code), "a write failed; nothing was kept of it");
    }
  }

 private:
  storage::CommitCallback callback() {
    return [failure = failure_](std::error_code ec) {
      int expected = 0;
      if (ec) failure->compare_exchange_strong(expected, static_cast<int>(storage::errc_of(ec)));
    };
  }
  storage::Store& db_;
  std::shared_ptr<std::atomic<int>> failure_;
};

struct Counts {
  std::int64_t samples = 0;
  std::int64_t poses = 0;
  std::int64_t steps = 0;
};

void write_estimates(BlockingWriter& writer, storage::Store& db, const std::string& id, std::int32_t revision,
                     SessionState::FrameOutput& out, Counts& counts) {
  counts.poses += static_cast<std::int64_t>(out.poses.size());
  counts.steps += static_cast<std::int64_t>(out.steps.size());
  if (!out.poses.empty()) {
    writer.write([&](storage::CommitCallback cb) { return db.append_poses(id, revision, out.poses, std::move(cb)); });
  }
  if (!out.steps.empty()) {
    writer.write([&](storage::CommitCallback cb) { return db.append_steps(id, revision, out.steps, std::move(cb)); });
  }
}

bool bool_param(const std::string& key, const std::string& value) {
  if (value == "true" || value == "1") return true;
  if (value == "false" || value == "0") return false;
  throw ApiError(400, "bad_parameter", "\"" + key + "\" must be true or false");
}

json counts_json(const Counts& counts) {
  return {{"samples", counts.samples}, {"poses", counts.poses}, {"steps", counts.steps}};
}

}  // namespace

RestResponse get_raw(const RestCall& call) {
  const std::string& id = session_id_param(call);
  query_params(call.request.query, {});
  const storage::SessionInfo info = require_session(call, id);
  if (info.raw_purged_unix_us) {
    throw ApiError(410, "raw_purged", "retention removed this session's raw samples on " +
                                          format_time_iso(*info.raw_purged_unix_us));
  }
  proto::Recording recording;
  std::int64_t from_seq = 0;
  for (;;) {
    std::vector<storage::SampleChunk> chunks = call.context.database->read_samples(id, from_seq, kReadChunkSamples);
    if (chunks.empty()) break;
    for (storage::SampleChunk& chunk : chunks) {
      recording.samples.insert(recording.samples.end(), chunk.samples.begin(), chunk.samples.end());
      from_seq = chunk.last_seq + 1;
    }
  }
  // The shared layout counts t from the first sample; the device clock origin is in a header.
  const std::int64_t t0_us = recording.samples.empty() ? 0 : recording.samples.front().t_us;
  for (ImuSample& sample : recording.samples) sample.t_us -= t0_us;
  // The layout's mx,my,mz columns are all or nothing: a session whose device sent the field
  // with every sample gets them (so replaying the export gives the same trajectory).
  const bool every_sample_has_mag =
      !recording.samples.empty() &&
      std::all_of(recording.samples.begin(), recording.samples.end(),
                  [](const ImuSample& s) { return s.has_mag; });
  if (every_sample_has_mag) {
    recording.mag_uT.reserve(recording.samples.size());
    for (const ImuSample& sample : recording.samples) recording.mag_uT.push_back(sample.mag_uT);
  }
  std::ostringstream out;
  if (recording.samples.empty()) out << "t,ax,ay,az,gx,gy,gz\n";
  else proto::write_recording_csv(out, recording);
  RestResponse response;
  response.content_type = "text/csv";
  response.body = std::move(out).str();
  response.headers.emplace_back("X-Pdr-T0-Us", std::to_string(t0_us));
  response.headers.emplace_back("Content-Disposition", "attachment; filename=\"" + id + ".csv\"");
  return response;
}

RestResponse post_reprocess(const RestCall& call) {
  const std::string& id = session_id_param(call);
  query_params(call.request.query, {});
  const storage::SessionInfo info = require_session(call, id);
  if (info.raw_purged_unix_us) throw ApiError(410, "raw_purged", "retention removed this session's raw samples");
  json body = require_json_body(call.request);
  bool make_current = true;
  if (body.contains("make_current")) {
    if (!body["make_current"].is_boolean()) throw ApiError(400, "bad_body", "\"make_current\" must be true or false");
    make_current = body["make_current"].get<bool>();
    body.erase("make_current");
  }
  SessionParams params;
  try {
    params = stored_session_params(info);
    for (const char* key : {"accel_unit", "gyro_unit"}) {
      if (body.contains(key)) throw std::invalid_argument(std::string("settings: \"") + key + "\" cannot change (raw samples are stored in SI units)");
    }
    apply_settings_json(params, body.dump());
  } catch (const std::invalid_argument& e) {
    throw ApiError(400, "bad_settings", e.what());
  }
  storage::Store& db = *call.context.database;
  const std::string settings = settings_json(params);
  const std::int32_t revision = db.create_revision(id, std::string(proto::mode_name(params.settings.mode)), settings);
  SessionState state(params);  // stored samples are SI: replay() skips unit conversion
  BlockingWriter writer(db);
  Counts counts;
  std::int64_t from_seq = 0;
  for (;;) {
    std::vector<storage::SampleChunk> chunks = db.read_samples(id, from_seq, kReadChunkSamples);
    if (chunks.empty()) break;
    for (storage::SampleChunk& chunk : chunks) {
      from_seq = chunk.last_seq + 1;
      counts.samples += static_cast<std::int64_t>(chunk.samples.size());
      SessionState::FrameOutput out = state.replay(static_cast<std::uint32_t>(chunk.last_seq), std::move(chunk.samples));
      write_estimates(writer, db, id, revision, out, counts);
    }
  }
  writer.finish();
  if (make_current) db.set_current_revision(id, revision);
  json result{{"session_id", id}, {"revision", revision}, {"current", make_current},
              {"settings", json::parse(settings)}};
  result.update(counts_json(counts));
  RestResponse response = json_response(201, result.dump());
  response.headers.emplace_back("Location", "/v1/sessions/" + id + "/trajectory?revision=" + std::to_string(revision));
  return response;
}

RestResponse post_recording(const RestCall& call) {
  SessionParams params;
  params.device_id = call.principal.device_id.value_or("upload");
  params.output_rate_hz = call.context.config.output_rate_hz;
  std::optional<double> rate_hz;
  std::optional<std::int64_t> started_unix_us;
  std::optional<storage::GeoAnchor> anchor;
  std::string format;
  std::optional<proto::Placement> placement;
  for (const auto& [key, value] :
       query_params(call.request.query, {"device_id", "sample_rate_hz", "mode", "calibration", "output_rate_hz",
                                         "started_at", "lat", "lon", "alt", "heading", "format", "placement",
                                         "step_scale"})) {
    if (key == "device_id") {
      check_device_id_param(key, value);
      if (call.principal.device_id && *call.principal.device_id != value) {
        throw ApiError(403, "forbidden", "this ingest token belongs to device " + *call.principal.device_id);
      }
      params.device_id = value;
    } else if (key == "sample_rate_hz") {
      rate_hz = number_param(key, value, proto::kMinSampleRateHz, proto::kMaxSampleRateHz);
    } else if (key == "mode") {
      const auto mode = proto::mode_from_string(value);
      if (!mode) throw ApiError(400, "bad_parameter", "\"mode\" must be ekf or seed");
      params.settings.mode = *mode;
    } else if (key == "calibration") {
      params.settings.calibration.enabled = bool_param(key, value);
    } else if (key == "output_rate_hz") {
      params.output_rate_hz = number_param(key, value, 0, proto::kMaxOutputRateHz);
    } else if (key == "format") {
      format = value;
    } else if (key == "placement") {
      placement = placement_param(key, value);
    } else if (key == "step_scale") {
      params.settings.handheld.length.device_scale = number_param(key, value, proto::kMinStepScale, proto::kMaxStepScale);
    } else if (key == "started_at") {
      started_unix_us = parse_time_us(value);
      if (!started_unix_us) throw ApiError(400, "bad_parameter", "\"started_at\" must be ISO-8601 or epoch seconds");
    } else {
      if (!anchor) anchor = storage::GeoAnchor{};
      if (key == "lat") anchor->lat_deg = number_param(key, value, -90, 90);
      if (key == "lon") anchor->lon_deg = number_param(key, value, -180, 180);
      if (key == "alt") anchor->alt_m = number_param(key, value, -11000, 100000);
      if (key == "heading") anchor->heading_rad = number_param(key, value, -360, 360) * std::numbers::pi / 180.0;
    }
  }
  const UploadedRecording upload = parse_upload(call.request.body, format);
  params.placement = placement.value_or(upload.placement);
  if (!upload.recording.has_gyro) {
    // Zero-velocity tracking integrates the rates; a phone's steps need none.
    if (params.placement == proto::Placement::foot)
      throw ApiError(400, "bad_recording", "the recording has no gyroscope: placement=foot needs one (use placement=handheld)");
    params.settings.handheld.gyroscope = false;
  }
  const std::vector<ImuSample>& samples = upload.recording.samples;
  const double span_s = seconds_from_us(samples.back().t_us - samples.front().t_us);
  if (!rate_hz) {
    if (samples.size() < 2 || span_s <= 0.0) throw ApiError(400, "bad_recording", "cannot infer the sample rate: give sample_rate_hz");
    rate_hz = static_cast<double>(samples.size() - 1) / span_s;
  }
  params.sample_rate_hz = *rate_hz;
  params.session_id = new_session_id();
  const std::int64_t started = started_unix_us.value_or(upload.start_epoch_us.value_or(unix_now_us()));

  storage::Store& db = *call.context.database;
  BlockingWriter writer(db);
  storage::NewSession session{params.session_id, params.device_id, started, params.sample_rate_hz,
                              std::string(proto::to_string(params.placement)),
                              std::string(proto::mode_name(params.settings.mode)), settings_json(params), anchor};
  writer.write([&](storage::CommitCallback cb) { return db.create_session(session, std::move(cb)); });
  SessionState state(params);
  Counts counts;
  std::uint32_t seq = 0;
  for (std::size_t first = 0; first < samples.size(); first += kUploadFrameSamples) {
    const std::size_t count = std::min(kUploadFrameSamples, samples.size() - first);
    std::vector<ImuSample> frame(samples.begin() + static_cast<std::ptrdiff_t>(first),
                                 samples.begin() + static_cast<std::ptrdiff_t>(first + count));
    ++seq;
    counts.samples += static_cast<std::int64_t>(count);
    writer.write([&](storage::CommitCallback cb) { return db.append_samples(params.session_id, seq, frame, std::move(cb)); });
    SessionState::FrameOutput out = state.replay(seq, std::move(frame));
    write_estimates(writer, db, params.session_id, storage::kLiveRevision, out, counts);
  }
  storage::SessionUpdate update;
  update.status = storage::SessionStatus::closed;
  update.ended_unix_us = started + static_cast<std::int64_t>(span_s * 1e6);
  update.clock_offset_us = started - samples.front().t_us;  // the first sample is at started_at
  update.calibration_json = calibration_json(state.summary(true).calibration);
  writer.write([&](storage::CommitCallback cb) { return db.update_session(params.session_id, update, std::move(cb)); });
  writer.finish();
  RestResponse response = json_response(201, session_json(call.context, require_session(call, params.session_id)));
  json parsed = json::parse(response.body);
  parsed["processed"] = counts_json(counts);
  response.body = parsed.dump();
  response.headers.emplace_back("Location", "/v1/sessions/" + params.session_id);
  return response;
}

}  // namespace pdr::server
