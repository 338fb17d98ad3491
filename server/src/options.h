// Every pdr-server option, declared once: its name, metavar and help text, and how it reads and
// shows its ServerConfig field. The one table drives the flags, the environment (PDR_NAME), the
// config file (name = value), --help and the configuration table of docs/deployment.md
// (--print-options-markdown). Defaults are ServerConfig's own initializers, shown through the
// table (show(ServerConfig{})), so they are written down in one place only.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "pdr/server/config.h"

namespace pdr::server {

struct OptionSpec {
  std::string_view name;     ///< flag without "--"; env PDR_ + upper snake case; config-file key
  std::string_view metavar;  ///< the value's placeholder in --help ("N", "S", "ADDR:PORT"); "": a
                             ///< switch (`--name` alone means true; env and file say true|false)
  std::string_view help;     ///< what it does; the default is appended from ServerConfig{}
  void (*set)(ServerConfig& config, const std::string& value);  ///< parses; throws ConfigError
  std::string (*show)(const ServerConfig& config);  ///< the field as text set() accepts
};

/// The table, in --help order.
std::span<const OptionSpec> server_options();
/// The option called `name` ('_' read as '-'), or null.
const OptionSpec* find_option(std::string_view name);
/// PDR_ and the name in upper snake case (max-sessions -> PDR_MAX_SESSIONS).
std::string env_name(std::string_view option);

}  // namespace pdr::server
