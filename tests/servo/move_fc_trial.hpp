// One MoveFC insertion trial in the simulated default world (lw6_boom arm, pole_crossarm
// scene), shared by tests/servo/move_fc_test.cpp and bench/servo_move_fc_bench.cpp.
//
// The controller believes the hole (request.T_base_hole) `lateral_m` off the TRUE hole's
// entry centre, across its axis, and tilted by `tilt_rad` about that point; the bolt starts
// aligned with the believed axis, `gap_m` before the believed entry (the arm is built there:
// the World starts at rest in that joint state, solved by a damped Newton IK on the model),
// as MoveVF would leave it. Aimed along the belief, the bolt meets the true entry plane
// lateral_m off the axis (to gap_m sin(tilt) (1 - cos(tilt)), nil) and tilted by tilt_rad. The
// world's F/T sensor has a bias and noise; MoveFC removes the bias and filters.
//
// Ground truth recorded: the largest contact force on the bolt at every 1 ms physics step
// (World::trueBoltContactWrench), the tip in the true hole frame at the end, and the arm's
// joint speed 0.2 s after MoveFC returned (is it stopped).
#pragma once

#include <chrono>
#include <cmath>
#include <functional>
#include <support/default_models.hpp>

#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/servo/move_fc.hpp>
#include <linework/servo/pose_streamer.hpp>
#include <linework/sim/world.hpp>

