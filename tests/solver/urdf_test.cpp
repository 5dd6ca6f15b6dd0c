// URDF arms: general joint axes and origins against a homogeneous-transform product written from
// the URDF's own numbers, collision geometry coverings, limits, and every refusal naming its element.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>

#include "armplan/solver/urdf.hpp"

namespace armplan {
namespace {

// Three joints with skew axes and rotated origins, a fixed joint between, a tool link.
const char* kSkewArm = R"(<?xml version="1.0"?>
<robot name="skew">
  <link name="world"/>
  <link name="base"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 0.3"/></joint>
  <link name="l1"><collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.5"/><axis xyz="0 0 2"/>
    <limit lower="-2" upper="2.5" velocity="1.5" effort="1"/></joint>
  <link name="l2"><collision><origin xyz="0.15 0 0" rpy="0 1.5707963 0"/><geometry><box size="0.3 0.08 0.06"/></geometry></collision></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.05 0.2" rpy="1.2 -0.4 0.7"/><axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-1.5" upper="1.5" velocity="2" effort="1"/></joint>
  <link name="l2b"/>
  <joint name="elbow_plate" type="fixed"><parent link="l2"/><child link="l2b"/>
    <origin xyz="0.3 0 0" rpy="0 0 -0.3"/></joint>
  <link name="l3"><collision><geometry><sphere radius="0.04"/></geometry></collision></link>
  <joint name="j3" type="continuous"><parent link="l2b"/><child link="l3"/>
    <origin xyz="0.05 0 0" rpy="0 0.3 0"/><axis xyz="0 -1 0"/></joint>
  <link name="tool"/>
  <joint name="tool_mount" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/></joint>
</robot>)";

Eigen::Isometry3d origin(double x, double y, double z, double r, double p, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translate(Eigen::Vector3d(x, y, z));
  t.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()));
  return t;
}
Eigen::Isometry3d turn(const Eigen::Vector3d& axis, double q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(q, axis.normalized()));
  return t;
}

std::string with(const std::string& from, const std::string& what, const std::string& by) {
  std::string s = from;
  const size_t at = s.find(what);
  EXPECT_NE(at, std::string::npos) << what;
  if (at != std::string::npos) s.replace(at, what.size(), by);
  return s;
}

UrdfChainSpec spec_of(const std::string& xml, const char* base = "world", const char* tip = "tool") {
  UrdfChainSpec s;
  s.xml = xml;
  s.base_link = base;
  s.tip_link = tip;
  return s;
}

TEST(Urdf, SkewAxesAndRotatedOriginsMatchTheTransformProduct) {
  const UrdfArm got = arm_from_urdf(spec_of(kSkewArm));
  ASSERT_TRUE(got.arm) << got.element << ": " << got.message;
  const Arm& arm = *got.arm;
  ASSERT_EQ(arm.joint_count(), 3);
  EXPECT_EQ(got.joint_names, (std::vector<std::string>{"j1", "j2", "j3"}));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.4, 1.4);
  for (int trial = 0; trial < 50; ++trial) {
    JointVector q(3);
    q << u(rng), u(rng), u(rng);
    const Eigen::Isometry3d l1 = origin(0.1, -0.2, 0.3, 0.1, 0.2, 0.3) * origin(0, 0, 0.2, 0, 0, 0.5) *
                                 turn({0, 0, 1}, q[0]);
    const Eigen::Isometry3d l2 = l1 * origin(0, 0.05, 0.2, 1.2, -0.4, 0.7) * turn({0.3, -0.5, 0.8}, q[1]);
    const Eigen::Isometry3d l3 = l2 * origin(0.3, 0, 0, 0, 0, -0.3) * origin(0.05, 0, 0, 0, 0.3, 0) *
                                 turn({0, -1, 0}, q[2]);
    const Eigen::Isometry3d tool = l3 * origin(0, 0, 0.12, 0, 0, 0);
    EXPECT_LT((end_effector_position(arm.chain, q) - tool.translation()).norm(), 1e-12);
    // Each link's frame is where its geometry is placed.
    for (const auto& [name, expected] : std::vector<std::pair<std::string, Eigen::Isometry3d>>{{"l1", l1}, {"l2", l2}, {"l3", l3}}) {
      int frame = -1;
      for (const auto& [link, f] : got.link_frames)
        if (link == name) frame = f;
      ASSERT_GE(frame, 0) << name;
      const FramePose pose = frame_pose(arm.chain, q, frame);
      EXPECT_LT((pose.rotation - expected.rotation()).norm(), 1e-12) << name;
      EXPECT_LT((pose.origin_m - expected.translation()).norm(), 1e-12) << name;
    }
  }
  // Limits: j1 and j2 as written, j3 continuous without <limit>: the documented defaults.
  EXPECT_EQ(arm.joint_min_rad, (std::vector<double>{-2.0, -1.5, -kContinuousJointRangeRad}));
  EXPECT_EQ(arm.joint_max_rad, (std::vector<double>{2.5, 1.5, kContinuousJointRangeRad}));
  EXPECT_EQ(arm.velocity_max_rad_s, (std::vector<double>{1.5, 2.0, kUrdfDefaultVelocityRadS}));
}

