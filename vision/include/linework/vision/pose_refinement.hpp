// Pose refinement of a static object on one stereo frame: from a pose prior (the
// Environment DB and the robot's kinematics, errors of centimetres and a degree) to the
// object's pose measured by the model-based stereo tracker (tracker.hpp), with its
// covariance and a status that refuses instead of returning a wrong pose.
//
// Why not one ModelTracker::initFromPose: a tracker expects the object where the last
// frame left it, within its moving-edge range (8 px). At the robot's default state the
// crossarm is ~1.55 m from the 640x480 pair (f = 554 px), where the default perturbation
// (crossarm 20 mm / 1 deg per axis, camera mount 2 mm / 0.3 deg) puts the model 5-40 px
// from its image: beyond the range, and the edges then lock onto the neighbouring
// parallel edge of the square tube (75 mm = 27 px apart) or stop half way. And KLT points
// must not be used on a single frame: they are created at the PRIOR pose (their 3D
// position comes from the face planes at that pose) and, tracked from the frame to the
// same frame, they do not move, so they pull the estimate back to the prior.
//
// ## Method
//
//  1. Coarse search (coarse_search_px > 0). The visible model edges at the prior pose are
//     sampled (every coarse_step_px) and projected into both images; the score of an
//     image-plane shift (du, dv) of the projection is the mean, over the samples, of the
//     image gradient magnitude along each sample's projected normal (left and right
//     together, Sobel, smoothed), sampled at the shifted positions. The shift is searched
//     over +-coarse_search_px in 2 px steps and then +-2 px in 1 px steps; the best shift
//     is turned into a rotation of the prior about the left camera centre (a pure image
//     shift for a distant object: R = rotation taking the ray of the model's image
//     centroid to the ray of the shifted centroid). This takes out the largest part of the
//     prior's error (its lateral translation and the camera mount's rotation), not its
//     depth (the stereo edges of step 2 fix that).
//  2. Coarse to fine. For each moving-edge range of `stages` (wide first, e.g. 20, 10, 5
//     px), the stereo edge tracker (edges only, no KLT, no sub-pixel refinement) is
//     initialised at the current pose and run (track() on the same frame pair) until the
//     pose change of one round is below converged_translation_m and converged_rotation_deg,
//     at most max_rounds_per_stage rounds. Each round is a full ViSP Gauss-Newton
//     (TrackerOptions::max_iterations iterations) from a fresh moving-edge search.
//  3. Final. The sub-pixel edge refinement of tracker.hpp ("Sub-pixel refinement": edges
//     searched again along the normals of every visible model curve, Gauss-Newton with
//     Huber weights, both cameras) on the converged pose. Its covariance s^2 (J^T W J)^-1
//     and weighted RMS residual are the result's.
//  3b. Rotation from each camera alone (rotation_from_mono). The stereo pose's rotation is
//     what a disparity error tilts: a focal-length error differing between the cameras
//     (default.yaml: 0.8 px each) makes the disparity error grow with the image column, so
//     the depth error grows along the 1.8 m bar and turns it about the vertical by up to
//     ~0.5 deg. A camera alone sees the bar's rotation through the perspective of its
//     edges, which a focal-length error only scales (and cx, cy errors of 0.2 px turn by
//     0.02 deg). So the sub-pixel refinement is run in the left camera alone and in the
//     right camera alone from the stereo pose (the right rotation mapped by the rig's
//     R_left_right), and the rotation of the result is their mean (quaternion average); the
//     translation stays the stereo one (the mono depth is the worse one).
//  3c. Covariance: the edges' covariance of step 3 plus the error they cannot see (the
//     calibration_disparity_sigma_px and extra_rotation_sigma_deg options): without it, a
//     caller using the covariance as a measurement (findHole's plane prior) would trust a
//     depth that is a calibration error of several millimetres off.
//  4. Acceptance. The result is kOk only when all hold, else kLost with the reason in
//     Summary::message (the pose is then NOT to be used):
//      - the last stage converged (pose change below the thresholds);
//      - the final residual <= max_residual_px;
//      - edge support = refined samples / visible model samples >= min_edge_support (a
//        model locked on the wrong edges, or a hidden object, has a fraction of its
//        samples on an intensity edge);
//      - the refined pose is within max_prior_translation_m / max_prior_rotation_deg of the
//        prior (the prior's error bound: a pose farther away is another object or a
//        wrong local minimum);
//      - the left and right rotations of step 3b agree within max_mono_spread_deg;
//      - the covariance is finite and positive.
//
// ## Accuracy (default scene at the robot's default state, 1.55 m)
//
// 1 px at 1.55 m is 2.8 mm across the view; disparity 1 px is z^2 / (f b) = 14.5 mm in
// depth. The sub-pixel edges have ~0.1-0.3 px error each; with ~1000 samples over the
// 1.8 m bar and its insulators, the rotation of the bar about the vertical (what turns
// the hole axis, the crossarm's +x, in the horizontal plane) is fixed by the depth
// difference of its two ends 1.8 m apart and its tilt by the insulators' height (0.2 m):
// bench/vision_pose_refinement_bench prints the measured distribution.
//
// ## Degenerate input
//
// Images not matching the rig, a missing right image, a prior that is not rigid or puts
// the object behind the camera: kInvalidInput with the reason. Nothing of the model in
// view, or nothing but noise at the model's place: kLost (a refusal), never a pose.
// refineObjectPose never throws for image content; it throws std::invalid_argument for
// invalid options and models::ParseError for an unreadable model (as ModelTracker).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>
#include <linework/vision/tracked.hpp>
#include <linework/vision/tracker.hpp>

