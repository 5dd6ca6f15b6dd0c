#include "shooting_nlp.hpp"

#include <cmath>

namespace armplan::detail {
namespace {
constexpr double kInfinity = 2e19;  // Ipopt's default nlp_upper_bound_inf is 1e19
}

bool ShootingNlp::configure(const Problem& problem, int steps, const Eigen::Vector3d& terminal_diagonal,
                            double margin_m) {
  const int n = problem.arm.joint_count();
  const int obstacle_count = static_cast<int>(problem.obstacles.size());
  const bool same_shape = n == n_ && steps == steps_ && obstacle_count == obstacle_count_;
  problem_ = &problem;
  n_ = n;
  steps_ = steps;
  obstacle_count_ = obstacle_count;
  for (int m = 0; m < 3; ++m) running_weight_[m] = problem.dt_s * problem.weights.Q[static_cast<size_t>(m)];
  terminal_weight_ = terminal_diagonal;
  velocity_cost_.assign(static_cast<size_t>(n), problem.dt_s);
  for (size_t j = 0; j < problem.weights.R.size(); ++j) velocity_cost_[j] = problem.dt_s * problem.weights.R[j];
  obstacle_bound_.clear();
  for (const Obstacle& o : problem.obstacles) obstacle_bound_.push_back((o.radius_m + margin_m) * (o.radius_m + margin_m));
  position_.resize(static_cast<size_t>(steps));
  jacobian_.resize(static_cast<size_t>(steps));
  deadline_ = Clock::time_point::max();
  deadline_hit_ = false;
  guess_z_lower_.clear();
  guess_z_upper_.clear();
  guess_lambda_.clear();
  set_start(problem.start_rad);
  return same_shape;
}

void ShootingNlp::set_start(const std::vector<double>& start_rad) {
  start_ = start_rad;
  JointVector q0 = Eigen::Map<const Eigen::VectorXd>(start_.data(), n_);
  const Eigen::Vector3d e0 = end_effector_position(problem_->arm.chain, q0) - problem_->target_m;
  constant_cost_ = e0.dot(running_weight_.cwiseProduct(e0));
}

void ShootingNlp::set_initial_duals(std::vector<double> z_lower, std::vector<double> z_upper,
                                    std::vector<double> lambda) {
  guess_z_lower_ = std::move(z_lower);
  guess_z_upper_ = std::move(z_upper);
  guess_lambda_ = std::move(lambda);
}

const Eigen::Vector3d& ShootingNlp::stage_weight(int k) const {
  return k + 1 == steps_ ? terminal_weight_ : running_weight_;
}

bool ShootingNlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                               IndexStyleEnum& index_style) {
  n = variable_count();
  m = row_count();
  nnz_jac_g = steps_ * 2 * n_ + (steps_ - 1) * n_ + steps_ * obstacle_count_ * n_;
  nnz_h_lag = steps_ * (n_ + n_ * (n_ + 1) / 2);
  index_style = C_STYLE;
  return true;
}

bool ShootingNlp::get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index,
                                  Ipopt::Number* g_l, Ipopt::Number* g_u) {
  const Arm& arm = problem_->arm;
  for (int k = 0; k < steps_; ++k) {
    Ipopt::Number* a_l = x_l + 2 * n_ * k;
    Ipopt::Number* a_u = x_u + 2 * n_ * k;
    for (int j = 0; j < n_; ++j) {
      const size_t uj = static_cast<size_t>(j);
      a_l[j] = arm.velocity_min_rad_s[uj];
      a_u[j] = arm.velocity_max_rad_s[uj];
      a_l[n_ + j] = arm.joint_min_rad[uj];
      a_u[n_ + j] = arm.joint_max_rad[uj];
    }
    const int row0 = k * (n_ + obstacle_count_);
    for (int j = 0; j < n_; ++j) {
      const double rhs = k == 0 ? start_[static_cast<size_t>(j)] : 0.0;
      g_l[row0 + j] = rhs;
      g_u[row0 + j] = rhs;
    }
    for (int i = 0; i < obstacle_count_; ++i) {
      g_l[row0 + n_ + i] = obstacle_bound_[static_cast<size_t>(i)];
      g_u[row0 + n_ + i] = kInfinity;
    }
  }
  return true;
}

