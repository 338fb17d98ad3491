#include "phyphox_table.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>

#include "pdr/proto/recording_csv.h"

namespace pdr::proto::phyphox::detail {

namespace {

struct Dialect {
  char separator = ',';
  bool decimal_comma = false;
};

[[noreturn]] void fail(const std::string& source, std::size_t line_number, const std::string& what) {
  throw RecordingError(source + ": line " + std::to_string(line_number) + ": " + what);
}

std::string_view next_line(std::string_view& rest) {
  const std::size_t newline = rest.find('\n');
  std::string_view line = rest.substr(0, newline);
  rest = newline == std::string_view::npos ? std::string_view{} : rest.substr(newline + 1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// The header is quoted text: the first separator outside quotes tells the dialect.
Dialect dialect_of(std::string_view header) {
  bool quoted = false;
  for (const char c : header) {
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    if (c == '\t') return {'\t', true};  // a comma in a number is then a decimal comma
    if (c == ';') return {';', true};
    if (c == ',') return {',', false};
  }
  return {',', false};
}

std::vector<std::string_view> split(std::string_view line, char separator) {
  std::vector<std::string_view> fields;
  std::size_t begin = 0;
  bool quoted = false;
  for (std::size_t i = 0; i <= line.size(); ++i) {
    if (i < line.size() && line[i] == '"') quoted = !quoted;
    if (i == line.size() || (!quoted && line[i] == separator)) {
      fields.push_back(line.substr(begin, i - begin));
      begin = i + 1;
    }
  }
  return fields;
}

std::string unquote(std::string_view field) {
  field = trim(field);
  if (field.size() >= 2 && field.front() == '"' && field.back() == '"') {
    field = field.substr(1, field.size() - 2);
  }
  return std::string(trim(field));
}

double parse_value(std::string_view field, const Dialect& dialect, const std::string& source,
                   std::size_t line_number) {
  const std::string text = unquote(field);
  if (text.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::string number = text;
  if (dialect.decimal_comma) std::replace(number.begin(), number.end(), ',', '.');
  const char* first = number.data() + (number.size() > 1 && number.front() == '+' ? 1 : 0);
  const char* last = number.data() + number.size();
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc{} || ptr != last || !std::isfinite(value)) {
    fail(source, line_number, "not a number: \"" + text + "\"");
  }
  return value;
}

}  // namespace

int Table::find(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const std::string& column = columns[i];
    const bool same = column.size() == name.size() &&
                      std::equal(column.begin(), column.end(), name.begin(), [](char a, char b) {
                        return std::tolower(static_cast<unsigned char>(a)) ==
                               std::tolower(static_cast<unsigned char>(b));
                      });
    if (same) return static_cast<int>(i);
  }
  return -1;
}

Table parse_table(std::string_view text, const std::string& source) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
  std::string_view rest = text;
  const std::string_view header = next_line(rest);
  if (trim(header).empty()) fail(source, 1, "empty table: expected a header like \"Time (s)\",...");
  const Dialect dialect = dialect_of(header);
  Table table;
  for (const std::string_view field : split(header, dialect.separator)) {
    table.columns.push_back(unquote(field));
  }
  std::size_t line_number = 1;
  while (!rest.empty()) {
    const std::string_view line = next_line(rest);
    ++line_number;
    if (trim(line).empty()) continue;
    const std::vector<std::string_view> fields = split(line, dialect.separator);
    if (fields.size() != table.columns.size()) {
      fail(source, line_number, "wrong number of fields: " + std::to_string(fields.size()) +
                                    ", the header has " + std::to_string(table.columns.size()));
    }
    std::vector<double>& row = table.rows.emplace_back();
    row.reserve(fields.size());
    for (const std::string_view field : fields) {
      row.push_back(parse_value(field, dialect, source, line_number));
    }
  }
  return table;
}

}  // namespace pdr::proto::phyphox::detail
