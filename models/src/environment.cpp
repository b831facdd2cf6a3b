// Environment DB: YAML reading/writing, validation, pose queries and updates.
// Format and frame conventions: linework/models/environment.hpp.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <linework/models/environment.hpp>
#include <linework/models/pose.hpp>

#include "yaml_io.hpp"

namespace linework::models {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "linework-environment-db";
constexpr int kVersion = 1;
// A drilled hole may deviate this much from its box axis and entry face (a hole
// updated from a measurement is never exactly aligned); the mesh hole is drilled
// along the box axis through the point where the hole's axis meets the face.
constexpr double kDrillAxisToleranceDeg = 10.0;
constexpr double kDrillFaceToleranceM = 0.01;

std::string num(double v) {
  if (v == 0.0) return "0";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool validName(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '.';
  });
}

void checkName(const yaml::Document& doc, const YAML::Node& node, const std::string& name,
               const std::string& what) {
  if (!validName(name)) {
    yaml::fail(doc, node,
               what + " name '" + name + "' may only use letters, digits, '_', '-' and '.'");
  }
  if (name == "world") yaml::fail(doc, node, "'world' is reserved for the world frame");
}

double positive(const yaml::Document& doc, const YAML::Node& map, const std::string& key,
                const std::string& what) {
  const YAML::Node n = yaml::require(doc, map, key, what);
  const double v = yaml::asDouble(doc, n, what + "." + key);
  if (!(v > 0.0)) yaml::fail(doc, n, what + "." + key + " must be positive, got " + n.Scalar());
  return v;
}

// An existing file with one of the allowed extensions, resolved against the DB folder.
std::string existingFile(const yaml::Document& doc, const YAML::Node& node, const std::string& what,
                         const std::vector<std::string>& extensions) {
  const std::string written = yaml::asString(doc, node, what);
  const std::string ext = lower(fs::path(written).extension().string());
  if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) {
    std::string list;
    for (const auto& e : extensions) list += (list.empty() ? "" : ", ") + e;
    yaml::fail(doc, node, what + " '" + written + "' must be one of: " + list);
  }
  const std::string resolved = yaml::resolvePath(doc, written);
  if (!fs::is_regular_file(resolved)) {
    yaml::fail(doc, node, what + " '" + written + "' not found (looked for " + resolved + ")");
  }
  return resolved;
}

ObjectShape parseShape(const yaml::Document& doc, const YAML::Node& node, const std::string& what) {
  ObjectShape s;
  s.defined_at = yaml::where(doc, node);
  if (!node.IsMap()) yaml::fail(doc, node, what + " must be a map");
  const bool has_file = node["file"].IsDefined();
  const bool has_primitive = node["primitive"].IsDefined();
  if (has_file == has_primitive) {
    yaml::fail(doc, node, what + " needs exactly one of 'file' or 'primitive'");
  }
  if (has_file) {
    yaml::rejectUnknownKeys(doc, node, {"file"}, what);
    s.kind = ObjectShape::Kind::File;
    s.file = existingFile(doc, node["file"], what + ".file", {".obj", ".stl", ".cao"});
    return s;
  }
  const std::string primitive = yaml::asString(doc, node["primitive"], what + ".primitive");
  auto segments = [&](int minimum) {
    if (!node["segments"]) return;
    s.segments = yaml::asInt(doc, node["segments"], what + ".segments");
    if (s.segments < minimum) {
      yaml::fail(doc, node["segments"],
                 what + ".segments must be at least " + std::to_string(minimum) + ", got " +
                     node["segments"].Scalar());
    }
  };
  if (primitive == "box") {
    yaml::rejectUnknownKeys(doc, node, {"primitive", "size_m", "drill_holes", "segments"}, what);
    s.kind = ObjectShape::Kind::Box;
    const YAML::Node size = yaml::require(doc, node, "size_m", what);
    s.size_m = yaml::asVector3(doc, size, what + ".size_m");
    if ((s.size_m.array() <= 0.0).any()) {
      yaml::fail(doc, size,
                 what + ".size_m must be positive, got [" + num(s.size_m[0]) + ", " +
                     num(s.size_m[1]) + ", " + num(s.size_m[2]) + "]");
    }
    if (node["drill_holes"]) {
      s.drill_holes = yaml::asBool(doc, node["drill_holes"], what + ".drill_holes");
    }
    segments(8);
    if (s.drill_holes && s.segments % 4 != 0) {
      yaml::fail(doc, node["segments"],
                 what +
                     ".segments must be a multiple of 4 for drilled "
                     "holes, got " +
                     std::to_string(s.segments));
    }
    return s;
  }
  if (primitive == "cylinder") {
    yaml::rejectUnknownKeys(
        doc, node, {"primitive", "radius_m", "top_radius_m", "length_m", "segments"}, what);
    s.kind = ObjectShape::Kind::Cylinder;
    s.radius_m = positive(doc, node, "radius_m", what);
    s.length_m = positive(doc, node, "length_m", what);
    s.top_radius_m = node["top_radius_m"] ? positive(doc, node, "top_radius_m", what) : s.radius_m;
    segments(3);
    return s;
  }
  yaml::fail(doc, node["primitive"],
             what + ".primitive '" + primitive + "' is not one of: box, cylinder");
}

