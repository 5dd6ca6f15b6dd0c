#include "armplan/plot/figures.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "armplan/plot/svg.hpp"
#include "armplan/solver/collision.hpp"
#include "armplan/solver/kinematics.hpp"

namespace armplan::plot {
namespace {

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
std::string colour(size_t i) { return kPalette[i % (sizeof kPalette / sizeof *kPalette)]; }

// Data values in attributes, to the last bit (a reader maps pixels back with them).
std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

constexpr double kFontPx = 12.0;
constexpr double kTitlePx = 14.0;

// Data range [lo, hi] of a set of values, widened so that a constant series still has a height.
struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  Range padded(double fraction = 0.05) const {
    if (!(lo <= hi)) return {0.0, 1.0};
    const double span = hi - lo;
    // A span of a few ulps (a constant series, rounded) is widened like a constant one.
    const double pad = span > 1e-9 * std::max(1.0, std::abs(lo)) ? fraction * span : std::max(0.5, 0.1 * std::abs(lo));
    return {lo - pad, hi + pad};
  }
};

// A panel: a data rectangle mapped to pixels, y up.
struct Panel {
  double left, top, width, height;
  Range x, y;
  Eigen::Vector2d px(double u, double v) const {
    return {left + (u - x.lo) / (x.hi - x.lo) * width, top + height - (v - y.lo) / (y.hi - y.lo) * height};
  }
  double scale_x() const { return width / (x.hi - x.lo); }
  Attributes data(const std::string& name) const {
    return {{"class", "panel"},    {"data-panel", name},      {"data-x-min", exact(x.lo)}, {"data-x-max", exact(x.hi)},
            {"data-y-min", exact(y.lo)}, {"data-y-max", exact(y.hi)},
            {"data-left", number(left)},  {"data-top", number(top)},    {"data-width", number(width)},
            {"data-height", number(height)}};
  }
};

// Tick positions at 1, 2 or 5 times a power of ten, about `count` of them.
std::vector<double> ticks(const Range& r, int count) {
  const double raw = (r.hi - r.lo) / count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (const double m : {1.0, 2.0, 5.0, 10.0})
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  std::vector<double> out;
  if (!(step > 0.0) || !std::isfinite(step)) return out;
  const double first = std::ceil(r.lo / step);
  // Indexed, and at most a few dozen: a step below the values' resolution cannot loop forever.
  for (int i = 0; i < 50; ++i) {
    const double t = (first + i) * step;
    if (t > r.hi + 1e-9 * step) break;
    out.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return out;
}

std::string tick_label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Frame, grid, ticks and labels; then the caller draws inside and ends the group.
void begin_panel(Svg& svg, const Panel& p, const std::string& name, const std::string& title, const std::string& x_label,
                 const std::string& y_label) {
  svg.begin_group(p.data(name));
  svg.rect(p.left, p.top, p.width, p.height, "fill:#fafafa;stroke:#444444;stroke-width:1");
  for (const double t : ticks(p.x, 6)) {
    const double x = p.px(t, p.y.lo).x();
    svg.line(x, p.top, x, p.top + p.height, "stroke:#e0e0e0;stroke-width:1");
    svg.line(x, p.top + p.height, x, p.top + p.height + 4, "stroke:#444444;stroke-width:1");
    svg.text(x, p.top + p.height + 16, tick_label(t), kFontPx, "middle");
  }
  for (const double t : ticks(p.y, 5)) {
    const double y = p.px(p.x.lo, t).y();
    svg.line(p.left, y, p.left + p.width, y, "stroke:#e0e0e0;stroke-width:1");
    svg.line(p.left - 4, y, p.left, y, "stroke:#444444;stroke-width:1");
    svg.text(p.left - 7, y + 4, tick_label(t), kFontPx, "end");
  }
  svg.text(p.left + p.width / 2, p.top - 8, title, kTitlePx, "middle", 0.0, "font-weight:bold");
  svg.text(p.left + p.width / 2, p.top + p.height + 34, x_label, kFontPx, "middle");
  svg.text(p.left - 46, p.top + p.height / 2, y_label, kFontPx, "middle", -90.0);
}

void legend(Svg& svg, const Panel& p, const std::vector<PlottedPlan>& plans, const std::vector<size_t>& shown,
            const std::vector<std::string>& extra = {}) {
  // Sized to its longest line (about 0.55 em a character), in the panel's top right corner, on white.
  size_t longest = 0;
  for (const size_t i : shown) longest = std::max(longest, plans[i].label.size() + 5);
  for (const std::string& e : extra) longest = std::max(longest, e.size());
  const double width = 12.0 + 0.55 * kFontPx * static_cast<double>(longest);
  const double left = p.left + p.width - width - 6.0;
  const double height = 16.0 * static_cast<double>(shown.size() + extra.size()) + 6.0;
  svg.rect(left - 4, p.top + 4, width + 6, height, "fill:#ffffff;fill-opacity:0.85;stroke:#bdbdbd;stroke-width:0.5");
  double y = p.top + 18;
  for (const size_t i : shown) {
    svg.line(left, y - 4, left + 22, y - 4, "stroke:" + colour(i) + ";stroke-width:2.5");
    svg.text(left + 28, y, plans[i].label, kFontPx);
    y += 16;
  }
  for (const std::string& e : extra) {
    svg.text(left, y, e, kFontPx);
    y += 16;
  }
}

Attributes series(const std::string& kind, const std::string& plan, const std::string& panel = "") {
  Attributes a = {{"class", "series"}, {"data-series", kind}, {"data-plan", plan}};
  if (!panel.empty()) a.push_back({"data-panel", panel});
  return a;
}

double time_of(const PlanResult& r, int k) { return k * r.dt_s; }

JointVector as_q(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// ----------------------------------------------------------------------------------------------
// The path among the obstacles, in three projections.

struct View {
  const char* name;
  int u, v, depth;  // coordinate indices
  const char* u_label;
  const char* v_label;
};
constexpr View kViews[] = {{"xy", 0, 1, 2, "x (m)", "y (m)"}, {"xz", 0, 2, 1, "x (m)", "z (m)"}, {"yz", 1, 2, 0, "y (m)", "z (m)"}};

std::vector<int> drawn_poses(int steps) {
  std::vector<int> k;
  for (int i = 0; i <= 4; ++i) k.push_back(steps * i / 4);
  k.erase(std::unique(k.begin(), k.end()), k.end());
  return k;
}

std::vector<Eigen::Vector3d> box_corners(const Obstacle& o) {
  std::vector<Eigen::Vector3d> out;
  const Eigen::Matrix3d r = o.orientation.toRotationMatrix();
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
    out.push_back(o.center_m + r * s.cwiseProduct(o.size_m));
  }
  return out;
}

// Convex hull (Andrew's monotone chain), counter-clockwise.
std::vector<Eigen::Vector2d> hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (p.size() < 3) return p;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// The panel's rectangle cut to the half-plane a . (w - c) <= 0 (Sutherland-Hodgman on its corners).
std::vector<Eigen::Vector2d> clip_to_half_plane(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& a,
                                                const Eigen::Vector2d& c) {
  std::vector<Eigen::Vector2d> out;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& p = poly[i];
    const Eigen::Vector2d& q = poly[(i + 1) % poly.size()];
    const double fp = a.dot(p - c), fq = a.dot(q - c);
    if (fp <= 0) out.push_back(p);
    if ((fp < 0) != (fq < 0) && fp != fq) out.push_back(p + (q - p) * (fp / (fp - fq)));
  }
  return out;
}

Figure path_figure(const std::vector<PlottedPlan>& plans) {
  // Everything drawn, in 3D, to size the views alike.
  std::vector<Eigen::Vector3d> points;
  ChainPoses poses;
  double mean_depth[3] = {0, 0, 0};
  int count = 0;
  for (const PlottedPlan& p : plans) {
    for (const Eigen::Vector3d& e : p.result.end_effector_m) {
      points.push_back(e);
      for (int a = 0; a < 3; ++a) mean_depth[a] += e[a];
      ++count;
    }
    for (const int k : drawn_poses(p.result.steps)) {
      walk_chain_poses(p.setting.arm.chain, as_q(p.result.joints_rad[static_cast<size_t>(k)]), poses);
      points.insert(points.end(), poses.origin.begin(), poses.origin.end());
    }
    for (const Obstacle& o : p.setting.obstacles) {
      if (o.kind == Obstacle::Kind::sphere) {
        for (int a = 0; a < 3; ++a)
          for (const double s : {-1.0, 1.0}) points.push_back(o.center_m + s * o.radius_m * Eigen::Vector3d::Unit(a));
      } else if (o.kind == Obstacle::Kind::box) {
        for (const Eigen::Vector3d& c : box_corners(o)) points.push_back(c);
      }
    }
  }
  for (double& d : mean_depth) d = count > 0 ? d / count : 0.0;
  constexpr double kSide = 330.0, kGap = 95.0, kLeft = 70.0, kTop = 50.0;
  Svg svg(kLeft + 3 * kSide + 2 * kGap + 30, kTop + kSide + 80 + 16.0 * static_cast<double>(plans.size()));
  for (size_t vi = 0; vi < 3; ++vi) {
    const View& view = kViews[vi];
    Range u, v;
    for (const Eigen::Vector3d& p : points) u.add(p[view.u]), v.add(p[view.v]);
    u = u.padded(0.08), v = v.padded(0.08);
    // Equal scales on both axes: widen the narrower range about its middle.
    const double span = std::max(u.hi - u.lo, v.hi - v.lo);
    for (Range* r : {&u, &v}) {
      const double mid = 0.5 * (r->lo + r->hi);
      *r = {mid - span / 2, mid + span / 2};
    }
    const Panel panel{kLeft + static_cast<double>(vi) * (kSide + kGap), kTop, kSide, kSide, u, v};
    begin_panel(svg, panel, view.name, std::string("view ") + view.name, view.u_label, view.v_label);
    const auto project = [&](const Eigen::Vector3d& p) { return panel.px(p[view.u], p[view.v]); };
    const std::vector<Eigen::Vector2d> frame = {panel.px(u.lo, v.lo), panel.px(u.hi, v.lo), panel.px(u.hi, v.hi), panel.px(u.lo, v.hi)};
    // Obstacles of the first plan that has them (plans of one request share them).
    const auto with_obstacles = std::find_if(plans.begin(), plans.end(), [](const PlottedPlan& p) { return !p.setting.obstacles.empty(); });
    if (with_obstacles != plans.end()) {
      for (size_t oi = 0; oi < with_obstacles->setting.obstacles.size(); ++oi) {
        const Obstacle& o = with_obstacles->setting.obstacles[oi];
        const Attributes tag = {{"class", "obstacle"}, {"data-obstacle", std::to_string(oi)}};
        const std::string style = "fill:#9e9e9e;fill-opacity:0.45;stroke:#616161;stroke-width:1";
        if (o.kind == Obstacle::Kind::sphere) {
          const Eigen::Vector2d c = project(o.center_m);
          svg.circle(c.x(), c.y(), o.radius_m * panel.scale_x(), style, tag);
        } else if (o.kind == Obstacle::Kind::box) {
          std::vector<Eigen::Vector2d> corners;
          for (const Eigen::Vector3d& c : box_corners(o)) corners.push_back(project(c));
          svg.polygon(hull(corners), style, tag);
        } else {
          // The half-space where it crosses the views' mean depth: shaded, its boundary drawn.
          const Eigen::Vector2d n(o.normal[view.u], -o.normal[view.v]);  // pixel y runs down
          if (n.norm() < 1e-9) continue;
          Eigen::Vector3d on = o.center_m;
          on[view.depth] = mean_depth[view.depth];
          // Move the point along the normal onto the plane at that depth.
          const double off = o.normal.dot(on - o.center_m) / o.normal.head<3>().squaredNorm();
          const Eigen::Vector2d c = project(on - off * o.normal);
          const std::vector<Eigen::Vector2d> solid = clip_to_half_plane(frame, n, c);
          if (solid.size() >= 3) svg.polygon(solid, "fill:#8d6e63;fill-opacity:0.25;stroke:none", tag);
          const std::vector<Eigen::Vector2d> edge = clip_to_half_plane(clip_to_half_plane(frame, n, c), -n, c);
          if (edge.size() >= 2) svg.polyline(edge, "stroke:#6d4c41;stroke-width:1.5", tag);
        }
      }
    }
    for (size_t pi = 0; pi < plans.size(); ++pi) {
      const PlottedPlan& p = plans[pi];
      // The arm at a few poses: its frames' origins joined (the links), and its spheres at the start and the end.
      const std::vector<int> shown = drawn_poses(p.result.steps);
      for (size_t si = 0; si < shown.size(); ++si) {
        const int k = shown[si];
        walk_chain_poses(p.setting.arm.chain, as_q(p.result.joints_rad[static_cast<size_t>(k)]), poses);
        std::vector<Eigen::Vector2d> links;
        for (const Eigen::Vector3d& o : poses.origin) links.push_back(project(o));
        const double opacity = 0.25 + 0.6 * static_cast<double>(si) / static_cast<double>(std::max<size_t>(1, shown.size() - 1));
        svg.polyline(links, "stroke:" + colour(pi) + ";stroke-width:2;stroke-opacity:" + number(opacity),
                     {{"class", "arm"}, {"data-plan", p.label}, {"data-step", std::to_string(k)}});
        if (si + 1 == shown.size()) {
          for (const CollisionSphere& s : p.setting.arm.collision_spheres) {
            const Eigen::Vector2d c = project(point_position(poses, s.frame, s.center_m));
            svg.circle(c.x(), c.y(), s.radius_m * panel.scale_x(),
                       "fill:none;stroke:" + colour(pi) + ";stroke-width:0.7;stroke-opacity:" + number(opacity));
          }
        }
      }
      std::vector<Eigen::Vector2d> path;
      for (const Eigen::Vector3d& e : p.result.end_effector_m) path.push_back(project(e));
      svg.polyline(path, "stroke:" + colour(pi) + ";stroke-width:2.5", series("end_effector", p.label, view.name));
      if (!path.empty()) {
        svg.circle(path.front().x(), path.front().y(), 4, "fill:" + colour(pi), {{"class", "start"}});
        svg.circle(path.back().x(), path.back().y(), 4, "fill:#ffffff;stroke:" + colour(pi) + ";stroke-width:2", {{"class", "end"}});
      }
    }
    svg.end_group();
  }
  // Legend below the views.
  double y = kTop + kSide + 60;
  for (size_t pi = 0; pi < plans.size(); ++pi, y += 16) {
    svg.line(kLeft, y - 4, kLeft + 22, y - 4, "stroke:" + colour(pi) + ";stroke-width:2.5");
    svg.text(kLeft + 28, y, plans[pi].label + ": end-effector path (filled dot: start, open: end); the arm at 0, 1/4, 1/2, 3/4 and all of the motion, its spheres at the end", kFontPx);
  }
  svg.text(kLeft, y + 4, "obstacles grey; planes brown (solid side shaded), cut at the path's mean depth", kFontPx);
  return {"path.svg", svg.str()};
}

// ----------------------------------------------------------------------------------------------
// Time series.

struct Series {
  std::vector<Eigen::Vector2d> points;  // data
};

// One panel of series against time, one per plan (and optional dashed limit lines).
void time_panel(Svg& svg, const Panel& frame_panel, const std::string& name, const std::string& title, const std::string& y_label,
                const std::vector<PlottedPlan>& plans, const std::vector<Series>& per_plan, const std::string& kind,
                const std::vector<double>& limits = {}, bool with_legend = true,
                const std::string& limit_label = "- - - limits") {
  Range t, y;
  for (const Series& s : per_plan)
    for (const Eigen::Vector2d& p : s.points) t.add(p.x()), y.add(p.y());
  for (const double l : limits) y.add(l);
  Panel p = frame_panel;
  p.x = t.lo <= t.hi ? Range{t.lo, t.hi > t.lo ? t.hi : t.lo + 1.0} : Range{0.0, 1.0};
  p.y = y.padded();
  begin_panel(svg, p, name, title, "time (s)", y_label);
  for (const double l : limits) {
    const Eigen::Vector2d a = p.px(p.x.lo, l), b = p.px(p.x.hi, l);
    svg.line(a.x(), a.y(), b.x(), b.y(), "stroke:#424242;stroke-width:1.2;stroke-dasharray:6,4", {{"class", "limit"}, {"data-value", exact(l)}});
  }
  // Colours follow the plans' order in every figure; a plan without points here (a direct plan in the
  // MPC figure) is left out, of the legend too.
  std::vector<size_t> shown;
  for (size_t i = 0; i < per_plan.size(); ++i) {
    if (per_plan[i].points.empty()) continue;
    shown.push_back(i);
    std::vector<Eigen::Vector2d> px;
    for (const Eigen::Vector2d& d : per_plan[i].points) px.push_back(p.px(d.x(), d.y()));
    svg.polyline(px, "stroke:" + colour(i) + ";stroke-width:2", series(kind, plans[i].label, name));
  }
  if (with_legend) legend(svg, p, plans, shown, limits.empty() ? std::vector<std::string>{} : std::vector<std::string>{limit_label});
  svg.end_group();
}

constexpr double kWide = 720.0, kTall = 300.0, kPanelLeft = 80.0, kPanelTop = 40.0, kRowGap = 75.0;

Figure distance_figure(const std::vector<PlottedPlan>& plans) {
  std::vector<Series> s(plans.size());
  for (size_t i = 0; i < plans.size(); ++i)
    for (size_t k = 0; k < plans[i].result.distance_to_target_m.size(); ++k)
      s[i].points.emplace_back(time_of(plans[i].result, static_cast<int>(k)), plans[i].result.distance_to_target_m[k]);
  Svg svg(kPanelLeft + kWide + 30, kPanelTop + kTall + 60);
  time_panel(svg, {kPanelLeft, kPanelTop, kWide, kTall, {}, {}}, "distance", "distance to target", "distance (m)", plans, s,
             "distance");
  return {"distance.svg", svg.str()};
}

// One panel per joint: its angle (or velocity) in every plan, with its limits.
Figure joint_figure(const std::vector<PlottedPlan>& all, bool velocities) {
  // Plans of arms with another joint count than the first plan's have no place in its panels.
  std::vector<PlottedPlan> plans;
  for (const PlottedPlan& p : all)
    if (p.setting.arm.joint_count() == all.front().setting.arm.joint_count()) plans.push_back(p);
  const Arm& arm = plans.front().setting.arm;
  const int n = arm.joint_count();
  constexpr double kRow = 150.0;
  Svg svg(kPanelLeft + kWide + 30, kPanelTop + n * (kRow + kRowGap));
  for (int j = 0; j < n; ++j) {
    const size_t ju = static_cast<size_t>(j);
    std::vector<Series> s(plans.size());
    for (size_t i = 0; i < plans.size(); ++i) {
      const PlanResult& r = plans[i].result;
      if (velocities) {
        // A control holds over its step: a staircase.
        for (size_t k = 0; k < r.controls_rad_s.size(); ++k) {
          s[i].points.emplace_back(time_of(r, static_cast<int>(k)), r.controls_rad_s[k][ju]);
          s[i].points.emplace_back(time_of(r, static_cast<int>(k) + 1), r.controls_rad_s[k][ju]);
        }
      } else {
        for (size_t k = 0; k < r.joints_rad.size(); ++k) s[i].points.emplace_back(time_of(r, static_cast<int>(k)), r.joints_rad[k][ju]);
      }
    }
    const bool prismatic = is_prismatic(arm.chain, j);
    const std::vector<double> limits = velocities ? std::vector<double>{arm.velocity_min_rad_s[ju], arm.velocity_max_rad_s[ju]}
                                                  : std::vector<double>{arm.joint_min_rad[ju], arm.joint_max_rad[ju]};
    const std::string unit = velocities ? (prismatic ? "m/s" : "rad/s") : (prismatic ? "m" : "rad");
    const std::string title = std::string(velocities ? "joint velocity " : "joint angle ") + std::to_string(j + 1) +
                              (prismatic ? " (prismatic)" : "");
    time_panel(svg, {kPanelLeft, kPanelTop + j * (kRow + kRowGap), kWide, kRow, {}, {}}, "joint" + std::to_string(j), title,
               (velocities ? "v" : "q") + std::to_string(j + 1) + " (" + unit + ")", plans, s, velocities ? "velocity" : "joint", limits,
               j == 0);
  }
  return {velocities ? "velocities.svg" : "joints.svg", svg.str()};
}

// Clearance along the motion, kClearanceSamplesPerStep samples a step, recomputed from the arm and
// the obstacles the response carries (the continuous curve, not only the steps).
std::optional<Figure> clearance_figure(const std::vector<PlottedPlan>& plans) {
  std::vector<Series> obstacles(plans.size()), self(plans.size()), whole_arm(plans.size());
  bool any = false, any_self = false;
  // A plan that kept only its end effector clear (the seed's formulation): its whole arm's clearance
  // too, which shows where the arm would hit.
  const bool any_point_model = std::any_of(plans.begin(), plans.end(), [](const PlottedPlan& p) {
    return p.setting.collision.model == CollisionModel::end_effector && !p.setting.arm.collision_spheres.empty() &&
           !p.setting.obstacles.empty();
  });
  for (size_t i = 0; i < plans.size(); ++i) {
    const PlottedPlan& p = plans[i];
    Problem problem;
    problem.arm = p.setting.arm;
    problem.obstacles = p.setting.obstacles;
    problem.collision = p.setting.collision;
    problem.dt_s = p.result.dt_s;
    Problem whole = problem;
    whole.collision.model = CollisionModel::arm;
    const std::vector<std::vector<double>>& x = p.result.joints_rad;
    const auto sample_at = [&](const std::vector<double>& q, double t) {
      if (const auto c = configuration_clearance(problem, q)) obstacles[i].points.emplace_back(t, c->value_m), any = true;
      if (const auto c = configuration_self_clearance(problem, q)) self[i].points.emplace_back(t, c->value_m), any_self = true;
      if (any_point_model && !whole.arm.collision_spheres.empty()) {
        if (const auto c = configuration_clearance(whole, q)) whole_arm[i].points.emplace_back(t, c->value_m);
      }
    };
    std::vector<double> q;
    for (size_t k = 0; k + 1 < x.size(); ++k) {
      for (int sample = 0; sample < kClearanceSamplesPerStep; ++sample) {
        const double s = static_cast<double>(sample) / kClearanceSamplesPerStep;
        q.resize(x[k].size());
        for (size_t j = 0; j < q.size(); ++j) q[j] = x[k][j] + s * (x[k + 1][j] - x[k][j]);
        sample_at(q, (static_cast<double>(k) + s) * p.result.dt_s);
      }
    }
    if (x.size() >= 2) sample_at(x.back(), static_cast<double>(x.size() - 1) * p.result.dt_s);
  }
  if (!any && !any_self) return std::nullopt;
  const int rows = (any ? 1 : 0) + (any_self ? 1 : 0) + (any_point_model ? 1 : 0);
  Svg svg(kPanelLeft + kWide + 30, kPanelTop + rows * (kTall + kRowGap));
  int row = 0;
  if (any) {
    time_panel(svg, {kPanelLeft, kPanelTop, kWide, kTall, {}, {}}, "obstacles",
               "clearance to the obstacles along the motion (what each plan kept clear)",
               "clearance (m)", plans, obstacles, "clearance", {0.0}, true, "- - - contact (0 m)");
    ++row;
  }
  if (any_point_model) {
    time_panel(svg, {kPanelLeft, kPanelTop + row * (kTall + kRowGap), kWide, kTall, {}, {}}, "whole_arm",
               "clearance of the whole arm (every collision sphere) to the obstacles", "clearance (m)", plans, whole_arm,
               "clearance_whole_arm", {0.0}, true, "- - - contact (0 m)");
    ++row;
  }
  if (any_self) {
    time_panel(svg, {kPanelLeft, kPanelTop + row * (kTall + kRowGap), kWide, kTall, {}, {}}, "self",
               "clearance of the arm to itself (sphere pairs on links two or more apart)", "clearance (m)", plans, self,
               "self_clearance", {0.0}, true, "- - - contact (0 m)");
  }
  return Figure{"clearance.svg", svg.str()};
}

std::optional<Figure> mpc_figure(const std::vector<PlottedPlan>& mpc) {
  if (std::none_of(mpc.begin(), mpc.end(), [](const PlottedPlan& p) { return p.result.method == Method::mpc; })) return std::nullopt;
  // Direct plans get no series (and no legend line), so that every plan keeps its colour.
  std::vector<Series> ms(mpc.size()), iterations(mpc.size());
  for (size_t i = 0; i < mpc.size(); ++i) {
    const PlanResult& r = mpc[i].result;
    if (r.method != Method::mpc) continue;
    for (size_t k = 0; k < r.step_solve_ms.size(); ++k) ms[i].points.emplace_back(time_of(r, static_cast<int>(k)), r.step_solve_ms[k]);
    for (size_t k = 0; k < r.step_iterations.size(); ++k)
      iterations[i].points.emplace_back(time_of(r, static_cast<int>(k)), static_cast<double>(r.step_iterations[k]));
  }
  Svg svg(kPanelLeft + kWide + 30, kPanelTop + 2 * (kTall + kRowGap));
  time_panel(svg, {kPanelLeft, kPanelTop, kWide, kTall, {}, {}}, "solve_ms", "MPC: solve time of each step", "solve time (ms)", mpc, ms,
             "solve_ms");
  time_panel(svg, {kPanelLeft, kPanelTop + kTall + kRowGap, kWide, kTall, {}, {}}, "iterations", "MPC: Ipopt iterations of each step",
             "iterations", mpc, iterations, "iterations");
  return Figure{"mpc_steps.svg", svg.str()};
}

}  // namespace

std::vector<Figure> plan_figures(const std::vector<PlottedPlan>& plans) {
  std::vector<Figure> out;
  if (plans.empty()) return out;
  out.push_back(path_figure(plans));
  out.push_back(distance_figure(plans));
  out.push_back(joint_figure(plans, false));
  out.push_back(joint_figure(plans, true));
  if (std::optional<Figure> f = clearance_figure(plans)) out.push_back(std::move(*f));
  if (std::optional<Figure> f = mpc_figure(plans)) out.push_back(std::move(*f));
  return out;
}

}  // namespace armplan::plot
