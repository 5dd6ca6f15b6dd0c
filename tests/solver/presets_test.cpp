// The 6- and 7-joint presets against their published kinematics (DH tables evaluated here with
// the textbook formulas, independently of the chains), hand-computed poses, and their URDF files.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <random>
#include <sstream>

#include "armplan/solver/arm.hpp"
#include "armplan/solver/urdf.hpp"
#include "common/catalogue.hpp"

namespace armplan {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix4d trans(double x, double y, double z) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 1>(0, 3) = Eigen::Vector3d(x, y, z);
  return m;
}

// Standard DH: the textbook closed form of Rz(theta) Tz(d) Tx(a) Rx(alpha).
Eigen::Matrix4d standard_dh(double theta, double d, double a, double alpha) {
  const double ct = std::cos(theta), st = std::sin(theta), ca = std::cos(alpha), sa = std::sin(alpha);
  Eigen::Matrix4d m;
  m << ct, -st * ca, st * sa, a * ct, st, ct * ca, -ct * sa, a * st, 0, sa, ca, d, 0, 0, 0, 1;
  return m;
}

// Craig's modified DH: the closed form of Rx(alpha) Tx(a) Rz(theta) Tz(d).
Eigen::Matrix4d modified_dh(double a, double alpha, double d, double theta) {
  const double ct = std::cos(theta), st = std::sin(theta), ca = std::cos(alpha), sa = std::sin(alpha);
  Eigen::Matrix4d m;
  m << ct, -st, 0, a, st * ca, ct * ca, -sa, -d * sa, st * sa, ct * sa, ca, d * ca, 0, 0, 0, 1;
  return m;
}

Eigen::Vector3d flange(const Arm& arm, const JointVector& q) { return end_effector_position(arm.chain, q); }

TEST(Presets, Ur5eMatchesUniversalRobotsDhTable) {
  const Arm arm = ur5e_arm();
  ASSERT_EQ(validate_arm(arm), "");
  ASSERT_EQ(arm.joint_count(), 6);
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996}, a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double alpha[6] = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q = testing::random_configuration(arm, rng);
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int i = 0; i < 6; ++i) m = m * standard_dh(q[i], d[i], a[i], alpha[i]);
    EXPECT_LT((flange(arm, q) - m.block<3, 1>(0, 3)).norm(), 1e-12);
    const FramePose pose = frame_pose(arm.chain, q, static_cast<int>(arm.chain.transforms.size()));
    EXPECT_LT((pose.rotation - m.block<3, 3>(0, 0)).norm(), 1e-12);
  }
  // All joints at zero: the arm stretched out along -x, the wrist offsets along -y, the flange
  // d5 below the shoulder height (hand calculation from the table).
  EXPECT_LT((flange(arm, JointVector::Zero(6)) - Eigen::Vector3d(-0.8172, -0.2329, 0.0628)).norm(), 1e-12);
  for (int j = 0; j < 6; ++j) {
    EXPECT_DOUBLE_EQ(arm.joint_max_rad[static_cast<size_t>(j)], 2 * kPi);
    EXPECT_DOUBLE_EQ(arm.velocity_max_rad_s[static_cast<size_t>(j)], kPi);
  }
}

