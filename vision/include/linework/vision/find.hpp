// Find: the paper's Find/Hole/<feature>/<Mode>. Measures a hole of the Environment DB
// with the calibrated stereo pair and returns its centre (TrackedPoint) and its frame
// (TrackedPose), with covariance, in the left camera frame and in the world; the caller
// may write the result back into the Environment DB (updateEnvironment).
//
// Frames: T_world_left is the pose of the left camera in the Environment DB's world (from
// the Robot DB's stereo mount and state, or a tracked pose). Results in "left_camera"
// are independent of it; results in "world" use it as exact (its own uncertainty is not
// propagated).
//
// Auto mode (findHole):
//  1. Prediction. The hole's entry circle (centre, axis = feature +z, radius =
//     diameter / 2) comes from the Environment DB, or, when a tracked pose of the owning
//     object is given, from that pose times the DB's T_obj_feature. It is put in each
//     camera and projected with lens distortion (projectCircle): the predicted ellipse.
//  2. Detection in each image (detectHole, hole_detection.hpp; default the rim model with
//     the bore interior, given per image the image direction of the line of sight projected
//     onto the face (the lines of constant bore shading) and where the exit rim, depth_m
//     along the axis, is seen, both from the prior centre and axis): the search radius is widened
//     to 3 f prior_sigma_m / z (the prior's own uncertainty: at the robot's default state, 1.55 m
//     away, the default perturbations put the hole 10-30 px from its prediction), each image gives
//     up to max_candidates coarse rim candidates, and the left x right pairs are triangulated and
//     ranked (pairCandidates in find.cpp: epipolar residual, distance from the prior laterally and
//     along the line of sight, the two coarse scores); the best pair whose fine fits both pass, and
//     whose residuals are within max_model_rms_ratio of each other and whose semi-major axes
//     are within max_size_mismatch of the circle's at the pair's triangulated depth, is used.
//     This stereo test is
//     what rejects the look-alikes near the hole (the crossarm's end, the held bolt's tip, the pin
//     insulator).
//  2b. Partly hidden hole (options.match_partly_hidden). At the robot's default state the
//     held bolt's end is in view near the hole: in some draws it lies next to or over the
//     hole in ONE image, the rim fit there fails (its patch holds the bolt's edge: the
//     fitted ellipse collapses to 0.8 px or grows by > 20%) and no pair passes; this is not
//     image noise (another capture of the static scene is the same). Then the patch around a
//     hole accepted in one image (src; from the tried pairs, else the single-image
//     detection) is matched into the other (dst): template T_k = I_src(c_src + k), compared
//     with I_dst(c + A k), A the local map between the images induced by the face plane (the
//     prior's normal through the pair's point); residuals beyond match_outlier_dn get no
//     weight (Tukey), so the occluder drops out. Positions c in the epipolar band of c_src
//     (depths within the prior's gate, +-2 px across) are ranked by matched - contradicted
//     fractions of the hole's contrast energy e_k = (T_k - F)^2 (F the face level):
//     matched where dst agrees, contradicted where dst shows the bare face where the template
//     has the hole (a hidden part shows the occluder instead). Sub-pixel by a 0.2 then 0.05
//     px grid; accepted when matched >= min_matched_fraction, contradicted <=
//     max_contradicted_fraction, weighted RMS <= detection.max_model_rms_dn and the pair
//     passes the stereo and prior gates of step 2. The dst centre's covariance is the src
//     centre's (mapped by A) + the match's s^2 H^-1 + (0.25 px)^2: the bore seen through the
//     hole is deeper than the rim and matches with ~0.2 px less disparity (measured on
//     unhidden holes at 1.55 m). FindView::matched says which image was matched. Measured on
//     the InsertBolt draws: the right centres of seeds 42 and 94 within 0.35 px of the truth
//     (matched 0.67 and 0.42, contradicted 0.04); where the hole is hidden by more than about
//     three quarters (seeds 7, 87) every position is refused (contradicted 0.12-0.45).
//     Either image failing gives kNotFound with both reasons (and step 2b's).
//  3. Conic bias correction. The centre of the image of a circle is not the image of its
//     centre: for a circle of radius r at depth z seen at tilt theta the offset is of
//     order f r^2 sin(theta) cos(theta) / z^2 (0.02-0.05 px for 9 mm at 1 m, f = 554;
//     lens distortion adds to it). With the current 3D estimate of the centre and the
//     prior axis, projectCircle gives, per camera, b = ellipse centre - projected centre,
//     and the measured centres are corrected by -b; the centre is re-triangulated and the
//     correction repeated once (the bias varies slowly with the centre, so the residual
//     error is second order: below 1e-3 px). FindSummary reports b.
//  4. Triangulation: the maximum-likelihood point for the two corrected centres with
//     their 2x2 covariances Sigma_l, Sigma_r (detection covariance plus
//     options.extra_sigma_px^2 I): start at triangulate() (kOptimal, isotropic), then
//     Gauss-Newton on sum_i r_i^T Sigma_i^-1 r_i (r_i the raw-pixel reprojection
//     residuals). Covariance (J^T W J)^-1, J the 4x3 projection Jacobian, W the block
//     inverse covariance (the first-order covariance of the estimate).
//  5. Optional plane prior (options.plane_prior_sigma_m > 0, or a tracked object pose
//     with a finite covariance): the entry plane of the prior (through the prior centre,
//     normal the prior axis) is added as a measurement n.(p - p0) = 0 of standard
//     deviation sigma_n (plane_prior_sigma_m; for a tracked pose, when plane_prior_sigma_m
//     is 0, sigma_n^2 = n^T (C_t + [l]x C_r [l]x^T) n with C_t, C_r its translation and
//     rotation covariances and l the hole's lever arm from the object origin). This is a MAP
//     estimate: it is right only when the prior's depth along the axis is as good as
//     stated. Stereo alone determines the depth to about z^2 sqrt(2) sigma / (f b)
//     (2.5 mm at 1 m for sigma = 0.3 px, f = 554 px, b = 0.3 m), the plane prior helps
//     along the axis only.
//  6. Outputs: the centre in both frames; the hole frame with the measured origin and
//     the prior orientation (the axis of a 10 px ellipse is not measurable to better
//     than several degrees; the rotation covariance is that of the tracked object pose
//     when given, else NaN = unknown); residual = RMS of the reprojection residuals.
//
// Accuracy: what limits it (default rig: 640x480, f = 554 px, b = 0.3 m; hole 18 mm).
//   Noise bound (Cramer-Rao, per centre coordinate). A rim of contrast C (grey levels)
//   blurred to an edge of sigma_e px has a peak gradient C / (sqrt(2 pi) sigma_e); with
//   image noise sigma_n each pixel across the edge locates it to sigma_n sqrt(2 pi)
//   sigma_e / C, and about 2 pi a * 2 such pixels (a = semi-axis, ~2 pixels across the edge)
//   share the 2 centre coordinates (each sees half of the rim): sigma_c ~
//   sigma_n sqrt(2 pi) sigma_e / (C sqrt(2 pi a)). At 1 m (a = 5 px), C = 50, sigma_e = 0.7,
//   sigma_n = 2: sigma_c ~ 0.013 px. Then, for a point near the optical axis at range z,
//   lateral sigma = z sigma_c / f = 0.02 mm and depth sigma = z^2 sqrt(2) sigma_c / (f b) =
//   0.11 mm: the 1 mm goal (99% of trials within 1 mm; depth dominates, so 2.58 sigma_z <=
//   1 mm: sigma_z <= 0.39 mm, a disparity sigma of 0.065 px, 0.046 px per centre
//   coordinate) is WITHIN the noise bound by ~3.5x.
//   Measured (vision_find_bench 100 view, 1 m views, 2 DN; rim model with the bore
//   interior, the exit offset fitted; images rendered with the simulated camera's default
//   2 x 2 supersampling): found 100 of 100, 100 within 1 mm; error 0.34 mm RMS (along the
//   line of sight 0.33 mm, across 0.09 mm), 95% 0.64 mm, max 0.99 mm. Per image the
//   ellipse centre is 0.04-0.05 px RMS per coordinate off the true one (correlation of the
//   two images 0.2), a disparity error of 0.054-0.058 px RMS: ~3x the noise bound; the rest
//   is the bore model's mismatch (32 facets, perspective across the hole, the renderer's
//   per-vertex lighting). Two causes of the former 0.09-0.11 px were found and removed:
//   the renderer's 4 MSAA samples per pixel (quantised edge coverage; sim_camera.hpp,
//   "Supersampling": 84 of 100 within 1 mm before) and, in views within ~13 deg of the
//   axis, where the exit shows through the bore, the exit's offset taken from the prior
//   (1 deg off moves it ~0.7 px; the fit now measures it: 95 -> 100 of 100).
//   With the former quadratic interior and no supersampling it was 0.10-0.22 px (58 of
//   100 within 1 mm, 15 not found: the crossarm's edges filled the coarse candidates, see
//   hole_detection.hpp step a).
//   At the robot's default state (1.55 m) the noise bound is ~0.03 px, the measured
//   detection error 0.05-0.6 px, and the believed-versus-true calibration of the default
//   perturbations (cx, cy 1.5 px, fx 2 px) dominates: exact pixels triangulate 5-90 mm
//   off in depth (a 1 px disparity error is z^2 / (f b) = 14 mm there). The covariance
//   of the result does not include calibration error.
//
// Manual mode (findHoleManual): the operator's pixels (raw, distorted) are triangulated
// the same way, with covariance options.manual_sigma_px^2 I per pixel, no bias correction
// (a click aims at the centre it sees, i.e. at the ellipse centre; the bias is below click
// precision).
//
// Errors: an unknown feature (or one that is not a hole) throws std::invalid_argument
// listing the holes of the DB; invalid options throw std::invalid_argument. Everything
// found in the images is a status: kNotFound (with the reasons), kDegenerate (parallel
// rays / behind a camera), kInvalidInput (image size not matching the calibration: the
// message says which).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/hardware.hpp>
#include <linework/vision/hole_detection.hpp>
#include <linework/vision/tracked.hpp>

