// Analytic kinematics derivatives against central finite differences at random configurations,
// and the preset against the seed's numbers.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "armplan/solver/arm.hpp"
#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace armplan {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Arm> arms_under_test() {
  return {puma560_arm(), testing::planar_two_link_arm(), testing::seven_joint_arm(),
          puma560_arm({0.5, 0.1, 0.3, 0.05, 0.02, 0.25}), puma560_6_arm(), ur5e_arm(), panda_arm(),
          testing::prismatic_arm()};
}

TEST(Kinematics, SeedStartMatchesTheIssue) {
  const Arm arm = puma560_arm();
  JointVector q(3);
  q << -kPi / 4, -kPi / 4, -kPi / 3;
  const Eigen::Vector3d p = end_effector_position(arm.chain, q);
  EXPECT_NEAR(p.x(), 0.4149, 5e-5);
  EXPECT_NEAR(p.y(), -0.6270, 5e-5);
  EXPECT_NEAR(p.z(), 0.8512, 5e-5);
}

TEST(Kinematics, ZeroPointsStraightUp) {
  const Arm arm = puma560_arm();
  const Eigen::Vector3d p = end_effector_position(arm.chain, JointVector::Zero(3));
  const auto& L = kPuma560LinkLengthsM;
  EXPECT_NEAR(p.x(), L[3], 1e-15);
  EXPECT_NEAR(p.y(), -L[1] + L[4], 1e-15);
  EXPECT_NEAR(p.z(), L[0] + L[2] + L[5], 1e-15);
}

TEST(Kinematics, AgreesWithHomogeneousProduct) {
  std::mt19937_64 rng(7);
  for (const Arm& arm : arms_under_test()) {
    for (int trial = 0; trial < 50; ++trial) {
      const JointVector q = testing::random_configuration(arm, rng);
      const std::vector<double> qv(q.data(), q.data() + q.size());
      EXPECT_LT((end_effector_position(arm.chain, q) - testing::reference_position(arm.chain, qv)).norm(), 1e-14);
    }
  }
}

TEST(Kinematics, JacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(11);
  const double h = 1e-6;
  for (const Arm& arm : arms_under_test()) {
    for (int trial = 0; trial < 50; ++trial) {
      const JointVector q = testing::random_configuration(arm, rng);
      const KinematicsWithDerivatives kin = end_effector_derivatives(arm.chain, q);
      EXPECT_LT((kin.position - end_effector_position(arm.chain, q)).norm(), 1e-15);
      for (int j = 0; j < q.size(); ++j) {
        JointVector qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        const Eigen::Vector3d fd = (end_effector_position(arm.chain, qp) - end_effector_position(arm.chain, qm)) / (2 * h);
        EXPECT_LT((kin.jacobian.col(j) - fd).norm(), 1e-8) << arm.name << " joint " << j;
      }
    }
  }
}

TEST(Kinematics, HessiansMatchCentralDifferencesOfTheJacobian) {
  std::mt19937_64 rng(13);
  const double h = 1e-6;
  for (const Arm& arm : arms_under_test()) {
    for (int trial = 0; trial < 30; ++trial) {
      const JointVector q = testing::random_configuration(arm, rng);
      const auto hess = end_effector_hessians(arm.chain, q);
      const Eigen::Vector3d w(0.3, -1.2, 0.7);
      const JointMatrix contracted = end_effector_hessian_contracted(arm.chain, q, w);
      JointMatrix expected = JointMatrix::Zero(q.size(), q.size());
      for (int m = 0; m < 3; ++m) {
        EXPECT_LT((hess[static_cast<size_t>(m)] - hess[static_cast<size_t>(m)].transpose()).norm(), 1e-14);
        expected += w[m] * hess[static_cast<size_t>(m)];
      }
      EXPECT_LT((contracted - expected).norm(), 1e-13);
      for (int j = 0; j < q.size(); ++j) {
        JointVector qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        const Jacobian fd = (end_effector_derivatives(arm.chain, qp).jacobian - end_effector_derivatives(arm.chain, qm).jacobian) / (2 * h);
        for (int m = 0; m < 3; ++m)
          for (int l = 0; l < q.size(); ++l)
            EXPECT_NEAR(hess[static_cast<size_t>(m)](l, j), fd(m, l), 1e-7) << arm.name << " d2T" << m << "/dq" << l << "dq" << j;
      }
    }
  }
}

