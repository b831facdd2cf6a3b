#include <Eigen/SVD>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

namespace linework::models {

Eigen::Isometry3d compose(const Eigen::Isometry3d& T_a_b, const Eigen::Isometry3d& T_b_c) {
  return T_a_b * T_b_c;
}

Eigen::Isometry3d inverse(const Eigen::Isometry3d& T_a_b) {
  Eigen::Isometry3d T_b_a = Eigen::Isometry3d::Identity();
  T_b_a.linear() = T_a_b.linear().transpose();
  T_b_a.translation() = -(T_b_a.linear() * T_a_b.translation());
  return T_b_a;
}

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& T0, const Eigen::Isometry3d& T1, double s) {
  const Eigen::Quaterniond q0(T0.linear());
  const Eigen::Quaterniond q1(T1.linear());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q0.slerp(s, q1).normalized().toRotationMatrix();
  T.translation() = (1.0 - s) * T0.translation() + s * T1.translation();
  return T;
}

Eigen::Isometry3d fromQuaternion(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-12) {
    throw std::invalid_argument("quaternion has zero or non-finite norm");
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

Eigen::Isometry3d fromRotationVector(const Eigen::Vector3d& t, const Eigen::Vector3d& rotvec) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double angle = rotvec.norm();
  if (angle > 0.0) T.linear() = Eigen::AngleAxisd(angle, rotvec / angle).toRotationMatrix();
  T.translation() = t;
  return T;
}

Eigen::Vector3d toRotationVector(const Eigen::Matrix3d& R) {
  // Through the quaternion, which stays well conditioned near angle = pi.
  const Eigen::AngleAxisd aa(Eigen::Quaterniond(R).normalized());
  Eigen::Vector3d axis = aa.axis();
  const double angle = aa.angle();  // in [0, pi]
  if (angle == 0.0) return Eigen::Vector3d::Zero();
  if (std::abs(angle - M_PI) < 1e-12) {
    Eigen::Index i = 0;
    axis.cwiseAbs().maxCoeff(&i);
    if (axis[i] < 0) axis = -axis;
  }
  return axis * angle;
}

Eigen::Isometry3d fromRpy(const Eigen::Vector3d& t, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

Eigen::Vector3d toRpy(const Eigen::Matrix3d& R) {
  // atan2 rather than asin(-R20): asin loses half the digits near pitch = +-pi/2.
  const double cos_pitch = std::hypot(R(0, 0), R(1, 0));
  const double pitch = std::atan2(-R(2, 0), cos_pitch);
  if (cos_pitch < 1e-10) {
    // Gimbal lock: only yaw - roll (pitch = +pi/2) or yaw + roll (pitch = -pi/2)
    // is defined; put it all in yaw.
    return {0.0, pitch, std::atan2(-R(0, 1), R(1, 1))};
  }
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

double rotationDistance(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const Eigen::Quaterniond q(R_a.transpose() * R_b);
  // 2 atan2(|v|, |w|) is accurate at both small angles and near pi.
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

bool isRotation(const Eigen::Matrix3d& R, double tolerance) {
  if (!R.allFinite()) return false;
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orth <= tolerance && std::abs(R.determinant() - 1.0) <= tolerance;
}

Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0) U.col(2) = -U.col(2);
  return U * svd.matrixV().transpose();
}

std::string toMatrixText(const Eigen::Isometry3d& T, int precision) {
  std::ostringstream out;
  out << std::setprecision(precision);
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out << (c ? " " : "") << M(r, c);
    out << '\n';
  }
  return out.str();
}

namespace {

// Checks a row-major 4x4 and builds the isometry; `where(i)` names entry i.
template <typename Fail>
Eigen::Isometry3d isometryFromRowMajor(const std::array<double, 16>& v, double tolerance,
                                       Fail&& fail) {
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(v[i])) fail(i, "entry " + std::to_string(i + 1) + " is not finite");
  }
  const double last[4] = {0, 0, 0, 1};
  for (int c = 0; c < 4; ++c) {
    if (std::abs(v[12 + c] - last[c]) > tolerance) {
      fail(12 + c, "the last row must be 0 0 0 1");
    }
  }
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = v[4 * r + c];
  if (!isRotation(R, tolerance)) {
    const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    std::ostringstream msg;
    msg << "the upper-left 3x3 is not a rotation (|R^T R - I| = " << err
        << ", det = " << R.determinant() << ", tolerance " << tolerance << ")";
    fail(0, msg.str());
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = nearestRotation(R);
  T.translation() = Eigen::Vector3d(v[3], v[7], v[11]);
  return T;
}

}  // namespace

