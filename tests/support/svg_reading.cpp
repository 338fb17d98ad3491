#include "svg_reading.h"

#include <algorithm>
#include <regex>
#include <sstream>

namespace pdr::test {

void Extent::add(double x, double y) {
  min_x = std::min(min_x, x);
  max_x = std::max(max_x, x);
  min_y = std::min(min_y, y);
  max_y = std::max(max_y, y);
}

std::string polyline_points(const std::string& svg, const std::string& label) {
  const std::size_t at = svg.find("data-label=\"" + label + "\"");
  if (at == std::string::npos) return {};
  const std::size_t start = svg.find(" points=\"", at);
  if (start == std::string::npos) return {};
  const std::size_t end = svg.find('"', start + 9);
  return svg.substr(start + 9, end - start - 9);
}

std::vector<std::string> all_polyline_points(const std::string& svg) {
  std::vector<std::string> lists;
  for (std::size_t at = svg.find("<polyline"); at != std::string::npos; at = svg.find("<polyline", at + 1)) {
    const std::size_t start = svg.find(" points=\"", at) + 9;
    lists.push_back(svg.substr(start, svg.find('"', start) - start));
  }
  return lists;
}

std::vector<PointPx> parse_points(const std::string& points) {
  std::vector<PointPx> parsed;
  std::istringstream in(points);
  std::string pair;
  while (in >> pair) {
    const std::size_t comma = pair.find(',');
    parsed.push_back({std::stod(pair.substr(0, comma)), std::stod(pair.substr(comma + 1))});
  }
  return parsed;
}

Extent points_extent_px(const std::string& points) {
  Extent e;
  for (const PointPx& p : parse_points(points)) e.add(p.x_px, p.y_px);
  return e;
}

std::optional<double> scale_bar_px_per_m(const std::string& svg) {
  std::smatch m;
  const std::regex bar(R"re(class="scale-bar" data-length-m="([^"]+)" x1="([^"]+)" y1="[^"]+" x2="([^"]+)")re");
  if (!std::regex_search(svg, m, bar)) return std::nullopt;
  return (std::stod(m[3]) - std::stod(m[2])) / std::stod(m[1]);
}

}  // namespace pdr::test