namespace linework::vision {

struct FindOptions {
  HoleDetectionOptions detection;
  /// Added in quadrature to each detected centre's covariance, px: measurement error that
  /// the fit does not see. Default 0.04 px: with the rim model and the bore interior
  /// (hole_detection.hpp) the rendered default scene at 0.9-1.1 m gives per-image centre
  /// errors of 0.04-0.05 px RMS per coordinate (vision_find_bench 100 view), nearly
  /// independent between the images and of mean below 0.02 px; the fit itself says
  /// 0.01-0.02 px (noise only), so sqrt(0.044^2 - 0.017^2) ~ 0.04 px is the model's share.
  /// At the default robot state the calibration's error, which no covariance here
  /// includes, dominates (see "Accuracy"). 0 = fit only.
  double extra_sigma_px = 0.04;
  /// Manual mode: 1-sigma error of a clicked pixel, px.
  double manual_sigma_px = 1.0;
  /// Step 3 of the file comment.
  bool correct_conic_bias = true;
  /// Step 5: the prior entry plane as a measurement of this 1-sigma (m); 0 = off (unless
  /// a tracked object pose with covariance is given).
  double plane_prior_sigma_m = 0.0;
  /// Gauss-Newton iterations of step 4.
  int max_iterations = 10;
  /// 1-sigma error per axis of the prior hole position, m (step 2): the search radius in
  /// each image is max(detection.search_radius_px, 3 f sigma / z), at most
  /// max_search_radius_px, and stereo pairs of candidates farther than 4 sigma from the
  /// prior are refused. Default 0.025 m: the default perturbations (CrossArm 20 mm and
  /// 1 deg at the 0.84 m lever arm of the hole, camera mount 2 mm / 0.3 deg) give about
  /// 20-25 mm per axis. 0 = use detection.search_radius_px only.
  double prior_sigma_m = 0.025;
  double max_search_radius_px = 60.0;
  /// Largest RMS reprojection residual (px) of a stereo pair of candidates: the epipolar
  /// consistency test of step 2. Calibration errors pass through it: the default
  /// perturbations (cx, cy 1.5 px per camera) put the true pair up to ~3 px RMS off.
  double max_pair_residual_px = 6.0;
  /// 1-sigma disparity error of the calibration, px, for the depth gate of step 2: the
  /// prior's depth sigma is sqrt(prior_sigma_m^2 + (z^2 / (f b) * this)^2). Default 2 px
  /// (cx errors of 1.5 px per camera).
  double calibration_disparity_sigma_px = 2.0;
  /// Step 2: a pair whose two rim fits leave residuals (model_rms_dn) in a ratio above this
  /// is refused, the worse fit rejected. The two images of one hole have the same noise and
  /// a similar mismatch of the bore model: measured at most 1.95 over 100 views at 1 m and
  /// 1.5 at the default robot state (vision_find_bench); the held bolt's end over the rim in
  /// one image (InsertBolt draw 42 of the former ready pose) gives 4.
  double max_model_rms_ratio = 2.5;
  /// Step 2: a fine fit whose semi-major axis differs from that of the rim's image at the
  /// pair's triangulated depth (the prior's normal) by more than this fraction is rejected.
  /// Fits of the hole are within 3% (vision_find_bench 100 view: 1-2% small, the blur's
  /// shrinking of a curved contour); one that locked onto the exit rim seen through a
  /// near-axis bore was 17% small and put the centre 0.5 px (2.7 mm at 1 m) off.
  double max_size_mismatch = 0.08;
  /// Candidate pairs refined at most before giving up.
  int max_pairs_tried = 6;
  /// Step 2b: when no pair passes, a hole accepted in one image is matched into the other.
  bool match_partly_hidden = true;
  /// Step 2b: residuals (grey levels) beyond which a pixel gets no weight in the match.
  double match_outlier_dn = 12.0;
  /// Step 2b: the least fraction of the hole's contrast energy the match must explain.
  double min_matched_fraction = 0.25;
  /// Step 2b: the largest fraction of the hole's contrast energy where the other image shows
  /// the bare face (the hole is not there, rather than hidden).
  double max_contradicted_fraction = 0.1;
  bool isValid(std::string* why = nullptr) const;
};

/// Per-camera details of a Find.
struct FindView {
  Ellipse predicted;        ///< Where the prior puts the rim.
  HoleDetection detection;  ///< Auto mode only.
  Eigen::Vector2d measured_px = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  ///< Ellipse centre (auto) or the clicked pixel (manual), raw pixels.
  Eigen::Vector2d bias_px = Eigen::Vector2d::Zero();  ///< Conic bias removed (step 3).
  Eigen::Matrix2d covariance_px2 =
      Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector2d reprojection_px =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  ///< Projection of the found centre.
  /// True when this image's centre was found by matching the other image's hole (step 2b);
  /// detection then holds the predicted shape at the matched centre.
  bool matched = false;
  double matched_fraction = 0.0;  ///< Of the hole's contrast energy explained (step 2b).
};

struct FindSummary {
  TrackStatus status = TrackStatus::kNotInitialised;
  std::string message;  ///< Why, when not kOk.
  bool manual = false;
  FindView left, right;
  int iterations = 0;
  double final_cost = std::numeric_limits<double>::quiet_NaN();  ///< Weighted squared residual.
  bool plane_prior_used = false;
  double prior_offset_m = std::numeric_limits<double>::quiet_NaN();  ///< |found - prior centre|.
  /// One line: status, centre in world (mm), 1-sigma (mm), residual.
  std::string report() const;
};

struct FindResult {
  TrackedPoint centre_left;   ///< Frame "left_camera".
  TrackedPoint centre_world;  ///< Frame "world".
  TrackedPose hole_left;      ///< T_left_hole, feature axes.
  TrackedPose hole_world;     ///< T_world_hole.
  FindSummary summary;
  bool ok() const { return summary.status == TrackStatus::kOk; }
};

/// The hole features of `scene`, comma separated (for messages).
std::string holeNames(const models::Environment& scene);

/// Auto mode; see the file comment. `object_pose` (optional) is a tracked pose of the
/// object that owns the feature, in "world" or in "left_camera".
FindResult findHole(const models::StereoRig& rig, const models::Image& left,
                    const models::Image& right, const models::Environment& scene,
                    const std::string& feature, const Eigen::Isometry3d& T_world_left,
                    const FindOptions& options = {}, const TrackedPose* object_pose = nullptr);

/// Manual mode: the hole centre's raw pixel in each image.
FindResult findHoleManual(const models::StereoRig& rig, const Eigen::Vector2d& pixel_left,
                          const Eigen::Vector2d& pixel_right, const models::Environment& scene,
                          const std::string& feature, const Eigen::Isometry3d& T_world_left,
                          const FindOptions& options = {});

/// Writes a successful Find into the DB: the feature's world pose becomes
/// result.hole_world.T_frame_obj (Environment::setWorldPose). When the DB refuses that
/// (a drilled hole moved more than 10 mm off its face), the owning object is moved
/// rigidly instead, so that the hole's frame becomes T_frame_obj (its axis turns the
/// object when the axis came from the object's tracked pose). Returns a sentence saying what was
/// updated. Throws std::invalid_argument when the result is not ok.
std::string updateEnvironment(models::Environment& scene, const std::string& feature,
                              const FindResult& result);

/// The same rule for a feature's measured world pose, however it was measured (Find, or
/// MoveVF's re-placed hole): the feature moves to T_world_feature, or its owning object
/// moves rigidly so that it lands there. Throws std::invalid_argument for a feature that is
/// not a hole of the scene.
std::string updateEnvironment(models::Environment& scene, const std::string& feature,
                              const Eigen::Isometry3d& T_world_feature);

}  // namespace linework::vision
