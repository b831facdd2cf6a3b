// Perturbation specs: parsing (with file:line:column errors), seeded draws, application
// to the models, and the ground-truth writer. Format and conventions: perturbation.hpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <linework/models/pose.hpp>
#include <linework/sim/perturbation.hpp>

#include "yaml_io.hpp"

namespace linework::sim {

namespace yio = models::yaml;
using models::ParseError;
using models::SourceLocation;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kMm = 1e-3;

// ---------------------------------------------------------------------------
// Random streams (see "Draws" in the header).

std::uint64_t fnv1a64(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Uniform in [0, 1): the top 53 bits of one output.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// ---------------------------------------------------------------------------
// The parsed spec.

struct Scalar {
  enum class Kind { kFixed, kNormal, kUniform };
  Kind kind = Kind::kFixed;
  double value = 0.0;            // kFixed: the amount; kNormal: the mean.
  double sigma = 0.0;            // kNormal.
  double low = 0.0, high = 0.0;  // kUniform.

  double draw(std::uint64_t seed, const std::string& path) const {
    if (kind == Kind::kFixed) return value;
    std::mt19937_64 rng(splitmix64(seed ^ fnv1a64(path)));
    const double u1 = uniform01(rng);
    const double u2 = uniform01(rng);
    if (kind == Kind::kUniform) return low + (high - low) * u1;
    return value + sigma * std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * M_PI * u2);
  }
};

struct Vec3 {
  std::array<Scalar, 3> c;
  Eigen::Vector3d draw(std::uint64_t seed, const std::string& path) const {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = c[i].draw(seed, path + "[" + std::to_string(i) + "]");
    return v;
  }
};

struct PoseItem {
  std::optional<Vec3> xyz_mm;
  std::optional<Vec3> rotvec_deg;
};

struct JointItem {
  std::optional<Vec3> xyz_mm;
  std::optional<Vec3> rotvec_deg;
  std::optional<Scalar> length_scale;
  std::optional<Scalar> encoder_offset_deg;
  std::optional<Scalar> encoder_offset_mm;
  SourceLocation key_at;
  SourceLocation encoder_deg_at;
  SourceLocation encoder_mm_at;
};

const std::vector<std::string> kIntrinsicKeys = {"fx_px", "fy_px", "cx_px", "cy_px", "k1",
                                                 "k2",    "p1",    "p2",    "k3"};

struct IntrinsicsItem {
  std::array<std::optional<Scalar>, 9> values;  // in kIntrinsicKeys order
};

struct NamedPose {
  std::string name;
  PoseItem pose;
  SourceLocation key_at;
};

}  // namespace

struct PerturbationSpec::Impl {
  std::string file;
  std::optional<JointItem> all_arm_joints;
  std::vector<std::pair<std::string, JointItem>> joints;  // in file order
  std::optional<PoseItem> mount;
  SourceLocation mount_at;
  PoseItem T_left_right;
  IntrinsicsItem left, right;
  std::vector<NamedPose> environment;  // in file order
  double image_noise_sigma_dn = 0.0;
  int latency_frames = 0;
  std::optional<Vec3> ft_bias_force_N, ft_bias_torque_Nm;
  double ft_noise_sigma_force_N = 0.0, ft_noise_sigma_torque_Nm = 0.0;
};

