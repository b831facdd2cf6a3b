// Shared between tracker.cpp (C++20) and tracker_visp.cpp (C++17, ViSP): nothing here
// may need C++20.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace linework::vision::detail {

/// The model's geometry as the sub-pixel refinement needs it (object frame, metres).
struct ModelGeometry {
  struct Polygon {
    std::vector<int> points;  ///< Counter-clockwise seen from outside.
  };
  struct Circle {
    int centre = 0, a = 0, b = 0;  ///< (a - c) x (b - c) is the outward normal.
    double radius_m = 0;
  };
  struct Cylinder {
    int a = 0, b = 0;
    double radius_m = 0;
  };
  std::vector<Eigen::Vector3d> points;
  std::vector<Polygon> faces;                   ///< From points or from lines.
  std::vector<std::pair<int, int>> free_lines;  ///< Lines of no face.
  std::vector<Circle> circles;
  std::vector<Cylinder> cylinders;
};

/// Reads the .cao file with Linework's reader (models::readCao), which names the line
/// of a bad record, and checks that it has something to track. Throws
/// models::ParseError.
ModelGeometry readTrackerModel(const std::string& path);

}  // namespace linework::vision::detail
