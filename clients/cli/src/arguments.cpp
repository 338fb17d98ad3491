#include "pdr/cli/arguments.h"

#include <charconv>
#include <cmath>

namespace pdr::cli {

void bad_value(std::string_view name, std::string_view expected, std::string_view value) {
  throw UsageError(std::string(name) + ": expected " + std::string(expected) + ", got '" +
                   std::string(value) + "'");
}

std::optional<double> parse_finite(std::string_view text) {
  double number = 0.0;
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), last, number);
  if (ec != std::errc{} || ptr != last || !std::isfinite(number)) return std::nullopt;
  return number;
}

std::optional<std::uint32_t> parse_uint32(std::string_view text) {
  std::uint32_t count = 0;
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), last, count);
  if (ec != std::errc{} || ptr != last) return std::nullopt;
  return count;
}

double parse_number(std::string_view name, std::string_view value, double min_value) {
  const std::optional<double> number = parse_finite(value);
  if (!number || *number < min_value) {
    bad_value(name, "a number >= " + std::to_string(min_value), value);
  }
  return *number;
}

void set_recording_path(std::string& input_path, const std::string& path) {
  if (!input_path.empty()) {
    throw UsageError("expected one recording, got '" + input_path + "' and '" + path + "'");
  }
  input_path = path;
}

void scan_arguments(const std::vector<std::string>& args, const ArgumentHandlers& handlers) {
  bool only_files = false;  // after "--" everything is a file name
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    if (only_files || arg.size() < 2 || arg.front() != '-') {
      handlers.operand(args[i]);
    } else if (arg == "--") {
      only_files = true;
    } else if (!handlers.flag(arg)) {
      const std::size_t equals = arg.find('=');
      const std::string_view name = arg.substr(0, equals);
      if (!handlers.takes_value(name)) {
        throw UsageError("unknown option '" + std::string(arg) + "'");
      }
      if (equals == std::string_view::npos && i + 1 >= args.size()) {
        throw UsageError(std::string(name) + ": missing value");
      }
      handlers.option(name, equals == std::string_view::npos ? std::string_view(args[++i])
                                                             : arg.substr(equals + 1));
    }
  }
}

}  // namespace pdr::cli
