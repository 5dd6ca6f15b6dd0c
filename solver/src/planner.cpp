#include "armplan/solver/planner.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>
#include <string>

#include "initial_guess.hpp"
#include "shooting_nlp.hpp"
#include "trajectory.hpp"

// Ipopt 3.11's linear-solver loader (libipopt, declared in coin/HSLLoader.h, which needs Ipopt's
// configuration macros): we load libhsl.so once ourselves, because the loader's statics are not
// synchronised and two Ipopt instances in two threads would otherwise race on the first load.
extern "C" {
int LSL_loadHSL(const char* libname, char* msgbuf, int msglen);
int LSL_isMA27available();
}

namespace armplan {
namespace {

// Empty when Ipopt can use armplan's libhsl.so (MA27 entry points), else why not. Loaded once
// per process, thread-safely.
const std::string& armplan_ldl_unavailable() {
  static const std::string reason = []() -> std::string {
    if (LSL_isMA27available()) return {};
    char buffer[512] = "unknown error";
    if (LSL_loadHSL(nullptr, buffer, static_cast<int>(sizeof buffer)) != 0)
      return std::string("libhsl.so could not be loaded: ") + buffer;
    if (!LSL_isMA27available()) return "libhsl.so lacks the MA27 entry points";
    return {};
  }();
  return reason;
}

// MUMPS (Debian's, sequential) keeps global state: two solves in two threads of one process crash.
// Every MUMPS solve holds this lock, so a Planner is safe in threads whatever its linear solver; in
// a single-threaded process (the server's workers) it is never contended.
std::mutex& mumps_lock() {
  static std::mutex m;
  return m;
}

// The Ipopt outcomes that a broken step computation ends in (a factorisation that failed, a
// singular system inertia correction could not fix, NaNs out of a solve): these are repeated with
// MUMPS. Ipopt answers a fatal factorisation error by entering its restoration phase, whose own
// factorisations fail too, so Restoration_Failed is among them; it can also be the problem's own
// doing, and then the repeat costs a second failing solve (within the same time limit).
bool linear_solver_may_be_at_fault(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Invalid_Number_Detected:
    case Ipopt::Internal_Error:
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::NonIpopt_Exception_Thrown:
    case Ipopt::Insufficient_Memory:
      return true;
    default:
      return false;
  }
}

}  // namespace

const std::string& armplan_ldl_unavailable_reason() { return armplan_ldl_unavailable(); }

namespace {

LinearSolver effective_linear_solver(const SolverSettings& settings) {
  if (settings.linear_solver == LinearSolver::armplan_ldl && !armplan_ldl_unavailable().empty())
    return LinearSolver::mumps;
  return settings.linear_solver;
}

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

const char* ipopt_status_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "Internal_Error";
}

PlanStatus plan_status_of(Ipopt::ApplicationReturnStatus s, bool deadline_passed) {
  if (deadline_passed) return PlanStatus::time_limit;
  switch (s) {
    case Ipopt::Solve_Succeeded: return PlanStatus::optimal;
    case Ipopt::Solved_To_Acceptable_Level: return PlanStatus::acceptable;
    case Ipopt::Infeasible_Problem_Detected: return PlanStatus::infeasible;
    case Ipopt::Maximum_Iterations_Exceeded: return PlanStatus::iteration_limit;
    case Ipopt::Maximum_CpuTime_Exceeded: return PlanStatus::time_limit;
    default: return PlanStatus::numerical_failure;
  }
}

// Tolerance for the post-solve check of the returned trajectory: Ipopt stops with constraint
// violations near its tolerance, and anything far above it is not a plan whatever Ipopt says.
constexpr double kFeasibilityTolerance = 1e-6;

// The unscaled constraint violation Ipopt may stop at: obstacle rows are in squared metres
// (r^2 - |T - p|^2), so 1e-8 there is ~5e-8 / r in distance, well inside kFeasibilityTolerance
// for every radius above a few millimetres.
constexpr double kIpoptConstraintViolation = 1e-8;

// Ipopt's compl_inf_tol, which the planner leaves at its default: the complementarity a solve must
// reach whatever tol is, and so a floor of the barrier parameter.
constexpr double kComplementarityTolerance = 1e-4;

// Solves of one screened plan (or MPC step) at most; the last poses every row.
constexpr int kMaxScreenedSolves = 4;

