#include "gain_ranking.hpp"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>

namespace linework::apps {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double z975() {
  static const double z = boost::math::quantile(boost::math::normal_distribution<double>(), 0.975);
  return z;
}

double t975(int degrees_of_freedom) {
  return boost::math::quantile(boost::math::students_t_distribution<double>(degrees_of_freedom),
                               0.975);
}

double mean(const std::vector<double>& v) {
  return v.empty() ? kNaN : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string fixed(double v, int digits) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

/// a before b on one figure: -1, 0 (equal or both undefined), +1. `higher`: bigger is
/// better. Undefined after defined.
int compareFigure(double a, double b, bool higher) {
  const bool da = !std::isnan(a), db = !std::isnan(b);
  if (da != db) return da ? -1 : 1;
  if (!da || a == b) return 0;
  return (higher ? a > b : a < b) ? -1 : 1;
}

struct Point {
  double rate, time_s, error_mm;
};

Point pointOf(const GainFigures& g) {
  return {wilsonInterval(g.successes, g.trials).estimate, mean(g.times_s), mean(g.final_errors_mm)};
}

/// The first figure a and b differ on, and its comparison.
std::pair<RankFigure, int> firstDifference(const Point& a, const Point& b) {
  if (const int c = compareFigure(a.rate, b.rate, true)) return {RankFigure::kSuccessRate, c};
  if (const int c = compareFigure(a.time_s, b.time_s, false))
    return {RankFigure::kTimeToConverge, c};
  if (const int c = compareFigure(a.error_mm, b.error_mm, false))
    return {RankFigure::kFinalError, c};
  return {RankFigure::kNone, 0};
}

std::string noiseWarning(const GainFigures& best, const GainFigures& second, RankFigure figure) {
  const std::string head = "the recommended gain " + best.label + " is within noise of the " +
                           "runner-up " + second.label + " on the deciding figure, " +
                           toString(figure) + ": ";
  if (figure == RankFigure::kSuccessRate) {
    const Interval95 a = wilsonInterval(best.successes, best.trials);
    const Interval95 b = wilsonInterval(second.successes, second.trials);
    return head + "95 % intervals " + intervalText(a, 3) + " and " + intervalText(b, 3) +
           " overlap; about " + std::to_string(trialsToSeparateRates(a.estimate, b.estimate)) +
           " trials per gain would separate them (the smallest n at which the Wilson intervals of "
           "the observed rates over n trials no longer overlap; away from 0 and 1, n ~ (z "
           "(sqrt(p1 (1 - p1)) + sqrt(p2 (1 - p2))) / |p1 - p2|)^2, z = 1.96)";
  }
  const bool time = figure == RankFigure::kTimeToConverge;
  const std::vector<double>& x1 = time ? best.times_s : best.final_errors_mm;
  const std::vector<double>& x2 = time ? second.times_s : second.final_errors_mm;
  const char* unit = time ? " s" : " mm";
  const Interval95 a = meanInterval(x1), b = meanInterval(x2);
  if (!a.hasInterval() || !b.hasInterval())
    return "the recommended gain " + best.label + " cannot be told from the runner-up " +
           second.label + " on the deciding figure, " + toString(figure) +
           ": with 1 trial there is no interval (" + fixed(a.estimate, 3) + " against " +
           fixed(b.estimate, 3) + unit + "); run at least 2 trials per gain";
  const int n = trialsToSeparateMeans(a.estimate, sampleStandardDeviation(x1), b.estimate,
                                      sampleStandardDeviation(x2));
  return head + "95 % intervals " + intervalText(a, 3) + unit + " and " + intervalText(b, 3) +
         unit + " overlap; about " + std::to_string(n) +
         " trials per gain would separate them (the smallest n with t(0.975, n - 1) (s1 + s2) "
         "/ sqrt(n) <= |m1 - m2|, i.e. n ~ (t (s1 + s2) / |m1 - m2|)^2, from the observed means "
         "and standard deviations)";
}

}  // namespace

const char* const kRankingRule =
    "the highest success rate, then the shortest mean time to converge, then the smallest mean "
    "final error (point estimates; ties keep the grid order)";

bool Interval95::hasInterval() const { return !std::isnan(low) && !std::isnan(high); }

Interval95 wilsonInterval(int successes, int trials) {
  if (trials <= 0) return {kNaN, kNaN, kNaN};
  if (successes < 0 || successes > trials)
    throw std::invalid_argument("wilsonInterval: " + std::to_string(successes) + " successes of " +
                                std::to_string(trials) + " trials; expected 0..trials");
  const double n = trials, p = successes / n, z = z975(), z2 = z * z;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  return {p, std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double sampleStandardDeviation(const std::vector<double>& samples) {
  if (samples.size() < 2) return kNaN;
  const double m = mean(samples);
  double ss = 0;
  for (double x : samples) ss += (x - m) * (x - m);
  return std::sqrt(ss / double(samples.size() - 1));
}

Interval95 meanInterval(const std::vector<double>& samples) {
  const double m = mean(samples);
  if (samples.size() < 2) return {m, kNaN, kNaN};
  const double half = t975(int(samples.size()) - 1) * sampleStandardDeviation(samples) /
                      std::sqrt(double(samples.size()));
  return {m, m - half, m + half};
}

bool intervalsOverlap(const Interval95& a, const Interval95& b) {
  return a.hasInterval() && b.hasInterval() && a.low <= b.high && b.low <= a.high;
}

int trialsToSeparateMeans(double m1, double s1, double m2, double s2) {
  const double d = std::abs(m1 - m2), s = s1 + s2;
  if (std::isnan(d) || std::isnan(s) || d == 0 || s == 0) return 0;
  // t(0.975, n - 1) >= z, so the answer is at least (z s / d)^2; t falls towards z as n
  // grows, so counting up from there meets the first n that satisfies it.
  const double from = std::floor(std::pow(z975() * s / d, 2));
  if (from > 1e7) return int(1e7);  // beyond any simulation budget; said as such
  for (int n = std::max(2, int(from));; ++n)
    if (t975(n - 1) * s / std::sqrt(double(n)) <= d) return n;
}

int trialsToSeparateRates(double p1, double p2) {
  if (std::isnan(p1) || std::isnan(p2) || p1 == p2) return 0;
  const double lo = std::min(p1, p2), hi = std::max(p1, p2), z2 = z975() * z975();
  // The Wilson bounds with k = p n (wilsonInterval's formula, k not rounded).
  const auto bound = [z2](double p, double n, double sign) {
    return (p + z2 / (2 * n) +
            sign * std::sqrt(z2) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n))) /
           (1 + z2 / n);
  };
  constexpr int kCap = 1000000;
  for (int n = 2; n < kCap; ++n)
    if (bound(hi, n, -1) > bound(lo, n, +1)) return n;
  return kCap;
}

std::string toString(RankFigure figure) {
  switch (figure) {
    case RankFigure::kSuccessRate:
      return "success rate";
    case RankFigure::kTimeToConverge:
      return "time to converge";
    case RankFigure::kFinalError:
      return "final error";
    case RankFigure::kNone:
      break;
  }
  return "none";
}

std::vector<std::string> edgeWarnings(const std::vector<GainFigures>& gains, int chosen,
                                      const std::vector<std::string>& names) {
  std::vector<std::string> out;
  const GainFigures& g = gains.at(std::size_t(chosen));
  const char* tail = ": the best may lie beyond; extend the grid";
  if (gains.size() == 1) {
    out.push_back("the recommended gain " + number(g.params.at(0)) +
                  (names.size() == 1 ? "" : " (" + g.label + ")") +
                  " is the only one tried: nothing to compare it with; try a grid");
    return out;
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    double lo = g.params[k], hi = g.params[k];
    for (const GainFigures& x : gains) {
      lo = std::min(lo, x.params[k]);
      hi = std::max(hi, x.params[k]);
    }
    if (lo == hi) continue;  // a coordinate the grid did not vary
    const std::string what = names.size() == 1
                                 ? "the recommended gain " + number(g.params[k])
                                 : "the recommended gain's " + names[k] + " " + number(g.params[k]);
    if (g.params[k] == hi) out.push_back(what + " is the largest tried" + tail);
    if (g.params[k] == lo) out.push_back(what + " is the smallest tried" + tail);
  }
  return out;
}

Ranking rankGains(const std::vector<GainFigures>& gains, const std::vector<std::string>& names) {
  for (const GainFigures& g : gains)
    if (g.params.size() != names.size())
      throw std::invalid_argument("rankGains: the gain '" + g.label + "' has " +
                                  std::to_string(g.params.size()) + " grid coordinates; expected " +
                                  std::to_string(names.size()));
  Ranking r;
  std::vector<Point> points;
  for (const GainFigures& g : gains) points.push_back(pointOf(g));
  r.order.resize(gains.size());
  std::iota(r.order.begin(), r.order.end(), 0);
  std::stable_sort(r.order.begin(), r.order.end(), [&](int a, int b) {
    return firstDifference(points[std::size_t(a)], points[std::size_t(b)]).second < 0;
  });
  if (r.order.empty() || gains[std::size_t(r.order[0])].times_s.empty()) return r;
  r.recommended = r.order[0];
  r.warnings = edgeWarnings(gains, r.recommended, names);
  if (r.order.size() < 2) return r;
  r.runner_up = r.order[1];
  const GainFigures &best = gains[std::size_t(r.recommended)],
                    &second = gains[std::size_t(r.runner_up)];
  r.deciding =
      firstDifference(points[std::size_t(r.recommended)], points[std::size_t(r.runner_up)]).first;
  bool within_noise = false;
  switch (r.deciding) {
    case RankFigure::kSuccessRate:
      within_noise = intervalsOverlap(wilsonInterval(best.successes, best.trials),
                                      wilsonInterval(second.successes, second.trials));
      break;
    case RankFigure::kTimeToConverge: {
      const Interval95 a = meanInterval(best.times_s), b = meanInterval(second.times_s);
      within_noise = !a.hasInterval() || !b.hasInterval() || intervalsOverlap(a, b);
      break;
    }
    case RankFigure::kFinalError: {
      const Interval95 a = meanInterval(best.final_errors_mm),
                       b = meanInterval(second.final_errors_mm);
      within_noise = !a.hasInterval() || !b.hasInterval() || intervalsOverlap(a, b);
      break;
    }
    case RankFigure::kNone:
      r.warnings.push_back("the recommended gain " + best.label + " and the runner-up " +
                           second.label +
                           " are equal on every figure: the grid order chose; run more trials");
      break;
  }
  if (within_noise) r.warnings.push_back(noiseWarning(best, second, r.deciding));
  return r;
}

std::string intervalText(const Interval95& v, int digits) {
  if (!v.hasInterval()) return "n/a";
  return "[" + fixed(v.low, digits) + ", " + fixed(v.high, digits) + "]";
}

}  // namespace linework::apps
