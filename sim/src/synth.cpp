#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <linework/datasets/dataset.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/sim/perturbation.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/sim/synth.hpp>
#include <linework/sim/world.hpp>

#include "csv.hpp"

namespace linework::sim {

JointTrajectory readJointTrajectory(const std::string& path) {
  namespace csv = datasets::csv;
  const csv::Table t = csv::read(path);
  if (t.header.empty() || t.header[0] != "time_s" || t.header.size() < 2) {
    throw models::ParseError({path, 1, 0}, "header must be 'time_s,<joint>,<joint>...'");
  }
  JointTrajectory traj;
  traj.joints.assign(t.header.begin() + 1, t.header.end());
  for (const auto& row : t.rows) {
    const double time = csv::number(t, row, 0, "time_s");
    if (!traj.time_s.empty() && !(time > traj.time_s.back())) {
      throw models::ParseError(t.at(row), "time_s " + csv::format(time) + " is not after " +
                                              csv::format(traj.time_s.back()));
    }
    std::vector<double> q;
    for (std::size_t j = 1; j < t.header.size(); ++j) {
      q.push_back(csv::number(t, row, j, t.header[j]));
    }
    traj.time_s.push_back(time);
    traj.positions.push_back(std::move(q));
  }
  if (traj.time_s.empty()) throw models::ParseError({path, 1, 0}, "no waypoints");
  return traj;
}

JointTrajectory namedSweep(const std::string& name, const models::RobotModel& robot) {
  if (name != "default") {
    throw std::invalid_argument("unknown sweep '" + name + "' (known: default)");
  }
  const auto at = [&](const std::string& joint) {
    const auto it = robot.state.positions.find(joint);
    return it == robot.state.positions.end() ? 0.0 : it->second;
  };
  constexpr double deg = M_PI / 180.0;
  JointTrajectory t;
  t.joints = {"boom_slew", "joint_1", "joint_5"};
  const double s0 = at("boom_slew"), j1 = at("joint_1"), j5 = at("joint_5");
  // Out and back: the cameras (on the platform) pass the crossarm; the bolt moves.
  t.time_s = {0.0, 1.0, 3.0, 4.0};
  t.positions = {{s0, j1, j5},
                 {s0 + 1.5 * deg, j1 + 3 * deg, j5 - 3 * deg},
                 {s0 - 1.5 * deg, j1 - 3 * deg, j5 + 3 * deg},
                 {s0, j1, j5}};
  return t;
}

namespace {

// Linear interpolation of waypoint k..k+1 at time t (held before the first and after
// the last waypoint).
double interpolate(const JointTrajectory& t, std::size_t joint, double time) {
  const auto& ts = t.time_s;
  if (time <= ts.front()) return t.positions.front()[joint];
  if (time >= ts.back()) return t.positions.back()[joint];
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(ts.begin(), ts.end(), time) - ts.begin() - 1);
  const double s = (time - ts[k]) / (ts[k + 1] - ts[k]);
  return (1 - s) * t.positions[k][joint] + s * t.positions[k + 1][joint];
}

struct JointSlot {
  bool platform = false;
  Eigen::Index index = 0;
};

void progress(std::int64_t done, std::int64_t total) {
  static const bool tty = isatty(STDERR_FILENO);
  if (!tty) return;
  const int width = 30;
  const int filled = static_cast<int>(width * done / std::max<std::int64_t>(total, 1));
  std::fprintf(stderr, "\r[%.*s%*s] %lld/%lld frames", filled, "##############################",
               width - filled, "", static_cast<long long>(done), static_cast<long long>(total));
  if (done == total) std::fprintf(stderr, "\n");
}

}  // namespace

