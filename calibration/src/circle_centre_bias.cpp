// Circle centre bias (see circle_centre_bias.hpp).
#include "circle_centre_bias.hpp"

#include <cmath>
#include <vector>

namespace linework::calibration::detail {

std::optional<Eigen::Vector2d> circleCentroidOffset(const models::PinholeCamera& camera,
                                                    const Eigen::Isometry3d& T_cam_target,
                                                    const Eigen::Vector3d& centre_target_m,
                                                    double radius_m, int rim_points) {
  const auto centre = camera.project(T_cam_target * centre_target_m);
  if (!centre || rim_points < 3) return std::nullopt;
  std::vector<Eigen::Vector2d> rim;
  rim.reserve(static_cast<size_t>(rim_points));
  for (int k = 0; k < rim_points; ++k) {
    const double a = 2 * M_PI * k / rim_points;
    const Eigen::Vector3d p =
        centre_target_m + radius_m * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    const auto q = camera.project(T_cam_target * p);
    if (!q) return std::nullopt;
    rim.push_back(*q - *centre);  // relative to the centre: no cancellation in the sums
  }
  // Area centroid of a simple polygon (shoelace).
  double area2 = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < rim.size(); ++i) {
    const Eigen::Vector2d& a = rim[i];
    const Eigen::Vector2d& b = rim[(i + 1) % rim.size()];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area2 += cross;
    sum += (a + b) * cross;
  }
  if (std::abs(area2) < 1e-12) return std::nullopt;
  return Eigen::Vector2d(sum / (3.0 * area2));
}

}  // namespace linework::calibration::detail
