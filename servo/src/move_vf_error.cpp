// MoveVF's predicted end error across the hole axis (move_vf_error.hpp has the math).
#include <cmath>

#include <linework/servo/move_vf_error.hpp>

namespace linework::servo {

std::optional<Eigen::Matrix2d> predictedAxisCovariance(
    const Eigen::Isometry3d& T_world_hole, const Eigen::Matrix<double, 6, 6>& hole_covariance,
    double approach_m, const Eigen::Matrix3d& tip_covariance_world_m2) {
  if (!hole_covariance.topLeftCorner<3, 3>().allFinite() ||
      !hole_covariance.bottomRightCorner<3, 3>().allFinite() ||
      !tip_covariance_world_m2.allFinite() || !(approach_m >= 0))
    return std::nullopt;
  const Eigen::Matrix<double, 6, 6> hole =
      hole_covariance.unaryExpr([](double v) { return std::isfinite(v) ? v : 0.0; });
  const Eigen::Vector3d a = T_world_hole.linear().col(2);
  const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - a * a.transpose();
  Eigen::Matrix3d skew_a;
  skew_a << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  Eigen::Matrix<double, 3, 6> G;
  G << across, -approach_m * skew_a;  // dr x a = -[a]x dr
  const Eigen::Matrix3d world =
      G * hole * G.transpose() + across * tip_covariance_world_m2 * across.transpose();
  const Eigen::Matrix<double, 2, 3> Q = T_world_hole.linear().transpose().topRows<2>();
  return Eigen::Matrix2d(Q * world * Q.transpose());
}

}  // namespace linework::servo
