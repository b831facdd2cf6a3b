// The bolt's shank as a shaded, blurred cylinder (bolt_shank_fit.hpp has the model).
#include "bolt_shank_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace linework::vision::detail {

namespace {

// 12-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr double kNode[12] = {-0.9815606342467192, -0.9041172563704749, -0.7699026741943047,
                              -0.5873179542866175, -0.3678314989981802, -0.1252334085114689,
                              0.1252334085114689,  0.3678314989981802,  0.5873179542866175,
                              0.7699026741943047,  0.9041172563704749,  0.9815606342467192};
constexpr double kWeight[12] = {0.0471753363865118, 0.1069393259953184, 0.1600783285433462,
                                0.2031674267230659, 0.2334925365383548, 0.2491470458134028,
                                0.2491470458134028, 0.2334925365383548, 0.2031674267230659,
                                0.1600783285433462, 0.1069393259953184, 0.0471753363865118};

struct Sample {
  double s, t, grey;
  int section;
};

double normalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

/// The design matrix at (a, b, sigma): 3 shading columns, then left and right background
/// of each section. A sample at t sees the sharp profile through the Gaussian blur: the
/// backgrounds with the weights Phi(x_lo / sigma) and 1 - Phi(x_hi / sigma), the inside
/// (x in [x_lo, x_hi], x_lo,hi = t_c -+ R - t) by Gauss-Legendre over that interval clipped
/// to +-5 sigma: smooth in (a, b, sigma), which the minimiser's differences need.
Eigen::MatrixXd design(const std::vector<Sample>& samples, int sections, double R, double a,
                       double b, double sigma) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(Eigen::Index(samples.size()), 3 + 2 * sections);
  const double norm = 1.0 / (std::sqrt(2 * M_PI) * sigma);
  for (size_t i = 0; i < samples.size(); ++i) {
    const Sample& x = samples[i];
    const Eigen::Index row = Eigen::Index(i);
    const double tc = a + b * x.s;
    const double x_lo = tc - R - x.t, x_hi = tc + R - x.t;
    A(row, 3 + 2 * x.section) = normalCdf(x_lo / sigma);
    A(row, 4 + 2 * x.section) = 1.0 - normalCdf(x_hi / sigma);
    const double lo = std::max(x_lo, -5 * sigma), hi = std::min(x_hi, 5 * sigma);
    if (!(hi > lo)) continue;
    const double half = 0.5 * (hi - lo), mid = 0.5 * (hi + lo);
    for (int k = 0; k < 12; ++k) {
      const double off = mid + half * kNode[k];
      const double w = half * kWeight[k] * norm * std::exp(-0.5 * off * off / (sigma * sigma));
      const double u = std::clamp((x.t + off - tc) / R, -1.0, 1.0);
      A(row, 0) += w;
      A(row, 1) += w * u;
      A(row, 2) += w * std::sqrt(1 - u * u);
    }
  }
  return A;
}

/// The residual after the linear least squares at (a, b, sigma).
Eigen::VectorXd residual(const std::vector<Sample>& samples, int sections, double R,
                         const Eigen::Vector3d& p) {
  const Eigen::MatrixXd A = design(samples, sections, R, p(0), p(1), p(2));
  Eigen::VectorXd y(Eigen::Index(samples.size()));
  for (size_t i = 0; i < samples.size(); ++i) y(Eigen::Index(i)) = samples[i].grey;
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(y);
  return y - A * x;
}

std::vector<Sample> collect(const ShankSamples& in, int sections, double a, double b) {
  std::vector<Sample> out;
  const double R = in.radius_px;
  for (int k = 0; k < sections; ++k) {
    const double s = in.s_first + k;
    const double tc = a + b * s;
    for (double t = tc - R - 2.5; t <= tc + R + 2.5 + 1e-9; t += 0.5) {
      double g;
      if (in.grey(in.origin - s * in.d + t * in.n, g)) out.push_back({s, t, g, k});
    }
  }
  return out;
}

