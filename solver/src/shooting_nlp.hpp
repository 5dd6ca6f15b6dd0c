#pragma once
// The multiple-shooting NLP of Eq. 13 (direct, N = K) and Eq. 14 (one MPC step, N = H) for Ipopt.
//
// Variables, stage by stage: z = [a_0, X_1, a_1, X_2, ..., a_{N-1}, X_N] (2n per stage), so the
// KKT matrix is block-banded in time. Constraints, stage by stage: n dynamics rows
// X_{k+1} - X_k - dt a_k = 0 (X_0 is data: for k = 0 the row is X_1 - dt a_0 with bounds X_0, so a
// new start changes bounds only); with acceleration limits A, n rows a_k - a_{k-1} in [-A dt, A dt]
// (for k = 0 the row is a_0 with bounds previous control +- A dt, likewise data); then the clearance rows of the step (clearance_rows.hpp): for
// each sample and each (body, obstacle) pair, the obstacle's constraint function of the body's centre
// bounded below. At the steps only, a sample is X_{k+1} itself (the seed's rows, unchanged); along
// the motion, sample j is q = X_k + s_j dt a_k, s_j = (j + 1) / M, so its rows touch X_k and a_k.
// The sparsity pattern depends on the shape alone (n, N, rows); values are filled in place.
//
// Soft-minimum rows. A screened solve (configure's or pose_rows' `posed` not empty) along the motion
// poses each posed pair's samples in a step as one row: with s_i = (g_i - b_i) / scale_i the
// normalised slack of sample i (g_i its function, b_i its bound; scale_i = 2 sqrt(b_i) for spheres
// and self pairs, so that s_i is about the distance beyond the required one, in m; 1 for planes and
// boxes), the row is
//   S = -(1/beta) log sum_i exp(-beta s_i) >= 0,  beta = kSoftMinSharpnessPerM.
// S <= min_i s_i, so S >= 0 implies every sample's own row: the guarantee of collision.hpp holds
// as with a row per sample. It is conservative by at most log(n)/beta (n samples tied at the
// minimum: a body at rest or sliding along an obstacle; 2.1 mm for n = 8), by about nothing where
// one sample is nearest. It keeps the rows' sparsity (every sample of step k touches X_k and a_k),
// and has exact derivatives: grad S = sum_i w_i grad s_i, w_i = exp(-beta s_i) / sum, and
// Hess S = sum_i w_i Hess s_i - beta sum_i w_i (grad s_i - grad S)(grad s_i - grad S)'.
// On the seed it takes the direct plan from 29 to 21 Ipopt iterations and 292 rows to 76
// (docs/performance.md). With every row posed (an empty selection) each sample is its own row, as
// the planner's last resorts (every row, and from rest with every row) need: there the arm may stay
// next to an obstacle, within log(n)/beta of it, where a soft minimum would not let it.

#include <IpTNLP.hpp>
#include <chrono>
#include <functional>
#include <vector>

#include "armplan/solver/problem.hpp"
#include "clearance_rows.hpp"
#include "trajectory.hpp"

namespace armplan::detail {

// beta of the soft-minimum rows (1/m). Measured on the seed (docs/performance.md): 300 / 1000 /
// 3000 / 10000 gave 24 / 21 / 26 / 27 Ipopt iterations (a sharper minimum curves more).
inline constexpr double kSoftMinSharpnessPerM = 1000.0;

class ShootingNlp : public Ipopt::TNLP {
 public:
  using Clock = std::chrono::steady_clock;

  // The problem must outlive the solves. `terminal` weighs the last state (trajectory.hpp). `posed` (steps x pairs of make_clearance_rows, index
  // k * pairs + p) says which pairs get their rows in step k; empty poses every row. Returns true
  // when the shape (and so the sparsity) is unchanged from the previous configuration.
  bool configure(const Problem& problem, int steps, const TerminalWeights& terminal, double margin_m,
                 const std::vector<char>& posed = {});
  // Poses another selection of the same clearance rows (as configure's `posed`), keeping the rest
  // of the configuration: a new sparsity pattern, not new rows. Precondition: configure() was called.
  void pose_rows(const std::vector<char>& posed);
  // X_0 of this solve. Precondition: configure() was called.
  void set_start(const std::vector<double>& start_rad);
  // With acceleration limits: the joint velocities before a_0 (configure sets zeros, the arm at
  // rest; an MPC step sets the control applied last), which bound a_0 within A dt of them.
  void set_previous_control(const std::vector<double>& control_rad_s) { previous_control_ = control_rad_s; }
  const std::vector<double>& previous_control() const { return previous_control_; }
  void set_initial_guess(const std::vector<double>& z) { guess_z_ = z; }
  // Multipliers for a warm start (sizes: 2nN, 2nN, rows); empty vectors disable.
  void set_initial_duals(std::vector<double> z_lower, std::vector<double> z_upper, std::vector<double> lambda);
  // Called in the solves that follow at the first iteration after each barrier update (mu
  // lowered), with the new mu and Ipopt's current iterate (2nN values); returning true stops the
  // solve there (Ipopt's User_Requested_Stop; interrupted() is then true and solution() is that
  // iterate, with its multipliers). Empty: never called. Each solve (set_deadline) starts afresh.
  void set_barrier_watch(std::function<bool(const double* z, double mu)> watch) {
    watch_ = std::move(watch);
    interrupted_ = false;
    last_mu_ = -1.0;
  }
  bool interrupted() const { return interrupted_; }
  void set_deadline(Clock::time_point deadline) {
    deadline_ = deadline;
    deadline_hit_ = false;
    interrupted_ = false;
    last_mu_ = -1.0;
  }

