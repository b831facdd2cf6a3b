// Arm controller: limit checks, the periodic joint streamer, Cartesian paths through the
// IK. See arm_controller.hpp.
#include "linework/servo/arm_controller.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <span>
#include <stdexcept>

#include <linework/models/pose.hpp>
#include <linework/servo/ik.hpp>
#include <linework/servo/trajectory.hpp>

#include "arm_controller_ik.hpp"

namespace linework::servo {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

/// A joint position in the unit people read: "66.20 deg" or "0.1234 m".
std::string position(const models::JointSpec& j, double v) {
  return j.type == models::JointType::revolute ? fmt("%.3f deg", v * kRadToDeg) : fmt("%.4f m", v);
}
std::string velocity(const models::JointSpec& j, double v) {
  return j.type == models::JointType::revolute ? fmt("%.2f deg/s", v * kRadToDeg)
                                               : fmt("%.4f m/s", v);
}

}  // namespace

std::string_view toString(ControlStatus status) {
  switch (status) {
    case ControlStatus::kIdle:
      return "idle";
    case ControlStatus::kRunning:
      return "running";
    case ControlStatus::kSettling:
      return "settling";
    case ControlStatus::kDone:
      return "done";
    case ControlStatus::kTrackingError:
      return "tracking error";
    case ControlStatus::kDeviceFault:
      return "device fault";
  }
  return "unknown";
}

bool JointControllerOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(velocity_scale > 0.0 && velocity_scale <= 1.0))
    return fail("velocity_scale must be in (0, 1], got " + fmt("%g", velocity_scale));
  if (!(start_tolerance > 0.0)) return fail("start_tolerance must be > 0");
  if (!(max_tracking_error > 0.0)) return fail("max_tracking_error must be > 0");
  if (!(settle_tolerance > 0.0)) return fail("settle_tolerance must be > 0");
  if (!(settle_velocity > 0.0)) return fail("settle_velocity must be > 0");
  if (!(settle_timeout_s >= 0.0 && std::isfinite(settle_timeout_s)))
    return fail("settle_timeout_s must be finite and >= 0");
  if (lead_periods < 0) return fail("lead_periods must be >= 0");
  return true;
}

bool ArmControllerOptions::isValid(std::string* why) const {
  if (!joint.isValid(why)) return false;
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(max_ik_step_rad > 0.0)) return fail("max_ik_step_rad must be > 0");
  if (!(reach_position_tolerance_m > 0.0)) return fail("reach_position_tolerance_m must be > 0");
  if (!(reach_rotation_tolerance_rad > 0.0))
    return fail("reach_rotation_tolerance_rad must be > 0");
  return true;
}

std::string TrackingReport::report(const std::vector<std::string>& joint_names) const {
  std::string joint = max_error_joint >= 0 && max_error_joint < int(joint_names.size())
                          ? joint_names[max_error_joint]
                          : "joint " + std::to_string(max_error_joint);
  char b[320];
  std::snprintf(b, sizeof b,
                "%.3f s (%d periods), max joint error %.4g mrad (%s at %.3f s), final %.4g urad%s",
                duration_s, periods, max_error * 1e3, joint.c_str(), max_error_time_s,
                final_error * 1e6, settled ? ", settled" : ", NOT settled");
  std::string s = b;
  if (std::isfinite(final_position_error_m)) {
    std::snprintf(b, sizeof b, ", final pose error %.4f mm %.5f deg", final_position_error_m * 1e3,
                  final_rotation_error_rad * kRadToDeg);
    s += b;
  }
  return s;
}

// ---------------------------------------------------------------------------------------