// Steps an NLP needs before MUMPS may order its KKT system with PORD. PORD, as MUMPS calls it,
// ends the process (exit from orderMinPriority: "no valid number of stages in multisector")
// whenever the graph it is handed is complete: it merges indistinguishable vertices -- all the
// vertices of a complete graph -- into one, always builds a two-stage multisector (its own "fewer
// than 100 nodes: no separators" fallback runs only at a message level MUMPS never sets), and
// refuses a graph with fewer vertices than stages. The graph is MUMPS's compressed one, where each
// 2x2 pivot of its matching (two adjacent vertices) is one node; it is complete, for instance, for
// one joint and one step, for fixed velocities (Ipopt removes fixed variables) and one step, and
// for one joint, fixed velocities and two steps. Our KKT graph is banded in time: a vertex
// (variable, row or slack) of step k touches steps k - 1 to k + 1 only, so a merged pair spans at
// most two steps, and from 5 steps on no node of the first step is adjacent to one of the last:
// the graph is never complete, whatever MUMPS matches. Shorter problems are ordered with AMD, a
// minimum-degree ordering like the one PORD means for small graphs. PORD was measured
// (docs/performance.md) on the seed's direct plan (K = 26), on K = 201 and on the seed's MPC
// horizon of 10.
constexpr int kMinStepsForPord = 5;

struct SolveOutcome {
  Ipopt::ApplicationReturnStatus ipopt = Ipopt::Internal_Error;
  PlanStatus status = PlanStatus::numerical_failure;
  int iterations = 0;
  double solve_ms = 0.0;
  std::optional<ConstraintViolation> violation;
  int fallbacks = 0;  // solves repeated with MUMPS after armplan_ldl failed
  int solves = 0;     // Ipopt solves (not counting those repeats)
  bool claimed_success_but_violated = false;
};

