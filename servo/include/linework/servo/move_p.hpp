// MoveP: move a robot frame (the tool, or the bolt tip) to a pose given in the frame of
// an Environment DB object or feature — the paper's "instruction coordinate", e.g.
// Hole_RoadSide_CrossArm — along the Cartesian line + slerp trajectory with one
// jerk-limited time law (cartesian_trajectory.hpp), checked completely before the arm
// moves, then executed by the arm controller (arm_controller.hpp).
//
// ## Frames
//
// The request gives T_frame_target: the pose of the moved robot frame F (default the
// TCP frame, RobotModel::tool.tcp_frame) in the instruction frame I (an Environment DB
// object or feature name, or "world"), SI (the task sheet's cm are converted by its
// parser). The target in the arm base frame is
//
//   T_base_target = T_world_base(q_platform)^-1 * T_world_I * T_I_target
//
// with T_world_I = Environment::worldPose(I) and T_world_base from the Robot DB's
// kinematics at the platform joints (the request's, else the Robot DB's present state;
// after a platform move pass VehicleController::measured().position). The Environment
// DB's own T_world_robot_base (where the scene assumes the base) is not used: the robot's
// kinematics is the authority. With the default DBs the arm base is the world origin
// (lw6_boom at boom_slew 0, boom_lift 7.7 m; the scene's T_world_robot_base is the
// identity too; tested).
//
// ## "2 cm above the hole with the bolt axis on the hole axis"
//
// A hole feature's frame has its origin at the centre of the entry circle and z along
// the hole axis into the material (environment.hpp); the bolt tip frame (the held
// object's tip_frame, "bolt_tip") has its origin at the centre of the tip face and z
// along the bolt axis out of the tip. So servoing F = bolt_tip to
//
//   T_hole_tip = [Rz(roll), (0, 0, -standoff)]        (approachPose)
//
// puts the tip on the hole axis, `standoff` before the entry, with the bolt axis on the
// hole axis and pointing into the hole; roll about the common axis is free (0 keeps the
// bolt frame's x on the hole's x). The TCP frame "tool" (centre of the bolt head) lies
// on the same axis 60 mm behind the tip, so servoing it to T_hole_tip * T_tip_tool
// is equivalent; the tip frame says what is meant directly, so it is the one to use.
//
// ## A free roll about the target's z axis (MovePRequest::free_roll)
//
// The bolt is axisymmetric, so the roll of the approach pose is the planner's choice. The
// roll does not move the wrist centre of the goal (the bolt axis is the flange axis), but
// it sets joint_4 and joint_6 at the goal and, through the slerp of the orientation, the
// tool axis and so the wrist centre along the path: a target refused at one roll because
// a joint (e.g. the folded joint_3, 60 of its 65 deg at the ready pose) would pass its
// limit on the way can be reachable at another. With free_roll.enabled, plan() tries the
// targets T_frame_target * Rz(phi_j), j = 0 .. N-1 (N = free_roll.samples), the rolls
// phi_j = 0, +d, -d, +2d, ... (d = 360 deg / N, nearest the requested first, all in
// (-180, 180]), plans each completely (every check above) and scores a plan by its
// joint-limit margin
//
//   margin = min over the arm joints i and path samples k of
//            min(q_ik - lower_i, upper_i - q_ik) / (upper_i - lower_i)
//
// (a fraction of each joint's range, so revolute and prismatic joints compare; the start
// sample is included: the margin cannot be better than where the arm is). Rolls whose
// margin is within free_roll.margin_tolerance of the best are equivalent and the one
// nearest the requested roll is taken (so a target that was fine at the requested roll
// keeps it unless another roll is clearly better; a large roll costs time at the paper's
// angular velocity). The plan reports the roll and margin taken (MovePPlan::roll_rad,
// joint_margin, margin_joint). When no roll can be planned the refusal says so and gives
// the requested roll's reason: "MoveP refused: no roll about the target's z axis is
// reachable (N rolls, d deg apart); at the requested roll: <reason>". Without free_roll
// the margin and joint are reported too, roll_rad = 0.
//
// ## Checks (refused with the reason, nothing moves)
//
//  - the request: known instruction frame, known robot frame, valid motion parameters
//    (PaperMotionParameters::isValid), control period > 0;
//  - the goal alone (arms with a closed-form IK): AnalyticIk::solveNearest; outside the
//    workspace is refused as "MoveP refused: target of <F> in <I> (in the arm base: <pose>)
//    is out of reach: outside the arm's workspace". A goal whose only solutions lie beyond
//    a joint limit is left to the path check, which names the joint;
//  - the whole path at the control period: ArmController::solvePath (reachability, IK
//    continuity) and checkPath (joint positions, joint velocities), whose messages name
//    the pose or the joint, its limit and the value.
//
// The move's speed is the paper's: average velocity [cm/s] and angular velocity [deg/s]
// (limitsFromPaper); a request whose joint speeds would exceed the joint limits is
// refused, not slowed down. The paper's sampling time [ms] is the period of its position
// table (CartesianTrajectory::samplePositionTable); the arm controller samples the same
// time law at its own control period (MovePRequest::control_period_s, 10 ms by default)
// and solves the IK at every one of those samples.
//
// ## Accuracy (bench/servo_move_p_bench.cpp)
//
// With the simulated robot equal to its model, the bolt tip ends within micrometres of the
// target (the controller settles every joint to 2e-6 rad): far inside the 0.5 mm
// and 0.1 deg. A real or perturbed robot ends where its model errors put it; closing that
// gap is MoveVF's job.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/environment.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/arm_controller.hpp>
#include <linework/servo/cartesian_trajectory.hpp>

