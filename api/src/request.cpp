#include "armplan/api/request.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "armplan/api/limits.hpp"
#include "armplan/api/response.hpp"
#include "armplan/solver/collision.hpp"
#include "armplan/solver/urdf.hpp"
#include "arm_json.hpp"
#include "json_read.hpp"

namespace armplan::api {
namespace {

using namespace detail;
namespace lim = limits;

constexpr Range kAngle = closed(-lim::kMaxAngleRad, lim::kMaxAngleRad);
constexpr Range kLength = closed(-lim::kMaxLengthM, lim::kMaxLengthM);
constexpr Range kWeight = closed(0.0, lim::kMaxWeight);

// ---------------------------------------------------------------------------------------------
// Text -> JSON. nlohmann's parser callback lets us follow where in the document the parser is, so
// that a number too large for a double (1e400) is blamed on its member, duplicate members are refused
// (the last one would otherwise silently win) and nesting is bounded.

struct DocumentError {
  ApiError error;
};

class DocumentTracker {
 public:
  bool operator()(int depth, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (depth >= lim::kMaxJsonDepth) {
          throw_error(pointer(), "maxDepth",
                      "nesting deeper than " + std::to_string(lim::kMaxJsonDepth) + " levels",
                      {{"limit", lim::kMaxJsonDepth}});
        }
        frames_.push_back(Frame{event == json::parse_event_t::array_start, 0, {}, {}});
        break;
      case json::parse_event_t::key: {
        Frame& top = frames_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second) {
          throw_error(pointer(), "duplicate member", "appears more than once in its object");
        }
        break;
      }
      case json::parse_event_t::value:
        element_done();
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        element_done();
        break;
    }
    return true;
  }

  // Pointer of the value being parsed now.
  std::string pointer() const {
    std::string out;
    for (const Frame& f : frames_) out = f.is_array ? child(out, f.index) : child(out, f.key);
    return out;
  }

 private:
  struct Frame {
    bool is_array;
    std::size_t index;  // arrays: index of the element being parsed
    std::string key;    // objects: key of the member being parsed
    std::set<std::string> keys;
  };

  void element_done() {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().index;
  }

  [[noreturn]] static void throw_error(const std::string& field, const char* rule, const std::string& what,
                                       json extra = json::object()) {
    try {
      fail(field, rule, what, std::move(extra));
    } catch (ReadError& e) {
      throw DocumentError{std::move(e.error)};
    }
  }

  std::vector<Frame> frames_;
};

json parse_document(std::string_view body) {
  if (body.size() > lim::kMaxBodyBytes) {
    throw ReadError{make_error(ErrorCode::body_too_large,
                               "request body is " + std::to_string(body.size()) + " bytes, more than the " +
                                   std::to_string(lim::kMaxBodyBytes) + " accepted",
                               {}, {{"limit_bytes", lim::kMaxBodyBytes}, {"actual_bytes", body.size()}})};
  }
  DocumentTracker tracker;
  try {
    return json::parse(body.begin(), body.end(), std::ref(tracker));
  } catch (DocumentError& e) {
    throw ReadError{std::move(e.error)};
  } catch (const json::parse_error& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line 1, column 2: ..."; keep the sentence.
    std::string what = e.what();
    const auto bracket = what.find("] ");
    if (bracket != std::string::npos) what.erase(0, bracket + 2);
    throw ReadError{make_error(ErrorCode::invalid_json, "body is not valid JSON: " + what, {}, {{"byte", e.byte}})};
  } catch (const json::out_of_range&) {
    // The only out_of_range the parser raises is a number literal beyond a double's range.
    fail(tracker.pointer(), "finite", "number is too large to represent (beyond +-1.8e308)");
  }
}

// ---------------------------------------------------------------------------------------------
// JSON -> PlanRequest.

std::vector<std::string> known_presets() {
  std::vector<std::string> names = arm_preset_names();
  names.emplace_back("custom");
  names.emplace_back("urdf");
  return names;
}

