// Robot DB: loading, validation, writing and the human-readable summary.
// The file format and the kinematic convention are documented in robot.hpp.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <set>
#include <sstream>
#include <stdexcept>

#include <linework/models/errors.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/models/robot.hpp>

#include "yaml_io.hpp"

namespace linework::models {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerDeg = kPi / 180.0;
constexpr double kDegPerRad = 180.0 / kPi;
/// Unit-axis tolerance (robot.hpp explains the choice).
constexpr double kAxisTolerance = 1e-6;
/// State positions may exceed a limit by this much (rad or m): a position written
/// at a limit in degrees with 12 significant digits reads back within ~1e-12.
constexpr double kStateTolerance = 1e-9;
/// Rotation-part tolerance for poses of models built in code.
constexpr double kRotationTolerance = 1e-9;

// ---------------------------------------------------------------------------
// Number formatting

/// Shortest decimal text that reads back within 1e-12 (relative above 1) of v:
/// "0.3" rather than "0.29999999999999999", exact enough for the DB.
std::string num(double v) { return yaml::shortNumber(v); }

/// Fixed-point text with at most `decimals` decimals, trailing zeros removed.
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return num(v);
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  std::string t = s.str();
  if (t.find('.') != std::string::npos) {
    while (t.back() == '0') t.pop_back();
    if (t.back() == '.') t.pop_back();
  }
  if (t == "-0") t = "0";
  return t;
}

std::string list3(const Eigen::Vector3d& v, const std::function<std::string(double)>& f) {
  return "[" + f(v.x()) + ", " + f(v.y()) + ", " + f(v.z()) + "]";
}

/// Value of a joint position in the file's unit: deg for revolute, m for prismatic.
double toFileUnit(const JointSpec& j, double q) {
  return j.type == JointType::revolute ? q * kDegPerRad : q;
}
std::string fileUnit(const JointSpec& j) { return j.type == JointType::revolute ? "deg" : "m"; }

std::string absolutePath(const std::string& p) {
  return fs::absolute(fs::path(p)).lexically_normal().string();
}

bool isRegularFile(const std::string& p) {
  std::error_code ec;
  return fs::is_regular_file(fs::path(p), ec);
}

bool isPose(const Eigen::Isometry3d& T) {
  return T.matrix().allFinite() && isRotation(T.linear(), kRotationTolerance);
}

// ---------------------------------------------------------------------------
// Locations of checked items

/// Where each item of a model came from, so validation can say file:line.
/// Keys are paths such as "joint/3/axis"; a key that was not recorded falls back
/// to its parent ("joint/3"), then to the file with no line.
class Locations {
 public:
  explicit Locations(std::string file) : file_(std::move(file)) {}
  void set(const std::string& key, SourceLocation at) { at_[key] = std::move(at); }
  SourceLocation operator()(std::string key) const {
    while (true) {
      const auto it = at_.find(key);
      if (it != at_.end()) return it->second;
      const auto slash = key.rfind('/');
      if (slash == std::string::npos) return {file_, 0, 0};
      key.resize(slash);
    }
  }
  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw ParseError((*this)(key), message);
  }
  /// " (first at line N)" when the location of `key` has a line, else "".
  std::string firstAt(const std::string& key) const {
    const SourceLocation at = (*this)(key);
    return at.line > 0 ? " (first at line " + std::to_string(at.line) + ")" : "";
  }

 private:
  std::string file_;
  std::map<std::string, SourceLocation> at_;
};

std::string jointKey(size_t g) { return "joint/" + std::to_string(g); }

// ---------------------------------------------------------------------------
// Validation (shared by loadRobot and validate)

bool validName(const std::string& name) {
  if (name.empty()) return false;
  const auto ok_first = [](char c) {
    return std::isalpha(static_cast<unsigned char>(c)) || c == '_';
  };
  const auto ok = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  };
  if (!ok_first(name.front())) return false;
  for (char c : name) {
    if (!ok(c)) return false;
  }
  return true;
}

void checkName(const Locations& L, const std::string& key, const std::string& kind,
               const std::string& name) {
  if (!validName(name)) {
    L.fail(key, kind + " name '" + name +
                    "' is not valid: use letters, digits, '_', '-' and '.', starting with a "
                    "letter or '_'");
  }
}

/// The group a joint belongs to, for messages.
struct JointRef {
  const JointSpec* joint;
  std::string group;  // "platform", "arm", "tool"
  size_t index;       // global index (platform, arm, tool order)
};

std::vector<JointRef> jointRefs(const RobotModel& m) {
  std::vector<JointRef> out;
  size_t g = 0;
  for (const auto& j : m.platform.joints) out.push_back({&j, "platform", g++});
  for (const auto& j : m.arm.joints) out.push_back({&j, "arm", g++});
  for (const auto& j : m.tool.joints) out.push_back({&j, "tool", g++});
  return out;
}

std::string limitsText(const JointSpec& j) {
  return "[" + num(toFileUnit(j, j.position_lower)) + ", " + num(toFileUnit(j, j.position_upper)) +
         "] " + fileUnit(j);
}

void checkJoint(const Locations& L, const JointRef& r) {
  const JointSpec& j = *r.joint;
  const std::string k = jointKey(r.index);
  const std::string w = "joint '" + j.name + "'";
  if (!isPose(j.T_parent_joint)) L.fail(k + "/origin", w + ": origin is not a rigid transform");
  if (!j.movable()) return;
  const double norm = j.axis.norm();
  if (!j.axis.allFinite() || std::abs(norm - 1.0) > kAxisTolerance) {
    L.fail(k + "/axis", w + ": axis " + list3(j.axis, num) + " has length " + num(norm) +
                            "; it must be a unit vector (within 1e-6)");
  }
  const std::string u = fileUnit(j);
  if (!std::isfinite(j.position_lower) || !std::isfinite(j.position_upper) ||
      !(j.position_lower < j.position_upper)) {
    L.fail(k + "/limits", w + ": lower limit " + num(toFileUnit(j, j.position_lower)) + " " + u +
                              " is not below upper limit " + num(toFileUnit(j, j.position_upper)) +
                              " " + u);
  }
  if (!std::isfinite(j.velocity_limit) || !(j.velocity_limit > 0)) {
    L.fail(k + "/limits/velocity", w + ": velocity limit must be > 0, got " +
                                       num(toFileUnit(j, j.velocity_limit)) + " " + u + "/s");
  }
  if (!std::isfinite(j.effort_limit) || j.effort_limit < 0) {
    L.fail(k + "/limits/effort", w + ": effort limit must be >= 0, got " + num(j.effort_limit) +
                                     (j.type == JointType::revolute ? " N m" : " N"));
  }
}

void checkLink(const Locations& L, const LinkSpec& link, size_t i) {
  const std::string k = "link/" + std::to_string(i);
  const std::string w = "link '" + link.name + "'";
  for (size_t s = 0; s < link.shapes.size(); ++s) {
    const LinkShape& sh = link.shapes[s];
    const std::string ks = k + "/shape/" + std::to_string(s);
    const std::string ws =
        w + " shape " + std::to_string(s + 1) + " (" + std::string(toString(sh.type)) + ")";
    if (!isPose(sh.T_link_shape)) L.fail(ks + "/origin", ws + ": origin is not a rigid transform");
    switch (sh.type) {
      case ShapeType::box:
        if (!sh.box_size_m.allFinite() || !(sh.box_size_m.minCoeff() > 0)) {
          L.fail(ks + "/size",
                 ws + ": size_m must be > 0 along every axis, got " + list3(sh.box_size_m, num));
        }
        break;
      case ShapeType::cylinder:
        if (!(sh.radius_m > 0) || !std::isfinite(sh.radius_m)) {
          L.fail(ks + "/radius", ws + ": radius_m must be > 0, got " + num(sh.radius_m));
        }
        if (!(sh.length_m > 0) || !std::isfinite(sh.length_m)) {
          L.fail(ks + "/length", ws + ": length_m must be > 0, got " + num(sh.length_m));
        }
        break;
      case ShapeType::sphere:
        if (!(sh.radius_m > 0) || !std::isfinite(sh.radius_m)) {
          L.fail(ks + "/radius", ws + ": radius_m must be > 0, got " + num(sh.radius_m));
        }
        break;
      case ShapeType::mesh:
        if (!sh.mesh_scale.allFinite() || !(sh.mesh_scale.minCoeff() > 0)) {
          L.fail(ks + "/scale",
                 ws + ": scale must be > 0 along every axis, got " + list3(sh.mesh_scale, num));
        }
        if (!isRegularFile(sh.mesh_path)) {
          L.fail(ks + "/file", ws + ": mesh file '" + sh.mesh_path + "' does not exist");
        }
        break;
    }
  }
  const Eigen::Vector4d& c = link.colour_rgba;
  if (!c.allFinite() || c.minCoeff() < 0 || c.maxCoeff() > 1) {
    L.fail(k + "/colour", w + ": colour_rgba entries must be in [0, 1], got [" + num(c[0]) + ", " +
                              num(c[1]) + ", " + num(c[2]) + ", " + num(c[3]) + "]");
  }
  if (link.mass_kg && (!std::isfinite(*link.mass_kg) || !(*link.mass_kg > 0))) {
    L.fail(k + "/mass", w + ": mass_kg must be > 0, got " + num(*link.mass_kg));
  }
}

