// Shared by the REST and durability tests: a streamed session, tokens from the CLI, and
// trajectory parsing.
#pragma once

#include <gtest/gtest.h>

#include <span>
#include <string>
#include <vector>

#include "http_client.h"
#include "pdr/core/types.h"
#include "process.h"

namespace pdr::test {

/// `pdr-server token create --scope SCOPE [--device ID] --data-dir DIR`: the printed token.
std::string cli_token(const std::filesystem::path& data_dir, const std::string& scope,
                      const std::string& device_id = "");

/// Streams `samples` as one whole session (binary frames of 10, poses at 10 Hz), ends it, and
/// returns the session id ("" on failure, with a gtest failure).
std::string stream_session(unsigned short port, const std::string& device_id, std::span<const ImuSample> samples);

/// The session's stored samples (GET /v1/sessions/ID/raw) on the device's own time base; empty
/// when the read fails or no sample has been committed yet (a header and no rows).
std::vector<ImuSample> stored_samples(HttpClient& client, const std::string& session_id);

/// Poses of a JSON trajectory document.
std::vector<Pose> poses_of(const nlohmann::json& trajectory);

/// Every pose equal within 1e-9 (t_us exactly).
::testing::AssertionResult same_trajectory(const std::vector<Pose>& expected, const std::vector<Pose>& actual);

}  // namespace pdr::test
