#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <linework/datasets/nees_band.hpp>

namespace linework::datasets {

std::string NeesBand::verdictName() const {
  switch (verdict) {
    case Verdict::kAbove:
      return "above";
    case Verdict::kBelow:
      return "below";
    case Verdict::kInside:
      break;
  }
  return "inside";
}

std::string NeesBand::text() const {
  std::ostringstream s;
  s.precision(3);
  if (verdict == Verdict::kAbove) s << "covariance too small: ";
  if (verdict == Verdict::kBelow) s << "covariance too large: ";
  s << "mean NEES " << mean_nees << ' '
    << (verdict == Verdict::kAbove   ? "above"
        : verdict == Verdict::kBelow ? "below"
                                     : "within")
    << " the " << confidence * 100 << "% band [" << lower << ", " << upper << "] for " << samples
    << (samples == 1 ? " point" : " points");
  return s.str();
}

NeesBand neesBand(double mean_nees, std::int64_t samples, int dof, double confidence) {
  if (samples < 1) {
    throw std::invalid_argument("NEES band: needs at least 1 sample, got " +
                                std::to_string(samples));
  }
  if (dof < 1) {
    throw std::invalid_argument("NEES band: degrees of freedom must be >= 1, got " +
                                std::to_string(dof));
  }
  if (!(confidence > 0 && confidence < 1)) {
    std::ostringstream s;
    s << "NEES band: confidence must be in (0, 1), got " << confidence;
    throw std::invalid_argument(s.str());
  }
  if (!(mean_nees >= 0) || !std::isfinite(mean_nees)) {
    std::ostringstream s;
    s << "NEES band: the mean NEES must be finite and >= 0, got " << mean_nees;
    throw std::invalid_argument(s.str());
  }
  NeesBand b;
  b.mean_nees = mean_nees;
  b.samples = samples;
  b.dof = dof;
  b.confidence = confidence;
  const boost::math::chi_squared_distribution<double> sum(static_cast<double>(samples) * dof);
  const double n = static_cast<double>(samples);
  b.lower = boost::math::quantile(sum, (1 - confidence) / 2) / n;
  b.upper = boost::math::quantile(sum, (1 + confidence) / 2) / n;
  b.verdict = mean_nees > b.upper   ? NeesBand::Verdict::kAbove
              : mean_nees < b.lower ? NeesBand::Verdict::kBelow
                                    : NeesBand::Verdict::kInside;
  return b;
}

}  // namespace linework::datasets
