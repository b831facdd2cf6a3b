// See move_vf_geometry.hpp.
#include "move_vf_geometry.hpp"

#include <linework/vision/triangulation.hpp>

namespace linework::servo::detail {

bool triangulateLeft(const models::StereoRig& rig, const Eigen::Vector2d& left_px,
                     const Eigen::Vector2d& right_px, Eigen::Vector3d& p_left_m) {
  vision::TriangulationOptions options;
  options.compute_covariance = false;
  options.max_refine_iterations = 2;
  const vision::TriangulatedPoint t = vision::triangulate(rig, left_px, right_px, options);
  if (!t.ok()) return false;
  p_left_m = t.p_left_m;
  return true;
}

}  // namespace linework::servo::detail
