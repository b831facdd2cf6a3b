// MoveP: resolve, plan, check, execute. See move_p.hpp.
#include "linework/servo/move_p.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include <linework/models/pose.hpp>
#include <linework/servo/ik.hpp>

namespace linework::servo {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

std::string describePose(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d p = T.translation() * 1e3;
  const Eigen::Vector3d rpy = models::toRpy(T.rotation()) * kRadToDeg;
  char b[200];
  std::snprintf(b, sizeof b, "(%.1f, %.1f, %.1f) mm, rpy (%.2f, %.2f, %.2f) deg", p.x(), p.y(),
                p.z(), rpy.x(), rpy.y(), rpy.z());
  return b;
}

MovePPlan refused(std::string message) {
  MovePPlan p;
  p.status = MovePStatus::kRefused;
  p.message = std::move(message);
  return p;
}

}  // namespace

Eigen::Isometry3d approachPose(double standoff_m, double roll_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.0, 0.0, -standoff_m);
  return T;
}

std::string_view toString(MovePStatus status) {
  switch (status) {
    case MovePStatus::kPlanned:
      return "planned";
    case MovePStatus::kDone:
      return "done";
    case MovePStatus::kNotSettled:
      return "not settled";
    case MovePStatus::kRefused:
      return "refused";
    case MovePStatus::kTrackingError:
      return "tracking error";
    case MovePStatus::kDeviceFault:
      return "device fault";
    case MovePStatus::kStopped:
      return "stopped";
  }
  return "unknown";
}

std::string MovePSummary::report() const {
  char b[200];
  std::snprintf(b, sizeof b, "MoveP %s: planned %.3f s, path %.1f mm %.2f deg",
                std::string(toString(status)).c_str(), planned_duration_s, path_length_m * 1e3,
                angle_rad * kRadToDeg);
  std::string s = b;
  if (!message.empty()) s += ": " + message;
  if (tracking.periods > 0) s += "; " + tracking.report(joint_names);
  return s;
}

MoveP::MoveP(const models::RobotModel& robot, const models::Environment& environment)
    : robot_(robot), environment_(environment), kinematics_(robot) {
  if (kinematics_.armDof() < 1) throw std::invalid_argument("MoveP: the robot has no arm joints");
}

Eigen::Isometry3d MoveP::resolveTarget(const MovePRequest& request) const {
  if (!environment_.hasFrame(request.instruction_frame))
    throw std::invalid_argument("MoveP: unknown instruction frame '" + request.instruction_frame +
                                "' (not an object or feature of "
                                "the Environment DB '" +
                                environment_.name() + "')");
  Eigen::VectorXd q_platform =
      request.q_platform ? *request.q_platform : kinematics_.platformPositions(robot_.state);
  if (q_platform.size() != kinematics_.platformDof())
    throw std::invalid_argument("MoveP: " + std::to_string(q_platform.size()) +
                                " platform joint positions for " +
                                std::to_string(kinematics_.platformDof()) + " platform joints");
  const Eigen::Isometry3d T_world_base = kinematics_.worldBase(q_platform);
  return T_world_base.inverse() * environment_.worldPose(request.instruction_frame) *
         request.T_frame_target;
}

MovePPlan MoveP::plan(const MovePRequest& request, ArmController& controller) const {
  if (!request.free_roll.enabled) return planFixed(request, controller, nullptr);
  const MovePRequest::FreeRoll& fr = request.free_roll;
  if (fr.samples < 1)
    return refused("MoveP refused: free_roll.samples must be >= 1, got " +
                   std::to_string(fr.samples));
  if (!(fr.margin_tolerance >= 0.0) || !std::isfinite(fr.margin_tolerance))
    return refused("MoveP refused: free_roll.margin_tolerance must be finite and >= 0");
  // The rolls nearest the requested first: 0, +d, -d, +2d, ... (file comment).
  const double d = 2.0 * M_PI / fr.samples;
  MovePPlan first;
  std::vector<MovePPlan> planned;  // in the order tried: nearest the requested roll first
  double best_margin = -INFINITY;
  for (int j = 0; j < fr.samples; ++j) {
    const int m = (j + 1) / 2;
    const double roll = j == 0 ? 0.0 : (j % 2 == 1 ? 1.0 : -1.0) * m * d;
    MovePRequest r = request;
    r.free_roll.enabled = false;
    r.T_frame_target = request.T_frame_target * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ());
    bool target_refused = false;
    MovePPlan p = planFixed(r, controller, &target_refused);
    p.roll_rad = roll;
    // A refusal that no roll can change (the request, the arm): at once.
    if (!p.ok() && !target_refused) return p;
    if (j == 0) first = p;
    if (p.ok()) {
      best_margin = std::max(best_margin, p.joint_margin);
      planned.push_back(std::move(p));
    }
  }
  // The nearest the requested roll among those within margin_tolerance of the best.
  for (MovePPlan& p : planned)
    if (p.joint_margin >= best_margin - fr.margin_tolerance) return std::move(p);
  char b[200];
  std::snprintf(b, sizeof b,
                "MoveP refused: no roll about the target's z axis is reachable (%d rolls, %g deg "
                "apart); at the requested roll: ",
                fr.samples, 360.0 / fr.samples);
  const std::string prefix = "MoveP refused: ";
  std::string reason = first.message;
  if (reason.rfind(prefix, 0) == 0) reason = reason.substr(prefix.size());
  first.message = b + reason;
  first.roll_rad = 0.0;
  return first;
}