void validateModel(const RobotModel& m, const Locations& L) {
  const auto joints = jointRefs(m);

  // --- Names: joints in one namespace; links, frames and sensor frames in another.
  std::map<std::string, size_t> joint_first;
  for (const auto& r : joints) {
    const std::string k = jointKey(r.index) + "/name";
    checkName(L, k, "joint", r.joint->name);
    const auto [it, fresh] = joint_first.emplace(r.joint->name, r.index);
    if (!fresh) {
      L.fail(k, "duplicate joint name '" + r.joint->name + "'" +
                    L.firstAt(jointKey(it->second) + "/name"));
    }
  }
  std::map<std::string, std::string> frame_first;  // name -> location key
  const auto claim = [&](const std::string& name, const std::string& key, const std::string& kind) {
    checkName(L, key, kind, name);
    const auto [it, fresh] = frame_first.emplace(name, key);
    if (!fresh) {
      L.fail(key, "duplicate name '" + name + "' (links, frames and sensor frames share names)" +
                      L.firstAt(it->second));
    }
  };
  std::map<std::string, size_t> link_index;
  for (size_t i = 0; i < m.links.size(); ++i) {
    claim(m.links[i].name, "link/" + std::to_string(i) + "/name", "link");
    link_index[m.links[i].name] = i;
  }
  for (size_t i = 0; i < m.frames.size(); ++i) {
    claim(m.frames[i].name, "frame/" + std::to_string(i) + "/name", "frame");
  }
  if (m.stereo) claim(m.stereo->frame, "stereo/frame", "frame");
  if (m.ft) claim(m.ft->frame, "ft/frame", "frame");

  // --- Each joint and link on its own.
  for (const auto& r : joints) checkJoint(L, r);
  for (size_t i = 0; i < m.links.size(); ++i) checkLink(L, m.links[i], i);

  // --- The tree.
  const std::string& root = m.rootLink();
  const std::string root_key =
      m.platform.root_link.empty() ? "arm/base_link" : "platform/root_link";
  const auto isLink = [&](const std::string& name) { return link_index.count(name) > 0; };
  if (!isLink(root)) L.fail(root_key, "root link '" + root + "' is not declared in links");
  if (!isLink(m.arm.base_link)) {
    L.fail("arm/base_link", "arm base link '" + m.arm.base_link + "' is not declared in links");
  }
  std::map<std::string, const JointRef*> parent_joint;  // child link -> joint
  for (const auto& r : joints) {
    const JointSpec& j = *r.joint;
    const std::string k = jointKey(r.index);
    const std::string w = "joint '" + j.name + "'";
    if (!isLink(j.parent_link)) {
      L.fail(k + "/parent", w + ": parent link '" + j.parent_link + "' is not declared in links");
    }
    if (!isLink(j.child_link)) {
      L.fail(k + "/child", w + ": child link '" + j.child_link + "' is not declared in links");
    }
    if (j.parent_link == j.child_link) {
      L.fail(k + "/child", w + ": parent and child are the same link '" + j.child_link + "'");
    }
    if (j.child_link == root) {
      L.fail(k + "/child", w + ": child '" + root + "' is the root link, which has no parent");
    }
    const auto [it, fresh] = parent_joint.emplace(j.child_link, &r);
    if (!fresh) {
      const SourceLocation first = L(jointKey(it->second->index));
      L.fail(k + "/child",
             w + ": link '" + j.child_link + "' already has the parent joint '" +
                 it->second->joint->name + "'" +
                 (first.line > 0 ? " (line " + std::to_string(first.line) + ")" : "") +
                 "; a link has one parent");
    }
  }
  {
    std::set<std::string> reached{root};
    std::vector<std::string> todo{root};
    while (!todo.empty()) {
      const std::string link = todo.back();
      todo.pop_back();
      for (const auto& r : joints) {
        if (r.joint->parent_link == link && reached.insert(r.joint->child_link).second) {
          todo.push_back(r.joint->child_link);
        }
      }
    }
    for (size_t i = 0; i < m.links.size(); ++i) {
      const std::string& name = m.links[i].name;
      if (reached.count(name)) continue;
      const std::string k = "link/" + std::to_string(i) + "/name";
      if (parent_joint.count(name)) {
        L.fail(k, "link '" + name + "' is not connected to the root link '" + root +
                      "': its joints form a loop");
      }
      L.fail(k, "link '" + name + "' is not connected to the root link '" + root +
                    "': no joint has it as its child");
    }
  }
  // Tree is now known to be a proper tree: walking up from any link ends at the root.
  const auto isAtOrBelow = [&](std::string link, const std::string& ancestor) {
    while (true) {
      if (link == ancestor) return true;
      const auto it = parent_joint.find(link);
      if (it == parent_joint.end()) return false;
      link = it->second->joint->parent_link;
    }
  };
  const std::string& base = m.arm.base_link;
  const JointRef* previous = nullptr;
  for (const auto& r : joints) {
    const JointSpec& j = *r.joint;
    const std::string k = jointKey(r.index);
    if (r.group != "platform") continue;
    if (isAtOrBelow(j.parent_link, base)) {
      L.fail(k + "/parent", "platform joint '" + j.name + "' hangs below the arm base '" + base +
                                "'; joints below the base go in arm.joints or tool.joints");
    }
    if (!j.movable()) continue;
    if (!isAtOrBelow(base, j.child_link)) {
      L.fail(k + "/name", "platform joint '" + j.name +
                              "' is not on the chain from the root link '" + root +
                              "' to the arm base '" + base + "'");
    }
    if (previous && !isAtOrBelow(j.parent_link, previous->joint->child_link)) {
      L.fail(k + "/name", "platform joint '" + j.name + "' comes before '" + previous->joint->name +
                              "' on the chain; list platform joints from the root outwards");
    }
    previous = &r;
  }
  previous = nullptr;
  for (const auto& r : joints) {
    const JointSpec& j = *r.joint;
    const std::string k = jointKey(r.index);
    if (r.group != "arm") continue;
    if (!isAtOrBelow(j.parent_link, base)) {
      L.fail(k + "/parent", "arm joint '" + j.name + "': parent '" + j.parent_link +
                                "' is not the arm base '" + base + "' or a link below it");
    }
    if (!j.movable()) continue;
    if (previous && !isAtOrBelow(j.parent_link, previous->joint->child_link)) {
      L.fail(k + "/parent", "arm joint '" + j.name + "' does not continue the chain after '" +
                                previous->joint->name + "': its parent '" + j.parent_link +
                                "' is not '" + previous->joint->child_link +
                                "' or below it (list arm joints from the base outwards)");
    }
    previous = &r;
  }
  const std::string arm_end = previous ? previous->joint->child_link : base;
  for (const auto& r : joints) {
    const JointSpec& j = *r.joint;
    const std::string k = jointKey(r.index);
    if (r.group != "tool") continue;
    if (j.movable()) {
      L.fail(k + "/type",
             "tool joint '" + j.name + "' must be fixed; actuated joints belong in arm.joints");
    }
    if (!isAtOrBelow(j.parent_link, arm_end)) {
      L.fail(k + "/parent", "tool joint '" + j.name + "': parent '" + j.parent_link +
                                "' is not the arm's last link '" + arm_end + "' or below it");
    }
  }

  // --- Frames, tool, sensors.
  for (size_t i = 0; i < m.frames.size(); ++i) {
    const FrameSpec& f = m.frames[i];
    const std::string k = "frame/" + std::to_string(i);
    if (!isLink(f.link)) {
      L.fail(k + "/link", "frame '" + f.name + "': link '" + f.link + "' is not declared in links");
    }
    if (!isPose(f.T_link_frame))
      L.fail(k + "/origin", "frame '" + f.name + "': origin is not a rigid transform");
  }
  if (!m.tool.tcp_frame.empty() && !frame_first.count(m.tool.tcp_frame)) {
    L.fail("tool/tcp_frame", "tool: tcp_frame '" + m.tool.tcp_frame + "' is not a frame or link");
  }
  if (const auto& h = m.tool.held_object) {
    if (!isLink(h->link)) {
      L.fail("held/link", "held_object: link '" + h->link + "' is not declared in links");
    }
    if (!frame_first.count(h->tip_frame)) {
      L.fail("held/tip_frame",
             "held_object: tip_frame '" + h->tip_frame + "' is not a frame or link");
    }
    if (!(h->shank_diameter_m > 0) || !std::isfinite(h->shank_diameter_m)) {
      L.fail("held/shank_diameter_m",
             "held_object: shank_diameter_m must be > 0, got " + num(h->shank_diameter_m));
    }
    if (!(h->length_m > 0) || !std::isfinite(h->length_m)) {
      L.fail("held/length_m", "held_object: length_m must be > 0, got " + num(h->length_m));
    }
    if (!std::isfinite(h->chamfer_m) || h->chamfer_m < 0 ||
        h->chamfer_m >= std::min(h->length_m, h->shank_diameter_m / 2)) {
      L.fail("held/chamfer_m",
             "held_object: chamfer_m must be >= 0 and below the shank radius, got " +
                 num(h->chamfer_m));
    }
  }
  if (const auto& s = m.stereo) {
    if (!isLink(s->link))
      L.fail("stereo/link", "stereo: link '" + s->link + "' is not declared in links");
    if (!isPose(s->T_link_left)) L.fail("stereo/origin", "stereo: origin is not a rigid transform");
    if (!isRegularFile(s->calibration_path)) {
      L.fail("stereo/calibration",
             "stereo: calibration file '" + s->calibration_path + "' does not exist");
    }
  }
  if (const auto& f = m.ft) {
    if (!isLink(f->link)) L.fail("ft/link", "ft: link '" + f->link + "' is not declared in links");
    if (!isPose(f->T_link_sensor)) L.fail("ft/origin", "ft: origin is not a rigid transform");
    if (!f->force_range_N.allFinite() || f->force_range_N.minCoeff() < 0) {
      L.fail("ft/force_range",
             "ft: force_range_N must be >= 0, got " + list3(f->force_range_N, num));
    }
    if (!f->torque_range_Nm.allFinite() || f->torque_range_Nm.minCoeff() < 0) {
      L.fail("ft/torque_range",
             "ft: torque_range_Nm must be >= 0, got " + list3(f->torque_range_Nm, num));
    }
  }
  if (!isPose(m.platform.T_world_vehicle)) {
    L.fail("platform/T_world_vehicle", "platform: T_world_vehicle is not a rigid transform");
  }

  // --- Present state.
  for (const auto& [name, q] : m.state.positions) {
    const std::string k = "state/" + name;
    const auto it = joint_first.find(name);
    if (it == joint_first.end()) L.fail(k, "state: '" + name + "' is not a joint of this robot");
    const JointSpec& j = *joints[it->second].joint;
    if (!j.movable()) L.fail(k, "state: joint '" + name + "' is fixed and has no position");
    if (!std::isfinite(q) || q < j.position_lower - kStateTolerance ||
        q > j.position_upper + kStateTolerance) {
      L.fail(k, "state: joint '" + name + "' at " + num(toFileUnit(j, q)) + " " + fileUnit(j) +
                    " is outside its limits " + limitsText(j));
    }
  }
  for (const auto& r : joints) {
    const JointSpec& j = *r.joint;
    if (!j.movable() || m.state.positions.count(j.name)) continue;
    if (0.0 < j.position_lower - kStateTolerance || 0.0 > j.position_upper + kStateTolerance) {
      L.fail("state", "state: joint '" + j.name + "' is not given and its default 0 " +
                          fileUnit(j) + " is outside its limits " + limitsText(j));
    }
  }
}

