#include "shooting_nlp.hpp"

#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <IpOrigIpoptNLP.hpp>
#include <IpTNLPAdapter.hpp>
#include <cmath>

namespace armplan::detail {
namespace {
constexpr double kInfinity = 2e19;  // Ipopt's default nlp_upper_bound_inf is 1e19
}

bool ShootingNlp::configure(const Problem& problem, int steps, const TerminalWeights& terminal,
                            double margin_m, const std::vector<char>& posed) {
  const int n = problem.arm.joint_count();
  ClearanceRows rows = make_clearance_rows(problem, margin_m);
  const int per_step = rows.rows_per_step();
  row_pair_.assign(static_cast<size_t>(per_step), 0);
  row_grid_.assign(static_cast<size_t>(per_step), 0);
  for (int g = 0; g < rows.samples_per_step; ++g) {
    const std::vector<int>& at = rows.pairs_at[static_cast<size_t>(g)];
    for (size_t i = 0; i < at.size(); ++i) {
      const size_t r = static_cast<size_t>(rows.row_offset[static_cast<size_t>(g)]) + i;
      row_pair_[r] = at[i];
      row_grid_[r] = g;
    }
  }
  const bool same_kind = n == n_ && steps == steps_ && rows.continuous == rows_.continuous &&
                         !problem.arm.acceleration_max_rad_s2.empty() == acceleration_;
  const std::vector<std::vector<int>> previous = std::move(posed_);
  const bool previous_aggregate = aggregate_;
  problem_ = &problem;
  n_ = n;
  steps_ = steps;
  acceleration_ = !problem.arm.acceleration_max_rad_s2.empty();
  lead_rows_ = acceleration_ ? 2 * n : n;
  previous_control_.assign(static_cast<size_t>(n), 0.0);
  rows_ = std::move(rows);
  pose_rows(posed);
  const bool same_shape = same_kind && previous == posed_ && previous_aggregate == aggregate_;
  for (int m = 0; m < 3; ++m) running_weight_[m] = problem.dt_s * problem.weights.Q[static_cast<size_t>(m)];
  terminal_weight_ = terminal.position;
  target_rotation_.reset();
  if (problem.target_orientation) target_rotation_ = problem.target_orientation->toRotationMatrix();
  running_orientation_ = problem.dt_s * problem.weights.orientation;
  terminal_orientation_ = terminal.orientation;
  orientation_.assign(target_rotation_ ? static_cast<size_t>(steps) : 0, OrientationCost{});
  velocity_cost_.assign(static_cast<size_t>(n), problem.dt_s);
  for (size_t j = 0; j < problem.weights.R.size(); ++j) velocity_cost_[j] = problem.dt_s * problem.weights.R[j];
  row_bound_.resize(static_cast<size_t>(steps) * static_cast<size_t>(per_step));
  row_scale_.assign(row_bound_.size(), 1.0);
  row_value_.assign(row_bound_.size(), 0.0);
  row_gradient_.assign(row_bound_.size(), JointVector::Zero(n));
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

void ShootingNlp::pose_rows(const std::vector<char>& posed) {
  samples_current_ = false;  // the posed samples, and so their order, change
  const size_t pairs = rows_.pairs.size();
  const int per_step = rows_.rows_per_step();
  posed_.assign(static_cast<size_t>(steps_), {});
  row_begin_.assign(static_cast<size_t>(steps_) + 1, 0);
  for (int k = 0; k < steps_; ++k) {
    std::vector<int>& rows_of_step = posed_[static_cast<size_t>(k)];
    for (int r = 0; r < per_step; ++r) {
      if (posed.empty() || posed[static_cast<size_t>(k) * pairs + static_cast<size_t>(row_pair_[static_cast<size_t>(r)])])
        rows_of_step.push_back(r);
    }
  }
  aggregate_ = rows_.continuous && !posed.empty();
  group_members_.assign(static_cast<size_t>(steps_), {});
  group_start_.assign(static_cast<size_t>(steps_), {0});
  group_value_.assign(static_cast<size_t>(steps_), {});
  member_weight_.assign(static_cast<size_t>(steps_), {});
  if (aggregate_) {
    // Posed rows bucketed by pair in one pass (a step's rows come grid point by grid point).
    std::vector<std::vector<int>> by_pair(pairs);
    for (int k = 0; k < steps_; ++k) {
      const std::vector<int>& rows_of_step = posed_[static_cast<size_t>(k)];
      std::vector<int>& members = group_members_[static_cast<size_t>(k)];
      std::vector<int>& start = group_start_[static_cast<size_t>(k)];
      for (std::vector<int>& bucket : by_pair) bucket.clear();
      for (size_t i = 0; i < rows_of_step.size(); ++i)
        by_pair[static_cast<size_t>(row_pair_[static_cast<size_t>(rows_of_step[i])])].push_back(static_cast<int>(i));
      for (const std::vector<int>& bucket : by_pair) {
        if (bucket.empty()) continue;
        members.insert(members.end(), bucket.begin(), bucket.end());
        start.push_back(static_cast<int>(members.size()));
      }
      group_value_[static_cast<size_t>(k)].assign(start.size() - 1, 0.0);
      member_weight_[static_cast<size_t>(k)].assign(members.size(), 0.0);
    }
  }
  for (int k = 0; k < steps_; ++k)
    row_begin_[static_cast<size_t>(k) + 1] = row_begin_[static_cast<size_t>(k)] + lead_rows_ + clearance_rows_of(k);
  posed_mask_ = posed;
}

template <class Visit>
void ShootingNlp::for_each_posed_sample(int k, Visit&& visit) const {
  const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
  for (size_t first = 0; first < posed.size();) {
    const int g = row_grid_[static_cast<size_t>(posed[first])];
    size_t end = first + 1;
    while (end < posed.size() && row_grid_[static_cast<size_t>(posed[end])] == g) ++end;
    visit(g, first, end);
    first = end;
  }
}

template <class Visit>
void ShootingNlp::for_each_weighted_member(int k, int gi, Visit&& visit) const {
  const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
  const std::vector<int>& members = group_members_[static_cast<size_t>(k)];
  const std::vector<double>& weight = member_weight_[static_cast<size_t>(k)];
  const int per_step = rows_.rows_per_step();
  const int from = group_start_[static_cast<size_t>(k)][static_cast<size_t>(gi)];
  const int to = group_start_[static_cast<size_t>(k)][static_cast<size_t>(gi) + 1];
  for (int m = from; m < to; ++m) {
    const double w = weight[static_cast<size_t>(m)];
    if (w == 0.0) continue;
    const size_t i = static_cast<size_t>(members[static_cast<size_t>(m)]);
    const int r = posed[i];
    visit(i, static_cast<size_t>(k * per_step + r), w, rows_.fraction(row_grid_[static_cast<size_t>(r)]) * problem_->dt_s);
  }
}

void ShootingNlp::set_start(const std::vector<double>& start_rad) {
  start_ = start_rad;
  samples_current_ = false;  // a step-0 sample along the motion moves with X_0
  JointVector q0 = Eigen::Map<const Eigen::VectorXd>(start_.data(), n_);
  const Eigen::Vector3d e0 = end_effector_position(problem_->arm.chain, q0) - problem_->target_m;
  constant_cost_ = e0.dot(running_weight_.cwiseProduct(e0)) + running_orientation_ * orientation_cost_at(*problem_, start_);
  // Only the first sample next to the start depends on it; every other bound is the same each solve.
  start_clearance_ = pair_clearances(*problem_, rows_, start_);
  const int per_step = rows_.rows_per_step();
  for (int k = 0; k < steps_; ++k) {
    for (int g = 0; g < rows_.samples_per_step; ++g) {
      const std::vector<int>& at = rows_.pairs_at[static_cast<size_t>(g)];
      for (size_t i = 0; i < at.size(); ++i) {
        const ClearancePair& pair = rows_.pairs[static_cast<size_t>(at[i])];
        const double required = rows_.bodies[static_cast<size_t>(pair.body)].radius_m +
                                required_clearance(*problem_, rows_, at[i], k, g, start_clearance_);
        double& bound = row_bound_[static_cast<size_t>(k * per_step + rows_.row_offset[static_cast<size_t>(g)]) + i];
        double& scale = row_scale_[static_cast<size_t>(k * per_step + rows_.row_offset[static_cast<size_t>(g)]) + i];
        if (pair.is_self()) {
          // ||p_a - p_b||^2 >= (r_a + r_b + required)^2
          const double apart = required + rows_.bodies[static_cast<size_t>(pair.other)].radius_m;
          bound = apart * apart;
          scale = 2.0 * std::max(apart, 1e-3);
        } else {
          const Obstacle& o = problem_->obstacles[static_cast<size_t>(pair.obstacle)];
          bound = constraint_lower_bound(o, required);
          scale = o.kind == Obstacle::Kind::sphere ? 2.0 * std::max(std::sqrt(std::max(bound, 0.0)), 1e-3) : 1.0;
        }
      }
    }
  }
}

std::vector<double> ShootingNlp::lambda_of_every_row() const {
  const int stage = stage_rows();
  std::vector<double> out(static_cast<size_t>(steps_ * stage), 0.0);
  if (lambda_.size() != static_cast<size_t>(row_count())) return out;
  for (int k = 0; k < steps_; ++k) {
    const int from = row_begin_[static_cast<size_t>(k)];
    for (int j = 0; j < lead_rows_; ++j) out[static_cast<size_t>(k * stage + j)] = lambda_[static_cast<size_t>(from + j)];
    const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
    if (aggregate_) {
      if (sample_multiplier_.size() != static_cast<size_t>(steps_ * rows_.rows_per_step())) continue;
      for (const int r : posed)
        out[static_cast<size_t>(k * stage + lead_rows_ + r)] =
            sample_multiplier_[static_cast<size_t>(k * rows_.rows_per_step() + r)];
      continue;
    }
    for (size_t i = 0; i < posed.size(); ++i)
      out[static_cast<size_t>(k * stage + lead_rows_ + posed[i])] = lambda_[static_cast<size_t>(from + lead_rows_) + i];
  }
  return out;
}

std::vector<double> ShootingNlp::lambda_of_posed_rows(const std::vector<double>& every_row) const {
  const int stage = stage_rows();
  std::vector<double> out(static_cast<size_t>(row_count()), 0.0);
  for (int k = 0; k < steps_; ++k) {
    const int to = row_begin_[static_cast<size_t>(k)];
    for (int j = 0; j < lead_rows_; ++j) out[static_cast<size_t>(to + j)] = every_row[static_cast<size_t>(k * stage + j)];
    const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
    if (aggregate_) {
      const std::vector<int>& start = group_start_[static_cast<size_t>(k)];
      const std::vector<int>& members = group_members_[static_cast<size_t>(k)];
      for (size_t gi = 0; gi + 1 < start.size(); ++gi)
        for (int m = start[gi]; m < start[gi + 1]; ++m) {
          const int r = posed[static_cast<size_t>(members[static_cast<size_t>(m)])];
          out[static_cast<size_t>(to + lead_rows_) + gi] +=
              every_row[static_cast<size_t>(k * stage + lead_rows_ + r)] * row_scale_[static_cast<size_t>(k * rows_.rows_per_step() + r)];
        }
      continue;
    }
    for (size_t i = 0; i < posed.size(); ++i)
      out[static_cast<size_t>(to + lead_rows_) + i] = every_row[static_cast<size_t>(k * stage + lead_rows_ + posed[i])];
  }
  return out;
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

double ShootingNlp::orientation_weight(int k) const {
  return k + 1 == steps_ ? terminal_orientation_ : running_orientation_;
}

bool ShootingNlp::is_end_effector_point(int body) const {
  const CollisionBody& b = rows_.bodies[static_cast<size_t>(body)];
  return b.frame == static_cast<int>(problem_->arm.chain.transforms.size()) && b.center_m.isZero(0.0);
}

ShootingNlp::SelfRow ShootingNlp::self_row(const ClearancePair& pair, const ChainPoses& poses) const {
  SelfRow row;
  row.a = &rows_.bodies[static_cast<size_t>(pair.body)];
  row.b = &rows_.bodies[static_cast<size_t>(pair.other)];
  row.position_a = point_position(poses, row.a->frame, row.a->center_m);
  row.position_b = point_position(poses, row.b->frame, row.b->center_m);
  row.jacobian_a = point_jacobian(poses, row.a->frame, row.position_a);
  row.jacobian_b = point_jacobian(poses, row.b->frame, row.position_b);
  row.apart = row.position_a - row.position_b;
  return row;
}

const ChainPoses& ShootingNlp::sample_poses(int ordinal, const JointVector& q) {
  const size_t i = static_cast<size_t>(ordinal);
  if (i >= sample_poses_.size()) {
    sample_poses_.resize(i + 1);
    sample_walked_.resize(i + 1, 0);
  }
  if (!sample_walked_[i]) {
    walk_chain_poses(problem_->arm.chain, q, sample_poses_[i]);
    sample_walked_[i] = 1;
  }
  return sample_poses_[i];
}

JointVector ShootingNlp::sample_configuration(const Ipopt::Number* x, int k, int j, double& sigma) const {
  if (!rows_.continuous) {
    sigma = 0.0;
    return Eigen::Map<const Eigen::VectorXd>(x + 2 * n_ * k + n_, n_);
  }
  sigma = rows_.fraction(j) * problem_->dt_s;
  const Ipopt::Number* from = k == 0 ? start_.data() : x + 2 * n_ * k - n_;
  return Eigen::Map<const Eigen::VectorXd>(from, n_) + sigma * Eigen::Map<const Eigen::VectorXd>(x + 2 * n_ * k, n_);
}

bool ShootingNlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                               IndexStyleEnum& index_style) {
  n = variable_count();
  m = row_count();
  // At the steps a clearance row touches X_{k+1}; along the motion X_k and a_k (a_0 alone).
  int clearance_entries = 0;
  for (int k = 0; k < steps_; ++k)
    clearance_entries += clearance_rows_of(k) * n_ * (rows_.continuous && k > 0 ? 2 : 1);
  nnz_jac_g = steps_ * 2 * n_ + (steps_ - 1) * n_ + clearance_entries;
  if (acceleration_) nnz_jac_g += steps_ * n_ + (steps_ - 1) * n_;
  const int triangle = n_ * (n_ + 1) / 2;
  nnz_h_lag = rows_.continuous ? steps_ * (2 * triangle) + (steps_ - 1) * n_ * n_ : steps_ * (n_ + triangle);
  index_style = C_STYLE;
  return true;
}

bool ShootingNlp::get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index,
                                  Ipopt::Number* g_l, Ipopt::Number* g_u) {
  const Arm& arm = problem_->arm;
  const int per_step = rows_.rows_per_step();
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
    const int row0 = row_begin_[static_cast<size_t>(k)];
    for (int j = 0; j < n_; ++j) {
      const double rhs = k == 0 ? start_[static_cast<size_t>(j)] : 0.0;
      g_l[row0 + j] = rhs;
      g_u[row0 + j] = rhs;
    }
    if (acceleration_) {
      for (int j = 0; j < n_; ++j) {
        const size_t uj = static_cast<size_t>(j);
        const double step = arm.acceleration_max_rad_s2[uj] * problem_->dt_s;
        const double centre = k == 0 ? previous_control_[uj] : 0.0;
        g_l[row0 + n_ + j] = centre - step;
        g_u[row0 + n_ + j] = centre + step;
      }
    }
    const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
    if (aggregate_) {
      for (int i = 0; i < clearance_rows_of(k); ++i) {
        g_l[row0 + lead_rows_ + i] = 0.0;
        g_u[row0 + lead_rows_ + i] = kInfinity;
      }
      continue;
    }
    for (size_t i = 0; i < posed.size(); ++i) {
      g_l[row0 + lead_rows_ + static_cast<int>(i)] = row_bound_[static_cast<size_t>(k * per_step + posed[i])];
      g_u[row0 + lead_rows_ + static_cast<int>(i)] = kInfinity;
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
    if (target_rotation_) {
      // One walk gives the frame's rotation for the orientation cost and the end effector too.
      walk_chain_poses(problem_->arm.chain, q, poses_);
      const int last = static_cast<int>(problem_->arm.chain.transforms.size());
      position_[static_cast<size_t>(k)] = poses_.origin.back();
      jacobian_[static_cast<size_t>(k)] = point_jacobian(poses_, last, poses_.origin.back());
      orientation_[static_cast<size_t>(k)] = orientation_cost(poses_, *target_rotation_, true);
      continue;
    }
    KinematicsWithDerivatives kin = end_effector_derivatives(problem_->arm.chain, q);
    position_[static_cast<size_t>(k)] = kin.position;
    jacobian_[static_cast<size_t>(k)] = kin.jacobian;
  }
  std::fill(sample_walked_.begin(), sample_walked_.end(), 0);
  samples_current_ = true;
  if (rows_.pairs.empty()) return;
  const int per_step = rows_.rows_per_step();
  int ordinal = 0;
  for (int k = 0; k < steps_; ++k) {
    const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
    for_each_posed_sample(k, [&](int j, size_t first, size_t end) {
      double sigma = 0.0;
      const JointVector q = sample_configuration(x, k, j, sigma);
      const int sample = ordinal++;
      const ChainPoses* poses = nullptr;
      int last_body = -1;
      Eigen::Vector3d p;
      Jacobian jac;
      for (size_t i = first; i < end; ++i) {
        const ClearancePair& pair = rows_.pairs[static_cast<size_t>(row_pair_[static_cast<size_t>(posed[i])])];
        const size_t row = static_cast<size_t>(k * per_step + posed[i]);
        if (pair.is_self()) {
          if (!poses) poses = &sample_poses(sample, q);
          const SelfRow self = self_row(pair, *poses);
          row_value_[row] = self.apart.squaredNorm();
          row_gradient_[row] = 2.0 * (self.jacobian_a - self.jacobian_b).transpose() * self.apart;
          continue;
        }
        if (pair.body != last_body) {
          last_body = pair.body;
          if (!rows_.continuous && is_end_effector_point(pair.body)) {
            p = position_[static_cast<size_t>(k)];
            jac = jacobian_[static_cast<size_t>(k)];
          } else {
            if (!poses) poses = &sample_poses(sample, q);
            const CollisionBody& b = rows_.bodies[static_cast<size_t>(pair.body)];
            p = point_position(*poses, b.frame, b.center_m);
            jac = point_jacobian(*poses, b.frame, p);
          }
        }
        const ConstraintFunction f = constraint_function(problem_->obstacles[static_cast<size_t>(pair.obstacle)], p);
        row_value_[row] = f.value;
        row_gradient_[row] = jac.transpose() * f.gradient;
      }
    });
  }
  if (!aggregate_) return;
  for (int k = 0; k < steps_; ++k) {
    const std::vector<int>& start = group_start_[static_cast<size_t>(k)];
    std::vector<double>& value = group_value_[static_cast<size_t>(k)];
    std::vector<double>& weight = member_weight_[static_cast<size_t>(k)];
    for (size_t gi = 0; gi + 1 < start.size(); ++gi)
      value[gi] = group_softmin(k, static_cast<int>(gi), weight.data() + start[gi]);
  }
}

bool ShootingNlp::eval_f(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) {
  if (past_deadline()) return false;
  if (new_x) update_kinematics(x);
  double f = constant_cost_;
  for (int k = 0; k < steps_; ++k) {
    const Ipopt::Number* a = x + 2 * n_ * k;
    for (int j = 0; j < n_; ++j) f += velocity_cost_[static_cast<size_t>(j)] * a[j] * a[j];
    const Eigen::Vector3d e = position_[static_cast<size_t>(k)] - problem_->target_m;
    f += e.dot(stage_weight(k).cwiseProduct(e));
    if (target_rotation_) f += orientation_weight(k) * orientation_[static_cast<size_t>(k)].value;
  }
  obj_value = f;
  return true;
}

bool ShootingNlp::eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) {
  if (past_deadline()) return false;
  if (new_x) update_kinematics(x);
  for (int k = 0; k < steps_; ++k) {
    const Ipopt::Number* a = x + 2 * n_ * k;
    Ipopt::Number* g = grad_f + 2 * n_ * k;
    for (int j = 0; j < n_; ++j) g[j] = 2.0 * velocity_cost_[static_cast<size_t>(j)] * a[j];
    const Eigen::Vector3d we = 2.0 * stage_weight(k).cwiseProduct(position_[static_cast<size_t>(k)] - problem_->target_m);
    Eigen::Map<Eigen::VectorXd>(g + n_, n_) = jacobian_[static_cast<size_t>(k)].transpose() * we;
    if (target_rotation_)
      Eigen::Map<Eigen::VectorXd>(g + n_, n_) += orientation_weight(k) * orientation_[static_cast<size_t>(k)].gradient;
  }
  return true;
}


