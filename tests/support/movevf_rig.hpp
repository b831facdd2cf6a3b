// One simulated MoveVF trial of issue 7's scenario, shared by `linework tune-vf`
// (tune_vf_command.cpp), tests/servo/move_vf_test.cpp and bench/servo_move_vf_bench.cpp.
// Header-only so that each of them compiles it with its own target.
//
// A trial, with seed k:
//   1. draw the perturbation (spec, k); build the World from the PERTURBED robot and
//      environment; the controllers get the NOMINAL robot;
//   2. "Find": the hole in the believed left camera frame (sim::measureHoleForServo:
//      true cameras + noise, triangulated with the believed rig, tracker-like axis error);
//   3. MoveP to approachPose(standoff) of that hole, placed in the world with the NOMINAL
//      camera pose (Robot DB kinematics and mount): where the arm's model puts the bolt;
//      free roll about the hole axis, the standoff as Scenario::movep_standoff_m says;
//   4. MoveVF from there (PoseStreamer on "bolt_tip", one camera frame per period,
//      sim::SimBoltFeatures with noise and latency);
//   5. ground truth after each step: the true tip against the true hole axis.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/arm_controller.hpp>
#include <linework/servo/move_p.hpp>
#include <linework/servo/move_vf.hpp>
#include <linework/servo/pose_streamer.hpp>
#include <linework/sim/perturbation.hpp>
#include <linework/sim/servo_features.hpp>
#include <linework/sim/world.hpp>

namespace linework::apps::vf {

struct Scenario {
  models::RobotModel robot;  ///< Nominal (what the controllers have).
  models::Environment scene;
  models::StereoRig rig;  ///< Believed calibration.
  std::optional<sim::PerturbationSpec> spec;
  std::string hole = "Hole_RoadSide_CrossArm";
  double frame_period_s = 0.025;  ///< 40 Hz camera; 25 physics steps of 1 ms.
  double bolt_sigma_px = 0.1;     ///< Per raw pixel coordinate, every frame.
  double hole_sigma_px = 0.02;    ///< The entry centre's pixels, once (Find).
  double hole_rotation_sigma_rad = 0.119 * M_PI / 180.0;  ///< Per component.
  double tail_offset_m = 0.05;
  /// MoveP's standoff before the entry: the largest of movep_standoff_m,
  /// movep_standoff_m - 1 cm, ... down to movep_min_standoff_m that MoveP plans (free roll
  /// about the hole axis: the bolt is axisymmetric) with a joint-limit margin of at least
  /// movep_min_margin (MovePPlan::joint_margin). Why a large standoff: with the mount 1 deg
  /// off, MoveP's target is off by ~3 cm (1.56 m * 1 deg = 27 mm), along the axis too:
  /// over seeds 1000..1099 of movevf.yaml the target at a 5 cm standoff lies 49.7 mm before
  /// the true entry on average, 129 mm at most and 1.2 mm BEHIND it at worst (seeds 1025,
  /// 1087; 1092: 2.9 mm before it), so at 5 cm the bolt hit the crossarm in 2 of 100 trials
  /// (MoveP "not settled"). Why fall back: the folded elbow (joint_3 60 of 65 deg at the
  /// ready pose) folds further as the tip is pulled back towards the arm, and a target
  /// that the error puts far before the hole is beyond joint_3's limit at 5 cm already
  /// (seed 1051; no roll helps there: the roll moves joint_6, and joint_1..5 only through
  /// the orientation's slerp); such a target is far from the crossarm, so a smaller
  /// standoff is safe for it. The margin: 0.008 of joint_3's 125 deg is 1 deg (the joint
  /// zeros are off by 0.5 deg per joint in movevf.yaml).
  double movep_standoff_m = 0.08;
  double movep_min_standoff_m = 0.02;
  double movep_min_margin = 0.008;
  /// Added to MoveP's target in the hole frame (tests: a known start error).
  Eigen::Vector3d movep_offset_m = Eigen::Vector3d::Zero();
  /// Frames without features from this frame on (tests of a lost bolt); -1: never.
  int hide_from_frame = -1;
  /// What the bolt source states as its systematic error (ServoFeatureSource::
  /// systematicError_px; the projected points have none, so this only tests MoveVF's use).
  double stated_bias_px = 0.0;
};

/// A source that forwards another's points and states a systematic error.
class StatedBias final : public models::ServoFeatureSource {
 public:
  StatedBias(models::ServoFeatureSource& inner, double bias_px) : inner_(inner), bias_(bias_px) {}
  double tailOffset_m() const override { return inner_.tailOffset_m(); }
  models::DeviceStatus start() override { return inner_.start(); }
  models::DeviceStatus measure(models::BoltImagePoints& p) override { return inner_.measure(p); }
  std::string sourceName() const override { return inner_.sourceName(); }
  std::string lastError() const override { return inner_.lastError(); }
  double systematicError_px() const override { return bias_; }

