// Model-based initialisation from the stereo point cloud: a dense disparity map of the
// rectified pair (OpenCV's semi-global matching) turned into points of the LEFT camera,
// and the object's model registered to them from a pose prior by point-to-plane ICP
// that keeps the prior along the directions the cloud does not constrain.
//
// ## Stereo cloud (stereoCloud)
//
// The raw pair is rectified with calibration::StereoRectifier (cv::stereoRectify with
// alpha = 0 and CALIB_ZERO_DISPARITY, the calibrated intrinsics, distortion and
// T_left_right). cv::StereoSGBM (Hirschmueller, "Stereo processing by semiglobal
// matching and mutual information", IEEE TPAMI 30(2), 2008; OpenCV's block-cost variant)
// gives the disparity d (1/16 px) of each rectified left pixel, with
//  - a uniqueness test (the best cost beats the second best by uniqueness_ratio %),
//  - a left-right consistency check (disp12_max_diff_px),
//  - OpenCV's speckle filter (connected regions smaller than speckle_window_px whose
//    disparity varies by less than speckle_range_px are removed),
// and then Linework's own: pixels within edge_erode_px of an invalid pixel or of a
// disparity jump larger than jump_px are dropped (SGBM's "foreground fattening": its
// block and its smoothness term carry the near disparity a few pixels past an occluding
// edge, onto the background), pixels without texture (mean |dI/du| over the block below
// min_texture: their disparity is the smoothness term's fill-in), and depths outside
// [min_depth_m, max_depth_m]. The search runs from disparity 0 (search_to_infinity), so
// that a far background gets its own disparity and its edge is a jump, and both images
// are padded on the left so that SGBM's blind first columns are only those whose match
// is truly outside the right image.
// A rectified pixel (u, v) with disparity d is, in the RECTIFIED left frame,
//   p_rect = (u - cx, v - cy, f) b / d        (f, cx, cy from P1; b = -P2(0,3) / f)
// and in the raw left camera frame p_left = R1^T p_rect (R1 = R_rect1_left). Depth noise:
// sigma_z = z^2 / (f b) sigma_d; at 1.55 m with the lw6 pair (f = 554 px, b = 0.30 m) one
// pixel of disparity is 14.5 mm of depth.
//
// Texture matters: SGBM measures disparity where the intensity varies ALONG the rows of
// the rectified images. A horizontal bar seen by a horizontal baseline has its long edges
// along the epipolar lines, where the matching cost is flat; those pixels are refused by
// the uniqueness test or filled by the smoothness term from the nearest vertical
// structure (insulators, ends, holes). The cloud of an untextured bar is therefore
// sparse and its in-plane directions are constrained only where such structure is.
//
// ## Registration (registerModelToCloud)
//
// Model: oriented surface samples of the object in its own frame (sampleSurface: a grid
// of step sample_step_m on each face polygon of a ViSP .cao model and rings on its
// cylinders, the outward normals). At the prior T_cam_obj, only samples that face the
// camera (n . p < -cos(max_view_angle) |p|), project into the left image and are not
// hidden by a nearer sample of the model (point z-buffer of zbuffer_cell_px cells, depth
// tolerance zbuffer_tolerance_m) are kept: a face the camera cannot see has no points in
// the cloud and would attract points of what is behind it.
// Cloud: the points inside the object-frame bounding box of the visible samples grown by
// crop_margin_m and projecting within silhouette_margin_px of the visible samples' image
// (the prior's error in pixels), reduced by a voxel grid (pcl::VoxelGrid, voxel_m) and freed of
// isolated points (pcl::StatisticalOutlierRemoval, outlier_neighbours, outlier_sigma). ICP: the
// CLOUD is moved onto the model placed at the prior (so the normals are the model's exact ones, not
// normals estimated from noisy points). With T the transform of the cloud (identity at the start),
// each iteration
//  1. matches each cloud point p' = T p to its nearest visible model sample q, normal n
//     (pcl::KdTreeFLANN), dropping matches farther than the stage's max_correspondence_m;
//  2. linearises the point-to-plane residual r = n . (p' - q) for the twist xi = [v; w]
//     about the centroid c of the matched points, p' <- p' + v + w x (p' - c):
//     J = [n^T, ((p' - c) x n)^T / L] with the rotation scaled by L, the RMS distance of
//     the matched points from c (so that all six columns are lengths and comparable), and
//     robust weights, Tukey's biweight (c = 4.685 s) or Huber (k = 1.345 s), with
//     s = 1.4826 MAD of r, at least sigma_floor_m;
//  3. solves H x = -g with H = sum w J^T J / sum w (dimensionless) on the CONSTRAINED
//     eigen-directions only (below) and applies T <- exp(xi) T.
// Stages of decreasing max_correspondence_m (the prior's error first, then a few times
// the depth noise), each iterated until the step is below converged_*. The result is
// T_cam_obj = T^-1 T_cam_obj_prior.
//
// ## Degeneracy (the bar sliding along its length)
//
// Point-to-plane residuals do not change when the model slides along a surface: a plane
// leaves its two in-plane translations and the rotation about its normal free, a long bar
// seen on its front face and top leaves its translation along its length, and a cylinder
// its axis. Plain ICP then drifts along such directions with whatever the outliers pull.
// Following Zhang, Kaess and Singh ("On degeneracy of optimization-based state
// estimation problems", ICRA 2016), the eigen-decomposition H = V diag(lambda) V^T of the
// normalised 6x6 matrix is analysed every iteration: an eigen-direction is CONSTRAINED
// when lambda >= min_eigenvalue (for a translation direction d, lambda is the weighted
// mean of (n . d)^2, i.e. the fraction of points whose normal is along d; 0.02 = "2% of
// the matched points face that way"), else degenerate. The update is their "solution
// remapping": the Gauss-Newton step projected onto the constrained eigen-directions,
// x = sum_{lambda_k >= min} v_k (v_k^T (-g)) / lambda_k, so the pose keeps its prior
// value along the degenerate ones (no slide) instead of taking a step the data do not
// support. Summary::constrained says how many of the six were constrained (at the last
// iteration), and degenerate_directions_obj lists the others in the OBJECT frame, each
// as [translation; rotation x L] of unit norm.
//
// ## Accuracy on the rendered default scene (measured, bench/vision_cloud_registration_bench)
//
// The robot's mast view, 1.55 m, true calibration, 1 grey level of noise, 30 priors 10-20 mm
// / 1-2 deg off (translation error 15.5 mm mean, rotation 1.40 deg):
//  - from the SGBM cloud: NOT USABLE. 26 of 30 accepted, translation error 20.4 mm mean,
//    rotation 1.63 deg: no better than the prior; started at the truth it moves 13 mm /
//    1.2 deg away. The render has no texture: SGBM measures disparity only at intensity
//    edges (the bar's slanted long edges barely change along the rows), and of the
//    textured points near the crossarm ~40% lie on the far ground with the crossarm's
//    disparity (fattening at an outline against a flat background, where there is no jump
//    to detect). The points that do lie on a surface have a median depth error of ~3.5 mm
//    (tests/vision/cloud_registration_test.cpp).
//  - from the renderer's depth with SGBM's noise (0.25 px of disparity): 30 of 30,
//    translation error 1.33 mm mean (1.9 mm p95), rotation 0.62 deg mean: what is left is
//    the prior's roll about the bar's axis, the one degenerate direction, kept.
// So the stereo path needs a textured scene (real images, or a textured render) or a depth
// sensor; on the rendered scene start the tracker from the prior (it converges there too).
//
// ## Status (nothing here throws for the content of the data)
//
//  - kInvalidInput: a prior that is not rigid or puts the model behind the camera,
//    images that do not match the rig, invalid options (Options::isValid's text).
//  - kTooFewPoints: the cloud (after cropping) or the matches of the last stage have
//    fewer than min_points points: e.g. an empty cloud ("the cloud has 0 points near the
//    model at the prior (need 200)"), the object out of view.
//  - kDegenerate: fewer than min_constrained eigen-directions are constrained (a single
//    plane gives 3: "only 3 of 6 directions constrained (need 4): ..."). T_cam_obj is
//    then the prior.
//  - kNotConverged: the last stage did not converge in max_iterations.
//  - kRejected: converged but implausible: point-to-plane RMS above max_rmse_m, inlier
//    fraction below min_inlier_fraction, or the pose farther than max_prior_* from the
//    prior. The pose is the estimate (do not use it).
//  - kOk: the pose, with the prior kept along any degenerate direction (constrained < 6).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/hardware.hpp>
#include <linework/models/mesh.hpp>
#include <linework/vision/tracked.hpp>
#include <linework/vision/tracker.hpp>

