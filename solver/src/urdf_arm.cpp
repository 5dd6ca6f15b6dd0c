#include "armplan/solver/urdf.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include "sentence.hpp"

namespace armplan {
namespace {

// urdfdom reports why a parse failed through console_bridge, process-wide; the handler keeps the
// messages of the thread that parses (instead of printing them) so that they can be returned.
thread_local std::string parser_messages;

class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    if (!parser_messages.empty()) parser_messages += "; ";
    parser_messages += text;
  }
};

void capture_parser_messages() {
  static CaptureHandler handler;
  static std::once_flag once;
  std::call_once(once, [] {
    console_bridge::useOutputHandler(&handler);
    console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_WARN);
  });
}

UrdfArm failure(std::string element, std::string message) {
  UrdfArm out;
  out.element = std::move(element);
  out.message = std::move(message);
  return out;
}

std::string quoted(const char* kind, const std::string& name) { return std::string(kind) + " \"" + name + "\""; }

Eigen::Vector3d vector_of(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

Eigen::Matrix3d rotation_of(const urdf::Rotation& r) {
  Eigen::Quaterniond q(r.w, r.x, r.y, r.z);
  if (!(q.norm() > 0.0)) return Eigen::Matrix3d::Identity();
  return q.normalized().toRotationMatrix();
}

// <collision> elements per link as written, to catch the links whose geometry the parser dropped
// (an unknown shape makes urdfdom skip that link's other collision elements without an error).
std::map<std::string, int> collision_elements_per_link(const std::string& xml) {
  std::map<std::string, int> out;
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) return out;
  for (const TiXmlElement* link = robot->FirstChildElement("link"); link != nullptr;
       link = link->NextSiblingElement("link")) {
    const char* name = link->Attribute("name");
    if (name == nullptr) continue;
    int count = 0;
    for (const TiXmlElement* c = link->FirstChildElement("collision"); c != nullptr;
         c = c->NextSiblingElement("collision"))
      ++count;
    out[name] = count;
  }
  return out;
}

void cylinder_spheres(std::vector<CollisionSphere>& out, int frame, const Eigen::Matrix3d& rotation,
                      const Eigen::Vector3d& centre, double radius, double length) {
  const int n = std::max(1, static_cast<int>(std::ceil(length / std::max(radius, 1e-9))));
  const double h = length / n;
  const double r = std::sqrt(radius * radius + 0.25 * h * h);
  for (int i = 0; i < n; ++i) {
    const double z = -0.5 * length + (i + 0.5) * h;
    out.push_back({frame, centre + rotation * Eigen::Vector3d(0.0, 0.0, z), r});
  }
}

void box_spheres(std::vector<CollisionSphere>& out, int frame, const Eigen::Matrix3d& rotation,
                 const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
  int longest = 0;
  size.maxCoeff(&longest);
  const int a = (longest + 1) % 3, b = (longest + 2) % 3;
  const double second = std::max(size[a], size[b]);
  const int n = std::max(1, static_cast<int>(std::ceil(size[longest] / std::max(second, 1e-9))));
  const double h = size[longest] / n;
  const double r = 0.5 * std::sqrt(h * h + size[a] * size[a] + size[b] * size[b]);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d local = Eigen::Vector3d::Zero();
    local[longest] = -0.5 * size[longest] + (i + 0.5) * h;
    out.push_back({frame, centre + rotation * local, r});
  }
}

}  // namespace

