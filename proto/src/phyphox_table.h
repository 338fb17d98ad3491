// One phyphox CSV table (internal to pdr::proto): a quoted header, then rows of numbers, in any
// of the app's three dialects (comma / tab / semicolon separator; the semicolon one writes a
// decimal comma). Empty fields are NaN (phyphox leaves a sensor's cells empty where a row has
// no reading of it).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace pdr::proto::phyphox::detail {

struct Table {
  std::vector<std::string> columns;        ///< header names, quotes removed, trimmed
  std::vector<std::vector<double>> rows;   ///< one value per column, NaN where empty
  /// Index of the column whose name equals `name` ignoring case, or -1.
  int find(std::string_view name) const;
};

/// Parses `text`; `source` names it in error messages (RecordingError: file, line, what).
Table parse_table(std::string_view text, const std::string& source);

}  // namespace pdr::proto::phyphox::detail
