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

// True when the link or a link below it has a <collision> element (as parsed).
bool subtree_has_geometry(const urdf::ModelInterface& model, const urdf::Link& link, int depth = 0) {
  if (!link.collision_array.empty()) return true;
  if (depth > 1000) return true;  // a tree that deep is not a robot: assume the worst
  for (const urdf::JointSharedPtr& j : link.child_joints) {
    if (!j) continue;
    const urdf::LinkConstSharedPtr child = model.getLink(j->child_link_name);
    if (child && subtree_has_geometry(model, *child, depth + 1)) return true;
  }
  return false;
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

// What urdfdom must not see: a joint whose child is its own parent, a link that is the child of two
// joints, or a cycle of parents. urdfdom builds such a graph of shared pointers before it finds
// the tree has no root, and the cycle is never freed (608 bytes a request, found by fuzzing).
// Empty when the joints form a forest; else the joint to blame and why.
std::pair<std::string, std::string> joint_graph_problem(const std::string& xml) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) return {};  // urdfdom refuses it without building anything
  std::map<std::string, std::string> parent_of;
  for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint != nullptr;
       joint = joint->NextSiblingElement("joint")) {
    const char* name = joint->Attribute("name");
    const TiXmlElement* parent = joint->FirstChildElement("parent");
    const TiXmlElement* child = joint->FirstChildElement("child");
    const char* p = parent != nullptr ? parent->Attribute("link") : nullptr;
    const char* c = child != nullptr ? child->Attribute("link") : nullptr;
    if (name == nullptr || p == nullptr || c == nullptr) continue;  // urdfdom refuses these itself
    const std::string where = std::string("joint \"") + name + "\"";
    if (std::string(p) == c) return {where, "has link \"" + std::string(c) + "\" as its parent and its child"};
    if (!parent_of.emplace(c, p).second) return {where, "makes link \"" + std::string(c) + "\" the child of a second joint"};
  }
  for (const auto& [link, parent] : parent_of) {
    std::string at = parent;
    for (size_t hops = 0; hops <= parent_of.size(); ++hops) {
      if (at == link) return {"xml", "its joints form a cycle through link \"" + link + "\""};
      const auto up = parent_of.find(at);
      if (up == parent_of.end()) break;
      at = up->second;
    }
  }
  return {};
}