JointGroupController::JointGroupController(std::vector<models::JointSpec> joints,
                                           models::Arm& device,
                                           const JointControllerOptions& options)
    : joints_(std::move(joints)), device_(device), options_(options) {
  std::string why;
  if (!options_.isValid(&why)) throw std::invalid_argument("joint controller options: " + why);
  const std::vector<std::string>& names = device_.jointNames();
  if (int(names.size()) != device_.dof() || device_.dof() != int(joints_.size()))
    throw std::invalid_argument("joint controller: the device has " +
                                std::to_string(device_.dof()) + " joints, the model " +
                                std::to_string(joints_.size()));
  for (size_t i = 0; i < joints_.size(); ++i) {
    if (!joints_[i].movable())
      throw std::invalid_argument("joint controller: joint '" + joints_[i].name + "' is fixed");
    if (names[i] != joints_[i].name)
      throw std::invalid_argument("joint controller: device joint " + std::to_string(i) + " is '" +
                                  names[i] + "', the model's is '" + joints_[i].name + "'");
  }
  const int n = dof();
  state_.position = Eigen::VectorXd::Zero(n);
  state_.velocity = Eigen::VectorXd::Zero(n);
  state_.effort = Eigen::VectorXd::Zero(n);
  command_ = Eigen::VectorXd::Zero(n);
  last_error_.reserve(256);
}

std::vector<std::string> JointGroupController::jointNames() const {
  std::vector<std::string> n;
  for (const auto& j : joints_) n.push_back(j.name);
  return n;
}

std::string JointGroupController::checkPath(const JointPath& path) const {
  const int n = dof();
  if (!(path.period_s > 0.0) || !std::isfinite(path.period_s))
    return "the path's period must be > 0 s, got " + fmt("%g", path.period_s);
  if (path.positions.rows() != n)
    return "the path has " + std::to_string(path.positions.rows()) + " joints, the group " +
           std::to_string(n);
  if (path.samples() < 1) return "the path has no samples";
  for (int k = 0; k < path.samples(); ++k) {
    const double t = k * path.period_s;
    for (int i = 0; i < n; ++i) {
      const models::JointSpec& j = joints_[i];
      const double q = path.positions(i, k);
      if (!std::isfinite(q)) return j.name + " has a non-finite target at t = " + fmt("%.3f s", t);
      // 1e-12: the rounding of a path that touches a limit exactly.
      if (q > j.position_upper + 1e-12)
        return j.name + " would reach " + position(j, q) + ", beyond its upper limit " +
               position(j, j.position_upper) + " at t = " + fmt("%.3f s", t) + " (sample " +
               std::to_string(k) + ")";
      if (q < j.position_lower - 1e-12)
        return j.name + " would reach " + position(j, q) + ", beyond its lower limit " +
               position(j, j.position_lower) + " at t = " + fmt("%.3f s", t) + " (sample " +
               std::to_string(k) + ")";
      if (k > 0) {
        const double v = (q - path.positions(i, k - 1)) / path.period_s;
        const double vmax = options_.velocity_scale * j.velocity_limit;
        // Relative slack 1e-9: a trajectory planned exactly at the limit.
        if (std::abs(v) > vmax * (1.0 + 1e-9))
          return j.name + " would move at " + velocity(j, std::abs(v)) +
                 ", above its velocity limit " + velocity(j, vmax) +
                 (options_.velocity_scale < 1.0
                      ? fmt(" (%.0f%% of the joint's)", 100.0 * options_.velocity_scale)
                      : std::string()) +
                 " at t = " + fmt("%.3f s", t) + " (sample " + std::to_string(k) + ")";
      }
    }
  }
  return "";
}

bool JointGroupController::readNow() {
  const models::DeviceStatus s = device_.read(state_);
  if (s != models::DeviceStatus::kOk) {
    last_error_ = "reading the " + std::string(toString(s)) + " device: " + device_.lastError();
    return false;
  }
  return true;
}

bool JointGroupController::load(const JointPath& path, std::string* why) {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  std::string problem = checkPath(path);
  if (!problem.empty()) return fail(problem);
  if (!readNow()) return fail(last_error_);
  for (int i = 0; i < dof(); ++i) {
    const double d = std::abs(path.positions(i, 0) - state_.position[i]);
    if (d > options_.start_tolerance)
      return fail("the path starts " + position(joints_[i], d) + " away from the present " +
                  "position of " + joints_[i].name + " (" +
                  position(joints_[i], state_.position[i]) + " measured, " +
                  position(joints_[i], path.positions(i, 0)) + " at the start)");
  }
  path_ = path;
  ++motion_id_;
  index_ = 0;
  settle_time_s_ = 0.0;
  report_ = TrackingReport{};
  status_ = ControlStatus::kRunning;
  return true;
}

