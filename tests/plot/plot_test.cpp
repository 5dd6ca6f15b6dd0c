// armplan_plot: the figures of real plans (the seed's direct and MPC plans, the Panda among a table,
// a sphere and a box) parsed back as XML, and what they draw compared with the plans: the path's
// points in every view, distances, joint angles and velocities with their limits, the clearance
// curve's samples and minimum, the MPC steps.
#include <gtest/gtest.h>
#include <tinyxml.h>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>

#include "armplan/api/response.hpp"
#include "armplan/plot/figures.hpp"
#include "armplan/plot/svg.hpp"
#include "common/catalogue.hpp"

namespace armplan::plot {
namespace {

// A plan as a client holds it: planned, written as the 200 body, read back.
PlottedPlan planned(const PlanRequest& request, const std::string& label) {
  const PlanResult result = Planner().plan(testing::with_test_time_limit(request));
  EXPECT_TRUE(is_plan(result.status)) << result.message;
  PlottedPlan p;
  p.label = label;
  api::Expected<PlanResult> back = api::parse_plan_response(api::serialize_plan(result, request.problem), &p.setting);
  EXPECT_TRUE(back.has_value()) << back.error().message;
  if (back) p.result = std::move(*back);
  return p;
}

struct Panel {
  double x_min, x_max, y_min, y_max, left, top, width, height;
  // Pixel -> data.
  Eigen::Vector2d data(const Eigen::Vector2d& px) const {
    return {x_min + (px.x() - left) / width * (x_max - x_min), y_min + (top + height - px.y()) / height * (y_max - y_min)};
  }
};

double attribute(const TiXmlElement* e, const char* name) {
  const char* v = e->Attribute(name);
  EXPECT_NE(v, nullptr) << name;
  return v ? std::stod(v) : 0.0;
}

Panel panel_of(const TiXmlElement* g) {
  return {attribute(g, "data-x-min"), attribute(g, "data-x-max"), attribute(g, "data-y-min"), attribute(g, "data-y-max"),
          attribute(g, "data-left"),  attribute(g, "data-top"),   attribute(g, "data-width"), attribute(g, "data-height")};
}

std::vector<Eigen::Vector2d> points_of(const TiXmlElement* polyline) {
  std::vector<Eigen::Vector2d> out;
  std::istringstream in(polyline->Attribute("points") ? polyline->Attribute("points") : "");
  std::string pair;
  while (in >> pair) {
    const size_t comma = pair.find(',');
    out.emplace_back(std::stod(pair.substr(0, comma)), std::stod(pair.substr(comma + 1)));
  }
  return out;
}

// A figure parsed: its panels by name, each with its series (data-series/data-plan -> data points)
// and the values of its dashed limit lines.
struct Read {
  std::map<std::string, Panel> panels;
  std::map<std::string, std::map<std::string, std::vector<Eigen::Vector2d>>> series;  // panel -> "kind/plan" -> points
  std::map<std::string, std::vector<double>> limits;
  int obstacles = 0;  // (panel, obstacle) pairs drawn
};

Read read(const std::string& svg) {
  TiXmlDocument doc;
  doc.Parse(svg.c_str());
  EXPECT_FALSE(doc.Error()) << doc.ErrorDesc();
  Read out;
  const TiXmlElement* root = doc.RootElement();
  EXPECT_NE(root, nullptr);
  if (root == nullptr) return out;
  EXPECT_STREQ(root->Value(), "svg");
  for (const TiXmlElement* g = root->FirstChildElement("g"); g != nullptr; g = g->NextSiblingElement("g")) {
    if (std::string(g->Attribute("class") ? g->Attribute("class") : "") != "panel") continue;
    const std::string name = g->Attribute("data-panel");
    const Panel p = panel_of(g);
    out.panels[name] = p;
    std::set<std::string> drawn;
    for (const TiXmlElement* e = g->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
      const std::string cls = e->Attribute("class") ? e->Attribute("class") : "";
      if (cls == "series") {
        std::vector<Eigen::Vector2d> data;
        for (const Eigen::Vector2d& px : points_of(e)) data.push_back(p.data(px));
        out.series[name][std::string(e->Attribute("data-series")) + "/" + e->Attribute("data-plan")] = data;
      } else if (cls == "limit") {
        out.limits[name].push_back(attribute(e, "data-value"));
      } else if (cls == "obstacle") {
        drawn.insert(e->Attribute("data-obstacle"));
      }
    }
    out.obstacles += static_cast<int>(drawn.size());
  }
  return out;
}

std::map<std::string, std::string> by_name(const std::vector<Figure>& figures) {
  std::map<std::string, std::string> out;
  for (const Figure& f : figures) out[f.file_name] = f.svg;
  return out;
}

// Pixels are written to 0.01 px: data read back is that close, in data units.
double pixel_tolerance(const Panel& p) {
  return 0.01 * std::max((p.x_max - p.x_min) / p.width, (p.y_max - p.y_min) / p.height);
}

class SeedFigures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    plans_ = new std::vector<PlottedPlan>{planned(testing::seed_request(Method::direct), "direct"),
                                          planned(testing::seed_request(Method::mpc), "mpc")};
    figures_ = new std::map<std::string, std::string>(by_name(plan_figures(*plans_)));
  }
  static void TearDownTestSuite() {
    delete plans_;
    delete figures_;
  }
  static std::vector<PlottedPlan>* plans_;
  static std::map<std::string, std::string>* figures_;
};
std::vector<PlottedPlan>* SeedFigures::plans_ = nullptr;
std::map<std::string, std::string>* SeedFigures::figures_ = nullptr;

