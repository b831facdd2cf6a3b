#include "movevf_phases.hpp"

#include <algorithm>
#include <limits>

namespace linework::apps {

int settleStartRow(const std::vector<std::pair<double, double>>& curve) {
  if (curve.size() < 3) return -1;
  double period_s = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < curve.size(); ++i) {
    const double step = curve[i].first - curve[i - 1].first;
    if (step > 0) period_s = std::min(period_s, step);
  }
  for (std::size_t i = 1; i < curve.size(); ++i)
    if (curve[i].first - curve[i - 1].first > kSettleGapPeriods * period_s) return int(i) - 1;
  return -1;
}

}  // namespace linework::apps
