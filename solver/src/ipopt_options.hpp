#pragma once
// Ipopt's options for each kind of solve, and why each is set as it is (measurements in
// docs/performance.md, "Ipopt options").

#include <IpIpoptApplication.hpp>
#include <optional>

#include "armplan/solver/problem.hpp"

namespace armplan::detail {

// How a solve starts. cold: Ipopt's own initialisation from the guess. shifted: an MPC step from
// the previous step's shifted solution and multipliers. resumed: the same problem's last solution
// and multipliers, with rows that it broke now posed (Impl::pose_broken_rows).
enum class StartKind { cold, shifted, resumed };

// The unscaled constraint violation Ipopt may stop at: obstacle rows are in squared metres
// (r^2 - |T - p|^2), so 1e-8 there is ~5e-8 / r in distance, well inside the planner's kFeasibilityTolerance
// for every radius above a few millimetres.
constexpr double kIpoptConstraintViolation = 1e-8;

// Ipopt's compl_inf_tol, which the planner leaves at its default: the complementarity a solve must
// reach whatever tol is, and so a floor of the barrier parameter.
constexpr double kComplementarityTolerance = 1e-4;

// Ipopt's perturb_inc_fact_first (default 100) outside the seed's formulation, see ipopt_options.cpp.
constexpr double kFirstPerturbationIncrease = 10.0;

// Sets the options a solve relies on in the application's options list. Options persist in a reused
// application, so a solve whose options are the last one's (every warm MPC step) does not set them
// again (~2% of a warm step).
class IpoptOptions {
 public:
  // seed_formulation: the seed's (end effector, at the steps), whose plans stay what they were.
  void apply(Ipopt::IpoptApplication& app, const SolverSettings& s, LinearSolver linear_solver,
             StartKind start, int steps, bool seed_formulation);

 private:
  struct Key {
    double tolerance;
    int max_iterations;
    LinearSolver linear_solver;
    StartKind start;
    bool pord;
    bool seed_formulation;
    bool operator==(const Key& o) const {
      return tolerance == o.tolerance && max_iterations == o.max_iterations &&
             linear_solver == o.linear_solver && start == o.start && pord == o.pord &&
             seed_formulation == o.seed_formulation;
    }
  };
  std::optional<Key> last_;
};

}  // namespace armplan::detail