bool ShootingNlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                                     Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) {
  if (init_x) {
    if (guess_z_.size() != static_cast<size_t>(n)) return false;
    std::copy(guess_z_.begin(), guess_z_.end(), x);
  }
  if (init_z) {
    if (guess_z_lower_.size() != static_cast<size_t>(n) || guess_z_upper_.size() != static_cast<size_t>(n)) return false;
    std::copy(guess_z_lower_.begin(), guess_z_lower_.end(), z_L);
    std::copy(guess_z_upper_.begin(), guess_z_upper_.end(), z_U);
  }
  if (init_lambda) {
    if (guess_lambda_.size() != static_cast<size_t>(m)) return false;
    std::copy(guess_lambda_.begin(), guess_lambda_.end(), lambda);
  }
  return true;
}

void ShootingNlp::update_kinematics(const Ipopt::Number* x) {
  for (int k = 0; k < steps_; ++k) {
    JointVector q = Eigen::Map<const Eigen::VectorXd>(x + 2 * n_ * k + n_, n_);
    KinematicsWithDerivatives kin = end_effector_derivatives(problem_->arm.chain, q);
    position_[static_cast<size_t>(k)] = kin.position;
    jacobian_[static_cast<size_t>(k)] = kin.jacobian;
  }
}

bool ShootingNlp::eval_f(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) {
  if (new_x) update_kinematics(x);
  double f = constant_cost_;
  for (int k = 0; k < steps_; ++k) {
    const Ipopt::Number* a = x + 2 * n_ * k;
    for (int j = 0; j < n_; ++j) f += velocity_cost_[static_cast<size_t>(j)] * a[j] * a[j];
    const Eigen::Vector3d e = position_[static_cast<size_t>(k)] - problem_->target_m;
    f += e.dot(stage_weight(k).cwiseProduct(e));
  }
  obj_value = f;
  return true;
}

bool ShootingNlp::eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) {
  if (new_x) update_kinematics(x);
  for (int k = 0; k < steps_; ++k) {
    const Ipopt::Number* a = x + 2 * n_ * k;
    Ipopt::Number* g = grad_f + 2 * n_ * k;
    for (int j = 0; j < n_; ++j) g[j] = 2.0 * velocity_cost_[static_cast<size_t>(j)] * a[j];
    const Eigen::Vector3d we = 2.0 * stage_weight(k).cwiseProduct(position_[static_cast<size_t>(k)] - problem_->target_m);
    Eigen::Map<Eigen::VectorXd>(g + n_, n_) = jacobian_[static_cast<size_t>(k)].transpose() * we;
  }
  return true;
}

bool ShootingNlp::eval_g(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Index, Ipopt::Number* g) {
  if (new_x) update_kinematics(x);
  for (int k = 0; k < steps_; ++k) {
    const Ipopt::Number* a = x + 2 * n_ * k;
    const Ipopt::Number* next = a + n_;
    Ipopt::Number* row = g + k * (n_ + obstacle_count_);
    for (int j = 0; j < n_; ++j) {
      row[j] = next[j] - problem_->dt_s * a[j];
      if (k > 0) row[j] -= x[2 * n_ * (k - 1) + n_ + j];
    }
    for (int i = 0; i < obstacle_count_; ++i)
      row[n_ + i] = (position_[static_cast<size_t>(k)] - problem_->obstacles[static_cast<size_t>(i)].center_m).squaredNorm();
  }
  return true;
}