namespace linework::vision {

// ---------------------------------------------------------------------------------------
// Stereo cloud

struct StereoCloudOptions {
  /// Depth range kept, metres along the left camera's z; it also sets SGBM's disparity
  /// range [f b / max_depth_m, f b / min_depth_m] (rounded out to 16 disparities).
  double min_depth_m = 0.4;
  double max_depth_m = 4.0;
  /// Search disparities from 0 (the background's true disparity, so occluding edges show as
  /// jumps) instead of from f b / max_depth_m (faster, but a far background then takes a
  /// disparity of the range, often the near object's, spread by SGBM's smoothness term).
  bool search_to_infinity = true;
  int block_size_px = 5;          ///< SGBM block (odd, 1..11); P1 = 8 b^2, P2 = 32 b^2.
  int uniqueness_ratio_pct = 10;  ///< Best cost this % below the second best.
  int disp12_max_diff_px = 1;     ///< Left-right check tolerance (< 0 = off).
  int speckle_window_px = 100;    ///< Speckle filter region size (0 = off).
  int speckle_range_px = 2;       ///< Disparity variation within a speckle (px).
  int pre_filter_cap = 31;
  bool full_dp = false;   ///< SGBM with 8 paths (MODE_HH) instead of 5.
  int edge_erode_px = 2;  ///< Drop pixels this close to invalid pixels / jumps.
  /// A disparity change of more than jump_px over jump_window_px pixels (along a row or a
  /// column) is a jump. 1 px over 2 px: a plane seen as steeply as the crossarm's top face
  /// from the mast (0.3 m baseline, 0.8 m above it: 0.375 px/px) is not one.
  double jump_px = 1.0;
  int jump_window_px = 1;
  int stride_px = 1;  ///< Keep every n-th rectified pixel each way.
  /// Texture: pixels whose mean |dI/du| over the block (grey levels / px, Sobel) is below
  /// this are dropped (their disparity is the smoothness term's fill-in; 0 = off).
  double min_texture = 4.0;
  /// True when usable; `why` says which field is wrong.
  bool isValid(std::string* why = nullptr) const;
};

struct StereoCloud {
  bool ok = false;
  std::string message;  ///< "ok" or why no cloud was made.
  /// Points in the raw LEFT camera frame (metres), and the rectified left pixel and
  /// disparity of each.
  std::vector<Eigen::Vector3d> points_left_m;
  std::vector<Eigen::Vector2f> rectified_px;
  std::vector<float> disparity_px;
  std::vector<float> texture;  ///< Mean |dI/du| over the block (0 when not computed).
  int points = 0;              ///< Points made (kept even when the vectors are dropped).
  double focal_px = 0;         ///< Of the rectified pair (P1(0,0)).
  double baseline_m = 0;       ///< Of the rectified pair.
  int min_disparity_px = 0, num_disparities_px = 0;  ///< The SGBM range used.
  int valid_pixels = 0;        ///< Pixels with a disparity after SGBM's own checks.
  int eroded_pixels = 0;       ///< Of those, dropped near invalid pixels or jumps.
  int textureless_pixels = 0;  ///< Of those, dropped below min_texture.
  int range_pixels = 0;        ///< Of those, dropped outside the depth range.
  double elapsed_ms = 0;
  /// Depth standard deviation at z for a disparity sigma: z^2 / (f b) sigma_d.
  double depthSigma(double z_m, double disparity_sigma_px) const {
    return focal_px * baseline_m > 0 ? z_m * z_m / (focal_px * baseline_m) * disparity_sigma_px
                                     : std::numeric_limits<double>::quiet_NaN();
  }
  /// "stereo cloud: 12345 points (valid 20000, eroded 3000, out of range 100), d in
  /// [64, 144) px, 85 ms".
  std::string report() const;
};

/// Dense stereo points of the left camera (see the file comment). Never throws: a frame
/// that does not match the rig, or invalid options, gives ok = false with the reason.
StereoCloud stereoCloud(const models::StereoRig& rig, const models::StereoFrame& frame,
                        const StereoCloudOptions& options = {});

/// Points of a depth image registered to `camera`'s (distorted) image: pixel (u, v) with
/// depth z > 0 (along the optical axis) is z (x, y, 1), (x, y) = camera.undistort(u, v);
/// every stride_px-th pixel each way; pixels that do not undistort are skipped. A
/// depth sensor's cloud, or the renderer's depth to separate the registration from SGBM.
/// Empty for a depth image of another size than the camera or stride_px < 1.
std::vector<Eigen::Vector3d> depthCloud(const models::PinholeCamera& camera,
                                        const models::DepthImage& depth, int stride_px = 1);

// ---------------------------------------------------------------------------------------
// Model surface

/// Oriented surface samples of a model in its own frame.
struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points_m;
  std::vector<Eigen::Vector3d> normals;  ///< Unit, outward.
};

