#pragma once
// A small SVG 1.1 writer: the handful of elements plan figures need, with every text escaped and
// every number written to 0.01 px. Our own (a few dozen lines) rather than a library: Debian has no
// C++ SVG-writing package that is not a whole graphics stack (cairo, Qt), and figures are only lines,
// circles, polygons and text.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace armplan::plot {

// Extra attributes of an element, e.g. {{"data-series", "end_effector"}}; values are escaped.
using Attributes = std::vector<std::pair<std::string, std::string>>;

class Svg {
 public:
  Svg(double width_px, double height_px);

  void line(double x1, double y1, double x2, double y2, const std::string& style, const Attributes& extra = {});
  void polyline(const std::vector<Eigen::Vector2d>& points_px, const std::string& style, const Attributes& extra = {});
  void polygon(const std::vector<Eigen::Vector2d>& points_px, const std::string& style, const Attributes& extra = {});
  void circle(double cx, double cy, double r, const std::string& style, const Attributes& extra = {});
  void rect(double x, double y, double w, double h, const std::string& style, const Attributes& extra = {});
  // anchor: "start", "middle" or "end"; rotate_deg about (x, y).
  void text(double x, double y, const std::string& content, double size_px, const std::string& anchor = "start",
            double rotate_deg = 0.0, const std::string& style = "");
  void begin_group(const Attributes& attributes);
  void end_group();

  std::string str() const;  // the whole document, XML declaration first

 private:
  std::string body_;
  double width_, height_;
  int open_groups_ = 0;
};

std::string escape_xml(const std::string& text);
std::string number(double v);  // fixed, 2 decimals, no "-0.00"

}  // namespace armplan::plot