namespace {

using Impl = PerturbationSpec::Impl;

// ---------------------------------------------------------------------------
// Parsing.

const char* kDistributionForms = "{sigma: s}, {mean: m, sigma: s} or {uniform: [a, b]}";

Scalar parseScalar(const yio::Document& doc, const YAML::Node& node, const std::string& what) {
  Scalar s;
  if (node.IsScalar()) {
    s.value = yio::asDouble(doc, node, what);
    return s;
  }
  if (!node.IsMap()) {
    yio::fail(doc, node, what + " must be a number or a distribution (" + kDistributionForms + ")");
  }
  yio::rejectUnknownKeys(doc, node, {"sigma", "mean", "uniform"}, what);
  if (node["uniform"]) {
    if (node["sigma"] || node["mean"]) {
      yio::fail(doc, node,
                what + " mixes uniform with sigma/mean; give one of " + kDistributionForms);
    }
    const YAML::Node bounds = node["uniform"];
    const auto v = yio::asDoubles(doc, bounds, 2, what + ".uniform");
    if (v[0] > v[1]) {
      yio::fail(doc, bounds,
                what + ".uniform must be [low, high] with low <= high, got [" + bounds[0].Scalar() +
                    ", " + bounds[1].Scalar() + "]");
    }
    s.kind = Scalar::Kind::kUniform;
    s.low = v[0];
    s.high = v[1];
    return s;
  }
  if (!node["sigma"]) {
    yio::fail(doc, node, what + " is not a distribution: give " + std::string(kDistributionForms));
  }
  s.kind = Scalar::Kind::kNormal;
  s.sigma = yio::asDouble(doc, node["sigma"], what + ".sigma");
  if (s.sigma < 0) {
    yio::fail(doc, node["sigma"], what + ".sigma must be >= 0, got " + node["sigma"].Scalar());
  }
  if (node["mean"]) s.value = yio::asDouble(doc, node["mean"], what + ".mean");
  return s;
}

Vec3 parseVec3(const yio::Document& doc, const YAML::Node& node, const std::string& what) {
  Vec3 v;
  if (node.IsSequence()) {
    if (node.size() != 3) {
      yio::fail(doc, node,
                what + " must be a list of 3 numbers or distributions, got " +
                    std::to_string(node.size()) + " entries");
    }
    for (size_t i = 0; i < 3; ++i) {
      v.c[i] = parseScalar(doc, node[i], what + "[" + std::to_string(i) + "]");
    }
    return v;
  }
  if (node.IsMap()) {
    const Scalar s = parseScalar(doc, node, what);
    v.c = {s, s, s};
    return v;
  }
  yio::fail(doc, node,
            what +
                " must be a list of 3 numbers or distributions, or one distribution for "
                "all three (" +
                kDistributionForms + ")");
}

// A section that may be absent or written empty ("robot:" with nothing below).
bool present(const YAML::Node& node) { return node.IsDefined() && !node.IsNull(); }

// Where the key `key` of `map` is written (errors about an entry point at its key).
SourceLocation keyAt(const yio::Document& doc, const YAML::Node& map, const std::string& key) {
  for (const auto& kv : map) {
    if (kv.first.IsScalar() && kv.first.Scalar() == key) return yio::where(doc, kv.first);
  }
  return yio::where(doc, map);
}

PoseItem parsePose(const yio::Document& doc, const YAML::Node& node, const std::string& what) {
  PoseItem p;
  if (!present(node)) return p;
  yio::rejectUnknownKeys(doc, node, {"xyz_mm", "rotvec_deg"}, what);
  if (present(node["xyz_mm"])) p.xyz_mm = parseVec3(doc, node["xyz_mm"], what + ".xyz_mm");
  if (present(node["rotvec_deg"])) {
    p.rotvec_deg = parseVec3(doc, node["rotvec_deg"], what + ".rotvec_deg");
  }
  return p;
}

JointItem parseJoint(const yio::Document& doc, const YAML::Node& key, const YAML::Node& node,
                     const std::string& what) {
  JointItem j;
  j.key_at = yio::where(doc, key);
  if (!present(node)) return j;
  yio::rejectUnknownKeys(
      doc, node, {"origin", "length_scale", "encoder_offset_deg", "encoder_offset_mm"}, what);
  const PoseItem origin = parsePose(doc, node["origin"], what + ".origin");
  j.xyz_mm = origin.xyz_mm;
  j.rotvec_deg = origin.rotvec_deg;
  if (present(node["length_scale"])) {
    j.length_scale = parseScalar(doc, node["length_scale"], what + ".length_scale");
  }
  if (present(node["encoder_offset_deg"])) {
    j.encoder_offset_deg =
        parseScalar(doc, node["encoder_offset_deg"], what + ".encoder_offset_deg");
    j.encoder_deg_at = keyAt(doc, node, "encoder_offset_deg");
  }
  if (present(node["encoder_offset_mm"])) {
    j.encoder_offset_mm = parseScalar(doc, node["encoder_offset_mm"], what + ".encoder_offset_mm");
    j.encoder_mm_at = keyAt(doc, node, "encoder_offset_mm");
  }
  return j;
}

IntrinsicsItem parseIntrinsics(const yio::Document& doc, const YAML::Node& node,
                               const std::string& what) {
  IntrinsicsItem item;
  if (!present(node)) return item;
  yio::rejectUnknownKeys(doc, node, kIntrinsicKeys, what);
  for (size_t i = 0; i < kIntrinsicKeys.size(); ++i) {
    const YAML::Node v = node[kIntrinsicKeys[i]];
    if (present(v)) item.values[i] = parseScalar(doc, v, what + "." + kIntrinsicKeys[i]);
  }
  return item;
}

double nonNegative(const yio::Document& doc, const YAML::Node& node, const std::string& what) {
  const double v = yio::asDouble(doc, node, what);
  if (v < 0) yio::fail(doc, node, what + " must be >= 0, got " + node.Scalar());
  return v;
}

std::unique_ptr<Impl> parseDocument(const yio::Document& doc) {
  auto impl = std::make_unique<Impl>();
  impl->file = doc.file;
  const YAML::Node& root = doc.root;
  if (!root.IsMap()) {
    yio::fail(doc, root,
              "a perturbation spec must be a map starting with 'format: linework-perturbation'");
  }
  yio::rejectUnknownKeys(doc, root,
                         {"format", "version", "description", "robot", "camera", "environment",
                          "sensors", "drawn_from"},
                         "the perturbation spec");
  const std::string format =
      yio::asString(doc, yio::require(doc, root, "format", "the perturbation spec"), "format");
  if (format != "linework-perturbation") {
    yio::fail(doc, root["format"], "format must be 'linework-perturbation', got '" + format + "'");
  }
  const int version =
      yio::asInt(doc, yio::require(doc, root, "version", "the perturbation spec"), "version");
  if (version != 1) {
    yio::fail(doc, root["version"],
              "unsupported version " + std::to_string(version) + " (this build reads 1)");
  }
  if (present(root["description"])) yio::asString(doc, root["description"], "description");
  if (present(root["drawn_from"])) {
    const YAML::Node d = root["drawn_from"];
    yio::rejectUnknownKeys(doc, d, {"spec", "seed"}, "drawn_from");
    if (present(d["spec"])) yio::asString(doc, d["spec"], "drawn_from.spec");
    if (present(d["seed"])) yio::asString(doc, d["seed"], "drawn_from.seed");
  }

  const YAML::Node robot = root["robot"];
  if (present(robot)) {
    yio::rejectUnknownKeys(doc, robot, {"joints"}, "robot");
    const YAML::Node joints = robot["joints"];
    if (present(joints)) {
      if (!joints.IsMap()) yio::fail(doc, joints, "robot.joints must be a map of joint names");
      for (const auto& kv : joints) {
        const std::string name = yio::asString(doc, kv.first, "a joint name");
        JointItem item = parseJoint(doc, kv.first, kv.second, "robot.joints." + name);
        if (name == "all_arm_joints") {
          impl->all_arm_joints = std::move(item);
        } else {
          impl->joints.emplace_back(name, std::move(item));
        }
      }
    }
  }

  const YAML::Node camera = root["camera"];
  if (present(camera)) {
    yio::rejectUnknownKeys(doc, camera, {"mount", "T_left_right", "left", "right"}, "camera");
    if (camera["mount"].IsDefined()) {
      impl->mount = parsePose(doc, camera["mount"], "camera.mount");
      impl->mount_at = keyAt(doc, camera, "mount");
    }
    impl->T_left_right = parsePose(doc, camera["T_left_right"], "camera.T_left_right");
    impl->left = parseIntrinsics(doc, camera["left"], "camera.left");
    impl->right = parseIntrinsics(doc, camera["right"], "camera.right");
  }

  const YAML::Node environment = root["environment"];
  if (present(environment)) {
    if (!environment.IsMap()) {
      yio::fail(doc, environment, "environment must be a map of object and feature names");
    }
    for (const auto& kv : environment) {
      NamedPose np;
      np.name = yio::asString(doc, kv.first, "an object or feature name");
      np.pose = parsePose(doc, kv.second, "environment." + np.name);
      np.key_at = yio::where(doc, kv.first);
      impl->environment.push_back(std::move(np));
    }
  }

  const YAML::Node sensors = root["sensors"];
  if (present(sensors)) {
    yio::rejectUnknownKeys(
        doc, sensors,
        {"image_noise_sigma_dn", "latency_frames", "ft_bias_force_N", "ft_bias_torque_Nm",
         "ft_noise_sigma_force_N", "ft_noise_sigma_torque_Nm"},
        "sensors");
    if (present(sensors["image_noise_sigma_dn"])) {
      impl->image_noise_sigma_dn =
          nonNegative(doc, sensors["image_noise_sigma_dn"], "sensors.image_noise_sigma_dn");
    }
    if (present(sensors["latency_frames"])) {
      impl->latency_frames = yio::asInt(doc, sensors["latency_frames"], "sensors.latency_frames");
      if (impl->latency_frames < 0) {
        yio::fail(doc, sensors["latency_frames"],
                  "sensors.latency_frames must be >= 0, got " + sensors["latency_frames"].Scalar());
      }
    }
    if (present(sensors["ft_bias_force_N"])) {
      impl->ft_bias_force_N = parseVec3(doc, sensors["ft_bias_force_N"], "sensors.ft_bias_force_N");
    }
    if (present(sensors["ft_bias_torque_Nm"])) {
      impl->ft_bias_torque_Nm =
          parseVec3(doc, sensors["ft_bias_torque_Nm"], "sensors.ft_bias_torque_Nm");
    }
    if (present(sensors["ft_noise_sigma_force_N"])) {
      impl->ft_noise_sigma_force_N =
          nonNegative(doc, sensors["ft_noise_sigma_force_N"], "sensors.ft_noise_sigma_force_N");
    }
    if (present(sensors["ft_noise_sigma_torque_Nm"])) {
      impl->ft_noise_sigma_torque_Nm =
          nonNegative(doc, sensors["ft_noise_sigma_torque_Nm"], "sensors.ft_noise_sigma_torque_Nm");
    }
  }
  return impl;
}

// ---------------------------------------------------------------------------
// Drawing.

// Levenshtein distance, for "did you mean" hints.
size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string didYouMean(const std::string& name, const std::vector<std::string>& candidates) {
  size_t best = 4;  // only close names are worth suggesting
  std::string hint;
  for (const auto& c : candidates) {
    const size_t d = editDistance(name, c);
    if (d < best) {
      best = d;
      hint = c;
    }
  }
  return hint.empty() ? "" : " (did you mean '" + hint + "'?)";
}

PoseError drawPose(const std::optional<Vec3>& xyz_mm, const std::optional<Vec3>& rotvec_deg,
                   std::uint64_t seed, const std::string& path) {
  PoseError e;
  if (xyz_mm) e.xyz_m = xyz_mm->draw(seed, path + ".xyz_mm") * kMm;
  if (rotvec_deg) e.rotvec_rad = rotvec_deg->draw(seed, path + ".rotvec_deg") * kDeg;
  return e;
}

// Key-by-key merge: the explicit entry's keys replace the group's.
JointItem merged(const JointItem& group, const JointItem& own) {
  JointItem m = group;
  if (own.xyz_mm) m.xyz_mm = own.xyz_mm;
  if (own.rotvec_deg) m.rotvec_deg = own.rotvec_deg;
  if (own.length_scale) m.length_scale = own.length_scale;
  if (own.encoder_offset_deg) m.encoder_offset_deg = own.encoder_offset_deg;
  if (own.encoder_offset_mm) m.encoder_offset_mm = own.encoder_offset_mm;
  m.key_at = own.key_at;
  m.encoder_deg_at = own.encoder_deg_at;
  m.encoder_mm_at = own.encoder_mm_at;
  return m;
}

JointError drawJoint(const JointItem& item, const models::JointSpec& joint, bool from_group,
                     std::uint64_t seed) {
  const std::string path = "robot.joints." + joint.name;
  JointError e;
  e.joint_type = joint.type;
  e.defined_at = item.key_at;
  e.origin = drawPose(item.xyz_mm, item.rotvec_deg, seed, path + ".origin");
  if (item.length_scale) e.length_scale = item.length_scale->draw(seed, path + ".length_scale");
  const bool revolute = joint.type == models::JointType::revolute;
  const bool prismatic = joint.type == models::JointType::prismatic;
  if (!from_group) {
    // An explicit entry must use the key of its joint's kind.
    if (item.encoder_offset_deg && !revolute) {
      throw ParseError(item.encoder_deg_at,
                       "joint '" + joint.name + "' is " +
                           std::string(models::toString(joint.type)) +
                           (prismatic ? ": give encoder_offset_mm, not encoder_offset_deg"
                                      : ": it has no encoder offset"));
    }
    if (item.encoder_offset_mm && !prismatic) {
      throw ParseError(item.encoder_mm_at,
                       "joint '" + joint.name + "' is " +
                           std::string(models::toString(joint.type)) +
                           (revolute ? ": give encoder_offset_deg, not encoder_offset_mm"
                                     : ": it has no encoder offset"));
    }
  }
  if (revolute && item.encoder_offset_deg) {
    e.encoder_offset = item.encoder_offset_deg->draw(seed, path + ".encoder_offset_deg") * kDeg;
  }
  if (prismatic && item.encoder_offset_mm) {
    e.encoder_offset = item.encoder_offset_mm->draw(seed, path + ".encoder_offset_mm") * kMm;
  }
  return e;
}

double drawIntrinsic(const IntrinsicsItem& item, size_t i, std::uint64_t seed,
                     const std::string& path) {
  return item.values[i] ? item.values[i]->draw(seed, path + "." + kIntrinsicKeys[i]) : 0.0;
}

IntrinsicsError drawIntrinsics(const IntrinsicsItem& item, std::uint64_t seed,
                               const std::string& path) {
  IntrinsicsError e;
  e.fx_px = drawIntrinsic(item, 0, seed, path);
  e.fy_px = drawIntrinsic(item, 1, seed, path);
  e.cx_px = drawIntrinsic(item, 2, seed, path);
  e.cy_px = drawIntrinsic(item, 3, seed, path);
  e.distortion.k1 = drawIntrinsic(item, 4, seed, path);
  e.distortion.k2 = drawIntrinsic(item, 5, seed, path);
  e.distortion.p1 = drawIntrinsic(item, 6, seed, path);
  e.distortion.p2 = drawIntrinsic(item, 7, seed, path);
  e.distortion.k3 = drawIntrinsic(item, 8, seed, path);
  return e;
}

models::JointSpec* findJoint(models::RobotModel& robot, const std::string& name) {
  for (auto* list : {&robot.platform.joints, &robot.arm.joints, &robot.tool.joints}) {
    for (auto& j : *list) {
      if (j.name == name) return &j;
    }
  }
  return nullptr;
}

std::vector<std::string> jointNames(const models::RobotModel& robot) {
  std::vector<std::string> names;
  for (const auto* j : robot.allJoints()) names.push_back(j->name);
  return names;
}

std::vector<std::string> frameNames(const models::Environment& env) {
  std::vector<std::string> names;
  for (const auto& o : env.objects()) {
    names.push_back(o.name);
    for (const auto& f : o.features) names.push_back(f.name);
  }
  return names;
}

// ---------------------------------------------------------------------------
// Text output.

std::string num(double v) {
  if (v == 0.0) return "0";  // also turns -0 into 0
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Appending (rather than "literal" + std::string) also avoids GCC 12's false -Wrestrict.
std::string vec(const Eigen::Vector3d& v, double scale) {
  std::string s = "[";
  s += num(v[0] * scale);
  s += ", ";
  s += num(v[1] * scale);
  s += ", ";
  s += num(v[2] * scale);
  s += "]";
  return s;
}

std::string poseYaml(const PoseError& e) {
  return "{xyz_mm: " + vec(e.xyz_m, 1.0 / kMm) + ", rotvec_deg: " + vec(e.rotvec_rad, 1.0 / kDeg) +
         "}";
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v == 0.0 ? 0.0 : v);
  return buf;
}

std::string vecText(const Eigen::Vector3d& v, double scale, int decimals) {
  std::string s = "(";
  s += fixed(v[0] * scale, decimals);
  s += ", ";
  s += fixed(v[1] * scale, decimals);
  s += ", ";
  s += fixed(v[2] * scale, decimals);
  s += ")";
  return s;
}

std::string poseText(const PoseError& e) {
  return "xyz " + vecText(e.xyz_m, 1.0 / kMm, 3) + " mm, rotvec " +
         vecText(e.rotvec_rad, 1.0 / kDeg, 4) + " deg (" + fixed(e.xyz_m.norm() / kMm, 3) +
         " mm, " + fixed(e.rotvec_rad.norm() / kDeg, 4) + " deg)";
}

std::string intrinsicsYaml(const IntrinsicsError& e) {
  return "{fx_px: " + num(e.fx_px) + ", fy_px: " + num(e.fy_px) + ", cx_px: " + num(e.cx_px) +
         ", cy_px: " + num(e.cy_px) + ", k1: " + num(e.distortion.k1) +
         ", k2: " + num(e.distortion.k2) + ", p1: " + num(e.distortion.p1) +
         ", p2: " + num(e.distortion.p2) + ", k3: " + num(e.distortion.k3) + "}";
}

std::string intrinsicsText(const IntrinsicsError& e) {
  std::string s = "fx " + fixed(e.fx_px, 3) + ", fy " + fixed(e.fy_px, 3) + ", cx " +
                  fixed(e.cx_px, 3) + ", cy " + fixed(e.cy_px, 3) + " px";
  if (!e.distortion.isZero()) {
    s += "; k1 " + num(e.distortion.k1) + ", k2 " + num(e.distortion.k2) + ", p1 " +
         num(e.distortion.p1) + ", p2 " + num(e.distortion.p2) + ", k3 " + num(e.distortion.k3);
  }
  return s;
}

// YAML double-quoted scalar.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

// ---------------------------------------------------------------------------
// Public API.

Eigen::Isometry3d PoseError::T_nominal_true() const {
  return models::fromRotationVector(xyz_m, rotvec_rad);
}

bool Perturbation::isZero() const {
  for (const auto& [name, e] : joints) {
    if (!e.isZero()) return false;
  }
  for (const auto& [name, e] : environment) {
    if (!e.error.isZero()) return false;
  }
  return camera.isZero() && sensors.isZero();
}

PerturbationSpec::PerturbationSpec(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PerturbationSpec::~PerturbationSpec() = default;
PerturbationSpec::PerturbationSpec(const PerturbationSpec& other)
    : impl_(std::make_unique<Impl>(*other.impl_)) {}
PerturbationSpec& PerturbationSpec::operator=(const PerturbationSpec& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
PerturbationSpec::PerturbationSpec(PerturbationSpec&&) noexcept = default;
PerturbationSpec& PerturbationSpec::operator=(PerturbationSpec&&) noexcept = default;

const std::string& PerturbationSpec::file() const { return impl_->file; }

PerturbationSpec PerturbationSpec::load(const std::string& path) {
  return PerturbationSpec(parseDocument(yio::load(path)));
}

PerturbationSpec PerturbationSpec::parse(const std::string& yaml_text, const std::string& name) {
  return PerturbationSpec(parseDocument(yio::parse(yaml_text, name)));
}

Perturbation drawPerturbation(const PerturbationSpec& spec, std::uint64_t seed,
                              const models::RobotModel& robot,
                              const models::Environment& environment) {
  const Impl& s = spec.impl();
  Perturbation p;
  p.spec_file = s.file;
  p.seed = seed;

  // Joints: the named ones (checked), then the arm joints the group covers.
  std::map<std::string, const JointItem*> named;
  for (const auto& [name, item] : s.joints) {
    const models::JointSpec* joint = robot.findJoint(name);
    if (!joint) {
      throw ParseError(item.key_at, "unknown joint '" + name + "' in robot.joints of robot '" +
                                        robot.name + "'" + didYouMean(name, jointNames(robot)));
    }
    named[name] = &item;
  }
  if (s.all_arm_joints) {
    for (const auto& name : robot.armJointNames()) {
      const models::JointSpec& joint = *robot.findJoint(name);
      const auto it = named.find(name);
      if (it != named.end()) {
        p.joints[name] = drawJoint(merged(*s.all_arm_joints, *it->second), joint, false, seed);
      } else {
        p.joints[name] = drawJoint(*s.all_arm_joints, joint, true, seed);
      }
    }
  }
  for (const auto& [name, item] : named) {
    if (p.joints.count(name)) continue;  // drawn with the group above
    p.joints[name] = drawJoint(*item, *robot.findJoint(name), false, seed);
  }

  // Camera.
  if (s.mount) {
    if (!robot.stereo) {
      throw ParseError(s.mount_at, "camera.mount is given but robot '" + robot.name +
                                       "' has no stereo mount (sensors.stereo)");
    }
    p.camera.mount = drawPose(s.mount->xyz_mm, s.mount->rotvec_deg, seed, "camera.mount");
    p.camera.mount_defined_at = s.mount_at;
  }
  p.camera.T_left_right =
      drawPose(s.T_left_right.xyz_mm, s.T_left_right.rotvec_deg, seed, "camera.T_left_right");
  p.camera.left = drawIntrinsics(s.left, seed, "camera.left");
  p.camera.right = drawIntrinsics(s.right, seed, "camera.right");

  // Environment.
  for (const auto& np : s.environment) {
    if (!environment.findObject(np.name) && !environment.findFeature(np.name)) {
      throw ParseError(np.key_at, "unknown object or feature '" + np.name +
                                      "' in environment of '" + environment.name() + "'" +
                                      didYouMean(np.name, frameNames(environment)));
    }
    FrameError fe;
    fe.error = drawPose(np.pose.xyz_mm, np.pose.rotvec_deg, seed, "environment." + np.name);
    fe.defined_at = np.key_at;
    p.environment[np.name] = fe;
  }

  // Sensors.
  p.sensors.image_noise_sigma_dn = s.image_noise_sigma_dn;
  p.sensors.latency_frames = s.latency_frames;
  if (s.ft_bias_force_N) {
    p.sensors.ft_bias_force_N = s.ft_bias_force_N->draw(seed, "sensors.ft_bias_force_N");
  }
  if (s.ft_bias_torque_Nm) {
    p.sensors.ft_bias_torque_Nm = s.ft_bias_torque_Nm->draw(seed, "sensors.ft_bias_torque_Nm");
  }
  p.sensors.ft_noise_sigma_force_N = s.ft_noise_sigma_force_N;
  p.sensors.ft_noise_sigma_torque_Nm = s.ft_noise_sigma_torque_Nm;
  return p;
}

Perturbation loadPerturbation(const std::string& path, std::uint64_t seed,
                              const models::RobotModel& robot,
                              const models::Environment& environment) {
  return drawPerturbation(PerturbationSpec::load(path), seed, robot, environment);
}

models::RobotModel perturbRobot(const models::RobotModel& nominal, const Perturbation& p) {
  models::RobotModel robot = nominal;
  for (const auto& [name, e] : p.joints) {
    models::JointSpec* joint = findJoint(robot, name);
    if (!joint) {
      throw ParseError(e.defined_at, "unknown joint '" + name + "' for robot '" + robot.name + "'" +
                                         didYouMean(name, jointNames(robot)));
    }
    if (e.isZero()) continue;
    if (e.encoder_offset != 0.0 && !joint->movable()) {
      throw ParseError(e.defined_at, "joint '" + name + "' is fixed: it has no encoder offset");
    }
    Eigen::Isometry3d T = joint->T_parent_joint;
    T.translation() *= 1.0 + e.length_scale;
    if (!e.origin.isZero()) T = T * e.origin.T_nominal_true();
    if (e.encoder_offset != 0.0) {
      Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
      if (joint->type == models::JointType::revolute) {
        offset.linear() = Eigen::AngleAxisd(e.encoder_offset, joint->axis).toRotationMatrix();
      } else {
        offset.translation() = joint->axis * e.encoder_offset;
      }
      T = T * offset;
    }
    joint->T_parent_joint = T;
  }
  if (!p.camera.mount.isZero()) {
    if (!robot.stereo) {
      throw ParseError(p.camera.mount_defined_at, "camera.mount is given but robot '" + robot.name +
                                                      "' has no stereo mount (sensors.stereo)");
    }
    robot.stereo->T_link_left = robot.stereo->T_link_left * p.camera.mount.T_nominal_true();
  }
  models::validate(robot);
  return robot;
}

models::Environment perturbEnvironment(const models::Environment& nominal, const Perturbation& p) {
  models::Environment env = nominal;
  // Objects first: their features and children follow them.
  for (const auto& [name, e] : p.environment) {
    const models::Object* object = env.findObject(name);
    if (!object) {
      if (!env.findFeature(name)) {
        throw ParseError(e.defined_at, "unknown object or feature '" + name +
                                           "' in environment of '" + env.name() + "'" +
                                           didYouMean(name, frameNames(env)));
      }
      continue;
    }
    if (e.error.isZero()) continue;
    env.setPoseInParent(name, object->T_parent_obj * e.error.T_nominal_true());
  }
  for (const auto& [name, e] : p.environment) {
    const models::Object* owner = nullptr;
    const models::Feature* feature = env.findFeature(name, &owner);
    if (!feature || e.error.isZero()) continue;
    const Eigen::Isometry3d T_world_feature =
        env.worldPose(owner->name) * feature->T_obj_feature * e.error.T_nominal_true();
    try {
      env.setWorldPose(name, T_world_feature);
    } catch (const std::invalid_argument& ex) {
      throw ParseError(e.defined_at, "cannot move '" + name + "': " + ex.what());
    }
  }
  return env;
}

models::StereoRig perturbRig(const models::StereoRig& nominal, const Perturbation& p) {
  auto perturbCamera = [](const models::PinholeCamera& c, const IntrinsicsError& e,
                          const char* which) {
    if (e.isZero()) return c;
    models::Distortion d = c.distortion();
    d.k1 += e.distortion.k1;
    d.k2 += e.distortion.k2;
    d.p1 += e.distortion.p1;
    d.p2 += e.distortion.p2;
    d.k3 += e.distortion.k3;
    try {
      return models::PinholeCamera(c.width(), c.height(), c.fx() + e.fx_px, c.fy() + e.fy_px,
                                   c.cx() + e.cx_px, c.cy() + e.cy_px, d);
    } catch (const std::invalid_argument& ex) {
      throw std::invalid_argument(std::string("perturbRig: the true ") + which +
                                  " camera is not valid: " + ex.what());
    }
  };
  models::StereoRig rig{perturbCamera(nominal.left, p.camera.left, "left"),
                        perturbCamera(nominal.right, p.camera.right, "right"),
                        nominal.T_left_right};
  if (!p.camera.T_left_right.isZero()) {
    rig.T_left_right = nominal.T_left_right * p.camera.T_left_right.T_nominal_true();
  }
  return rig;
}

WorldOptions worldOptions(const Perturbation& p, WorldOptions base) {
  base.ft_bias << p.sensors.ft_bias_force_N, p.sensors.ft_bias_torque_Nm;
  base.ft_noise_force_N = p.sensors.ft_noise_sigma_force_N;
  base.ft_noise_torque_Nm = p.sensors.ft_noise_sigma_torque_Nm;
  return base;
}

SimStereoCameraSetup simCameraSetup(const models::StereoRig& nominal, const Perturbation& p,
                                    const std::string& left_frame) {
  SimStereoCameraSetup setup{nominal, perturbRig(nominal, p), left_frame,
                             Eigen::Isometry3d::Identity()};
  return setup;
}

SimStereoCameraOptions simCameraOptions(const Perturbation& p, SimStereoCameraOptions base) {
  base.pixel_noise_sigma = p.sensors.image_noise_sigma_dn;
  base.latency_frames = p.sensors.latency_frames;
  return base;
}

std::string describe(const Perturbation& p) {
  std::ostringstream out;
  out << "Perturbation";
  if (!p.spec_file.empty()) out << " from " << p.spec_file;
  out << ", seed " << p.seed << (p.isZero() ? ": none (the truth is the nominal model)" : "")
      << "\n";
  bool any = false;
  for (const auto& [name, e] : p.joints) {
    if (e.isZero()) continue;
    if (!any) out << "Joints:\n";
    any = true;
    out << "  " << name << ":";
    if (!e.origin.isZero()) out << " origin " << poseText(e.origin) << ";";
    if (e.length_scale != 0.0) out << " length scale " << fixed(e.length_scale * 1e6, 1) << " ppm;";
    if (e.encoder_offset != 0.0) {
      if (e.joint_type == models::JointType::prismatic) {
        out << " encoder offset " << fixed(e.encoder_offset / kMm, 4) << " mm;";
      } else {
        out << " encoder offset " << fixed(e.encoder_offset / kDeg, 4) << " deg;";
      }
    }
    out << "\n";
  }
  if (!p.camera.isZero()) {
    out << "Camera:\n";
    if (!p.camera.mount.isZero())
      out << "  mount (true left in nominal left): " << poseText(p.camera.mount) << "\n";
    if (!p.camera.T_left_right.isZero()) {
      out << "  T_left_right (true right in nominal right): " << poseText(p.camera.T_left_right)
          << "\n";
    }
    if (!p.camera.left.isZero())
      out << "  left intrinsics (true - nominal): " << intrinsicsText(p.camera.left) << "\n";
    if (!p.camera.right.isZero()) {
      out << "  right intrinsics (true - nominal): " << intrinsicsText(p.camera.right) << "\n";
    }
  }
  any = false;
  for (const auto& [name, e] : p.environment) {
    if (e.error.isZero()) continue;
    if (!any) out << "Environment (true in nominal, own axes):\n";
    any = true;
    out << "  " << name << ": " << poseText(e.error) << "\n";
  }
  const SensorError& s = p.sensors;
  if (!s.isZero()) {
    out << "Sensors:\n";
    if (s.image_noise_sigma_dn != 0)
      out << "  image noise sigma " << num(s.image_noise_sigma_dn) << " DN\n";
    if (s.latency_frames != 0) out << "  latency " << s.latency_frames << " frame(s)\n";
    if (!s.ft_bias_force_N.isZero(0.0) || !s.ft_bias_torque_Nm.isZero(0.0)) {
      out << "  F/T bias force " << vecText(s.ft_bias_force_N, 1.0, 4) << " N, torque "
          << vecText(s.ft_bias_torque_Nm, 1.0, 5) << " N m\n";
    }
    if (s.ft_noise_sigma_force_N != 0 || s.ft_noise_sigma_torque_Nm != 0) {
      out << "  F/T noise sigma " << num(s.ft_noise_sigma_force_N) << " N, "
          << num(s.ft_noise_sigma_torque_Nm) << " N m per axis\n";
    }
  }
  return out.str();
}

std::string toYaml(const Perturbation& p) {
  std::ostringstream out;
  out << "# Linework perturbation: the drawn truth of a simulation run (ground truth), as fixed\n"
         "# amounts. Format: sim/include/linework/sim/perturbation.hpp. Loading this file with\n"
         "# any seed gives the same truth back.\n";
  out << "format: linework-perturbation\nversion: 1\n";
  out << "drawn_from: {spec: " << quoted(p.spec_file)
      << ", seed: " << quoted(std::to_string(p.seed)) << "}\n";
  if (!p.joints.empty()) {
    out << "robot:\n  joints:\n";
    for (const auto& [name, e] : p.joints) {
      out << "    " << name << ":\n";
      out << "      origin: " << poseYaml(e.origin) << "\n";
      out << "      length_scale: " << num(e.length_scale) << "\n";
      if (e.joint_type == models::JointType::revolute) {
        out << "      encoder_offset_deg: " << num(e.encoder_offset / kDeg) << "\n";
      } else if (e.joint_type == models::JointType::prismatic) {
        out << "      encoder_offset_mm: " << num(e.encoder_offset / kMm) << "\n";
      }
    }
  }
  out << "camera:\n";
  if (p.camera.mount_defined_at.line > 0 || !p.camera.mount.isZero()) {
    out << "  mount: " << poseYaml(p.camera.mount) << "\n";
  }
  out << "  T_left_right: " << poseYaml(p.camera.T_left_right) << "\n";
  out << "  left: " << intrinsicsYaml(p.camera.left) << "\n";
  out << "  right: " << intrinsicsYaml(p.camera.right) << "\n";
  if (!p.environment.empty()) {
    out << "environment:\n";
    for (const auto& [name, e] : p.environment) {
      out << "  " << name << ": " << poseYaml(e.error) << "\n";
    }
  }
  const SensorError& s = p.sensors;
  out << "sensors:\n";
  out << "  image_noise_sigma_dn: " << num(s.image_noise_sigma_dn) << "\n";
  out << "  latency_frames: " << s.latency_frames << "\n";
  out << "  ft_bias_force_N: " << vec(s.ft_bias_force_N, 1.0) << "\n";
  out << "  ft_bias_torque_Nm: " << vec(s.ft_bias_torque_Nm, 1.0) << "\n";
  out << "  ft_noise_sigma_force_N: " << num(s.ft_noise_sigma_force_N) << "\n";
  out << "  ft_noise_sigma_torque_Nm: " << num(s.ft_noise_sigma_torque_Nm) << "\n";
  return out.str();
}

void writePerturbation(const std::string& path, const Perturbation& p) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error("cannot write perturbation file '" + path + "'");
  file << toYaml(p);
  if (!file) throw std::runtime_error("error while writing perturbation file '" + path + "'");
}

}  // namespace linework::sim