namespace linework::vision {

struct PoseRefinementOptions {
  /// Settings of the underlying tracker (moving-edge mask, threshold, clipping, the
  /// sub-pixel refinement of step 3, ...). Its features are forced to edges only and its
  /// me.range_px is replaced per stage; its loss checks are not used (step 4 is).
  TrackerOptions tracker;
  /// Step 1: half-size of the image-plane shift search, px (0 = off). Default 40 px: the
  /// default perturbation's prior errors at 1.55 m reach ~30 px (3 sigma).
  int coarse_search_px = 40;
  double coarse_step_px = 3.0;  ///< Spacing of the model samples of step 1, px.
  /// Step 2: moving-edge search ranges, px, widest first. When steps 2-4 refuse with the
  /// first schedule, the next ones are tried in turn from step 1's pose (a wide first range
  /// can lock an edge onto its neighbour; a narrow one can stop short of a far prior), then
  /// all of them from the prior itself when step 1 moved it. An attempt stops as soon as a
  /// round leaves the prior's error bound (max_prior_*).
  std::vector<std::vector<int>> schedules = {{16, 8, 4}, {12, 6, 3}, {8, 4}, {24, 12, 6, 3}};
  int max_rounds_per_stage = 6;
  /// A round moved the pose by less than both: the stage converged.
  double converged_translation_m = 2e-4;
  double converged_rotation_deg = 0.01;
  /// Step 3b: the rotation from each camera alone (see the file comment), averaged.
  bool rotation_from_mono = true;
  /// Error the edges cannot see, added to the covariance (step 3c): the calibration's
  /// disparity error (px; default.yaml's calibrated pair ~0.3 px, measured depth errors of
  /// the refinement ~6 mm RMS at 1.55 m = 0.4 px) as a depth variance along the line of
  /// sight, (z^2 / (f b) sigma_d)^2, and a rotation floor (deg per axis; the ~0.15 deg
  /// systematic difference between the rendered edges and the model seen with the true
  /// calibration). 0 = the edges' covariance only.
  double calibration_disparity_sigma_px = 0.4;
  double extra_rotation_sigma_deg = 0.1;
  /// Step 4: the left and right rotations of step 3b may differ by at most this.
  double max_mono_spread_deg = 1.0;
  /// Step 4 thresholds.
  double max_residual_px = 1.0;
  double min_edge_support = 0.5;
  /// The prior's error bound. Defaults: the default perturbation's crossarm error (20 mm
  /// and 1 deg per axis: 3-D norms of 80 mm and 4 deg at the 99.9% point of chi(3)) plus the
  /// camera mount's (2 mm, 0.3 deg), with margin.
  double max_prior_translation_m = 0.15;
  double max_prior_rotation_deg = 8.0;
  /// True when usable; `why` says which field is wrong.
  bool isValid(std::string* why = nullptr) const;
};

struct PoseRefinementSummary {
  TrackStatus status = TrackStatus::kNotInitialised;
  std::string message;                                             ///< "ok", or why refused.
  Eigen::Vector2d coarse_shift_px = Eigen::Vector2d::Zero();       ///< Step 1's shift (left image).
  double coarse_score = std::numeric_limits<double>::quiet_NaN();  ///< Its mean gradient.
  /// Attempt of the result: schedules[schedule % n], from the prior unshifted when >= n.
  int schedule = 0;
  int rounds = 0;          ///< Tracker rounds of step 2, all stages.
  bool converged = false;  ///< The last stage converged.
  double last_step_m = std::numeric_limits<double>::quiet_NaN();    ///< Last round's change.
  double last_step_deg = std::numeric_limits<double>::quiet_NaN();  ///< Last round's change.
  std::string message_detail;  ///< Which part did not converge, when one did not.
  double mono_rotation_change_deg = std::numeric_limits<double>::quiet_NaN();  ///< Step 3b.
  double mono_rotation_spread_deg = std::numeric_limits<double>::quiet_NaN();  ///< Left vs right.
  int edge_features = 0;   ///< Moving edges of the last round (both cameras).
  int refine_samples = 0;  ///< Sub-pixel samples used (both cameras).
  double edge_support = std::numeric_limits<double>::quiet_NaN();      ///< Step 4.
  double residual_px = std::numeric_limits<double>::quiet_NaN();       ///< Step 3's RMS.
  double prior_offset_m = std::numeric_limits<double>::quiet_NaN();    ///< |t - t_prior|.
  double prior_offset_deg = std::numeric_limits<double>::quiet_NaN();  ///< Geodesic.
  /// One line: status, rounds, residual, support, offset from the prior, 1-sigma.
  std::string report() const;
};

struct PoseRefinementResult {
  /// T_left_obj in "left_camera" with its covariance (tracked.hpp's convention);
  /// status as the summary's. On refusal the pose is the last estimate (do not use it).
  TrackedPose pose;
  PoseRefinementSummary summary;
  bool ok() const { return summary.status == TrackStatus::kOk; }
};

/// Refines T_left_obj_prior on one stereo frame of a static scene (see the file comment).
/// `cao_file`: the object's tracker model in its own frame (e.g. the crossarm assembly,
/// tracker_model.hpp's assemblyTrackerModel written with models::writeCao).
PoseRefinementResult refineObjectPose(const models::StereoRig& rig,
                                      const models::StereoFrame& frame, const std::string& cao_file,
                                      const Eigen::Isometry3d& T_left_obj_prior,
                                      const PoseRefinementOptions& options = {});

/// The same for a prior in the world: T_left_obj_prior = T_world_left^-1 T_world_obj_prior;
/// the result is also given in "world" (world_pose: T_world_obj with the covariance
/// rotated into world; T_world_left taken as exact).
struct WorldPoseRefinementResult : PoseRefinementResult {
  TrackedPose world_pose;
};
WorldPoseRefinementResult refineObjectPoseInWorld(const models::StereoRig& rig,
                                                  const models::StereoFrame& frame,
                                                  const std::string& cao_file,
                                                  const Eigen::Isometry3d& T_world_left,
                                                  const Eigen::Isometry3d& T_world_obj_prior,
                                                  const PoseRefinementOptions& options = {});

}  // namespace linework::vision
