#include "armplan/solver/planner.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>

#include "initial_guess.hpp"
#include "ipopt_options.hpp"
#include "ipopt_outcome.hpp"
#include "linear_solver.hpp"
#include "shooting_nlp.hpp"
#include "trajectory.hpp"

namespace armplan {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Tolerance for the post-solve check of the returned trajectory: Ipopt stops with constraint
// violations near its tolerance, and anything far above it is not a plan whatever Ipopt says.
constexpr double kFeasibilityTolerance = 1e-6;

// A screened solve's iterates are checked against the rows left out once mu is at most this
// (measured on the seed's direct plans: 1e-1 and 1e-2 stopped iterates that had not settled, and
// the resumed solves took longer than they saved).
constexpr double kWatchRowsBelowMu = 1e-3;

// Solves of one screened plan (or MPC step) at most; the last poses every row.
constexpr int kMaxScreenedSolves = 4;

struct SolveOutcome {
  Ipopt::ApplicationReturnStatus ipopt = Ipopt::Internal_Error;
  PlanStatus status = PlanStatus::numerical_failure;
  int iterations = 0;
  double solve_ms = 0.0;
  std::optional<ConstraintViolation> violation;
  int fallbacks = 0;  // solves repeated with MUMPS after armplan_ldl failed
  int solves = 0;     // Ipopt solves (not counting those repeats)
  int interrupted_solves = 0;  // of those, stopped by the barrier watch and resumed
  bool claimed_success_but_violated = false;
  // This solve was stopped after a barrier update because its iterate broke rows left out
  // (solve_screened).
  bool interrupted = false;
};

// The seed's formulation (the end effector, at the steps), whose plans stay the seed's to the bit.
bool is_seed_formulation(const Problem& problem) {
  return problem.collision.model == CollisionModel::end_effector && !problem.collision.continuous;
}

std::vector<std::vector<double>> controls_of(const std::vector<double>& z, int n, int steps) {
  std::vector<std::vector<double>> controls(static_cast<size_t>(steps));
  for (int k = 0; k < steps; ++k)
    controls[static_cast<size_t>(k)].assign(z.begin() + 2 * n * k, z.begin() + 2 * n * k + n);
  return controls;
}

// Moves a stage-stacked vector one stage earlier, repeating the last stage: the previous MPC
// solution seen from the next step.
std::vector<double> shifted(const std::vector<double>& v, size_t stage_size) {
  std::vector<double> out(v.size());
  if (v.size() < stage_size) return v;
  std::copy(v.begin() + static_cast<std::ptrdiff_t>(stage_size), v.end(), out.begin());
  std::copy(v.end() - static_cast<std::ptrdiff_t>(stage_size), v.end(),
            out.end() - static_cast<std::ptrdiff_t>(stage_size));
  return out;
}

}  // namespace

struct Planner::Impl {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<detail::ShootingNlp> nlp;
  bool ipopt_ready = false;
  // The linear solver Ipopt's current algorithm object was built with: ReOptimizeTNLP reuses that
  // object, so a re-optimisation is only possible while the solver has not changed.
  std::optional<LinearSolver> built_with;
  detail::IpoptOptions options;
  Impl() {
    // No console journal: Ipopt must never print to a server's or the CLI's stdout.
    app = new Ipopt::IpoptApplication(false);
    // An empty name: never read ./ipopt.opt from whatever directory we were started in.
    ipopt_ready = app->Initialize("") == Ipopt::Solve_Succeeded;
    nlp = new detail::ShootingNlp();
  }