// ---------------------------------------------------------------------------
// Parsing

class Parser {
 public:
  Parser(const yaml::Document& doc, Locations& locs) : doc_(doc), L_(locs) {}

  RobotModel parse() {
    const YAML::Node& root = doc_.root;
    if (!root.IsMap()) yaml::fail(doc_, root, "a robot file must be a YAML map");
    keys(root,
         {"version", "name", "description", "platform", "arm", "tool", "links", "frames", "sensors",
          "state"},
         "the robot file");
    const YAML::Node version = yaml::require(doc_, root, "version", "the robot file");
    if (yaml::asInt(doc_, version, "version") != 1) {
      yaml::fail(doc_, version,
                 "unsupported version " + version.Scalar() + " (this build reads 1)");
    }
    RobotModel m;
    m.source_file = doc_.file;
    m.name = yaml::asString(doc_, yaml::require(doc_, root, "name", "the robot file"), "name");
    if (root["description"])
      m.description = yaml::asString(doc_, root["description"], "description");

    if (const YAML::Node p = root["platform"]) {
      at("platform", p);
      keys(p, {"T_world_vehicle", "root_link", "joints"}, "platform");
      if (p["T_world_vehicle"]) {
        at("platform/T_world_vehicle", p["T_world_vehicle"]);
        m.platform.T_world_vehicle = pose(p["T_world_vehicle"], "platform.T_world_vehicle");
      }
      const YAML::Node rl = yaml::require(doc_, p, "root_link", "platform");
      at("platform/root_link", rl);
      m.platform.root_link = yaml::asString(doc_, rl, "platform.root_link");
      if (p["joints"]) m.platform.joints = jointList(p["joints"], "platform");
    }

    const YAML::Node a = yaml::require(doc_, root, "arm", "the robot file");
    at("arm", a);
    keys(a, {"base_link", "joints"}, "arm");
    const YAML::Node bl = yaml::require(doc_, a, "base_link", "arm");
    at("arm/base_link", bl);
    m.arm.base_link = yaml::asString(doc_, bl, "arm.base_link");
    m.arm.joints = jointList(yaml::require(doc_, a, "joints", "arm"), "arm");

    if (const YAML::Node t = root["tool"]) {
      at("tool", t);
      keys(t, {"tcp_frame", "joints", "held_object"}, "tool");
      if (t["tcp_frame"]) {
        at("tool/tcp_frame", t["tcp_frame"]);
        m.tool.tcp_frame = yaml::asString(doc_, t["tcp_frame"], "tool.tcp_frame");
      }
      if (t["joints"]) m.tool.joints = jointList(t["joints"], "tool");
      if (t["held_object"]) m.tool.held_object = heldObject(t["held_object"]);
    }

    const YAML::Node links = yaml::require(doc_, root, "links", "the robot file");
    if (!links.IsSequence()) yaml::fail(doc_, links, "links must be a list");
    for (size_t i = 0; i < links.size(); ++i) m.links.push_back(link(links[i], i));

    if (const YAML::Node frames = root["frames"]) {
      if (!frames.IsSequence()) yaml::fail(doc_, frames, "frames must be a list");
      for (size_t i = 0; i < frames.size(); ++i) m.frames.push_back(frame(frames[i], i));
    }
    if (const YAML::Node s = root["sensors"]) sensors(s, m);
    if (const YAML::Node s = root["state"]) state(s, m);
    return m;
  }

 private:
  void at(const std::string& key, const YAML::Node& n) { L_.set(key, yaml::where(doc_, n)); }

  /// Keys must be plain scalars ("{: 1}" has a null key, which rejectUnknownKeys
  /// cannot name).
  void scalarKeys(const YAML::Node& map, const std::string& what) {
    if (!map.IsMap()) yaml::fail(doc_, map, what + " must be a map");
    for (const auto& kv : map) {
      if (!kv.first.IsScalar()) {
        yaml::fail(doc_, kv.first.Mark().is_null() ? map : kv.first,
                   "a key in " + what + " is empty or not a plain name");
      }
    }
  }

  /// rejectUnknownKeys, and duplicate keys (yaml-cpp keeps both; the second would
  /// be silently ignored).
  void keys(const YAML::Node& map, const std::vector<std::string>& known, const std::string& what) {
    scalarKeys(map, what);
    yaml::rejectUnknownKeys(doc_, map, known, what);
    std::map<std::string, YAML::Node> seen;
    for (const auto& kv : map) {
      const std::string key = kv.first.Scalar();
      const auto [it, fresh] = seen.emplace(key, kv.first);
      if (!fresh) {
        yaml::fail(doc_, kv.first,
                   "duplicate key '" + key + "' in " + what + " (first at line " +
                       std::to_string(yaml::where(doc_, it->second).line) + ")");
      }
    }
  }

