// What the vision system publishes: tracked poses and tracked points, with their
// uncertainty (DESIGN.md section 3, "the currency is the tracked pose"). The planner,
// MoveVF, MoveFC, the Environment DB and the CG display consume these.
//
// Frames: `frame` names the frame the estimate is expressed in ("left_camera" for the
// left camera of the stereo pair, "world" for the Environment DB's world frame). A
// TrackedPose holds T_frame_obj: the pose of the object in `frame` (it maps object
// points into `frame`).
//
// Covariance conventions:
//  - TrackedPoint::covariance_m2: 3x3 covariance of the point in `frame`, m^2.
//  - TrackedPose::covariance: 6x6 covariance of the perturbation [dt; dr] with
//    T_true = T_est * exp([dr]x) translated by dt in `frame`; precisely: the
//    translation t = T_frame_obj.translation() has covariance block (0:3, 0:3) in m^2,
//    and the rotation error dr (rad), defined by R_true = exp([dr]x) R_est (a rotation
//    vector in `frame`, left perturbation), has block (3:6, 3:6) in rad^2. Unknown
//    covariances are NaN, never zero.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <string_view>

namespace linework::vision {

enum class TrackStatus {
  kOk,              ///< A valid estimate of this frame.
  kNotInitialised,  ///< No estimate yet (no prior, no initialisation).
  kLost,            ///< Tracking lost (residual, feature count or projection check failed).
  kNotFound,        ///< A detector found nothing acceptable (Find, AprilTag).
  kDegenerate,      ///< The geometry does not determine the estimate (e.g. parallel rays).
  kInvalidInput,    ///< The input (image, option, prior) was refused; see the message.
};
std::string_view toString(TrackStatus status);

struct TrackedPoint {
  std::string name;   ///< Feature name, e.g. "Hole_RoadSide_CrossArm".
  std::string frame;  ///< Frame of p_m, e.g. "left_camera" or "world".
  Eigen::Vector3d p_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Matrix3d covariance_m2 =
      Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double stamp_s = 0.0;
  double residual_px = std::numeric_limits<double>::quiet_NaN();  ///< Reprojection RMS.
  TrackStatus status = TrackStatus::kNotInitialised;
};

struct TrackedPose {
  std::string object;  ///< Object or feature name, e.g. "CrossArm".
  std::string frame;   ///< Frame of T_frame_obj, e.g. "left_camera" or "world".
  Eigen::Isometry3d T_frame_obj = Eigen::Isometry3d::Identity();
  /// [t (m); r (rad)], see the file comment.
  Eigen::Matrix<double, 6, 6> covariance =
      Eigen::Matrix<double, 6, 6>::Constant(std::numeric_limits<double>::quiet_NaN());
  double stamp_s = 0.0;
  double residual_px = std::numeric_limits<double>::quiet_NaN();  ///< Reprojection RMS.
  TrackStatus status = TrackStatus::kNotInitialised;
};

}  // namespace linework::vision