// Skew axes are conjugated coordinate rotations: the analytic derivatives hold there too.
TEST(Urdf, SkewChainDerivativesMatchCentralDifferences) {
  const UrdfArm got = arm_from_urdf(spec_of(kSkewArm));
  ASSERT_TRUE(got.arm);
  const KinematicChain& chain = got.arm->chain;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.4, 1.4);
  const double h = 1e-6;
  for (int trial = 0; trial < 30; ++trial) {
    JointVector q(3);
    q << u(rng), u(rng), u(rng);
    const KinematicsWithDerivatives kin = end_effector_derivatives(chain, q);
    const auto hess = end_effector_hessians(chain, q);
    for (int j = 0; j < 3; ++j) {
      JointVector qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      const Eigen::Vector3d fd = (end_effector_position(chain, qp) - end_effector_position(chain, qm)) / (2 * h);
      EXPECT_LT((kin.jacobian.col(j) - fd).norm(), 1e-8);
      const Jacobian fdj = (end_effector_derivatives(chain, qp).jacobian - end_effector_derivatives(chain, qm).jacobian) / (2 * h);
      for (int m = 0; m < 3; ++m)
        for (int l = 0; l < 3; ++l) EXPECT_NEAR(hess[static_cast<size_t>(m)](l, j), fdj(m, l), 1e-7);
    }
  }
}