// How a solve starts. cold: Ipopt's own initialisation from the guess. shifted: an MPC step from
// the previous step's shifted solution and multipliers. resumed: the same problem's last solution
// and multipliers, with rows that it broke now posed (Impl::pose_broken_rows).
enum class StartKind { cold, shifted, resumed };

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
  // What the options list holds now: options persist in the application, so a solve whose options
  // are those of the last one (every warm MPC step) does not set them again (~2% of a warm step).
  struct OptionsKey {
    double tolerance;
    int max_iterations;
    LinearSolver linear_solver;
    StartKind start;
    bool pord;
    bool operator==(const OptionsKey& o) const {
      return tolerance == o.tolerance && max_iterations == o.max_iterations &&
             linear_solver == o.linear_solver && start == o.start && pord == o.pord;
    }
  };
  std::optional<OptionsKey> options_set;

  Impl() {
    // No console journal: Ipopt must never print to a server's or the CLI's stdout.
    app = new Ipopt::IpoptApplication(false);
    // An empty name: never read ./ipopt.opt from whatever directory we were started in.
    ipopt_ready = app->Initialize("") == Ipopt::Solve_Succeeded;
    nlp = new detail::ShootingNlp();
  }

  void set_options(const SolverSettings& s, LinearSolver linear_solver, StartKind start, int steps) {
    const bool pord = steps >= kMinStepsForPord;
    const OptionsKey key{s.tolerance, s.max_iterations, linear_solver, start, pord};
    if (options_set && *options_set == key) return;
    options_set = key;
    // Options persist in a reused application: every solve sets all that it relies on.
    Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
    o->SetNumericValue("tol", s.tolerance);
    // Ipopt's own absolute test on the unscaled constraint violation (1e-4 by default, 0.01 for
    // "acceptable") must be stricter than the planner's check of the returned trajectory
    // (kFeasibilityTolerance): otherwise, at a loose tol, Ipopt reports success on a point that the
    // check rejects, and the step is counted as a linear-solver fallback and solved three times
    // (measured on the seed's MPC rollout at tol 1e-3: 88 such steps in 129).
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

  // One Ipopt solve with the given linear solver.
  SolveOutcome solve_with(const Problem& problem, const std::vector<double>& start, const SolverSettings& settings,
                          LinearSolver linear_solver, Clock::time_point deadline, StartKind start_kind,
                          bool reoptimize) {
    SolveOutcome out;
    nlp->set_start(start);
    nlp->set_deadline(deadline);
    set_options(settings, linear_solver, start_kind, nlp->steps());
    reoptimize = reoptimize && built_with == linear_solver;
    std::unique_lock<std::mutex> lock(mumps_lock(), std::defer_lock);
    if (linear_solver == LinearSolver::mumps) lock.lock();
    const Clock::time_point t0 = Clock::now();
    out.ipopt = reoptimize ? app->ReOptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)))
                           : app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    out.solve_ms = ms_since(t0);
    if (lock.owns_lock()) lock.unlock();
    built_with = linear_solver;
    Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    out.iterations = IsValid(stats) ? stats->IterationCount() : 0;
    out.status = plan_status_of(out.ipopt, nlp->deadline_passed() || Clock::now() >= deadline);
    if (nlp->solution().size() == static_cast<size_t>(nlp->variable_count())) {
      // The rows posed; those left out are screen()'s to check (they are not this solve's claim).
      out.violation = detail::worst_violation(problem, nlp->clearance_rows(), nlp->start_clearance(), start,
                                              nlp->solution().data(), nlp->steps(), kFeasibilityTolerance,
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
                     Clock::time_point deadline, StartKind start_kind, bool reoptimize) {
    const LinearSolver wanted = effective_linear_solver(settings);
    SolveOutcome out = solve_with(problem, start, settings, wanted, deadline, start_kind, reoptimize);
    out.solves = 1;
    const bool broke_down = linear_solver_may_be_at_fault(out.ipopt) || out.claimed_success_but_violated;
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
                              const Eigen::Vector3d& terminal, const std::vector<double>& guess,
                              const SolverSettings& settings, Clock::time_point deadline, bool uniform_in_time) {
    nlp->configure(problem, steps, terminal, settings.obstacle_margin_m);
    std::vector<char> posed;
    // The seed's formulation poses every row: its plans stay the seed's, to the bit.
    const bool seed_formulation =
        problem.collision.model == CollisionModel::end_effector && !problem.collision.continuous;
    if (settings.screen_clearance_rows && !seed_formulation) {
      nlp->set_start(start);
      posed = detail::screened_rows(nlp->clearance_rows(),
                                    detail::pair_slacks(problem, nlp->clearance_rows(), nlp->start_clearance(), start,
                                                        guess.data(), steps),
                                    uniform_in_time);
      nlp->pose_rows(posed);
    }
    nlp->set_initial_guess(guess);
    const SolveOutcome out = solve(problem, start, settings, deadline, StartKind::cold, false);
    return pose_broken_rows(problem, start, steps, settings, deadline, uniform_in_time, out);
  }

  // After a solve that left rows out: while its solution breaks one of them, poses the rows near
  // breaking and resumes from that solution (the last of kMaxScreenedSolves with every row). So a
  // plan holds every row, posed or not: the guarantee of posing them all.
  SolveOutcome pose_broken_rows(const Problem& problem, const std::vector<double>& start, int steps,
                                const SolverSettings& settings,
                                Clock::time_point deadline, bool uniform_in_time, SolveOutcome out) {
    std::vector<char> posed = nlp->posed_pairs();
    for (int solves = 1; is_plan(out.status) && !posed.empty(); ++solves) {
      const std::vector<double> slack = detail::pair_slacks(problem, nlp->clearance_rows(), nlp->start_clearance(),
                                                            start, nlp->solution().data(), steps);
      if (!detail::pose_broken(nlp->clearance_rows(), slack, uniform_in_time, posed)) break;
      if (solves + 1 >= kMaxScreenedSolves) posed.clear();
      const std::vector<double> guess = nlp->solution(), z_lower = nlp->z_lower(), z_upper = nlp->z_upper();
      const std::vector<double> lambda = nlp->lambda_of_every_row();
      nlp->pose_rows(posed);
      nlp->set_initial_guess(guess);
      nlp->set_initial_duals(z_lower, z_upper, nlp->lambda_of_posed_rows(lambda));
      SolveOutcome next = solve(problem, start, settings, deadline, StartKind::resumed, false);
      next.iterations += out.iterations;
      next.solve_ms += out.solve_ms;
      next.fallbacks += out.fallbacks;
      next.solves += out.solves;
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
    int iterations = 0, fallbacks = 0, solves = 0;
    double solve_ms = 0.0;
  };
  template <class OnBetter>
  StartsOutcome best_of_starts(const Problem& problem, const std::vector<double>& start, int steps,
                               const Eigen::Vector3d& terminal, const std::vector<detail::InitialGuess>& guesses,
                               const SolverSettings& settings, Clock::time_point deadline, bool uniform_in_time,
                               OnBetter&& on_better) {
    StartsOutcome r;
    bool have_failure = false;
    double best_cost = 0.0;
    const int n = problem.arm.joint_count();
    for (size_t g = 0; g < guesses.size(); ++g) {
      const SolveOutcome o = solve_screened(problem, start, steps, terminal, guesses[g].z, settings, deadline, uniform_in_time);
      r.iterations += o.iterations;
      r.solve_ms += o.solve_ms;
      r.fallbacks += o.fallbacks;
      r.solves += o.solves;
      StartReport report{guesses[g].name, o.status, ipopt_status_name(o.ipopt), o.iterations, 0.0, o.solve_ms};
      if (is_plan(o.status)) {
        PlanResult candidate;
        detail::fill_trajectory(candidate, problem, controls_of(nlp->solution(), n, steps), terminal);
        report.cost = candidate.cost;
        if (!r.have_plan || candidate.cost < best_cost) {
          best_cost = candidate.cost;
          r.have_plan = true;
          r.chosen = o;
          r.chosen_start = static_cast<int>(g);
          on_better(std::move(candidate));
        }
      } else if (!r.have_plan && (o.status == PlanStatus::time_limit || !have_failure ||
                                  (o.status == PlanStatus::infeasible && r.chosen.status != PlanStatus::infeasible))) {
        r.chosen = o;
        have_failure = true;
      }
      r.reports.push_back(std::move(report));
      if (o.status == PlanStatus::time_limit) break;
    }
    return r;
  }

  PlanResult plan_direct(const PlanRequest& request, Clock::time_point t_begin, Clock::time_point deadline);
  PlanResult plan_mpc(const PlanRequest& request, Clock::time_point t_begin, Clock::time_point deadline);
};

Planner::Planner() : impl_(std::make_unique<Impl>()) {}
Planner::~Planner() = default;

namespace {

void describe_failure(PlanResult& r, const char* ipopt_status) {
  std::ostringstream msg;
  switch (r.status) {
    case PlanStatus::infeasible: msg << "no feasible plan: Ipopt reports the problem locally infeasible"; break;
    case PlanStatus::iteration_limit: msg << "Ipopt did not converge within max_iterations"; break;
    case PlanStatus::time_limit: msg << "the time limit passed before a plan was found"; break;
    default: msg << "the solver failed (" << ipopt_status << ")"; break;
  }
  if (r.violation) {
    msg << "; most violated constraint: " << r.violation->kind << " at step " << r.violation->step << ", index "
        << r.violation->index << ", by " << r.violation->amount;
  }
  r.message = msg.str();
}

}  // namespace

PlanResult Planner::Impl::plan_direct(const PlanRequest& request, Clock::time_point t_begin,
                                      Clock::time_point deadline) {
  const Problem& problem = request.problem;
  const int steps = direct_horizon_steps(request.direct.terminal_time_s, problem.dt_s);
  const Eigen::Vector3d terminal = Eigen::Map<const Eigen::Vector3d>(problem.weights.Q_terminal.data());
  PlanResult best;
  const std::vector<detail::InitialGuess> guesses = detail::initial_guesses(
      problem, problem.start_rad, steps, request.solver.starting_strategy, request.solver.max_starts);
  StartsOutcome starts = best_of_starts(problem, problem.start_rad, steps, terminal, guesses, request.solver, deadline,
                                        false, [&](PlanResult candidate) { best = std::move(candidate); });
  best.method = Method::direct;
  best.dt_s = problem.dt_s;
  best.status = starts.chosen.status;
  best.ipopt_status = ipopt_status_name(starts.chosen.ipopt);
  if (starts.have_plan) {
    best.chosen_start = starts.chosen_start;
  } else {
    best.violation = starts.chosen.violation;
    describe_failure(best, best.ipopt_status.c_str());
  }
  best.iterations = starts.iterations;
  best.solve_ms = starts.solve_ms;
  best.linear_solver_fallbacks = starts.fallbacks;
  best.solves = starts.solves;
  best.starts = std::move(starts.reports);
  best.total_ms = ms_since(t_begin);
  return best;
}

PlanResult Planner::Impl::plan_mpc(const PlanRequest& request, Clock::time_point t_begin, Clock::time_point deadline) {
  const Problem& problem = request.problem;
  const MpcSettings& mpc = request.mpc;
  const int n = problem.arm.joint_count();
  const int horizon = mpc.horizon;
  const Eigen::Vector3d terminal =
      mpc.terminal_weight * Eigen::Map<const Eigen::Vector3d>(problem.weights.Q_terminal.data());
  PlanResult result;
  result.method = Method::mpc;
  result.dt_s = problem.dt_s;

  std::vector<std::vector<double>> executed;
  std::vector<double> state = problem.start_rad;
  auto distance_of = [&](const std::vector<double>& q) {
    JointVector v = Eigen::Map<const Eigen::VectorXd>(q.data(), n);
    return (end_effector_position(problem.arm.chain, v) - problem.target_m).norm();
  };
  bool reached = distance_of(state) < mpc.stop_distance_m;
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
      result.starts = std::move(starts.reports);
      result.chosen_start = starts.chosen_start;
      out = starts.chosen;
      out.iterations = starts.iterations;
      out.solve_ms = starts.solve_ms;
    } else {
      // The adopted solve's rows (a later start of step 0 may have configured others). Pairs are
      // posed in every step of the horizon or none, so the shifted solution fits the same rows.
      const bool same_rows = nlp->posed_pairs() == previous_posed;
      if (!same_rows) nlp->pose_rows(previous_posed);
      nlp->set_initial_guess(shifted(previous_z, stage_vars));
      const bool duals = mpc.warm_start_duals && !previous_lambda.empty();
      if (duals) {
        nlp->set_initial_duals(shifted(previous_zl, stage_vars), shifted(previous_zu, stage_vars),
                               nlp->lambda_of_posed_rows(shifted(previous_lambda, static_cast<size_t>(nlp->stage_rows()))));
      }
      out = solve(problem, state, request.solver, deadline, duals ? StartKind::shifted : StartKind::cold, same_rows);
      out = pose_broken_rows(problem, state, horizon, request.solver, deadline, true, out);
      result.linear_solver_fallbacks += out.fallbacks;
      result.solves += out.solves;
      if (!is_plan(out.status) && out.status != PlanStatus::time_limit) {
        // A warm start that lost its way is retried once from scratch before the step is given up.
        const SolveOutcome cold = solve_screened(problem, state, horizon, terminal,
                                                 detail::zero_controls_guess(state, horizon).z, request.solver,
                                                 deadline, true);
        result.linear_solver_fallbacks += cold.fallbacks;
        result.solves += cold.solves;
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
      result.ipopt_status = ipopt_status_name(out.ipopt);
      break;
    }
    result.step_iterations.push_back(out.iterations);
    result.step_solve_ms.push_back(out.solve_ms);
    result.ipopt_status = ipopt_status_name(out.ipopt);
    std::vector<double> control(previous_z.begin(), previous_z.begin() + n);
    for (int j = 0; j < n; ++j) state[static_cast<size_t>(j)] += problem.dt_s * control[static_cast<size_t>(j)];
    executed.push_back(std::move(control));
    reached = distance_of(state) < mpc.stop_distance_m;
    if (Clock::now() >= deadline && !reached && step + 1 < mpc.max_steps) {
      failed = true;
      failure = SolveOutcome{};
      failure.status = PlanStatus::time_limit;
      result.failed_step = step + 1;
      break;
    }
  }
  detail::fill_trajectory(result, problem, executed, Eigen::Vector3d::Zero());
  if (failed) {
    result.status = failure.status == PlanStatus::optimal ? PlanStatus::numerical_failure : failure.status;
    result.violation = failure.violation;
    describe_failure(result, result.ipopt_status.c_str());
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
  r.linear_solver = effective_linear_solver(request.solver);
  if (r.iterations > 0) r.clearance_rows = impl_->nlp->row_count() - impl_->nlp->steps() * impl_->nlp->joints();
  return r;
}

}  // namespace armplan
