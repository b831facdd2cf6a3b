// Private to the arm controller: the IK it runs along a Cartesian path. It solves for the
// pose WITHOUT the joint limits (nearest continuous solution to the seed), so that a path
// that needs a joint beyond its limit is refused by the limit check with the joint's name
// and value rather than by the IK as "unreachable".
#pragma once

#include <linework/servo/arm_controller.hpp>

namespace linework::servo::detail {

IkFunction makeIk(const models::RobotModel& robot, const std::string& frame);

}  // namespace linework::servo::detail
