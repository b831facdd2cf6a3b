// Private helpers for reading and writing the YAML DB files with locations.
// Every accessor names the file and line of the node it complains about.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include <linework/models/errors.hpp>

namespace linework::models::yaml {

/// A loaded YAML file: the root node and the path used in messages.
struct Document {
  std::string file;
  YAML::Node root;
};

/// Reads and parses `path`. Unreadable files and YAML syntax errors throw ParseError.
Document load(const std::string& path);
/// Parses in-memory text; `name` is used as the file name in messages.
Document parse(const std::string& text, const std::string& name);

/// Location of a node (1-based line and column).
SourceLocation where(const Document& doc, const YAML::Node& node);
[[noreturn]] void fail(const Document& doc, const YAML::Node& node, const std::string& message);

/// `map[key]`, or ParseError "missing key '<key>' in <what>" at the map.
YAML::Node require(const Document& doc, const YAML::Node& map, const std::string& key,
                   const std::string& what);
/// Fails on keys of `map` that are not in `known` (catches typos such as "lenght").
void rejectUnknownKeys(const Document& doc, const YAML::Node& map,
                       const std::vector<std::string>& known, const std::string& what);

double asDouble(const Document& doc, const YAML::Node& node, const std::string& what);
int asInt(const Document& doc, const YAML::Node& node, const std::string& what);
bool asBool(const Document& doc, const YAML::Node& node, const std::string& what);
std::string asString(const Document& doc, const YAML::Node& node, const std::string& what);
/// A sequence of exactly n numbers.
std::vector<double> asDoubles(const Document& doc, const YAML::Node& node, size_t n,
                              const std::string& what);
Eigen::Vector3d asVector3(const Document& doc, const YAML::Node& node, const std::string& what);

/// A pose map: `xyz: [x, y, z]` in metres and exactly one of `rpy_deg: [r, p, y]`
/// (degrees, fixed axes X then Y then Z, R = Rz*Ry*Rx) or `quat_wxyz: [w, x, y, z]`.
/// A missing `xyz` means zero translation; a missing rotation means identity.
Eigen::Isometry3d asPose(const Document& doc, const YAML::Node& node, const std::string& what);

/// Shortest decimal text that reads back within 1e-12 (relative, for |v| > 1) of v:
/// "0.3" rather than "0.29999999999999999", exact enough for the DB files.
std::string shortNumber(double v);

/// Writes a pose in the form asPose reads, as a flow map on one line:
/// {xyz: [..], rpy_deg: [..]} with enough digits to round-trip to 1e-12.
void emitPose(YAML::Emitter& out, const Eigen::Isometry3d& T);

/// Resolves `relative` against the folder of `doc.file` (absolute paths unchanged).
std::string resolvePath(const Document& doc, const std::string& relative);

}  // namespace linework::models::yaml