/// Samples every face (polygon, faces from points and from lines) of `cao` on a square
/// grid of step_m in its plane, inside the polygon, normal by the right-hand rule of its
/// vertex order (ViSP: counter-clockwise seen from outside), and every cylinder's side
/// on rings step_m apart with about step_m between samples. Lines and circles carry no
/// surface. Throws std::invalid_argument for step_m <= 0.
SurfaceSamples sampleSurface(const models::CaoModel& cao, double step_m);
/// The same for a triangle mesh, through models::toCao (coplanar triangles merged).
SurfaceSamples sampleSurface(const models::Mesh& mesh, double step_m);

// ---------------------------------------------------------------------------------------
// Registration

enum class CloudRegistrationStatus {
  kOk,
  kInvalidInput,
  kTooFewPoints,
  kDegenerate,
  kNotConverged,
  kRejected,
};
std::string_view toString(CloudRegistrationStatus status);

struct CloudRegistrationOptions {
  double sample_step_m = 0.005;    ///< Model surface grid (sampleSurface).
  double max_view_angle_deg = 85;  ///< Faces seen more obliquely are not sampled.
  double zbuffer_cell_px = 4;      ///< Self-occlusion test cells, left image pixels.
  double zbuffer_tolerance_m = 0.01;
  double crop_margin_m = 0.06;  ///< Around the visible model's box, object frame.
  /// Cloud points must also project within this of the visible model's image at the prior
  /// (the prior's error in pixels; 0 = off): SGBM's fill-in around an object's outline.
  double silhouette_margin_px = 10;
  double voxel_m = 0.005;       ///< Voxel grid of the cropped cloud (0 = off).
  int outlier_neighbours = 12;  ///< Statistical outlier removal (0 = off) ...
  double outlier_sigma = 2.5;   ///< ... of points this many sigma from their mean.
  /// Stages: max correspondence distance, metres, largest first. The first must exceed
  /// the prior's error at the ends of the model (20 mm + 2 deg over 0.9 m = 51 mm).
  std::vector<double> max_correspondence_m = {0.06, 0.03, 0.015, 0.01};
  int max_iterations = 30;  ///< Per stage.
  double converged_translation_m = 1e-4;
  double converged_rotation_deg = 0.005;
  double sigma_floor_m = 0.001;  ///< Lower bound of the robust scale s.
  /// Tukey's biweight (c = 4.685 s: residuals beyond it get no weight; SGBM's too-far
  /// points at occluding edges form a one-sided tail that Huber still follows) instead of
  /// Huber (k = 1.345 s).
  bool tukey = true;
  double min_eigenvalue = 0.02;      ///< Degeneracy threshold (see the file comment).
  int min_constrained = 4;           ///< Fewer constrained directions: kDegenerate.
  int min_points = 200;              ///< Cropped cloud points and last-stage matches.
  double max_rmse_m = 0.01;          ///< Weighted point-to-plane RMS of the last stage.
  double min_inlier_fraction = 0.3;  ///< Matches of the last stage / cropped points.
  double max_prior_translation_m = 0.15;
  double max_prior_rotation_deg = 8.0;
  bool isValid(std::string* why = nullptr) const;
};

