#include "rest/upload_body.h"

#include "pdr/proto/pedometer_log.h"
#include "pdr/proto/sensor_logger.h"
#include "pdr/proto/zip_archive.h"
#include "rest/rest_api.h"

namespace pdr::server {

namespace {

UploadFormat format_of(std::string_view body, std::string_view format) {
  if (format.empty()) return proto::looks_like_zip(body) ? UploadFormat::sensor_logger : UploadFormat::csv;
  if (format == "csv") return UploadFormat::csv;
  if (format == "pedometer-log") return UploadFormat::pedometer_log;
  if (format == "sensor-logger") return UploadFormat::sensor_logger;
  throw ApiError(400, "bad_parameter", "\"format\" must be csv, pedometer-log or sensor-logger");
}

}  // namespace

UploadedRecording parse_upload(std::string_view body, std::string_view format) {
  UploadedRecording upload;
  upload.format = format_of(body, format);
  try {
    switch (upload.format) {
      case UploadFormat::csv:
        upload.recording = proto::parse_recording_csv(body);
        break;
      case UploadFormat::pedometer_log:
        upload.recording = proto::parse_pedometer_log(body).recording;
        upload.placement = proto::Placement::handheld;  // a phone's log
        break;
      case UploadFormat::sensor_logger: {
        proto::sensor_logger::Export export_ = proto::sensor_logger::parse_export_zip(body);
        upload.recording = std::move(export_.recording);
        upload.start_epoch_us = export_.start_epoch_ns / 1000;
        upload.placement = proto::Placement::handheld;  // a phone app; foot-strapped: say so
        break;
      }
    }
  } catch (const proto::RecordingError& e) {
    static constexpr const char* kNames[] = {"a recording CSV", "a pedometer log", "a Sensor Logger export (.zip)"};
    throw ApiError(400, "bad_recording",
                   std::string("the body is not ") + kNames[static_cast<int>(upload.format)] + ": " + e.what());
  }
  if (upload.recording.samples.empty()) throw ApiError(400, "bad_recording", "the recording has no samples");
  return upload;
}

}  // namespace pdr::server