// Where the URDF reader's complaint belongs in the request.
std::string urdf_field(const std::string& element) {
  if (element == "base_link" || element == "tip_link" || element == "tool_offset") return "/arm/" + element;
  if (element == "link_spheres") return "/arm/collision_spheres";
  return "/arm/urdf";
}

// arm.urdf with base_link, tip_link, tool_offset and collision_spheres that name links. The chain
// frame of each link on the path into link_frames (self_collision_ignore may name them).
Arm read_urdf_arm(const json& value, std::vector<std::pair<std::string, int>>& link_frames) {
  UrdfChainSpec spec;
  const json& urdf = required_member(value, "/arm", "urdf");
  if (!urdf.is_string()) fail("/arm/urdf", "type", std::string("must be a string (the URDF XML), got ") + type_name(urdf));
  if (urdf.get_ref<const std::string&>().size() > lim::kMaxUrdfBytes) {
    fail("/arm/urdf", "maxLength",
         "is " + std::to_string(urdf.get_ref<const std::string&>().size()) + " bytes, more than the " +
             std::to_string(lim::kMaxUrdfBytes) + " accepted",
         {{"limit", lim::kMaxUrdfBytes}});
  }
  spec.xml = urdf.get<std::string>();
  spec.base_link = read_string(required_member(value, "/arm", "base_link"), "/arm/base_link");
  spec.tip_link = read_string(required_member(value, "/arm", "tip_link"), "/arm/tip_link");
  if (const json* v = find_member(value, "tool_offset")) {
    const std::vector<double> t = read_numbers(*v, "/arm/tool_offset", 3, kLength);
    spec.tool_offset_m = Eigen::Vector3d(t[0], t[1], t[2]);
  }
  if (const json* v = find_member(value, "collision_spheres")) {
    require_items(*v, "/arm/collision_spheres", 0, lim::kMaxCollisionSpheres);
    for (std::size_t i = 0; i < v->size(); ++i) {
      const std::string p = child("/arm/collision_spheres", i);
      const json& item = (*v)[i];
      require_object(item, p);
      if (find_member(item, "frame") != nullptr) {
        fail(child(p, "frame"), "link, not frame",
             "is not allowed with /arm/urdf: a URDF arm's collision spheres name their link (\"link\"), whose "
             "URDF collision geometry they replace");
      }
      expect_object(item, p, {"link", "center", "radius"});
      LinkSphere s;
      s.link = read_string(required_member(item, p, "link"), child(p, "link"));
      const std::vector<double> c = read_numbers(required_member(item, p, "center"), child(p, "center"), 3, kLength);
      s.center_m = Eigen::Vector3d(c[0], c[1], c[2]);
      s.radius_m = read_number(required_member(item, p, "radius"), child(p, "radius"), closed(0.0, lim::kMaxRadiusM));
      spec.link_spheres.push_back(std::move(s));
    }
  }
  UrdfArm got = arm_from_urdf(spec);
  if (!got.arm) {
    fail(urdf_field(got.element), "urdf", got.element.rfind("joint", 0) == 0 || got.element.rfind("link", 0) == 0
                                              ? got.element + " " + got.message
                                              : got.message,
         {{"element", got.element}});
  }
  if (got.arm->chain.transforms.size() > lim::kMaxChainTransforms) {
    fail("/arm/urdf", "maxItems",
         "makes a chain of " + std::to_string(got.arm->chain.transforms.size()) + " elementary transforms, more than " +
             std::to_string(lim::kMaxChainTransforms),
         {{"limit", lim::kMaxChainTransforms}});
  }
  if (got.arm->collision_spheres.size() > lim::kMaxCollisionSpheres) {
    fail("/arm/urdf", "maxItems",
         "its collision geometry makes " + std::to_string(got.arm->collision_spheres.size()) + " spheres, more than " +
             std::to_string(lim::kMaxCollisionSpheres) + ": give collision spheres for the largest links",
         {{"limit", lim::kMaxCollisionSpheres}});
  }
  link_frames = std::move(got.link_frames);
  return std::move(*got.arm);
}