struct CloudRegistrationSummary {
  CloudRegistrationStatus status = CloudRegistrationStatus::kInvalidInput;
  std::string message;  ///< "ok", or why refused.
  /// The registered T_cam_obj (the prior on kInvalidInput / kTooFewPoints / kDegenerate).
  Eigen::Isometry3d T_cam_obj = Eigen::Isometry3d::Identity();
  int model_samples = 0;   ///< Visible model samples at the prior.
  int cloud_points = 0;    ///< Input points.
  int cropped_points = 0;  ///< After crop, voxel grid and outlier removal.
  int inliers = 0;         ///< Matches of the last iteration.
  double inlier_fraction = std::numeric_limits<double>::quiet_NaN();
  double rmse_m = std::numeric_limits<double>::quiet_NaN();  ///< Weighted point-to-plane.
  int iterations = 0;                                        ///< All stages.
  bool converged = false;
  int constrained = 0;  ///< Eigen-directions with lambda >= min_eigenvalue (of 6).
  Eigen::Matrix<double, 6, 1> eigenvalues = Eigen::Matrix<double, 6, 1>::Zero();  ///< Ascending.
  double lever_m = 0;  ///< L, the rotation scale.
  /// c, the centroid of the last matches (the twists' pivot), in the object frame.
  Eigen::Vector3d centroid_obj_m = Eigen::Vector3d::Zero();
  /// Degenerate eigen-directions in the object frame, [t; r L] of unit norm each: the
  /// twist p -> p + t + r x (p - c) about the centroid c. Such a direction is in general a
  /// screw, not a pure rotation or translation (the crossarm's roll comes with some
  /// translation along it); the pose keeps the PRIOR'S COMPONENT along it, so its pure roll,
  /// say, may still change with the correction of the other directions.
  std::vector<Eigen::Matrix<double, 6, 1>> degenerate_directions_obj;
  double prior_offset_m = std::numeric_limits<double>::quiet_NaN();
  double prior_offset_deg = std::numeric_limits<double>::quiet_NaN();
  double elapsed_ms = 0;
  bool ok() const { return status == CloudRegistrationStatus::kOk; }
  /// One line: status, points, inliers, RMS, iterations, constrained directions (and the
  /// degenerate ones), offset from the prior, time; the message when not ok.
  std::string report() const;
};

