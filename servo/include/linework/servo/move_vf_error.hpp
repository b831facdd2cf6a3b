// MoveVF's predicted end error across the hole axis: how far from the TRUE hole axis the
// bolt tip ends, as a covariance, from what the controller knows of its two inputs.
//
// The tip ends where the images put the goal, approach_m before the measured entry on the
// measured axis: g^ = c^ - approach a^. To first order in the errors, its offset from the
// true axis (entry centre c, unit axis a) is
//
//   e = P (c^ - c) + approach (dr x a) + P d,     P = I - a a^T,
//
// with dr the rotation error of the measured hole pose (R_true = exp([dr]x) R_est, the
// convention of vision/tracked.hpp, so a^ = a - dr x a) and d the tip's error against g^
// (MoveVFSummary::final_tip_covariance_left_m2 turned into the world). e lies across the
// axis; its covariance in the measured hole frame's x, y is
//
//   S = Q [G Sigma_hole G^T + P Sigma_tip P] Q^T,   G = [P, -approach [a]x],
//
// Q the first two rows of R_world_hole^T. Find measures the hole in the camera and MoveVF
// servoes in the same camera, so the camera mount's error is common to both and is not
// in S. Unknown (NaN) cross blocks of Sigma_hole count as 0. Degenerate input returns
// std::nullopt: a translation or rotation block that is not finite, a tip covariance that
// is not finite, approach_m < 0.
#pragma once

#include <Eigen/Geometry>
#include <optional>

namespace linework::servo {

std::optional<Eigen::Matrix2d> predictedAxisCovariance(
    const Eigen::Isometry3d& T_world_hole, const Eigen::Matrix<double, 6, 6>& hole_covariance,
    double approach_m, const Eigen::Matrix3d& tip_covariance_world_m2);

}  // namespace linework::servo