ControlStatus JointGroupController::update() {
  if (status_ != ControlStatus::kRunning && status_ != ControlStatus::kSettling) {
    return status_;
  }
  const models::DeviceStatus rs = device_.read(state_);
  if (rs != models::DeviceStatus::kOk) {
    last_error_ = device_.lastError();  // fault path: may allocate
    status_ = ControlStatus::kDeviceFault;
    return status_;
  }
  const int n = dof();
  const int last = path_.samples() - 1;
  const int k = index_ < last ? index_ : last;
  const double t = report_.periods * path_.period_s;
  double worst = 0.0;
  int worst_joint = 0;
  for (int i = 0; i < n; ++i) {
    const double e = std::abs(state_.position[i] - path_.positions(i, k));
    if (e > worst) {
      worst = e;
      worst_joint = i;
    }
  }
  if (worst > report_.max_error) {
    report_.max_error = worst;
    report_.max_error_joint = worst_joint;
    report_.max_error_time_s = t;
  }
  ++report_.periods;
  report_.duration_s = report_.periods * path_.period_s;
  if (worst > options_.max_tracking_error) {
    command_ = state_.position;
    device_.commandPosition(command_);
    last_error_ = "tracking error above the limit";  // fits the reserved buffer
    status_ = ControlStatus::kTrackingError;
    report_.final_error = worst;
    return status_;
  }

  if (index_ < last) {
    ++index_;
    status_ = ControlStatus::kRunning;
  } else {
    // On the last sample: settle.
    status_ = ControlStatus::kSettling;
    double speed = 0.0;
    for (int i = 0; i < n; ++i) speed = std::max(speed, std::abs(state_.velocity[i]));
    report_.final_error = worst;
    const bool at_rest = worst <= options_.settle_tolerance && speed <= options_.settle_velocity;
    if (at_rest || settle_time_s_ >= options_.settle_timeout_s) {
      report_.settled = at_rest;
      status_ = ControlStatus::kDone;
      return status_;
    }
    settle_time_s_ += path_.period_s;
  }
  command_ = path_.positions.col(std::min(index_ + options_.lead_periods, last));
  if (device_.commandPosition(command_) != models::DeviceStatus::kOk) {
    last_error_ = device_.lastError();  // fault path: may allocate
    status_ = ControlStatus::kDeviceFault;
  }
  return status_;
}

void JointGroupController::stop() {
  if (readNow()) {
    command_ = state_.position;
    device_.commandPosition(command_);
  }
  status_ = ControlStatus::kIdle;
}

ControlStatus JointGroupController::run(const std::function<bool()>& wait_next_period) {
  for (;;) {
    const ControlStatus s = update();
    if (s != ControlStatus::kRunning && s != ControlStatus::kSettling) return s;
    if (!wait_next_period()) {
      stop();
      return status_;
    }
  }
}

void JointGroupController::storeState(models::RobotModel& robot) const {
  for (int i = 0; i < dof(); ++i) robot.state.positions[joints_[i].name] = state_.position[i];
}

// ---------------------------------------------------------------------------------------

bool JointMoveOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(velocity_scale > 0.0 && velocity_scale <= 1.0))
    return fail("velocity_scale must be in (0, 1], got " + fmt("%g", velocity_scale));
  if (!(accel_time_s > 0.0 && std::isfinite(accel_time_s)))
    return fail("accel_time_s must be finite and > 0");
  if (!(jerk_time_s > 0.0 && std::isfinite(jerk_time_s)))
    return fail("jerk_time_s must be finite and > 0");
  return true;
}

