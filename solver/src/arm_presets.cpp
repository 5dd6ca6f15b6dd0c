// The 6- and 7-joint presets: the full PUMA 560, the UR5e and the Franka Panda, written from their
// makers' (or the standard references') published kinematic parameters and limits, each as a chain
// of elementary transforms with a sphere model of its links.
//
// Sphere models. A link is a list of segments in one frame (the frame right after the joint that
// moves it), each covered by spheres of radius 1.25 rho spaced 1.5 rho apart along it: their union
// contains the tube of radius rho around the segment (between two neighbours the union's waist is
// sqrt(1.25^2 - 0.75^2) rho = rho), so rho is the link's outer radius. The radii are estimates from
// the makers' outline drawings and data sheets, rounded up; they are not measured off an arm. Give
// arm.collision_spheres (or a URDF with collision geometry) for a precise model.
//
// Self-collision ignore lists: the pairs of links (non-adjacent) whose spheres overlap in every one
// of 2000 random configurations within the limits (how MoveIt's setup assistant finds "always in
// collision" pairs); tests/solver/self_collision_test.cpp draws the lists again and compares.

#include <Eigen/Geometry>
#include <cmath>

#include "armplan/solver/arm.hpp"

namespace armplan {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double deg(double d) { return d * kPi / 180.0; }

void tube(std::vector<CollisionSphere>& out, int frame, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
          double rho) {
  const double length = (b - a).norm();
  const int gaps = std::max(1, static_cast<int>(std::ceil(length / (1.5 * rho))));
  for (int i = 0; i <= gaps; ++i) out.push_back({frame, a + (b - a) * (static_cast<double>(i) / gaps), 1.25 * rho});
}

// The column above the mounting face starts high enough that its lowest sphere stays 1 cm above the
// face: a table plane at the base's z = 0 leaves the start free. (The base itself never moves.)
constexpr double kMountClearanceM = 0.01;
double above_mount(double rho) { return 1.25 * rho + kMountClearanceM; }

// Appends a joint rotation about z (sign +1) and returns the frame right after it.
int joint_z(KinematicChain& chain, int joint, double offset_rad = 0.0) {
  append_joint_rotation(chain, Eigen::Vector3d::UnitZ(), joint);
  chain.transforms.back().offset_rad = offset_rad;
  return static_cast<int>(chain.transforms.size());
}

void constant_x_rotation(KinematicChain& chain, double alpha_rad) {
  append_rotation(chain, Eigen::AngleAxisd(alpha_rad, Eigen::Vector3d::UnitX()).toRotationMatrix());
}

void symmetric_limits(Arm& arm, const std::vector<double>& q_max, const std::vector<double>& qd_max) {
  for (double q : q_max) arm.joint_min_rad.push_back(-q), arm.joint_max_rad.push_back(q);
  for (double v : qd_max) arm.velocity_min_rad_s.push_back(-v), arm.velocity_max_rad_s.push_back(v);
}

}  // namespace

// The seed's three joints (Eq. 1, unchanged, so its first nine frames are puma560's) and the
// spherical wrist: q4 about the forearm, q5 bending it (about y, sign -1 like q2 and q3), q6 about
// the flange axis, then the flange 56.25 mm beyond the wrist centre (d6 of Fu, Gonzalez & Lee,
// Robotics: Control, Sensing, Vision and Intelligence, 1987, Table 2.1). q = 0 points the arm and
// the flange straight up. Wrist limits from Corke's Robotics Toolbox (mdl_puma560: q4 -110..170,
// q5 -100..100, q6 -266..266 deg); velocities +-1 rad/s as the seed's.
Arm puma560_6_arm() {
  Arm arm = puma560_arm();
  arm.name = "puma560_6";
  KinematicChain& c = arm.chain;
  joint_z(c, 3);
  append_joint_rotation(c, -Eigen::Vector3d::UnitY(), 4);
  const int flange = joint_z(c, 5);
  append_translation(c, Eigen::Vector3d(0.0, 0.0, 0.05625));
  // The seed's model ends at the wrist housing (its last sphere, at the wrist centre); the flange
  // and its mounting face: rho 0.04 m.
  tube(arm.collision_spheres, flange, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 0.05625), 0.04);
  arm.joint_min_rad.insert(arm.joint_min_rad.end(), {deg(-110), deg(-100), deg(-266)});
  arm.joint_max_rad.insert(arm.joint_max_rad.end(), {deg(170), deg(100), deg(266)});
  arm.velocity_min_rad_s.assign(6, -1.0);
  arm.velocity_max_rad_s.assign(6, 1.0);
  return arm;
}