MovePPlan MoveP::planFixed(const MovePRequest& request, ArmController& controller,
                           bool* target_refused) const {
  MovePPlan plan;
  auto refuse = [&](const std::string& why) {
    plan.status = MovePStatus::kRefused;
    plan.message = "MoveP refused: " + why;
    return plan;
  };
  const std::string frame =
      request.robot_frame.empty() ? robot_.tool.tcp_frame : request.robot_frame;
  if (frame.empty()) return refuse("no robot frame given and the Robot DB has no TCP frame");
  if (!kinematics_.hasFrame(frame)) return refuse("unknown robot frame '" + frame + "'");
  std::string why;
  if (!request.motion.isValid(&why)) return refuse("motion parameters: " + why);
  if (!(request.control_period_s > 0.0) || !std::isfinite(request.control_period_s))
    return refuse("the control period must be > 0 s");
  if (!request.T_frame_target.matrix().allFinite() ||
      !models::isRotation(request.T_frame_target.rotation(), 1e-6))
    return refuse("the target is not a finite rigid transform");
  try {
    plan.T_base_goal = resolveTarget(request);
  } catch (const std::exception& e) {
    return refuse(e.what());
  }
  if (!controller.readNow()) return refuse("cannot read the arm: " + controller.lastError());
  const Eigen::VectorXd q_start = controller.measured().position;
  plan.T_base_start = kinematics_.fk(q_start, frame);
  const std::string target_text = "target of " + frame + " in " + request.instruction_frame +
                                  " (in the arm base: " + describePose(plan.T_base_goal) + ")";
  // From here on a refusal is about this target (free_roll tries the other rolls).
  if (target_refused) *target_refused = true;

  // The goal alone: outside the workspace is refused here with the target's name; a goal
  // that needs a joint beyond its limits is left to the path check, which names the joint.
  std::string why_not;
  if (const auto analytic = AnalyticIk::create(kinematics_, frame, &why_not)) {
    Eigen::VectorXd q_goal;
    const IkSummary s = analytic->solveNearest(plan.T_base_goal, q_start, q_goal);
    if (s.status == IkStatus::kUnreachable)
      return refuse(target_text + " is out of reach: outside the arm's workspace");
  }

  return planPath(std::move(plan), frame, request.motion, request.control_period_s, q_start,
                  controller, target_text);
}

MovePPlan MoveP::planPath(MovePPlan plan, const std::string& frame,
                          const PaperMotionParameters& motion, double control_period_s,
                          const Eigen::VectorXd& q_start, ArmController& controller,
                          const std::string& target_text) const {
  auto refuse = [&](const std::string& why) {
    plan.status = MovePStatus::kRefused;
    plan.message = "MoveP refused: " + why;
    return plan;
  };
  std::string why;
  // Trajectory at the paper's average speeds, sampled at the control period.
  if (plan.trajectory.planFromPaper(plan.T_base_start, plan.T_base_goal, motion) !=
      TrajectoryStatus::kOk)
    return refuse("the trajectory could not be planned: " +
                  std::string(plan.trajectory.lastError()));
  const double dt = control_period_s;
  if (plan.trajectory.duration() / dt > 1e6)
    return refuse("the move would take more than 10^6 control periods");
  plan.path = sampleCartesianPath(plan.trajectory, frame, dt);
  plan.path.T_base_frame.back() = plan.T_base_goal;

  // IK at every control period, then the joint limits.
  why = controller.solvePath(plan.path, q_start, plan.joint_path);
  if (!why.empty()) return refuse(target_text + ": " + why);
  why = controller.checkPath(plan.joint_path);
  if (!why.empty()) return refuse(target_text + ": " + why);
  const auto& joints = controller.joints();
  for (int k = 1; k < plan.joint_path.samples(); ++k)
    for (int i = 0; i < controller.dof(); ++i)
      plan.peak_joint_speed_fraction =
          std::max(plan.peak_joint_speed_fraction,
                   std::abs(plan.joint_path.positions(i, k) - plan.joint_path.positions(i, k - 1)) /
                       dt / joints[i].velocity_limit);
  // The joint-limit margin (file comment): the smallest distance of any sample to either
  // limit, as a fraction of the joint's range.
  plan.joint_margin = INFINITY;
  for (int i = 0; i < controller.dof(); ++i) {
    const double range = joints[i].position_upper - joints[i].position_lower;
    if (!(range > 0.0) || !std::isfinite(range)) continue;
    for (int k = 0; k < plan.joint_path.samples(); ++k) {
      const double q = plan.joint_path.positions(i, k);
      const double m = std::min(q - joints[i].position_lower, joints[i].position_upper - q) / range;
      if (m < plan.joint_margin) {
        plan.joint_margin = m;
        plan.margin_joint = joints[i].name;
      }
    }
  }
  plan.status = MovePStatus::kPlanned;
  return plan;
}

