// A position-controlled chain of joints: the arm, and the platform (boom) it rides on.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include <linework/models/hardware/device.hpp>

namespace linework::models {

/// Measured state of the joints in the Robot DB's order (arm or platform).
struct ArmState {
  Eigen::VectorXd position;  ///< rad (revolute) or m (prismatic).
  Eigen::VectorXd velocity;  ///< rad/s or m/s.
  Eigen::VectorXd effort;    ///< N m or N, as applied by the joint servos.
  double stamp_s = 0.0;
};

class Arm {
 public:
  virtual ~Arm() = default;
  /// Number of movable joints (the size of every vector here).
  virtual int dof() const = 0;
  /// Joint names in the order of the vectors (the Robot DB's order).
  virtual const std::vector<std::string>& jointNames() const = 0;
  virtual DeviceStatus read(ArmState& state) = 0;
  /// Sets the joint servo targets (position control); they take effect as the hardware's
  /// clock advances (clock.hpp). Refused with kInvalidInput when the size is wrong, an
  /// entry is not finite or outside the joint limits; kUnsupported by an arm that cannot
  /// move (a recording).
  virtual DeviceStatus commandPosition(const Eigen::VectorXd& position_target) = 0;
  virtual std::string lastError() const = 0;
};

}  // namespace linework::models
