// Vehicle (platform) controller: the boom slew and lift joints of the Robot DB's
// `platform:` section behind a models::Arm device (sim::World::platform(), or a boom
// driver). Same periodic core and checks as the arm controller (arm_controller.hpp:
// limits refused with the reason before moving, update() once per control period,
// tracking report, storeState() into the Robot DB's present state); moves are
// synchronised jerk-limited joint moves (planJointMove).
//
// Moving the platform moves the arm base in the world: T_world_base =
// Kinematics::worldBase(q_platform). Anything planned in the world (an Environment DB
// target) must be re-resolved into the base frame after a platform move; measuredWorldBase()
// gives the new T_world_base for the measured platform joints.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include <linework/models/hardware.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/arm_controller.hpp>

namespace linework::servo {

struct VehicleControllerOptions {
  JointControllerOptions joint;
  /// Platform moves: a heavy boom; 1 s to full speed, 0.25 s to full acceleration.
  JointMoveOptions move{1.0, 1.0, 0.25};
  bool isValid(std::string* why = nullptr) const;
};

class VehicleController : public JointGroupController {
 public:
  /// Throws std::invalid_argument when the device's joints are not the model's movable
  /// platform joints (names, order) or the options are invalid.
  VehicleController(const models::RobotModel& robot, models::Arm& platform_device,
                    const VehicleControllerOptions& options = {});

  /// Plans a move of the platform joints to q_target (platform order, rad / m) from the
  /// measured position and loads it; false with the reason on refusal (nothing moves).
  bool moveTo(const Eigen::VectorXd& q_target, double period_s, std::string* why = nullptr);

  /// T_world_base for the last measured platform joints (model kinematics).
  Eigen::Isometry3d measuredWorldBase() const;
  const models::Kinematics& kinematics() const { return kinematics_; }

 private:
  models::Kinematics kinematics_;
  VehicleControllerOptions vehicle_options_;
};

}  // namespace linework::servo
