// Private: the serial chain base -> frame of the arm, read once from the Robot DB, with
// forward kinematics and the geometric Jacobian in fixed-size Eigen (no KDL, no mutex,
// no allocation). Shared by ik_numerical.cpp and ik_analytic.cpp.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include <linework/models/kinematics.hpp>

namespace linework::servo::detail {

constexpr int kMaxDof = 12;
using VecQ = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using Jac = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxDof>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct IkChain {
  int dof = 0;
  std::string frame;
  std::vector<std::string> joint_names;
  /// F[i]: the frame of joint i at q = 0 in the frame of link i-1 (the base for i = 0),
  /// fixed mounts in between folded in.
  std::vector<Eigen::Isometry3d> F;
  std::vector<Eigen::Vector3d> axis;  ///< Unit, in the joint frame.
  std::vector<bool> prismatic;
  /// Revolute with a range of at least 2 pi: leaving the range wraps to a 2 pi copy.
  std::vector<bool> wraps;
  Eigen::Isometry3d T_last_frame = Eigen::Isometry3d::Identity();  ///< Last link -> frame.
  Eigen::VectorXd lower, upper, velocity;
  /// Upper bound of |p_frame - p_joint1| over all q (triangle inequality on the chain).
  double reach_bound_m = 0.0;

  /// Motion of joint i at position v.
  Eigen::Isometry3d motion(int i, double v) const;
  /// T_base_frame(q); q has dof entries.
  Eigen::Isometry3d fk(const double* q) const;
  /// T_base_frame(q) and the geometric Jacobian ([v; w] of the frame origin, base frame).
  void fkJacobian(const double* q, Eigen::Isometry3d& T, Jac& J) const;
  /// T_base_link_k(q) for the first k joints (k <= dof).
  Eigen::Isometry3d fkLink(const double* q, int k) const;
};

/// Reads the chain from the Robot DB. frame "" = tool.tcp_frame. `who` prefixes the
/// messages. Throws std::invalid_argument (unknown frame, frame not moved by the last arm
/// joint, too many joints).
IkChain buildChain(const models::Kinematics& kinematics, const std::string& frame,
                   const std::string& who);

/// Position error |p_a - p_b| and rotation angle of R_a^T R_b.
double rotationAngle(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb);

}  // namespace linework::servo::detail