SynthSummary synthesizeDataset(const models::RobotModel& robot,
                               const models::Environment& environment,
                               const models::StereoRig& believed_rig,
                               const JointTrajectory& trajectory, const std::string& out_dir,
                               const SynthOptions& options) {
  if (!(options.frame_rate_hz > 0) || !std::isfinite(options.frame_rate_hz)) {
    throw std::invalid_argument("frame rate must be > 0 Hz");
  }
  if (trajectory.time_s.empty() || trajectory.positions.size() != trajectory.time_s.size()) {
    throw std::invalid_argument("the trajectory has no waypoints");
  }
  if (!robot.stereo) throw std::invalid_argument("robot '" + robot.name + "' has no stereo pair");

  // Truth: nominal, or drawn from the perturbation spec.
  models::RobotModel true_robot = robot;
  models::Environment true_environment = environment;
  WorldOptions world_options;
  world_options.seed = options.seed;
  SimStereoCameraSetup camera_setup{believed_rig, believed_rig, robot.stereo->frame,
                                    Eigen::Isometry3d::Identity()};
  SimStereoCameraOptions camera_options;
  camera_options.pixel_noise_sigma = options.image_noise_sigma_dn;
  camera_options.seed = options.seed;
  camera_options.depth = options.depth;
  std::optional<Perturbation> perturbation;
  if (!options.perturbation_file.empty()) {
    perturbation = loadPerturbation(options.perturbation_file, options.seed, robot, environment);
    true_robot = perturbRobot(robot, *perturbation);
    true_environment = perturbEnvironment(environment, *perturbation);
    world_options = worldOptions(*perturbation, world_options);
    camera_setup = simCameraSetup(believed_rig, *perturbation, robot.stereo->frame);
    camera_options = simCameraOptions(*perturbation, camera_options);
    // A recorded dataset stamps each frame at its exposure, with the joints and the
    // truth of that instant, so a frame of latency has nothing to change here (it
    // matters in closed loops, which build their own SimStereoCamera).
    camera_options.latency_frames = 0;
  }

  World world = World::build(true_robot, true_environment, world_options);
  Renderer renderer(world);
  SimStereoCamera camera(world, renderer, camera_setup, camera_options);
  const models::Kinematics believed(robot);

  // Which device each trajectory joint belongs to.
  models::Arm& arm = world.arm();
  models::Arm& platform = world.platform();
  std::vector<JointSlot> slots;
  for (const auto& name : trajectory.joints) {
    const auto find = [&](models::Arm& device) -> std::optional<Eigen::Index> {
      const auto& names = device.jointNames();
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) return std::nullopt;
      return static_cast<Eigen::Index>(it - names.begin());
    };
    if (auto i = find(arm)) {
      slots.push_back({false, *i});
    } else if (auto p = find(platform)) {
      slots.push_back({true, *p});
    } else {
      throw std::invalid_argument("trajectory joint '" + name + "' is not a movable joint of '" +
                                  robot.name + "'");
    }
  }

  models::ArmState arm_state, platform_state;
  arm.read(arm_state);
  platform.read(platform_state);
  Eigen::VectorXd arm_target = arm_state.position;
  Eigen::VectorXd platform_target = platform_state.position;

  datasets::DatasetInfo info;
  // The folder's name ("out/synth1/" names "synth1").
  info.name = std::filesystem::path(out_dir).lexically_normal().parent_path().filename().string();
  if (const auto leaf = std::filesystem::path(out_dir).filename(); !leaf.empty()) {
    info.name = leaf.string();
  }
  if (info.name.empty()) info.name = "synthetic";
  info.description = "Synthetic: robot '" + robot.name + "' in scene '" + environment.name() + "'" +
                     (perturbation ? ", truth perturbed by " + options.perturbation_file : "") +
                     ", seed " + std::to_string(options.seed);
  info.created_by = options.created_by;
  info.joint_names = arm.jointNames();
  for (const auto& n : platform.jointNames()) info.joint_names.push_back(n);
  info.has_right = true;
  info.has_depth = options.depth;
  info.has_tool_pose = true;
  datasets::DatasetWriter writer(out_dir, info, options.calibration_file,
                                 {.overwrite = options.overwrite});
  if (perturbation) {
    writePerturbation(
        (std::filesystem::path(out_dir) / "groundtruth" / "perturbation.yaml").string(),
        *perturbation);
  }

  const double timestep_s = world_options.timestep_s;
  const int steps_per_frame =
      std::max(1, static_cast<int>(std::lround(1.0 / (options.frame_rate_hz * timestep_s))));
  const double duration_s = trajectory.time_s.back() - trajectory.time_s.front();
  const std::int64_t frames =
      1 + static_cast<std::int64_t>(std::floor(duration_s * options.frame_rate_hz + 1e-9));
  const std::string tip_frame = robot.tool.held_object ? robot.tool.held_object->tip_frame : "";
  const std::string tcp_frame = robot.tool.tcp_frame.empty() ? "tool" : robot.tool.tcp_frame;

  models::StereoFrame images;
  for (std::int64_t k = 0; k < frames; ++k) {
    if (k > 0) {
      for (int s = 0; s < steps_per_frame; ++s) {
        const double t = trajectory.time_s.front() + world.time_s() + timestep_s;
        for (std::size_t j = 0; j < slots.size(); ++j) {
          (slots[j].platform ? platform_target : arm_target)[slots[j].index] =
              interpolate(trajectory, j, t);
        }
        if (arm.commandPosition(arm_target) != models::DeviceStatus::kOk) {
          throw std::invalid_argument("arm refused the trajectory at t = " + std::to_string(t) +
                                      " s: " + arm.lastError());
        }
        if (platform.commandPosition(platform_target) != models::DeviceStatus::kOk) {
          throw std::invalid_argument("platform refused the trajectory at t = " +
                                      std::to_string(t) + " s: " + platform.lastError());
        }
        world.step();
      }
    }
    if (const models::DeviceStatus status = camera.grab(images);
        status != models::DeviceStatus::kOk) {
      throw std::runtime_error("frame " + std::to_string(k) + ": camera: " +
                               std::string(models::toString(status)) + " " + camera.lastError());
    }
    arm.read(arm_state);
    platform.read(platform_state);
    Eigen::VectorXd q(arm_state.position.size() + platform_state.position.size());
    q << arm_state.position, platform_state.position;
    // What the controller believes: nominal kinematics at the measured joints.
    const Eigen::Isometry3d T_world_tool_believed =
        believed.fkWorld(platform_state.position, arm_state.position, tcp_frame);
    writer.addFrame(world.time_s(), images, q, T_world_tool_believed);

    writer.addGroundTruthPose(k, robot.stereo->frame, camera.trueWorldPoseLeft());
    writer.addGroundTruthPose(k, tcp_frame, world.trueWorldPose(tcp_frame));
    if (!tip_frame.empty()) {
      const Eigen::Isometry3d T_world_tip = world.trueWorldPose(tip_frame);
      writer.addGroundTruthPose(k, tip_frame, T_world_tip);
      writer.addGroundTruthPoint(k, tip_frame, T_world_tip.translation());
    }
    for (const models::Object& object : true_environment.objects()) {
      writer.addGroundTruthPose(k, object.name, world.trueWorldPose(object.name));
      for (const models::Feature& feature : object.features) {
        const Eigen::Isometry3d T = world.trueWorldPose(feature.name);
        writer.addGroundTruthPose(k, feature.name, T);
        if (feature.type == models::FeatureType::Hole) {
          writer.addGroundTruthPoint(k, feature.name, T.translation());
        }
      }
    }
    progress(k + 1, frames);
  }
  writer.close();

  SynthSummary summary;
  summary.frames = frames;
  summary.duration_s = duration_s;
  summary.out_dir = out_dir;
  std::ostringstream msg;
  msg << "wrote " << frames << " stereo frames (" << duration_s << " s at " << options.frame_rate_hz
      << " Hz) with ground truth to " << out_dir;
  summary.message = msg.str();
  return summary;
}

}  // namespace linework::sim
