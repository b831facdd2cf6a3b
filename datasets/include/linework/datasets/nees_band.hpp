// Is a mean NEES consistent? For N independent errors of a consistent estimator with d
// degrees of freedom each, the sum of their NEES is chi-square with N d degrees of
// freedom, so the mean NEES lies in the two-sided band
//   [ chi2_inv((1 - c) / 2; N d) / N,  chi2_inv((1 + c) / 2; N d) / N ]
// with probability c (Bar-Shalom, Li, Kirubarajan 2001, "Estimation with Applications to
// Tracking and Navigation", 5.4.2). Quantiles by Boost.Math (chi_squared_distribution).
// Above the band the stated covariance is too small (the errors are larger than it
// says), below it too large.
#pragma once

#include <cstdint>
#include <string>

namespace linework::datasets {

struct NeesBand {
  enum class Verdict { kInside, kAbove, kBelow };
  double mean_nees = 0;
  std::int64_t samples = 0;
  int dof = 3;
  double confidence = 0.95;
  double lower = 0, upper = 0;  ///< Band of the mean NEES.
  Verdict verdict = Verdict::kInside;

  /// "inside", "above", "below".
  std::string verdictName() const;
  /// For people (the samples are named "points"), 3 significant digits:
  ///   "covariance too small: mean NEES 15.2 above the 95% band [2.54, 3.5] for 100 points"
  ///   "covariance too large: mean NEES 0.5 below the 95% band [...] for 100 points"
  ///   "mean NEES 3.1 within the 95% band [...] for 100 points"
  std::string text() const;
};

/// The band of a mean NEES over `samples` errors of `dof` degrees of freedom each, and
/// where `mean_nees` is against it. samples < 1, dof < 1, confidence outside (0, 1) or a
/// mean_nees that is not finite and >= 0 throw std::invalid_argument naming the value.
NeesBand neesBand(double mean_nees, std::int64_t samples, int dof = 3, double confidence = 0.95);

}  // namespace linework::datasets