// A prismatic joint on a skew axis (j2 made a slide): a translation by q along the axis in the
// joint's frame, its limits in metres, and exact derivatives through it.
TEST(Urdf, PrismaticJointsSlideAlongTheirAxis) {
  const std::string xml = with(with(kSkewArm, "name=\"j2\" type=\"revolute\"", "name=\"j2\" type=\"prismatic\""),
                               "<limit lower=\"-1.5\" upper=\"1.5\" velocity=\"2\"", "<limit lower=\"0\" upper=\"0.3\" velocity=\"0.25\"");
  const UrdfArm got = arm_from_urdf(spec_of(xml));
  ASSERT_TRUE(got.arm) << got.element << ": " << got.message;
  const Arm& arm = *got.arm;
  ASSERT_EQ(arm.joint_count(), 3);
  EXPECT_TRUE(is_prismatic(arm.chain, 1));
  EXPECT_FALSE(is_prismatic(arm.chain, 0));
  EXPECT_EQ(arm.joint_min_rad[1], 0.0);
  EXPECT_EQ(arm.joint_max_rad[1], 0.3);
  EXPECT_EQ(arm.velocity_max_rad_s[1], 0.25);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.4, 1.4);
  const double h = 1e-6;
  for (int trial = 0; trial < 30; ++trial) {
    JointVector q(3);
    q << u(rng), 0.15 + 0.1 * u(rng), u(rng);
    Eigen::Isometry3d slide = Eigen::Isometry3d::Identity();
    slide.translate(q[1] * Eigen::Vector3d(0.3, -0.5, 0.8).normalized());
    const Eigen::Isometry3d l1 = origin(0.1, -0.2, 0.3, 0.1, 0.2, 0.3) * origin(0, 0, 0.2, 0, 0, 0.5) *
                                 turn({0, 0, 1}, q[0]);
    const Eigen::Isometry3d l2 = l1 * origin(0, 0.05, 0.2, 1.2, -0.4, 0.7) * slide;
    const Eigen::Isometry3d tool = l2 * origin(0.3, 0, 0, 0, 0, -0.3) * origin(0.05, 0, 0, 0, 0.3, 0) *
                                   turn({0, -1, 0}, q[2]) * origin(0, 0, 0.12, 0, 0, 0);
    EXPECT_LT((end_effector_position(arm.chain, q) - tool.translation()).norm(), 1e-12);
    const KinematicsWithDerivatives kin = end_effector_derivatives(arm.chain, q);
    const auto hess = end_effector_hessians(arm.chain, q);
    for (int j = 0; j < 3; ++j) {
      JointVector qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      const Eigen::Vector3d fd = (end_effector_position(arm.chain, qp) - end_effector_position(arm.chain, qm)) / (2 * h);
      EXPECT_LT((kin.jacobian.col(j) - fd).norm(), 1e-8);
      const Jacobian fdj =
          (end_effector_derivatives(arm.chain, qp).jacobian - end_effector_derivatives(arm.chain, qm).jacobian) / (2 * h);
      for (int m = 0; m < 3; ++m)
        for (int l = 0; l < 3; ++l) EXPECT_NEAR(hess[static_cast<size_t>(m)](l, j), fdj(m, l), 1e-7);
    }
  }
  // Limits in metres are bounded like lengths.
  const UrdfArm far = arm_from_urdf(spec_of(with(xml, "lower=\"0\" upper=\"0.3\"", "lower=\"0\" upper=\"300\"")));
  EXPECT_FALSE(far.arm);
  EXPECT_NE(far.message.find(" m"), std::string::npos) << far.message;
}

// Sampled points of each link's shape lie inside the spheres made for it.
TEST(Urdf, CylinderAndBoxCoveringsContainTheShapes) {
  const UrdfArm got = arm_from_urdf(spec_of(kSkewArm));
  ASSERT_TRUE(got.arm);
  const std::vector<CollisionSphere>& s = got.arm->collision_spheres;
  auto frame_of = [&](const char* name) {
    for (const auto& [link, f] : got.link_frames)
      if (link == name) return f;
    return -1;
  };
  auto covered = [&](int frame, const Eigen::Vector3d& p) {
    for (const CollisionSphere& c : s)
      if (c.frame == frame && (c.center_m - p).norm() <= c.radius_m + 1e-12) return true;
    return false;
  };
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    // cylinder r 0.05, length 0.2, centred at (0, 0, 0.1) of l1, axis z
    const double angle = 3.14159 * u(rng), rad = 0.05 * std::abs(u(rng));
    EXPECT_TRUE(covered(frame_of("l1"), {rad * std::cos(angle), rad * std::sin(angle), 0.1 + 0.1 * u(rng)}));
    // box 0.3 x 0.08 x 0.06 at (0.15, 0, 0) of l2, turned by pitch ~pi/2
    const Eigen::Matrix3d r = Eigen::AngleAxisd(1.5707963, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d local(0.15 * u(rng), 0.04 * u(rng), 0.03 * u(rng));
    EXPECT_TRUE(covered(frame_of("l2"), Eigen::Vector3d(0.15, 0, 0) + r * local));
  }
  // and the sphere of l3 as written
  EXPECT_TRUE(covered(frame_of("l3"), Eigen::Vector3d(0, 0, 0.04)));
}


