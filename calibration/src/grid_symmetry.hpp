// Grid targets labelled in a rotated order, and how a stereo view is told apart.
//
// A chessboard's (or circle grid's) point ids come from the order in which the detector
// lists its points, not from anything printed on the board. When the grid maps onto
// itself under a rotation about its normal (any rectangular grid: 180 deg; a square
// grid also 90 and 270 deg), a detector can list one image's points in the rotated
// order: seen from behind, upside down, or when the colour test of a colour-symmetric
// board goes the other way. Every relabelled point is still a point of the same rigid
// planar grid, so a mono calibration is unaffected, but a stereo pair whose two images
// disagree pairs every corner with another one and is thrown away as an outlier.
//
// The stereo test. Let A_v = T_left_target and B_v = T_right_target be view v's board
// poses from each camera's own calibration (cv::calibrateCamera). If the right image
// lists true point sigma(j) under id j, with P_sigma(j) = S P_j for a symmetry S of the
// grid, its fitted pose is B_v = B_true S, so the rig seen through that view is
//   T_right_left(v, S) = B_v S^-1 A_v^-1.
// The rig is the same in every view. The consensus rig is the view whose T_right_left
// (unrelabelled) has the most other views within the agreement bounds; a view that does
// not agree is relabelled by the symmetry that brings it within the bounds, if one does.
// Nothing is changed without a consensus of at least half of the pairs (and 3 views).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace linework::calibration::detail {

/// A rotation of a planar grid (target frame, z = 0) about its normal through the
/// points' centroid that maps the point set onto itself: P[id_of[i]] = S * P[i].
struct GridSymmetry {
  double angle_rad = 0.0;  ///< pi/2, pi or 3 pi/2.
  Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
  std::vector<int> id_of;
};

/// The non-identity symmetries of the points (each point within tolerance_m of its
/// image). Empty for a set without any (or fewer than 2 points).
std::vector<GridSymmetry> gridSymmetries(const std::vector<Eigen::Vector3d>& points_m,
                                         double tolerance_m);

struct RigAgreement {
  double max_rotation_rad = 0.1745;  ///< 10 deg: mono board poses agree to a fraction of a degree.
  double max_translation_fraction = 0.25;  ///< Of the consensus baseline.
};

/// For each view, the index into `symmetries` to relabel its right image by, or -1 (it
/// agrees, it has no pair, no symmetry makes it agree, or there is no consensus).
std::vector<int> rightRelabelling(
    const std::vector<std::optional<Eigen::Isometry3d>>& T_left_target,
    const std::vector<std::optional<Eigen::Isometry3d>>& T_right_target,
    const std::vector<GridSymmetry>& symmetries, const RigAgreement& agreement = {});

}  // namespace linework::calibration::detail
