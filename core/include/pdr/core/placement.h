// Where the device is worn. One enum for the estimators, the wire and the stores: it selects
// the estimator, and the hello, the upload and the stored session name it.
#pragma once

namespace pdr {

enum class Placement {
  foot,      ///< foot-mounted IMU: strapdown with zero-velocity updates (seed or ekf mode)
  handheld,  ///< phone in the hand: step detection, Weinberg length, AHRS heading
};

}  // namespace pdr