std::string planJointMove(const std::vector<models::JointSpec>& joints,
                          const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to,
                          double period_s, const JointMoveOptions& options, JointPath& path) {
  std::string why;
  if (!options.isValid(&why)) return "joint move options: " + why;
  const int n = int(joints.size());
  if (n < 1 || n > kMaxDof)
    return "a joint move needs 1 to " + std::to_string(kMaxDof) + " joints, got " +
           std::to_string(n);
  if (q_from.size() != n || q_to.size() != n)
    return "the joint move has " + std::to_string(q_to.size()) + " targets for " +
           std::to_string(n) + " joints";
  if (!(period_s > 0.0) || !std::isfinite(period_s))
    return "the period must be > 0 s, got " + fmt("%g", period_s);
  std::array<DofState, kMaxDof> start{};
  std::array<double, kMaxDof> target{};
  std::array<DofLimits, kMaxDof> limits{};
  for (int i = 0; i < n; ++i) {
    const models::JointSpec& j = joints[i];
    const double q = q_to[i];
    if (!std::isfinite(q) || !std::isfinite(q_from[i]))
      return j.name + ": the move's start or target is not finite";
    if (q > j.position_upper)
      return j.name + " target " + position(j, q) + " is beyond its upper limit " +
             position(j, j.position_upper);
    if (q < j.position_lower)
      return j.name + " target " + position(j, q) + " is beyond its lower limit " +
             position(j, j.position_lower);
    start[i].position = q_from[i];
    target[i] = q;
    limits[i].max_velocity = options.velocity_scale * j.velocity_limit;
    limits[i].max_acceleration = limits[i].max_velocity / options.accel_time_s;
    limits[i].max_jerk = limits[i].max_acceleration / options.jerk_time_s;
  }
  TrajectoryPlanner planner;
  JerkLimitedTrajectory trajectory;
  const TrajectoryStatus s = planner.plan(std::span<const DofState>(start.data(), n),
                                          std::span<const double>(target.data(), n),
                                          std::span<const DofLimits>(limits.data(), n), trajectory);
  if (s != TrajectoryStatus::kOk)
    return "the joint move could not be planned: " + std::string(planner.lastError());
  path = sampleJointPath(trajectory, period_s);
  path.positions.col(path.samples() - 1) = q_to;
  return "";
}

JointPath sampleJointPath(const JerkLimitedTrajectory& trajectory, double period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s))
    throw std::invalid_argument("sampleJointPath: the period must be > 0 s, got " +
                                fmt("%g", period_s));
  const int n = trajectory.dof();
  if (n < 1) throw std::invalid_argument("sampleJointPath: the trajectory is empty");
  const int samples = int(std::ceil(trajectory.duration() / period_s - 1e-9)) + 1;
  JointPath path;
  path.period_s = period_s;
  path.positions.resize(n, samples);
  std::array<double, kMaxDof> p{};
  for (int k = 0; k < samples; ++k) {
    trajectory.sample(k * period_s, std::span<double>(p.data(), n), {}, {});
    for (int i = 0; i < n; ++i) path.positions(i, k) = p[i];
  }
  return path;
}

CartesianPath sampleCartesianPath(const CartesianTrajectory& trajectory, const std::string& frame,
                                  double period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s))
    throw std::invalid_argument("sampleCartesianPath: the period must be > 0 s, got " +
                                fmt("%g", period_s));
  const double samples_d = std::ceil(trajectory.duration() / period_s - 1e-9) + 1;
  if (!(samples_d <= 1e7))
    throw std::invalid_argument("sampleCartesianPath: more than 10^7 samples");
  const int samples = int(samples_d);
  CartesianPath path;
  path.frame = frame;
  path.period_s = period_s;
  path.T_base_frame.reserve(samples);
  CartesianSample sample;
  for (int k = 0; k < samples; ++k) {
    trajectory.sample(k * period_s, sample);
    path.T_base_frame.push_back(sample.T_base_tool);
  }
  path.T_base_frame.back() = trajectory.goal();
  return path;
}

