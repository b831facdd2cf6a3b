// Arm controller (the paper's "arm controller": inverse kinematics, joint servo, Robot DB
// update) on the hardware interface models::Arm (sim/ or a real driver).
//
// ## What it does
//
// A motion is a joint path sampled at the control period dt: column k of a
// dof x N matrix is the joint target for time t_k = k dt after the start. A Cartesian
// path (poses of a robot frame in the arm base frame, sampled at dt) is turned into a
// joint path first by running the inverse kinematics at EVERY control period, each
// solve seeded with (and the nearest solution to) the previous period's joints, so the
// arm never changes IK branch along a path. Everything is checked BEFORE the arm moves
// (load*()); a path that would violate a limit is refused whole with the reason, never
// clipped:
//
//  - reachability: every Cartesian sample must have an IK solution within the solver's
//    tolerance; else "pose k (t = ... s) of <frame> at (x, y, z) mm is out of reach: ...";
//  - joint positions: lower <= q <= upper for every joint and sample; else
//    "<joint> would reach <value> deg, beyond its upper limit <limit> deg at t = ... s";
//  - joint velocities: |q_k+1 - q_k| / dt <= velocity_scale * v_max; else
//    "<joint> would move at <v> deg/s, above its velocity limit <limit> deg/s at t = ... s";
//  - continuity: an IK step of more than max_ik_step_rad in one period is a branch
//    change or a pass near a singularity: "IK discontinuity ... <joint> jumps ... deg";
//  - the first sample must be the present measured position (within start_tolerance).
//
// The default IK (makeDefaultIk) is the closed-form AnalyticIk::solveNearest (ik.hpp) seeded
// with the previous period's joints (exact, nearest in joint time, so no branch flip); when
// every closed-form solution lies beyond a joint limit, or the arm has no closed form,
// damped least squares from the previous joints WITHOUT limits continues the path, so that
// the limit check can name the joint, its limit and the value instead of a bare
// "unreachable". The solves run when the path is loaded (not in update()), one per
// control period of the path.
//
// ## The periodic update (real-time part)
//
// update() is one control period: it reads the ArmState, records the tracking error
// e_k = q_measured(t_k) - q_path(t_k), and commands the next sample q_path(t_k+1) (the
// target for the end of the period; JointControllerOptions::lead_periods commands further
// ahead to make up for the servo's lag). The caller calls it once per period; between
// calls it waits one period (a real driver's clock) or steps the simulation by dt
// (run() takes that as a callback). update() does not allocate (buffers are sized at
// construction and load; only a device fault copies the device's message), never throws,
// and returns a ControlStatus (tested with a counting malloc). After the last
// sample it keeps commanding it and reports kSettling until the measured position is
// within settle_tolerance of it and the speed below settle_velocity (kDone), or
// settle_timeout_s passed (kDone too, with settled = false in the report). A tracking
// error above max_tracking_error aborts the motion: the arm is told to hold its
// present measured position and update() returns kTrackingError.
//
// ## Robot DB
//
// storeState() writes the last measured joint positions into the in-memory
// RobotModel::state (the Robot DB's present state; the paper's UpdateRobotDB); the
// caller may then write the file with models::saveRobotState(). servo/ never touches
// files.
//
// JointGroupController is the generic part (any group of servoed joints behind a
// models::Arm); ArmController adds the Cartesian path and the tool pose report; the
// vehicle controller (vehicle_controller.hpp) uses the same core for the platform.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/hardware.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/cartesian_trajectory.hpp>
#include <linework/servo/ik_function.hpp>
#include <linework/servo/trajectory.hpp>

namespace linework::servo {

/// A joint path sampled at a fixed period: positions.col(k) is the target at k * period_s.
struct JointPath {
  double period_s = 0.0;
  Eigen::MatrixXd positions;  ///< dof x N, rad or m; N >= 1.

