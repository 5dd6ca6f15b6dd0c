#pragma once
// Helpers shared by the api tests: reading files, the bad-request corpus, comparing requests.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "armplan/solver/planner.hpp"

namespace armplan::api::test {

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

inline std::string example_path(const std::string& name) { return std::string(ARMPLAN_SOURCE_DIR) + "/examples/" + name; }
inline std::string example(const std::string& name) { return read_text(example_path(name)); }

// An example that is planned for real. Under the sanitizers the solver runs ~30x slower (every
// MUMPS workspace goes through the sanitizer's large-allocation path), so there it gets the
// largest time limit the contract allows.
inline std::string planned_example(const std::string& name) {
  if (std::getenv("ARMPLAN_TEST_SANITIZED") == nullptr) return example(name);
  nlohmann::json j = nlohmann::json::parse(example(name));
  j["solver"]["time_limit_ms"] = 60000;
  return j.dump();
}

struct BadCase {
  std::string name;
  std::string body;
  std::string code;
  std::string field;
};

// gtest prints the name, not the bytes.
inline void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

// tests/api/bad_requests.json turned into bodies (the format is described in the file).
inline std::vector<BadCase> load_bad_requests() {
  const nlohmann::json doc = nlohmann::json::parse(read_text(std::string(ARMPLAN_API_TEST_DIR) + "/bad_requests.json"));
  std::vector<BadCase> cases;
  for (const auto& c : doc.at("cases")) {
    BadCase bad{c.at("name").get<std::string>(), {}, c.at("code").get<std::string>(), c.at("field").get<std::string>()};
    if (c.contains("raw")) {
      bad.body = c.at("raw").get<std::string>();
    } else {
      nlohmann::json request = doc.at("base");
      if (c.value("chain", false)) request["arm"] = doc.at("chain");
      const nlohmann::json removals = c.value("remove", nlohmann::json::array());
      const nlohmann::json settings = c.value("set", nlohmann::json::object());
      for (const auto& p : removals) {
        request = request.patch(nlohmann::json::array({{{"op", "remove"}, {"path", p}}}));
      }
      for (const auto& [pointer, value] : settings.items()) {
        request[nlohmann::json::json_pointer(pointer)] = value;
      }
      if (c.contains("repeat")) {
        const auto& r = c.at("repeat");
        request[nlohmann::json::json_pointer(r.at("pointer").get<std::string>())] =
            nlohmann::json(std::vector<nlohmann::json>(r.at("count").get<std::size_t>(), r.at("item")));
      }
      bad.body = request.dump();
    }
    cases.push_back(std::move(bad));
  }
  return cases;
}

inline void expect_near_vector(const std::vector<double>& a, const std::vector<double>& b, double tol, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], tol) << what << "[" << i << "]";
}