  // One Ipopt solve with the given linear solver.
  SolveOutcome solve_with(const Problem& problem, const std::vector<double>& start, const SolverSettings& settings,
                          LinearSolver linear_solver, Clock::time_point deadline, detail::StartKind start_kind,
                          bool reoptimize) {
    SolveOutcome out;
    // Nothing of Ipopt's own start (the analysis and first factorisation of a large KKT system
    // take hundreds of milliseconds) is begun past the deadline.
    if (Clock::now() >= deadline) {
      out.ipopt = Ipopt::User_Requested_Stop;
      out.status = PlanStatus::time_limit;
      return out;
    }
    nlp->set_start(start);
    nlp->set_deadline(deadline);
    options.apply(*app, settings, linear_solver, start_kind, nlp->steps(), is_seed_formulation(problem));
    reoptimize = reoptimize && built_with == linear_solver;
    std::unique_lock<std::mutex> lock(detail::mumps_lock(), std::defer_lock);
    if (linear_solver == LinearSolver::mumps) lock.lock();
    const Clock::time_point t0 = Clock::now();
    {
      const detail::FactorDeadline factor_deadline(deadline);
      out.ipopt = reoptimize ? app->ReOptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)))
                             : app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    }
    out.solve_ms = ms_since(t0);
    if (lock.owns_lock()) lock.unlock();
    built_with = linear_solver;
    Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    out.iterations = IsValid(stats) ? stats->IterationCount() : 0;
    out.status = detail::plan_status_of(out.ipopt, nlp->deadline_passed() || Clock::now() >= deadline);
    // An interrupted solve is neither a plan nor a failure: pose_broken_rows resumes it.
    out.interrupted = nlp->interrupted() && out.status != PlanStatus::time_limit &&
                      nlp->solution().size() == static_cast<size_t>(nlp->variable_count());
    // Past the deadline the answer is the time limit: its last iterate is not checked row by row
    // (on a problem of hundreds of thousands of rows that took 35 ms beyond the limit).
    if (out.interrupted || out.status == PlanStatus::time_limit) return out;
    if (nlp->solution().size() == static_cast<size_t>(nlp->variable_count())) {
      // The rows posed; those left out are screen()'s to check (they are not this solve's claim).
      out.violation = detail::worst_violation(problem, nlp->clearance_rows(), nlp->start_clearance(), start,
                                              nlp->previous_control(), nlp->solution().data(), nlp->steps(), kFeasibilityTolerance,
                                              nlp->posed_pairs());
      // A solve that claims success but hands back a trajectory breaking the constraints is a failure.
      if (out.violation && is_plan(out.status)) {
        out.status = PlanStatus::numerical_failure;
        out.claimed_success_but_violated = true;
      }
    } else {
      out.status = out.status == PlanStatus::time_limit ? out.status : PlanStatus::numerical_failure;
    }
    return out;
  }

  // One Ipopt solve with the requested linear solver; when armplan_ldl's step computation broke
  // down, the same solve (same starting point, same duals) once more with MUMPS, counted.
  SolveOutcome solve(const Problem& problem, const std::vector<double>& start, const SolverSettings& settings,
                     Clock::time_point deadline, detail::StartKind start_kind, bool reoptimize) {
    const LinearSolver wanted = detail::effective_linear_solver(settings);
    SolveOutcome out = solve_with(problem, start, settings, wanted, deadline, start_kind, reoptimize);
    out.solves = 1;
    const bool broke_down = detail::linear_solver_may_be_at_fault(out.ipopt) || out.claimed_success_but_violated;
    if (wanted != LinearSolver::armplan_ldl || !broke_down || out.status == PlanStatus::time_limit ||
        Clock::now() >= deadline)
      return out;
    SolveOutcome again = solve_with(problem, start, settings, LinearSolver::mumps, deadline, start_kind, false);
    again.iterations += out.iterations;
    again.solve_ms += out.solve_ms;
    again.fallbacks = out.fallbacks + 1;
    again.solves = out.solves;
    return again;
  }

  // Clearance-row screening (clearance_rows.hpp, "Screening"): a cold solve from `guess` that
  // poses only the rows the guess brings near (all of them unless settings.screen_clearance_rows),
  // completed by pose_broken_rows. `uniform_in_time` poses a pair in every step or none, so that
  // an MPC step's rows keep their layout when shifted.
  SolveOutcome solve_screened(const Problem& problem, const std::vector<double>& start, int steps,
                              const detail::TerminalWeights& terminal, const std::vector<double>& guess,
                              const SolverSettings& settings, Clock::time_point deadline, bool uniform_in_time,
                              const std::vector<double>& previous_control = {}) {
    nlp->configure(problem, steps, terminal, settings.obstacle_margin_m);
    if (!previous_control.empty()) nlp->set_previous_control(previous_control);
    std::vector<char> posed;
    // The seed's formulation poses every row: its plans stay the seed's, to the bit.
    if (settings.screen_clearance_rows && !is_seed_formulation(problem)) {
      nlp->set_start(start);
      posed = detail::screened_rows(nlp->clearance_rows(),
                                    detail::pair_slacks(problem, nlp->clearance_rows(), nlp->start_clearance(), start,
                                                        guess.data(), steps),
                                    uniform_in_time);
      nlp->pose_rows(posed);
    }
    nlp->set_initial_guess(guess);
    SolveOutcome out;
    {
      // The watch is for this first solve alone (it refers to this frame's `posed`): cleared
      // however the solve ends, before pose_broken_rows poses other rows.
      struct WatchScope {
        detail::ShootingNlp& nlp;
        ~WatchScope() { nlp.set_barrier_watch({}); }
      } watch_scope{*nlp};
      if (!posed.empty()) {
        // A screened solve whose iterate, once the barrier is low, already breaks rows left out
        // is likely to converge to a point that breaks them too, which pose_broken_rows would
        // reject after the solve's last iterations: it is stopped there and resumed with those
        // rows at once (docs/performance.md, "Screened rows": 46 -> 35 Ipopt iterations on the
        // seed). A guess, not a claim: where the optimum would have kept those rows, the resumed
        // solve finds it with them posed; what is returned is checked against every row either way.
        nlp->set_barrier_watch([&, steps](const double* z, double mu) {
          if (mu > kWatchRowsBelowMu) return false;
          const std::vector<double> slack =
              detail::pair_slacks(problem, nlp->clearance_rows(), nlp->start_clearance(), start, z, steps);
          for (size_t i = 0; i < slack.size(); ++i)
            if (!posed[i] && slack[i] < -kFeasibilityTolerance) return true;
          return false;
        });
      }
      out = solve(problem, start, settings, deadline, detail::StartKind::cold, false);
    }
    return pose_broken_rows(problem, start, steps, settings, deadline, uniform_in_time, out);
  }

  // After a solve that left rows out: while its solution breaks one of them, poses the rows near
  // breaking and resumes from that solution (the last of kMaxScreenedSolves with every row). So a
  // plan holds every row, posed or not: the guarantee of posing them all.
  SolveOutcome pose_broken_rows(const Problem& problem, const std::vector<double>& start, int steps,
                                const SolverSettings& settings,
                                Clock::time_point deadline, bool uniform_in_time, SolveOutcome out) {
    std::vector<char> posed = nlp->posed_pairs();
    for (int solves = 1; (is_plan(out.status) || out.interrupted) && !posed.empty(); ++solves) {
      const std::vector<double> slack = detail::pair_slacks(problem, nlp->clearance_rows(), nlp->start_clearance(),
                                                            start, nlp->solution().data(), steps);
      if (!detail::pose_broken(nlp->clearance_rows(), slack, uniform_in_time, posed) && !out.interrupted) break;
      if (solves + 1 >= kMaxScreenedSolves) posed.clear();
      const std::vector<double> guess = nlp->solution(), z_lower = nlp->z_lower(), z_upper = nlp->z_upper();
      const std::vector<double> lambda = nlp->lambda_of_every_row();
      nlp->pose_rows(posed);
      nlp->set_initial_guess(guess);
      nlp->set_initial_duals(z_lower, z_upper, nlp->lambda_of_posed_rows(lambda));
      SolveOutcome next = solve(problem, start, settings, deadline, detail::StartKind::resumed, false);
      next.iterations += out.iterations;
      next.solve_ms += out.solve_ms;
      next.fallbacks += out.fallbacks;
      next.solves += out.solves;
      next.interrupted_solves += out.interrupted_solves + (out.interrupted ? 1 : 0);
      out = next;
    }
    return out;
  }

  // One NLP -- a direct plan, or an MPC rollout's first step -- solved from each guess; the
  // cheapest plan wins, and on_better(candidate) runs each time one takes the lead (while the NLP
  // still holds its solution). The time limit ends the starts: a plan found before it stands, and
  // only without one is the time limit the outcome. Otherwise, without a plan, infeasibility is
  // reported over other failures (it says the most about the request), else the first failure.
  struct StartsOutcome {
    SolveOutcome chosen;  // the winner's solve, or the failure to report
    bool have_plan = false;
    int chosen_start = -1;
    std::vector<StartReport> reports;
    // Set when every start failed and staying at rest breaks a clearance row of the first step:
    // the start is nearer a body than the padding its samples need (explain_rest_breaks).
    std::optional<ConstraintViolation> rest_breaks;
    int iterations = 0, fallbacks = 0, solves = 0, interrupted_solves = 0;
    double solve_ms = 0.0;
  };
  template <class OnBetter>
  StartsOutcome best_of_starts(const Problem& problem, const std::vector<double>& start, int steps,
                               const detail::TerminalWeights& terminal, const std::vector<detail::InitialGuess>& guesses,
                               const SolverSettings& settings, Clock::time_point deadline, bool uniform_in_time,
                               OnBetter&& on_better) {
    StartsOutcome r;
    bool have_failure = false;
    double best_cost = 0.0;
    const int n = problem.arm.joint_count();
    auto try_start = [&](const detail::InitialGuess& guess, const SolverSettings& with) {
      const SolveOutcome o = solve_screened(problem, start, steps, terminal, guess.z, with, deadline, uniform_in_time);
      r.iterations += o.iterations;
      r.solve_ms += o.solve_ms;
      r.fallbacks += o.fallbacks;
      r.solves += o.solves;
      r.interrupted_solves += o.interrupted_solves;
      StartReport report{guess.name, o.status, detail::ipopt_status_name(o.ipopt), o.iterations, 0.0, o.solve_ms};
      if (is_plan(o.status)) {
        PlanResult candidate;
        // Clearances are the winner's only (plan_direct): the cost decides.
        detail::fill_trajectory(candidate, problem, controls_of(nlp->solution(), n, steps), terminal, false);
        report.cost = candidate.cost;
        if (!r.have_plan || candidate.cost < best_cost) {
          best_cost = candidate.cost;
          r.have_plan = true;
          r.chosen = o;
          r.chosen_start = static_cast<int>(r.reports.size());
          on_better(std::move(candidate));
        }
      } else if (!r.have_plan && (o.status == PlanStatus::time_limit || !have_failure ||
                                  (o.status == PlanStatus::infeasible && r.chosen.status != PlanStatus::infeasible))) {
        r.chosen = o;
        have_failure = true;
      }
      r.reports.push_back(std::move(report));
      return o.status;
    };
    for (const detail::InitialGuess& guess : guesses)
      if (try_start(guess, settings) == PlanStatus::time_limit) return r;
    // Every start failed, short of the time limit. Screening poses only the rows a guess brings
    // near, so a first solve can cut through obstacles it never saw, and the solve resumed with
    // their rows, started deep inside them, end "locally infeasible" (an independent sweep: 10 of
    // 200 random PUMA problems, in each of which the arm could have stayed where it was). Where
    // the arm may stay at rest (zero controls break no row), one more start from there with every
    // row posed: a point that satisfies every constraint from Ipopt's first iteration. Where it
    // may and still no plan is found, the problem is not infeasible: the solver failed (or ran out
    // of time, which that start may take).
    if (r.have_plan || !settings.screen_clearance_rows || is_seed_formulation(problem) || Clock::now() >= deadline)
      return r;
    const detail::InitialGuess rest{"zero_controls_every_row", detail::zero_controls_guess(start, steps).z};
    // The NLP still holds this problem's rows and start from the last start's solve (every start
    // configures the same problem, steps and margin); posed = {} checks every row.
    if (std::optional<ConstraintViolation> broken =
            detail::worst_violation(problem, nlp->clearance_rows(), nlp->start_clearance(), start,
                                    nlp->previous_control(), rest.z.data(), steps, kFeasibilityTolerance)) {
      if (broken->step == 1 && (broken->kind == "obstacle" || broken->kind == "self_collision")) r.rest_breaks = broken;
      return r;
    }
    SolverSettings every_row = settings;
    every_row.screen_clearance_rows = false;
    try_start(rest, every_row);
    if (!r.have_plan && r.chosen.status == PlanStatus::infeasible) r.chosen.status = PlanStatus::numerical_failure;
    return r;
  }

  // An infeasible plan whose start the arm could not even stay at, by the rows of its first step:
  // the start is nearer a body than the padding of the samples after it, which assumes the
  // fastest motion the limits allow (docs/design.md, automatic_padding_limit). Said, so that the
  // refusal points at what to change.
  static void explain_rest_breaks(PlanResult& r, const std::optional<ConstraintViolation>& v) {
    if (!v || r.status != PlanStatus::infeasible) return;
    std::ostringstream msg;
    msg << "; staying at the start breaks a clearance row too (sphere " << v->body << " must keep " << v->amount
        << " m more from " << (v->kind == "obstacle" ? "obstacle " : "sphere ") << v->index
        << " than the start has: the padding between its samples, for the fastest motion, is wider): a start "
           "farther from it, or more collision.substeps";
    r.message += msg.str();
  }

  PlanResult plan_direct(const PlanRequest& request, Clock::time_point t_begin, Clock::time_point deadline);
  PlanResult plan_mpc(const PlanRequest& request, Clock::time_point t_begin, Clock::time_point deadline);
};

