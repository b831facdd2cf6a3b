// Forward kinematics and the geometric Jacobian of a RobotModel (orocos-kdl inside).
//
// Frames: "base" is the arm's base link (RobotModel::arm.base_link); "world" is
// the world frame, T_world_base = T_world_vehicle * T_vehicle_base(q_platform).
// A frame name is a link, a named frame (`frames:`) or a sensor frame.
//
// fk(q_arm, f) = T_base_f(q_arm) composes the joint transforms of robot.hpp from the
// base down to f. It answers for frames below the base and for frames rigidly
// attached to the base's body (the stereo pair on the platform deck); a frame that
// moves relative to the base with a platform joint (the turret) needs fkWorld().
//
// jacobian(q_arm, f) is the geometric Jacobian J (6 x armDof) of frame f:
//
//   [v; w] = J(q) * dq,   v = d/dt (origin of f) and w = angular velocity of f,
//
// both expressed in the base frame, linear rows on top. Column i is, for a revolute
// joint with unit axis a_i through point p_i (base frame), [a_i x (p_f - p_i); a_i],
// for a prismatic joint [a_i; 0]; columns of joints that do not move f are zero.
// The velocity of another point r fixed to f (base frame) is v_r = v + w x (r - p_f).
//
// Joint positions outside the limits are accepted (solvers probe beyond them); a
// q of the wrong size or with a non-finite entry throws std::invalid_argument, and
// so does an unknown frame. The class is immutable after construction and every
// method is const and safe to call from several threads: KDL's joints cache their
// last pose in mutable members, so the calls into KDL are serialised by a mutex.
// For parallel throughput give each thread its own copy.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include <linework/models/robot.hpp>

namespace linework::models {

class Kinematics {
 public:
  /// Validates the model (ParseError as validate()) and builds the KDL tree.
  explicit Kinematics(const RobotModel& model);
  ~Kinematics();
  Kinematics(const Kinematics& other);
  Kinematics& operator=(const Kinematics& other);
  Kinematics(Kinematics&&) noexcept;
  Kinematics& operator=(Kinematics&&) noexcept;

  const RobotModel& model() const;
  int armDof() const;
  int platformDof() const;
  /// Names of the movable arm / platform joints in the order of q_arm / q_platform.
  const std::vector<std::string>& armJointNames() const;
  const std::vector<std::string>& platformJointNames() const;
  /// Links, named frames and sensor frames, in tree order from the root.
  std::vector<std::string> frameNames() const;
  bool hasFrame(const std::string& frame) const;

  /// q_arm / q_platform from a state (absent joints at 0; names not in the group ignored).
  Eigen::VectorXd armPositions(const JointState& state) const;
  Eigen::VectorXd platformPositions(const JointState& state) const;

  /// T_base_frame(q_arm).
  Eigen::Isometry3d fk(const Eigen::VectorXd& q_arm, const std::string& frame) const;
  /// T_world_base(q_platform).
  Eigen::Isometry3d worldBase(const Eigen::VectorXd& q_platform) const;
  /// T_world_frame(q_platform, q_arm), for any frame of the tree.
  Eigen::Isometry3d fkWorld(const Eigen::VectorXd& q_platform, const Eigen::VectorXd& q_arm,
                            const std::string& frame) const;
  /// T_world_frame at the positions of `state`.
  Eigen::Isometry3d fkWorld(const JointState& state, const std::string& frame) const;

  /// Geometric Jacobian of `frame` w.r.t. q_arm: reference point the frame's
  /// origin, expressed in the base frame, rows [v; w] (see the file comment).
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(const Eigen::VectorXd& q_arm,
                                                    const std::string& frame) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::models