// arm.self_collision_ignore: pairs of links, each a link index (0 the base, then one per
// joint-driven transform, as Arm::self_collision_ignore) or, for a URDF arm, the name of a link on
// the chain.
std::vector<std::array<int, 2>> read_self_collision_ignore(const json& value, const Arm& arm,
                                                          const std::vector<std::pair<std::string, int>>* link_frames) {
  const std::string ptr = "/arm/self_collision_ignore";
  require_items(value, ptr, 0, lim::kMaxSelfCollisionIgnore);
  const int links = moving_link_count(arm.chain);
  std::vector<std::array<int, 2>> out;
  for (std::size_t i = 0; i < value.size(); ++i) {
    const std::string p = child(ptr, i);
    require_items(value[i], p, 2, 2);
    std::array<int, 2> pair{};
    for (std::size_t e = 0; e < 2; ++e) {
      const json& item = value[i][e];
      const std::string q = child(p, e);
      if (item.is_string()) {
        if (link_frames == nullptr) {
          fail(q, "type", "must be a link index (an integer): link names apply only to a URDF arm (/arm/urdf)");
        }
        const std::string& name = item.get_ref<const std::string&>();
        const auto found = std::find_if(link_frames->begin(), link_frames->end(),
                                        [&](const auto& lf) { return lf.first == name; });
        if (found == link_frames->end()) {
          fail(q, "link", "names link \"" + name + "\", which is not on the chain from /arm/base_link to /arm/tip_link");
        }
        pair[e] = link_of_frame(arm.chain, found->second);
      } else {
        pair[e] = read_integer(item, q, 0, links);
      }
    }
    out.push_back(pair);
  }
  return out;
}