std::vector<models::JointSpec> armJoints(const models::RobotModel& robot) {
  std::vector<models::JointSpec> j;
  for (const auto& s : robot.arm.joints)
    if (s.movable()) j.push_back(s);
  return j;
}

std::vector<models::JointSpec> platformJoints(const models::RobotModel& robot) {
  std::vector<models::JointSpec> j;
  for (const auto& s : robot.platform.joints)
    if (s.movable()) j.push_back(s);
  return j;
}

ArmController::ArmController(const models::RobotModel& robot, models::Arm& device,
                             const ArmControllerOptions& options)
    : JointGroupController(armJoints(robot), device, options.joint),
      kinematics_(robot),
      arm_options_(options) {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument("arm controller options: " + why);
}

IkFunction makeDefaultIk(const models::RobotModel& robot, const std::string& frame) {
  return detail::makeIk(robot, frame);
}

std::string ArmController::solvePath(const CartesianPath& path, const Eigen::VectorXd& q_start,
                                     JointPath& joint_path, const IkFunction& ik_in) const {
  if (!kinematics_.hasFrame(path.frame)) return "unknown robot frame '" + path.frame + "'";
  if (!(path.period_s > 0.0)) return "the path's period must be > 0 s";
  if (path.T_base_frame.empty()) return "the Cartesian path has no samples";
  if (q_start.size() != dof())
    return "the start has " + std::to_string(q_start.size()) + " joints, the arm " +
           std::to_string(dof());
  const IkFunction ik = ik_in ? ik_in : makeDefaultIk(kinematics_.model(), path.frame);
  const int N = int(path.T_base_frame.size());
  joint_path.period_s = path.period_s;
  joint_path.positions.resize(dof(), N);
  Eigen::VectorXd seed = q_start, q(dof());
  for (int k = 0; k < N; ++k) {
    const Eigen::Isometry3d& T = path.T_base_frame[k];
    const double t = k * path.period_s;
    const Eigen::Vector3d p_mm = T.translation() * 1e3;
    auto where = [&] {
      char b[160];
      std::snprintf(b, sizeof b, "pose %d (t = %.3f s) of %s at (%.1f, %.1f, %.1f) mm", k, t,
                    path.frame.c_str(), p_mm.x(), p_mm.y(), p_mm.z());
      return std::string(b);
    };
    std::string why;
    if (!ik(T, seed, q, &why)) return where() + " is out of reach: " + why;
    const Eigen::Isometry3d T_fk = kinematics_.fk(q, path.frame);
    const double dp = (T_fk.translation() - T.translation()).norm();
    const double dr = models::rotationDistance(T_fk.rotation(), T.rotation());
    if (dp > arm_options_.reach_position_tolerance_m ||
        dr > arm_options_.reach_rotation_tolerance_rad)
      return where() + " is out of reach: the closest pose found is " + fmt("%.3f mm", dp * 1e3) +
             " and " + fmt("%.4f deg", dr * kRadToDeg) + " away";
    for (int i = 0; i < dof(); ++i) {
      const double step = std::abs(q[i] - seed[i]);
      if (step > arm_options_.max_ik_step_rad) {
        const models::JointSpec& j = joints()[i];
        return "IK discontinuity at " + where() + ": " + j.name + " jumps " + position(j, step) +
               " in one period (" + position(j, seed[i]) + " to " + position(j, q[i]) +
               "): a branch change or a pass near a singularity";
      }
    }
    joint_path.positions.col(k) = q;
    seed = q;
  }
  return "";
}

bool ArmController::loadCartesian(const CartesianPath& path, std::string* why,
                                  const IkFunction& ik) {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!readNow()) return fail(lastError());
  JointPath joint_path;
  const std::string problem = solvePath(path, measured().position, joint_path, ik);
  if (!problem.empty()) return fail(problem);
  return loadSolved(path, joint_path, why);
}