// Every member of two requests equal; the joint limits within limits_tol (examples round them to 1e-6).
inline void expect_same_request(const PlanRequest& a, const PlanRequest& b, double limits_tol = 0.0) {
  EXPECT_EQ(a.method, b.method);
  const Problem& p = a.problem;
  const Problem& q = b.problem;
  EXPECT_EQ(p.arm.name, q.arm.name);
  EXPECT_EQ(p.arm.chain.joint_count, q.arm.chain.joint_count);
  ASSERT_EQ(p.arm.chain.transforms.size(), q.arm.chain.transforms.size());
  for (std::size_t i = 0; i < p.arm.chain.transforms.size(); ++i) {
    const auto& s = p.arm.chain.transforms[i];
    const auto& t = q.arm.chain.transforms[i];
    EXPECT_EQ(s.kind, t.kind) << "transform " << i;
    EXPECT_EQ(s.axis, t.axis) << "transform " << i;
    EXPECT_EQ(s.value_m, t.value_m) << "transform " << i;
    EXPECT_EQ(s.offset_rad, t.offset_rad) << "transform " << i;
    EXPECT_EQ(s.joint, t.joint) << "transform " << i;
    EXPECT_EQ(s.sign, t.sign) << "transform " << i;
  }
  ASSERT_EQ(p.arm.collision_spheres.size(), q.arm.collision_spheres.size());
  for (std::size_t i = 0; i < p.arm.collision_spheres.size(); ++i) {
    EXPECT_EQ(p.arm.collision_spheres[i].frame, q.arm.collision_spheres[i].frame) << "collision sphere " << i;
    EXPECT_EQ(p.arm.collision_spheres[i].center_m, q.arm.collision_spheres[i].center_m) << "collision sphere " << i;
    EXPECT_EQ(p.arm.collision_spheres[i].radius_m, q.arm.collision_spheres[i].radius_m) << "collision sphere " << i;
  }
  expect_near_vector(p.arm.joint_min_rad, q.arm.joint_min_rad, limits_tol, "joint_min");
  expect_near_vector(p.arm.joint_max_rad, q.arm.joint_max_rad, limits_tol, "joint_max");
  expect_near_vector(p.arm.velocity_min_rad_s, q.arm.velocity_min_rad_s, limits_tol, "velocity_min");
  expect_near_vector(p.arm.velocity_max_rad_s, q.arm.velocity_max_rad_s, limits_tol, "velocity_max");
  EXPECT_EQ(p.arm.acceleration_max_rad_s2, q.arm.acceleration_max_rad_s2);
  EXPECT_EQ(p.start_rad, q.start_rad);
  EXPECT_EQ(p.target_m, q.target_m);
  ASSERT_EQ(p.target_orientation.has_value(), q.target_orientation.has_value());
  if (p.target_orientation) {
    EXPECT_EQ(p.target_orientation->coeffs(), q.target_orientation->coeffs());
  }
  ASSERT_EQ(p.obstacles.size(), q.obstacles.size());
  for (std::size_t i = 0; i < p.obstacles.size(); ++i) {
    const Obstacle& o = p.obstacles[i];
    const Obstacle& u = q.obstacles[i];
    EXPECT_EQ(o.kind, u.kind) << "obstacle " << i;
    EXPECT_EQ(o.center_m, u.center_m) << "obstacle " << i;
    // The members of its kind (the others are not part of the request).
    switch (o.kind) {
      case Obstacle::Kind::sphere: EXPECT_EQ(o.radius_m, u.radius_m) << "obstacle " << i; break;
      case Obstacle::Kind::box:
        EXPECT_EQ(o.size_m, u.size_m) << "obstacle " << i;
        EXPECT_EQ(o.orientation.coeffs(), u.orientation.coeffs()) << "obstacle " << i;
        break;
      case Obstacle::Kind::plane: EXPECT_EQ(o.normal, u.normal) << "obstacle " << i; break;
    }
  }
  EXPECT_EQ(p.collision.model, q.collision.model);
  EXPECT_EQ(p.collision.continuous, q.collision.continuous);
  EXPECT_EQ(p.collision.substeps, q.collision.substeps);
  EXPECT_EQ(p.dt_s, q.dt_s);
  EXPECT_EQ(p.weights.Q, q.weights.Q);
  EXPECT_EQ(p.weights.R, q.weights.R);
  EXPECT_EQ(p.weights.Q_terminal, q.weights.Q_terminal);
  EXPECT_EQ(p.weights.orientation, q.weights.orientation);
  EXPECT_EQ(p.weights.orientation_terminal, q.weights.orientation_terminal);
  EXPECT_EQ(a.direct.terminal_time_s, b.direct.terminal_time_s);
  EXPECT_EQ(a.mpc.horizon, b.mpc.horizon);
  EXPECT_EQ(a.mpc.stop_distance_m, b.mpc.stop_distance_m);
  EXPECT_EQ(a.mpc.stop_angle_rad, b.mpc.stop_angle_rad);
  EXPECT_EQ(a.mpc.max_steps, b.mpc.max_steps);
  EXPECT_EQ(a.mpc.terminal_weight, b.mpc.terminal_weight);
  EXPECT_EQ(a.mpc.warm_start_duals, b.mpc.warm_start_duals);
  EXPECT_EQ(a.solver.tolerance, b.solver.tolerance);
  EXPECT_EQ(a.solver.max_iterations, b.solver.max_iterations);
  EXPECT_EQ(a.solver.time_limit_ms, b.solver.time_limit_ms);
  EXPECT_EQ(a.solver.starting_strategy, b.solver.starting_strategy);
  EXPECT_EQ(a.solver.max_starts, b.solver.max_starts);
  EXPECT_EQ(a.solver.obstacle_margin_m, b.solver.obstacle_margin_m);
}

}  // namespace armplan::api::test