// The orientation cost 3 - tr(R_t' R(q)) and its exact derivatives against central differences,
// and its angle against the quaternion distance.
TEST(Kinematics, OrientationCostDerivativesMatchCentralDifferences) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = 1e-6;
  for (const Arm& arm : arms_under_test()) {
    for (int trial = 0; trial < 20; ++trial) {
      const JointVector q = testing::random_configuration(arm, rng);
      const Eigen::Quaterniond target = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
      const Eigen::Matrix3d rt = target.toRotationMatrix();
      ChainPoses poses;
      walk_chain_poses(arm.chain, q, poses);
      const OrientationCost c = orientation_cost(poses, rt, true);
      EXPECT_LT((c.hessian - c.hessian.transpose()).norm(), 1e-12);
      // theta from the quaternion between them: 2 acos |<q_t, q(R)>|, and the cost 2 (1 - cos theta).
      const double theta = orientation_error_rad(poses, rt);
      const Eigen::Quaterniond now(poses.rotation.back());
      EXPECT_NEAR(theta, 2.0 * std::acos(std::min(1.0, std::abs(now.dot(target)))), 1e-7);
      EXPECT_NEAR(c.value, 2.0 * (1.0 - std::cos(theta)), 1e-12);
      auto cost_at = [&](const JointVector& at, bool hessian) {
        ChainPoses p;
        walk_chain_poses(arm.chain, at, p);
        return orientation_cost(p, rt, hessian);
      };
      for (int j = 0; j < q.size(); ++j) {
        JointVector qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        EXPECT_NEAR(c.gradient[j], (cost_at(qp, false).value - cost_at(qm, false).value) / (2 * h), 1e-8)
            << arm.name << " joint " << j;
        const JointVector fd = (cost_at(qp, false).gradient - cost_at(qm, false).gradient) / (2 * h);
        for (int l = 0; l < q.size(); ++l) EXPECT_NEAR(c.hessian(l, j), fd[l], 1e-7) << arm.name << " " << l << "," << j;
      }
    }
  }
}

TEST(Kinematics, ValidateChainNamesTheProblem) {
  KinematicChain chain = puma560_chain();
  EXPECT_EQ(validate_chain(chain), "");
  chain.transforms[1].joint = 5;
  EXPECT_NE(validate_chain(chain).find("joint 5"), std::string::npos);
  chain = puma560_chain();
  chain.transforms[0].joint = 0;  // joint 0 then drives a translation and a rotation
  EXPECT_NE(validate_chain(chain).find("joint 0 drives both rotations and translations"), std::string::npos);
  chain.transforms[1].joint = -1;  // and now only the translation: a prismatic joint
  EXPECT_EQ(validate_chain(chain), "");
  EXPECT_TRUE(is_prismatic(chain, 0));
  EXPECT_FALSE(is_prismatic(chain, 1));
  chain = puma560_chain();
  chain.transforms[3].joint = -1;  // joint 1 then drives nothing
  EXPECT_NE(validate_chain(chain).find("joint 1 drives no transform"), std::string::npos);
  chain = puma560_chain();
  chain.joint_count = 8;
  EXPECT_NE(validate_chain(chain), "");
}

TEST(Arm, PresetLimitsAreTheToolboxs) {
  const Arm arm = puma560_arm();
  EXPECT_EQ(validate_arm(arm), "");
  EXPECT_NEAR(arm.joint_max_rad[0], 160 * kPi / 180, 1e-15);
  EXPECT_NEAR(arm.joint_min_rad[1], -135 * kPi / 180, 1e-15);
  EXPECT_EQ(arm.velocity_max_rad_s[2], 1.0);
  Arm broken = arm;
  broken.velocity_min_rad_s[1] = 0.5;
  EXPECT_NE(validate_arm(broken).find("contain 0"), std::string::npos);
}

TEST(Problem, HorizonFloorIsRobustToBinaryFractions) {
  EXPECT_EQ(direct_horizon_steps(5.0, 0.2), 26);
  EXPECT_EQ(direct_horizon_steps(3.0, 0.1), 31);
  EXPECT_EQ(direct_horizon_steps(0.3, 0.1), 4);
  EXPECT_EQ(direct_horizon_steps(0.25, 0.1), 3);
}

}  // namespace
}  // namespace armplan