struct Refusal {
  const char* name;
  UrdfChainSpec spec;
  std::string element;
  std::string says;
};

TEST(Urdf, RefusalsNameTheElementAndTheRule) {
  const std::string xml = kSkewArm;
  std::vector<Refusal> cases = {
      {"malformed", spec_of("<robot name='x'><link name='a'>"), "xml", "parser"},
      {"not urdf", spec_of("{\"json\": true}"), "xml", "parser"},
      {"version 1.1", spec_of(with(xml, "<robot name=\"skew\">", "<robot name=\"skew\" version=\"1.1\">")), "xml", ""},
      {"revolute without limit", spec_of(with(xml, "<limit lower=\"-2\" upper=\"2.5\" velocity=\"1.5\" effort=\"1\"/>", "")), "xml", ""},
      {"missing base", spec_of(xml, "nowhere", "tool"), "base_link", "nowhere"},
      {"missing tip", spec_of(xml, "world", "hand"), "tip_link", "hand"},
      {"tip above base", spec_of(xml, "l3", "l1"), "tip_link", "not below"},
      {"no joint", spec_of(xml, "world", "base"), "tip_link", "no revolute"},
      {"floating", spec_of(with(xml, "name=\"mount\" type=\"fixed\"", "name=\"mount\" type=\"floating\"")), "joint \"mount\"", "floating"},
      {"mimic", spec_of(with(xml, "<axis xyz=\"0 -1 0\"/>", "<axis xyz=\"0 -1 0\"/><mimic joint=\"j1\" multiplier=\"2\"/>")), "joint \"j3\"", "mimic"},
      {"zero axis", spec_of(with(xml, "<axis xyz=\"0 0 2\"/>", "<axis xyz=\"0 0 0\"/>")), "joint \"j1\"", "axis"},
      {"absurd bound", spec_of(with(xml, "lower=\"-2\" upper=\"2.5\"", "lower=\"-2\" upper=\"250\"")), "joint \"j1\"", "upper 250"},
      {"reversed bounds", spec_of(with(xml, "lower=\"-2\" upper=\"2.5\"", "lower=\"2\" upper=\"-2.5\"")), "joint \"j1\"", "lower <= upper"},
      {"mesh", spec_of(with(xml, "<sphere radius=\"0.04\"/>", "<mesh filename=\"l3.stl\"/>")), "link \"l3\"", "mesh"},
      {"capsule drops the rest", spec_of(with(xml, "<link name=\"l3\">", "<link name=\"l3\"><collision><geometry><capsule radius=\"0.1\" length=\"0.2\"/></geometry></collision>")),
       "link \"l3\"", "capsule"},
  };
  const std::string tiny_cylinder = with(xml, "<cylinder radius=\"0.05\" length=\"0.2\"/>", "<cylinder radius=\"1e-9\" length=\"1\"/>");
  cases.push_back({"a cylinder that would need a billion spheres", spec_of(tiny_cylinder), "link \"l1\"", "more than 64"});
  cases.push_back({"a flat box", spec_of(with(xml, "<box size=\"0.3 0.08 0.06\"/>", "<box size=\"1 0 0\"/>")), "link \"l2\"", "sides"});
  cases.push_back({"a negative radius", spec_of(with(xml, "<sphere radius=\"0.04\"/>", "<sphere radius=\"-1\"/>")), "link \"l3\"", "radius"});
  cases.push_back({"an origin beyond 100 m", spec_of(with(xml, "<origin xyz=\"0 0.05 0.2\"", "<origin xyz=\"1e308 0.05 0.2\"")), "joint \"j2\"", "100 m"});
  UrdfChainSpec far_tool = spec_of(xml);
  far_tool.tool_offset_m = Eigen::Vector3d(0, 0, 200);
  cases.push_back({"a tool offset beyond 100 m", far_tool, "tool_offset", "100 m"});
  // A finger on a movable joint off the chain: refused unless the link it hangs from is covered.
  const std::string finger = with(xml, "</robot>", "<link name=\"finger\"><collision><geometry><sphere radius=\"0.02\"/></geometry></collision></link>"
      "<joint name=\"slide\" type=\"prismatic\"><parent link=\"l3\"/><child link=\"finger\"/><axis xyz=\"1 0 0\"/>"
      "<limit lower=\"0\" upper=\"0.04\" velocity=\"0.1\" effort=\"1\"/></joint></robot>");
  cases.push_back({"a finger off the chain", spec_of(finger), "joint \"slide\"", "not planned"});
  // Graphs urdfdom would leak (a cycle of shared pointers): refused before it sees them.
  cases.push_back({"a joint whose child is its parent",
                   spec_of(with(xml, "<parent link=\"base\"/><child link=\"l1\"/>", "<parent link=\"l1\"/><child link=\"l1\"/>")),
                   "joint \"j1\"", "parent and its child"});
  cases.push_back({"a link with two parents",
                   spec_of(with(xml, "<parent link=\"l2b\"/><child link=\"l3\"/>", "<parent link=\"l2b\"/><child link=\"l2\"/>")),
                   "joint \"j3\"", "second joint"});
  cases.push_back({"a cycle of parents",
                   spec_of(with(xml, "<parent link=\"world\"/><child link=\"base\"/>", "<parent link=\"tool\"/><child link=\"base\"/>")),
                   "xml", "cycle"});
  UrdfChainSpec unknown_link = spec_of(xml);
  unknown_link.link_spheres = {{"l9", Eigen::Vector3d::Zero(), 0.1}};
  cases.push_back({"spheres for a link off the chain", unknown_link, "link_spheres", "l9"});
  for (const Refusal& c : cases) {
    SCOPED_TRACE(c.name);
    const UrdfArm got = arm_from_urdf(c.spec);
    EXPECT_FALSE(got.arm);
    EXPECT_EQ(got.element, c.element) << got.message;
    EXPECT_NE(got.message.find(c.says), std::string::npos) << got.message;
  }
}

