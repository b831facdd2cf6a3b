// The perspective bias of a circle's measured centre (circle-grid targets).
//
// A detector measures a circle's image by its blob centroid: the centroid of the imaged
// ellipse (distorted by the lens), not the image of the circle's centre. To first order
// the two differ by f (R / Z)^2 sin(theta) cos(theta) px (R the radius, Z the depth,
// theta the plane's tilt; see targets.hpp). The offset is computed from the current
// calibration estimate and subtracted from the measurement, and the calibration re-solved
// (the iterative correction of Heikkila, "Geometric camera calibration using circular
// control points", IEEE PAMI 22(10), 2000, section 3.3, here through the full projection
// with distortion rather than its closed form for the undistorted conic).
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include <linework/models/camera.hpp>

namespace linework::calibration::detail {

/// Centroid of the image of the circle (centre centre_target_m, radius radius_m, in the
/// target plane z = 0) minus the image of its centre, px, for the camera at
/// T_cam_target. The image is the polygon through rim_points projected rim points (its
/// area centroid differs from the curved region's by O(1 / rim_points^2) of the blob:
/// 64 points, below 1e-3 px for blobs under 100 px). nullopt when a rim point or the
/// centre does not project (behind the camera, outside the lens model's domain).
std::optional<Eigen::Vector2d> circleCentroidOffset(const models::PinholeCamera& camera,
                                                    const Eigen::Isometry3d& T_cam_target,
                                                    const Eigen::Vector3d& centre_target_m,
                                                    double radius_m, int rim_points = 64);

}  // namespace linework::calibration::detail
