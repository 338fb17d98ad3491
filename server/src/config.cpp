#include "pdr/server/config.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "options.h"

namespace pdr::server {

namespace {

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return std::string(text.substr(first, last - first + 1));
}

void apply(ServerConfig& config, const OptionSpec& option, const std::string& value,
           const std::string& source) {
  try {
    option.set(config, value);
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
}

struct FlagValue {
  const OptionSpec* option;
  std::string value;
  std::string flag;
};

// Splits the command line into (option, value) pairs without applying them yet.
std::vector<FlagValue> parse_flags(const std::vector<std::string>& args, ServerConfig& config) {
  std::vector<FlagValue> flags;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h" || arg == "--help") {
      config.help = true;
      continue;
    }
    if (arg == "--print-options-markdown") {
      config.print_options_markdown = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0) throw ConfigError("unexpected argument \"" + arg + "\"");
    const auto equals = arg.find('=');
    const std::string name = arg.substr(2, equals == std::string::npos ? std::string::npos : equals - 2);
    const OptionSpec* option = find_option(name);
    if (option == nullptr) throw ConfigError("unknown option --" + name);
    if (equals != std::string::npos) {
      flags.push_back({option, arg.substr(equals + 1), "--" + name});
    } else if (option->metavar.empty()) {
      flags.push_back({option, "true", "--" + name});  // a switch: present means on
    } else if (i + 1 < args.size()) {
      flags.push_back({option, args[++i], "--" + name});
    } else {
      throw ConfigError("option --" + name + " needs a value");
    }
  }
  return flags;
}

void apply_environment(ServerConfig& config, const EnvLookup& env) {
  for (const OptionSpec& option : server_options()) {
    if (option.name == "config") continue;  // PDR_CONFIG: read first, by load_config
    const std::string name = env_name(option.name);
    if (const std::optional<std::string> value = env(name)) apply(config, option, *value, name);
  }
}

}  // namespace

void apply_config_text(ServerConfig& config, std::string_view text, const std::string& source_name) {
  std::istringstream lines{std::string(text)};
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    const std::string content = trim(line.substr(0, line.find('#')));
    if (content.empty()) continue;
    const std::string where = source_name + ":" + std::to_string(number);
    const auto equals = content.find('=');
    if (equals == std::string::npos) throw ConfigError(where + ": expected key = value");
    const std::string key = trim(content.substr(0, equals));
    const OptionSpec* option = find_option(key);
    if (option == nullptr || option->name == "config") {
      throw ConfigError(where + ": unknown key \"" + key + "\"");
    }
    apply(config, *option, trim(content.substr(equals + 1)), where);
  }
}

ServerConfig load_config(const std::vector<std::string>& args, const EnvLookup& env,
                         const FileReader& read_file) {
  ServerConfig config;
  const std::vector<FlagValue> flags = parse_flags(args, config);
  // The config file is found first (flag, then environment), so that it can be overridden.
  std::string config_file;
  if (const std::optional<std::string> from_env = env("PDR_CONFIG")) config_file = *from_env;
  for (const FlagValue& flag : flags) {
    if (flag.option->name == "config") config_file = flag.value;
  }
  if (!config_file.empty()) apply_config_text(config, read_file(config_file), config_file);
  apply_environment(config, env);
  for (const FlagValue& flag : flags) apply(config, *flag.option, flag.value, flag.flag);
  config.config_file = config_file;
  // An open server must not be reachable from the network, whichever source asked for it.
  if (config.no_auth && !is_loopback_address(config.listen_address)) {
    throw ConfigError("--no-auth admits anyone without a token: it is refused with --listen " +
                      config.listen_address + ", which is not a loopback address (use 127.0.0.1 or ::1)");
  }
  return config;
}

