// Simulated measurements for visual servoing (servo/move_vf.hpp): the held bolt's tip and
// tail point in both images every frame (SimBoltFeatures), and the hole pose that Find
// would give (measureHoleForServo).
//
// HONESTY NOTE. These are projected geometry with noise, NOT detections in rendered
// images: the TRUE 3-D points are projected through the TRUE cameras (true intrinsics and
// distortion, true T_left_right, true left camera pose) into raw pixels, and seeded
// Gaussian pixel noise of a chosen sigma is added. No occlusion test is made (the bolt can
// be behind the gripper fingers in a real image) and the noise level is an assumption
// about a sub-pixel bolt tracker, not a measured figure. What is real: every calibration,
// mount and kinematic error of the simulation enters the pixels exactly as it would.
//
// ## Bolt points (SimBoltFeatures)
//
//   T_world_tip   = World::trueWorldPose(tip_frame)            (the perturbed robot's tip)
//   tip_world     = T_world_tip origin
//   tail_world    = T_world_tip * (0, 0, -tailOffset)          (tip frame z points out of the
//                                                               bolt, towards the hole)
//   T_world_left  = World::trueWorldPose(left_frame) * T_frame_left_true
//   px_left       = true_rig.left.project(T_world_left^-1 * p) + n,   n ~ N(0, sigma^2 I2)
//   px_right      = true_rig.right.project(T_left_right_true^-1 * T_world_left^-1 * p) + n
//
// Latency: with latency_frames = N, measure() computes the points of the world as it is
// now and returns those computed N calls ago (kNoData for the first N calls); the frame
// index counts calls from 0 and stamp_s is the world time of the computation. A point
// behind a camera or outside its image gives kNoData for that frame (so does
// setVisible(false), which tests use to lose the features).
//
// ## The hole as Find would measure it (measureHoleForServo)
//
// Position: the true entry centre is projected into both true cameras, noise of
// position_sigma_px is added, and the pixel pair is triangulated with the BELIEVED rig
// (vision::triangulate, kOptimal) -> the origin of T_left_hole in the believed left
// camera frame. So calibration error moves the estimate exactly as it moves Find's.
// Orientation: Find takes the hole axis from the tracked crossarm pose, which the tracker
// estimates with the same believed calibration. It is simulated as the line through the
// entry centre and an axis point axis_point_m before the entry, both triangulated from
// their noise-free pixels (the position's noise does not tilt it: the tracker's rotation
// does not depend on the centre's detection; until 2026-12-18 it did, which counted the
// axis error twice), i.e. the TRUE axis as the believed stereo geometry sees it
// (roll from the true x axis), times a seeded rotation error exp([r]x), r ~ N(0,
// rotation_sigma^2 I3), for the tracker's error. The default sigma per component,
// 0.119 deg, gives a mean rotation error |r| of 0.19 deg (a Maxwell distribution's mean
// is 2 sigma sqrt(2 / pi) = 1.596 sigma), the model-based tracker's measured mean rotation
// error (README, vision_tracker_bench). Why not the true orientation in the true camera:
// with calibration error the believed stereo space is the true one slightly distorted
// (a 1.5 px principal-point error changes the depths by ~2 % at 1.56 m); goal points
// built from a true direction in that space miss the true axis by ~0.3 mm at 2 cm (the
// first version did that). A tracker running on the believed calibration is distorted
// the same way as the triangulated points.
//
// This is a BETTER hole measurement than the present Find of `linework run`. MoveVF puts the
// tip on its input's axis in the believed stereo space and cancels every mount,
// calibration and kinematic error, but not an error of its input. Measured on the InsertBolt
// run, 100 trials from seed 1, as MoveVF's true_input_* figures (the run's T_left_hole
// against this function without noise): Find's centre, detected in rendered images of the
// 6 x 4.6 px rim at 1.56 m, is 2.2 mm off on average (max 6.0). Most of that is along the
// line of sight: +1.3 +- 2.0 mm, a disparity error of -0.09 +- 0.13 px. Across it the error
// is 0.7 mm, from a bias of ~0.25 px of both detected centres. Its axis, the Environment
// DB's (Auto Find has no tracked pose), is 1.2 deg off. MoveVF then ends 1.6 mm off the
// axis and the standoff is 19.0 mm, correlated at -0.99 with the depth error. With this
// function's noise-free output as input instead it ends 0.05 mm off (max 0.2) and the
// standoff is 20.0 +- 0.13 mm. So the bench figures of MoveVF at the defaults below predict
// the run only once Find measures as well as position_sigma_px says.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <random>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/sim/world.hpp>
#include <linework/vision/servo_features.hpp>