namespace linework::servo {

struct MovePRequest {
  std::string instruction_frame = "world";  ///< Environment DB object/feature, or "world".
  Eigen::Isometry3d T_frame_target = Eigen::Isometry3d::Identity();  ///< F in I, SI.
  std::string robot_frame;         ///< F; "" = the Robot DB's TCP frame.
  PaperMotionParameters motion;    ///< cm/s, deg/s, ms (the paper's Table II units).
  double control_period_s = 0.01;  ///< The arm controller's period.
  /// Platform joints for T_world_base; empty = the Robot DB's present state.
  std::optional<Eigen::VectorXd> q_platform;
  /// The roll of the target about its own z axis is free (file comment, "A free roll").
  struct FreeRoll {
    bool enabled = false;
    int samples = 24;  ///< Rolls tried over one turn (15 deg apart), >= 1.
    /// Rolls whose margin is this close to the best (fraction of a joint's range) are
    /// equivalent; the one nearest the requested roll is taken. >= 0.
    double margin_tolerance = 0.01;
  } free_roll;
};

/// T_hole_tip for "standoff before the hole entry, bolt axis on the hole axis" (see the
/// file comment); roll about the hole axis in rad.
Eigen::Isometry3d approachPose(double standoff_m, double roll_rad = 0.0);

enum class MovePStatus {
  kPlanned,        ///< plan() succeeded.
  kDone,           ///< Executed and settled.
  kNotSettled,     ///< Executed; the arm did not come to rest within the timeout.
  kRefused,        ///< A check failed; nothing moved (message says why).
  kTrackingError,  ///< Aborted during the motion (controller's limit).
  kDeviceFault,    ///< The arm device failed.
  kStopped,        ///< The wait callback asked to stop.
};
std::string_view toString(MovePStatus status);

struct MovePPlan {
  MovePStatus status = MovePStatus::kRefused;
  std::string message;  ///< The refusal reason; "" when planned.
  Eigen::Isometry3d T_base_start = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_goal = Eigen::Isometry3d::Identity();
  CartesianTrajectory trajectory;
  CartesianPath path;    ///< The trajectory sampled at the control period.
  JointPath joint_path;  ///< IK of every sample.
  /// Largest |dq/dt| / v_max over the joints and periods (<= velocity_scale when planned).
  double peak_joint_speed_fraction = 0.0;
  /// The roll about the target's z axis added to T_frame_target, rad (free_roll; else 0).
  double roll_rad = 0.0;
  /// The path's joint-limit margin (file comment: a fraction of the joint's range) and
  /// the joint that sets it (when planned).
  double joint_margin = 0.0;
  std::string margin_joint;
  bool ok() const { return status == MovePStatus::kPlanned; }
};

struct MovePSummary {
  MovePStatus status = MovePStatus::kRefused;
  std::string message;
  double planned_duration_s = 0.0;
  double path_length_m = 0.0;
  double angle_rad = 0.0;
  Eigen::Isometry3d T_base_goal = Eigen::Isometry3d::Identity();
  TrackingReport tracking;               ///< With the model-FK Cartesian error of the final pose.
  std::vector<std::string> joint_names;  ///< The arm's, for the report.
  /// One line: status, duration, path, tracking.
  std::string report() const;
};

class MoveP {
 public:
  /// Copies what it needs. Throws std::invalid_argument when the robot has no arm.
  MoveP(const models::RobotModel& robot, const models::Environment& environment);

  /// T_base_target of the request (file comment). Throws std::invalid_argument naming an
  /// unknown instruction frame or a platform vector of the wrong size.
  Eigen::Isometry3d resolveTarget(const MovePRequest& request) const;

  /// Plans and checks the move from the controller's measured position (reads the arm;
  /// no motion); with request.free_roll, the roll with the most joint-limit margin (file
  /// comment). Never throws for a bad request: status kRefused with the reason.
  MovePPlan plan(const MovePRequest& request, ArmController& controller) const;

  /// The arm controller's side of a move that the motion planner planned with plan(): the
  /// same trajectory (the planned start and goal of `robot_frame` in the arm base, the
  /// paper's speeds), sampled at `control_period_s` and solved by IK from the measured
  /// position, with the path checks of plan(); no target is resolved again, no roll is
  /// searched. Refused (nothing moves) when the arm is more than start_tolerance_m (and
  /// as many radians) from the planned start: "... the planner's Robot DB is out of step".
  MovePPlan planPlanned(const Eigen::Isometry3d& T_base_start_planned,
                        const Eigen::Isometry3d& T_base_goal, const std::string& robot_frame,
                        const PaperMotionParameters& motion, double control_period_s,
                        double start_tolerance_m, ArmController& controller) const;

  /// Loads a plan into the controller and runs it (controller.run(wait_next_period)).
  MovePSummary execute(const MovePPlan& plan, ArmController& controller,
                       const std::function<bool()>& wait_next_period) const;

  /// plan() then execute().
  MovePSummary run(const MovePRequest& request, ArmController& controller,
                   const std::function<bool()>& wait_next_period) const;

  const models::Environment& environment() const { return environment_; }

 private:
  /// plan() of the request's own target; *target_refused (if given) = true when the
  /// refusal comes from the target (reach, path, limits), not from the request or the arm.
  MovePPlan planFixed(const MovePRequest& request, ArmController& controller,
                      bool* target_refused) const;
  /// The trajectory from plan.T_base_start to plan.T_base_goal, its samples, their IK from
  /// q_start and the path checks; refusals name `target_text`.
  MovePPlan planPath(MovePPlan plan, const std::string& frame, const PaperMotionParameters& motion,
                     double control_period_s, const Eigen::VectorXd& q_start,
                     ArmController& controller, const std::string& target_text) const;

  models::RobotModel robot_;
  models::Environment environment_;
  models::Kinematics kinematics_;
};

}  // namespace linework::servo
