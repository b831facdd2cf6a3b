// Figures of a list of samples for the benchmarks' printouts.
#pragma once

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace linework::bench {

/// NaN when empty.
inline double mean(const std::vector<double>& v) {
  return v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

/// The sample nearest the q quantile (0: min, 1: max); NaN when empty.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

}  // namespace linework::bench