Feature parseFeature(const yaml::Document& doc, const YAML::Node& node, const std::string& owner) {
  const std::string ctx = "feature of object '" + owner + "'";
  if (!node.IsMap()) yaml::fail(doc, node, ctx + " must be a map");
  Feature f;
  f.defined_at = yaml::where(doc, node);
  const YAML::Node name = yaml::require(doc, node, "name", ctx);
  f.name = yaml::asString(doc, name, "feature name");
  checkName(doc, name, f.name, "feature");
  const std::string what = "feature '" + f.name + "'";
  const YAML::Node type = yaml::require(doc, node, "type", what);
  const std::string t = yaml::asString(doc, type, what + ".type");
  if (t == "hole") {
    yaml::rejectUnknownKeys(doc, node, {"name", "type", "pose", "diameter_m", "depth_m", "note"},
                            what);
    f.type = FeatureType::Hole;
    f.T_obj_feature = yaml::asPose(doc, yaml::require(doc, node, "pose", what), what + ".pose");
    f.diameter_m = positive(doc, node, "diameter_m", what);
    f.depth_m = positive(doc, node, "depth_m", what);
  } else if (t == "point") {
    yaml::rejectUnknownKeys(doc, node, {"name", "type", "pose", "note"}, what);
    f.type = FeatureType::Point;
    f.T_obj_feature = yaml::asPose(doc, yaml::require(doc, node, "pose", what), what + ".pose");
  } else if (t == "edge") {
    yaml::rejectUnknownKeys(doc, node, {"name", "type", "from_m", "to_m", "note"}, what);
    f.type = FeatureType::Edge;
    const Eigen::Vector3d from =
        yaml::asVector3(doc, yaml::require(doc, node, "from_m", what), what + ".from_m");
    const YAML::Node to_node = yaml::require(doc, node, "to_m", what);
    const Eigen::Vector3d to = yaml::asVector3(doc, to_node, what + ".to_m");
    const Eigen::Vector3d d = to - from;
    f.length_m = d.norm();
    if (!(f.length_m > 1e-9)) yaml::fail(doc, to_node, what + ": to_m must differ from from_m");
    // Frame: origin at `from`, x along the edge, y perpendicular in the object's xy
    // plane when possible (else in its zx plane), z = x cross y.
    const Eigen::Vector3d x = d / f.length_m;
    Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(x);
    if (y.norm() < 1e-6) y = x.cross(Eigen::Vector3d::UnitY()).cross(x);
    y.normalize();
    f.T_obj_feature.linear().col(0) = x;
    f.T_obj_feature.linear().col(1) = y;
    f.T_obj_feature.linear().col(2) = x.cross(y);
    f.T_obj_feature.translation() = from;
  } else {
    yaml::fail(doc, type, what + ".type '" + t + "' is not one of: hole, point, edge");
  }
  if (node["note"]) f.note = yaml::asString(doc, node["note"], what + ".note");
  return f;
}

