#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <linework/models/pose.hpp>
#include <linework/servo/pose_streamer.hpp>

namespace linework::servo {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// The IK is exact for the closed-form arm; the numerical fallback converges to 1e-9.
// A solution further than this from the asked pose is "no solution".
constexpr double kReachPosition_m = 1e-6;
constexpr double kReachRotation_rad = 1e-6;

bool finite(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

std::string jointValue(const models::JointSpec& j, double v) {
  char b[64];
  if (j.type == models::JointType::revolute)
    std::snprintf(b, sizeof b, "%.3f deg", v * kRadToDeg);
  else
    std::snprintf(b, sizeof b, "%.5f m", v);
  return b;
}

std::string jointSpeed(const models::JointSpec& j, double v) {
  char b[64];
  if (j.type == models::JointType::revolute)
    std::snprintf(b, sizeof b, "%.2f deg/s", v * kRadToDeg);
  else
    std::snprintf(b, sizeof b, "%.4f m/s", v);
  return b;
}

}  // namespace

std::string_view toString(StreamStatus status) {
  switch (status) {
    case StreamStatus::kOk:
      return "ok";
    case StreamStatus::kClamped:
      return "clamped";
    case StreamStatus::kNotStarted:
      return "not started";
    case StreamStatus::kInvalidInput:
      return "invalid input";
    case StreamStatus::kUnreachable:
      return "unreachable";
    case StreamStatus::kJointLimit:
      return "joint limit";
    case StreamStatus::kDeviceFault:
      return "device fault";
  }
  return "unknown";
}

bool PoseStreamerOptions::isValid(std::string* why) const {
  auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (!(period_s > 0.0) || !std::isfinite(period_s)) return fail("period_s must be > 0");
  if (!(max_linear_mps > 0.0) || !std::isfinite(max_linear_mps))
    return fail("max_linear_mps must be > 0");
  if (!(max_angular_radps > 0.0) || !std::isfinite(max_angular_radps))
    return fail("max_angular_radps must be > 0");
  if (!(velocity_scale > 0.0 && velocity_scale <= 1.0))
    return fail("velocity_scale must be in (0, 1]");
  return true;
}

PoseStreamer::PoseStreamer(const models::RobotModel& robot, models::Arm& device, std::string frame,
                           const PoseStreamerOptions& options)
    : kinematics_(robot),
      joints_(armJoints(robot)),
      device_(device),
      frame_(std::move(frame)),
      options_(options) {
  std::string why;
  if (!options_.isValid(&why)) throw std::invalid_argument("PoseStreamer: " + why);
  if (!kinematics_.hasFrame(frame_))
    throw std::invalid_argument("PoseStreamer: unknown robot frame '" + frame_ + "'");
  if (device_.jointNames() != kinematics_.armJointNames())
    throw std::invalid_argument(
        "PoseStreamer: the arm device's joints are not the Robot DB's arm joints (names or "
        "order differ)");
  ik_ = makeDefaultIk(robot, frame_);
  q_cmd_ = Eigen::VectorXd::Zero(int(joints_.size()));
  q_new_ = q_cmd_;
}

StreamStatus PoseStreamer::read() {
  const models::DeviceStatus s = device_.read(state_);
  if (s != models::DeviceStatus::kOk) {
    last_error_ =
        "arm read failed (" + std::string(models::toString(s)) + "): " + device_.lastError();
    return StreamStatus::kDeviceFault;
  }
  return StreamStatus::kOk;
}

StreamStatus PoseStreamer::start() {
  started_ = false;
  if (read() != StreamStatus::kOk) return StreamStatus::kDeviceFault;
  q_cmd_ = state_.position;
  T_cmd_ = kinematics_.fk(q_cmd_, frame_);
  started_ = true;
  last_error_.clear();
  return StreamStatus::kOk;
}

Eigen::Isometry3d PoseStreamer::measuredPose() const {
  if (state_.position.size() != q_cmd_.size()) return T_cmd_;
  return kinematics_.fk(state_.position, frame_);
}

StreamStatus PoseStreamer::commandPose(const Eigen::Isometry3d& T_target) {
  if (!started_) {
    last_error_ = "the streamer was not started";
    return StreamStatus::kNotStarted;
  }
  if (!finite(T_target)) {
    last_error_ = "the target pose is not finite";
    return StreamStatus::kInvalidInput;
  }
  const double dt = options_.period_s;
  // The step from the last command, scaled as a whole to the speed limits.
  const Eigen::Vector3d dp = T_target.translation() - T_cmd_.translation();
  const Eigen::AngleAxisd dR(T_target.linear() * T_cmd_.linear().transpose());
  const double dist = dp.norm(), angle = std::abs(dR.angle());
  double scale = 1.0;
  if (dist > options_.max_linear_mps * dt)
    scale = std::min(scale, options_.max_linear_mps * dt / dist);
  if (angle > options_.max_angular_radps * dt)
    scale = std::min(scale, options_.max_angular_radps * dt / angle);
  Eigen::Isometry3d T_next = Eigen::Isometry3d::Identity();
  T_next.translation() = T_cmd_.translation() + scale * dp;
  T_next.linear() = (Eigen::AngleAxisd(scale * dR.angle(), dR.axis()) * T_cmd_.linear()).matrix();

  std::string why;
  if (!ik_(T_next, q_cmd_, q_new_, &why)) {
    last_error_ = "no IK solution for " + frame_ + ": " + why;
    return StreamStatus::kUnreachable;
  }
  const Eigen::Isometry3d T_fk = kinematics_.fk(q_new_, frame_);
  if ((T_fk.translation() - T_next.translation()).norm() > kReachPosition_m ||
      models::rotationDistance(T_fk.linear(), T_next.linear()) > kReachRotation_rad) {
    last_error_ = "no IK solution for " + frame_ + " (closest pose off by " +
                  std::to_string((T_fk.translation() - T_next.translation()).norm() * 1e3) + " mm)";
    return StreamStatus::kUnreachable;
  }
  for (int i = 0; i < int(joints_.size()); ++i) {
    const models::JointSpec& j = joints_[i];
    if (q_new_[i] < j.position_lower || q_new_[i] > j.position_upper) {
      last_error_ =
          j.name + " would reach " + jointValue(j, q_new_[i]) + ", beyond its " +
          (q_new_[i] < j.position_lower ? "lower limit " + jointValue(j, j.position_lower)
                                        : "upper limit " + jointValue(j, j.position_upper));
      return StreamStatus::kJointLimit;
    }
    const double v = std::abs(q_new_[i] - q_cmd_[i]) / dt;
    if (v > options_.velocity_scale * j.velocity_limit) {
      last_error_ = j.name + " would move at " + jointSpeed(j, v) + ", above its limit " +
                    jointSpeed(j, options_.velocity_scale * j.velocity_limit);
      return StreamStatus::kJointLimit;
    }
  }
  const models::DeviceStatus s = device_.commandPosition(q_new_);
  if (s != models::DeviceStatus::kOk) {
    last_error_ =
        "arm command refused (" + std::string(models::toString(s)) + "): " + device_.lastError();
    return StreamStatus::kDeviceFault;
  }
  q_cmd_ = q_new_;
  T_cmd_ = T_next;
  return scale < 1.0 ? StreamStatus::kClamped : StreamStatus::kOk;
}

StreamStatus PoseStreamer::commandTwist(const Twist& twist_base) {
  if (!twist_base.allFinite()) {
    last_error_ = "the twist is not finite";
    return StreamStatus::kInvalidInput;
  }
  const double dt = options_.period_s;
  Eigen::Isometry3d T = T_cmd_;
  T.translation() += twist_base.head<3>() * dt;
  const Eigen::Vector3d w_dt = twist_base.tail<3>() * dt;
  const double a = w_dt.norm();
  if (a > 0.0) T.linear() = (Eigen::AngleAxisd(a, w_dt / a) * T_cmd_.linear()).matrix();
  return commandPose(T);
}

StreamStatus PoseStreamer::hold() {
  if (read() != StreamStatus::kOk) return StreamStatus::kDeviceFault;
  const models::DeviceStatus s = device_.commandPosition(state_.position);
  if (s != models::DeviceStatus::kOk) {
    last_error_ =
        "arm hold refused (" + std::string(models::toString(s)) + "): " + device_.lastError();
    return StreamStatus::kDeviceFault;
  }
  q_cmd_ = state_.position;
  T_cmd_ = kinematics_.fk(q_cmd_, frame_);
  return StreamStatus::kOk;
}

}  // namespace linework::servo