bool ArmController::loadSolved(const CartesianPath& path, const JointPath& joint_path,
                               std::string* why) {
  if (path.T_base_frame.empty() || !kinematics_.hasFrame(path.frame)) {
    if (why) *why = "the Cartesian path is empty or its frame '" + path.frame + "' is unknown";
    return false;
  }
  if (!load(joint_path, why)) return false;
  cartesian_motion_ = motionId();
  cartesian_frame_ = path.frame;
  T_base_goal_ = path.T_base_frame.back();
  return true;
}

bool ArmController::moveJoints(const Eigen::VectorXd& q_target, double period_s, std::string* why,
                               const JointMoveOptions& move) {
  if (!readNow()) {
    if (why) *why = lastError();
    return false;
  }
  JointPath path;
  const std::string problem =
      planJointMove(joints(), measured().position, q_target, period_s, move, path);
  if (!problem.empty()) {
    if (why) *why = problem;
    return false;
  }
  return load(path, why);
}

Eigen::Isometry3d ArmController::measuredPose(const std::string& frame) const {
  return kinematics_.fk(measured().position, frame);
}

TrackingReport ArmController::tracking() const {
  TrackingReport r = JointGroupController::tracking();
  if (cartesian_motion_ == motionId() && r.periods > 0) {
    const Eigen::Isometry3d T = measuredPose(cartesian_frame_);
    r.final_position_error_m = (T.translation() - T_base_goal_.translation()).norm();
    r.final_rotation_error_rad = models::rotationDistance(T.rotation(), T_base_goal_.rotation());
  }
  return r;
}

}  // namespace linework::servo

namespace linework::servo::detail {

// The closed-form solver's solution nearest the seed when the arm has a spherical wrist
// (exact, no branch change: solveNearest minimises the joint-time distance to the seed).
// When every solution is outside the limits, or without a closed form, damped least
// squares on the geometric Jacobian (base frame) from the seed, without joint limits:
// the continuous continuation of the path, whose limit violation the controller's
// checkPath then names. DLS stops at 1e-12 (m + rad) or after 200 iterations.
IkFunction makeIk(const models::RobotModel& robot, const std::string& frame) {
  auto kin = std::make_shared<models::Kinematics>(robot);
  std::string why_not;
  std::shared_ptr<AnalyticIk> analytic;
  if (auto a = AnalyticIk::create(*kin, frame, &why_not))
    analytic = std::make_shared<AnalyticIk>(*a);
  return [kin, frame, analytic](const Eigen::Isometry3d& T, const Eigen::VectorXd& q_seed,
                                Eigen::VectorXd& q, std::string* why) {
    if (analytic) {
      const IkSummary s = analytic->solveNearest(T, q_seed, q);
      if (s.solved()) return true;
      if (s.status == IkStatus::kUnreachable) {
        if (why) *why = "outside the arm's workspace (no IK solution even without joint limits)";
        return false;
      }
      if (s.status == IkStatus::kInvalidInput) {
        if (why) *why = "invalid IK input (not finite)";
        return false;
      }
      // kOutsideLimits: find the continuous solution beyond the limits below.
    }
    q = q_seed;
    double err = 0.0;
    for (int it = 0; it < 200; ++it) {
      const Eigen::Isometry3d F = kin->fk(q, frame);
      Eigen::Matrix<double, 6, 1> e;
      e.head<3>() = T.translation() - F.translation();
      e.tail<3>() = models::toRotationVector(T.rotation() * F.rotation().transpose());
      err = e.norm();
      if (err < 1e-12) return true;
      const Eigen::Matrix<double, 6, Eigen::Dynamic> J = kin->jacobian(q, frame);
      const double lambda2 = err > 1e-3 ? 1e-4 : 1e-12;
      const Eigen::Matrix<double, 6, 6> A =
          J * J.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
      q += J.transpose() * A.ldlt().solve(e);
    }
    if (err < 1e-9) return true;
    if (why) {
      char b[160];
      std::snprintf(b, sizeof b, "no IK solution near the previous joints (residual %.3g)", err);
      *why = b;
    }
    return false;
  };
}

}  // namespace linework::servo::detail