Object parseObject(const yaml::Document& doc, const YAML::Node& node) {
  if (!node.IsMap()) yaml::fail(doc, node, "object must be a map");
  Object o;
  o.defined_at = yaml::where(doc, node);
  const YAML::Node name = yaml::require(doc, node, "name", "object");
  o.name = yaml::asString(doc, name, "object name");
  checkName(doc, name, o.name, "object");
  const std::string what = "object '" + o.name + "'";
  yaml::rejectUnknownKeys(
      doc, node,
      {"name", "parent", "pose", "mesh", "tracker_model", "colour_rgb", "note", "features"}, what);
  if (node["parent"]) {
    o.parent = yaml::asString(doc, node["parent"], what + ".parent");
    o.parent_defined_at = yaml::where(doc, node["parent"]);
    if (o.parent == "world") o.parent.clear();
  }
  if (node["pose"]) o.T_parent_obj = yaml::asPose(doc, node["pose"], what + ".pose");
  if (node["mesh"]) o.shape = parseShape(doc, node["mesh"], what + ".mesh");
  if (node["tracker_model"]) {
    o.tracker_model = existingFile(doc, node["tracker_model"], what + ".tracker_model", {".cao"});
  }
  if (node["colour_rgb"]) {
    const YAML::Node c = node["colour_rgb"];
    const Eigen::Vector3d rgb = yaml::asVector3(doc, c, what + ".colour_rgb");
    if ((rgb.array() < 0.0).any() || (rgb.array() > 1.0).any()) {
      yaml::fail(doc, c, what + ".colour_rgb values must be in [0, 1]");
    }
    o.colour_rgb = rgb;
  }
  if (node["note"]) o.note = yaml::asString(doc, node["note"], what + ".note");
  if (node["features"]) {
    const YAML::Node fs_node = node["features"];
    if (!fs_node.IsSequence()) yaml::fail(doc, fs_node, what + ".features must be a list");
    for (const auto& f : fs_node) o.features.push_back(parseFeature(doc, f, o.name));
  }
  return o;
}

Environment fromDocument(const yaml::Document& doc,
                         Environment (*build)(std::vector<Object>, const Eigen::Isometry3d&)) {
  const YAML::Node& root = doc.root;
  if (!root.IsMap()) yaml::fail(doc, root, "an environment DB must be a YAML map");
  yaml::rejectUnknownKeys(
      doc, root, {"format", "version", "name", "description", "T_world_robot_base", "objects"},
      "environment DB");
  const YAML::Node format = yaml::require(doc, root, "format", "environment DB");
  if (yaml::asString(doc, format, "format") != kFormat) {
    yaml::fail(doc, format,
               std::string("format must be '") + kFormat + "', got '" + format.Scalar() + "'");
  }
  const YAML::Node version = yaml::require(doc, root, "version", "environment DB");
  if (yaml::asInt(doc, version, "version") != kVersion) {
    yaml::fail(doc, version,
               "unsupported version " + version.Scalar() + " (this build reads " +
                   std::to_string(kVersion) + ")");
  }
  Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
  if (root["T_world_robot_base"]) {
    T_world_base = yaml::asPose(doc, root["T_world_robot_base"], "T_world_robot_base");
  }
  const YAML::Node objects = yaml::require(doc, root, "objects", "environment DB");
  if (!objects.IsSequence()) yaml::fail(doc, objects, "objects must be a list");
  std::vector<Object> list;
  for (const auto& o : objects) list.push_back(parseObject(doc, o));
  Environment env = build(std::move(list), T_world_base);
  return env;
}

// Path written in the DB: relative to the folder of target_file when possible.
std::string pathFor(const std::string& stored, const std::string& target_file) {
  const fs::path abs = fs::absolute(stored).lexically_normal();
  const fs::path dir = fs::absolute(target_file).parent_path().lexically_normal();
  // Relative when the two share more than the filesystem root, else absolute.
  auto a = abs.begin(), d = dir.begin();
  int common = 0;
  for (; a != abs.end() && d != dir.end() && *a == *d; ++a, ++d) ++common;
  const fs::path rel = abs.lexically_relative(dir);
  return rel.empty() || common <= 1 ? abs.generic_string() : rel.generic_string();
}

// A unit direction for messages: four decimals, no "-0.0000".
std::string direction(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(4) << "[";
  for (int i = 0; i < 3; ++i) s << (i ? ", " : "") << (std::abs(v[i]) < 5e-5 ? 0.0 : v[i]);
  s << "]";
  return s.str();
}

void emitVector(YAML::Emitter& out, const Eigen::Vector3d& v) {
  out << YAML::Flow << YAML::BeginSeq << num(v[0]) << num(v[1]) << num(v[2]) << YAML::EndSeq;
}

}  // namespace

