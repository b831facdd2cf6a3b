// Online Cartesian control of one robot frame on a position-controlled arm: the caller
// gives a new pose (or a twist) of the frame every control period; the streamer limits
// the step, solves the inverse kinematics nearest to the previous command, checks the
// joint limits and commands the joint positions. MoveVF (visual servoing) and MoveFC
// (admittance control) run on it; a pre-planned path goes through ArmController instead.
//
// ## One period
//
//   T_cmd_k+1 = T_cmd_k * step,  step limited to max_linear_mps * dt and
//                                max_angular_radps * dt (the direction is kept: the whole
//                                step is scaled, so the path stays on the requested line)
//   q_k+1     = IK(T_cmd_k+1) nearest to q_k        (makeDefaultIk: the closed-form
//                                                    solution for the lw6 arm)
//   check     lower <= q_k+1 <= upper, |q_k+1 - q_k| / dt <= velocity_scale * v_max
//   command   Arm::commandPosition(q_k+1)
//
// A twist [v; w] (frame origin velocity and angular velocity, both in the arm base frame)
// is integrated over one period from the last commanded pose: T_cmd_k+1 = [exp(w dt) R,
// p + v dt]. The commanded pose is the model's: with a perturbed robot the true frame is
// elsewhere, which is what the outer loop (vision, force) corrects.
//
// ## Status, never throws
//
// A refused step (no IK, a joint limit, a joint speed, a non-finite input) commands
// nothing new: the arm keeps its last command, the streamer reports why in lastError(),
// and the caller decides (MoveVF/MoveFC stop with the reason). kClamped is success with
// the step shortened to the speed limits.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/hardware.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/ik_function.hpp>

namespace linework::servo {

using Twist = Eigen::Matrix<double, 6, 1>;  ///< [v (m/s); w (rad/s)], arm base frame.

struct PoseStreamerOptions {
  double period_s = 0.01;           ///< Control period, > 0.
  double max_linear_mps = 0.05;     ///< Frame origin speed limit, > 0.
  double max_angular_radps = 0.35;  ///< Angular speed limit, > 0.
  double velocity_scale = 1.0;      ///< Allowed fraction of each joint's velocity limit, (0, 1].
  bool isValid(std::string* why = nullptr) const;
};

enum class StreamStatus {
  kOk,            ///< Commanded as asked.
  kClamped,       ///< Commanded, the step shortened to the speed limits.
  kNotStarted,    ///< start() was not called (or failed).
  kInvalidInput,  ///< Non-finite pose or twist.
  kUnreachable,   ///< No IK solution for the pose.
  kJointLimit,    ///< A joint would leave its position or velocity limit.
  kDeviceFault,   ///< The arm refused the command or failed to read.
};
std::string_view toString(StreamStatus status);
inline bool commanded(StreamStatus s) {
  return s == StreamStatus::kOk || s == StreamStatus::kClamped;
}

class PoseStreamer {
 public:
  /// `frame` is a robot frame below the arm base (e.g. "bolt_tip"). Throws
  /// std::invalid_argument for an unknown frame, invalid options, or a device whose
  /// joints are not the model's arm joints. The device must outlive the streamer.
  PoseStreamer(const models::RobotModel& robot, models::Arm& device, std::string frame,
               const PoseStreamerOptions& options = {});

  /// Reads the arm and takes its measured position as the first command (the pose the
  /// model's FK gives there). kDeviceFault when the read fails.
  StreamStatus start();
  /// One period towards T_base_frame (limited to the speed limits). See the file comment.
  StreamStatus commandPose(const Eigen::Isometry3d& T_base_frame);
  /// One period of the twist (integrated from the last commanded pose).
  StreamStatus commandTwist(const Twist& twist_base);
  /// Commands the last measured joint position (stop where the arm is) and makes it the
  /// commanded pose.
  StreamStatus hold();
  /// Reads the arm (updates measured()).
  StreamStatus read();

  const models::ArmState& measured() const { return state_; }
  const Eigen::VectorXd& commandedJoints() const { return q_cmd_; }
  const Eigen::Isometry3d& commandedPose() const { return T_cmd_; }
  /// Model FK of the last measured joints.
  Eigen::Isometry3d measuredPose() const;
  const models::Kinematics& kinematics() const { return kinematics_; }
  const std::string& frame() const { return frame_; }
  const PoseStreamerOptions& options() const { return options_; }
  models::Arm& device() { return device_; }
  const std::string& lastError() const { return last_error_; }

 private:
  models::Kinematics kinematics_;
  std::vector<models::JointSpec> joints_;
  models::Arm& device_;
  std::string frame_;
  PoseStreamerOptions options_;
  IkFunction ik_;
  bool started_ = false;
  models::ArmState state_;
  Eigen::VectorXd q_cmd_, q_new_;
  Eigen::Isometry3d T_cmd_ = Eigen::Isometry3d::Identity();
  std::string last_error_;
};

}  // namespace linework::servo
