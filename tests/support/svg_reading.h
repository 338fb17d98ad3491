// Reading pdr::plot SVGs back in tests, as a person reads the picture: polylines' points in
// pixels, the scale bar's pixels per metre. Plain text search for the points lists: std::regex
// recurses per character and overflows the stack on a long points list.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace pdr::test {

/// Bounding box of points, in whatever unit they were added in.
struct Extent {
  double min_x = std::numeric_limits<double>::infinity();
  double max_x = -std::numeric_limits<double>::infinity();
  double min_y = std::numeric_limits<double>::infinity();
  double max_y = -std::numeric_limits<double>::infinity();
  void add(double x, double y);
  double width() const { return max_x - min_x; }
  double height() const { return max_y - min_y; }
};

struct PointPx {
  double x_px = 0.0;
  double y_px = 0.0;  ///< SVG y: down
};

/// The points="..." of the polyline whose data-label is `label`; empty when there is none.
std::string polyline_points(const std::string& svg, const std::string& label);

/// The points="..." of every polyline, in document order.
std::vector<std::string> all_polyline_points(const std::string& svg);

/// "x,y x,y ..." as points.
std::vector<PointPx> parse_points(const std::string& points);

/// Pixel extent of a points list.
Extent points_extent_px(const std::string& points);

/// Pixels per metre as the scale bar shows it: its drawn length over its label in metres;
/// nothing when the SVG has no scale bar.
std::optional<double> scale_bar_px_per_m(const std::string& svg);

}  // namespace pdr::test