Arm read_arm(const json* value) {
  if (value == nullptr) return *arm_preset("puma560");
  const std::string ptr = "/arm";
  expect_object(*value, ptr,
                {"preset", "link_lengths", "joint_min", "joint_max", "velocity_min", "velocity_max", "chain",
                 "acceleration_max", "collision_spheres", "self_collision_ignore", "urdf", "base_link", "tip_link",
                 "tool_offset"});
  const json* chain = find_member(*value, "chain");
  const json* urdf = find_member(*value, "urdf");
  const json* link_lengths = find_member(*value, "link_lengths");
  const json* preset_value = find_member(*value, "preset");
  const std::vector<std::string> presets = known_presets();
  const std::string preset = preset_value != nullptr ? presets[read_enum(*preset_value, "/arm/preset", presets)]
                             : urdf != nullptr      ? "urdf"
                             : chain != nullptr     ? "custom"
                                                    : "puma560";
  if (urdf == nullptr) {
    for (const char* key : {"base_link", "tip_link", "tool_offset"}) {
      if (find_member(*value, key) != nullptr) fail(child(ptr, key), "urdf only", "applies only together with /arm/urdf");
    }
  }

  Arm arm;
  std::vector<std::pair<std::string, int>> link_frames;
  if (urdf != nullptr) {
    if (preset != "urdf") {
      fail("/arm/preset", "enum", "must be absent or \"urdf\" together with /arm/urdf", {{"allowed", {"urdf"}}});
    }
    if (chain != nullptr) fail("/arm/chain", "not with urdf", "is not allowed together with /arm/urdf");
    if (link_lengths != nullptr) fail("/arm/link_lengths", "not with urdf", "is not allowed together with /arm/urdf");
    arm = read_urdf_arm(*value, link_frames);
  } else if (preset == "urdf") {
    fail("/arm/urdf", "required", "is required when /arm/preset is \"urdf\"");
  } else if (chain != nullptr) {
    if (preset != "custom") {
      fail("/arm/preset", "enum", "must be absent or \"custom\" together with /arm/chain", {{"allowed", {"custom"}}});
    }
    if (link_lengths != nullptr) fail("/arm/link_lengths", "not with chain", "is not allowed together with /arm/chain");
    arm.name = "custom";
    arm.chain = read_chain(*chain, "/arm/chain");
    // A custom chain has no limits to inherit, except the velocity default of 1 rad/s.
    required_member(*value, ptr, "joint_min");
    required_member(*value, ptr, "joint_max");
    const auto n = static_cast<std::size_t>(arm.chain.joint_count);
    arm.velocity_min_rad_s.assign(n, -1.0);
    arm.velocity_max_rad_s.assign(n, 1.0);
  } else if (preset == "custom") {
    fail("/arm/chain", "required", "is required when /arm/preset is \"custom\"");
  } else if (link_lengths != nullptr) {
    if (preset != "puma560") {
      fail("/arm/link_lengths", "puma560 only", "applies only to the puma560 preset, not \"" + preset + "\"");
    }
    const std::vector<double> l = read_numbers(*link_lengths, "/arm/link_lengths", lim::kPuma560LinkCount, kLength);
    arm = puma560_arm({l[0], l[1], l[2], l[3], l[4], l[5]});
  } else {
    arm = *arm_preset(preset);
  }

  const auto n = static_cast<std::size_t>(arm.joint_count());
  const auto read_override = [&](const char* key, std::vector<double>& into, const Range& range) {
    if (const json* v = find_member(*value, key)) into = read_numbers(*v, child(ptr, key), n, range);
  };
  read_override("joint_min", arm.joint_min_rad, kAngle);
  read_override("joint_max", arm.joint_max_rad, kAngle);
  // Standing still must stay possible: velocity_min <= 0 <= velocity_max (the schema says the same).
  read_override("velocity_min", arm.velocity_min_rad_s, closed(-lim::kMaxVelocityRadS, 0.0));
  read_override("velocity_max", arm.velocity_max_rad_s, closed(0.0, lim::kMaxVelocityRadS));
  read_override("acceleration_max", arm.acceleration_max_rad_s2, left_open(0.0, lim::kMaxAccelerationRadS2));
  // validate_arm() would refuse min > max as well, but could not say which joint; name it here.
  for (std::size_t j = 0; j < n; ++j) {
    if (!(arm.joint_min_rad[j] <= arm.joint_max_rad[j])) {
      const char* key = find_member(*value, "joint_max") != nullptr ? "joint_max" : "joint_min";
      fail(child(child(ptr, key), j), "joint_min <= joint_max",
           "joint " + std::to_string(j) + " has joint_min " + number_text(arm.joint_min_rad[j]) + " > joint_max " +
               number_text(arm.joint_max_rad[j]),
           {{"joint", j}, {"joint_min", arm.joint_min_rad[j]}, {"joint_max", arm.joint_max_rad[j]}});
    }
  }
  // A chain has no spheres unless it gives them; given to a preset, they replace the preset's.
  if (const json* v = find_member(*value, "collision_spheres"); v != nullptr && urdf == nullptr) {
    arm.collision_spheres = read_collision_spheres(*v, "/arm/collision_spheres", arm.chain.transforms.size());
  }
  // Given, the list replaces the preset's (which GET /v1/presets shows).
  if (const json* v = find_member(*value, "self_collision_ignore")) {
    arm.self_collision_ignore = read_self_collision_ignore(*v, arm, urdf != nullptr ? &link_frames : nullptr);
  }
  if (const std::string why = validate_arm(arm); !why.empty()) fail(ptr, "arm", why);
  return arm;
}

// Values within this of norm 1 are kept as given, others are scaled to norm 1: the scaled value stays
// within it, so that parse(serialize(r)) is r again.
constexpr double kKeptUnitNorm = 1e-12;

// [w, x, y, z] with norm 1 within kUnitTolerance (rule unit), scaled to norm 1 beyond rounding.
Eigen::Quaterniond read_unit_quaternion(const json& value, const std::string& pointer) {
  const double bound = 1.0 + lim::kUnitTolerance;  // implied by the norm
  const std::vector<double> q = read_numbers(value, pointer, 4, closed(-bound, bound));
  Eigen::Quaterniond out(q[0], q[1], q[2], q[3]);
  const double norm = out.norm();
  if (!(std::abs(norm - 1.0) <= lim::kUnitTolerance)) {
    fail(pointer, "unit",
         "must be a unit quaternion [w, x, y, z] (norm 1 within " + number_text(lim::kUnitTolerance) +
             "), got norm " + number_text(norm),
         {{"norm", norm}, {"tolerance", lim::kUnitTolerance}});
  }
  if (std::abs(norm - 1.0) > kKeptUnitNorm) out.normalize();
  return out;
}

