// An object's pose from points an operator picked in an image: ViSP's clicked
// initialisation (vpMbTracker::initClick) without its window. The model's 3-D points
// come from a ViSP `.init` file; the pixels where the operator saw them come from the
// command line or a GUI.
//
// `.init` file (as ViSP reads it): lines starting with '#' are comments; the first
// number is the point count n (>= 4), then n lines "X Y Z" in metres in the object frame
// (text after the three numbers is ignored, as ViSP does).
//
// Method: OpenCV's SQPnP (Terzakis & Lourakis, "A Consistently Fast and Globally Optimal
// Solution to the Perspective-n-Point Problem", ECCV 2020; cv::SOLVEPNP_SQPNP) gives
// the global minimum of the algebraic error on the undistorted points, then
// Levenberg-Marquardt on the reprojection error with the full lens model
// (cv::solvePnPRefineLM). ViSP's initClick instead takes the better of Lagrange and
// Dementhon and refines by virtual visual servoing; both end at the reprojection error's
// minimum for well-spread points.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/vision/tracked.hpp>

namespace linework::vision {

/// Reads a ViSP .init file. Throws models::ParseError with file:line for a missing
/// file, a bad count (< 4 or above 100000, ViSP's limit), a missing or non-numeric
/// coordinate.
std::vector<Eigen::Vector3d> readInitPoints(const std::string& path);

struct ClickedPoseOptions {
  /// The fit is refused (kDegenerate) above this RMS reprojection error, px: the clicks
  /// do not match the points (wrong order, a point clicked twice).
  double max_rms_px = 3.0;
};

/// T_cam_obj from n >= 4 object points and the pixels (raw, distorted) where they were
/// seen, in the same order. Status kOk; kDegenerate when the fit's RMS is above
/// max_rms_px or a point lands behind the camera (pose given, not to be trusted; the
/// message starts "the clicks do not fit the points: "), kNotFound when OpenCV finds no pose
/// (collinear points), kInvalidInput for fewer than 4 points, counts that differ or
/// non-finite values; `message` says why. residual_px is the RMS reprojection error.
/// Never throws.
struct ClickedPose {
  TrackedPose pose;     ///< T_cam_obj in frame "camera"; covariance unknown (NaN).
  std::string message;  ///< Why, when not kOk.
};
ClickedPose poseFromClickedPoints(const models::PinholeCamera& camera,
                                  const std::vector<Eigen::Vector3d>& points_obj_m,
                                  const std::vector<Eigen::Vector2d>& pixels,
                                  const ClickedPoseOptions& options = {});

}  // namespace linework::vision