bool ShootingNlp::eval_g(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Index, Ipopt::Number* g) {
  if (past_deadline()) return false;
  if (new_x) update_kinematics(x);
  const int per_step = rows_.rows_per_step();
  for (int k = 0; k < steps_; ++k) {
    const Ipopt::Number* a = x + 2 * n_ * k;
    const Ipopt::Number* next = a + n_;
    Ipopt::Number* row = g + row_begin_[static_cast<size_t>(k)];
    for (int j = 0; j < n_; ++j) {
      row[j] = next[j] - problem_->dt_s * a[j];
      if (k > 0) row[j] -= x[2 * n_ * (k - 1) + n_ + j];
    }
    if (acceleration_) {
      for (int j = 0; j < n_; ++j) row[n_ + j] = a[j] - (k > 0 ? x[2 * n_ * (k - 1) + j] : 0.0);
    }
    const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
    if (aggregate_) {
      for (int gi = 0; gi < clearance_rows_of(k); ++gi) row[lead_rows_ + gi] = group_value_[static_cast<size_t>(k)][static_cast<size_t>(gi)];
      continue;
    }
    for (size_t i = 0; i < posed.size(); ++i) row[lead_rows_ + static_cast<int>(i)] = row_value_[static_cast<size_t>(k * per_step + posed[i])];
  }
  return true;
}

