// The view selection rule of `linework capture --target` (view_selection.hpp).
#include "view_selection.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <linework/models/number_text.hpp>

namespace linework::apps {

namespace {

/// The corners of `d` with their planar target points (ids outside `points` dropped).
struct Correspondences {
  std::vector<Eigen::Vector2d> board;  ///< x, y of the target point, metres.
  std::vector<Eigen::Vector2d> image;  ///< Pixel.
};

Correspondences correspondences(const calibration::TargetDetection& d,
                                const std::vector<Eigen::Vector3d>& points) {
  Correspondences c;
  for (size_t i = 0; i < d.ids.size() && i < d.pixels.size(); ++i) {
    if (d.ids[i] < 0 || d.ids[i] >= static_cast<int>(points.size())) continue;
    c.board.push_back(points[d.ids[i]].head<2>());
    c.image.push_back(d.pixels[i]);
  }
  return c;
}

/// Least-squares affine map pixel = A [x y 1]^T over the indices `use`; false when fewer
/// than 3 points or the board points are collinear (rank < 3).
bool fitAffine(const Correspondences& c, const std::vector<size_t>& use,
               Eigen::Matrix<double, 2, 3>& A) {
  if (use.size() < 3) return false;
  Eigen::MatrixXd M(use.size(), 3);
  Eigen::MatrixXd P(use.size(), 2);
  for (size_t k = 0; k < use.size(); ++k) {
    M.row(k) << c.board[use[k]].x(), c.board[use[k]].y(), 1.0;
    P.row(k) = c.image[use[k]].transpose();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(M);
  if (qr.rank() < 3) return false;
  A = qr.solve(P).transpose();
  return true;
}

double logScale(const Eigen::Matrix<double, 2, 3>& A) {
  const double det = std::abs(A.block<2, 2>(0, 0).determinant());
  return det > 0 ? 0.5 * std::log(det) : 0.0;
}

/// log(scale of the points above the median of coordinate `axis` / scale of those below).
double halfScaleRatio(const Correspondences& c, int axis) {
  std::vector<double> values;
  for (const auto& b : c.board) values.push_back(b[axis]);
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  const double median = values[values.size() / 2];
  std::vector<size_t> low, high;
  for (size_t i = 0; i < c.board.size(); ++i) {
    if (c.board[i][axis] < median) low.push_back(i);
    if (c.board[i][axis] > median) high.push_back(i);
  }
  Eigen::Matrix<double, 2, 3> A_low, A_high;
  if (!fitAffine(c, low, A_low) || !fitAffine(c, high, A_high)) return 0.0;
  return logScale(A_high) - logScale(A_low);
}

bool differs(const BoardDescriptor& a, const BoardDescriptor& b, const ViewSelectionOptions& o) {
  return std::abs(a.centre_u - b.centre_u) > o.centre_threshold ||
         std::abs(a.centre_v - b.centre_v) > o.centre_threshold ||
         std::abs(a.log_scale - b.log_scale) > std::log(o.size_ratio_threshold) ||
         std::abs(a.aspect - b.aspect) > o.aspect_threshold ||
         std::abs(a.tilt_x - b.tilt_x) > o.tilt_threshold ||
         std::abs(a.tilt_y - b.tilt_y) > o.tilt_threshold;
}

const char* regionName(int k) {
  static const char* names[9] = {"top-left", "top",         "top-right", "left",        "centre",
                                 "right",    "bottom-left", "bottom",    "bottom-right"};
  return names[k];
}

bool seenIn(const calibration::TargetDetection& d) {
  return d.found && static_cast<int>(d.pixels.size()) >= ViewSelector::kMinCorners &&
         d.image_width > 0 && d.image_height > 0;
}

}  // namespace

std::string ViewSelectionOptions::validate() const {
  if (!(coverage_min_fraction >= 0) || coverage_min_fraction > 1)
    return "coverage_min_fraction must be in [0, 1]";
  if (min_new_corners < 1) return "min_new_corners must be >= 1";
  if (!(centre_threshold > 0)) return "centre_threshold must be > 0";
  if (!(size_ratio_threshold > 1)) return "size_ratio_threshold must be > 1";
  if (!(aspect_threshold > 0)) return "aspect_threshold must be > 0";
  if (!(tilt_threshold > 0)) return "tilt_threshold must be > 0";
  return {};
}

BoardDescriptor describeBoard(const calibration::TargetDetection& detection,
                              const std::vector<Eigen::Vector3d>& points) {
  BoardDescriptor out;
  const Correspondences c = correspondences(detection, points);
  std::vector<size_t> all(c.board.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  Eigen::Matrix<double, 2, 3> A;
  if (detection.image_width <= 0 || detection.image_height <= 0 || !fitAffine(c, all, A))
    return out;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& b : c.board) mean += b;
  mean /= static_cast<double>(c.board.size());
  const Eigen::Vector2d centre = A.block<2, 2>(0, 0) * mean + A.col(2);
  out.centre_u = centre.x() / detection.image_width;
  out.centre_v = centre.y() / detection.image_height;
  out.log_scale = logScale(A);
  const double spacing_x = A.col(0).norm(), spacing_y = A.col(1).norm();
  if (spacing_x > 0 && spacing_y > 0) out.aspect = std::log(spacing_x / spacing_y);
  out.tilt_x = halfScaleRatio(c, 0);
  out.tilt_y = halfScaleRatio(c, 1);
  return out;
}

std::string verdictText(ViewVerdict verdict) {
  switch (verdict) {
    case ViewVerdict::kNotSeen:
      return "not seen";
    case ViewVerdict::kKeptFirst:
      return "kept (first)";
    case ViewVerdict::kKeptCoverage:
      return "kept (coverage)";
    case ViewVerdict::kKeptPose:
      return "kept (pose)";
    case ViewVerdict::kRedundant:
      return "redundant";
  }
  return "?";
}

int imageRegion(const Eigen::Vector2d& pixel_px, int width, int height) {
  const int col = std::clamp(static_cast<int>((pixel_px.x() + 0.5) * 3 / width), 0, 2);
  const int row = std::clamp(static_cast<int>((pixel_px.y() + 0.5) * 3 / height), 0, 2);
  return row * 3 + col;
}

ViewSelector::ViewSelector(const calibration::TargetSpec& spec, const ViewSelectionOptions& options)
    : points_(calibration::targetPoints(spec)), options_(options) {
  const std::string why = options.validate();
  if (!why.empty()) throw std::invalid_argument("view selection: " + why);
}

ViewVerdict ViewSelector::consider(const calibration::TargetDetection& left,
                                   const calibration::TargetDetection& right) {
  ++seen_;
  const bool in_left = seenIn(left), in_right = seenIn(right);
  seen_left_ += in_left ? 1 : 0;
  seen_right_ += in_right ? 1 : 0;
  if (!in_left || !in_right) return ViewVerdict::kNotSeen;
  ++seen_both_;

  const calibration::TargetDetection* d[2] = {&left, &right};
  ViewVerdict verdict = ViewVerdict::kRedundant;
  if (kept_ == 0) verdict = ViewVerdict::kKeptFirst;
  for (int c = 0; c < 2 && verdict == ViewVerdict::kRedundant; ++c) {
    const double sparse_below = options_.coverage_min_fraction * corners_[c] / 9.0;
    int new_corners = 0;
    for (const auto& p : d[c]->pixels) {
      if (regions_[c][imageRegion(p, d[c]->image_width, d[c]->image_height)] < sparse_below)
        ++new_corners;
    }
    if (new_corners >= options_.min_new_corners) verdict = ViewVerdict::kKeptCoverage;
  }
  const BoardDescriptor descriptor = describeBoard(left, points_);
  if (verdict == ViewVerdict::kRedundant &&
      std::all_of(kept_descriptors_.begin(), kept_descriptors_.end(),
                  [&](const BoardDescriptor& k) { return differs(descriptor, k, options_); }))
    verdict = ViewVerdict::kKeptPose;
  if (!isKept(verdict)) return verdict;

  ++kept_;
  kept_descriptors_.push_back(descriptor);
  for (int c = 0; c < 2; ++c) {
    for (const auto& p : d[c]->pixels)
      ++regions_[c][imageRegion(p, d[c]->image_width, d[c]->image_height)];
    corners_[c] += static_cast<int>(d[c]->pixels.size());
  }
  return verdict;
}

std::string coverageSummary(const ViewSelector& selector) {
  static const char* names[2] = {"left ", "right"};
  std::string lines, warnings;
  for (int c = 0; c < 2; ++c) {
    const auto& counts = selector.regionCounts(c);
    std::string grid;
    for (int k = 0; k < 9; ++k)
      grid += (k == 0 ? "" : (k % 3 == 0 ? " | " : " ")) + std::to_string(counts[k]);
    lines += std::string(names[c]) + " camera: " + std::to_string(selector.keptCorners(c)) +
             " corners; per 3x3 region (rows top to bottom): " + grid + "\n";
    const double expected = selector.keptCorners(c) / 9.0;
    std::string sparse;
    for (int k = 0; k < 9; ++k) {
      if (counts[k] < selector.options().coverage_min_fraction * expected)
        sparse += (sparse.empty() ? "" : ", ") + std::string(regionName(k)) + " (" +
                  std::to_string(counts[k]) + ")";
    }
    if (!sparse.empty())
      warnings += std::string("warning: ") + (c == 0 ? "left" : "right") +
                  " camera: no or few corners in the " + sparse + " of the image (~" +
                  models::fixedText(expected, 0) +
                  " expected per region): add views with the target in those regions\n";
  }
  return lines + warnings;
}

}  // namespace linework::apps