std::string toString(FeatureType type) {
  switch (type) {
    case FeatureType::Hole:
      return "hole";
    case FeatureType::Point:
      return "point";
    case FeatureType::Edge:
      return "edge";
  }
  return "?";
}

// ---------------------------------------------------------------------------
// Loading and validation.

Environment Environment::parse(const std::string& yaml_text, const std::string& name) {
  const yaml::Document doc = yaml::parse(yaml_text, name);
  Environment env = fromDocument(doc, &Environment::fromObjects);
  env.source_file_ = name;
  if (doc.root["name"]) env.name_ = yaml::asString(doc, doc.root["name"], "name");
  if (doc.root["description"]) {
    env.description_ = yaml::asString(doc, doc.root["description"], "description");
  }
  if (env.name_.empty()) env.name_ = fs::path(name).parent_path().filename().string();
  return env;
}

Environment Environment::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError({path, 0, 0}, "cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

Environment Environment::fromObjects(std::vector<Object> objects,
                                     const Eigen::Isometry3d& T_world_robot_base) {
  Environment env;
  env.objects_ = std::move(objects);
  env.T_world_robot_base_ = T_world_robot_base;
  env.validate();
  return env;
}

void Environment::validate() {
  // Unique names across objects and features.
  std::map<std::string, SourceLocation> seen;
  auto claim = [&](const std::string& name, const SourceLocation& at, const std::string& what) {
    if (!validName(name) || name == "world") {
      throw ParseError(at, what + " name '" + name +
                               "' must be non-empty, use only letters, digits, '_', '-', '.' and "
                               "not be 'world'");
    }
    const auto [it, inserted] = seen.emplace(name, at);
    if (!inserted) {
      throw ParseError(at, "duplicate name '" + name + "' (first defined at " + it->second.str() +
                               "); object and feature names must be unique");
    }
  };
  for (const Object& o : objects_) {
    claim(o.name, o.defined_at, "object");
    for (const Feature& f : o.features) claim(f.name, f.defined_at, "feature");
  }
  // Parents exist and are objects; no cycles.
  for (const Object& o : objects_) {
    if (o.parent.empty()) continue;
    const SourceLocation& at = o.parent_defined_at.file.empty() && o.parent_defined_at.line == 0
                                   ? o.defined_at
                                   : o.parent_defined_at;
    if (findObject(o.parent) == nullptr) {
      const Object* owner = nullptr;
      if (findFeature(o.parent, &owner) != nullptr) {
        throw ParseError(at, "parent '" + o.parent + "' of object '" + o.name +
                                 "' is a feature of '" + owner->name +
                                 "'; a parent must be an object or world");
      }
      throw ParseError(
          at, "parent '" + o.parent + "' of object '" + o.name + "' is not an object of this DB");
    }
  }
  for (const Object& o : objects_) {
    std::vector<std::string> chain{o.name};
    const Object* p = &o;
    while (!p->parent.empty()) {
      p = findObject(p->parent);
      chain.push_back(p->name);
      if (p->name == o.name) {
        std::string text;
        for (const auto& c : chain) text += (text.empty() ? "" : " -> ") + c;
        throw ParseError(o.parent_defined_at.line > 0 ? o.parent_defined_at : o.defined_at,
                         "parent cycle: " + text);
      }
      if (chain.size() > objects_.size() + 1)
        break;  // a cycle not through o: found from its members
    }
  }
  // Shapes.
  for (const Object& o : objects_) {
    const ObjectShape& s = o.shape;
    const SourceLocation& at = s.defined_at.line > 0 ? s.defined_at : o.defined_at;
    const std::string what = "object '" + o.name + "'";
    switch (s.kind) {
      case ObjectShape::Kind::None:
        break;
      case ObjectShape::Kind::File:
        if (!fs::is_regular_file(s.file))
          throw ParseError(at, what + ": mesh file '" + s.file + "' not found");
        break;
      case ObjectShape::Kind::Box:
        if ((s.size_m.array() <= 0.0).any())
          throw ParseError(at, what + ": box size must be positive");
        if (s.drill_holes) {
          const auto holes = drilledHoles(o);
          try {
            (void)makeBoxWithHoles(s.size_m, holes, s.segments);
          } catch (const std::invalid_argument& e) {
            throw ParseError(at, what + ": cannot drill the holes: " + e.what());
          }
        }
        break;
      case ObjectShape::Kind::Cylinder:
        if (!(s.radius_m > 0) || !(s.top_radius_m > 0) || !(s.length_m > 0) || s.segments < 3) {
          throw ParseError(at, what + ": cylinder dimensions must be positive, segments >= 3");
        }
        break;
    }
    if (!o.tracker_model.empty() && !fs::is_regular_file(o.tracker_model)) {
      throw ParseError(o.defined_at, what + ": tracker model '" + o.tracker_model + "' not found");
    }
    for (const Feature& f : o.features) {
      if (f.type == FeatureType::Hole && (!(f.diameter_m > 0) || !(f.depth_m > 0))) {
        throw ParseError(f.defined_at,
                         "hole '" + f.name + "': diameter and depth must be positive");
      }
      if (f.type == FeatureType::Edge && !(f.length_m > 0)) {
        throw ParseError(f.defined_at, "edge '" + f.name + "': length must be positive");
      }
    }
  }
}

std::vector<BoxHole> Environment::drilledHoles(const Object& object) const {
  std::vector<BoxHole> holes;
  const Eigen::Vector3d half = 0.5 * object.shape.size_m;
  for (const Feature& f : object.features) {
    if (f.type != FeatureType::Hole) continue;
    const std::string what =
        "hole '" + f.name + "' cannot be drilled through box '" + object.name + "': ";
    const Eigen::Vector3d z = f.T_obj_feature.linear().col(2);
    const Eigen::Vector3d p = f.T_obj_feature.translation();
    int axis = 0;
    for (int a = 1; a < 3; ++a) {
      if (std::abs(z[a]) > std::abs(z[axis])) axis = a;
    }
    if (std::abs(z[axis]) < std::cos(kDrillAxisToleranceDeg * M_PI / 180.0)) {
      throw ParseError(f.defined_at, what + "its axis (z of its pose) " + direction(z) +
                                         " is more than " + num(kDrillAxisToleranceDeg) +
                                         " degrees from every box axis");
    }
    const char* names = "xyz";
    const double face = -std::copysign(half[axis], z[axis]);  // entry face: z points inward
    if (std::abs(p[axis] - face) > kDrillFaceToleranceM) {
      throw ParseError(f.defined_at, what + "its origin must be within " +
                                         num(kDrillFaceToleranceM) + " m of the entry face " +
                                         names[axis] + " = " + num(face) + " m, got " +
                                         names[axis] + " = " + num(p[axis]) + " m");
    }
    if (std::abs(f.depth_m - object.shape.size_m[axis]) > 1e-6) {
      throw ParseError(f.defined_at, what + "depth_m " + num(f.depth_m) +
                                         " must equal the box extent " +
                                         num(object.shape.size_m[axis]) + " m along " +
                                         names[axis] + " (a through-hole)");
    }
    // Drill along the box axis, through the point where the hole's axis meets the face.
    const Eigen::Vector3d entry = p + (face - p[axis]) / z[axis] * z;
    const int u = axis == 0 ? 1 : 0, v = axis == 2 ? 1 : 2;
    holes.push_back({axis, Eigen::Vector2d(entry[u], entry[v]), f.diameter_m, f.name});
  }
  return holes;
}

// ---------------------------------------------------------------------------
// Queries and updates.

const Object* Environment::findObject(const std::string& name) const {
  for (const Object& o : objects_) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

const Feature* Environment::findFeature(const std::string& name, const Object** owner) const {
  for (const Object& o : objects_) {
    for (const Feature& f : o.features) {
      if (f.name == name) {
        if (owner != nullptr) *owner = &o;
        return &f;
      }
    }
  }
  return nullptr;
}

bool Environment::hasFrame(const std::string& name) const {
  return name == "world" || findObject(name) != nullptr || findFeature(name) != nullptr;
}

const Object& Environment::objectOrThrow(const std::string& name) const {
  const Object* o = findObject(name);
  if (o == nullptr) {
    throw std::out_of_range("no object '" + name + "' in environment DB '" + name_ + "'");
  }
  return *o;
}

Eigen::Isometry3d Environment::worldPose(const std::string& name) const {
  if (name == "world" || name.empty()) return Eigen::Isometry3d::Identity();
  if (const Object* o = findObject(name)) {
    Eigen::Isometry3d T_world_obj = o->T_parent_obj;
    for (const Object* p = o; !p->parent.empty();) {
      p = findObject(p->parent);
      T_world_obj = compose(p->T_parent_obj, T_world_obj);
    }
    return T_world_obj;
  }
  const Object* owner = nullptr;
  if (const Feature* f = findFeature(name, &owner)) {
    return compose(worldPose(owner->name), f->T_obj_feature);
  }
  throw std::out_of_range("no object or feature '" + name + "' in environment DB '" + name_ + "'");
}

Eigen::Isometry3d Environment::relativePose(const std::string& frame_a,
                                            const std::string& frame_b) const {
  return compose(inverse(worldPose(frame_a)), worldPose(frame_b));
}

void Environment::setWorldPose(const std::string& name, const Eigen::Isometry3d& T_world_x) {
  if (name == "world") throw std::invalid_argument("the world frame cannot be moved");
  for (Object& o : objects_) {
    if (o.name == name) {
      o.T_parent_obj = compose(inverse(worldPose(o.parent)), T_world_x);
      return;
    }
    for (Feature& f : o.features) {
      if (f.name == name) {
        const Eigen::Isometry3d before = f.T_obj_feature;
        f.T_obj_feature = compose(inverse(worldPose(o.name)), T_world_x);
        if (f.type == FeatureType::Hole && o.shape.kind == ObjectShape::Kind::Box &&
            o.shape.drill_holes) {
          try {
            (void)makeBoxWithHoles(o.shape.size_m, drilledHoles(o), o.shape.segments);
          } catch (const std::exception& e) {
            f.T_obj_feature = before;
            const auto* pe = dynamic_cast<const ParseError*>(&e);
            throw std::invalid_argument("update of '" + name + "' refused: " +
                                        (pe != nullptr ? pe->message() : std::string(e.what())));
          }
        }
        return;
      }
    }
  }
  throw std::out_of_range("no object or feature '" + name + "' in environment DB '" + name_ + "'");
}

void Environment::setPoseInParent(const std::string& object,
                                  const Eigen::Isometry3d& T_parent_obj) {
  objectOrThrow(object);
  for (Object& o : objects_) {
    if (o.name == object) o.T_parent_obj = T_parent_obj;
  }
}

// ---------------------------------------------------------------------------
// Meshes and tracker models.

Mesh Environment::mesh(const Object& object) const {
  Mesh m;
  const ObjectShape& s = object.shape;
  switch (s.kind) {
    case ObjectShape::Kind::None:
      break;
    case ObjectShape::Kind::Box:
      m = s.drill_holes ? makeBoxWithHoles(s.size_m, drilledHoles(object), s.segments)
                        : makeBox(s.size_m);
      break;
    case ObjectShape::Kind::Cylinder:
      m = makeFrustum(s.radius_m, s.top_radius_m, s.length_m, s.segments);
      break;
    case ObjectShape::Kind::File:
      if (lower(fs::path(s.file).extension().string()) == ".cao") {
        m = toMesh(readCao(s.file));
      } else {
        MeshImportOptions options;
        options.merge = true;
        m = importMeshes(s.file, options).front();
      }
      break;
  }
  m.name = object.name;
  if (object.colour_rgb) m.colour_rgb = object.colour_rgb;
  return m;
}

CaoModel Environment::generateTrackerModel(const Object& object) const {
  CaoModel cao;
  const ObjectShape& s = object.shape;
  switch (s.kind) {
    case ObjectShape::Kind::None:
      break;
    case ObjectShape::Kind::Box:
      cao = caoBox(s.size_m, s.drill_holes ? drilledHoles(object) : std::vector<BoxHole>{});
      break;
    case ObjectShape::Kind::Cylinder:
      cao = caoFrustum(s.radius_m, s.top_radius_m, s.length_m);
      break;
    case ObjectShape::Kind::File:
      cao = lower(fs::path(s.file).extension().string()) == ".cao" ? readCao(s.file)
                                                                   : toCao(mesh(object));
      break;
  }
  cao.name = object.name;
  return cao;
}

CaoModel Environment::trackerModel(const Object& object) const {
  if (!object.tracker_model.empty()) return readCao(object.tracker_model);
  return generateTrackerModel(object);
}

// ---------------------------------------------------------------------------
// Writing.

std::string Environment::toYaml(const std::string& target_file) const {
  YAML::Emitter out;
  out.SetIndent(2);
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kFormat;
  out << YAML::Key << "version" << YAML::Value << kVersion;
  if (!name_.empty()) out << YAML::Key << "name" << YAML::Value << name_;
  if (!description_.empty()) {
    out << YAML::Key << "description" << YAML::Value;
    if (description_.find('\n') != std::string::npos) out << YAML::Literal;
    out << description_;
  }
  out << YAML::Key << "T_world_robot_base" << YAML::Value;
  yaml::emitPose(out, T_world_robot_base_);
  out << YAML::Key << "objects" << YAML::Value << YAML::BeginSeq;
  for (const Object& o : objects_) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << o.name;
    out << YAML::Key << "parent" << YAML::Value << (o.parent.empty() ? "world" : o.parent);
    out << YAML::Key << "pose" << YAML::Value;
    yaml::emitPose(out, o.T_parent_obj);
    const ObjectShape& s = o.shape;
    if (s.kind != ObjectShape::Kind::None) {
      out << YAML::Key << "mesh" << YAML::Value << YAML::Flow << YAML::BeginMap;
      if (s.kind == ObjectShape::Kind::File) {
        out << YAML::Key << "file" << YAML::Value << pathFor(s.file, target_file);
      } else if (s.kind == ObjectShape::Kind::Box) {
        out << YAML::Key << "primitive" << YAML::Value << "box";
        out << YAML::Key << "size_m" << YAML::Value;
        emitVector(out, s.size_m);
        if (s.drill_holes) out << YAML::Key << "drill_holes" << YAML::Value << true;
        out << YAML::Key << "segments" << YAML::Value << s.segments;
      } else {
        out << YAML::Key << "primitive" << YAML::Value << "cylinder";
        out << YAML::Key << "radius_m" << YAML::Value << num(s.radius_m);
        if (s.top_radius_m != s.radius_m) {
          out << YAML::Key << "top_radius_m" << YAML::Value << num(s.top_radius_m);
        }
        out << YAML::Key << "length_m" << YAML::Value << num(s.length_m);
        out << YAML::Key << "segments" << YAML::Value << s.segments;
      }
      out << YAML::EndMap;
    }
    if (!o.tracker_model.empty()) {
      out << YAML::Key << "tracker_model" << YAML::Value << pathFor(o.tracker_model, target_file);
    }
    if (o.colour_rgb) {
      out << YAML::Key << "colour_rgb" << YAML::Value;
      emitVector(out, *o.colour_rgb);
    }
    if (!o.note.empty()) out << YAML::Key << "note" << YAML::Value << o.note;
    if (!o.features.empty()) {
      out << YAML::Key << "features" << YAML::Value << YAML::BeginSeq;
      for (const Feature& f : o.features) {
        out << YAML::BeginMap;
        out << YAML::Key << "name" << YAML::Value << f.name;
        out << YAML::Key << "type" << YAML::Value << toString(f.type);
        if (f.type == FeatureType::Edge) {
          const Eigen::Vector3d from = f.T_obj_feature.translation();
          const Eigen::Vector3d to = f.T_obj_feature * Eigen::Vector3d(f.length_m, 0, 0);
          out << YAML::Key << "from_m" << YAML::Value;
          emitVector(out, from);
          out << YAML::Key << "to_m" << YAML::Value;
          emitVector(out, to);
        } else {
          out << YAML::Key << "pose" << YAML::Value;
          yaml::emitPose(out, f.T_obj_feature);
        }
        if (f.type == FeatureType::Hole) {
          out << YAML::Key << "diameter_m" << YAML::Value << num(f.diameter_m);
          out << YAML::Key << "depth_m" << YAML::Value << num(f.depth_m);
        }
        if (!f.note.empty()) out << YAML::Key << "note" << YAML::Value << f.note;
        out << YAML::EndMap;
      }
      out << YAML::EndSeq;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  std::string text =
      "# Linework Environment DB, written by linework::models::Environment::save.\n"
      "# Lengths in metres, angles in degrees; pose = {xyz, rpy_deg} of the object in its\n"
      "# parent (R = Rz(yaw) Ry(pitch) Rx(roll)). Format: "
      "models/include/linework/models/environment.hpp\n";
  text += out.c_str();
  text += "\n";
  return text;
}

void Environment::save(const std::string& path) const {
  const std::string text = toYaml(path);
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << text;
  out.flush();
  if (!out) throw std::runtime_error(path + ": write failed");
}

// ---------------------------------------------------------------------------
// describe.

namespace {

// Fixed-point text without "-0.0" for values that round to zero.
std::string fixed(double v, int decimals) {
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}

std::string triple(const Eigen::Vector3d& v, int decimals) {
  std::string t = "[";  // (not "[" + ...: GCC 12 warns falsely on that, -Wrestrict)
  t += fixed(v[0], decimals) + ", " + fixed(v[1], decimals) + ", " + fixed(v[2], decimals) + "]";
  return t;
}

std::string mm(const Eigen::Vector3d& v_m) { return triple(1000.0 * v_m, 1) + " mm"; }

std::string mm1(double v_m) { return fixed(1000.0 * v_m, 1); }

std::string rpyDeg(const Eigen::Matrix3d& R) {
  return "rpy " + triple(toRpy(R) * (180.0 / M_PI), 1) + " deg";
}

std::string shapeText(const Environment& env, const Object& o) {
  const ObjectShape& s = o.shape;
  switch (s.kind) {
    case ObjectShape::Kind::None:
      return "no mesh";
    case ObjectShape::Kind::File:
      return "mesh " + s.file;
    case ObjectShape::Kind::Box: {
      std::string t =
          "box " + mm1(s.size_m[0]) + " x " + mm1(s.size_m[1]) + " x " + mm1(s.size_m[2]) + " mm";
      if (s.drill_holes) t += ", " + std::to_string(env.drilledHoles(o).size()) + " holes drilled";
      return t;
    }
    case ObjectShape::Kind::Cylinder:
      if (s.top_radius_m != s.radius_m) {
        return "cone diameter " + mm1(2 * s.radius_m) + " mm to " + mm1(2 * s.top_radius_m) +
               " mm, length " + mm1(s.length_m) + " mm";
      }
      return "cylinder diameter " + mm1(2 * s.radius_m) + " mm, length " + mm1(s.length_m) + " mm";
  }
  return "";
}

void describeObject(const Environment& env, const Object& o, int depth, std::ostringstream& s) {
  const std::string pad(2 * depth, ' ');
  s << pad << o.name << " (parent " << (o.parent.empty() ? "world" : o.parent)
    << "): " << shapeText(env, o);
  if (!o.tracker_model.empty())
    s << "; tracker model " << fs::path(o.tracker_model).filename().string();
  s << "\n";
  const Eigen::Isometry3d T_world_obj = env.worldPose(o.name);
  s << pad << "  world " << mm(T_world_obj.translation()) << ", " << rpyDeg(T_world_obj.linear())
    << "\n";
  for (const Feature& f : o.features) {
    const Eigen::Isometry3d T_world_f = compose(T_world_obj, f.T_obj_feature);
    s << pad << "  " << toString(f.type) << " " << f.name << ": world "
      << mm(T_world_f.translation());
    if (f.type == FeatureType::Hole) {
      s << ", axis " << triple(T_world_f.linear().col(2), 3) << ", diameter " << mm1(f.diameter_m)
        << " mm, depth " << mm1(f.depth_m) << " mm";
    } else if (f.type == FeatureType::Edge) {
      s << " to " << mm(T_world_f * Eigen::Vector3d(f.length_m, 0, 0)) << ", length "
        << mm1(f.length_m) << " mm";
    }
    s << "\n";
  }
  for (const Object& c : env.objects()) {
    if (c.parent == o.name) describeObject(env, c, depth + 1, s);
  }
}

}  // namespace

std::string describe(const Environment& env) {
  std::ostringstream s;
  size_t features = 0;
  for (const Object& o : env.objects()) features += o.features.size();
  s << "Environment DB " << (env.name().empty() ? "(unnamed)" : env.name());
  if (!env.sourceFile().empty()) s << " (" << env.sourceFile() << ")";
  s << ": " << env.objects().size() << " objects, " << features << " features\n";
  s << "Robot base in world " << mm(env.T_world_robot_base().translation()) << ", "
    << rpyDeg(env.T_world_robot_base().linear()) << "\n";
  for (const Object& o : env.objects()) {
    if (o.parent.empty()) describeObject(env, o, 0, s);
  }
  return s.str();
}

}  // namespace linework::models