UrdfArm arm_from_urdf(const UrdfChainSpec& spec) {
  if (const auto [element, why] = joint_graph_problem(spec.xml); !element.empty()) return failure(element, why);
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
    if (!vector_of(origin.position).allFinite() || vector_of(origin.position).lpNorm<Eigen::Infinity>() > kMaxUrdfLengthM) {
      return failure(where, "has an origin beyond 100 m or not finite");
    }
    append_translation(chain, vector_of(origin.position));
    append_rotation(chain, rotation_of(origin.rotation));
    switch (joint->type) {
      case urdf::Joint::FIXED: break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC: {
        const bool prismatic = joint->type == urdf::Joint::PRISMATIC;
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
        if (prismatic) {
          append_joint_translation(chain, axis, j);
        } else {
          append_joint_rotation(chain, axis, j);
        }
        out.joint_names.push_back(joint->name);
        double lo = -kContinuousJointRangeRad, hi = kContinuousJointRangeRad, v = kUrdfDefaultVelocityRadS;
        if (joint->limits) {
          if (joint->type != urdf::Joint::CONTINUOUS) lo = joint->limits->lower, hi = joint->limits->upper;
          if (joint->limits->velocity > 0.0) v = joint->limits->velocity;
        }
        // A prismatic joint's q is a length (m, m/s), bounded like every URDF length.
        const double bound = prismatic ? kMaxUrdfLengthM : kMaxUrdfAngleRad;
        const char* unit = prismatic ? " m" : " rad";
        if (!std::isfinite(lo) || !std::isfinite(hi) || std::abs(lo) > bound || std::abs(hi) > bound || lo > hi) {
          return failure(where, detail::sentence("has limits lower ", lo, ", upper ", hi, "; they must satisfy -", bound,
                                                 " <= lower <= upper <= ", bound, unit));
        }
        if (!std::isfinite(v) || v > 100.0) {
          return failure(where, detail::sentence("has velocity limit ", v, "; at most 100", unit, "/s"));
        }
        arm.joint_min_rad.push_back(lo);
        arm.joint_max_rad.push_back(hi);
        arm.velocity_min_rad_s.push_back(-v);
        arm.velocity_max_rad_s.push_back(v);
        moved = true;
        break;
      }
      default:
        return failure(where, "is floating, planar or of unknown type; only revolute, continuous, prismatic and fixed joints are supported");
    }
    frame_of[path[i]->name] = static_cast<int>(chain.transforms.size());
    moves[path[i]->name] = moved;
    out.link_frames.push_back({path[i]->name, static_cast<int>(chain.transforms.size())});
  }
  if (chain.joint_count == 0) {
    return failure("tip_link", "the chain from \"" + spec.base_link + "\" to \"" + spec.tip_link + "\" has no revolute, continuous or prismatic joint");
  }
  if (!spec.tool_offset_m.allFinite() || spec.tool_offset_m.lpNorm<Eigen::Infinity>() > kMaxUrdfLengthM) {
    return failure("tool_offset", "must be finite and within 100 m");
  }
  append_translation(chain, spec.tool_offset_m);

  // The links whose geometry is modelled, each placed in a chain frame: the path's links that move,
  // and the links fixed to them off the path (a hand, a camera), through their fixed joints. A link
  // that a movable joint hangs off the path is not planned, so it must be covered by the request's
  // spheres for the path link it hangs from.
  struct Placement {
    urdf::LinkConstSharedPtr link;
    int frame;
    Eigen::Matrix3d rotation;  // link frame -> chain frame
    Eigen::Vector3d offset_m;
  };
  std::vector<Placement> placed;
  std::map<std::string, bool> given;
  for (const LinkSphere& s : spec.link_spheres) given[s.link] = true;
  std::map<std::string, bool> on_path;
  for (const urdf::LinkConstSharedPtr& link : path) on_path[link->name] = true;
  for (const urdf::LinkConstSharedPtr& link : path) {
    if (!moves[link->name]) continue;
    placed.push_back({link, frame_of[link->name], Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()});
    for (size_t at = placed.size() - 1; at < placed.size(); ++at) {
      const Placement here = placed[at];  // (copied: placed grows below)
      for (const urdf::JointSharedPtr& child_joint : here.link->child_joints) {
        if (!child_joint || on_path[child_joint->child_link_name]) continue;
        const urdf::LinkConstSharedPtr child = model->getLink(child_joint->child_link_name);
        if (!child) continue;
        if (child_joint->type != urdf::Joint::FIXED) {
          // Nothing to collide (no collision element below it), or the request's spheres for the
          // path link cover it.
          if (given[link->name] || !subtree_has_geometry(*model, *child)) continue;
          return failure(quoted("joint", child_joint->name),
                         "moves link \"" + child->name + "\" off the chain from \"" + spec.base_link + "\" to \"" +
                             spec.tip_link + "\", which is not planned: give collision spheres for link \"" +
                             link->name + "\" that cover it (they replace its URDF geometry), or plan to a tip_link beyond it");
        }
        const urdf::Pose& o = child_joint->parent_to_joint_origin_transform;
        const Eigen::Vector3d t = vector_of(o.position);
        if (!t.allFinite() || t.lpNorm<Eigen::Infinity>() > kMaxUrdfLengthM) {
          return failure(quoted("joint", child_joint->name), "has an origin beyond 100 m or not finite");
        }
        placed.push_back({child, here.frame, here.rotation * rotation_of(o.rotation), here.offset_m + here.rotation * t});
      }
    }
  }
  std::map<std::string, bool> modelled;
  for (const Placement& p : placed) modelled[p.link->name] = true;
  for (const LinkSphere& s : spec.link_spheres) {
    if (!modelled[s.link] && !on_path[s.link]) {
      return failure("link_spheres", "name link \"" + s.link + "\", which is neither on the chain from \"" +
                                         spec.base_link + "\" to \"" + spec.tip_link + "\" nor fixed to a link on it");
    }
  }
  const std::map<std::string, int> written = collision_elements_per_link(spec.xml);
  // The spheres a covering makes, counted before any is made (a cylinder of radius 1e-9 would make
  // a billion).
  auto count_fits = [&](double count) {
    return std::isfinite(count) && static_cast<double>(arm.collision_spheres.size()) + count <=
                                        static_cast<double>(kMaxUrdfCollisionSpheres);
  };
  const std::string too_many = detail::sentence("makes more than ", kMaxUrdfCollisionSpheres,
                                                " collision spheres: give collision spheres for the largest links");
  auto positive_size = [](double v) { return std::isfinite(v) && v > 0.0 && v <= kMaxUrdfLengthM; };
  for (const LinkSphere& s : spec.link_spheres) {
    if (on_path[s.link] && !moves[s.link]) continue;  // fixed to the base: never moves
    for (const Placement& p : placed) {
      if (p.link->name != s.link) continue;
      if (!count_fits(1.0)) return failure("link_spheres", too_many);
      arm.collision_spheres.push_back({p.frame, p.offset_m + p.rotation * s.center_m, s.radius_m});
    }
  }
  for (const Placement& placement : placed) {
    const urdf::LinkConstSharedPtr& link = placement.link;
    if (given[link->name]) continue;
    const std::string where = quoted("link", link->name);
    const auto w = written.find(link->name);
    if (w != written.end() && w->second != static_cast<int>(link->collision_array.size())) {
      return failure(where, detail::sentence("has ", w->second, " <collision> elements but the URDF parser read ",
                                             link->collision_array.size(),
                                             " (a shape it does not know, such as <capsule>, drops the others): use "
                                             "sphere, cylinder or box, or give collision spheres for this link"));
    }
    for (const urdf::CollisionSharedPtr& c : link->collision_array) {
      if (!c || !c->geometry) continue;
      const Eigen::Matrix3d r = placement.rotation * rotation_of(c->origin.rotation);
      const Eigen::Vector3d local = vector_of(c->origin.position);
      if (!local.allFinite() || local.lpNorm<Eigen::Infinity>() > kMaxUrdfLengthM) {
        return failure(where, "has a collision origin beyond 100 m or not finite");
      }
      const Eigen::Vector3d p = placement.offset_m + placement.rotation * local;
      const int frame = placement.frame;
      switch (c->geometry->type) {
        case urdf::Geometry::SPHERE: {
          const auto* g = static_cast<const urdf::Sphere*>(c->geometry.get());
          if (!(std::isfinite(g->radius) && g->radius >= 0.0 && g->radius <= kMaxUrdfLengthM))
            return failure(where, "has a sphere whose radius is not in [0, 100] m");
          if (!count_fits(1.0)) return failure(where, too_many);
          arm.collision_spheres.push_back({frame, p, g->radius});
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto* g = static_cast<const urdf::Cylinder*>(c->geometry.get());
          if (!positive_size(g->radius) || !positive_size(g->length))
            return failure(where, "has a cylinder whose radius or length is not in (0, 100] m");
          if (!count_fits(std::ceil(g->length / g->radius))) return failure(where, too_many);
          cylinder_spheres(arm.collision_spheres, frame, r, p, g->radius, g->length);
          break;
        }
        case urdf::Geometry::BOX: {
          const auto* g = static_cast<const urdf::Box*>(c->geometry.get());
          const Eigen::Vector3d size = vector_of(g->dim);
          if (!positive_size(size.x()) || !positive_size(size.y()) || !positive_size(size.z()))
            return failure(where, "has a box whose sides are not in (0, 100] m");
          Eigen::Vector3d sorted = size;
          std::sort(sorted.data(), sorted.data() + 3);
          if (!count_fits(std::ceil(sorted[2] / sorted[1]))) return failure(where, too_many);
          box_spheres(arm.collision_spheres, frame, r, p, size);
          break;
        }
        default:
          return failure(where, "has mesh collision geometry, which is not modelled: give collision spheres for this link "
                                "(arm.collision_spheres items with \"link\": \"" + link->name + "\")");
      }
    }
  }
  for (const CollisionSphere& sphere : arm.collision_spheres) {
    if (!sphere.center_m.allFinite() || !std::isfinite(sphere.radius_m) || sphere.radius_m < 0.0 ||
        sphere.radius_m > kMaxUrdfLengthM || sphere.center_m.lpNorm<Eigen::Infinity>() > kMaxUrdfLengthM) {
      return failure("collision", "a link's collision geometry is not finite or not within 100 m");
    }
  }
  if (const std::string why = validate_arm(arm); !why.empty()) return failure("xml", why);
  out.arm = std::move(arm);
  return out;
}

}  // namespace armplan