/// Registers `model_obj` (samples in the object frame) to `cloud_cam_m` (points in the
/// camera frame) from T_cam_obj_prior. `camera`: the camera of the cloud's frame, for the
/// visibility of the model (the raw left camera for stereoCloud's points). Never throws.
CloudRegistrationSummary registerModelToCloud(const SurfaceSamples& model_obj,
                                              const models::PinholeCamera& camera,
                                              const Eigen::Isometry3d& T_cam_obj_prior,
                                              const std::vector<Eigen::Vector3d>& cloud_cam_m,
                                              const CloudRegistrationOptions& options = {});

// ---------------------------------------------------------------------------------------
// Stereo frame -> pose, and the tracker's initialisation

struct StereoRegistrationOptions {
  StereoCloudOptions cloud;  ///< Its depth range is replaced (below).
  CloudRegistrationOptions registration;
  /// The SGBM depth range: the visible model's depths at the prior +- this margin.
  double depth_margin_m = 0.25;
};

struct StereoRegistrationResult {
  StereoCloud cloud;  ///< Points dropped from the result unless asked (keep_points).
  CloudRegistrationSummary summary;
  bool ok() const { return summary.ok(); }
};

/// stereoCloud over the depth range of the model at the prior, then registerModelToCloud.
/// Never throws.
StereoRegistrationResult registerModelToStereo(const models::StereoRig& rig,
                                               const models::StereoFrame& frame,
                                               const SurfaceSamples& model_obj,
                                               const Eigen::Isometry3d& T_left_obj_prior,
                                               const StereoRegistrationOptions& options = {},
                                               bool keep_points = false);

/// The tracker initialised at the pose registered to the stereo cloud.
struct CloudInitResult {
  TrackedPose pose;  ///< tracker.initFromPose at the registered pose (kLost when refused).
  StereoRegistrationResult registration;
};
/// registerModelToStereo, then tracker.initFromPose(frame, registered pose) when kOk.
/// On a refusal the tracker is not touched: pose.status is kLost and
/// tracker.diagnostics() is unchanged; registration.summary says why.
CloudInitResult initTrackerFromStereoCloud(ModelTracker& tracker, const models::StereoRig& rig,
                                           const models::StereoFrame& frame,
                                           const SurfaceSamples& model_obj,
                                           const Eigen::Isometry3d& T_left_obj_prior,
                                           const StereoRegistrationOptions& options = {});

/// A re-initialisation source for ModelTracker::setStereoPosePrior: the model registered
/// to the stereo cloud of the frame, from `coarse` (e.g. the Environment DB and the
/// kinematics; called with the last good pose) or, when coarse is empty, from the last
/// good pose. Gives nullopt when there is no start or the registration refuses; `last`
/// (if given) receives each summary.
StereoPosePrior stereoCloudPosePrior(
    const models::StereoRig& rig, SurfaceSamples model_obj,
    std::function<std::optional<Eigen::Isometry3d>(const std::optional<Eigen::Isometry3d>&)> coarse,
    StereoRegistrationOptions options = {},
    std::shared_ptr<CloudRegistrationSummary> last = nullptr);

}  // namespace linework::vision
