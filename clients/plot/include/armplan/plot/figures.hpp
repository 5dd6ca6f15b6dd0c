#pragma once
// The seed report's figures (Figs. 3-11) for armplan plans, as SVG: the arm and the end-effector
// path among the obstacles (three projections), distance to target, joint angles and joint
// velocities with their limits, clearance along the motion (to the obstacles under each plan's
// setting, the whole arm's for plans that kept only the end effector clear, and the arm's own spheres),
// and for MPC the solve time and iterations of every step. One or more plans per figure (e.g. the
// direct and MPC plans of one request), each in its own colour.
//
// Every series is a <polyline> with data-series (end_effector, distance, joint, velocity,
// clearance, clearance_whole_arm, self_clearance, solve_ms, iterations), data-plan (the plan's label) and, where there
// are several, data-panel; every panel is a <g class="panel"> whose data-x-min, data-x-max,
// data-y-min, data-y-max and data-left, data-top, data-width, data-height map data to pixels
// (y up), so that a test or a tool can read a figure back.
//
// Units: metres, radians (metres for prismatic joints), seconds.

#include <string>
#include <vector>

#include "armplan/api/response.hpp"
#include "armplan/solver/result.hpp"

namespace armplan::plot {

struct PlottedPlan {
  std::string label;           // legend text, e.g. "direct" or the file name
  PlanResult result;           // a plan: steps, dt, joints, controls, end effector, distances
  api::PlannedSetting setting;  // its arm, collision setting and obstacles (from the response)
};

struct Figure {
  std::string file_name;  // "path.svg", ...
  std::string svg;
};

// Samples per step of the clearance curves (plus the last state).
inline constexpr int kClearanceSamplesPerStep = 8;

// Precondition: every plan has steps + 1 joints and end-effector points and the same joint count
// as its arm; the joint figures show the plans whose arms have the first plan's joint count. The MPC figure is made only when a plan is MPC; the clearance figure only when a plan
// has obstacles or self-collision pairs.
std::vector<Figure> plan_figures(const std::vector<PlottedPlan>& plans);

}  // namespace armplan::plot
