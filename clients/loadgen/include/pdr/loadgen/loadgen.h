// pdr-loadgen: N simulated foot-mounted devices streaming to pdr-server (protocol v1), paced in
// real time, all on one or two threads of asynchronous I/O (no thread per connection).
//   pdr-loadgen [OPTIONS]
// Prints, as `key=value` lines on `out`: samples/s sent and accepted, acks, unacknowledged
// samples at the end, errors by code, and frame-to-pose and frame-to-ack latency percentiles.
#pragma once

#include <cstdint>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "pdr/cli/arguments.h"

namespace pdr::loadgen {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;  ///< could not run, or sessions failed (see the report)
inline constexpr int kExitUsage = 2;

enum class Encoding { json, binary };

struct LoadOptions {
  std::string server_url = "ws://127.0.0.1:8080";  ///< --server
  std::string token;                 ///< --token, else $PDR_TOKEN
  std::uint32_t sessions = 100;      ///< --sessions N devices
  double rate_hz = 100.0;            ///< --rate-hz samples per second per device
  std::uint32_t batch = 10;          ///< --batch samples per frame
  double duration_s = 30.0;          ///< --duration-s of streaming once a device is open, s
  Encoding encoding = Encoding::binary;  ///< --encoding json|binary
  bool compact = false;              ///< --compact: binary float32 records (32 B, not 56 B)
  bool idle = false;                 ///< --idle: hello only, no frames (memory per idle session)
  std::uint32_t threads = 1;         ///< --threads running the I/O
  double ramp_s = -1.0;              ///< --ramp-s to open all sessions; < 0: sessions / 1000
  double drain_s = 15.0;             ///< --drain-s to wait for the last acks, s
  double output_rate_hz = -1.0;      ///< --output-rate-hz asked in the hello; < 0: server's
  /// --ack-interval-ms asked in the hello (cumulative acks at most this often); < 0: not asked
  std::int64_t ack_interval_ms = -1;
  bool help = false;
};

/// Bad command line: the message says which option and what was expected.
using UsageError = cli::UsageError;

LoadOptions parse_load_options(const std::vector<std::string>& args, const char* env_token);
std::string_view usage();

/// Runs the load; returns kExitOk when every session streamed, was fully acknowledged and
/// ended without error. Never throws.
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
        const char* env_token = nullptr);

}  // namespace pdr::loadgen