 private:
  models::ServoFeatureSource& inner_;
  double bias_;
};

/// Loads the nominal models, the rig from the robot's stereo mount and the spec.
inline Scenario loadScenario(const std::string& robot_file, const std::string& scene_file,
                             const std::string& spec_file) {
  Scenario s{models::loadRobot(robot_file), models::Environment::load(scene_file),
             models::StereoRig{models::PinholeCamera(1, 1, 1, 1, 0, 0),
                               models::PinholeCamera(1, 1, 1, 1, 0, 0)},
             std::nullopt};
  if (!s.robot.stereo)
    throw std::invalid_argument(robot_file + ": the robot has no stereo mount (sensors: stereo)");
  s.rig = calibration::readStereoCalibration(s.robot.stereo->calibration_path).rig;
  s.spec = sim::PerturbationSpec::load(spec_file);
  return s;
}

struct Trial {
  std::uint64_t seed = 0;
  bool setup_ok = false;
  std::string message;              ///< Why the set-up failed (Find, MoveP), when !setup_ok.
  double movep_axis_error_m = NAN;  ///< True tip's distance from the true hole axis after MoveP.
  double movep_angle_rad = NAN;     ///< True bolt axis against the true hole axis.
  double movep_standoff_m = NAN;    ///< The standoff MoveP was sent to (Scenario).
  double movep_along_m =
      NAN;  ///< True tip along the true hole axis after MoveP (< 0: before the entry).
  double movep_roll_rad = 0.0;  ///< The roll it took (MovePPlan::roll_rad).
  /// The hole measurement's own error (against the same measurement without noise, i.e.
  /// the true hole in the believed stereo space): its goal point's distance from the
  /// exact axis and its axis' angle; and the same as 2-D vectors in the exact hole frame.
  double hole_axis_error_m = NAN, hole_angle_rad = NAN;
  Eigen::Vector2d hole_goal_offset_m = Eigen::Vector2d::Zero(),
                  hole_axis_dir = Eigen::Vector2d::Zero();
  /// The final tip offset from the true axis and the bolt direction, in the true hole frame.
  Eigen::Vector2d tip_offset_m = Eigen::Vector2d::Zero(), bolt_dir = Eigen::Vector2d::Zero();
  servo::MoveVFSummary vf;
  double axis_error_m = NAN;  ///< After MoveVF.
  double angle_rad = NAN;
  double depth_error_m = NAN;  ///< Tip's position along the axis minus -approach.
  /// Per MoveVF frame: true distance of the tip from its goal (hole frame (0, 0, -approach)).
  std::vector<double> true_error_m;
  double overshoot = 0.0;  ///< max(0, -min_k (e_k . e_0) / |e_0|^2) of the true tip error.
  double vf_wall_s = 0.0;  ///< Wall time of MoveVF::run minus the physics steps.
  /// How far the true tip moved in the 0.2 s after MoveVF returned (it holds the arm).
  double stop_drift_m = NAN;
};

struct AxisError {
  double axis_m, angle_rad, along_m;
};

inline AxisError axisError(const sim::World& w, const std::string& hole) {
  const Eigen::Isometry3d T_hole_tip =
      w.trueWorldPose(hole).inverse() * w.trueWorldPose("bolt_tip");
  const double c = std::clamp(T_hole_tip.linear().col(2).z(), -1.0, 1.0);
  return {T_hole_tip.translation().head<2>().norm(), std::acos(c), T_hole_tip.translation().z()};
}

inline Trial runTrial(const Scenario& sc, std::uint64_t seed, servo::MoveVFRequest request) {
  Trial t;
  t.seed = seed;
  const sim::Perturbation p = sim::drawPerturbation(*sc.spec, seed, sc.robot, sc.scene);
  const models::RobotModel true_robot = sim::perturbRobot(sc.robot, p);
  sim::World world =
      sim::World::build(true_robot, sim::perturbEnvironment(sc.scene, p), sim::worldOptions(p));
  const sim::SimStereoCameraSetup setup = sim::simCameraSetup(sc.rig, p, sc.robot.stereo->frame);

  // 2. Find.
  sim::HoleMeasurementOptions hopt;
  hopt.position_sigma_px = sc.hole_sigma_px;
  hopt.rotation_sigma_rad = sc.hole_rotation_sigma_rad;
  hopt.seed = seed * 0x9E3779B97F4A7C15ull + 1;
  const sim::HoleMeasurement hole = sim::measureHoleForServo(world, setup, sc.hole, hopt);
  if (!hole.ok) {
    t.message = hole.message;
    return t;
  }
  {
    // The same without noise: the true hole as the believed rig sees it, the reference
    // for the input's own error (what MoveVF cannot remove).
    sim::HoleMeasurementOptions exact = hopt;
    exact.position_sigma_px = 0.0;
    exact.rotation_sigma_rad = 0.0;
    const sim::HoleMeasurement h0 = sim::measureHoleForServo(world, setup, sc.hole, exact);
    const Eigen::Isometry3d T_exact_hole = h0.T_left_hole.inverse() * hole.T_left_hole;
    const Eigen::Vector3d goal = T_exact_hole * Eigen::Vector3d(0, 0, -request.approach_m);
    t.hole_axis_error_m = goal.head<2>().norm();
    t.hole_angle_rad = std::acos(std::clamp(T_exact_hole.linear()(2, 2), -1.0, 1.0));
    t.hole_goal_offset_m = goal.head<2>();
    t.hole_axis_dir = T_exact_hole.linear().col(2).head<2>();
  }
  // 3. MoveP with the believed camera pose.
  const models::Kinematics kin(sc.robot);
  const Eigen::VectorXd q_platform = kin.platformPositions(sc.robot.state);
  const Eigen::VectorXd q_arm0 = Eigen::VectorXd::Zero(kin.armDof());
  const Eigen::Isometry3d T_world_left = kin.fkWorld(q_platform, q_arm0, sc.robot.stereo->frame);
  const Eigen::Isometry3d T_base_left = kin.worldBase(q_platform).inverse() * T_world_left;
  servo::ArmController controller(sc.robot, world.arm());
  const servo::MoveP move_p(sc.robot, sc.scene);
  servo::MovePRequest mp;
  mp.instruction_frame = "world";
  mp.robot_frame = "bolt_tip";
  mp.motion = {5.0, 10.0, 100.0};
  mp.q_platform = q_platform;
  mp.free_roll.enabled = true;
  servo::MovePPlan plan;
  for (double standoff = sc.movep_standoff_m; standoff >= sc.movep_min_standoff_m - 1e-9;
       standoff -= 0.01) {
    mp.T_frame_target = T_world_left * hole.T_left_hole * Eigen::Translation3d(sc.movep_offset_m) *
                        servo::approachPose(standoff);
    servo::MovePPlan p = move_p.plan(mp, controller);
    const bool enough = p.ok() && p.joint_margin >= sc.movep_min_margin;
    // Kept: the first that is enough, else the most margin, else the first refusal.
    if (std::isnan(t.movep_standoff_m) || enough ||
        (p.ok() && (!plan.ok() || p.joint_margin > plan.joint_margin))) {
      plan = std::move(p);
      t.movep_standoff_m = standoff;
    }
    if (enough) break;
  }
  t.movep_roll_rad = plan.roll_rad;
  const servo::MovePSummary mps = move_p.execute(plan, controller, [&world] {
    world.step(10);
    return true;
  });
  if (mps.status != servo::MovePStatus::kDone) {
    t.message = "MoveP: " + mps.report();
    return t;
  }
  const AxisError e0 = axisError(world, sc.hole);
  t.movep_axis_error_m = e0.axis_m;
  t.movep_angle_rad = e0.angle_rad;
  t.movep_along_m = e0.along_m;

  // 4. MoveVF.
  servo::PoseStreamerOptions so;
  so.period_s = sc.frame_period_s;
  servo::PoseStreamer streamer(sc.robot, world.arm(), "bolt_tip", so);
  if (streamer.start() != servo::StreamStatus::kOk) {
    t.message = "PoseStreamer: " + streamer.lastError();
    return t;
  }
  sim::SimBoltFeaturesOptions fo;
  fo.tail_offset_m = sc.tail_offset_m;
  fo.pixel_sigma_px = sc.bolt_sigma_px;
  fo.latency_frames = p.sensors.latency_frames;
  fo.seed = seed * 0xD1B54A32D192ED03ull + 7;
  sim::SimBoltFeatures features(world, setup, fo);
  request.T_left_hole = hole.T_left_hole;
  request.T_base_left = T_base_left;
  t.setup_ok = true;

  const int steps = int(std::lround(sc.frame_period_s / 0.001));
  const Eigen::Isometry3d T_world_goal =
      world.trueWorldPose(sc.hole) * Eigen::Translation3d(0, 0, -request.approach_m);
  const Eigen::Vector3d goal = T_world_goal.translation();
  const Eigen::Vector3d e_first = world.trueWorldPose("bolt_tip").translation() - goal;
  t.true_error_m.push_back(e_first.norm());
  double step_s = 0.0, most_negative = 0.0;
  int frame = 0;
  const auto wait = [&]() {
    const auto a = std::chrono::steady_clock::now();
    world.step(steps);
    step_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    const Eigen::Vector3d e = world.trueWorldPose("bolt_tip").translation() - goal;
    t.true_error_m.push_back(e.norm());
    if (e_first.squaredNorm() > 0)
      most_negative = std::min(most_negative, e.dot(e_first) / e_first.squaredNorm());
    if (sc.hide_from_frame >= 0 && ++frame >= sc.hide_from_frame) features.setVisible(false);
    return true;
  };
  const servo::MoveVF vf(sc.rig);
  const auto a = std::chrono::steady_clock::now();
  StatedBias stated(features, sc.stated_bias_px);
  t.vf = vf.run(request, streamer, stated, wait);
  t.vf_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count() - step_s;
  // Let the joint servos settle on the last command before judging.
  const Eigen::Vector3d tip_at_stop = world.trueWorldPose("bolt_tip").translation();
  world.step(200);
  t.stop_drift_m = (world.trueWorldPose("bolt_tip").translation() - tip_at_stop).norm();
  {
    const Eigen::Isometry3d T_hole_tip =
        world.trueWorldPose(sc.hole).inverse() * world.trueWorldPose("bolt_tip");
    t.tip_offset_m = T_hole_tip.translation().head<2>();
    t.bolt_dir = T_hole_tip.linear().col(2).head<2>();
  }
  const AxisError e1 = axisError(world, sc.hole);
  t.axis_error_m = e1.axis_m;
  t.angle_rad = e1.angle_rad;
  t.depth_error_m = e1.along_m + request.approach_m;
  t.overshoot = -most_negative;
  return t;
}

}  // namespace linework::apps::vf