bool ShootingNlp::eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Index, Ipopt::Index,
                             Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  // The order of entries below is the same in both branches: structure and values stay in step.
  const int per_step = rows_.rows_per_step();
  int e = 0;
  if (values == nullptr) {
    for (int k = 0; k < steps_; ++k) {
      const int row0 = row_begin_[static_cast<size_t>(k)];
      const int a0 = 2 * n_ * k, x0 = a0 + n_, prev0 = a0 - n_;
      for (int j = 0; j < n_; ++j) {
        iRow[e] = row0 + j, jCol[e++] = x0 + j;
        iRow[e] = row0 + j, jCol[e++] = a0 + j;
        if (k > 0) iRow[e] = row0 + j, jCol[e++] = prev0 + j;
      }
      if (acceleration_) {
        for (int j = 0; j < n_; ++j) {
          iRow[e] = row0 + n_ + j, jCol[e++] = a0 + j;
          if (k > 0) iRow[e] = row0 + n_ + j, jCol[e++] = a0 - 2 * n_ + j;
        }
      }
      const int c0 = row0 + lead_rows_;
      const int posed_rows = clearance_rows_of(k);
      for (int r = 0; r < posed_rows; ++r) {
        if (!rows_.continuous) {
          for (int j = 0; j < n_; ++j) iRow[e] = c0 + r, jCol[e++] = x0 + j;
          continue;
        }
        if (k > 0)
          for (int j = 0; j < n_; ++j) iRow[e] = c0 + r, jCol[e++] = prev0 + j;
        for (int j = 0; j < n_; ++j) iRow[e] = c0 + r, jCol[e++] = a0 + j;
      }
    }
    return true;
  }
  if (past_deadline()) return false;
  if (new_x) update_kinematics(x);
  for (int k = 0; k < steps_; ++k) {
    for (int j = 0; j < n_; ++j) {
      values[e++] = 1.0;
      values[e++] = -problem_->dt_s;
      if (k > 0) values[e++] = -1.0;
    }
    if (acceleration_) {
      for (int j = 0; j < n_; ++j) {
        values[e++] = 1.0;
        if (k > 0) values[e++] = -1.0;
      }
    }
    if (aggregate_) {
      for (int gi = 0; gi < clearance_rows_of(k); ++gi) {
        JointVector gx = JointVector::Zero(n_), ga = JointVector::Zero(n_);
        for_each_weighted_member(k, gi, [&](size_t, size_t row, double w, double sigma) {
          gx += (w / row_scale_[row]) * row_gradient_[row];
          ga += (w * sigma / row_scale_[row]) * row_gradient_[row];
        });
        if (k > 0)
          for (int j = 0; j < n_; ++j) values[e++] = gx[j];
        for (int j = 0; j < n_; ++j) values[e++] = ga[j];
      }
      continue;
    }
    for (const int r : posed_[static_cast<size_t>(k)]) {
      const JointVector& grad = row_gradient_[static_cast<size_t>(k * per_step + r)];
      if (!rows_.continuous) {
        for (int j = 0; j < n_; ++j) values[e++] = grad[j];
        continue;
      }
      const double sigma = rows_.fraction(row_grid_[static_cast<size_t>(r)]) * problem_->dt_s;
      if (k > 0)
        for (int j = 0; j < n_; ++j) values[e++] = grad[j];
      for (int j = 0; j < n_; ++j) values[e++] = sigma * grad[j];
    }
  }
  return true;
}