  int variable_count() const { return 2 * n_ * steps_; }
  int row_count() const { return row_begin_.back(); }
  // Rows of a stage (dynamics, acceleration and clearance). Precondition: every row is posed
  // (configure's `posed` empty), so that every stage has the same rows.
  int stage_rows() const { return lead_rows_ + rows_.rows_per_step(); }
  // Clearance rows posed to Ipopt (all of rows_ unless configure was given a selection).
  int posed_clearance_rows() const { return row_count() - steps_ * lead_rows_; }
  const ClearanceRows& clearance_rows() const { return rows_; }
  const std::vector<double>& start_clearance() const { return start_clearance_; }
  // The last solve's constraint multipliers in the layout of every row posed (stage_rows() per
  // stage; 0 for rows that were not), and back: such multipliers in this configuration's layout.
  std::vector<double> lambda_of_every_row() const;
  std::vector<double> lambda_of_posed_rows(const std::vector<double>& every_row) const;
  // configure's `posed` (empty: every row).
  const std::vector<char>& posed_pairs() const { return posed_mask_; }
  int joints() const { return n_; }
  int steps() const { return steps_; }
  bool deadline_passed() const { return deadline_hit_; }

  // Final iterate of the last solve (also set when Ipopt fails).
  const std::vector<double>& solution() const { return x_; }
  const std::vector<double>& z_lower() const { return z_lower_; }
  const std::vector<double>& z_upper() const { return z_upper_; }
  const std::vector<double>& lambda() const { return lambda_; }

  // TNLP
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                          Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Index nele_jac,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index m,
              const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number* z_L,
                         const Ipopt::Number* z_U, Ipopt::Index m, const Ipopt::Number* g,
                         const Ipopt::Number* lambda, Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu, Ipopt::Number d_norm,
                             Ipopt::Number regularization_size, Ipopt::Number alpha_du, Ipopt::Number alpha_pr,
                             Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

 private:
  void update_kinematics(const Ipopt::Number* x);
  const Eigen::Vector3d& stage_weight(int k) const;  // weight diagonal on X_{k+1}
  double orientation_weight(int k) const;            // weight on X_{k+1}'s orientation cost
  // Joint angles of sample j of step k, and its weight sigma = s_j dt on a_k (0 at the steps).
  JointVector sample_configuration(const Ipopt::Number* x, int k, int j, double& sigma) const;
  // True when body b is the end-effector point, whose rows at the steps reuse the state's kinematics.
  bool is_end_effector_point(int body) const;
  // A self-collision row's two centres and their Jacobians at the configuration in `poses`.
  struct SelfRow {
    const CollisionBody* a = nullptr;
    const CollisionBody* b = nullptr;
    Eigen::Vector3d position_a, position_b, apart;
    Jacobian jacobian_a, jacobian_b;
  };
  SelfRow self_row(const ClearancePair& pair, const ChainPoses& poses) const;
  // The chain's poses at sample `ordinal` (the sample's place in update_kinematics' walk over the
  // posed samples) of the current x: walked there once, read again by eval_h.
  const ChainPoses& sample_poses(int ordinal, const JointVector& q);
  // Calls visit(g, first, end) for each grid point g of step k with posed rows: positions
  // first..end-1 of posed_[k] (grid-major, so each grid point's rows are consecutive).
  template <class Visit>
  void for_each_posed_sample(int k, Visit&& visit) const;

