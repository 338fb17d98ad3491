// Sensor Logger files for tests, written from the app's documented formats (PUSHING.md and
// the export layout): push bodies and export CSVs made from ImuSamples (Android convention:
// "accelerometer" is the specific force minus gravity, "gravity" a fixed (0, 0, 9.81)), and
// zip archives as the app shares an export. The assembler rebuilds the samples exactly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "pdr/core/types.h"

namespace pdr::test {

/// The docs' example time, epoch ns.
inline constexpr std::int64_t kSensorLoggerEpoch_ns = 1698501144401773000;

/// Push bodies of `per_message` samples each (messageId 0, 1, ...): an accelerometer, a
/// gravity and a gyroscope entry per sample at epoch `t0_epoch_ns + t_us * 1000`, plus a
/// location entry pdr skips.
std::vector<std::string> sensor_logger_push_bodies(std::span<const ImuSample> samples, std::size_t per_message,
                                                   const std::string& session_id, const std::string& device_id,
                                                   std::int64_t t0_epoch_ns = kSensorLoggerEpoch_ns);

/// An Android export of `samples` under `folder/`: Accelerometer.csv, Gravity.csv,
/// Gyroscope.csv (`time,seconds_elapsed,z,y,x`) and Metadata.csv.
std::map<std::string, std::string> sensor_logger_export(std::span<const ImuSample> samples, const std::string& folder,
                                                        std::int64_t t0_epoch_ns = kSensorLoggerEpoch_ns);

/// A zip archive of `files` (name -> contents), deflated or stored, CRCs set.
std::string make_zip(const std::map<std::string, std::string>& files, bool deflated);

}  // namespace pdr::test