bool ShootingNlp::eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Index, Ipopt::Index,
                             Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  // The order of entries below is the same in both branches: structure and values stay in step.
  int e = 0;
  if (values == nullptr) {
    for (int k = 0; k < steps_; ++k) {
      const int row0 = k * (n_ + obstacle_count_);
      const int a0 = 2 * n_ * k, x0 = a0 + n_, prev0 = a0 - n_;
      for (int j = 0; j < n_; ++j) {
        iRow[e] = row0 + j, jCol[e++] = x0 + j;
        iRow[e] = row0 + j, jCol[e++] = a0 + j;
        if (k > 0) iRow[e] = row0 + j, jCol[e++] = prev0 + j;
      }
      for (int i = 0; i < obstacle_count_; ++i)
        for (int j = 0; j < n_; ++j) iRow[e] = row0 + n_ + i, jCol[e++] = x0 + j;
    }
    return true;
  }
  if (new_x) update_kinematics(x);
  for (int k = 0; k < steps_; ++k) {
    for (int j = 0; j < n_; ++j) {
      values[e++] = 1.0;
      values[e++] = -problem_->dt_s;
      if (k > 0) values[e++] = -1.0;
    }
    const Jacobian& jac = jacobian_[static_cast<size_t>(k)];
    for (int i = 0; i < obstacle_count_; ++i) {
      const Eigen::Vector3d d = 2.0 * (position_[static_cast<size_t>(k)] - problem_->obstacles[static_cast<size_t>(i)].center_m);
      for (int j = 0; j < n_; ++j) values[e++] = d.dot(jac.col(j));
    }
  }
  return true;
}

bool ShootingNlp::eval_h(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index,
                         const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
                         Ipopt::Number* values) {
  int e = 0;
  if (values == nullptr) {
    for (int k = 0; k < steps_; ++k) {
      const int a0 = 2 * n_ * k, x0 = a0 + n_;
      for (int j = 0; j < n_; ++j) iRow[e] = a0 + j, jCol[e++] = a0 + j;
      for (int r = 0; r < n_; ++r)
        for (int c = 0; c <= r; ++c) iRow[e] = x0 + r, jCol[e++] = x0 + c;
    }
    return true;
  }
  if (new_x) update_kinematics(x);
  for (int k = 0; k < steps_; ++k) {
    for (int j = 0; j < n_; ++j) values[e++] = 2.0 * obj_factor * velocity_cost_[static_cast<size_t>(j)];
    // Objective sigma * e'We and constraints lambda_i * ||T - c_i||^2 are both squared norms of
    // T(X) shifted: their Hessians share the form 2 (J' D J + sum_m w_m d2T_m).
    const Eigen::Vector3d& p = position_[static_cast<size_t>(k)];
    const Eigen::Vector3d& w = stage_weight(k);
    Eigen::Vector3d metric = obj_factor * w;
    Eigen::Vector3d contraction = obj_factor * w.cwiseProduct(p - problem_->target_m);
    const Ipopt::Number* lam = lambda + k * (n_ + obstacle_count_) + n_;
    for (int i = 0; i < obstacle_count_; ++i) {
      metric.array() += lam[i];
      contraction += lam[i] * (p - problem_->obstacles[static_cast<size_t>(i)].center_m);
    }
    JointVector q = Eigen::Map<const Eigen::VectorXd>(x + 2 * n_ * k + n_, n_);
    const Jacobian& jac = jacobian_[static_cast<size_t>(k)];
    JointMatrix h = jac.transpose() * metric.asDiagonal() * jac;
    h += end_effector_hessian_contracted(problem_->arm.chain, q, contraction);
    for (int r = 0; r < n_; ++r)
      for (int c = 0; c <= r; ++c) values[e++] = 2.0 * h(r, c);
  }
  return true;
}

void ShootingNlp::finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                                    const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                                    const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number,
                                    const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  solver_return_ = status;
  x_.assign(x, x + n);
  z_lower_.assign(z_L, z_L + n);
  z_upper_.assign(z_U, z_U + n);
  lambda_.assign(lambda, lambda + m);
}

bool ShootingNlp::intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number, Ipopt::Number,
                                        Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                        Ipopt::Number, Ipopt::Index, const Ipopt::IpoptData*,
                                        Ipopt::IpoptCalculatedQuantities*) {
  // Ipopt 3.11 has no wall-clock limit of a solve (max_cpu_time counts from the application's
  // first solve, and is wall time with armplan's clocks, ipopt_clocks.cpp): stop from here.
  if (Clock::now() >= deadline_) {
    deadline_hit_ = true;
    return false;
  }
  return true;
}

}  // namespace armplan::detail
