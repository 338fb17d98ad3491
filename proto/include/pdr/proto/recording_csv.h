// The shared recording layout (../shared/datasets/README.md):
//   header `t,ax,ay,az,gx,gy,gz` then optionally `mx,my,mz` and/or `px,py,pz` (any order after t).
//   The gyroscope is optional too (a phone without one): `t,ax,ay,az` alone is a recording; its
//   samples then carry zero rates and Recording::has_gyro is false.
// t in seconds from the first sample, accel in m/s^2 (gravity included), gyro in rad/s,
// magnetic field in uT, truth position in metres.
#pragma once

#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/core/types.h"

namespace pdr::proto {

/// Malformed recording: the message names the line and what was wrong.
class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Recording {
  std::vector<ImuSample> samples;
  bool has_gyro = true;           ///< false: the source had no gyroscope (rates are zero)
  std::vector<Vec3> mag_uT;       ///< empty, or one per sample (then also in each sample, has_mag)
  std::vector<Vec3> truth_p_m;    ///< empty, or one per sample
};

/// Parses the layout. Throws RecordingError on: empty input, missing columns, a non-number,
/// NaN/inf, a row with the wrong number of fields, time going backwards.
Recording read_recording_csv(std::istream& in);
Recording read_recording_csv_file(const std::string& path);  ///< message prefixed with the path
/// Same rules on text already in memory (an upload, a test fixture). Line 1 is the header;
/// LF or CRLF line endings, with or without a final newline.
Recording parse_recording_csv(std::string_view text);

/// Writes the layout (round-trip exact with read_recording_csv).
void write_recording_csv(std::ostream& out, const Recording& recording);

/// Block average to a lower rate: consecutive samples falling in the same 1/rate_hz interval
/// (from the first sample's time) are averaged, time included. Throws std::invalid_argument
/// if rate_hz is not positive.
Recording resample_block_average(const Recording& recording, double rate_hz);

/// Trajectory CSV as written by pdr-track, the server and the REST API:
/// `t,x,y,z,vx,vy,vz,qw,qx,qy,qz,stance` (s, m, m/s, nav frame z up, quaternion nav_from_body).
/// Numbers are written in shortest round-trip form, so rows compare exactly.
void write_trajectory_header(std::ostream& out);
void write_trajectory_row(std::ostream& out, const Pose& pose);
std::string trajectory_row(const Pose& pose);  ///< one row without the newline
/// Appends one row and its newline: for writers that batch many rows into one large write.
void append_trajectory_row(std::string& out, const Pose& pose);

}  // namespace pdr::proto
