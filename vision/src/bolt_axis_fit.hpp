// The held bolt's 3-D axis from its two image lines and the believed kinematics' axis: step
// 4b of vision/bolt_features.hpp (internal to vision/src).
//
// Why a prior. Each image's axis line fixes a plane through its camera; the two planes'
// intersection (step 4) is the axis. Its direction is well fixed across the viewing rays
// but poorly along them: with the 0.3 m baseline at 1.5 m and a shank of about 12 px, a
// line's angle error of 1 deg tilts the 3-D axis in depth by several degrees (the bench's
// tail point, 5 cm behind the tip, was 5 px p95 off along the image axis). The arm's
// believed kinematics know the bolt's direction in the camera to the grasp, mount and joint
// errors, well under a degree. So the axis is the maximum a posteriori estimate of
//
//   x = (T, u): the tip T (3-D, believed left camera frame) and the unit axis u,
//
// minimising the sum of squares of the whitened residuals
//
//   per image c, the predicted line through pi_c(T) and pi_c(T - l u) against the measured
//   one (raw px, distortion included):
//     r_a = n_p . (q_c - pi_c(T)) / sigma_a,c      across, at the fitted shank's centroid q_c
//     r_b = sin(angle(measured, predicted)) / sigma_b,c
//     r_t = d_c . (pi_c(T) - t_c) / sigma_t,c     along, at the image's tip t_c (its end's,
//                                                 or the prediction's where none was seen)
//   the prior:  r_p = (e1 . u, e2 . u) / sigma_prior,  e1, e2 unit and normal to u_prior
//               r_T = (T - T_prior) / sigma_tip   (3; where the images fix the axis' depth
//               poorly: an image axis near the epipolar lines)
//
// by Gauss-Newton on a 5-parameter local update (dT, and u turned about two normals to
// itself), with forward-difference Jacobians; a handful of iterations from step 4's axis.
// The across and angle residuals of one image are uncorrelated because the across one is
// taken at the fitted points' centroid. The covariance of x is (J^T J)^-1 at the solution.
// sigma_prior = 0 leaves the prior out (then the result is step 4's axis refined by the
// same image residuals).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <linework/models/camera.hpp>

namespace linework::vision::detail {

struct AxisLine {
  const models::PinholeCamera* camera = nullptr;
  Eigen::Isometry3d T_cam_left = Eigen::Isometry3d::Identity();
  Eigen::Vector2d point_px = Eigen::Vector2d::Zero();  ///< On the line (raw px).
  Eigen::Vector2d dir = Eigen::Vector2d::UnitX();      ///< Unit, tail to tip.
  double centroid_back_px = 0;  ///< The fitted points' centroid, this far behind point_px.
  double sigma_across_px = 0;   ///< At the centroid, > 0.
  double sigma_angle_rad = 0;   ///< Of dir, > 0.
  double sigma_along_px = 0;    ///< Of point_px along dir (the tip's place), > 0.
};

struct AxisFitInput {
  AxisLine line[2];
  Eigen::Vector3d tip_m = Eigen::Vector3d::Zero();        ///< Start.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();        ///< Start; unit.
  Eigen::Vector3d prior_axis = Eigen::Vector3d::UnitZ();  ///< Unit.
  double sigma_prior_rad = 0;                             ///< >= 0; 0: no prior.
  Eigen::Vector3d prior_tip_m = Eigen::Vector3d::Zero();
  double sigma_prior_tip_m = 0;  ///< >= 0; 0: no tip prior.
};

struct AxisFit {
  Eigen::Vector3d tip_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Matrix3d tip_covariance_m2 = Eigen::Matrix3d::Zero();
  double axis_sigma_rad = 0;  ///< sqrt of the direction block's trace / 2 (per axis).
  double rms = 0;             ///< Of the whitened residuals.
};

/// False when a projection fails (a point behind a camera) or the normal equations are
/// singular; `fit` is then unspecified.
bool fitAxis(const AxisFitInput& in, AxisFit& fit);

}  // namespace linework::vision::detail