bool ShootingNlp::eval_h(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index,
                         const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
                         Ipopt::Number* values) {
  const int triangle_rows = n_;
  int e = 0;
  if (values == nullptr) {
    for (int k = 0; k < steps_; ++k) {
      const int a0 = 2 * n_ * k, x0 = a0 + n_, prev0 = a0 - n_;
      if (rows_.continuous) {
        for (int r = 0; r < n_; ++r)
          for (int c = 0; c <= r; ++c) iRow[e] = a0 + r, jCol[e++] = a0 + c;
        if (k > 0)
          for (int r = 0; r < n_; ++r)
            for (int c = 0; c < n_; ++c) iRow[e] = a0 + r, jCol[e++] = prev0 + c;
      } else {
        for (int j = 0; j < n_; ++j) iRow[e] = a0 + j, jCol[e++] = a0 + j;
      }
      for (int r = 0; r < triangle_rows; ++r)
        for (int c = 0; c <= r; ++c) iRow[e] = x0 + r, jCol[e++] = x0 + c;
    }
    return true;
  }
  if (past_deadline()) return false;
  if (new_x || !samples_current_) update_kinematics(x);
  const int pairs = static_cast<int>(rows_.pairs.size());
  int ordinal = 0;  // the samples in update_kinematics' order
  // Half Hessians (the values written are 2 h) of the clearance rows, per block: h_x[k] on X_{k+1},
  // and along the motion h_a[k] on a_k and h_c[k] on (a_k, X_k).
  hessian_x_.assign(static_cast<size_t>(steps_), JointMatrix::Zero(n_, n_));
  if (rows_.continuous) {
    hessian_a_.assign(static_cast<size_t>(steps_), JointMatrix::Zero(n_, n_));
    hessian_c_.assign(static_cast<size_t>(steps_), JointMatrix::Zero(n_, n_));
  }
  // The end effector's own rows at the steps fold into the objective's metric below (the seed's
  // formulation, computed exactly as before).
  ee_metric_.assign(static_cast<size_t>(steps_), Eigen::Vector3d::Zero());
  ee_contraction_.assign(static_cast<size_t>(steps_), Eigen::Vector3d::Zero());
  for (int k = 0; k < steps_ && pairs > 0; ++k) {
    const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
    const Ipopt::Number* lam = lambda + row_begin_[static_cast<size_t>(k)] + lead_rows_;
    if (aggregate_) {
      // Per sample: the group's multiplier times the sample's weight (over its scale); and the
      // soft minimum's own curvature, -beta lambda sum_i w_i d_i d_i' with d_i = grad c_i - grad S
      // in (X_k, a_k).
      sample_lambda_.assign(posed.size(), 0.0);
      for (int gi = 0; gi < clearance_rows_of(k); ++gi) {
        const double l = lam[gi];
        JointVector ux = JointVector::Zero(n_), ua = JointVector::Zero(n_);
        int weighed = 0;
        for_each_weighted_member(k, gi, [&](size_t i, size_t row, double w, double sigma) {
          sample_lambda_[i] = l * w / row_scale_[row];
          ux += (w / row_scale_[row]) * row_gradient_[row];
          ua += (w * sigma / row_scale_[row]) * row_gradient_[row];
          ++weighed;
        });
        if (weighed < 2 || l == 0.0) continue;
        for_each_weighted_member(k, gi, [&](size_t, size_t row, double w, double sigma) {
          const JointVector u = row_gradient_[row] / row_scale_[row];
          const JointVector dx = u - ux, da = sigma * u - ua;
          const double c = -0.5 * kSoftMinSharpnessPerM * l * w;
          if (k > 0) hessian_x_[static_cast<size_t>(k - 1)] += c * (dx * dx.transpose());
          hessian_a_[static_cast<size_t>(k)] += c * (da * da.transpose());
          hessian_c_[static_cast<size_t>(k)] += c * (da * dx.transpose());
        });
      }
      lam = sample_lambda_.data();
    }
    for_each_posed_sample(k, [&](int j, size_t first, size_t end) {
      double sigma = 0.0;
      const JointVector q = sample_configuration(x, k, j, sigma);
      const int sample = ordinal++;
      // A sample whose rows all have zero multipliers adds nothing (soft-minimum rows weigh most
      // samples 0).
      bool weighed = false;
      for (size_t r = first; r < end && !weighed; ++r) weighed = lam[r] != 0.0;
      if (!weighed) return;
      const ChainPoses* poses = nullptr;
      JointMatrix h = JointMatrix::Zero(n_, n_);
      auto pair_of = [&](size_t i) -> const ClearancePair& {
        return rows_.pairs[static_cast<size_t>(row_pair_[static_cast<size_t>(posed[i])])];
      };
      for (size_t r = first; r < end;) {
        if (pair_of(r).is_self()) {
          // lambda ||p_a - p_b||^2: Hessian 2 lambda (J_a - J_b)'(J_a - J_b) + the positions' second
          // derivatives contracted with 2 lambda (p_a - p_b), + for a and - for b (half of it in h).
          if (!poses) poses = &sample_poses(sample, q);
          const SelfRow self = self_row(pair_of(r), *poses);
          const Jacobian relative = self.jacobian_a - self.jacobian_b;
          const Eigen::Vector3d w = 2.0 * lam[r] * self.apart;
          h += lam[r] * (relative.transpose() * relative);
          h += 0.5 * (point_hessian_contracted(*poses, self.a->frame, self.position_a, w) -
                      point_hessian_contracted(*poses, self.b->frame, self.position_b, w));
          ++r;
          continue;
        }
        const int body = pair_of(r).body;
        const bool ee_at_step = !rows_.continuous && is_end_effector_point(body);
        const CollisionBody& b = rows_.bodies[static_cast<size_t>(body)];
        Eigen::Vector3d p;
        if (ee_at_step) {
          p = position_[static_cast<size_t>(k)];
        } else {
          if (!poses) poses = &sample_poses(sample, q);
          p = point_position(*poses, b.frame, b.center_m);
        }
        Eigen::Vector3d weighted_gradient = Eigen::Vector3d::Zero();
        Eigen::Matrix3d weighted_hessian = Eigen::Matrix3d::Zero();
        bool sphere_only = true;
        for (; r < end && pair_of(r).body == body; ++r) {
          const Obstacle& o = problem_->obstacles[static_cast<size_t>(pair_of(r).obstacle)];
          const double l = lam[r];
          if (ee_at_step && o.kind == Obstacle::Kind::sphere) {
            // As before this NLP knew other bodies: metric += lambda, contraction += lambda (p - c).
            ee_metric_[static_cast<size_t>(k)].array() += l;
            ee_contraction_[static_cast<size_t>(k)] += l * (p - o.center_m);
            continue;
          }
          sphere_only = false;
          const ConstraintFunction f = constraint_function(o, p);
          weighted_gradient += l * f.gradient;
          weighted_hessian += l * f.hessian;
        }
        if (sphere_only && ee_at_step) continue;
        const Jacobian jac = ee_at_step ? jacobian_[static_cast<size_t>(k)] : point_jacobian(*poses, b.frame, p);
        h += 0.5 * (jac.transpose() * weighted_hessian * jac);
        h += 0.5 * (ee_at_step ? end_effector_hessian_contracted(problem_->arm.chain, q, weighted_gradient)
                               : point_hessian_contracted(*poses, b.frame, p, weighted_gradient));
      }
      if (!rows_.continuous) {
        hessian_x_[static_cast<size_t>(k)] += h;
        return;
      }
      if (k > 0) hessian_x_[static_cast<size_t>(k - 1)] += h;
      hessian_a_[static_cast<size_t>(k)] += (sigma * sigma) * h;
      hessian_c_[static_cast<size_t>(k)] += sigma * h;
    });
  }
  for (int k = 0; k < steps_; ++k) {
    if (rows_.continuous) {
      const JointMatrix& ha = hessian_a_[static_cast<size_t>(k)];
      for (int r = 0; r < n_; ++r)
        for (int c = 0; c <= r; ++c)
          values[e++] = 2.0 * ha(r, c) + (r == c ? 2.0 * obj_factor * velocity_cost_[static_cast<size_t>(r)] : 0.0);
      if (k > 0) {
        const JointMatrix& hc = hessian_c_[static_cast<size_t>(k)];
        for (int r = 0; r < n_; ++r)
          for (int c = 0; c < n_; ++c) values[e++] = 2.0 * hc(r, c);
      }
    } else {
      for (int j = 0; j < n_; ++j) values[e++] = 2.0 * obj_factor * velocity_cost_[static_cast<size_t>(j)];
    }
    // Objective sigma * e'We and sphere rows lambda_i * ||T - c_i||^2 of the end effector at the
    // steps are both squared norms of T(X) shifted: their Hessians share the form 2 (J' D J + sum_m w_m d2T_m).
    const Eigen::Vector3d& p = position_[static_cast<size_t>(k)];
    const Eigen::Vector3d& w = stage_weight(k);
    Eigen::Vector3d metric = obj_factor * w;
    Eigen::Vector3d contraction = obj_factor * w.cwiseProduct(p - problem_->target_m);
    if (!rows_.continuous) {
      metric += ee_metric_[static_cast<size_t>(k)];
      contraction += ee_contraction_[static_cast<size_t>(k)];
    }
    JointVector q = Eigen::Map<const Eigen::VectorXd>(x + 2 * n_ * k + n_, n_);
    const Jacobian& jac = jacobian_[static_cast<size_t>(k)];
    JointMatrix h = jac.transpose() * metric.asDiagonal() * jac;
    h += end_effector_hessian_contracted(problem_->arm.chain, q, contraction);
    h += hessian_x_[static_cast<size_t>(k)];
    // The half Hessian, like the rows': values are 2 h.
    if (target_rotation_) h += (0.5 * obj_factor * orientation_weight(k)) * orientation_[static_cast<size_t>(k)].hessian;
    for (int r = 0; r < n_; ++r)
      for (int c = 0; c <= r; ++c) values[e++] = 2.0 * h(r, c);
  }
  return true;
}