  int samples() const { return int(positions.cols()); }
  double duration_s() const { return samples() > 0 ? (samples() - 1) * period_s : 0.0; }
};

/// A Cartesian path: poses of `frame` in the arm base frame, sampled at period_s.
struct CartesianPath {
  std::string frame;  ///< A robot frame below the arm base (e.g. "tool", "bolt_tip").
  double period_s = 0.0;
  std::vector<Eigen::Isometry3d> T_base_frame;
};

enum class ControlStatus {
  kIdle,           ///< Nothing loaded (or the last motion finished); nothing commanded.
  kRunning,        ///< Streaming the path.
  kSettling,       ///< Path done; waiting for the arm to come to rest on the last sample.
  kDone,           ///< Motion finished (see TrackingReport::settled).
  kTrackingError,  ///< Aborted: tracking error above the limit; holding position.
  kDeviceFault,    ///< The device refused a command or failed to read; see lastError().
};
std::string_view toString(ControlStatus status);

struct JointControllerOptions {
  double velocity_scale = 1.0;  ///< Allowed fraction of each joint's velocity limit, (0, 1].
  /// Largest accepted distance between the path's first sample and the measured
  /// position (rad for revolute, m for prismatic joints).
  double start_tolerance = 1e-3;
  /// Abort when |e| of any joint exceeds this (rad or m). Default 0.1: the sim servo lags
  /// a ramp by 2 v / omega = 2 * 2.6 / 63 = 0.08 rad at the fastest joint's limit.
  double max_tracking_error = 0.1;
  double settle_tolerance = 2e-6;  ///< rad or m: "at rest on the target".
  double settle_velocity = 1e-4;   ///< rad/s or m/s.
  double settle_timeout_s = 3.0;   ///< After the last sample.
  /// Command the sample this many periods ahead of the present one (>= 0): a position
  /// servo lags a ramp (a critically damped loop of bandwidth omega by 2 / omega, 32 ms
  /// for the simulated arm's 10 Hz), and leading the command by about that lag removes
  /// most of the tracking error. The samples and their checks are unchanged; only their
  /// timing moves. 0 (default): the next sample, q_path(t_k+1), at period k.
  int lead_periods = 0;
  bool isValid(std::string* why = nullptr) const;
};

/// Tracking report of the last (or running) motion.
struct TrackingReport {
  int periods = 0;                ///< update() calls of the motion so far.
  double duration_s = 0.0;        ///< periods * dt.
  double max_error = 0.0;         ///< max over periods and joints of |e| (rad or m).
  int max_error_joint = -1;       ///< Index of that joint.
  double max_error_time_s = 0.0;  ///< When.
  double final_error = 0.0;       ///< max_j |q_measured - q_last| at the end.
  bool settled = false;           ///< Came to rest within settle_tolerance.
  /// Cartesian error of the final pose (ArmController with a Cartesian path): model FK of
  /// the measured joints against the last commanded pose; NaN otherwise.
  double final_position_error_m = std::numeric_limits<double>::quiet_NaN();
  double final_rotation_error_rad = std::numeric_limits<double>::quiet_NaN();
  /// One line: "12.30 s, max joint error 1.2 mrad (joint_2 at 3.41 s), final 0.8 urad, ...".
  std::string report(const std::vector<std::string>& joint_names = {}) const;
};

/// The periodic joint-position streamer for one group of joints behind a models::Arm.
class JointGroupController {
 public:
  /// `joints` are the group's movable joints in the device's order (their names must
  /// equal device.jointNames()). Throws std::invalid_argument naming the mismatch or
  /// an invalid option. The device must outlive the controller.
  JointGroupController(std::vector<models::JointSpec> joints, models::Arm& device,
                       const JointControllerOptions& options = {});
  virtual ~JointGroupController() = default;

  int dof() const { return int(joints_.size()); }
  const std::vector<models::JointSpec>& joints() const { return joints_; }
  std::vector<std::string> jointNames() const;
  const JointControllerOptions& options() const { return options_; }
  models::Arm& device() { return device_; }

  /// The limit checks of the file comment (positions, velocities, size, finite values,
  /// period > 0). "" when the path is acceptable, else the first violation.
  std::string checkPath(const JointPath& path) const;
  /// Reads the device, checks the path (checkPath and the start position) and makes it
  /// the motion that update() streams. On refusal returns false, `why` gets the reason
  /// and any running motion is left as it was. Allocates (not real-time).
  bool load(const JointPath& path, std::string* why = nullptr);

  /// One control period (see the file comment). No allocation, no throw.
  ControlStatus update();
  ControlStatus status() const { return status_; }
  /// Counts successful load() calls (identifies the present motion).
  int motionId() const { return motion_id_; }
  /// Stops streaming: commands the present measured position and goes idle.
  void stop();

  /// Calls update() and then wait_next_period() until the motion ends (kDone, an error,
  /// or wait_next_period() returns false: then kIdle after stop()). For the simulation:
  /// [&] { world.step(steps_per_period); return true; }.
  ControlStatus run(const std::function<bool()>& wait_next_period);

  /// Tracking report of the last (or running) motion (ArmController adds the Cartesian
  /// error of the final pose; computed here on demand, not in update()).
  virtual TrackingReport tracking() const { return report_; }
  /// Last measured state (after load() or update()).
  const models::ArmState& measured() const { return state_; }
  /// Reads the device now (outside a motion). False and lastError() on failure.
  bool readNow();
  /// The device's or the controller's last error message.
  const std::string& lastError() const { return last_error_; }

  /// Writes the last measured positions of this group into robot.state (the Robot DB's
  /// present state, in memory). Positions are stored as measured (not clipped).
  void storeState(models::RobotModel& robot) const;