bool is_loopback_address(std::string_view address) {
  // 127.0.0.0/8 and ::1 (also written out in full); a host name is not resolved here.
  if (address == "::1" || address == "0:0:0:0:0:0:0:1" || address == "localhost") return true;
  if (address.rfind("127.", 0) != 0) return false;
  return address.find_first_not_of("0123456789.") == std::string_view::npos;
}

EnvLookup process_environment() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* value = std::getenv(name.c_str());  // read at start, before threads exist
    if (value == nullptr) return std::nullopt;
    return std::string(value);
  };
}

FileReader filesystem_reader() {
  return [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ConfigError("cannot read config file " + path);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  };
}

bool token_accepted(const ServerConfig& config, std::string_view token) {
  const std::string_view expected = config.token;
  if (expected.empty()) return false;  // no --token: only stored tokens (or --no-auth) admit
  // No early exit: the time taken does not reveal how long a matching prefix is.
  unsigned difference = token.size() == expected.size() ? 0u : 1u;
  for (std::size_t i = 0; i < token.size(); ++i) {
    difference |= static_cast<unsigned char>(token[i]) ^
                  static_cast<unsigned char>(expected[i % expected.size()]);
  }
  return difference == 0;
}

namespace {

constexpr std::size_t kHelpColumn = 30;  // where the help text starts in --help
constexpr std::size_t kHelpWidth = 96;   // --help lines end before this column

// The default as --help and the docs show it: ServerConfig{}'s value, "none" when empty.
std::string default_text(const OptionSpec& option) {
  const std::string value = option.show(ServerConfig{});
  return value.empty() ? "none" : value;
}

// Appends `words` at `column`, wrapped before kHelpWidth; continuation lines start at column.
void append_wrapped(std::string& out, std::string_view words, std::size_t column) {
  std::size_t line_length = column;
  std::size_t start = 0;
  while (start < words.size()) {
    std::size_t end = words.find(' ', start);
    if (end == std::string_view::npos) end = words.size();
    const std::string_view word = words.substr(start, end - start);
    if (line_length > column && line_length + 1 + word.size() > kHelpWidth) {
      out += '\n' + std::string(column, ' ');
      line_length = column;
    } else if (line_length > column) {
      out += ' ';
      ++line_length;
    }
    out += word;
    line_length += word.size();
    start = end + 1;
  }
  out += '\n';
}

// A markdown table cell: '|' would end the cell.
std::string cell(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

std::string server_usage() {
  std::string out = R"(Usage: pdr-server [OPTIONS]
       pdr-server token create --scope ingest|read|admin [--device ID] [--label TEXT] --data-dir DIR
       pdr-server token list --data-dir DIR
       pdr-server token revoke ID --data-dir DIR
Streaming pedestrian-dead-reckoning server (protocol: docs/protocol.md).

Every option can also be set by an environment variable (PDR_ and the option in upper snake
case, e.g. PDR_MAX_SESSIONS) or a config file line (max-sessions = 100).
Precedence: flag > environment > config file > default.

)";
  for (const OptionSpec& option : server_options()) {
    std::string flag = "  --" + std::string(option.name) + (option.metavar.empty() ? "" : " ") +
                       std::string(option.metavar);
    flag.resize(std::max(flag.size() + 1, kHelpColumn), ' ');
    out += flag;
    append_wrapped(out, std::string(option.help) + " (default " + default_text(option) + ")", kHelpColumn);
  }
  out += "  --print-options-markdown    the options as the table of docs/deployment.md\n";
  out += "  -h, --help                  this text\n";
  return out;
}

std::string options_markdown() {
  std::string out = "| Option | Environment | Default | Meaning |\n|---|---|---|---|\n";
  for (const OptionSpec& option : server_options()) {
    out += "| `--" + std::string(option.name) + (option.metavar.empty() ? "" : " ") + cell(option.metavar) +
           "` | `" + env_name(option.name) +
           "` | `" + cell(default_text(option)) + "` | " + cell(option.help) + " |\n";
  }
  return out;
}

}  // namespace pdr::server