TEST(Presets, PandaMatchesFrankasDhTable) {
  const Arm arm = panda_arm();
  ASSERT_EQ(validate_arm(arm), "");
  ASSERT_EQ(arm.joint_count(), 7);
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088}, d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -kPi / 2, kPi / 2, kPi / 2, -kPi / 2, kPi / 2, kPi / 2};
  std::mt19937_64 rng(22);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q = testing::random_configuration(arm, rng);
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int i = 0; i < 7; ++i) m = m * modified_dh(a[i], alpha[i], d[i], q[i]);
    m = m * trans(0, 0, 0.107);
    EXPECT_LT((flange(arm, q) - m.block<3, 1>(0, 3)).norm(), 1e-12);
    const FramePose pose = frame_pose(arm.chain, q, static_cast<int>(arm.chain.transforms.size()));
    EXPECT_LT((pose.rotation - m.block<3, 3>(0, 0)).norm(), 1e-12);
  }
  // q = 0 (outside joint 4's range, but the table is defined there): the flange 0.088 m forward,
  // at 0.333 + 0.316 + 0.384 - 0.107 m, pointing down.
  const JointVector zero = JointVector::Zero(7);
  EXPECT_LT((flange(arm, zero) - Eigen::Vector3d(0.088, 0.0, 0.926)).norm(), 1e-12);
  const FramePose pose = frame_pose(arm.chain, zero, static_cast<int>(arm.chain.transforms.size()));
  EXPECT_LT((pose.rotation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(arm.joint_min_rad[3], -3.0718);
  EXPECT_DOUBLE_EQ(arm.joint_max_rad[5], 3.7525);
  EXPECT_DOUBLE_EQ(arm.velocity_max_rad_s[6], 2.61);
}

TEST(Presets, Puma560SixJointsExtendsTheSeedsArmWithItsWrist) {
  const Arm arm = puma560_6_arm(), seed = puma560_arm();
  ASSERT_EQ(validate_arm(arm), "");
  ASSERT_EQ(arm.joint_count(), 6);
  // The seed's nine transforms and spheres are the first ones, unchanged.
  for (size_t i = 0; i < seed.collision_spheres.size(); ++i) {
    EXPECT_EQ(arm.collision_spheres[i].frame, seed.collision_spheres[i].frame);
    EXPECT_EQ(arm.collision_spheres[i].center_m, seed.collision_spheres[i].center_m);
  }
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q = testing::random_configuration(arm, rng);
    const JointVector q3 = q.head(3);
    // Hand calculation: the wrist centre is the seed's end effector (Eq. 1); the flange is d6 along
    // the wrist's z after Rz(q1) Ry(-q2) Ry(-q3) Rz(q4) Ry(-q5) Rz(q6).
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(q[0], Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-q[1] - q[2], Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(q[3], Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-q[4], Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(q[5], Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    const Eigen::Vector3d expected = end_effector_position(seed.chain, q3) + r * Eigen::Vector3d(0, 0, 0.05625);
    EXPECT_LT((flange(arm, q) - expected).norm(), 1e-12);
  }
}

// Every sphere of a preset rides on a frame that some joint moves, none of the column's comes within
// 1 cm of the mounting face (a table plane at z = 0 leaves the start free), and the count stays modest.
TEST(Presets, SphereModelsStayAboveTheMountAndOnMovingFrames) {
  for (const Arm& arm : {puma560_6_arm(), ur5e_arm(), panda_arm()}) {
    SCOPED_TRACE(arm.name);
    EXPECT_LE(arm.collision_spheres.size(), 40u);
    ChainPoses poses;
    JointVector q = JointVector::Zero(arm.joint_count());
    for (int j = 0; j < q.size(); ++j)
      q[j] = std::clamp(0.0, arm.joint_min_rad[static_cast<size_t>(j)], arm.joint_max_rad[static_cast<size_t>(j)]);
    walk_chain_poses(arm.chain, q, poses);
    for (const CollisionSphere& s : arm.collision_spheres) {
      EXPECT_GT(poses.axes_before[static_cast<size_t>(s.frame)], 0) << "sphere on a frame no joint moves";
      const Eigen::Vector3d c = point_position(poses, s.frame, s.center_m);
      if (poses.axes_before[static_cast<size_t>(s.frame)] == 1) {  // the column, turned by joint 1 alone
        EXPECT_GE(c.z() - s.radius_m, 0.01 - 1e-12);
      }
    }
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct UrdfCase {
  Arm preset;
  const char* file;
  const char* base;
  const char* tip;
};

// The URDF files under solver/urdf read back to their presets: the same end effector and frame
// rotation, the same spheres (as world points), the same limits, at random configurations.
TEST(Presets, UrdfFilesReadBackToThePresets) {
  const std::vector<UrdfCase> cases = {{puma560_6_arm(), "puma560_6.urdf", "base", "flange"},
                                       {ur5e_arm(), "ur5e.urdf", "base_link", "flange"},
                                       {panda_arm(), "panda.urdf", "panda_link0", "panda_flange"}};
  std::mt19937_64 rng(24);
  for (const UrdfCase& c : cases) {
    SCOPED_TRACE(c.file);
    UrdfChainSpec spec;
    spec.xml = read_file(std::string(ARMPLAN_SOURCE_DIR) + "/solver/urdf/" + c.file);
    ASSERT_FALSE(spec.xml.empty());
    spec.base_link = c.base;
    spec.tip_link = c.tip;
    const UrdfArm got = arm_from_urdf(spec);
    ASSERT_TRUE(got.arm) << got.element << ": " << got.message;
    const Arm& arm = *got.arm;
    ASSERT_EQ(arm.joint_count(), c.preset.joint_count());
    for (size_t j = 0; j < arm.joint_min_rad.size(); ++j) {
      EXPECT_NEAR(arm.joint_min_rad[j], c.preset.joint_min_rad[j], 1e-12);
      EXPECT_NEAR(arm.joint_max_rad[j], c.preset.joint_max_rad[j], 1e-12);
      EXPECT_NEAR(arm.velocity_max_rad_s[j], c.preset.velocity_max_rad_s[j], 1e-12);
      EXPECT_NEAR(arm.velocity_min_rad_s[j], c.preset.velocity_min_rad_s[j], 1e-12);
    }
    ASSERT_EQ(arm.collision_spheres.size(), c.preset.collision_spheres.size());
    for (int trial = 0; trial < 20; ++trial) {
      const JointVector q = testing::random_configuration(arm, rng);
      EXPECT_LT((flange(arm, q) - flange(c.preset, q)).norm(), 1e-12);
      const FramePose a = frame_pose(arm.chain, q, static_cast<int>(arm.chain.transforms.size()));
      const FramePose b = frame_pose(c.preset.chain, q, static_cast<int>(c.preset.chain.transforms.size()));
      EXPECT_LT((a.rotation - b.rotation).norm(), 1e-12);
      ChainPoses pa, pb;
      walk_chain_poses(arm.chain, q, pa);
      walk_chain_poses(c.preset.chain, q, pb);
      for (size_t s = 0; s < arm.collision_spheres.size(); ++s) {
        const CollisionSphere& x = arm.collision_spheres[s];
        const CollisionSphere& y = c.preset.collision_spheres[s];
        EXPECT_NEAR(x.radius_m, y.radius_m, 1e-12);
        EXPECT_LT((point_position(pa, x.frame, x.center_m) - point_position(pb, y.frame, y.center_m)).norm(), 1e-12)
            << "sphere " << s;
      }
    }
  }
}

}  // namespace
}  // namespace armplan