// A camera fixed to a link off the chain moves with it: its geometry is modelled in that link's
// frame, through the fixed joint; a finger on a movable joint is accepted once the request's spheres
// for the link it hangs from cover it.
TEST(Urdf, LinksFixedOffTheChainAreModelledAndMovableOnesNeedCovering) {
  const std::string camera = with(kSkewArm, "</robot>",
      "<link name=\"camera\"><collision><origin xyz=\"0.01 0 0\"/><geometry><sphere radius=\"0.03\"/></geometry></collision></link>"
      "<joint name=\"camera_mount\" type=\"fixed\"><parent link=\"l2\"/><child link=\"camera\"/>"
      "<origin xyz=\"0.1 0.05 0\" rpy=\"0 0 1.5707963267948966\"/></joint></robot>");
  const UrdfArm plain = arm_from_urdf(spec_of(kSkewArm));
  const UrdfArm with_camera = arm_from_urdf(spec_of(camera));
  ASSERT_TRUE(plain.arm && with_camera.arm) << with_camera.message;
  ASSERT_EQ(with_camera.arm->collision_spheres.size(), plain.arm->collision_spheres.size() + 1)
      << plain.arm->collision_spheres.size();
  int l2 = -1;
  for (const auto& [link, f] : plain.link_frames)
    if (link == "l2") l2 = f;
  // The camera's sphere (after l2's own: each link's geometry, then what is fixed to it).
  const auto camera_sphere = std::find_if(with_camera.arm->collision_spheres.begin(), with_camera.arm->collision_spheres.end(),
                                          [](const CollisionSphere& s) { return s.radius_m == 0.03; });
  ASSERT_NE(camera_sphere, with_camera.arm->collision_spheres.end());
  const CollisionSphere& c = *camera_sphere;
  EXPECT_EQ(c.frame, l2);
  // (0.1, 0.05, 0) + Rz(pi/2) (0.01, 0, 0) = (0.1, 0.06, 0) in l2's frame.
  EXPECT_LT((c.center_m - Eigen::Vector3d(0.1, 0.06, 0)).norm(), 1e-12);
  EXPECT_EQ(c.radius_m, 0.03);

  const std::string finger = with(kSkewArm, "</robot>",
      "<link name=\"finger\"/><joint name=\"slide\" type=\"prismatic\"><parent link=\"l3\"/><child link=\"finger\"/>"
      "<axis xyz=\"1 0 0\"/><limit lower=\"0\" upper=\"0.04\" velocity=\"0.1\" effort=\"1\"/></joint></robot>");
  UrdfChainSpec covered = spec_of(finger);
  covered.link_spheres = {{"l3", Eigen::Vector3d(0, 0, 0.02), 0.08}};
  const UrdfArm got = arm_from_urdf(covered);
  ASSERT_TRUE(got.arm) << got.message;
}

