#pragma once
// What the NLP finite-difference tests compare (tests/solver/collision_test.cpp,
// self_collision_test.cpp).

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "shooting_nlp.hpp"

namespace armplan::testing {

// The NLP's Jacobian and Lagrangian Hessian (obj_factor f + lambda'g) at a seeded random point,
// assembled dense, and the Lagrangian's gradient anywhere: what the finite-difference tests compare.
struct NlpProbe {
  // `control_scale` multiplies the random joint velocities a_k (small: a step's samples nearly tie).
  NlpProbe(detail::ShootingNlp& probed, unsigned seed, double factor, double control_scale = 1.0)
      : nlp(probed), obj_factor(factor) {
    Ipopt::TNLP::IndexStyleEnum style;
    nlp.get_nlp_info(nv, m, nnz_j, nnz_h, style);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-0.8, 0.8);
    x.resize(static_cast<size_t>(nv));
    lambda.resize(static_cast<size_t>(m));
    for (double& v : x) v = u(rng);
    const int n = nlp.joints();
    for (int i = 0; i < nv; ++i)
      if (i % (2 * n) < n) x[static_cast<size_t>(i)] *= control_scale;
    for (double& v : lambda) v = u(rng);
    jr.resize(static_cast<size_t>(nnz_j)), jc.resize(static_cast<size_t>(nnz_j));
    std::vector<Ipopt::Index> hr(static_cast<size_t>(nnz_h)), hc(static_cast<size_t>(nnz_h));
    std::vector<double> jv(static_cast<size_t>(nnz_j)), hv(static_cast<size_t>(nnz_h));
    nlp.eval_jac_g(nv, x.data(), true, m, nnz_j, jr.data(), jc.data(), nullptr);
    nlp.eval_jac_g(nv, x.data(), true, m, nnz_j, nullptr, nullptr, jv.data());
    nlp.eval_h(nv, x.data(), true, obj_factor, m, lambda.data(), true, nnz_h, hr.data(), hc.data(), nullptr);
    nlp.eval_h(nv, x.data(), true, obj_factor, m, lambda.data(), true, nnz_h, nullptr, nullptr, hv.data());
    jac = Eigen::MatrixXd::Zero(m, nv);
    hess = Eigen::MatrixXd::Zero(nv, nv);
    for (size_t e = 0; e < jv.size(); ++e) jac(jr[e], jc[e]) += jv[e];
    for (size_t e = 0; e < hv.size(); ++e) {
      lower_triangle = lower_triangle && hr[e] >= hc[e];
      hess(hr[e], hc[e]) += hv[e];
      if (hr[e] != hc[e]) hess(hc[e], hr[e]) += hv[e];
    }
  }
  Eigen::VectorXd lagrangian_gradient(const std::vector<double>& at) const {
    std::vector<double> grad(static_cast<size_t>(nv)), values(static_cast<size_t>(nnz_j));
    nlp.eval_grad_f(nv, at.data(), true, grad.data());
    nlp.eval_jac_g(nv, at.data(), true, m, nnz_j, nullptr, nullptr, values.data());
    Eigen::VectorXd out = obj_factor * Eigen::Map<Eigen::VectorXd>(grad.data(), nv);
    for (size_t e = 0; e < values.size(); ++e) out[jc[e]] += lambda[static_cast<size_t>(jr[e])] * values[e];
    return out;
  }
  Eigen::VectorXd constraints(const std::vector<double>& at) const {
    std::vector<double> g(static_cast<size_t>(m));
    nlp.eval_g(nv, at.data(), true, m, g.data());
    return Eigen::Map<Eigen::VectorXd>(g.data(), m);
  }
  // Every Jacobian column against central differences of the constraints, and every Hessian column
  // against central differences of the Lagrangian's gradient (relative tolerances 1e-6 and 2e-5).
  void expect_derivatives_match_finite_differences(const std::string& what) const {
    constexpr double kStep = 1e-6;
    for (int v = 0; v < nv; ++v) {
      std::vector<double> up = x, down = x;
      up[static_cast<size_t>(v)] += kStep;
      down[static_cast<size_t>(v)] -= kStep;
      const Eigen::VectorXd dg = (constraints(up) - constraints(down)) / (2 * kStep);
      EXPECT_LT((jac.col(v) - dg).lpNorm<Eigen::Infinity>(), 1e-6 * std::max(1.0, dg.lpNorm<Eigen::Infinity>()))
          << "Jacobian column " << v << ", " << what;
      const Eigen::VectorXd dh = (lagrangian_gradient(up) - lagrangian_gradient(down)) / (2 * kStep);
      EXPECT_LT((hess.col(v) - dh).lpNorm<Eigen::Infinity>(), 2e-5 * std::max(1.0, dh.lpNorm<Eigen::Infinity>()))
          << "Hessian column " << v << ", " << what;
    }
  }
  detail::ShootingNlp& nlp;
  double obj_factor;
  Ipopt::Index nv = 0, m = 0, nnz_j = 0, nnz_h = 0;
  std::vector<double> x, lambda;
  std::vector<Ipopt::Index> jr, jc;
  Eigen::MatrixXd jac, hess;
  bool lower_triangle = true;
};

}  // namespace armplan::testing