  Eigen::Isometry3d pose(const YAML::Node& n, const std::string& what) {
    scalarKeys(n, what);
    return yaml::asPose(doc_, n, what);
  }

  std::string str(const YAML::Node& map, const std::string& key, const std::string& what,
                  const std::string& loc_key) {
    const YAML::Node n = yaml::require(doc_, map, key, what);
    at(loc_key, n);
    return yaml::asString(doc_, n, what + "." + key);
  }

  double number(const YAML::Node& map, const std::string& key, const std::string& what,
                const std::string& loc_key) {
    const YAML::Node n = yaml::require(doc_, map, key, what);
    at(loc_key, n);
    return yaml::asDouble(doc_, n, what + "." + key);
  }

  std::vector<JointSpec> jointList(const YAML::Node& list, const std::string& group) {
    if (!list.IsSequence()) yaml::fail(doc_, list, group + ".joints must be a list");
    std::vector<JointSpec> out;
    for (size_t i = 0; i < list.size(); ++i) {
      out.push_back(joint(list[i], group + " joint " + std::to_string(i + 1)));
    }
    return out;
  }

  JointSpec joint(const YAML::Node& n, const std::string& what) {
    const std::string k = jointKey(joint_count_++);
    at(k, n);
    if (!n.IsMap()) yaml::fail(doc_, n, what + " must be a map");
    JointSpec j;
    j.name = str(n, "name", what, k + "/name");
    const std::string w = "joint '" + j.name + "'";
    const YAML::Node type = yaml::require(doc_, n, "type", w);
    at(k + "/type", type);
    const std::string t = yaml::asString(doc_, type, w + ".type");
    if (t == "revolute") {
      j.type = JointType::revolute;
    } else if (t == "prismatic") {
      j.type = JointType::prismatic;
    } else if (t == "fixed") {
      j.type = JointType::fixed;
    } else {
      yaml::fail(doc_, type, w + ": type must be revolute, prismatic or fixed, got '" + t + "'");
    }
    if (j.movable()) {
      keys(n, {"name", "type", "parent", "child", "origin", "axis", "limits"}, w);
    } else {
      keys(n, {"name", "type", "parent", "child", "origin"}, "fixed " + w);
    }
    j.parent_link = str(n, "parent", w, k + "/parent");
    j.child_link = str(n, "child", w, k + "/child");
    if (n["origin"]) {
      at(k + "/origin", n["origin"]);
      j.T_parent_joint = pose(n["origin"], w + ".origin");
    }
    if (!j.movable()) return j;
    const YAML::Node axis = yaml::require(doc_, n, "axis", w);
    at(k + "/axis", axis);
    j.axis = yaml::asVector3(doc_, axis, w + ".axis");
    const YAML::Node lim = yaml::require(doc_, n, "limits", w);
    at(k + "/limits", lim);
    const std::string wl = w + ".limits";
    const bool rev = j.type == JointType::revolute;
    const double scale = rev ? kRadPerDeg : 1.0;
    const std::string lower = rev ? "lower_deg" : "lower_m";
    const std::string upper = rev ? "upper_deg" : "upper_m";
    const std::string velocity = rev ? "velocity_deg_s" : "velocity_m_s";
    const std::string effort = rev ? "effort_Nm" : "effort_N";
    keys(lim, {lower, upper, velocity, effort}, wl + " (" + t + ")");
    j.position_lower = number(lim, lower, wl, k + "/limits/lower") * scale;
    j.position_upper = number(lim, upper, wl, k + "/limits/upper") * scale;
    j.velocity_limit = number(lim, velocity, wl, k + "/limits/velocity") * scale;
    if (lim[effort]) j.effort_limit = number(lim, effort, wl, k + "/limits/effort");
    return j;
  }

  LinkSpec link(const YAML::Node& n, size_t i) {
    const std::string k = "link/" + std::to_string(i);
    const std::string what = "link " + std::to_string(i + 1);
    at(k, n);
    if (!n.IsMap()) yaml::fail(doc_, n, what + " must be a map");
    LinkSpec l;
    l.name = str(n, "name", what, k + "/name");
    const std::string w = "link '" + l.name + "'";
    keys(n, {"name", "colour_rgba", "mass_kg", "shapes"}, w);
    if (n["colour_rgba"]) {
      at(k + "/colour", n["colour_rgba"]);
      const auto c = yaml::asDoubles(doc_, n["colour_rgba"], 4, w + ".colour_rgba");
      l.colour_rgba = {c[0], c[1], c[2], c[3]};
    }
    if (n["mass_kg"]) l.mass_kg = number(n, "mass_kg", w, k + "/mass");
    if (const YAML::Node shapes = n["shapes"]) {
      if (!shapes.IsSequence()) yaml::fail(doc_, shapes, w + ".shapes must be a list");
      for (size_t s = 0; s < shapes.size(); ++s) {
        l.shapes.push_back(shape(shapes[s], k + "/shape/" + std::to_string(s),
                                 w + " shape " + std::to_string(s + 1)));
      }
    }
    return l;
  }

  LinkShape shape(const YAML::Node& n, const std::string& k, const std::string& w) {
    at(k, n);
    if (!n.IsMap()) yaml::fail(doc_, n, w + " must be a map");
    LinkShape s;
    const YAML::Node type = yaml::require(doc_, n, "type", w);
    const std::string t = yaml::asString(doc_, type, w + ".type");
    if (t == "box") {
      s.type = ShapeType::box;
      keys(n, {"type", "size_m", "origin"}, w + " (box)");
      const YAML::Node size = yaml::require(doc_, n, "size_m", w);
      at(k + "/size", size);
      s.box_size_m = yaml::asVector3(doc_, size, w + ".size_m");
    } else if (t == "cylinder") {
      s.type = ShapeType::cylinder;
      keys(n, {"type", "radius_m", "length_m", "origin"}, w + " (cylinder)");
      s.radius_m = number(n, "radius_m", w, k + "/radius");
      s.length_m = number(n, "length_m", w, k + "/length");
    } else if (t == "sphere") {
      s.type = ShapeType::sphere;
      keys(n, {"type", "radius_m", "origin"}, w + " (sphere)");
      s.radius_m = number(n, "radius_m", w, k + "/radius");
    } else if (t == "mesh") {
      s.type = ShapeType::mesh;
      keys(n, {"type", "file", "scale", "origin"}, w + " (mesh)");
      s.mesh_path = absolutePath(yaml::resolvePath(doc_, str(n, "file", w, k + "/file")));
      if (n["scale"]) {
        at(k + "/scale", n["scale"]);
        s.mesh_scale = yaml::asVector3(doc_, n["scale"], w + ".scale");
      }
    } else {
      yaml::fail(doc_, type, w + ": type must be box, cylinder, sphere or mesh, got '" + t + "'");
    }
    if (n["origin"]) {
      at(k + "/origin", n["origin"]);
      s.T_link_shape = pose(n["origin"], w + ".origin");
    }
    return s;
  }

  FrameSpec frame(const YAML::Node& n, size_t i) {
    const std::string k = "frame/" + std::to_string(i);
    const std::string what = "frame " + std::to_string(i + 1);
    at(k, n);
    if (!n.IsMap()) yaml::fail(doc_, n, what + " must be a map");
    FrameSpec f;
    f.name = str(n, "name", what, k + "/name");
    const std::string w = "frame '" + f.name + "'";
    keys(n, {"name", "link", "origin"}, w);
    f.link = str(n, "link", w, k + "/link");
    if (n["origin"]) {
      at(k + "/origin", n["origin"]);
      f.T_link_frame = pose(n["origin"], w + ".origin");
    }
    return f;
  }

  HeldObjectSpec heldObject(const YAML::Node& n) {
    at("held", n);
    const std::string w = "tool.held_object";
    keys(n,
         {"kind", "designation", "link", "tip_frame", "shank_diameter_m", "length_m", "chamfer_m"},
         w);
    HeldObjectSpec h;
    h.kind = str(n, "kind", w, "held/kind");
    if (n["designation"]) h.designation = str(n, "designation", w, "held/designation");
    h.link = str(n, "link", w, "held/link");
    h.tip_frame = str(n, "tip_frame", w, "held/tip_frame");
    h.shank_diameter_m = number(n, "shank_diameter_m", w, "held/shank_diameter_m");
    h.length_m = number(n, "length_m", w, "held/length_m");
    if (n["chamfer_m"]) h.chamfer_m = number(n, "chamfer_m", w, "held/chamfer_m");
    return h;
  }

