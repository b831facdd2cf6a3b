// Stereo rectification: the maps of cv::initUndistortRectifyMap behind a light API, the
// rectified cameras, rectified pixel coordinates of raw pixels, and the rectified-pair
// check (vertical disparity of corresponding points after rectification).
//
// Math (the frames and matrices of calibration_file.hpp, from cv::stereoRectify):
// for a raw (distorted) pixel m of the left camera,
//   x      = undistort(m)                       normalized point of the raw left camera
//   ray    = R1 (x, y, 1)                       the same ray in the rectified left frame
//   m_rect = P1[:, 0:3] ray, dehomogenised      rectified left pixel
// and likewise with R2, P2 for the right camera. The undistortion is
// models::PinholeCamera::undistort (Newton to 1e-9 px), not cv::undistortPoints (a fixed
// 5-iteration fixed point that leaves ~0.1 px on strong distortion), so the point
// mapping is the exact inverse of the image maps (which evaluate the forward model per
// rectified pixel: ray = P^-1 m_rect, R^T ray, distort, K).
//
// After rectification the two image planes are coplanar and their rows aligned: a 3D
// point appears on the same row v in both images, so for corresponding points the
// vertical disparity v_left_rect - v_right_rect is zero up to detection noise and
// calibration error. RectifiedPairCheck reports its RMS and maximum: with detection noise
// sigma px per coordinate in each image (independent), the difference has sigma
// sqrt(2) sigma, so a correct calibration gives epipolar_rms_px ~ sqrt(2) sigma
// (times the rectified/raw scale, ~1 for alpha = 0); markedly more means the extrinsics
// (or the synchronisation of the images) are wrong.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>

namespace linework::calibration {

/// Result of the rectified-pair check.
struct RectifiedPairCheck {
  /// RMS over the pairs of (v_left_rect - v_right_rect), pixels of the rectified images.
  double epipolar_rms_px = 0.0;
  /// Largest |v_left_rect - v_right_rect|, pixels.
  double max_px = 0.0;
  /// Pairs used (both pixels undistorted to convergence).
  int points = 0;
  /// Pairs left out because a pixel could not be undistorted (outside the invertible part
  /// of the lens model, or not finite).
  int rejected = 0;
  /// One line, e.g. "epipolar error after rectification: 0.21 px rms, 0.63 px max over
  /// 108 points".
  std::string report() const;
};

/// Rectification maps and rectified cameras of a stereo rig. Immutable after
/// construction; rectify() may be called from several threads.
class StereoRectifier {
 public:
  /// Computes the rectification (computeRectification: cv::stereoRectify with `options`).
  /// The image maps (cv::initUndistortRectifyMap, 32-bit float maps, output size = the
  /// cameras' image size) are built on the first rectify(), once. Throws std::invalid_argument as
  /// computeRectification (different image sizes, zero baseline, non-rigid T_left_right, bad
  /// options).
  explicit StereoRectifier(const models::StereoRig& rig, const RectifyOptions& options = {});
  /// Uses a rectification already computed (e.g. read from a file). Throws
  /// std::invalid_argument when R1/R2 are not rotations or P1/P2 do not have the form
  /// [f 0 cx tx; 0 f cy 0; 0 0 1 0] with f > 0.
  StereoRectifier(const models::StereoRig& rig, const StereoRectification& rectification);
  ~StereoRectifier();
  StereoRectifier(StereoRectifier&&) noexcept;
  StereoRectifier& operator=(StereoRectifier&&) noexcept;

  const models::StereoRig& rig() const;
  const StereoRectification& rectification() const;

  /// The distortion-free cameras of the rectified images (from P1, P2), and the rectified
  /// rig: T_left_right = translation (baseline, 0, 0), baseline = -P2(0,3) / P2(0,0) m.
  /// Triangulating rectified pixels with it gives points in the rectified LEFT frame
  /// (p_left = R1^T p_rect1).
  const models::StereoRig& rectifiedRig() const;

  /// Remaps a raw pair into rectified images (bilinear; pixels with no source are 0).
  /// Images must have the rig's size and 1 or 3 channels; the outputs are resized as
  /// needed and their buffers reused once they have the right size. Returns false (and says why in
  /// `why`) for a wrong size or channel count; never throws.
  bool rectify(const models::Image& left, const models::Image& right, models::Image& left_rect,
               models::Image& right_rect, std::string* why = nullptr) const;

  /// Rectified pixel of a raw left (right) pixel, nullopt when the pixel cannot be
  /// undistorted (see the file comment) or its ray is behind the rectified camera.
  std::optional<Eigen::Vector2d> rectifyLeftPixel(const Eigen::Vector2d& raw_px) const;
  std::optional<Eigen::Vector2d> rectifyRightPixel(const Eigen::Vector2d& raw_px) const;

  /// Rectified-pair check on corresponding raw pixels (left_px[i] <-> right_px[i]).
  /// Throws std::invalid_argument when the two lists have different lengths.
  RectifiedPairCheck check(const std::vector<Eigen::Vector2d>& left_px,
                           const std::vector<Eigen::Vector2d>& right_px) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The rectified-pair check without keeping a rectifier (does not build the image maps):
/// "epipolar error after rectification" of corresponding raw pixel pairs for `rig`.
/// Throws std::invalid_argument as StereoRectifier's constructor and for lists of
/// different lengths. With no usable pair, points = 0 and both errors are 0.
RectifiedPairCheck checkRectifiedPairs(const models::StereoRig& rig,
                                       const std::vector<Eigen::Vector2d>& left_px,
                                       const std::vector<Eigen::Vector2d>& right_px,
                                       const RectifyOptions& options = {});

}  // namespace linework::calibration
