// The agents' own messages (beyond the task sheet's commands), typed: key=value fields
// checked by one schema each, with the task sheets' field types (tasks/key_values.hpp).
// A pose is 16 comma-separated numbers, row major, translation in cm (the sheets' Pose).
// Its covariance travels as the blocks that are known, each optional: position_covariance
// (3x3, m^2) and rotation_covariance (3x3 of the rotation vector, rad^2), row major; in
// memory it is vision's 6x6 TrackedPose covariance [t; r] with NaN where unknown (Find
// with the DB's axis knows the position only).
//
//   ControlMoveP          MotionPlanner -> ArmController: the move as planned, once
//     frame=F robot_frame=R start=<pose> goal=<pose> velocity_cmps=V angular_velocity_degps=W
//     sampling_ms=S control_period_s=P       (start, goal: R in the arm base frame)
//   UpdateEnvironmentDB   VisionSystem, ArmController -> every agent with DBs
//     feature=H pose=<T_world_H> [position_covariance=<9>] [rotation_covariance=<9>]
//     source=Find|MoveVF
//   TrackedPose           VisionSystem, published on the topic "tracked_pose"
//     object=H frame=world pose=<pose> [position_covariance, rotation_covariance]
//     stamp_s=T residual_px=E status=ok
//
// A message that does not type is rejected with the schema's one-line text, e.g.
// "<ControlMoveP from MotionPlanner>:1:3: ControlMoveP: missing field 'goal' (usage: ...)".
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include <linework/tasks/registry.hpp>

namespace linework::system {

using Covariance6 = Eigen::Matrix<double, 6, 6>;

struct ControlMoveP {
  std::string frame;        ///< The sheet's instruction frame (for the report).
  std::string robot_frame;  ///< The moved robot frame.
  Eigen::Isometry3d T_base_start = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_goal = Eigen::Isometry3d::Identity();
  double velocity_cmps = 0.0;  ///< The paper's units (servo::PaperMotionParameters).
  double angular_velocity_degps = 0.0;
  double sampling_ms = 0.0;
  double control_period_s = 0.01;
};

struct EnvironmentUpdate {
  std::string feature;
  Eigen::Isometry3d T_world_feature = Eigen::Isometry3d::Identity();
  std::optional<Covariance6> covariance;
  std::string source;  ///< "Find" or "MoveVF".
};

struct TrackedPoseMessage {
  std::string object;
  std::string frame = "world";
  Eigen::Isometry3d T_frame_object = Eigen::Isometry3d::Identity();
  std::optional<Covariance6> covariance;
  double stamp_s = 0.0;
  double residual_px = 0.0;
  std::string status = "ok";
};

/// Fields of the message (its schema's key=value form). Throws std::invalid_argument for
/// a value the schema refuses (not finite, not a rigid pose).
std::vector<std::string> encode(const ControlMoveP& m);
std::vector<std::string> encode(const EnvironmentUpdate& m);
std::vector<std::string> encode(const TrackedPoseMessage& m);

/// The typed message. `sender` names it in errors; `context` holds the receiver's DBs (a
/// frame or feature it does not know is an error). Throws std::invalid_argument with the
/// schema's text.
ControlMoveP decodeControlMoveP(const std::vector<std::string>& fields,
                                const tasks::SheetContext& context, const std::string& sender);
EnvironmentUpdate decodeEnvironmentUpdate(const std::vector<std::string>& fields,
                                          const tasks::SheetContext& context,
                                          const std::string& sender);
TrackedPoseMessage decodeTrackedPose(const std::vector<std::string>& fields,
                                     const tasks::SheetContext& context, const std::string& sender);

}  // namespace linework::system