  void sensors(const YAML::Node& n, RobotModel& m) {
    at("sensors", n);
    keys(n, {"stereo", "ft"}, "sensors");
    if (const YAML::Node s = n["stereo"]) {
      at("stereo", s);
      const std::string w = "sensors.stereo";
      keys(s, {"link", "frame", "origin", "calibration"}, w);
      StereoMount st;
      st.link = str(s, "link", w, "stereo/link");
      st.frame = str(s, "frame", w, "stereo/frame");
      if (s["origin"]) {
        at("stereo/origin", s["origin"]);
        st.T_link_left = pose(s["origin"], w + ".origin");
      }
      st.calibration_path =
          absolutePath(yaml::resolvePath(doc_, str(s, "calibration", w, "stereo/calibration")));
      m.stereo = st;
    }
    if (const YAML::Node f = n["ft"]) {
      at("ft", f);
      const std::string w = "sensors.ft";
      keys(f, {"link", "frame", "origin", "force_range_N", "torque_range_Nm"}, w);
      FtMount ft;
      ft.link = str(f, "link", w, "ft/link");
      ft.frame = str(f, "frame", w, "ft/frame");
      if (f["origin"]) {
        at("ft/origin", f["origin"]);
        ft.T_link_sensor = pose(f["origin"], w + ".origin");
      }
      if (f["force_range_N"]) {
        at("ft/force_range", f["force_range_N"]);
        ft.force_range_N = yaml::asVector3(doc_, f["force_range_N"], w + ".force_range_N");
      }
      if (f["torque_range_Nm"]) {
        at("ft/torque_range", f["torque_range_Nm"]);
        ft.torque_range_Nm = yaml::asVector3(doc_, f["torque_range_Nm"], w + ".torque_range_Nm");
      }
      m.ft = ft;
    }
  }

  /// Reads `state:`; the names must be movable joints of the kind the block says.
  void state(const YAML::Node& n, RobotModel& m) {
    at("state", n);
    keys(n, {"revolute_deg", "prismatic_m"}, "state");
    for (const std::string block : {"revolute_deg", "prismatic_m"}) {
      const YAML::Node b = n[block];
      if (!b) continue;
      if (!b.IsMap()) yaml::fail(doc_, b, "state." + block + " must be a map of joint: position");
      const bool rev = block == "revolute_deg";
      for (const auto& kv : b) {
        const std::string name = yaml::asString(doc_, kv.first, "state." + block + " key");
        const JointSpec* j = m.findJoint(name);
        if (!j) yaml::fail(doc_, kv.first, "state: '" + name + "' is not a joint of this robot");
        if (!j->movable()) {
          yaml::fail(doc_, kv.first, "state: joint '" + name + "' is fixed and has no position");
        }
        if ((j->type == JointType::revolute) != rev) {
          yaml::fail(doc_, kv.first,
                     "state: joint '" + name + "' is " + std::string(toString(j->type)) +
                         "; give its position under " + (rev ? "prismatic_m" : "revolute_deg"));
        }
        if (m.state.positions.count(name)) {
          yaml::fail(doc_, kv.first,
                     "state: joint '" + name + "' is given twice" + L_.firstAt("state/" + name));
        }
        at("state/" + name, kv.second);
        const double v = yaml::asDouble(doc_, kv.second, "state." + block + "." + name);
        m.state.positions[name] = rev ? v * kRadPerDeg : v;
      }
    }
  }

  const yaml::Document& doc_;
  Locations& L_;
  size_t joint_count_ = 0;
};

RobotModel loadDocument(const yaml::Document& doc) {
  Locations locs(doc.file);
  RobotModel m = Parser(doc, locs).parse();
  validateModel(m, locs);
  // Complete the state (absent movable joints are at 0, checked above) and make
  // the accepted axes exactly unit.
  for (const JointSpec* j : m.allJoints()) {
    if (j->movable()) m.state.positions.emplace(j->name, 0.0);
  }
  for (auto* group : {&m.platform.joints, &m.arm.joints, &m.tool.joints}) {
    for (auto& j : *group) {
      if (j.movable()) j.axis.normalize();
    }
  }
  return m;
}

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError({path, 0, 0}, "cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Writes `text` to `path` through a temporary file in the same folder and a
/// rename, so a reader never sees half a file.
void writeTextAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write (is the folder there and writable?)");
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot replace the file: " + ec.message());
  }
}

// ---------------------------------------------------------------------------
// Writing

/// The `state:` block as text (top-level key, two-space indents), joints in file order.
std::string stateBlock(const RobotModel& m) {
  std::string rev, pri;
  for (const JointSpec* j : m.allJoints()) {
    if (!j->movable()) continue;
    const auto it = m.state.positions.find(j->name);
    const double q = it == m.state.positions.end() ? 0.0 : it->second;
    (j->type == JointType::revolute ? rev : pri) +=
        "    " + j->name + ": " + num(toFileUnit(*j, q)) + "\n";
  }
  std::string s =
      "state:\n"
      "  # Present joint positions (rewritten by saveRobotState): revolute in degrees,\n"
      "  # prismatic in metres.\n";
  if (!rev.empty()) s += "  revolute_deg:\n" + rev;
  if (!pri.empty()) s += "  prismatic_m:\n" + pri;
  return s;
}

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::string::size_type start = 0;
  while (start < text.size()) {
    const auto end = text.find('\n', start);
    if (end == std::string::npos) {
      lines.push_back(text.substr(start) + "\n");
      break;
    }
    lines.push_back(text.substr(start, end - start + 1));
    start = end + 1;
  }
  return lines;
}

/// `text` with its top-level `state:` block replaced by `block` (appended when absent).
std::string replaceStateBlock(const std::string& text, const yaml::Document& doc,
                              const std::string& block) {
  std::vector<std::string> lines = splitLines(text);
  int state_line = -1;
  std::vector<int> key_lines;
  for (const auto& kv : doc.root) {
    const YAML::Mark mark = kv.first.Mark();
    if (kv.first.Scalar() == "state") {
      if (mark.column != 0) {
        yaml::fail(doc, kv.first, "state: must be a block key at column 1 to be rewritten");
      }
      state_line = mark.line;
    } else {
      key_lines.push_back(mark.line);
    }
  }
  if (state_line < 0) {
    std::string out = text;
    if (!out.empty() && out.back() != '\n') out += '\n';
    return out + "\n" + block;
  }
  int end = static_cast<int>(lines.size());
  bool next_key = false;
  for (int l : key_lines) {
    if (l > state_line && l < end) {
      end = l;
      next_key = true;
    }
  }
  if (next_key) {
    // Comments and blank lines at column 1 just above the next key belong to it.
    const auto belongsBelow = [](const std::string& line) {
      return line.find_first_not_of(" \t\r\n") == std::string::npos || line[0] == '#';
    };
    while (end - 1 > state_line && belongsBelow(lines[end - 1])) --end;
  }
  std::string out;
  for (int i = 0; i < state_line; ++i) out += lines[i];
  out += block;
  for (int i = end; i < static_cast<int>(lines.size()); ++i) out += lines[i];
  return out;
}

void emitSeq3(YAML::Emitter& out, const Eigen::Vector3d& v) {
  out << YAML::Flow << YAML::BeginSeq << num(v.x()) << num(v.y()) << num(v.z()) << YAML::EndSeq;
}