TEST(Urdf, EightJointsAreMoreThanSupported) {
  std::string xml = "<robot name='long'><link name='l0'/>";
  for (int i = 1; i <= 8; ++i) {
    xml += "<link name='l" + std::to_string(i) + "'/><joint name='j" + std::to_string(i) +
           "' type='continuous'><parent link='l" + std::to_string(i - 1) + "'/><child link='l" + std::to_string(i) +
           "'/><origin xyz='0 0 0.1'/><axis xyz='0 1 0'/></joint>";
  }
  xml += "</robot>";
  const UrdfArm seven = arm_from_urdf(spec_of(xml, "l0", "l7"));
  ASSERT_TRUE(seven.arm) << seven.message;
  EXPECT_EQ(seven.arm->joint_count(), 7);
  const UrdfArm eight = arm_from_urdf(spec_of(xml, "l0", "l8"));
  EXPECT_FALSE(eight.arm);
  EXPECT_EQ(eight.element, "joint \"j8\"");
  EXPECT_NE(eight.message.find("at most 7"), std::string::npos) << eight.message;
}

TEST(Urdf, RequestSpheresReplaceALinksGeometryAndAllowMeshes) {
  UrdfChainSpec spec = spec_of(with(kSkewArm, "<sphere radius=\"0.04\"/>", "<mesh filename=\"l3.stl\"/>"));
  spec.link_spheres = {{"l3", Eigen::Vector3d(0, 0, 0.05), 0.06}, {"l3", Eigen::Vector3d(0, 0, 0.1), 0.05}};
  spec.tool_offset_m = Eigen::Vector3d(0, 0, 0.02);
  const UrdfArm got = arm_from_urdf(spec);
  ASSERT_TRUE(got.arm) << got.message;
  int l3 = -1;
  for (const auto& [link, f] : got.link_frames)
    if (link == "l3") l3 = f;
  int on_l3 = 0;
  for (const CollisionSphere& s : got.arm->collision_spheres) on_l3 += s.frame == l3;
  EXPECT_EQ(on_l3, 2);
  // The tool offset moves the end effector 2 cm along the tool link's z.
  const UrdfArm plain = arm_from_urdf(spec_of(kSkewArm));
  const JointVector q = JointVector::Zero(3);
  const FramePose tool = frame_pose(plain.arm->chain, q, static_cast<int>(plain.arm->chain.transforms.size()));
  EXPECT_LT((end_effector_position(got.arm->chain, q) - (tool.origin_m + tool.rotation * Eigen::Vector3d(0, 0, 0.02))).norm(), 1e-12);
}

}  // namespace
}  // namespace armplan