Eigen::Vector3d read_vector3(const json& object, const std::string& pointer, std::string_view key) {
  const std::vector<double> v = read_numbers(required_member(object, pointer, key), child(pointer, key), 3, kLength);
  return {v[0], v[1], v[2]};
}

Obstacle read_obstacle(const json& item, const std::string& p) {
  require_object(item, p);
  Obstacle o;
  if (const json* t = find_member(item, "type")) {
    constexpr Obstacle::Kind kinds[] = {Obstacle::Kind::sphere, Obstacle::Kind::box, Obstacle::Kind::plane};
    o.kind = kinds[read_enum(*t, child(p, "type"), {"sphere", "box", "plane"})];
  }
  // Members depend on the type (the schema's oneOf), as for the chain's elements.
  switch (o.kind) {
    case Obstacle::Kind::sphere:
      require_members(item, p, {"type", "center", "radius"});
      o.center_m = read_vector3(item, p, "center");
      o.radius_m = read_number(required_member(item, p, "radius"), child(p, "radius"), left_open(0.0, lim::kMaxRadiusM));
      break;
    case Obstacle::Kind::box: {
      require_members(item, p, {"type", "center", "size", "orientation"});
      o.center_m = read_vector3(item, p, "center");
      const std::vector<double> size =
          read_numbers(required_member(item, p, "size"), child(p, "size"), 3, left_open(0.0, lim::kMaxLengthM));
      o.size_m = Eigen::Vector3d(size[0], size[1], size[2]);
      if (const json* v = find_member(item, "orientation")) o.orientation = read_unit_quaternion(*v, child(p, "orientation"));
      break;
    }
    case Obstacle::Kind::plane: {
      require_members(item, p, {"type", "point", "normal"});
      o.center_m = read_vector3(item, p, "point");
      o.normal = read_vector3(item, p, "normal");
      const double norm = o.normal.norm();
      if (!(norm >= lim::kMinNormalLength)) {
        fail(child(p, "normal"), "non-zero",
             "must be a non-zero vector (length at least " + number_text(lim::kMinNormalLength) + "), got length " +
                 number_text(norm),
             {{"limit", lim::kMinNormalLength}, {"norm", norm}});
      }
      if (std::abs(norm - 1.0) > kKeptUnitNorm) o.normal /= norm;
      break;
    }
  }
  return o;
}

std::vector<Obstacle> read_obstacles(const json* value) {
  std::vector<Obstacle> out;
  if (value == nullptr) return out;
  const std::string ptr = "/obstacles";
  require_items(*value, ptr, 0, lim::kMaxObstacles);
  out.reserve(value->size());
  for (std::size_t i = 0; i < value->size(); ++i) out.push_back(read_obstacle((*value)[i], child(ptr, i)));
  return out;
}

CollisionSettings read_collision(const json* value) {
  CollisionSettings c;
  if (value == nullptr) return c;
  const std::string ptr = "/collision";
  expect_object(*value, ptr, {"model", "continuous", "substeps", "self_collision"});
  if (const json* v = find_member(*value, "model")) {
    c.model = read_enum(*v, "/collision/model", {"arm", "end_effector"}) == 0 ? CollisionModel::arm
                                                                              : CollisionModel::end_effector;
  }
  if (const json* v = find_member(*value, "continuous")) c.continuous = read_bool(*v, "/collision/continuous");
  if (const json* v = find_member(*value, "substeps")) c.substeps = read_integer(*v, "/collision/substeps", 1, lim::kMaxSubsteps);
  if (const json* v = find_member(*value, "self_collision")) c.self_collision = read_bool(*v, "/collision/self_collision");
  return c;
}

