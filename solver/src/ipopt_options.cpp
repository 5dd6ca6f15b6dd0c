#include "ipopt_options.hpp"

#include <algorithm>

#include "linear_solver.hpp"

namespace armplan::detail {

void IpoptOptions::apply(Ipopt::IpoptApplication& app, const SolverSettings& s, LinearSolver linear_solver,
                         StartKind start, int steps, bool seed_formulation) {
  const bool pord = steps >= kMinStepsForPord;
  const Key key{s.tolerance, s.max_iterations, linear_solver, start, pord, seed_formulation};
  if (last_ && *last_ == key) return;
  last_ = key;
  // Options persist in a reused application: every solve sets all that it relies on.
  Ipopt::SmartPtr<Ipopt::OptionsList> o = app.Options();
  o->SetNumericValue("tol", s.tolerance);
  // Ipopt's own absolute test on the unscaled constraint violation (1e-4 by default, 0.01 for
  // "acceptable") must be stricter than the planner's check of the returned trajectory
  // (planner.cpp, kFeasibilityTolerance): otherwise, at a loose tol, Ipopt reports success on a point that
  // the check rejects, and the step is counted as a linear-solver fallback and solved three times (measured
  // on the seed's MPC rollout at tol 1e-3: 88 such steps in 129).
  o->SetNumericValue("constr_viol_tol", kIpoptConstraintViolation);
  o->SetNumericValue("acceptable_constr_viol_tol", kIpoptConstraintViolation);
  o->SetIntegerValue("max_iter", s.max_iterations);
  o->SetIntegerValue("print_level", 0);
  o->SetStringValue("sb", "yes");
  o->SetStringValue("hessian_approximation", "exact");
  if (linear_solver == LinearSolver::armplan_ldl) {
    o->SetStringValue("linear_solver", "ma27");
    // Our libhsl.so has no MC19 (Ipopt's default scaling with ma27): a call to it would end the
    // process. "none" is also what Ipopt uses with MUMPS.
    o->SetStringValue("linear_system_scaling", "none");
  } else {
    o->SetStringValue("linear_solver", "mumps");
  }
  // Measured with callgrind (docs/performance.md): PORD ordering and no forced refinement
  // step take a third off the instructions per solve, with the same iterates and optimum. The
  // adaptive barrier update saved iterations on the seed but lost its way on long horizons.
  // PORD would end the process on the shortest problems (kMinStepsForPord): AMD there.
  o->SetIntegerValue("mumps_pivot_order", pord ? 4 : 0);
  o->SetIntegerValue("min_refinement_steps", 0);
  o->SetStringValue("mu_strategy", "monotone");
  // Inertia correction: when the Hessian needs a first perturbation and 1e-4 is not enough, Ipopt
  // multiplies it by this until the inertia is right (100 by default: the perturbation can end up
  // nearly 100 times larger than needed, and the steps so much shorter). Measured on the seed and
  // on 40 random scenarios (docs/performance.md, "Ipopt options"). The seed's formulation keeps
  // Ipopt's default: its plans stay the seed's to the bit (the MPC example's would change in the
  // 14th digit).
  o->SetNumericValue("perturb_inc_fact_first", seed_formulation ? 100.0 : kFirstPerturbationIncrease);
  // A warm start: Ipopt takes the given point and multipliers, pushed this far inside their bounds.
  auto warm_start = [&](double push, double mu_init) {
    o->SetStringValue("warm_start_init_point", "yes");
    for (const char* name : {"warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
                             "warm_start_slack_bound_frac", "warm_start_mult_bound_push"})
      o->SetNumericValue(name, push);
    o->SetNumericValue("mu_init", mu_init);
  };
  if (start == StartKind::shifted) {
    // A shifted optimum is close to the next one, so a warm step starts at the barrier parameter
    // it must end at: the monotone update never lets mu fall below min(tol, compl_inf_tol) / 11
    // (compl_inf_tol: 1e-4 by default), and a step converges once mu is there. Measured on the
    // seed's 142 warm steps (docs/performance.md, "MPC: warm starts"): 2.16 Ipopt iterations a step from
    // mu_init 1e-6, 1.30 from tol/10, same steps and cost; no lower clamp (at tol 1e-12 one at
    // 1e-11 took 3.10 a step against 2.15). tolerance > 0 is a precondition of every request.
    warm_start(1e-6, std::min(s.tolerance, kComplementarityTolerance) / 10.0);
  } else if (start == StartKind::resumed) {
    // The last solution breaks the rows just posed, so it is pushed further inside its bounds
    // and restarts at a larger barrier parameter than a shifted step: measured on the seed
    // (docs/performance.md, "Screened rows"), pushes of 1e-6 took 80 iterations in all against 46,
    // and mu_init 1e-3 35 against 40 from zero controls.
    warm_start(1e-2, 1e-3);
  } else {
    o->SetStringValue("warm_start_init_point", "no");
    o->SetNumericValue("mu_init", 0.1);
  }
}

}  // namespace armplan::detail
