// Synthetic datasets: run the simulated robot along a joint trajectory, render the
// stereo pair at a frame rate, and write a dataset (datasets/FORMAT.md) with its
// ground truth. The world is built from the TRUE models (perturbed, when a
// perturbation is given); frames.csv records what the controller would believe
// (measured joints, nominal FK of the tool) and groundtruth/ what really was.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/robot.hpp>

namespace linework::sim {

/// A joint-space trajectory: waypoints at increasing times, positions by joint name
/// (arm or platform joints; SI units). Between waypoints the joint targets are
/// interpolated linearly; joints not named hold their present-state position.
struct JointTrajectory {
  std::vector<std::string> joints;
  std::vector<double> time_s;
  std::vector<std::vector<double>> positions;  ///< positions[k][j] at time_s[k]
};

/// Reads a trajectory CSV: header `time_s,<joint>,<joint>...`, one waypoint a line,
/// positions in rad (revolute) or m (prismatic). Throws models::ParseError (file:line).
JointTrajectory readJointTrajectory(const std::string& path);

/// A named sweep from the robot's present state. "default": 4 s in which the boom
/// slews by +-1.5 deg (the cameras pass the crossarm) while the arm's first and
/// fifth joints swing by a few degrees (the bolt moves in the images). Throws
/// std::invalid_argument for an unknown name (the message lists the names).
JointTrajectory namedSweep(const std::string& name, const models::RobotModel& robot);

struct SynthOptions {
  double frame_rate_hz = 10.0;
  double image_noise_sigma_dn = 1.0;  ///< Gaussian, in grey levels (8-bit).
  bool depth = false;                 ///< Also write the left depth image.
  std::uint64_t seed = 1;
  /// Perturbation spec (sim/perturbations/*.yaml) drawn with `seed`; "" = truth
  /// equals the model. Its image noise replaces image_noise_sigma_dn; its latency is
  /// not applied (frames are stamped at their exposure, with that instant's truth).
  std::string perturbation_file;
  std::string calibration_file;  ///< Copied into the dataset (the believed rig's file).
  std::string created_by;        ///< Written into dataset.yaml.
  bool overwrite = false;
};

struct SynthSummary {
  std::int64_t frames = 0;
  double duration_s = 0.0;
  std::string out_dir;
  std::string message;  ///< One line for people.
};

/// Simulates and writes the dataset to out_dir. `believed_rig` is the calibration the
/// controller has. Throws std::invalid_argument / models::ParseError on bad input and
/// std::runtime_error when rendering or writing fails.
SynthSummary synthesizeDataset(const models::RobotModel& robot,
                               const models::Environment& environment,
                               const models::StereoRig& believed_rig,
                               const JointTrajectory& trajectory, const std::string& out_dir,
                               const SynthOptions& options = {});

}  // namespace linework::sim