MovePPlan MoveP::planPlanned(const Eigen::Isometry3d& T_base_start_planned,
                             const Eigen::Isometry3d& T_base_goal, const std::string& robot_frame,
                             const PaperMotionParameters& motion, double control_period_s,
                             double start_tolerance_m, ArmController& controller) const {
  MovePPlan plan;
  auto refuse = [&](const std::string& why) {
    plan.status = MovePStatus::kRefused;
    plan.message = "MoveP refused: " + why;
    return plan;
  };
  const std::string frame = robot_frame.empty() ? robot_.tool.tcp_frame : robot_frame;
  if (frame.empty() || !kinematics_.hasFrame(frame))
    return refuse("unknown robot frame '" + frame + "'");
  std::string why;
  if (!motion.isValid(&why)) return refuse("motion parameters: " + why);
  if (!(control_period_s > 0.0) || !std::isfinite(control_period_s))
    return refuse("the control period must be > 0 s");
  for (const Eigen::Isometry3d* T : {&T_base_start_planned, &T_base_goal})
    if (!T->matrix().allFinite() || !models::isRotation(T->rotation(), 1e-6))
      return refuse("the planned start or goal is not a finite rigid transform");
  if (!controller.readNow()) return refuse("cannot read the arm: " + controller.lastError());
  const Eigen::VectorXd q_start = controller.measured().position;
  plan.T_base_start = kinematics_.fk(q_start, frame);
  plan.T_base_goal = T_base_goal;
  const double dp = (plan.T_base_start.translation() - T_base_start_planned.translation()).norm();
  const double dr =
      Eigen::AngleAxisd(plan.T_base_start.linear().transpose() * T_base_start_planned.linear())
          .angle();
  // The angle tolerance is the position one over a 1 m lever.
  if (dp > start_tolerance_m || dr > start_tolerance_m) {
    char b[160];
    std::snprintf(b, sizeof b,
                  "the move was planned from %.4f mm, %.4f deg away from where the arm is",
                  dp * 1e3, dr * kRadToDeg);
    return refuse(std::string(b) + ": the planner's Robot DB is out of step");
  }
  return planPath(
      std::move(plan), frame, motion, control_period_s, q_start, controller,
      "planned target of " + frame + " (in the arm base: " + describePose(plan.T_base_goal) + ")");
}

MovePSummary MoveP::execute(const MovePPlan& plan, ArmController& controller,
                            const std::function<bool()>& wait_next_period) const {
  MovePSummary summary;
  summary.T_base_goal = plan.T_base_goal;
  summary.planned_duration_s = plan.trajectory.duration();
  summary.path_length_m = plan.trajectory.pathLength_m();
  summary.angle_rad = plan.trajectory.angle_rad();
  if (!plan.ok()) {
    summary.status = MovePStatus::kRefused;
    summary.message = plan.message.empty() ? "MoveP refused: the plan is not valid" : plan.message;
    return summary;
  }
  std::string why;
  if (!controller.loadSolved(plan.path, plan.joint_path, &why)) {
    summary.status = MovePStatus::kRefused;
    summary.message = "MoveP refused: " + why;
    return summary;
  }
  const ControlStatus s = controller.run(wait_next_period);
  summary.tracking = controller.tracking();
  summary.joint_names = controller.jointNames();
  switch (s) {
    case ControlStatus::kDone:
      summary.status = summary.tracking.settled ? MovePStatus::kDone : MovePStatus::kNotSettled;
      break;
    case ControlStatus::kTrackingError:
      summary.status = MovePStatus::kTrackingError;
      summary.message = controller.lastError();
      break;
    case ControlStatus::kDeviceFault:
      summary.status = MovePStatus::kDeviceFault;
      summary.message = controller.lastError();
      break;
    default:
      summary.status = MovePStatus::kStopped;
      break;
  }
  return summary;
}

MovePSummary MoveP::run(const MovePRequest& request, ArmController& controller,
                        const std::function<bool()>& wait_next_period) const {
  return execute(plan(request, controller), controller, wait_next_period);
}

}  // namespace linework::servo
