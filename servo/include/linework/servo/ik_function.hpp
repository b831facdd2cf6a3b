// The inverse-kinematics callback the controllers take (arm_controller.hpp,
// pose_streamer.hpp). Kept apart so that headers compiled as C++17 (next to ViSP) can
// use it without the C++20 trajectory headers.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <string>

#include <linework/models/robot.hpp>

namespace linework::servo {

/// Inverse kinematics for the controller: q near q_seed with fk(q, frame) = T_base_frame.
/// Returns false (and why) when there is none within the limits. The default one
/// (makeDefaultIk) uses servo's IK solvers (ik.hpp).
using IkFunction =
    std::function<bool(const Eigen::Isometry3d& T_base_frame, const Eigen::VectorXd& q_seed,
                       Eigen::VectorXd& q, std::string* why)>;

/// The default IK for `frame` of `robot`: the analytic spherical-wrist solver's solution
/// nearest to the seed when the arm has one, else the numerical solver seeded there.
/// (Defined in arm_controller.cpp.)
IkFunction makeDefaultIk(const models::RobotModel& robot, const std::string& frame);

/// The arm's movable joints of `robot` (JointSpec copies, chain order).
std::vector<models::JointSpec> armJoints(const models::RobotModel& robot);

}  // namespace linework::servo
