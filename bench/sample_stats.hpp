// A sample of a figure in an accuracy benchmark (one value per trial) and its one-line
// summary: mean, 95th percentile (the value at rank floor(0.95 n) of the sorted sample) and
// maximum. Header-only, shared by the vision benchmarks.
#pragma once

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace linework::bench {

struct SampleStats {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  /// "mean M p95 P max X" with `digits` decimals; "n/a" for an empty sample.
  std::string text(int digits = 3) {
    if (v.empty()) return "n/a";
    std::sort(v.begin(), v.end());
    double mean = 0;
    for (double x : v) mean += x;
    mean /= v.size();
    const double p95 = v[std::min(v.size() - 1, static_cast<std::size_t>(0.95 * v.size()))];
    char buf[160];
    std::snprintf(buf, sizeof(buf), "mean %.*f p95 %.*f max %.*f", digits, mean, digits, p95,
                  digits, v.back());
    return buf;
  }
};

}  // namespace linework::bench