namespace {

struct Numbers {
  std::vector<double> values;
  std::vector<int> lines;  // line of each value, from 1
};

// Whitespace- or comma-separated numbers (at most `limit`; `what` names the form in the
// "more than" message).
Numbers readNumbers(std::string_view text, std::string_view source, size_t limit,
                    const std::string& what) {
  Numbers n;
  int line = 1;
  size_t i = 0;
  while (i < text.size()) {
    const char ch = text[i];
    if (ch == '\n') {
      ++line;
      ++i;
      continue;
    }
    if (ch == ' ' || ch == '\t' || ch == '\r' || ch == ',') {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < text.size() && std::string_view(" \t\r\n,").find(text[j]) == std::string_view::npos)
      ++j;
    const std::string_view token = text.substr(i, j - i);
    if (n.values.size() == limit) {
      throw ParseError({std::string(source), line, 0}, "more than " + what);
    }
    double value = 0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || end != token.data() + token.size()) {
      throw ParseError({std::string(source), line, 0},
                       "'" + std::string(token) + "' is not a number");
    }
    n.lines.push_back(line);
    n.values.push_back(value);
    i = j;
  }
  return n;
}

Eigen::Isometry3d matrixFromNumbers(const Numbers& n, std::string_view source, double tolerance) {
  std::array<double, 16> v{};
  std::copy(n.values.begin(), n.values.end(), v.begin());
  return isometryFromRowMajor(v, tolerance, [&](int k, const std::string& msg) {
    throw ParseError({std::string(source), n.lines[static_cast<size_t>(k)], 0}, msg);
  });
}

}  // namespace

Eigen::Isometry3d parseMatrixText(std::string_view text, std::string_view source,
                                  double tolerance) {
  const Numbers n = readNumbers(text, source, 16, "16 numbers in a 4x4 matrix");
  if (n.values.size() < 16) {
    throw ParseError(
        {std::string(source), n.lines.empty() ? 1 : n.lines.back(), 0},
        "expected 16 numbers for a 4x4 matrix, found " + std::to_string(n.values.size()));
  }
  return matrixFromNumbers(n, source, tolerance);
}

Eigen::Isometry3d parsePoseText(std::string_view text, std::string_view source, double tolerance) {
  const Numbers n = readNumbers(text, source, 16, "16 numbers in a pose");
  if (n.values.size() == 16) return matrixFromNumbers(n, source, tolerance);
  if (n.values.size() != 6) {
    throw ParseError({std::string(source), n.lines.empty() ? 1 : n.lines.back(), 0},
                     "expected 16 numbers (a 4x4 matrix) or 6 (a ViSP pose vector tx ty tz tux "
                     "tuy tuz, as in .0.pos files), found " +
                         std::to_string(n.values.size()));
  }
  const Eigen::Vector3d t(n.values[0], n.values[1], n.values[2]);
  const Eigen::Vector3d tu(n.values[3], n.values[4], n.values[5]);
  return fromRotationVector(t, tu);
}

Eigen::Isometry3d readPoseFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError({path, 0, 0}, "cannot open the pose file");
  std::ostringstream text;
  text << in.rdbuf();
  return parsePoseText(text.str(), path);
}

std::array<double, 16> toPaper16(const Eigen::Isometry3d& T) {
  std::array<double, 16> v{};
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v[4 * r + c] = M(r, c);
  for (int r = 0; r < 3; ++r) v[4 * r + 3] *= 100.0;  // m -> cm
  return v;
}

Eigen::Isometry3d fromPaper16(std::span<const double, 16> values, double tolerance) {
  std::array<double, 16> v{};
  std::copy(values.begin(), values.end(), v.begin());
  for (int r = 0; r < 3; ++r) v[4 * r + 3] /= 100.0;  // cm -> m
  return isometryFromRowMajor(v, tolerance, [](int k, const std::string& msg) {
    throw std::invalid_argument("4x4 value " + std::to_string(k + 1) + ": " + msg);
  });
}

}  // namespace linework::models