Planner::Planner() : impl_(std::make_unique<Impl>()) {}
Planner::~Planner() = default;

PlanResult Planner::Impl::plan_direct(const PlanRequest& request, Clock::time_point t_begin,
                                      Clock::time_point deadline) {
  const Problem& problem = request.problem;
  const int steps = direct_horizon_steps(request.direct.terminal_time_s, problem.dt_s);
  const detail::TerminalWeights terminal = detail::direct_terminal_weights(problem);
  PlanResult best;
  const std::vector<detail::InitialGuess> guesses = detail::initial_guesses(
      problem, problem.start_rad, steps, request.solver.starting_strategy, request.solver.max_starts);
  StartsOutcome starts = best_of_starts(problem, problem.start_rad, steps, terminal, guesses, request.solver, deadline,
                                        false, [&](PlanResult candidate) { best = std::move(candidate); });
  best.method = Method::direct;
  best.dt_s = problem.dt_s;
  best.status = starts.chosen.status;
  best.ipopt_status = detail::ipopt_status_name(starts.chosen.ipopt);
  if (starts.have_plan) {
    best.chosen_start = starts.chosen_start;
    detail::fill_motion_clearances(best, problem);
  } else {
    best.violation = starts.chosen.violation;
    detail::describe_failure(best, best.ipopt_status.c_str());
    explain_rest_breaks(best, starts.rest_breaks);
  }
  best.iterations = starts.iterations;
  best.solve_ms = starts.solve_ms;
  best.linear_solver_fallbacks = starts.fallbacks;
  best.solves = starts.solves;
  best.interrupted_solves = starts.interrupted_solves;
  best.starts = std::move(starts.reports);
  best.total_ms = ms_since(t_begin);
  return best;
}

