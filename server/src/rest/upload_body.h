// Internal to pdr::server: the body of POST /v1/recordings as samples, in any of the layouts
// pdr-track reads, so an upload and `pdr-track --format F FILE` see the same recording.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "pdr/proto/recording_csv.h"
#include "pdr/proto/stream_messages.h"

namespace pdr::server {

enum class UploadFormat {
  csv,            ///< the shared recording layout (pdr-track's default)
  pedometer_log,  ///< ../shared/datasets/phone-pedometer: `STEPS LENGTH_M` then `EPOCH_MS AX AY AZ`
  sensor_logger,  ///< a Sensor Logger export as the app shares it: a .zip of its CSV files
};

struct UploadedRecording {
  UploadFormat format = UploadFormat::csv;
  proto::Recording recording;  ///< t_us from the first sample
  std::optional<std::int64_t> start_epoch_us;  ///< when the format knows the wall-clock start
  proto::Placement placement = proto::Placement::foot;  ///< the format's usual placement
};

/// `format` "csv", "pedometer-log", "sensor-logger", or "" to detect: a zip is a Sensor Logger
/// export, anything else the recording CSV. Throws ApiError 400 (bad_parameter for an unknown
/// format, bad_recording naming what is wrong with the body).
UploadedRecording parse_upload(std::string_view body, std::string_view format);

}  // namespace pdr::server
