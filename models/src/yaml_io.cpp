#include "yaml_io.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <linework/models/pose.hpp>

namespace linework::models::yaml {

Document parse(const std::string& text, const std::string& name) {
  try {
    return {name, YAML::Load(text)};
  } catch (const YAML::Exception& e) {
    throw ParseError({name, e.mark.line + 1, e.mark.column + 1}, "YAML syntax: " + e.msg);
  }
}

Document load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError({path, 0, 0}, "cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

SourceLocation where(const Document& doc, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.is_null()) return {doc.file, 0, 0};
  return {doc.file, m.line + 1, m.column + 1};
}

void fail(const Document& doc, const YAML::Node& node, const std::string& message) {
  throw ParseError(where(doc, node), message);
}

YAML::Node require(const Document& doc, const YAML::Node& map, const std::string& key,
                   const std::string& what) {
  if (!map.IsMap()) fail(doc, map, what + " must be a map");
  YAML::Node n = map[key];
  if (!n.IsDefined() || n.IsNull()) fail(doc, map, "missing key '" + key + "' in " + what);
  return n;
}

void rejectUnknownKeys(const Document& doc, const YAML::Node& map,
                       const std::vector<std::string>& known, const std::string& what) {
  if (!map.IsMap()) fail(doc, map, what + " must be a map");
  for (const auto& kv : map) {
    if (!kv.first.IsScalar() || kv.first.Scalar().empty()) {
      fail(doc, kv.first, "empty or non-text key in " + what);
    }
    const std::string key = kv.first.Scalar();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      fail(doc, kv.first,
           "unknown key '" + key + "' in " + what + " (expected one of: " + list + ")");
    }
  }
}

double asDouble(const Document& doc, const YAML::Node& node, const std::string& what) {
  if (!node.IsScalar()) fail(doc, node, what + " must be a number");
  const std::string s = node.Scalar();
  double v = 0;
  try {
    size_t used = 0;
    v = std::stod(s, &used);
    if (used != s.size()) throw std::invalid_argument(s);
  } catch (const std::exception&) {
    fail(doc, node, what + " must be a number, got '" + s + "'");
  }
  if (!std::isfinite(v)) fail(doc, node, what + " must be finite, got '" + s + "'");
  return v;
}

int asInt(const Document& doc, const YAML::Node& node, const std::string& what) {
  const double v = asDouble(doc, node, what);
  if (v != std::floor(v) || std::abs(v) > 1e9) {
    fail(doc, node, what + " must be an integer, got '" + node.Scalar() + "'");
  }
  return static_cast<int>(v);
}

bool asBool(const Document& doc, const YAML::Node& node, const std::string& what) {
  if (!node.IsScalar()) fail(doc, node, what + " must be true or false");
  bool b = false;
  if (!YAML::convert<bool>::decode(node, b)) {
    fail(doc, node, what + " must be true or false, got '" + node.Scalar() + "'");
  }
  return b;
}

std::string asString(const Document& doc, const YAML::Node& node, const std::string& what) {
  if (!node.IsScalar()) fail(doc, node, what + " must be a string");
  return node.Scalar();
}

std::vector<double> asDoubles(const Document& doc, const YAML::Node& node, size_t n,
                              const std::string& what) {
  if (!node.IsSequence() || node.size() != n) {
    fail(doc, node, what + " must be a list of " + std::to_string(n) + " numbers");
  }
  std::vector<double> v;
  v.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    v.push_back(asDouble(doc, node[i], what + "[" + std::to_string(i) + "]"));
  }
  return v;
}

Eigen::Vector3d asVector3(const Document& doc, const YAML::Node& node, const std::string& what) {
  const auto v = asDoubles(doc, node, 3, what);
  return {v[0], v[1], v[2]};
}

Eigen::Isometry3d asPose(const Document& doc, const YAML::Node& node, const std::string& what) {
  rejectUnknownKeys(doc, node, {"xyz", "rpy_deg", "quat_wxyz"}, what);
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  if (node["xyz"]) t = asVector3(doc, node["xyz"], what + ".xyz");
  if (node["rpy_deg"] && node["quat_wxyz"]) {
    fail(doc, node, what + " gives both rpy_deg and quat_wxyz; give one");
  }
  if (node["quat_wxyz"]) {
    const auto q = asDoubles(doc, node["quat_wxyz"], 4, what + ".quat_wxyz");
    const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    if (std::abs(quat.norm() - 1.0) > 1e-3) {
      fail(
          doc, node["quat_wxyz"],
          what + ".quat_wxyz must be a unit quaternion (norm " + std::to_string(quat.norm()) + ")");
    }
    return fromQuaternion(t, quat);
  }
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
  if (node["rpy_deg"]) rpy = asVector3(doc, node["rpy_deg"], what + ".rpy_deg") * (M_PI / 180.0);
  return fromRpy(t, rpy);
}

std::string shortNumber(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  if (std::abs(v) < 1e-13) return "0";
  for (int digits = 6; digits <= 17; ++digits) {
    std::ostringstream s;
    s << std::setprecision(digits) << v;
    if (std::abs(std::stod(s.str()) - v) <= 1e-12 * std::max(1.0, std::abs(v))) return s.str();
  }
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

void emitPose(YAML::Emitter& out, const Eigen::Isometry3d& T) {
  const Eigen::Vector3d t = T.translation();
  const Eigen::Vector3d rpy = toRpy(T.linear()) * (180.0 / M_PI);
  out << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "xyz" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) out << shortNumber(t[i]);
  out << YAML::EndSeq;
  out << YAML::Key << "rpy_deg" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) out << shortNumber(rpy[i]);
  out << YAML::EndSeq;
  out << YAML::EndMap;
}

std::string resolvePath(const Document& doc, const std::string& relative) {
  const std::filesystem::path p(relative);
  if (p.is_absolute() || doc.file.empty()) return p.string();
  return (std::filesystem::path(doc.file).parent_path() / p).lexically_normal().string();
}

}  // namespace linework::models::yaml
