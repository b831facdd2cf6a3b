// C++17-clean bridge from move_vf.cpp (compiled as C++17 for ViSP) to the C++20 vision
// triangulation (vision/triangulation.hpp uses std::span).
#pragma once

#include <Eigen/Core>

#include <linework/models/camera.hpp>

namespace linework::servo::detail {

/// Triangulates a raw pixel pair with the rig (vision::triangulate, kOptimal, 2 polish
/// iterations, no covariance). False when the triangulation fails.
bool triangulateLeft(const models::StereoRig& rig, const Eigen::Vector2d& left_px,
                     const Eigen::Vector2d& right_px, Eigen::Vector3d& p_left_m);

}  // namespace linework::servo::detail