double ShootingNlp::group_softmin(int k, int gi, double* weights) const {
  const std::vector<int>& posed = posed_[static_cast<size_t>(k)];
  const std::vector<int>& start = group_start_[static_cast<size_t>(k)];
  const std::vector<int>& members = group_members_[static_cast<size_t>(k)];
  const int per_step = rows_.rows_per_step();
  const int from = start[static_cast<size_t>(gi)], to = start[static_cast<size_t>(gi) + 1];
  auto slack = [&](int m) {
    const size_t row = static_cast<size_t>(k * per_step + posed[static_cast<size_t>(members[static_cast<size_t>(m)])]);
    return (row_value_[row] - row_bound_[row]) / row_scale_[row];
  };
  double low = slack(from);
  for (int m = from + 1; m < to; ++m) low = std::min(low, slack(m));
  double sum = 0.0;
  for (int m = from; m < to; ++m) {
    const double w = std::exp(-kSoftMinSharpnessPerM * (slack(m) - low));
    sum += w;
    if (weights) weights[m - from] = w;
  }
  // A weight below 1e-12 is taken as 0: the derivatives change by less than that relatively, and
  // eval_h skips what it multiplies (most samples of a step are far from its nearest one).
  if (weights)
    for (int m = from; m < to; ++m) {
      double& w = weights[m - from];
      w /= sum;
      if (w < 1e-12) w = 0.0;
    }
  return low - std::log(sum) / kSoftMinSharpnessPerM;
}

