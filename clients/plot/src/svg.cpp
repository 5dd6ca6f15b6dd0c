#include "armplan/plot/svg.hpp"

#include <cmath>
#include <cstdio>

namespace armplan::plot {

std::string escape_xml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        // Control characters are not allowed in XML 1.0 text.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\n' || c == '\t') out += c;
    }
  }
  return out;
}

std::string number(double v) {
  if (!std::isfinite(v)) return "0";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  std::string s = buf;
  if (s == "-0.00") s = "0.00";
  return s;
}

namespace {

std::string attributes_text(const Attributes& extra) {
  std::string out;
  for (const auto& [key, value] : extra) out += " " + key + "=\"" + escape_xml(value) + "\"";
  return out;
}

std::string points_text(const std::vector<Eigen::Vector2d>& points) {
  std::string out;
  for (const Eigen::Vector2d& p : points) {
    if (!out.empty()) out += ' ';
    out += number(p.x()) + "," + number(p.y());
  }
  return out;
}

}  // namespace

Svg::Svg(double width_px, double height_px) : width_(width_px), height_(height_px) {}

void Svg::line(double x1, double y1, double x2, double y2, const std::string& style, const Attributes& extra) {
  body_ += "<line x1=\"" + number(x1) + "\" y1=\"" + number(y1) + "\" x2=\"" + number(x2) + "\" y2=\"" + number(y2) +
           "\" style=\"" + escape_xml(style) + "\"" + attributes_text(extra) + "/>\n";
}

void Svg::polyline(const std::vector<Eigen::Vector2d>& points_px, const std::string& style, const Attributes& extra) {
  body_ += "<polyline points=\"" + points_text(points_px) + "\" style=\"fill:none;" + escape_xml(style) + "\"" +
           attributes_text(extra) + "/>\n";
}

void Svg::polygon(const std::vector<Eigen::Vector2d>& points_px, const std::string& style, const Attributes& extra) {
  body_ += "<polygon points=\"" + points_text(points_px) + "\" style=\"" + escape_xml(style) + "\"" +
           attributes_text(extra) + "/>\n";
}

void Svg::circle(double cx, double cy, double r, const std::string& style, const Attributes& extra) {
  body_ += "<circle cx=\"" + number(cx) + "\" cy=\"" + number(cy) + "\" r=\"" + number(r) + "\" style=\"" +
           escape_xml(style) + "\"" + attributes_text(extra) + "/>\n";
}

void Svg::rect(double x, double y, double w, double h, const std::string& style, const Attributes& extra) {
  body_ += "<rect x=\"" + number(x) + "\" y=\"" + number(y) + "\" width=\"" + number(w) + "\" height=\"" + number(h) +
           "\" style=\"" + escape_xml(style) + "\"" + attributes_text(extra) + "/>\n";
}

void Svg::text(double x, double y, const std::string& content, double size_px, const std::string& anchor,
               double rotate_deg, const std::string& style) {
  body_ += "<text x=\"" + number(x) + "\" y=\"" + number(y) + "\" font-size=\"" + number(size_px) +
           "\" text-anchor=\"" + escape_xml(anchor) + "\"";
  if (rotate_deg != 0.0) body_ += " transform=\"rotate(" + number(rotate_deg) + " " + number(x) + " " + number(y) + ")\"";
  if (!style.empty()) body_ += " style=\"" + escape_xml(style) + "\"";
  body_ += ">" + escape_xml(content) + "</text>\n";
}

void Svg::begin_group(const Attributes& attributes) {
  body_ += "<g" + attributes_text(attributes) + ">\n";
  ++open_groups_;
}

void Svg::end_group() {
  if (open_groups_ == 0) return;
  body_ += "</g>\n";
  --open_groups_;
}

std::string Svg::str() const {
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
                    number(width_) + "\" height=\"" + number(height_) + "\" viewBox=\"0 0 " + number(width_) + " " +
                    number(height_) + "\" font-family=\"DejaVu Sans, Arial, sans-serif\">\n<rect x=\"0\" y=\"0\" width=\"" +
                    number(width_) + "\" height=\"" + number(height_) + "\" style=\"fill:#ffffff\"/>\n" + body_;
  for (int i = 0; i < open_groups_; ++i) out += "</g>\n";
  return out + "</svg>\n";
}

}  // namespace armplan::plot