namespace linework::testing::fc {

constexpr const char* kHole = "Hole_RoadSide_CrossArm";

struct TrialSetup {
  double lateral_m = 0.0;        ///< Believed entry centre off the true one.
  double lateral_dir_rad = 0.0;  ///< Direction of the offset in the true hole's xy plane.
  double tilt_rad = 0.0;         ///< Believed axis off the true one.
  double tilt_dir_rad = 0.0;     ///< Axis of the tilt in the true hole's xy plane.
  double gap_m = 0.004;          ///< Tip before the believed entry plane.
  /// The believed entry lies this far short of the true one along the axis (the true face
  /// is axial_m deeper than believed: Find's depth error).
  double axial_m = 0.0;
  double plug_depth_m = -1.0;  ///< >= 0: a 12 mm box blocks the bore from this depth.
  std::uint64_t seed = 1;      ///< F/T noise.
  double period_s = 0.004;     ///< Control period (4 physics steps of 1 ms).
};

struct TrialResult {
  servo::MoveFCSummary summary;
  double true_peak_force_N = 0.0;  ///< Largest |contact force on the bolt|, every 1 ms step.
  Eigen::Vector3d tip_in_hole = Eigen::Vector3d::Zero();  ///< Final tip, true hole frame.
  double joint_speed_after_radps = 0.0;                   ///< max |dq| 0.2 s after run() returned.
  double control_s = 0.0;            ///< Wall time inside run() outside wait_next_period.
  double wall_s = 0.0;               ///< Wall time of run().
  std::vector<double> true_force_N;  ///< |contact force on the bolt| at every 1 ms step.
};

/// The default scene, or a copy with a 12 x 12 x 10 mm box in the road-side hole's bore
/// from plug_depth_m (the bolt's 13 mm tip face cannot pass it; the box's 8.5 mm
/// half-diagonal stays inside the 9 mm bore).
inline models::Environment scene(double plug_depth_m) {
  const models::Environment& env = poleCrossarm();
  if (plug_depth_m < 0.0) return env;
  std::vector<models::Object> objects = env.objects();
  models::Object plug;
  plug.name = "BorePlug";
  plug.parent = "CrossArm";
  plug.T_parent_obj =
      env.relativePose("CrossArm", kHole) * Eigen::Translation3d(0, 0, plug_depth_m + 0.005);
  plug.shape.kind = models::ObjectShape::Kind::Box;
  plug.shape.size_m = Eigen::Vector3d(0.012, 0.012, 0.010);
  objects.push_back(plug);
  return models::Environment::fromObjects(std::move(objects), env.T_world_robot_base());
}

inline sim::WorldOptions worldOptions(std::uint64_t seed) {
  sim::WorldOptions o;
  o.ft_bias << 0.8, -0.5, 1.2, 0.02, -0.03, 0.01;  // N, N m: removed by MoveFC's bias
  o.ft_noise_force_N = 0.1;
  o.ft_noise_torque_Nm = 0.005;
  o.seed = seed;
  return o;
}

/// Damped Newton IK of the bolt tip on the model (the start pose is near the DB state).
inline Eigen::VectorXd tipIk(const models::Kinematics& kin, Eigen::VectorXd q,
                             const Eigen::Isometry3d& T_base_goal) {
  for (int it = 0; it < 50; ++it) {
    const Eigen::Isometry3d T = kin.fk(q, "bolt_tip");
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = T_base_goal.translation() - T.translation();
    e.tail<3>() = models::toRotationVector(T_base_goal.linear() * T.linear().transpose());
    if (e.norm() < 1e-12) break;
    q += kin.jacobian(q, "bolt_tip").colPivHouseholderQr().solve(e);
  }
  return q;
}

/// The request of the trials before the believed hole is set: MoveFCRequest's defaults.
inline servo::MoveFCRequest defaultRequest() { return {}; }

inline TrialResult runTrial(const TrialSetup& setup,
                            const std::function<void(servo::MoveFCRequest&)>& tweak = {}) {
  using Clock = std::chrono::steady_clock;
  const models::RobotModel& nominal = lw6();
  const models::Kinematics kin(nominal);
  const models::Environment env = scene(setup.plug_depth_m);
  const Eigen::Isometry3d T_world_base = kin.worldBase(kin.platformPositions(nominal.state));
  const Eigen::Isometry3d T_base_hole =
      models::inverse(T_world_base) * env.worldPose(kHole);  // the truth

  // The belief: the true hole moved lateral_m across its axis at the entry and turned by
  // tilt_rad about its entry centre. The bolt starts on the believed axis, gap_m before the
  // believed entry, roll as in the DB state.
  const Eigen::Vector3d tilt_axis(std::cos(setup.tilt_dir_rad), std::sin(setup.tilt_dir_rad), 0);
  const Eigen::Isometry3d T_base_belief =
      T_base_hole *
      Eigen::Translation3d(setup.lateral_m * std::cos(setup.lateral_dir_rad),
                           setup.lateral_m * std::sin(setup.lateral_dir_rad), -setup.axial_m) *
      Eigen::AngleAxisd(setup.tilt_rad, tilt_axis);
  const Eigen::VectorXd q0 = kin.armPositions(nominal.state);
  const Eigen::Matrix3d R0 = kin.fk(q0, "bolt_tip").linear();
  Eigen::Isometry3d T_base_start = Eigen::Isometry3d::Identity();
  T_base_start.linear() =
      Eigen::Quaterniond::FromTwoVectors(R0.col(2), T_base_belief.linear().col(2))
          .toRotationMatrix() *
      R0;
  T_base_start.translation() = T_base_belief * Eigen::Vector3d(0, 0, -setup.gap_m);
  const Eigen::VectorXd q_start = tipIk(kin, q0, T_base_start);
  models::RobotModel robot = nominal;
  const auto names = kin.armJointNames();
  for (int i = 0; i < int(names.size()); ++i) robot.state.positions[names[i]] = q_start[i];

  sim::World world = sim::World::build(robot, env, worldOptions(setup.seed));
  servo::PoseStreamerOptions so;
  so.period_s = setup.period_s;
  servo::PoseStreamer streamer(robot, world.arm(), "bolt_tip", so);
  TrialResult result;
  if (streamer.start() != servo::StreamStatus::kOk) {
    result.summary.status = servo::MoveFCStatus::kDeviceFault;
    result.summary.message = "streamer start: " + streamer.lastError();
    return result;
  }

  servo::MoveFCRequest request = defaultRequest();
  request.T_base_hole = T_base_belief;
  if (tweak) tweak(request);

  const int steps = std::max(1, int(std::lround(setup.period_s / 0.001)));
  double wait_s = 0.0;
  auto wait = [&] {
    const auto t0 = Clock::now();
    for (int i = 0; i < steps; ++i) {
      world.step();
      const double f = world.trueBoltContactWrench().force_N.norm();
      result.true_force_N.push_back(f);
      result.true_peak_force_N = std::max(result.true_peak_force_N, f);
    }
    wait_s += std::chrono::duration<double>(Clock::now() - t0).count();
    return true;
  };
  const servo::MoveFC fc(robot);
  const auto t0 = Clock::now();
  result.summary = fc.run(request, streamer, world.forceTorque(), wait);
  result.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  result.control_s = result.wall_s - wait_s;
  result.tip_in_hole =
      models::inverse(world.trueWorldPose(kHole)) * world.trueWorldPose("bolt_tip").translation();
  for (int i = 0; i < 200; ++i) world.step();
  models::ArmState s;
  if (world.arm().read(s) == models::DeviceStatus::kOk)
    result.joint_speed_after_radps = s.velocity.cwiseAbs().maxCoeff();
  return result;
}

}  // namespace linework::testing::fc