void emitJoint(YAML::Emitter& out, const JointSpec& j) {
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << j.name;
  out << YAML::Key << "type" << YAML::Value << std::string(toString(j.type));
  out << YAML::Key << "parent" << YAML::Value << j.parent_link;
  out << YAML::Key << "child" << YAML::Value << j.child_link;
  out << YAML::Key << "origin" << YAML::Value;
  yaml::emitPose(out, j.T_parent_joint);
  if (j.movable()) {
    const bool rev = j.type == JointType::revolute;
    out << YAML::Key << "axis" << YAML::Value;
    emitSeq3(out, j.axis);
    out << YAML::Key << "limits" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << (rev ? "lower_deg" : "lower_m") << YAML::Value
        << num(toFileUnit(j, j.position_lower));
    out << YAML::Key << (rev ? "upper_deg" : "upper_m") << YAML::Value
        << num(toFileUnit(j, j.position_upper));
    out << YAML::Key << (rev ? "velocity_deg_s" : "velocity_m_s") << YAML::Value
        << num(toFileUnit(j, j.velocity_limit));
    if (j.effort_limit > 0) {
      out << YAML::Key << (rev ? "effort_Nm" : "effort_N") << YAML::Value << num(j.effort_limit);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
}

void emitJoints(YAML::Emitter& out, const std::vector<JointSpec>& joints) {
  out << YAML::Key << "joints" << YAML::Value << YAML::BeginSeq;
  for (const auto& j : joints) emitJoint(out, j);
  out << YAML::EndSeq;
}

/// `target` relative to `dir` when they share a folder below the filesystem root
/// (a file beside or near the robot file), else `target` unchanged (absolute).
std::string relativeTo(const std::string& target, const fs::path& dir) {
  const fs::path t(target);
  const auto ti = t.begin(), di = dir.begin();
  // Both absolute: the first element is the root; the second must match too.
  if (ti == t.end() || di == dir.end() || std::next(ti) == t.end() || std::next(di) == dir.end() ||
      *std::next(ti) != *std::next(di)) {
    return target;
  }
  const fs::path rel = t.lexically_relative(dir);
  return rel.empty() ? target : rel.generic_string();
}

std::string emitModel(const RobotModel& m, const fs::path& dir) {
  YAML::Emitter out;
  out.SetIndent(2);
  out << YAML::BeginMap;
  out << YAML::Key << "version" << YAML::Value << 1;
  out << YAML::Key << "name" << YAML::Value << m.name;
  if (!m.description.empty()) out << YAML::Key << "description" << YAML::Value << m.description;
  if (!m.platform.root_link.empty()) {
    out << YAML::Key << "platform" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "T_world_vehicle" << YAML::Value;
    yaml::emitPose(out, m.platform.T_world_vehicle);
    out << YAML::Key << "root_link" << YAML::Value << m.platform.root_link;
    emitJoints(out, m.platform.joints);
    out << YAML::EndMap;
  }
  out << YAML::Key << "arm" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "base_link" << YAML::Value << m.arm.base_link;
  emitJoints(out, m.arm.joints);
  out << YAML::EndMap;
  const ToolSpec& t = m.tool;
  if (!t.tcp_frame.empty() || !t.joints.empty() || t.held_object) {
    out << YAML::Key << "tool" << YAML::Value << YAML::BeginMap;
    if (!t.tcp_frame.empty()) out << YAML::Key << "tcp_frame" << YAML::Value << t.tcp_frame;
    if (!t.joints.empty()) emitJoints(out, t.joints);
    if (const auto& h = t.held_object) {
      out << YAML::Key << "held_object" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "kind" << YAML::Value << h->kind;
      if (!h->designation.empty())
        out << YAML::Key << "designation" << YAML::Value << h->designation;
      out << YAML::Key << "link" << YAML::Value << h->link;
      out << YAML::Key << "tip_frame" << YAML::Value << h->tip_frame;
      out << YAML::Key << "shank_diameter_m" << YAML::Value << num(h->shank_diameter_m);
      out << YAML::Key << "length_m" << YAML::Value << num(h->length_m);
      if (h->chamfer_m > 0) out << YAML::Key << "chamfer_m" << YAML::Value << num(h->chamfer_m);
      out << YAML::EndMap;
    }
    out << YAML::EndMap;
  }
  out << YAML::Key << "links" << YAML::Value << YAML::BeginSeq;
  for (const LinkSpec& l : m.links) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << l.name;
    out << YAML::Key << "colour_rgba" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 4; ++i) out << num(l.colour_rgba[i]);
    out << YAML::EndSeq;
    if (l.mass_kg) out << YAML::Key << "mass_kg" << YAML::Value << num(*l.mass_kg);
    if (!l.shapes.empty()) {
      out << YAML::Key << "shapes" << YAML::Value << YAML::BeginSeq;
      for (const LinkShape& s : l.shapes) {
        out << YAML::Flow << YAML::BeginMap;
        out << YAML::Key << "type" << YAML::Value << std::string(toString(s.type));
        switch (s.type) {
          case ShapeType::box:
            out << YAML::Key << "size_m" << YAML::Value;
            emitSeq3(out, s.box_size_m);
            break;
          case ShapeType::cylinder:
            out << YAML::Key << "radius_m" << YAML::Value << num(s.radius_m);
            out << YAML::Key << "length_m" << YAML::Value << num(s.length_m);
            break;
          case ShapeType::sphere:
            out << YAML::Key << "radius_m" << YAML::Value << num(s.radius_m);
            break;
          case ShapeType::mesh:
            out << YAML::Key << "file" << YAML::Value << relativeTo(s.mesh_path, dir);
            if (s.mesh_scale != Eigen::Vector3d::Ones()) {
              out << YAML::Key << "scale" << YAML::Value;
              emitSeq3(out, s.mesh_scale);
            }
            break;
        }
        if (!s.T_link_shape.isApprox(Eigen::Isometry3d::Identity(), 0.0)) {
          out << YAML::Key << "origin" << YAML::Value;
          yaml::emitPose(out, s.T_link_shape);
        }
        out << YAML::EndMap;
      }
      out << YAML::EndSeq;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  if (!m.frames.empty()) {
    out << YAML::Key << "frames" << YAML::Value << YAML::BeginSeq;
    for (const FrameSpec& f : m.frames) {
      out << YAML::Flow << YAML::BeginMap;
      out << YAML::Key << "name" << YAML::Value << f.name;
      out << YAML::Key << "link" << YAML::Value << f.link;
      out << YAML::Key << "origin" << YAML::Value;
      yaml::emitPose(out, f.T_link_frame);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  if (m.stereo || m.ft) {
    out << YAML::Key << "sensors" << YAML::Value << YAML::BeginMap;
    if (const auto& s = m.stereo) {
      out << YAML::Key << "stereo" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "link" << YAML::Value << s->link;
      out << YAML::Key << "frame" << YAML::Value << s->frame;
      out << YAML::Key << "origin" << YAML::Value;
      yaml::emitPose(out, s->T_link_left);
      out << YAML::Key << "calibration" << YAML::Value << relativeTo(s->calibration_path, dir);
      out << YAML::EndMap;
    }
    if (const auto& f = m.ft) {
      out << YAML::Key << "ft" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "link" << YAML::Value << f->link;
      out << YAML::Key << "frame" << YAML::Value << f->frame;
      out << YAML::Key << "origin" << YAML::Value;
      yaml::emitPose(out, f->T_link_sensor);
      out << YAML::Key << "force_range_N" << YAML::Value;
      emitSeq3(out, f->force_range_N);
      out << YAML::Key << "torque_range_Nm" << YAML::Value;
      emitSeq3(out, f->torque_range_Nm);
      out << YAML::EndMap;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("writeRobot: YAML emitter: " + out.GetLastError());
  // A blank line before each top-level section, for the eye.
  std::string body;
  for (const std::string& line : splitLines(out.c_str())) {
    for (const char* section : {"platform:", "arm:", "tool:", "links:", "frames:", "sensors:"}) {
      if (line.rfind(section, 0) == 0) body += "\n";
    }
    body += line;
  }
  return "# Robot DB '" + m.name +
         "', written by linework::models::writeRobot.\n"
         "# Format and kinematic convention: models/include/linework/models/robot.hpp.\n"
         "# Units: metres, degrees (keys say the unit); poses are {xyz, rpy_deg} with\n"
         "# R = Rz(yaw) Ry(pitch) Rx(roll).\n" +
         body + "\n" + stateBlock(m);
}

// ---------------------------------------------------------------------------
// Comparison

class Differ {
 public:
  explicit Differ(double tol) : tol_(tol) {}
  void str(const std::string& what, const std::string& a, const std::string& b) {
    if (a != b) add(what + ": '" + a + "' vs '" + b + "'");
  }
  void number(const std::string& what, double a, double b) {
    if (!(std::abs(a - b) <= tol_)) add(what + ": " + num(a) + " vs " + num(b));
  }
  template <typename Derived>
  void matrix(const std::string& what, const Eigen::MatrixBase<Derived>& a,
              const Eigen::MatrixBase<Derived>& b) {
    if (!((a - b).cwiseAbs().maxCoeff() <= tol_)) {
      add(what + ": differ by " + num((a - b).cwiseAbs().maxCoeff()));
    }
  }
  void pose(const std::string& what, const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    matrix(what, a.matrix(), b.matrix());
  }
  void count(const std::string& what, size_t a, size_t b) {
    if (a != b) add(what + ": " + std::to_string(a) + " vs " + std::to_string(b) + " entries");
  }
  void flag(const std::string& what, bool a, bool b) {
    if (a != b) add(what + ": " + (a ? "present" : "absent") + " vs " + (b ? "present" : "absent"));
  }
  void add(const std::string& line) { out_ += line + "\n"; }
  const std::string& result() const { return out_; }

 private:
  double tol_;
  std::string out_;
};

void compareJoints(Differ& d, const std::string& what, const std::vector<JointSpec>& a,
                   const std::vector<JointSpec>& b) {
  d.count(what, a.size(), b.size());
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    const std::string w = what + "[" + std::to_string(i) + "]";
    d.str(w + ".name", a[i].name, b[i].name);
    d.str(w + ".type", std::string(toString(a[i].type)), std::string(toString(b[i].type)));
    d.str(w + ".parent_link", a[i].parent_link, b[i].parent_link);
    d.str(w + ".child_link", a[i].child_link, b[i].child_link);
    d.pose(w + ".T_parent_joint", a[i].T_parent_joint, b[i].T_parent_joint);
    if (a[i].movable() || b[i].movable()) {
      d.matrix(w + ".axis", a[i].axis, b[i].axis);
      d.number(w + ".position_lower", a[i].position_lower, b[i].position_lower);
      d.number(w + ".position_upper", a[i].position_upper, b[i].position_upper);
      d.number(w + ".velocity_limit", a[i].velocity_limit, b[i].velocity_limit);
      d.number(w + ".effort_limit", a[i].effort_limit, b[i].effort_limit);
    }
  }
}

// ---------------------------------------------------------------------------
// Description

std::string poseText(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d rpy_deg = toRpy(T.linear()) * kDegPerRad;
  return "xyz " + list3(T.translation() * 1000.0, [](double v) { return fixed(v, 1); }) +
         " mm, rpy " + list3(rpy_deg, [](double v) { return fixed(v, 2); }) + " deg";
}

std::string pad(const std::string& s, size_t width) {
  return s.size() >= width ? s + " " : s + std::string(width - s.size(), ' ');
}

/// Position in the unit people read: deg for revolute, mm for prismatic.
std::string humanPosition(const JointSpec& j, double q) {
  return j.type == JointType::revolute ? fixed(q * kDegPerRad, 2) + " deg"
                                       : fixed(q * 1000, 1) + " mm";
}

void describeJoints(std::ostringstream& s, const std::vector<JointSpec>& joints) {
  for (const JointSpec& j : joints) {
    s << "  " << pad(j.name, 14) << pad(std::string(toString(j.type)), 10)
      << pad(j.parent_link + " -> " + j.child_link, 28);
    if (j.movable()) {
      const bool rev = j.type == JointType::revolute;
      s << "axis " << list3(j.axis, [](double v) { return fixed(v, 3); }) << "  limits ["
        << (rev ? fixed(j.position_lower * kDegPerRad, 2) : fixed(j.position_lower * 1000, 1))
        << ", "
        << (rev ? fixed(j.position_upper * kDegPerRad, 2) : fixed(j.position_upper * 1000, 1))
        << "] " << (rev ? "deg" : "mm") << ", "
        << (rev ? fixed(j.velocity_limit * kDegPerRad, 1) + " deg/s"
                : fixed(j.velocity_limit * 1000, 1) + " mm/s");
      if (j.effort_limit > 0) s << ", " << num(j.effort_limit) << (rev ? " N m" : " N");
    } else {
      s << "at " << poseText(j.T_parent_joint);
    }
    s << "\n";
  }
}

std::string shapeText(const LinkShape& sh, const std::string& base_dir) {
  const auto mm = [](double v) { return fixed(v * 1000, 1); };
  switch (sh.type) {
    case ShapeType::box:
      return "box " + list3(sh.box_size_m, mm) + " mm";
    case ShapeType::cylinder:
      return "cylinder r " + mm(sh.radius_m) + " mm, length " + mm(sh.length_m) + " mm";
    case ShapeType::sphere:
      return "sphere r " + mm(sh.radius_m) + " mm";
    case ShapeType::mesh:
      return "mesh " + (base_dir.empty() ? sh.mesh_path : relativeTo(sh.mesh_path, base_dir));
  }
  return "";
}

}  // namespace

// ---------------------------------------------------------------------------
// Public API

std::string_view toString(JointType type) {
  switch (type) {
    case JointType::revolute:
      return "revolute";
    case JointType::prismatic:
      return "prismatic";
    case JointType::fixed:
      return "fixed";
  }
  return "?";
}

std::string_view toString(ShapeType type) {
  switch (type) {
    case ShapeType::box:
      return "box";
    case ShapeType::cylinder:
      return "cylinder";
    case ShapeType::sphere:
      return "sphere";
    case ShapeType::mesh:
      return "mesh";
  }
  return "?";
}

Eigen::Isometry3d JointSpec::T_parent_child(double q) const {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  if (type == JointType::revolute) {
    motion.linear() = Eigen::AngleAxisd(q, axis.normalized()).toRotationMatrix();
  } else if (type == JointType::prismatic) {
    motion.translation() = axis.normalized() * q;
  }
  return T_parent_joint * motion;
}

const std::string& RobotModel::rootLink() const {
  return platform.root_link.empty() ? arm.base_link : platform.root_link;
}

std::vector<const JointSpec*> RobotModel::allJoints() const {
  std::vector<const JointSpec*> out;
  for (const auto* group : {&platform.joints, &arm.joints, &tool.joints}) {
    for (const auto& j : *group) out.push_back(&j);
  }
  return out;
}

const JointSpec* RobotModel::findJoint(std::string_view name) const {
  for (const JointSpec* j : allJoints()) {
    if (j->name == name) return j;
  }
  return nullptr;
}

const LinkSpec* RobotModel::findLink(std::string_view name) const {
  for (const auto& l : links) {
    if (l.name == name) return &l;
  }
  return nullptr;
}

const FrameSpec* RobotModel::findFrame(std::string_view name) const {
  for (const auto& f : frames) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

std::vector<std::string> RobotModel::armJointNames() const {
  std::vector<std::string> out;
  for (const auto& j : arm.joints) {
    if (j.movable()) out.push_back(j.name);
  }
  return out;
}

std::vector<std::string> RobotModel::platformJointNames() const {
  std::vector<std::string> out;
  for (const auto& j : platform.joints) {
    if (j.movable()) out.push_back(j.name);
  }
  return out;
}

RobotModel loadRobot(const std::string& path) { return loadDocument(yaml::load(path)); }

void validate(const RobotModel& model) { validateModel(model, Locations(model.source_file)); }

void writeRobot(const std::string& path, const RobotModel& model) {
  validate(model);
  const fs::path dir = fs::absolute(fs::path(path)).lexically_normal().parent_path();
  writeTextAtomically(path, emitModel(model, dir));
}

void saveRobotState(const std::string& path, const JointState& state) {
  const std::string text = readText(path);
  const yaml::Document doc = yaml::parse(text, path);
  RobotModel model = loadDocument(doc);
  for (const auto& [name, q] : state.positions) {
    const JointSpec* j = model.findJoint(name);
    const std::string w = "saveRobotState(" + path + "): ";
    if (!j)
      throw std::invalid_argument(w + "'" + name + "' is not a joint of robot '" + model.name +
                                  "'");
    if (!j->movable()) {
      throw std::invalid_argument(w + "joint '" + name + "' is fixed and has no position");
    }
    if (!std::isfinite(q) || q < j->position_lower - kStateTolerance ||
        q > j->position_upper + kStateTolerance) {
      throw std::invalid_argument(w + "joint '" + name + "' at " + num(toFileUnit(*j, q)) + " " +
                                  fileUnit(*j) + " is outside its limits " + limitsText(*j));
    }
    model.state.positions[name] = q;
  }
  const std::string updated = replaceStateBlock(text, doc, stateBlock(model));
  // Check the new text before it replaces the file.
  const RobotModel reread = loadDocument(yaml::parse(updated, path));
  const std::string diff = compareRobots(model, reread, 1e-9);
  if (!diff.empty()) {
    throw std::runtime_error("saveRobotState(" + path +
                             "): the rewritten file does not read back as written:\n" + diff);
  }
  writeTextAtomically(path, updated);
}

std::string compareRobots(const RobotModel& a, const RobotModel& b, double tolerance) {
  Differ d(tolerance);
  d.str("name", a.name, b.name);
  d.str("description", a.description, b.description);
  d.pose("platform.T_world_vehicle", a.platform.T_world_vehicle, b.platform.T_world_vehicle);
  d.str("platform.root_link", a.platform.root_link, b.platform.root_link);
  compareJoints(d, "platform.joints", a.platform.joints, b.platform.joints);
  d.str("arm.base_link", a.arm.base_link, b.arm.base_link);
  compareJoints(d, "arm.joints", a.arm.joints, b.arm.joints);
  d.str("tool.tcp_frame", a.tool.tcp_frame, b.tool.tcp_frame);
  compareJoints(d, "tool.joints", a.tool.joints, b.tool.joints);
  d.flag("tool.held_object", a.tool.held_object.has_value(), b.tool.held_object.has_value());
  if (a.tool.held_object && b.tool.held_object) {
    const auto &x = *a.tool.held_object, &y = *b.tool.held_object;
    d.str("tool.held_object.kind", x.kind, y.kind);
    d.str("tool.held_object.designation", x.designation, y.designation);
    d.str("tool.held_object.link", x.link, y.link);
    d.str("tool.held_object.tip_frame", x.tip_frame, y.tip_frame);
    d.number("tool.held_object.shank_diameter_m", x.shank_diameter_m, y.shank_diameter_m);
    d.number("tool.held_object.length_m", x.length_m, y.length_m);
    d.number("tool.held_object.chamfer_m", x.chamfer_m, y.chamfer_m);
  }
  d.count("links", a.links.size(), b.links.size());
  for (size_t i = 0; i < std::min(a.links.size(), b.links.size()); ++i) {
    const LinkSpec &x = a.links[i], &y = b.links[i];
    const std::string w = "links[" + std::to_string(i) + "]";
    d.str(w + ".name", x.name, y.name);
    d.matrix(w + ".colour_rgba", x.colour_rgba, y.colour_rgba);
    d.flag(w + ".mass_kg", x.mass_kg.has_value(), y.mass_kg.has_value());
    if (x.mass_kg && y.mass_kg) d.number(w + ".mass_kg", *x.mass_kg, *y.mass_kg);
    d.count(w + ".shapes", x.shapes.size(), y.shapes.size());
    for (size_t s = 0; s < std::min(x.shapes.size(), y.shapes.size()); ++s) {
      const LinkShape &p = x.shapes[s], &q = y.shapes[s];
      const std::string ws = w + ".shapes[" + std::to_string(s) + "]";
      d.str(ws + ".type", std::string(toString(p.type)), std::string(toString(q.type)));
      d.pose(ws + ".T_link_shape", p.T_link_shape, q.T_link_shape);
      d.matrix(ws + ".box_size_m", p.box_size_m, q.box_size_m);
      d.number(ws + ".radius_m", p.radius_m, q.radius_m);
      d.number(ws + ".length_m", p.length_m, q.length_m);
      d.str(ws + ".mesh_path", p.mesh_path, q.mesh_path);
      d.matrix(ws + ".mesh_scale", p.mesh_scale, q.mesh_scale);
    }
  }
  d.count("frames", a.frames.size(), b.frames.size());
  for (size_t i = 0; i < std::min(a.frames.size(), b.frames.size()); ++i) {
    const std::string w = "frames[" + std::to_string(i) + "]";
    d.str(w + ".name", a.frames[i].name, b.frames[i].name);
    d.str(w + ".link", a.frames[i].link, b.frames[i].link);
    d.pose(w + ".T_link_frame", a.frames[i].T_link_frame, b.frames[i].T_link_frame);
  }
  d.flag("stereo", a.stereo.has_value(), b.stereo.has_value());
  if (a.stereo && b.stereo) {
    d.str("stereo.frame", a.stereo->frame, b.stereo->frame);
    d.str("stereo.link", a.stereo->link, b.stereo->link);
    d.pose("stereo.T_link_left", a.stereo->T_link_left, b.stereo->T_link_left);
    d.str("stereo.calibration_path", a.stereo->calibration_path, b.stereo->calibration_path);
  }
  d.flag("ft", a.ft.has_value(), b.ft.has_value());
  if (a.ft && b.ft) {
    d.str("ft.frame", a.ft->frame, b.ft->frame);
    d.str("ft.link", a.ft->link, b.ft->link);
    d.pose("ft.T_link_sensor", a.ft->T_link_sensor, b.ft->T_link_sensor);
    d.matrix("ft.force_range_N", a.ft->force_range_N, b.ft->force_range_N);
    d.matrix("ft.torque_range_Nm", a.ft->torque_range_Nm, b.ft->torque_range_Nm);
  }
  std::set<std::string> names;
  for (const auto& kv : a.state.positions) names.insert(kv.first);
  for (const auto& kv : b.state.positions) names.insert(kv.first);
  for (const auto& name : names) {
    const auto ia = a.state.positions.find(name), ib = b.state.positions.find(name);
    if (ia == a.state.positions.end() || ib == b.state.positions.end()) {
      d.add("state." + name + ": " + (ia == a.state.positions.end() ? "absent" : "present") +
            " vs " + (ib == b.state.positions.end() ? "absent" : "present"));
    } else {
      d.number("state." + name, ia->second, ib->second);
    }
  }
  return d.result();
}

std::string describe(const RobotModel& m) {
  std::ostringstream s;
  const std::string base_dir =
      m.source_file.empty() ? "" : fs::absolute(fs::path(m.source_file)).parent_path().string();
  s << "Robot '" << m.name << "'";
  if (!m.description.empty()) s << ": " << m.description;
  s << "\n";
  if (!m.source_file.empty()) s << "  file: " << m.source_file << "\n";
  if (!m.platform.root_link.empty()) {
    s << "Platform: root link '" << m.platform.root_link << "', T_world_vehicle "
      << poseText(m.platform.T_world_vehicle) << "\n";
    describeJoints(s, m.platform.joints);
  } else {
    s << "Platform: none (the arm base is the world frame)\n";
  }
  s << "Arm: base link '" << m.arm.base_link << "', " << m.armJointNames().size()
    << " movable joints\n";
  describeJoints(s, m.arm.joints);
  s << "Tool: TCP frame '" << (m.tool.tcp_frame.empty() ? "(none)" : m.tool.tcp_frame) << "'\n";
  describeJoints(s, m.tool.joints);
  if (const auto& h = m.tool.held_object) {
    s << "  holds " << h->kind;
    if (!h->designation.empty()) s << " '" << h->designation << "'";
    s << ": shank " << fixed(h->shank_diameter_m * 1000, 2) << " mm, length "
      << fixed(h->length_m * 1000, 2) << " mm, chamfer " << fixed(h->chamfer_m * 1000, 2)
      << " mm; link '" << h->link << "', tip frame '" << h->tip_frame << "'\n";
  }
  s << "Links (" << m.links.size() << "):\n";
  for (const LinkSpec& l : m.links) {
    s << "  " << pad(l.name, 14);
    if (l.mass_kg) s << fixed(*l.mass_kg, 3) << " kg; ";
    if (l.shapes.empty()) s << "no shapes";
    for (size_t i = 0; i < l.shapes.size(); ++i) {
      s << (i ? "; " : "") << shapeText(l.shapes[i], base_dir);
    }
    s << "\n";
  }
  s << "Frames (" << m.frames.size() << "):\n";
  for (const FrameSpec& f : m.frames) {
    s << "  " << pad(f.name, 14) << "on " << pad(f.link, 12) << poseText(f.T_link_frame) << "\n";
  }
  s << "Sensors:\n";
  if (const auto& st = m.stereo) {
    s << "  stereo: left camera frame '" << st->frame << "' on " << st->link << ", "
      << poseText(st->T_link_left) << "; calibration "
      << (base_dir.empty() ? st->calibration_path : relativeTo(st->calibration_path, base_dir))
      << "\n";
  }
  if (const auto& ft = m.ft) {
    s << "  ft: frame '" << ft->frame << "' on " << ft->link << ", " << poseText(ft->T_link_sensor)
      << "; range F " << list3(ft->force_range_N, [](double v) { return fixed(v, 1); }) << " N, T "
      << list3(ft->torque_range_Nm, [](double v) { return fixed(v, 2); }) << " N m\n";
  }
  if (!m.stereo && !m.ft) s << "  none\n";
  s << "State:\n";
  for (const JointSpec* j : m.allJoints()) {
    if (!j->movable()) continue;
    const auto it = m.state.positions.find(j->name);
    s << "  " << pad(j->name, 14)
      << humanPosition(*j, it == m.state.positions.end() ? 0.0 : it->second) << "\n";
  }
  const Kinematics kin(m);
  if (!m.tool.tcp_frame.empty()) {
    s << "Tool '" << m.tool.tcp_frame << "' at the present state:\n  T_world_" << m.tool.tcp_frame
      << " " << poseText(kin.fkWorld(m.state, m.tool.tcp_frame)) << "\n  T_base_"
      << m.tool.tcp_frame << "  " << poseText(kin.fk(kin.armPositions(m.state), m.tool.tcp_frame))
      << "\n";
  }
  s << "Arm base at the present state:\n  T_world_base "
    << poseText(kin.worldBase(kin.platformPositions(m.state))) << "\n";
  return s.str();
}

}  // namespace linework::models