// collision.model "arm" needs bodies to keep clear: the arm's spheres (a chain has none unless it gives them).
void check_collision_bodies(const json& body, const Problem& p) {
  if (p.collision.model != CollisionModel::arm || p.obstacles.empty() || !p.arm.collision_spheres.empty()) return;
  const json* arm = find_member(body, "arm");
  const json* given = arm != nullptr ? find_member(*arm, "collision_spheres") : nullptr;
  const std::string why = "collision.model \"arm\" (the default) keeps the arm's collision spheres clear of the obstacles, "
                          "and this arm has none: give them, or set collision.model to \"end_effector\"";
  if (given == nullptr) fail("/arm/collision_spheres", "required", "is required: " + why);
  fail("/arm/collision_spheres", "minItems", "must not be empty: " + why, {{"limit", 1}, {"actual", 0}});
}

// The clearance constraints' rows (steps x (samples per step x bodies x obstacles + the self pairs'
// samples), as check_request() counts them), bounded before anything is built.
void check_clearance_rows(const json& body, const PlanRequest& r) {
  const Problem& p = r.problem;
  const double rows = clearance_row_bound(r);
  if (rows <= lim::kMaxClearanceRows) return;
  const int steps = r.method == Method::direct ? direct_horizon_steps(r.direct.terminal_time_s, p.dt_s) : r.mpc.horizon;
  const int samples = std::max(1, substeps_for(p));
  const std::size_t bodies = collision_bodies(p.arm, p.collision.model).size();
  const json* collision = find_member(body, "collision");
  const bool substeps_given = collision != nullptr && find_member(*collision, "substeps") != nullptr;
  const std::string field = substeps_given ? "/collision/substeps" : p.obstacles.empty() ? "/collision/self_collision" : "/obstacles";
  fail(field, "clearance_rows",
       "the collision constraints would need " + number_text(rows) + " rows (" + std::to_string(steps) + " steps x (" +
           std::to_string(samples) + " samples per step x " + std::to_string(bodies) + " bodies x " +
           std::to_string(p.obstacles.size()) + " obstacles + the self-collision pairs' samples)), more than " +
           number_text(lim::kMaxClearanceRows) +
           ": fewer obstacles, spheres, steps or substeps, collision.continuous false or collision.self_collision false",
       {{"limit", lim::kMaxClearanceRows},
        {"rows", rows},
        {"steps", steps},
        {"substeps", samples},
        {"bodies", bodies},
        {"obstacles", p.obstacles.size()}});
}

Weights read_weights(const json* value, std::size_t n) {
  Weights w;
  w.R.assign(n, 1.0);  // spelled out so that an omitted R equals an explicit [1, ..., 1]
  if (value == nullptr) return w;
  const std::string ptr = "/weights";
  expect_object(*value, ptr, {"Q", "R", "Q_terminal", "orientation", "orientation_terminal"});
  if (const json* v = find_member(*value, "Q")) w.Q = read_numbers(*v, "/weights/Q", 3, kWeight);
  if (const json* v = find_member(*value, "R")) w.R = read_numbers(*v, "/weights/R", n, kWeight);
  if (const json* v = find_member(*value, "Q_terminal")) w.Q_terminal = read_numbers(*v, "/weights/Q_terminal", 3, kWeight);
  if (const json* v = find_member(*value, "orientation")) w.orientation = read_number(*v, "/weights/orientation", kWeight);
  if (const json* v = find_member(*value, "orientation_terminal")) {
    w.orientation_terminal = read_number(*v, "/weights/orientation_terminal", kWeight);
  }
  return w;
}

