// phyphox exports (the free phone app from RWTH Aachen, phyphox.org). An experiment's data
// export is a zip (or the folder it unpacks to, or one CSV) holding one table per sensor, each
// with a quoted header naming the quantity and its unit, times in seconds of experiment time:
//   "Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)"[,...]
//   "Time (s)","Gyroscope x (rad/s)","Gyroscope y (rad/s)","Gyroscope z (rad/s)"[,...]
//   "Time (s)","Magnetic field x (µT)","Magnetic field y (µT)","Magnetic field z (µT)"[,...]
//   "Time (s)","Latitude (°)","Longitude (°)","Height (m)",...
// (single-sensor experiments name their table "Raw Data.csv", multi-sensor ones Accelerometer.csv,
// Gyroscope.csv, ...; meta/ holds device.csv and time.csv). Tables are told apart by their
// columns, not their file names. The app offers comma, tab or semicolon separators and a
// decimal point or comma: all are read. "Linear Acceleration" (without g) is not specific
// force and is refused when it is all there is.
//
// Assembly: one sample per accelerometer reading; gyroscope and magnetometer are interpolated
// linearly to its time (a reading more than max_gap_s from both neighbours is not used:
// without a gyroscope reading the sample is dropped, without a field it has none).
// Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/proto/recording_csv.h"

namespace pdr::proto::phyphox {

/// One location fix of Location.csv (not used by the estimator; kept for display and checks).
struct LocationFix {
  double t_s = 0.0;              ///< experiment time
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double height_m = 0.0;         ///< NaN when the table has no height
  double horizontal_accuracy_m = 0.0;  ///< NaN when absent
};

struct Export {
  Recording recording;             ///< t_us from the first accelerometer reading
  std::vector<LocationFix> locations;  ///< times on the same base as the samples
  std::size_t dropped_without_gyro = 0;  ///< accelerometer readings with no gyroscope near
  std::string device_model;        ///< meta/device.csv "deviceModel" or "model", if present
};

/// Largest gap between two gyroscope (or magnetometer) readings to interpolate across, s.
inline constexpr double kMaxGapS = 0.1;

/// Parses an export held in memory: file name (any folder prefix) -> its text. Throws
/// RecordingError naming the file and line on a malformed table, and when no accelerometer
/// (with g) table is present.
Export parse_export(const std::map<std::string, std::string>& files);

/// A single CSV table export (accelerometer, optionally with gyro/mag tables missing).
Export parse_csv(const std::string& name, std::string_view text);

/// `path` is a .zip, a folder (or a folder with one export folder inside), or one .csv.
Export read_export(const std::string& path);

}  // namespace pdr::proto::phyphox
