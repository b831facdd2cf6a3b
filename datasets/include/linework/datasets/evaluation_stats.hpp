// Statistics of evaluation errors (evaluation.hpp, relative_pose_error.hpp).
#pragma once

#include <cstdint>
#include <vector>

namespace linework::datasets {

/// Statistics of a set of non-negative errors (count 0: every figure 0).
struct ErrorStats {
  std::int64_t count = 0;
  double mean = 0, median = 0, rmse = 0, max = 0;
};
ErrorStats errorStats(std::vector<double> errors);

/// Least-squares slope of y against x (0 with fewer than 2 points or constant x).
double slope(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace linework::datasets
