// A session's parameters as storage keeps them (the `settings_json` of a stored session), so
// that a restarted server rebuilds the same estimator, and reprocessing can change them.
// Pure functions; nlohmann-json inside.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "pdr/core/estimator.h"
#include "stream/session_state.h"
#include "pdr/storage/store.h"

namespace pdr::server {

/// `{"mode":"ekf","calibration":true,"output_rate_hz":10,"accel_unit":"m/s^2","gyro_unit":"rad/s"}`,
/// plus `"step_scale":1.0` for a handheld session.
std::string settings_json(const SessionParams& params);

/// Fills mode, calibration, output rate, units and step scale of `params` from settings_json
/// (missing keys keep their value). Throws std::invalid_argument naming the key for a bad value.
void apply_settings_json(SessionParams& params, std::string_view json);

/// The parameters a stored session ran with (id, device, rate, placement, settings), for a
/// restore after a restart or a reprocess. Throws std::invalid_argument as apply_settings_json.
SessionParams stored_session_params(const storage::SessionInfo& info);

/// Calibration result for SessionUpdate::calibration_json.
std::string calibration_json(const CalibrationResult& calibration);

}  // namespace pdr::server