UrdfArm arm_from_urdf(const UrdfChainSpec& spec) {
  capture_parser_messages();
  parser_messages.clear();
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(spec.xml);
  } catch (const std::exception& e) {
    parser_messages = e.what();
  }
  if (!model) {
    return failure("xml", "is not a URDF the parser accepts" + (parser_messages.empty() ? std::string() : ": " + parser_messages));
  }
  const urdf::LinkConstSharedPtr base = model->getLink(spec.base_link);
  if (!base) return failure("base_link", "names no link of the URDF (" + quoted("base_link", spec.base_link) + ")");
  const urdf::LinkConstSharedPtr tip = model->getLink(spec.tip_link);
  if (!tip) return failure("tip_link", "names no link of the URDF (" + quoted("tip_link", spec.tip_link) + ")");

  // The path tip -> base through parents (a URDF is a tree, so it is unique when it exists).
  std::vector<urdf::LinkConstSharedPtr> path{tip};
  while (path.back() != base) {
    urdf::LinkConstSharedPtr parent = path.back()->getParent();
    if (!parent) {
      return failure("tip_link", "link \"" + spec.tip_link + "\" is not below base_link \"" + spec.base_link +
                                     "\" in the URDF's tree, so they bound no serial chain");
    }
    path.push_back(parent);
  }
  std::reverse(path.begin(), path.end());

  UrdfArm out;
  Arm arm;
  arm.name = "urdf";
  KinematicChain& chain = arm.chain;
  std::map<std::string, int> frame_of{{base->name, 0}};
  out.link_frames.push_back({base->name, 0});
  bool moved = false;
  std::map<std::string, bool> moves{{base->name, false}};
  for (size_t i = 1; i < path.size(); ++i) {
    const urdf::JointConstSharedPtr joint = path[i]->parent_joint;
    if (!joint) return failure(quoted("link", path[i]->name), "has no parent joint");
    const std::string where = quoted("joint", joint->name);
    const urdf::Pose& origin = joint->parent_to_joint_origin_transform;
    append_translation(chain, vector_of(origin.position));
    append_rotation(chain, rotation_of(origin.rotation));
    switch (joint->type) {
      case urdf::Joint::FIXED: break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS: {
        if (joint->mimic) {
          return failure(where, "is a mimic joint (of \"" + joint->mimic->joint_name +
                                    "\"); mimic joints are not supported: plan for the joints they follow");
        }
        const Eigen::Vector3d axis = vector_of(joint->axis);
        if (!axis.allFinite() || !(axis.norm() > 1e-12)) return failure(where, "has a zero or non-finite <axis>");
        const int j = chain.joint_count;
        if (j >= kMaxJoints) {
          return failure(where, detail::sentence("is joint ", j + 1, " of the chain; at most ", kMaxJoints,
                                                 " joints are supported"));
        }
        append_joint_rotation(chain, axis, j);
        out.joint_names.push_back(joint->name);
        double lo = -kContinuousJointRangeRad, hi = kContinuousJointRangeRad, v = kUrdfDefaultVelocityRadS;
        if (joint->limits) {
          if (joint->type == urdf::Joint::REVOLUTE) lo = joint->limits->lower, hi = joint->limits->upper;
          if (joint->limits->velocity > 0.0) v = joint->limits->velocity;
        }
        if (!std::isfinite(lo) || !std::isfinite(hi) || std::abs(lo) > kMaxUrdfAngleRad ||
            std::abs(hi) > kMaxUrdfAngleRad || lo > hi) {
          return failure(where, detail::sentence("has limits lower ", lo, ", upper ", hi, "; they must satisfy -",
                                                 kMaxUrdfAngleRad, " <= lower <= upper <= ", kMaxUrdfAngleRad, " rad"));
        }
        if (!std::isfinite(v) || v > 100.0) return failure(where, detail::sentence("has velocity limit ", v, "; at most 100 rad/s"));
        arm.joint_min_rad.push_back(lo);
        arm.joint_max_rad.push_back(hi);
        arm.velocity_min_rad_s.push_back(-v);
        arm.velocity_max_rad_s.push_back(v);
        moved = true;
        break;
      }
      case urdf::Joint::PRISMATIC:
        return failure(where, "is prismatic; only revolute, continuous and fixed joints are supported");
      default:
        return failure(where, "is floating, planar or of unknown type; only revolute, continuous and fixed joints are supported");
    }
    frame_of[path[i]->name] = static_cast<int>(chain.transforms.size());
    moves[path[i]->name] = moved;
    out.link_frames.push_back({path[i]->name, static_cast<int>(chain.transforms.size())});
  }
  if (chain.joint_count == 0) {
    return failure("tip_link", "the chain from \"" + spec.base_link + "\" to \"" + spec.tip_link + "\" has no revolute or continuous joint");
  }
  append_translation(chain, spec.tool_offset_m);

  // Collision geometry: the request's spheres for a link replace the URDF's.
  std::map<std::string, bool> given;
  for (const LinkSphere& s : spec.link_spheres) {
    if (frame_of.find(s.link) == frame_of.end()) {
      return failure("link_spheres", "name link \"" + s.link + "\", which is not on the chain from \"" + spec.base_link +
                                         "\" to \"" + spec.tip_link + "\"");
    }
    given[s.link] = true;
  }
  const std::map<std::string, int> written = collision_elements_per_link(spec.xml);
  for (size_t i = 0; i < path.size(); ++i) {
    const urdf::LinkConstSharedPtr& link = path[i];
    const int frame = frame_of[link->name];
    if (given[link->name]) {
      for (const LinkSphere& s : spec.link_spheres)
        if (s.link == link->name) arm.collision_spheres.push_back({frame, s.center_m, s.radius_m});
      continue;
    }
    if (!moves[link->name]) continue;
    const auto w = written.find(link->name);
    if (w != written.end() && w->second != static_cast<int>(link->collision_array.size())) {
      return failure(quoted("link", link->name),
                     detail::sentence("has ", w->second, " <collision> elements but the URDF parser read ",
                                      link->collision_array.size(),
                                      " (a shape it does not know, such as <capsule>, drops the others): use "
                                      "sphere, cylinder or box, or give collision spheres for this link"));
    }
    for (const urdf::CollisionSharedPtr& c : link->collision_array) {
      if (!c || !c->geometry) continue;
      const Eigen::Matrix3d r = rotation_of(c->origin.rotation);
      const Eigen::Vector3d p = vector_of(c->origin.position);
      switch (c->geometry->type) {
        case urdf::Geometry::SPHERE: {
          const auto* s = static_cast<const urdf::Sphere*>(c->geometry.get());
          arm.collision_spheres.push_back({frame, p, s->radius});
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto* s = static_cast<const urdf::Cylinder*>(c->geometry.get());
          cylinder_spheres(arm.collision_spheres, frame, r, p, s->radius, s->length);
          break;
        }
        case urdf::Geometry::BOX: {
          const auto* s = static_cast<const urdf::Box*>(c->geometry.get());
          box_spheres(arm.collision_spheres, frame, r, p, vector_of(s->dim));
          break;
        }
        default:
          return failure(quoted("link", link->name),
                         "has mesh collision geometry, which is not modelled: give collision spheres for this link "
                         "(arm.collision_spheres items with \"link\": \"" + link->name + "\")");
      }
    }
  }
  for (const CollisionSphere& s : arm.collision_spheres) {
    if (!s.center_m.allFinite() || !std::isfinite(s.radius_m) || s.radius_m < 0.0 || s.radius_m > 100.0 ||
        s.center_m.lpNorm<Eigen::Infinity>() > 100.0) {
      return failure("collision", "a link's collision geometry is not finite or not within 100 m");
    }
  }
  if (const std::string why = validate_arm(arm); !why.empty()) return failure("xml", why);
  out.arm = std::move(arm);
  return out;
}

}  // namespace armplan