TEST_F(SeedFigures, EveryFigureIsWrittenAndParses) {
  for (const char* name : {"path.svg", "distance.svg", "joints.svg", "velocities.svg", "clearance.svg", "mpc_steps.svg"}) {
    ASSERT_EQ(figures_->count(name), 1U) << name;
    EXPECT_FALSE(read(figures_->at(name)).panels.empty()) << name;
  }
}

TEST_F(SeedFigures, ThePathIsTheEndEffectorsInEveryView) {
  const Read r = read(figures_->at("path.svg"));
  ASSERT_EQ(r.panels.size(), 3U);
  EXPECT_EQ(r.obstacles, 3 * 2);  // both spheres in each view
  const std::map<std::string, std::pair<int, int>> axes = {{"xy", {0, 1}}, {"xz", {0, 2}}, {"yz", {1, 2}}};
  for (const auto& [view, uv] : axes) {
    const double tolerance = pixel_tolerance(r.panels.at(view));
    for (const PlottedPlan& p : *plans_) {
      const auto& drawn = r.series.at(view).at("end_effector/" + p.label);
      ASSERT_EQ(drawn.size(), p.result.end_effector_m.size()) << view;
      for (size_t k = 0; k < drawn.size(); ++k) {
        EXPECT_NEAR(drawn[k].x(), p.result.end_effector_m[k][uv.first], tolerance) << view << " " << k;
        EXPECT_NEAR(drawn[k].y(), p.result.end_effector_m[k][uv.second], tolerance) << view << " " << k;
      }
    }
  }
}

TEST_F(SeedFigures, DistancesJointsAndVelocitiesAreThePlans) {
  const Read distance = read(figures_->at("distance.svg"));
  const Read joints = read(figures_->at("joints.svg"));
  const Read velocities = read(figures_->at("velocities.svg"));
  const Arm& arm = plans_->front().setting.arm;
  ASSERT_EQ(joints.panels.size(), 3U);
  for (const PlottedPlan& p : *plans_) {
    const PlanResult& r = p.result;
    const auto& d = distance.series.at("distance").at("distance/" + p.label);
    ASSERT_EQ(d.size(), r.distance_to_target_m.size());
    const double td = pixel_tolerance(distance.panels.at("distance"));
    for (size_t k = 0; k < d.size(); ++k) {
      EXPECT_NEAR(d[k].x(), static_cast<double>(k) * r.dt_s, td);
      EXPECT_NEAR(d[k].y(), r.distance_to_target_m[k], td);
    }
    for (int j = 0; j < 3; ++j) {
      const std::string panel = "joint" + std::to_string(j);
      const auto& q = joints.series.at(panel).at("joint/" + p.label);
      ASSERT_EQ(q.size(), r.joints_rad.size());
      const double tq = pixel_tolerance(joints.panels.at(panel));
      for (size_t k = 0; k < q.size(); ++k) EXPECT_NEAR(q[k].y(), r.joints_rad[k][static_cast<size_t>(j)], tq);
      // A control holds over its step: two points per step.
      const auto& v = velocities.series.at(panel).at("velocity/" + p.label);
      ASSERT_EQ(v.size(), 2 * r.controls_rad_s.size());
      const double tv = pixel_tolerance(velocities.panels.at(panel));
      for (size_t k = 0; k < r.controls_rad_s.size(); ++k) {
        EXPECT_NEAR(v[2 * k].x(), static_cast<double>(k) * r.dt_s, tv);
        EXPECT_NEAR(v[2 * k + 1].x(), static_cast<double>(k + 1) * r.dt_s, tv);
        EXPECT_NEAR(v[2 * k].y(), r.controls_rad_s[k][static_cast<size_t>(j)], tv);
      }
      EXPECT_EQ(joints.limits.at(panel), (std::vector<double>{arm.joint_min_rad[static_cast<size_t>(j)], arm.joint_max_rad[static_cast<size_t>(j)]}));
      EXPECT_EQ(velocities.limits.at(panel),
                (std::vector<double>{arm.velocity_min_rad_s[static_cast<size_t>(j)], arm.velocity_max_rad_s[static_cast<size_t>(j)]}));
    }
  }
}

