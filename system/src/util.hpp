// Small helpers of system/src: number formatting, poses as message fields.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <linework/models/number_text.hpp>
#include <linework/tasks/registry.hpp>

namespace linework::system::detail {

/// Full precision (round-trips a double).
inline std::string exact(double v) { return models::exactText(v); }

/// For reports: `digits` decimals.
inline std::string fixed(double v, int digits = 3) { return models::fixedText(v, digits); }

/// One line: control characters replaced (a message is one line).
inline std::string oneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  std::string out;
  for (char c : text) {
    if (c == '\n') {
      out += " | ";
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

/// The 16 numbers of a pose, row major, metres.
inline void appendPose(std::vector<std::string>& fields, const Eigen::Isometry3d& T) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) fields.push_back(exact(T.matrix()(r, c)));
}

inline double toNumber(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    throw std::invalid_argument(what + ": '" + text + "' is not a number");
  }
  if (used != text.size() || !std::isfinite(v))
    throw std::invalid_argument(what + ": '" + text + "' is not a finite number");
  return v;
}

/// Reads 16 fields from `first`; throws std::invalid_argument naming `what`.
inline Eigen::Isometry3d readPose(const std::vector<std::string>& fields, std::size_t first,
                                  const std::string& what) {
  if (fields.size() < first + 16) throw std::invalid_argument(what + ": a pose needs 16 numbers");
  Eigen::Matrix4d M;
  for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = toNumber(fields[first + i], what);
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    throw std::invalid_argument(what + ": the rotation is not orthonormal");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = M;
  return T;
}

/// A key result with `digits` decimals.
inline void addValue(tasks::CommandResult& r, const std::string& key, double value,
                     int digits = 3) {
  r.values.emplace_back(key, fixed(value, digits));
}

/// "x,y,z" at full precision (a key result).
inline std::string vectorText(const Eigen::Vector3d& v) {
  return exact(v.x()) + "," + exact(v.y()) + "," + exact(v.z());
}

inline double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace linework::system::detail
