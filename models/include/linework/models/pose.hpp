// Rigid-body poses on Eigen, and the text forms Linework reads and writes.
//
// Convention (DESIGN.md section 4): `T_a_b` is the pose of frame b in frame a and
// maps points from b to a: p_a = T_a_b * p_b. Composition chains frames:
// T_a_c = T_a_b * T_b_c. Units are metres and radians unless a name says otherwise.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <span>
#include <string>
#include <string_view>

namespace linework::models {

/// T_a_c = T_a_b * T_b_c.
Eigen::Isometry3d compose(const Eigen::Isometry3d& T_a_b, const Eigen::Isometry3d& T_b_c);

/// T_b_a from T_a_b, computed as [R^T, -R^T t] (exact for a rigid transform).
Eigen::Isometry3d inverse(const Eigen::Isometry3d& T_a_b);

/// Pose between T0 (s = 0) and T1 (s = 1): translation interpolated linearly,
/// rotation by spherical linear interpolation along the shorter arc. s outside
/// [0, 1] extrapolates along the same screw-free path. For rotations exactly pi
/// apart the shorter arc is not unique; Eigen's slerp picks one consistently.
Eigen::Isometry3d interpolate(const Eigen::Isometry3d& T0, const Eigen::Isometry3d& T1, double s);

/// Pose from a translation and a unit quaternion. The quaternion is normalised;
/// a quaternion of norm below 1e-12 (or not finite) throws std::invalid_argument.
Eigen::Isometry3d fromQuaternion(const Eigen::Vector3d& t, const Eigen::Quaterniond& q);

/// Pose from a translation and a rotation vector (axis * angle, radians).
/// A zero vector gives the identity rotation.
Eigen::Isometry3d fromRotationVector(const Eigen::Vector3d& t, const Eigen::Vector3d& rotvec);

/// Rotation vector (axis * angle) with angle in [0, pi]. For angle = pi the sign
/// of the axis is ambiguous; the axis returned has its largest component positive.
Eigen::Vector3d toRotationVector(const Eigen::Matrix3d& R);

/// Pose from translation and roll-pitch-yaw about fixed axes X, then Y, then Z
/// (R = Rz(yaw) * Ry(pitch) * Rx(roll), the URDF convention), radians.
Eigen::Isometry3d fromRpy(const Eigen::Vector3d& t, const Eigen::Vector3d& rpy);

/// Roll, pitch, yaw of R with pitch in [-pi/2, pi/2]. At pitch = +-pi/2 (gimbal
/// lock) roll is set to 0 and yaw carries the whole rotation about z.
Eigen::Vector3d toRpy(const Eigen::Matrix3d& R);

/// Geodesic angle between two rotations, radians in [0, pi].
double rotationDistance(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

/// True when R^T R = I and det R = +1 within `tolerance` (max abs element error).
bool isRotation(const Eigen::Matrix3d& R, double tolerance = 1e-9);

/// Nearest rotation matrix in the Frobenius norm (SVD; det forced to +1).
Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& M);

/// Four lines of four numbers, row-major, the last row "0 0 0 1". `precision` is
/// the number of significant digits (17 round-trips a double exactly).
std::string toMatrixText(const Eigen::Isometry3d& T, int precision = 17);

/// Parses 16 whitespace-separated numbers in row-major order (line breaks are free).
/// The rotation part must be a rotation within `tolerance` and is re-orthonormalised;
/// the last row must be 0 0 0 1 within `tolerance`. Errors throw ParseError with
/// `source` as the file name and the line of the offending number.
Eigen::Isometry3d parseMatrixText(std::string_view text, std::string_view source = "",
                                  double tolerance = 1e-6);

/// A pose file's text: 16 numbers (parseMatrixText), or 6, a ViSP pose vector
/// (vpPoseVector, the layout of ViSP's `.0.pos` files): tx ty tz in metres and the
/// rotation vector theta-u (rad), any spacing. Other counts throw ParseError saying both
/// forms.
Eigen::Isometry3d parsePoseText(std::string_view text, std::string_view source = "",
                                double tolerance = 1e-6);
/// parsePoseText of a file; ParseError "PATH: cannot open the pose file" when unreadable.
Eigen::Isometry3d readPoseFile(const std::string& path);

/// The paper's 16-number form (task sheets, Table II): a 4x4 matrix row-major with
/// the translation in centimetres.
std::array<double, 16> toPaper16(const Eigen::Isometry3d& T);

/// Inverse of toPaper16. The paper prints six decimals, so its rotations are
/// orthonormal only to about 1e-6; the rotation is accepted within `tolerance` and
/// replaced by the nearest rotation. Throws std::invalid_argument with the index of
/// the first offending number (non-finite entry, bad last row, not a rotation).
Eigen::Isometry3d fromPaper16(std::span<const double, 16> values, double tolerance = 1e-5);

}  // namespace linework::models
