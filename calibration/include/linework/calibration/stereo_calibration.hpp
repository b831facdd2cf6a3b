// Mono and stereo camera calibration from target detections: OpenCV initialisation,
// joint Ceres refinement with a robust loss and listed outlier rejection, standard
// deviations from the Ceres covariance, cross-validation, epipolar check and warnings.
//
// ## Model
//
// Each camera is a models::PinholeCamera (OpenCV's radial-tangential model, intrinsic
// vector [fx fy cx cy k1 k2 p1 p2 k3], pixel (0, 0) = centre of the top-left pixel).
// The left camera is the origin (this fixes the gauge). Unknowns:
//   - intrinsics of each camera (9 each; k3 and/or p1 p2 can be held at their initial
//     value, see CalibrationOptions),
//   - for stereo, T_right_left as a rotation vector r (rad) and a translation t (m): OpenCV's
//     [R|T] (p_right = R p_left + T), the parameterisation of the file's
//     std_dev_extrinsics; the rig's T_left_right is its inverse,
//   - for every view v, the board pose T_left_target_v (rotation vector, translation).
// Residual of corner i (target point P_i, see targets.hpp) seen at pixel m in view v:
//   left:   m - pi_L(T_left_target_v P_i)
//   right:  m - pi_R(T_right_left T_left_target_v P_i)
// (pi = PinholeCamera::project), in pixels.
//
// ## Method
//
// 1. cv::calibrateCamera per camera (all views where it sees the target), giving the
//    initial intrinsics, the board poses (left camera) and each camera's mono RMS.
// 1b. Stereo chessboards: a view whose right image listed its corners in an order
//    rotated by a symmetry of the grid (180 deg; also 90/270 for square grids) is
//    relabelled when the rig it implies disagrees with the other views' rig and the
//    rotated labels agree (src/grid_symmetry.hpp gives the test); the view is then used
//    like any other and listed in views_relabelled.
// 2. Stereo: cv::stereoCalibrate with CALIB_FIX_INTRINSIC on the corners both cameras
//    see, giving the initial T_right_left.
// 3. Ceres (Levenberg-Marquardt, dense Schur) refines everything jointly. Pass 1 uses a
//    Huber loss of scale huber_px on each corner's residual norm. Then the noise is
//    estimated robustly, sigma = 1.4826 median(|residual coordinates|), and every corner
//    whose residual norm exceeds max(outlier_sigmas sigma, outlier_min_px) is rejected
//    (for Gaussian noise the norm is Rayleigh: P(norm > 5 sigma) = exp(-12.5) = 4e-6);
//    a view that loses more than half its corners is rejected whole. Re-solve and repeat
//    until nothing more is rejected (at most max_rejection_passes); the final solve is
//    plain least squares on the inliers, so the covariance below is the Gauss-Newton one.
//    Every rejection is listed (view, camera, id, pixel, residual).
// 3b. Circle grids, after the first pass: each measured blob centroid is replaced by the
//    centroid minus its perspective offset from the image of the circle's centre,
//    computed at the current estimate through the full lens model
//    (src/circle_centre_bias.hpp), and the problem is re-solved; twice. Residuals,
//    rejections and the covariance then refer to the corrected measurements (the pixels
//    listed are the corrected ones).
//
// ## Report definitions
//
//   rms_px         sqrt(mean over all inlier corners of BOTH cameras of |residual|^2), px:
//                  the root mean square of the residual vector norms (OpenCV's
//                  calibrateCamera / stereoCalibrate return value is the same quantity)
//   left/right rms the same over one camera's corners
//   per_view       the same per view (and camera)
//   sigma_px       noise estimate per coordinate, sqrt(sum |r|^2 / (2 N - p)), N corners,
//                  p free parameters
//   std_dev        1-sigma standard deviations: sqrt(diag(C)) with C = sigma_px^2 (J^T J)^-1
//                  (ceres::Covariance, DENSE_SVD, J at the solution, inliers only). Valid
//                  when the noise is white and the model right; they do not include the
//                  detector's bias. Baseline: sqrt(t^T C_t t) / |t|.
//   cross_validation_px   k-fold over views (cross_validation_folds): the calibration
//                  is re-solved without the fold's views; each held-out view's board pose
//                  is then fitted with the cameras fixed, using both cameras' corners; the
//                  RMS of those held-out residual norms. An overfitted model (too many
//                  distortion terms, too few views) shows as cross_validation_px well
//                  above rms_px (expected ratio ~ 1 + a few %).
//   cross_validation_transfer_px   for the same held-out stereo views: pose from the left
//                  camera's corners only, RMS of the right camera's predicted corners. It
//                  tests T_left_right and the right intrinsics on unseen data.
//   epipolar_rms_px  corners seen by both cameras, undistorted and rectified
//                  (computeRectification of calibration_file.hpp); RMS of the vertical
//                  disparity v_left - v_right in the rectified images. With white corner
//                  noise sigma it is ~ sqrt(2) sigma (rectified pixels), whatever the rig.
//
// ## Warnings (CalibrationResult::warnings, one line each)
//
//   - coverage: the image is split into 3 x 3 regions; a region of a camera with fewer
//     than coverage_min_fraction of the corners one would expect there (N / 9) is named
//     ("left camera: no or few corners in the top-left, bottom-right of the image ...").
//   - stereo consistency: rms_px > stereo_inconsistency_ratio times the larger mono RMS
//     (the images may not be synchronised, or the rig moved); views whose stereo RMS is
//     more than 3 times the median while their mono RMS are normal are named.
//   - fewer than 6 views used, and rejected corners/views.
//
// ## Degenerate input
//
// calibrateMono/calibrateStereo throw std::invalid_argument (message says what) when
// fewer than min_views views have the target (in both cameras for stereo), when image
// sizes differ between views of one camera, or for invalid options. If OpenCV's
// initialisation or Ceres fail the Summary says so (termination kFailed) and the result
// holds the last estimate.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/calibration/targets.hpp>
#include <linework/models/camera.hpp>

