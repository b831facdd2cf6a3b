#include <iostream>
#include <stdexcept>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/synth.hpp>

#include "commands.hpp"

namespace linework::apps {

int datasetSynth(const SynthArgs& args) {
  if (args.trajectory_file.empty() == args.sweep.empty()) {
    throw std::invalid_argument("give exactly one of --trajectory FILE and --sweep NAME");
  }
  const models::RobotModel robot = models::loadRobot(args.robot_file);
  const models::Environment scene = models::Environment::load(args.scene_file);
  if (!robot.stereo) {
    throw models::ParseError({args.robot_file, 0, 0}, "the robot has no stereo pair to render");
  }
  const calibration::StereoCalibration calib =
      calibration::readStereoCalibration(robot.stereo->calibration_path);
  const sim::JointTrajectory trajectory = args.sweep.empty()
                                              ? sim::readJointTrajectory(args.trajectory_file)
                                              : sim::namedSweep(args.sweep, robot);
  sim::SynthOptions options;
  options.frame_rate_hz = args.frame_rate_hz;
  options.image_noise_sigma_dn = args.noise_dn;
  options.depth = args.depth;
  options.seed = args.seed;
  options.perturbation_file = args.perturbation_file;
  options.calibration_file = robot.stereo->calibration_path;
  options.overwrite = args.overwrite;
  options.created_by =
      "linework dataset synth " +
      (args.sweep.empty() ? "--trajectory " + args.trajectory_file : "--sweep " + args.sweep) +
      " --seed " + std::to_string(args.seed);
  const sim::SynthSummary summary =
      sim::synthesizeDataset(robot, scene, calib.rig, trajectory, args.out_dir, options);
  std::cout << summary.message << "\n";
  return 0;
}

int datasetShow(const std::string& dir, bool decode_images) {
  const datasets::Dataset ds = datasets::Dataset::open(dir, {.decode_images = decode_images});
  const datasets::DatasetInfo& info = ds.info();
  std::cout << "Dataset '" << info.name << "' (" << dir << ")\n";
  if (!info.description.empty()) std::cout << "  " << info.description << "\n";
  if (!info.created_by.empty()) std::cout << "  created by: " << info.created_by << "\n";
  std::cout << "  " << ds.size() << " frames, " << info.width_px << "x" << info.height_px << "x"
            << info.channels << (info.has_right ? ", stereo" : ", left only")
            << (info.has_depth ? ", depth" : "") << "\n";
  if (ds.size() > 0) {
    std::cout << "  time " << ds.frame(0).stamp_s << " .. " << ds.frame(ds.size() - 1).stamp_s
              << " s\n";
  }
  std::cout << "  joints: " << info.joint_names.size()
            << (info.has_tool_pose ? ", tool pose per frame" : "") << "\n"
            << "  calibration: " << (info.calibration_file.empty() ? "none" : ds.calibrationPath())
            << "\n"
            << "  ground truth: " << ds.groundTruthPoses().size() << " poses, "
            << ds.groundTruthPoints().size() << " points\n"
            << (decode_images ? "  every image decoded\n" : "");
  return 0;
}

}  // namespace linework::apps