DirectSettings read_direct(const json* value, double dt_s, bool check_steps) {
  DirectSettings d;
  const json* t = nullptr;
  if (value != nullptr) {
    expect_object(*value, "/direct", {"terminal_time"});
    t = find_member(*value, "terminal_time");
    if (t != nullptr) d.terminal_time_s = read_number(*t, "/direct/terminal_time", left_open(0.0, lim::kMaxTerminalTimeS));
  }
  if (!check_steps) return d;
  // K sizes the whole NLP: bound it before anything is built. The ratio test first keeps the integer
  // conversion inside direct_horizon_steps() safe for a tiny dt.
  const std::string field = t != nullptr ? "/direct/terminal_time" : "/dt";
  const double ratio = d.terminal_time_s / dt_s;
  const std::string what = "terminal_time / dt gives more than " + std::to_string(lim::kMaxDirectSteps) + " steps";
  if (!(ratio <= lim::kMaxDirectSteps + 1.0)) {
    fail(field, "horizon_steps", what, {{"limit", lim::kMaxDirectSteps}, {"terminal_time", d.terminal_time_s}, {"dt", dt_s}});
  }
  const int k = direct_horizon_steps(d.terminal_time_s, dt_s);
  if (k < 1 || k > lim::kMaxDirectSteps) {
    fail(field, "horizon_steps", what + " (K = " + std::to_string(k) + ")",
         {{"limit", lim::kMaxDirectSteps}, {"steps", k}, {"terminal_time", d.terminal_time_s}, {"dt", dt_s}});
  }
  return d;
}

MpcSettings read_mpc(const json* value) {
  MpcSettings m;
  if (value == nullptr) return m;
  const std::string ptr = "/mpc";
  expect_object(*value, ptr,
                {"horizon", "stop_distance", "stop_angle", "max_steps", "terminal_weight", "warm_start_duals"});
  if (const json* v = find_member(*value, "horizon")) m.horizon = read_integer(*v, "/mpc/horizon", 1, lim::kMaxHorizon);
  if (const json* v = find_member(*value, "stop_distance")) {
    m.stop_distance_m = read_number(*v, "/mpc/stop_distance", left_open(0.0, lim::kMaxStopDistanceM));
  }
  if (const json* v = find_member(*value, "stop_angle")) {
    m.stop_angle_rad = read_number(*v, "/mpc/stop_angle", left_open(0.0, lim::kMaxStopAngleRad));
  }
  if (const json* v = find_member(*value, "max_steps")) m.max_steps = read_integer(*v, "/mpc/max_steps", 1, lim::kMaxMpcSteps);
  if (const json* v = find_member(*value, "terminal_weight")) {
    m.terminal_weight = read_number(*v, "/mpc/terminal_weight", closed(0.0, lim::kMaxTerminalWeight));
  }
  if (const json* v = find_member(*value, "warm_start_duals")) m.warm_start_duals = read_bool(*v, "/mpc/warm_start_duals");
  return m;
}

SolverSettings read_solver(const json* value) {
  SolverSettings s;
  if (value == nullptr) return s;
  const std::string ptr = "/solver";
  expect_object(*value, ptr,
                {"tolerance", "max_iterations", "time_limit_ms", "starting_strategy", "max_starts", "obstacle_margin",
                 "linear_solver"});
  if (const json* v = find_member(*value, "tolerance")) {
    s.tolerance = read_number(*v, "/solver/tolerance", closed(lim::kMinTolerance, lim::kMaxTolerance));
  }
  if (const json* v = find_member(*value, "max_iterations")) {
    s.max_iterations = read_integer(*v, "/solver/max_iterations", 1, lim::kMaxIterations);
  }
  if (const json* v = find_member(*value, "time_limit_ms")) {
    s.time_limit_ms = read_number(*v, "/solver/time_limit_ms", closed(lim::kMinTimeLimitMs, lim::kMaxTimeLimitMs));
  }
  if (const json* v = find_member(*value, "starting_strategy")) {
    s.starting_strategy = read_enum(*v, "/solver/starting_strategy", {"multi_start", "zero_controls"}) == 0
                              ? StartingStrategy::multi_start
                              : StartingStrategy::zero_controls;
  }
  if (const json* v = find_member(*value, "max_starts")) s.max_starts = read_integer(*v, "/solver/max_starts", 1, lim::kMaxStarts);
  if (const json* v = find_member(*value, "obstacle_margin")) {
    s.obstacle_margin_m = read_number(*v, "/solver/obstacle_margin", closed(0.0, lim::kMaxObstacleMarginM));
  }
  if (const json* v = find_member(*value, "linear_solver")) {
    s.linear_solver = read_enum(*v, "/solver/linear_solver", {"armplan_ldl", "mumps"}) == 0 ? LinearSolver::armplan_ldl
                                                                                           : LinearSolver::mumps;
  }
  return s;
}