PlanResult Planner::Impl::plan_mpc(const PlanRequest& request, Clock::time_point t_begin, Clock::time_point deadline) {
  const Problem& problem = request.problem;
  const MpcSettings& mpc = request.mpc;
  const int n = problem.arm.joint_count();
  const int horizon = mpc.horizon;
  const detail::TerminalWeights terminal = detail::mpc_terminal_weights(problem, mpc.terminal_weight);
  PlanResult result;
  result.method = Method::mpc;
  result.dt_s = problem.dt_s;

  std::vector<std::vector<double>> executed;
  std::vector<double> state = problem.start_rad;
  // Eq. 15, and with a target orientation its error too.
  const std::optional<Eigen::Matrix3d> target_rotation =
      problem.target_orientation ? std::optional<Eigen::Matrix3d>(problem.target_orientation->toRotationMatrix())
                                 : std::nullopt;
  ChainPoses poses;
  auto at_target = [&](const std::vector<double>& q) {
    JointVector v = Eigen::Map<const Eigen::VectorXd>(q.data(), n);
    if ((end_effector_position(problem.arm.chain, v) - problem.target_m).norm() >= mpc.stop_distance_m) return false;
    if (!target_rotation) return true;
    walk_chain_poses(problem.arm.chain, v, poses);
    return orientation_error_rad(poses, *target_rotation) < mpc.stop_angle_rad;
  };
  bool reached = at_target(state);
  // The adopted solution of the last step, primal and dual (in the layout of every row), and the
  // rows it posed, to warm-start the next.
  std::vector<double> previous_z, previous_zl, previous_zu, previous_lambda;
  std::vector<char> previous_posed;
  auto adopt = [&]() {
    previous_z = nlp->solution();
    previous_zl = nlp->z_lower();
    previous_zu = nlp->z_upper();
    previous_lambda = nlp->lambda_of_every_row();
    previous_posed = nlp->posed_pairs();
  };
  const size_t stage_vars = static_cast<size_t>(2 * n);
  bool failed = false;
  SolveOutcome failure;
  std::optional<ConstraintViolation> rest_breaks;  // step 0's, as best_of_starts found it

  for (int step = 0; !reached && step < mpc.max_steps; ++step) {
    SolveOutcome out;
    if (step == 0) {
      // The first step has no previous solution: it gets the starting strategy, best cost wins.
      const std::vector<detail::InitialGuess> guesses = detail::initial_guesses(
          problem, state, horizon, request.solver.starting_strategy, request.solver.max_starts);
      StartsOutcome starts = best_of_starts(problem, state, horizon, terminal, guesses, request.solver, deadline, true,
                                            [&](const PlanResult&) { adopt(); });
      result.linear_solver_fallbacks += starts.fallbacks;
      result.solves += starts.solves;
      result.interrupted_solves += starts.interrupted_solves;
      result.starts = std::move(starts.reports);
      result.chosen_start = starts.chosen_start;
      rest_breaks = starts.rest_breaks;
      out = starts.chosen;
      out.iterations = starts.iterations;
      out.solve_ms = starts.solve_ms;
    } else {
      // The adopted solve's rows (a later start of step 0 may have configured others). Pairs are
      // posed in every step of the horizon or none, so the shifted solution fits the same rows.
      const bool same_rows = nlp->posed_pairs() == previous_posed;
      if (!same_rows) nlp->pose_rows(previous_posed);
      nlp->set_previous_control(executed.back());
      nlp->set_initial_guess(shifted(previous_z, stage_vars));
      const bool duals = mpc.warm_start_duals && !previous_lambda.empty();
      if (duals) {
        nlp->set_initial_duals(shifted(previous_zl, stage_vars), shifted(previous_zu, stage_vars),
                               nlp->lambda_of_posed_rows(shifted(previous_lambda, static_cast<size_t>(nlp->stage_rows()))));
      }
      out = solve(problem, state, request.solver, deadline, duals ? detail::StartKind::shifted : detail::StartKind::cold, same_rows);
      out = pose_broken_rows(problem, state, horizon, request.solver, deadline, true, out);
      result.linear_solver_fallbacks += out.fallbacks;
      result.solves += out.solves;
      result.interrupted_solves += out.interrupted_solves;
      if (!is_plan(out.status) && out.status != PlanStatus::time_limit) {
        // A warm start that lost its way is retried once from scratch before the step is given up.
        const SolveOutcome cold = solve_screened(problem, state, horizon, terminal,
                                                 detail::zero_controls_guess(state, horizon).z, request.solver,
                                                 deadline, true, executed.back());
        result.linear_solver_fallbacks += cold.fallbacks;
        result.solves += cold.solves;
        result.interrupted_solves += cold.interrupted_solves;
        const int iterations = out.iterations + cold.iterations;
        const double ms = out.solve_ms + cold.solve_ms;
        out = cold;
        out.iterations = iterations;
        out.solve_ms = ms;
      }
      if (is_plan(out.status)) adopt();
    }
    result.iterations += out.iterations;
    result.solve_ms += out.solve_ms;
    if (!is_plan(out.status)) {
      failed = true;
      failure = out;
      result.failed_step = step;
      result.ipopt_status = detail::ipopt_status_name(out.ipopt);
      break;
    }
    result.step_iterations.push_back(out.iterations);
    result.step_solve_ms.push_back(out.solve_ms);
    result.ipopt_status = detail::ipopt_status_name(out.ipopt);
    std::vector<double> control(previous_z.begin(), previous_z.begin() + n);
    for (int j = 0; j < n; ++j) state[static_cast<size_t>(j)] += problem.dt_s * control[static_cast<size_t>(j)];
    executed.push_back(std::move(control));
    reached = at_target(state);
    if (Clock::now() >= deadline && !reached && step + 1 < mpc.max_steps) {
      failed = true;
      failure = SolveOutcome{};
      failure.status = PlanStatus::time_limit;
      result.failed_step = step + 1;
      break;
    }
  }
  detail::fill_trajectory(result, problem, executed, detail::TerminalWeights{});
  if (failed) {
    result.status = failure.status == PlanStatus::optimal ? PlanStatus::numerical_failure : failure.status;
    result.violation = failure.violation;
    detail::describe_failure(result, result.ipopt_status.c_str());
    if (result.failed_step == 0) explain_rest_breaks(result, rest_breaks);
    std::ostringstream msg;
    msg << "mpc step " << result.failed_step << ": " << result.message;
    result.message = msg.str();
  } else {
    result.reached = reached;
    result.status = reached ? PlanStatus::reached : PlanStatus::step_limit;
  }
  result.total_ms = ms_since(t_begin);
  return result;
}