/// Levenberg-Marquardt on the axis (a, b) with central differences, the blur held.
void solve(const std::vector<Sample>& samples, int sections, double R, double sigma,
           Eigen::Vector2d& p, double& rms) {
  constexpr double kStep = 1e-3;       // px (a) and px per px (b)
  constexpr double kConverged = 1e-3;  // px
  const auto res = [&](const Eigen::Vector2d& q) {
    return residual(samples, sections, R, Eigen::Vector3d(q(0), q(1), sigma));
  };
  double lambda = 1e-3;
  Eigen::VectorXd r = res(p);
  double cost = r.squaredNorm();
  int it = 0;
  bool converged = false;
  while (it < 12 && !converged) {
    ++it;
    Eigen::MatrixXd J(r.size(), 2);
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d hi = p, lo = p;
      hi(j) += kStep, lo(j) -= kStep;
      J.col(j) = (res(hi) - res(lo)) / (2 * kStep);
    }
    const Eigen::Matrix2d H = J.transpose() * J;
    const Eigen::Vector2d g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 6 && !improved; ++tries) {
      Eigen::Matrix2d Hd = H;
      Hd.diagonal() *= 1 + lambda;
      const Eigen::Vector2d q = p - Hd.ldlt().solve(g);
      const Eigen::VectorXd rq = res(q);
      if (rq.squaredNorm() < cost) {
        improved = true;
        converged = std::abs(q(0) - p(0)) + 10 * std::abs(q(1) - p(1)) < kConverged;
        p = q, r = rq, cost = rq.squaredNorm();
        lambda = std::max(1e-6, lambda / 10);
      } else {
        lambda *= 10;
      }
    }
    if (!improved) converged = true;  // no descent left: a minimum to the step's precision
  }
  rms = std::sqrt(cost / std::max<double>(1, double(r.size()) - 2 - 3 - 2 * sections));
}

/// Each section's residual RMS at the axis p (after the linear solve over all samples).
std::vector<double> sectionRms(const std::vector<Sample>& samples, int sections, double R,
                               double blur, const Eigen::Vector2d& p) {
  const Eigen::VectorXd r = residual(samples, sections, R, Eigen::Vector3d(p(0), p(1), blur));
  const size_t count = size_t(sections);
  std::vector<double> ss(count, 0.0), nn(count, 0.0), out(count, 0.0);
  for (size_t i = 0; i < samples.size(); ++i) {
    ss[size_t(samples[i].section)] += r(Eigen::Index(i)) * r(Eigen::Index(i));
    nn[size_t(samples[i].section)] += 1;
  }
  for (size_t k = 0; k < count; ++k) out[k] = std::sqrt(ss[k] / std::max(1.0, nn[k]));
  return out;
}

/// The sections to use, grown from the tip: a section joins while its residual at p is
/// within max(3, 2 fit_rms) grey levels, fit_rms the solved fit's; the first that is not
/// (the gripper's fingers, seen behind the shank; they come in gradually, so the bound is
/// the fit's, not the previous section's) ends the shank. At least kMinSections. The linear
/// part is solved again with each candidate section, so that one that does not fit cannot
/// hide by moving the shared shading.
constexpr int kMinSections = 3;
int grownSections(const ShankSamples& in, int sections, double R, const Eigen::Vector2d& p,
                  double fit_rms) {
  const double limit = std::max(3.0, 2.0 * fit_rms);
  // The image is sampled once; collect() orders the samples by section, so the first
  // k sections are a prefix.
  const std::vector<Sample> all = collect(in, sections, p(0), p(1));
  int kept = std::min(kMinSections, sections);
  while (kept < sections) {
    const auto end = std::partition_point(all.begin(), all.end(),
                                          [&](const Sample& x) { return x.section <= kept; });
    const std::vector<Sample> samples(all.begin(), end);
    const std::vector<double> rms = sectionRms(samples, kept + 1, R, in.blur_px, p);
    if (rms.back() > limit) break;
    ++kept;
  }
  return kept;
}

}  // namespace

std::string fitShank(const ShankSamples& in, ShankFit& fit) {
  const double R = in.radius_px;
  const int available = int(std::floor(in.s_last - in.s_first)) + 1;
  if (!(R > 1) || available < kMinSections) return "shank model: too short or too thin to fit";
  if (!(in.blur_px > 0)) return "shank model: the blur must be > 0";
  Eigen::Vector2d p(fit.a, fit.b);
  // Solve on the first kMinSections from the tip, grow at the solved axis (a section that
  // does not fit that axis ends the shank), solve again while the sections change.
  int sections = kMinSections;
  for (int round = 0; round < 4; ++round) {
    const std::vector<Sample> samples = collect(in, sections, p(0), p(1));
    if (int(samples.size()) < 12 * sections) return "shank model: the read-out misses the shank";
    double rms = 0;
    solve(samples, sections, R, in.blur_px, p, rms);
    fit.rms = rms;
    const int grown = grownSections(in, available, R, p, rms);
    if (grown == sections) break;
    sections = grown;
  }
  fit.a = p(0), fit.b = p(1);
  fit.sections = sections;
  return "";
}

}  // namespace linework::vision::detail