// The clearance curve: kClearanceSamplesPerStep samples a step and the last state; no sample below
// the motion's minimum (min_clearance is the true minimum along the motion), and the lowest close to it.
TEST_F(SeedFigures, TheClearanceCurveSamplesTheMotionAndNeverUndercutsItsMinimum) {
  const Read r = read(figures_->at("clearance.svg"));
  const double tolerance = pixel_tolerance(r.panels.at("obstacles"));
  for (const PlottedPlan& p : *plans_) {
    const auto& c = r.series.at("obstacles").at("clearance/" + p.label);
    ASSERT_EQ(c.size(), static_cast<size_t>(p.result.steps * kClearanceSamplesPerStep + 1));
    double lowest = INFINITY;
    for (const Eigen::Vector2d& s : c) lowest = std::min(lowest, s.y());
    ASSERT_TRUE(p.result.min_clearance_m.has_value());
    EXPECT_GE(lowest, *p.result.min_clearance_m - tolerance);
    EXPECT_LE(lowest, *p.result.min_clearance_m + 2e-3) << "the samples should come near the minimum";
    EXPECT_EQ(r.series.at("self").at("self_clearance/" + p.label).size(), c.size());
  }
  EXPECT_EQ(r.limits.at("obstacles"), std::vector<double>{0.0});
}

TEST_F(SeedFigures, MpcStepsAreTheMpcPlansAlone) {
  const Read r = read(figures_->at("mpc_steps.svg"));
  const PlottedPlan& mpc = plans_->back();
  const auto& ms = r.series.at("solve_ms");
  ASSERT_EQ(ms.size(), 1U) << "only the MPC plan has steps to show";
  ASSERT_EQ(ms.at("solve_ms/mpc").size(), mpc.result.step_solve_ms.size());
  const double t = pixel_tolerance(r.panels.at("iterations"));
  const auto& it = r.series.at("iterations").at("iterations/mpc");
  for (size_t k = 0; k < it.size(); ++k) EXPECT_NEAR(it[k].y(), mpc.result.step_iterations[k], t);
  // A direct plan alone has no such figure.
  EXPECT_EQ(by_name(plan_figures({plans_->front()})).count("mpc_steps.svg"), 0U);
}

// Every obstacle kind and a 7-joint arm: boxes and planes are drawn, the joint panels are the arm's.
TEST(Figures, PandaAmongATableASphereAndABox) {
  PlanRequest r = testing::panda_pose_request(Method::direct);
  const std::vector<Figure> figures = plan_figures({planned(r, "panda")});
  const auto named = by_name(figures);
  const Read path = read(named.at("path.svg"));
  EXPECT_EQ(path.obstacles, 3 * static_cast<int>(r.problem.obstacles.size()) - 1)
      << "every obstacle in every view, except the table in the top view (it lies across the whole view)";
  EXPECT_EQ(read(named.at("joints.svg")).panels.size(), 7U);
}

TEST(Svg, EscapesWhatItWrites) {
  Svg svg(100, 50);
  svg.text(10, 10, "a < b & \"c\" > 'd'", 12);
  svg.begin_group({{"data-plan", "<plan & co>"}});
  svg.polyline({{0, 0}, {1, -0.0001}}, "stroke:#000");
  const std::string out = svg.str();  // the open group is closed
  TiXmlDocument doc;
  doc.Parse(out.c_str());
  ASSERT_FALSE(doc.Error()) << doc.ErrorDesc() << "\n" << out;
  EXPECT_STREQ(doc.RootElement()->FirstChildElement("text")->GetText(), "a < b & \"c\" > 'd'");
  EXPECT_STREQ(doc.RootElement()->FirstChildElement("g")->Attribute("data-plan"), "<plan & co>");
  EXPECT_NE(out.find("1.00,0.00"), std::string::npos) << "no -0.00";
}

}  // namespace
}  // namespace armplan::plot
