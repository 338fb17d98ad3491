// Internal to pdr::server: Sensor Logger's HTTP push (POST /v1/sensor-logger) as a streaming
// session. The app posts a JSON batch every push period; messages may come out of order or
// twice, and nothing says when the app stops. Each (device, app sessionId) becomes one pdr
// session fed like a device connection: the Assembler orders readings across messages (its
// reorder window), builds samples, and they go to the Session as numbered frames. A feed
// silent for idle_timeout_s ends its session (closed).
//
// What a 200 means: the message was decoded and taken. Samples inside the reorder window are
// held in memory until the window passes (so a kill -9 loses at most that window); the app
// does not retry a failed push, so a refused message (4xx/5xx) is simply not taken.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server_context.h"
#include "pdr/proto/stream_messages.h"
#include "rest/rest_api.h"

namespace pdr::server {

class PushFeed;

/// Query options of a push URL (`?token=T&placement=handheld&step_scale=1.05&device_id=ID`).
struct PushOptions {
  std::optional<std::string> device_id;  ///< default: "sensor-logger-" + the app's deviceId
  proto::Placement placement = proto::Placement::handheld;
  std::optional<double> step_scale;
  std::optional<double> output_rate_hz;
};

class PushRegistry {
 public:
  explicit PushRegistry(ServerContext& context) : context_(context) {}
  ~PushRegistry();
  PushRegistry(const PushRegistry&) = delete;
  PushRegistry& operator=(const PushRegistry&) = delete;

  /// One push body, on a REST pool thread. Returns the JSON answer; throws ApiError.
  RestResponse handle(const Principal& principal, const PushOptions& options, std::string_view body);
  /// Server shutdown: idle timers stop; the sessions are closed by the server.
  void shutdown();
  /// Called by a feed whose session ended.
  void erase(const std::string& key, const PushFeed* feed);

 private:
  ServerContext& context_;
  std::mutex mutex_;
  std::unordered_map<std::string, std::shared_ptr<PushFeed>> feeds_;
};

/// POST /v1/sensor-logger: options from the query, token from it or the Authorization header.
RestResponse post_sensor_logger(const RestCall& call);

}  // namespace pdr::server