void ShootingNlp::finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                                    const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                                    const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number,
                                    const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  x_.assign(x, x + n);
  z_lower_.assign(z_L, z_L + n);
  z_upper_.assign(z_U, z_U + n);
  lambda_.assign(lambda, lambda + m);
  sample_multiplier_.clear();
  // Past the deadline nothing resumes from this solution: no more work on it.
  if (!aggregate_ || deadline_hit_) return;
  // A soft-minimum row's multiplier as its samples' own (what each would carry posed alone, in
  // their units): lambda w_i / scale_i, with the weights at this solution (the last evaluation
  // may have been a trial point).
  update_kinematics(x);
  sample_multiplier_.assign(static_cast<size_t>(steps_ * rows_.rows_per_step()), 0.0);
  for (int k = 0; k < steps_; ++k) {
    const Ipopt::Number* lam = lambda + row_begin_[static_cast<size_t>(k)] + lead_rows_;
    for (int gi = 0; gi < clearance_rows_of(k); ++gi)
      for_each_weighted_member(k, gi, [&](size_t, size_t row, double w, double) {
        sample_multiplier_[row] = lam[gi] * w / row_scale_[row];
      });
  }
}

bool ShootingNlp::intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index, Ipopt::Number, Ipopt::Number,
                                        Ipopt::Number, Ipopt::Number mu, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                        Ipopt::Number, Ipopt::Index, const Ipopt::IpoptData* ip_data,
                                        Ipopt::IpoptCalculatedQuantities* ip_cq) {
  // Ipopt 3.11 has no wall-clock limit of a solve (max_cpu_time counts from the application's
  // first solve, and is wall time with armplan's clocks, ipopt_clocks.cpp): stop from here.
  if (Clock::now() >= deadline_) {
    deadline_hit_ = true;
    return false;
  }
  // The iterate in the TNLP's own order (TNLPAdapter drops no variable here: every bound pair is
  // proper, but ResortX is the adapter's own map).
  if (watch_ && mode == Ipopt::RegularMode && last_mu_ >= 0.0 && mu < last_mu_ && ip_data != nullptr && ip_cq != nullptr) {
    auto* orig = dynamic_cast<Ipopt::OrigIpoptNLP*>(Ipopt::GetRawPtr(ip_cq->GetIpoptNLP()));
    auto* adapter = orig ? dynamic_cast<Ipopt::TNLPAdapter*>(Ipopt::GetRawPtr(orig->nlp())) : nullptr;
    if (adapter != nullptr && Ipopt::IsValid(ip_data->curr())) {
      watch_x_.resize(static_cast<size_t>(variable_count()));
      adapter->ResortX(*ip_data->curr()->x(), watch_x_.data());
      if (watch_(watch_x_.data(), mu)) {
        interrupted_ = true;
        last_mu_ = mu;
        return false;
      }
    }
  }
  if (mode == Ipopt::RegularMode) last_mu_ = mu;
  return true;
}

}  // namespace armplan::detail