// Universal Robots' published DH parameters of the UR5e ("DH parameters for calculations of
// kinematics and dynamics", universal-robots.com): standard DH, A_i = Rz(q_i) Tz(d_i) Tx(a_i)
// Rx(alpha_i), d = (0.1625, 0, 0, 0.1333, 0.0997, 0.0996), a = (0, -0.425, -0.3922, 0, 0, 0),
// alpha = (pi/2, 0, 0, pi/2, -pi/2, 0). Limits from the UR5e technical specification: +-360 deg
// and +-180 deg/s on every joint. The DH line of the upper arm and forearm runs through the joint
// axes' common plane; the real tubes sit beside it along the shoulder axis (0.138 m out at the
// shoulder, back 0.131 m at the elbow: the offsets of Universal Robots' ROS description, whose
// sum with the wrist's is d4), which is where the spheres are: shoulder housing rho 0.075 m
// (base: 149 mm across), upper arm 0.06, elbow and forearm 0.05, wrists 0.045.
Arm ur5e_arm() {
  Arm arm;
  arm.name = "ur5e";
  KinematicChain& c = arm.chain;
  const double d[6] = {0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996};
  const double a[6] = {0.0, -0.425, -0.3922, 0.0, 0.0, 0.0};
  const double alpha[6] = {kPi / 2, 0.0, 0.0, kPi / 2, -kPi / 2, 0.0};
  int frame[6] = {};
  for (int i = 0; i < 6; ++i) {
    frame[i] = joint_z(c, i);
    append_translation(c, Eigen::Vector3d(0.0, 0.0, d[i]));
    append_translation(c, Eigen::Vector3d(a[i], 0.0, 0.0));
    constant_x_rotation(c, alpha[i]);
  }
  constexpr double kShoulder = 0.138, kForearm = 0.138 - 0.131;
  std::vector<CollisionSphere>& s = arm.collision_spheres;
  tube(s, frame[0], Eigen::Vector3d(0.0, 0.0, above_mount(0.075)), Eigen::Vector3d(0.0, 0.0, d[0]), 0.075);
  tube(s, frame[1], Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, kShoulder), 0.075);
  tube(s, frame[1], Eigen::Vector3d(0.0, 0.0, kShoulder), Eigen::Vector3d(a[1], 0.0, kShoulder), 0.06);
  tube(s, frame[1], Eigen::Vector3d(a[1], 0.0, kShoulder), Eigen::Vector3d(a[1], 0.0, kForearm), 0.05);
  tube(s, frame[2], Eigen::Vector3d(0.0, 0.0, kForearm), Eigen::Vector3d(a[2], 0.0, kForearm), 0.05);
  tube(s, frame[3], Eigen::Vector3d(0.0, 0.0, kForearm), Eigen::Vector3d(0.0, 0.0, d[3]), 0.045);
  tube(s, frame[4], Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, d[4]), 0.045);
  tube(s, frame[5], Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, d[5]), 0.045);
  symmetric_limits(arm, std::vector<double>(6, 2 * kPi), std::vector<double>(6, kPi));
  // The wrist is compact: the housings of wrists 1 and 3 overlap in every configuration.
  arm.self_collision_ignore = {{4, 6}};
  return arm;
}

// Franka Emika's published parameters of the Panda ("Robot and interface specifications",
// frankaemika.github.io/docs/control_parameters.html): Craig's modified DH, A_i = Rx(alpha_i)
// Tx(a_i) Rz(q_i) Tz(d_i), a = (0, 0, 0, 0.0825, -0.0825, 0, 0.088), d = (0.333, 0, 0.316, 0,
// 0.384, 0, 0), alpha = (0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2), then the flange Tz(0.107).
// Joint limits and maximum joint velocities from the same page. Spheres along the skeleton:
// shoulder rho 0.08 m, upper arm and elbow 0.07, forearm 0.065, wrist 0.06, flange 0.05.
Arm panda_arm() {
  Arm arm;
  arm.name = "panda";
  KinematicChain& c = arm.chain;
  const double a[7] = {0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088};
  const double d[7] = {0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0};
  const double alpha[7] = {0.0, -kPi / 2, kPi / 2, kPi / 2, -kPi / 2, kPi / 2, kPi / 2};
  const double rho[7] = {0.08, 0.08, 0.07, 0.07, 0.065, 0.06, 0.06};
  std::vector<CollisionSphere>& s = arm.collision_spheres;
  int previous = 0;  // the frame the next a_i runs in (before Rx(alpha_i), which does not move it)
  for (int i = 0; i < 7; ++i) {
    constant_x_rotation(c, alpha[i]);
    const int before_a = static_cast<int>(c.transforms.size());
    append_translation(c, Eigen::Vector3d(a[i], 0.0, 0.0));
    const int frame = joint_z(c, i);
    append_translation(c, Eigen::Vector3d(0.0, 0.0, d[i]));
    if (a[i] != 0.0) tube(s, before_a, Eigen::Vector3d::Zero(), Eigen::Vector3d(a[i], 0.0, 0.0), rho[i]);
    const double from = i == 0 ? above_mount(rho[i]) : 0.0;
    if (d[i] != 0.0) tube(s, frame, Eigen::Vector3d(0.0, 0.0, from), Eigen::Vector3d(0.0, 0.0, d[i]), rho[i]);
    previous = frame;
  }
  append_translation(c, Eigen::Vector3d(0.0, 0.0, 0.107));
  tube(s, previous, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 0.107), 0.05);
  arm.joint_min_rad = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  arm.joint_max_rad = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  arm.velocity_max_rad_s = {2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100};
  for (double v : arm.velocity_max_rad_s) arm.velocity_min_rad_s.push_back(-v);
  // Overlapping in every configuration: the elbow's two offset tubes (a4 on link 3, the forearm on
  // link 5, link 4 being the short a5 tube between), and the wrist's housings (links 5 and 7).
  arm.self_collision_ignore = {{3, 5}, {5, 7}};
  return arm;
}

}  // namespace armplan