PlanRequest read_request(const json& body) {
  expect_object(body, "",
                {"method", "start", "target", "target_orientation", "obstacles", "collision", "dt", "arm", "weights",
                 "direct", "mpc", "solver"});
  PlanRequest r;
  r.method = read_enum(required_member(body, "", "method"), "/method", {"direct", "mpc"}) == 0 ? Method::direct : Method::mpc;
  r.problem.arm = read_arm(find_member(body, "arm"));
  const auto n = static_cast<std::size_t>(r.problem.arm.joint_count());
  r.problem.start_rad = read_numbers(required_member(body, "", "start"), "/start", n, kAngle);
  const std::vector<double> target = read_numbers(required_member(body, "", "target"), "/target", 3, kLength);
  r.problem.target_m = Eigen::Vector3d(target[0], target[1], target[2]);
  if (const json* v = find_member(body, "target_orientation")) {
    r.problem.target_orientation = read_unit_quaternion(*v, "/target_orientation");
  }
  r.problem.obstacles = read_obstacles(find_member(body, "obstacles"));
  r.problem.collision = read_collision(find_member(body, "collision"));
  check_collision_bodies(body, r.problem);
  if (const json* v = find_member(body, "dt")) r.problem.dt_s = read_number(*v, "/dt", left_open(0.0, lim::kMaxDtS));
  r.problem.weights = read_weights(find_member(body, "weights"), n);
  // K only matters (and is only bounded) for the direct method: MPC with a small dt is legitimate.
  r.direct = read_direct(find_member(body, "direct"), r.problem.dt_s, r.method == Method::direct);
  r.mpc = read_mpc(find_member(body, "mpc"));
  r.solver = read_solver(find_member(body, "solver"));
  check_clearance_rows(body, r);
  return r;
}

Expected<PlanRequest> checked(PlanRequest request) {
  if (std::optional<PlanResult> refused = check_request(request)) return error_from_result(*refused, request);
  return request;
}

ApiError unexpected(const char* what) {
  return make_error(ErrorCode::internal_error, std::string("unexpected failure while reading the request: ") + what);
}

}  // namespace

// Runs a reading of the request; what it throws becomes the error answer (never an exception).
template <typename T, typename Read>
Expected<T> guarded(Read&& read) noexcept {
  try {
    return read();
  } catch (ReadError& e) {
    return std::move(e.error);
  } catch (const std::exception& e) {
    return unexpected(e.what());
  } catch (...) {
    return unexpected("unknown exception");
  }
}

Expected<PlanRequest> plan_request_from_json(const nlohmann::json& body) noexcept {
  return guarded<PlanRequest>([&] { return checked(read_request(body)); });
}

Expected<ServiceRequest> parse_service_request(std::string_view body) noexcept {
  return guarded<ServiceRequest>([&]() -> Expected<ServiceRequest> {
    const json document = parse_document(body);
    Expected<PlanRequest> plan = checked(read_request(document));
    if (!plan) return std::move(plan).error();
    ServiceRequest out{std::move(plan).value(), std::nullopt};
    if (const json* solver = find_member(document, "solver"); solver && find_member(*solver, "time_limit_ms"))
      out.time_limit_ms = out.plan.solver.time_limit_ms;
    return out;
  });
}

namespace detail {
std::vector<Obstacle> read_obstacle_list(const json* value) { return read_obstacles(value); }
}  // namespace detail

Expected<PlanRequest> parse_plan_request(std::string_view body) noexcept {
  return guarded<PlanRequest>([&] { return checked(read_request(parse_document(body))); });
}

Expected<PlanRequest> parse_plan_request_to_plan(std::string_view body) noexcept {
  return guarded<PlanRequest>([&] { return read_request(parse_document(body)); });
}

}  // namespace armplan::api