namespace linework::calibration {

struct CalibrationOptions {
  bool fix_k3 = false;          ///< Hold k3 at 0 (OpenCV's CALIB_FIX_K3).
  bool fix_tangential = false;  ///< Hold p1 = p2 = 0 (CALIB_ZERO_TANGENT_DIST).
  double huber_px = 1.0;        ///< Huber scale of the first pass, px.
  double outlier_sigmas = 5.0;  ///< Rejection threshold in robust sigmas (of the norm).
  double outlier_min_px = 0.5;  ///< Never reject below this residual norm, px.
  int max_rejection_passes = 3;
  int max_iterations = 100;        ///< Ceres iterations per solve.
  int cross_validation_folds = 5;  ///< 0: no cross-validation.
  int min_views = 3;
  double coverage_min_fraction = 0.25;
  double stereo_inconsistency_ratio = 1.5;
  bool compute_covariance = true;
  /// Stereo: also use views where only one camera found the target (that camera's
  /// corners constrain its intrinsics and, through the shared board pose parameterised in
  /// the left frame, nothing else). Close-ups that fill one image but do not fit in both
  /// help the intrinsics most (the stereo overlap keeps paired boards small). min_views
  /// counts pairs only.
  bool single_camera_views = false;
  bool isValid(std::string* why = nullptr) const;
};

/// One view: the detections of the target in the left (and, for stereo, right) image.
struct CalibrationView {
  std::string name;  ///< Shown in reports (e.g. the file names).
  TargetDetection left;
  TargetDetection right;
};

enum class CalibrationTermination { kConverged, kMaxIterations, kFailed };

struct CalibrationSummary {
  CalibrationTermination termination = CalibrationTermination::kFailed;
  int iterations = 0;         ///< Ceres iterations over all passes.
  double initial_cost = 0.0;  ///< 0.5 sum |r|^2 at the OpenCV initialisation, px^2.
  double final_cost = 0.0;    ///< Same at the solution (inliers).
  double seconds = 0.0;
  std::string message;
  bool ok() const { return termination != CalibrationTermination::kFailed; }
  std::string report() const;  ///< One line.
};

struct RejectedCorner {
  int view = 0;    ///< Index in the input views.
  int camera = 0;  ///< 0 left, 1 right.
  int id = 0;      ///< Target point id.
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double residual_px = 0.0;  ///< Norm when rejected.
};

struct ViewResult {
  int view = 0;  ///< Index in the input views.
  std::string name;
  double rms_px = 0.0;        ///< Both cameras.
  double left_rms_px = 0.0;   ///< Stereo solution, left corners.
  double right_rms_px = 0.0;  ///< Stereo solution, right corners (0 for mono).
  int corners = 0;            ///< Inlier corners, both cameras.
  Eigen::Isometry3d T_left_target = Eigen::Isometry3d::Identity();
};

/// One inlier corner's residual (for plots).
struct CornerResidual {
  int view = 0;
  int camera = 0;
  int id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();     ///< Measured.
  Eigen::Vector2d residual = Eigen::Vector2d::Zero();  ///< Measured - predicted, px.
};

struct CameraResult {
  double rms_px = 0.0;       ///< Joint solution, this camera's corners.
  double mono_rms_px = 0.0;  ///< cv::calibrateCamera alone on this camera.
  int corners = 0;
  Eigen::Matrix<double, 9, 1> std_dev = Eigen::Matrix<double, 9, 1>::Zero();
  std::array<int, 9> region_counts{};  ///< Corners per 3 x 3 region, row-major from top-left.
};

struct CalibrationResult {
  std::vector<models::PinholeCamera> cameras;  ///< 1 (mono) or 2 (left, right).
  std::vector<CameraResult> camera_results;
  /// Stereo: pose of the right camera in the left camera frame.
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  /// Stereo: [rx ry rz tx ty tz] of T_right_left (rotation vector rad, translation m).
  Eigen::Matrix<double, 6, 1> extrinsics_std_dev = Eigen::Matrix<double, 6, 1>::Zero();
  double baseline_m = 0.0;
  double baseline_std_m = 0.0;
  double rms_px = 0.0;
  double sigma_px = 0.0;
  double opencv_rms_px = 0.0;                  ///< The initialisation's RMS (same definition).
  double cross_validation_px = -1.0;           ///< -1 when not computed.
  double cross_validation_transfer_px = -1.0;  ///< Stereo only; -1 when not computed.
  double epipolar_rms_px = -1.0;               ///< Stereo only.
  int image_width = 0;
  int image_height = 0;
  std::vector<ViewResult> per_view;  ///< Views used.
  std::vector<int> views_rejected;   ///< Whole views rejected as outliers.
  /// Stereo chessboards: "view: why" for each view whose right image listed its corners
  /// in a rotated order of the grid and was relabelled (see Method, step 1b).
  std::vector<std::string> views_relabelled;
  /// Circle grids: the largest perspective offset of a blob centroid from its circle
  /// centre's image that step 3b corrected, px (0 for other targets).
  double circle_centre_offset_max_px = 0.0;
  std::vector<std::string> views_rejected_why;
  std::vector<RejectedCorner> rejected;
  std::vector<CornerResidual> residuals;
  std::vector<std::string> warnings;
  CalibrationSummary summary;