 private:
  std::vector<models::JointSpec> joints_;
  models::Arm& device_;
  JointControllerOptions options_;
  JointPath path_;
  int motion_id_ = 0;
  int index_ = 0;  // sample for the present period
  double settle_time_s_ = 0.0;
  ControlStatus status_ = ControlStatus::kIdle;
  models::ArmState state_;
  Eigen::VectorXd command_;
  TrackingReport report_;
  std::string last_error_;
};

/// A planned joint trajectory sampled at t = 0, dt, 2 dt, ... up to the first sample at
/// or after its end (which is its final, resting state). Allocates. Throws
/// std::invalid_argument for dt <= 0 or an empty trajectory.
JointPath sampleJointPath(const JerkLimitedTrajectory& trajectory, double period_s);

/// A planned Cartesian trajectory of robot frame `frame` sampled the same way (the last
/// sample is exactly its goal). Allocates. Throws std::invalid_argument for dt <= 0 or more
/// than 10^7 samples.
CartesianPath sampleCartesianPath(const CartesianTrajectory& trajectory, const std::string& frame,
                                  double period_s);

/// Shape of a planned joint move: each joint's limits for the jerk-limited planner
/// (trajectory.hpp) are v = velocity_scale * v_max(joint), a = v / accel_time_s,
/// j = a / jerk_time_s (the Robot DB gives velocity limits only).
struct JointMoveOptions {
  double velocity_scale = 0.5;  ///< (0, 1].
  double accel_time_s = 0.5;    ///< Time to reach full speed at full acceleration, > 0.
  double jerk_time_s = 0.1;     ///< Time to reach full acceleration, > 0.
  bool isValid(std::string* why = nullptr) const;
};

/// A synchronised, jerk-limited rest-to-rest joint move from q_from to q_to (all joints
/// arrive together; TrajectoryPlanner::plan), sampled at period_s from t = 0 to the first
/// sample at or after its end (that one is q_to exactly). A target outside a joint's limits
/// is refused before planning ("<joint> target <q> is beyond its upper limit <limit>").
/// "" on success, else the reason. More than kMaxDof joints is refused.
std::string planJointMove(const std::vector<models::JointSpec>& joints,
                          const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to,
                          double period_s, const JointMoveOptions& options, JointPath& path);

struct ArmControllerOptions {
  JointControllerOptions joint;
  /// Largest joint step in one control period accepted from the IK along a Cartesian
  /// path (rad); larger is a branch change or a pass near a singularity. A smaller step
  /// that is merely too fast is left to the velocity check (which names the speed).
  /// 0.5 rad in 10 ms is 2900 deg/s, far above any joint's limit.
  double max_ik_step_rad = 0.5;
  /// Reachability: a sample is reachable when FK(IK(T)) is within these of T.
  double reach_position_tolerance_m = 1e-6;
  double reach_rotation_tolerance_rad = 1e-6;
  bool isValid(std::string* why = nullptr) const;
};

/// IkFunction, makeDefaultIk and armJoints: ik_function.hpp.

/// The arm's controller: the joint group of the Robot DB's arm joints, plus Cartesian
/// paths through the IK and the tool pose report.
class ArmController : public JointGroupController {
 public:
  /// Throws std::invalid_argument when the device's joints are not the model's arm
  /// joints (names, order) or the options are invalid.
  ArmController(const models::RobotModel& robot, models::Arm& device,
                const ArmControllerOptions& options = {});

  const models::Kinematics& kinematics() const { return kinematics_; }
  const ArmControllerOptions& armOptions() const { return arm_options_; }

  /// Runs the IK at every sample (seeded with the previous solution, the first one with
  /// q_start), checking reachability and continuity; on success `joint_path` holds the
  /// joint path (first column q_start when the first pose is FK(q_start)). "" on
  /// success, else the reason. Uses makeDefaultIk(frame) unless `ik` is given.
  std::string solvePath(const CartesianPath& path, const Eigen::VectorXd& q_start,
                        JointPath& joint_path, const IkFunction& ik = {}) const;
  /// solvePath from the measured position, checkPath, then load(). On refusal returns
  /// false with the reason in `why`; the arm does not move.
  bool loadCartesian(const CartesianPath& path, std::string* why = nullptr,
                     const IkFunction& ik = {});

  /// load() of a Cartesian path already solved by solvePath() (joint_path), remembering
  /// its frame and last pose for the Cartesian part of tracking().
  bool loadSolved(const CartesianPath& path, const JointPath& joint_path,
                  std::string* why = nullptr);

  /// planJointMove from the measured position to q_target, then load(). False with the
  /// reason in `why` on refusal.
  bool moveJoints(const Eigen::VectorXd& q_target, double period_s, std::string* why = nullptr,
                  const JointMoveOptions& move = {});

  /// Model FK of the last measured joints: T_base_frame.
  Eigen::Isometry3d measuredPose(const std::string& frame) const;
  /// The joint report plus, after a Cartesian path, the model-FK error of the final
  /// measured pose against the path's last pose.
  TrackingReport tracking() const override;

 private:
  models::Kinematics kinematics_;
  ArmControllerOptions arm_options_;
  int cartesian_motion_ = -1;  // motionId() of the last Cartesian load
  std::string cartesian_frame_;
  Eigen::Isometry3d T_base_goal_ = Eigen::Isometry3d::Identity();
};

/// The platform's movable joints of `robot` (chain order).
std::vector<models::JointSpec> platformJoints(const models::RobotModel& robot);

}  // namespace linework::servo
