// Command-line reading shared by the pdr client tools: the usage error they exit 2 with,
// numbers parsed from the whole text or not at all, and the argument scan of the tools that
// take options and one recording (`--opt VALUE`, `--opt=VALUE`, `--` before file names).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace pdr::cli {

/// Bad command line: the message says which option and what was expected.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws UsageError "NAME: expected EXPECTED, got 'VALUE'".
[[noreturn]] void bad_value(std::string_view name, std::string_view expected,
                            std::string_view value);

/// The whole of `text` as a finite number (std::from_chars: no spaces, no '+'); else nothing.
std::optional<double> parse_finite(std::string_view text);

/// The whole of `text` as an unsigned 32-bit integer; else nothing.
std::optional<std::uint32_t> parse_uint32(std::string_view text);

/// The value of option `name` as a finite number >= min_value; else throws UsageError
/// "NAME: expected a number >= MIN, got 'VALUE'" (MIN as std::to_string writes it).
double parse_number(std::string_view name, std::string_view value, double min_value);

/// Sets `input_path` to `path`; throws UsageError when a recording was already given.
void set_recording_path(std::string& input_path, const std::string& path);

/// What scan_arguments calls for each kind of argument.
struct ArgumentHandlers {
  /// True for the options that take a value (`--name VALUE` or `--name=VALUE`).
  std::function<bool(std::string_view name)> takes_value;
  /// Handles a value-less option such as --help; false when `arg` is not one.
  std::function<bool(std::string_view arg)> flag;
  std::function<void(std::string_view name, std::string_view value)> option;
  /// A file name: an argument not starting with '-', "-" itself, or anything after "--".
  std::function<void(const std::string& operand)> operand;
};

/// Walks the arguments after the program name. Throws UsageError "unknown option 'ARG'" for
/// an option neither handler knows, "NAME: missing value" when the last option lacks its
/// value; the handlers' own UsageErrors pass through.
void scan_arguments(const std::vector<std::string>& args, const ArgumentHandlers& handlers);

}  // namespace pdr::cli