  bool stereo() const { return cameras.size() == 2; }
  models::StereoRig rig() const;  ///< Stereo only (throws std::logic_error for mono).
  /// The file content (rig, rms_px, std devs), E, F and rectification computed.
  StereoCalibration toStereoCalibration() const;
};

/// Mono calibration of the views' `left` detections (views without the target are
/// ignored). Throws as described in the file comment.
CalibrationResult calibrateMono(const std::vector<CalibrationView>& views, const TargetSpec& target,
                                const CalibrationOptions& options = {});

/// Stereo calibration of the views where both detections have the target (the others are
/// ignored; list them yourself). Throws as described in the file comment.
CalibrationResult calibrateStereo(const std::vector<CalibrationView>& views,
                                  const TargetSpec& target, const CalibrationOptions& options = {});

/// cv::stereoCalibrate alone (mono calibrateCamera initialisation, then stereoCalibrate
/// with CALIB_USE_INTRINSIC_GUESS refining all parameters; options.fix_k3 and
/// fix_tangential map to CALIB_FIX_K3 and CALIB_ZERO_TANGENT_DIST; pairs only) on the same
/// detections, for comparisons: the rig and its RMS by the definition above (recomputed on all
/// corners both cameras see), and OpenCV's own returned RMS.
struct OpenCvStereoResult {
  models::StereoRig rig;
  double rms_px = 0.0;
  double opencv_reported_rms_px = 0.0;
};
OpenCvStereoResult calibrateStereoOpenCv(const std::vector<CalibrationView>& views,
                                         const TargetSpec& target,
                                         const CalibrationOptions& options = {});

}  // namespace linework::calibration
