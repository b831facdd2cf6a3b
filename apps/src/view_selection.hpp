// Which live stereo pairs `linework capture --target` keeps for a calibration: those where
// both images show the target and that add image coverage or board-pose diversity.
//
// ## The rule (ViewSelector::consider, one pair at a time, in order)
//
//   1. Not seen: the target was not found in the left or in the right image (either
//      TargetDetection::found false or fewer than kMinCorners corners): not kept.
//   2. First: nothing kept yet: kept.
//   3. Coverage: each camera's image is split into 3 x 3 regions as the calibration's
//      coverage warning does (calibration/stereo_calibration.hpp: region of pixel (u, v) is
//      column clamp(floor((u + 0.5) 3 / width), 0, 2), row likewise with v and height).
//      With K the corners kept so far in that camera, a region is sparse when it holds
//      fewer than coverage_min_fraction K / 9 corners, the very test of the warning. The
//      pair is kept when, in either camera, at least min_new_corners of its corners fall
//      in sparse regions.
//   4. Pose: the left image's board descriptor (below) differs from the descriptor of
//      EVERY kept pair by more than a threshold in at least one component: kept.
//   5. Otherwise redundant: not kept.
//   Kept pairs add their corners to the region counts and their descriptor to the list.
//
// ## Board descriptor (pose-free; from the corners and the target's planar points)
//
// An affine map pixel = A [x y 1]^T is fitted by least squares to the detected corners
// (x, y of targetPoints(spec) for the detected ids, metres; the target is planar, z = 0):
//   - centre: the image of the detected points' mean (x, y), as a fraction of the image
//     width and height; differs when |du| or |dv| > centre_threshold.
//   - scale: log sqrt|det A[:, 0:2]| (log of px per metre); differs when the difference
//     is > log(size_ratio_threshold) (the board looks that much bigger or smaller).
//   - aspect: log(|A[:, 0]| / |A[:, 1]|), the ratio of the corner spacings along the
//     board's x and y (0 for a fronto-parallel board, log cos(theta) for a tilt theta
//     about the board's y axis, -log cos(theta) about its x axis); differs when the
//     difference is > aspect_threshold (0.10: about 25 degrees from fronto-parallel).
//   - tilt_x, tilt_y (the sign of the tilt, which aspect lacks): the corners with x above / below
//   the median x get their own affine
//     fit; tilt_x = log(scale of the high half / scale of the low half) (perspective makes
//     the nearer half look bigger: 0 for a fronto-parallel board, sign = which way it
//     turns about the board's y axis); tilt_y likewise with y. Differs when the difference
//     is > tilt_threshold. A half with fewer than 3 corners or collinear ones gives 0.
// Only the left image's descriptor is used: both cameras see the same rigid board, so
// a new pose for one is a new pose for the other.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <linework/calibration/targets.hpp>

namespace linework::apps {

struct ViewSelectionOptions {
  double coverage_min_fraction = 0.25;  ///< Same as CalibrationOptions' default.
  int min_new_corners = 4;              ///< Corners in sparse regions that count as new.
  double centre_threshold = 0.10;       ///< Fraction of the image width / height.
  double size_ratio_threshold = 1.25;   ///< > 1.
  double aspect_threshold = 0.10;       ///< Log ratio of the x and y corner spacings.
  double tilt_threshold = 0.05;         ///< Log scale ratio of the board halves.
  /// Empty when usable, else why not (e.g. "size_ratio_threshold must be > 1").
  std::string validate() const;
};

/// The pose-free board descriptor of one detection (see the file comment).
struct BoardDescriptor {
  double centre_u = 0.0;  ///< Fraction of the image width.
  double centre_v = 0.0;  ///< Fraction of the image height.
  double log_scale = 0.0;
  double aspect = 0.0;
  double tilt_x = 0.0;
  double tilt_y = 0.0;
};

/// Descriptor of `detection` with `points` = targetPoints(spec). Requires at least 3
/// non-collinear corners with ids inside points (else all components are 0).
BoardDescriptor describeBoard(const calibration::TargetDetection& detection,
                              const std::vector<Eigen::Vector3d>& points);

enum class ViewVerdict { kNotSeen, kKeptFirst, kKeptCoverage, kKeptPose, kRedundant };

/// "not seen", "kept (first)", "kept (coverage)", "kept (pose)", "redundant".
std::string verdictText(ViewVerdict verdict);

inline bool isKept(ViewVerdict v) {
  return v == ViewVerdict::kKeptFirst || v == ViewVerdict::kKeptCoverage ||
         v == ViewVerdict::kKeptPose;
}

class ViewSelector {
 public:
  static constexpr int kMinCorners = 4;

  /// Throws std::invalid_argument "view selection: " + options.validate() for bad options.
  ViewSelector(const calibration::TargetSpec& spec, const ViewSelectionOptions& options = {});

  /// Applies the rule of the file comment to one pair and, when kept, records it.
  ViewVerdict consider(const calibration::TargetDetection& left,
                       const calibration::TargetDetection& right);

  std::int64_t seen() const { return seen_; }
  std::int64_t kept() const { return kept_; }
  std::int64_t seenLeft() const { return seen_left_; }    ///< Pairs with the target left.
  std::int64_t seenRight() const { return seen_right_; }  ///< Pairs with the target right.
  std::int64_t seenBoth() const { return seen_both_; }
  /// Kept corners per 3 x 3 region of camera 0 (left) or 1 (right), row-major from top-left.
  const std::array<int, 9>& regionCounts(int camera) const { return regions_[camera]; }
  int keptCorners(int camera) const { return corners_[camera]; }
  const ViewSelectionOptions& options() const { return options_; }

 private:
  std::vector<Eigen::Vector3d> points_;
  ViewSelectionOptions options_;
  std::array<std::array<int, 9>, 2> regions_{};
  std::array<int, 2> corners_{};
  std::vector<BoardDescriptor> kept_descriptors_;
  std::int64_t seen_ = 0, kept_ = 0, seen_left_ = 0, seen_right_ = 0, seen_both_ = 0;
};

/// The region (0..8, row-major from top-left) of pixel (u, v) in a width x height image.
int imageRegion(const Eigen::Vector2d& pixel_px, int width, int height);

/// One line per camera, like the calibration's coverage report:
///   "left  camera: 54 corners; per 3x3 region (rows top to bottom): 0 0 0 | 0 54 0 | 0 0 0"
/// then, per camera with sparse regions (the calibration's warning test), "warning: left
/// camera: no or few corners in the top-left (0), ... of the image (~6 expected per
/// region): add views with the target in those regions". Each line ends in "\n".
std::string coverageSummary(const ViewSelector& selector);

}  // namespace linework::apps