namespace linework::sim {

struct SimBoltFeaturesOptions {
  std::string tip_frame = "bolt_tip";  ///< Robot frame of the bolt tip (z out of the tip).
  double tail_offset_m = 0.05;         ///< Tip to tail point along the bolt axis, > 0.
  double pixel_sigma_px = 0.1;         ///< Gaussian noise per raw pixel coordinate, >= 0.
  int latency_frames = 0;              ///< >= 0.
  std::uint64_t seed = 1;
  /// Empty when usable, else the reason.
  std::string validate() const;
};

class SimBoltFeatures final : public vision::ServoFeatureSource {
 public:
  /// `world` must outlive this. Throws std::invalid_argument for invalid options, an
  /// unknown tip or left frame, or a non-rigid T_frame_left_true.
  SimBoltFeatures(const World& world, SimStereoCameraSetup setup,
                  const SimBoltFeaturesOptions& options = {});

  double tailOffset_m() const override { return options_.tail_offset_m; }
  /// Back to the state after construction: no queued frames, frame 0, the seed's noise.
  models::DeviceStatus start() override;
  models::DeviceStatus measure(vision::BoltImagePoints& points) override;
  /// "projected": the true points projected, not measured in images (the file comment).
  std::string sourceName() const override { return "projected"; }
  std::string lastError() const override { return last_error_; }

  /// false: every following frame is kNoData (the bolt is hidden), until true again.
  void setVisible(bool visible) { visible_ = visible; }
  /// The noise-free raw pixels of the bolt now (no latency); false when not visible.
  bool truePixels(vision::BoltImagePoints& points) const;
  /// True pose of the left camera in the world now.
  Eigen::Isometry3d trueWorldPoseLeft() const;
  const SimStereoCameraSetup& setup() const { return setup_; }

 private:
  const World& world_;
  SimStereoCameraSetup setup_;
  SimBoltFeaturesOptions options_;
  std::mt19937_64 rng_;
  std::deque<std::pair<bool, vision::BoltImagePoints>> queue_;
  std::int64_t frame_ = 0;
  bool visible_ = true;
  std::string last_error_;
};

struct HoleMeasurementOptions {
  double position_sigma_px = 0.05;  ///< Noise of the entry centre's raw pixels, >= 0.
  double rotation_sigma_rad = 0.119 * 3.14159265358979323846 / 180.0;  ///< Per component.
  double axis_point_m = 0.07;  ///< The axis point's distance before the entry, > 0.
  std::uint64_t seed = 1;
};

struct HoleMeasurement {
  bool ok = false;
  std::string message;  ///< Why not, when !ok.
  /// The hole frame in the BELIEVED left camera frame (what MoveVFRequest::T_left_hole wants).
  Eigen::Isometry3d T_left_hole = Eigen::Isometry3d::Identity();
  /// Ground truth: the hole frame in the TRUE left camera frame.
  Eigen::Isometry3d T_left_hole_true = Eigen::Isometry3d::Identity();
};

/// See the file comment. `hole` is an environment feature of the world (e.g.
/// "Hole_RoadSide_CrossArm"). Never throws for an unknown name: ok = false with the reason.
HoleMeasurement measureHoleForServo(const World& world, const SimStereoCameraSetup& setup,
                                    const std::string& hole,
                                    const HoleMeasurementOptions& options = {});
/// The same with the true poses given: T_world_hole of the hole and T_world_left of the
/// true left camera (World::trueWorldPose(setup.left_frame) * setup.T_frame_left_true),
/// e.g. as they were at an earlier time.
HoleMeasurement measureHoleForServo(const SimStereoCameraSetup& setup, const std::string& hole,
                                    const Eigen::Isometry3d& T_world_hole,
                                    const Eigen::Isometry3d& T_world_left,
                                    const HoleMeasurementOptions& options = {});

}  // namespace linework::sim
