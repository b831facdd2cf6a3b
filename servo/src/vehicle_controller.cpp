// Vehicle (platform) controller. See vehicle_controller.hpp.
#include "linework/servo/vehicle_controller.hpp"

#include <stdexcept>

namespace linework::servo {

bool VehicleControllerOptions::isValid(std::string* why) const {
  return joint.isValid(why) && move.isValid(why);
}

VehicleController::VehicleController(const models::RobotModel& robot, models::Arm& platform_device,
                                     const VehicleControllerOptions& options)
    : JointGroupController(platformJoints(robot), platform_device, options.joint),
      kinematics_(robot),
      vehicle_options_(options) {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument("vehicle controller options: " + why);
}

bool VehicleController::moveTo(const Eigen::VectorXd& q_target, double period_s, std::string* why) {
  if (!readNow()) {
    if (why) *why = lastError();
    return false;
  }
  JointPath path;
  const std::string problem =
      planJointMove(joints(), measured().position, q_target, period_s, vehicle_options_.move, path);
  if (!problem.empty()) {
    if (why) *why = problem;
    return false;
  }
  return load(path, why);
}

Eigen::Isometry3d VehicleController::measuredWorldBase() const {
  return kinematics_.worldBase(measured().position);
}

}  // namespace linework::servo