  const Problem* problem_ = nullptr;
  int n_ = 0, steps_ = 0;
  int lead_rows_ = 0;  // rows of a stage before its clearance rows: n dynamics (+ n acceleration)
  bool acceleration_ = false;
  std::vector<double> previous_control_;
  ClearanceRows rows_;
  // Per step: the posed clearance rows, as indices into the step's full layout (rows_), ascending.
  std::vector<std::vector<int>> posed_;
  std::vector<char> posed_mask_;
  std::vector<int> row_begin_;   // per step (and one past the last): its first row in Ipopt's g
  std::vector<int> row_pair_;    // per row of the full layout of a step: its pair
  std::vector<int> row_grid_;    // ... and its grid point
  std::vector<double> start_clearance_;  // per pair, at X_0
  std::vector<double> row_bound_;        // per step and clearance row: lower bound of its function
  // Per clearance row at the current x: its value and gradient in the sample's joint angles.
  std::vector<double> row_value_;
  std::vector<JointVector> row_gradient_;
  ChainPoses poses_;
  // Per posed sample (in visiting order) of the x update_kinematics last saw: its chain poses, and
  // whether they were walked there. eval_h's x is that x (Ipopt's new_x), so it reads them rather
  // than walking the chain again (each walk of the seed's PUMA: ~1.3 k instructions, ~5% of a plan).
  std::vector<ChainPoses> sample_poses_;
  std::vector<char> sample_walked_;
  bool samples_current_ = false;  // false from configure()/pose_rows()/set_start() until update_kinematics
  // eval_h's accumulators (kept to reuse their storage).
  std::vector<JointMatrix> hessian_x_, hessian_a_, hessian_c_;
  std::vector<Eigen::Vector3d> ee_metric_, ee_contraction_;
  Eigen::Vector3d running_weight_, terminal_weight_;  // dt * Q, and the terminal diagonal
  // With a target orientation: its rotation, dt * weights.orientation and the terminal weight, and
  // per state X_{k+1} its orientation cost (value, gradient, Hessian) at the current x.
  std::optional<Eigen::Matrix3d> target_rotation_;
  double running_orientation_ = 0.0, terminal_orientation_ = 0.0;
  std::vector<OrientationCost> orientation_;
  std::vector<double> velocity_cost_;                 // dt * R
  std::vector<double> start_;
  std::vector<double> guess_z_, guess_z_lower_, guess_z_upper_, guess_lambda_;
  double constant_cost_ = 0.0;  // dt * e_0' Q e_0: X_0 is data

  // Per-state kinematics at the current x, computed once per new x.
  std::vector<Eigen::Vector3d> position_;
  std::vector<Jacobian> jacobian_;

  std::function<bool(const double*, double)> watch_;
  bool interrupted_ = false;
  double last_mu_ = -1.0;
  std::vector<double> watch_x_;

  Clock::time_point deadline_ = Clock::time_point::max();
  bool deadline_hit_ = false;
  // Ipopt's start (its first evaluations of a large problem, hundreds of milliseconds before any
  // intermediate callback) cannot be stopped from the callback: an evaluation of values past the
  // deadline fails instead (Ipopt then ends the solve, or cuts its step back until it does).
  bool past_deadline() {
    if (Clock::now() < deadline_) return false;
    deadline_hit_ = true;
    return true;
  }

  std::vector<double> x_, z_lower_, z_upper_, lambda_;

  // Soft-minimum rows (along the motion, screened: a `posed` selection): per step, groups of the
  // posed rows, one group and one Ipopt row per posed pair.
  bool aggregate_ = false;
  std::vector<std::vector<int>> group_members_;  // per step: positions in posed_[k], group by group
  std::vector<std::vector<int>> group_start_;    // per step: offsets of its groups in group_members_[k], and the end
  std::vector<double> row_scale_;                // per step and clearance row: s_i's divisor (m for spheres)
  std::vector<double> sample_lambda_;            // eval_h: per posed row of a step, its share of the multiplier
  // Per step at the current x: each group's soft minimum, and its members' weights (in
  // group_members_'s order).
  std::vector<std::vector<double>> group_value_, member_weight_;
  std::vector<double> sample_multiplier_;  // per step and clearance row: the last solution's, per sample
  int clearance_rows_of(int k) const {
    return aggregate_ ? static_cast<int>(group_start_[static_cast<size_t>(k)].size()) - 1
                      : static_cast<int>(posed_[static_cast<size_t>(k)].size());
  }
  // Soft minimum of group gi of step k from the current row values, and its members' weights.
  double group_softmin(int k, int gi, double* weights) const;
  // Calls visit(position in posed_[k], row in the full layout, weight, sigma) for each member of
  // group gi of step k whose weight at the current x is not 0.
  template <class Visit>
  void for_each_weighted_member(int k, int gi, Visit&& visit) const;
};

}  // namespace armplan::detail