PlanResult Planner::plan(const PlanRequest& request) {
  const Clock::time_point t_begin = Clock::now();
  if (std::optional<PlanResult> refused = check_request(request)) {
    refused->total_ms = ms_since(t_begin);
    return *refused;
  }
  if (!impl_->ipopt_ready) {
    PlanResult r;
    r.method = request.method;
    r.status = PlanStatus::numerical_failure;
    r.message = "Ipopt could not be initialised";
    return r;
  }
  const auto limit = std::chrono::duration<double, std::milli>(request.solver.time_limit_ms);
  const Clock::time_point deadline = t_begin + std::chrono::duration_cast<Clock::duration>(limit);
  PlanResult r = request.method == Method::direct ? impl_->plan_direct(request, t_begin, deadline)
                                                  : impl_->plan_mpc(request, t_begin, deadline);
  r.linear_solver = detail::effective_linear_solver(request.solver);
  if (r.iterations > 0) {
    r.clearance_rows = impl_->nlp->posed_clearance_rows();
    Ipopt::Index n = 0, m = 0, nnz_jac = 0, nnz_h = 0;
    Ipopt::TNLP::IndexStyleEnum style;
    impl_->nlp->get_nlp_info(n, m, nnz_jac, nnz_h, style);
    r.nlp_variables = n;
    r.nlp_rows = m;
    r.kkt_nonzeros = nnz_jac + nnz_h + n + m;
  }
  return r;
}

}  // namespace armplan
