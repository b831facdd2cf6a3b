// Pinhole camera with OpenCV's radial-tangential (Brown-Conrady) distortion, and a
// stereo rig of two such cameras.
//
// Frames and pixels (DESIGN.md section 4): the camera frame has x right, y down and
// z forward (along the optical axis). Pixel coordinates (u, v) are in pixels with
// u to the right and v down; pixel (0, 0) is the CENTRE of the top-left pixel, so the
// image covers u in [-0.5, width - 0.5) and v in [-0.5, height - 0.5), and the
// geometric image centre is ((width - 1) / 2, (height - 1) / 2). This is OpenCV's
// convention, so OpenCV calibrations can be used without a half-pixel shift.
//
// The model is OpenCV's (cv::projectPoints with a 5-element distortion vector
// D = [k1 k2 p1 p2 k3], see the "Camera Calibration and 3D Reconstruction" page of
// the OpenCV documentation, calib3d module). For a point p_cam = (X, Y, Z), Z > 0:
//
//   normalized (ideal pinhole) point   x = X / Z,  y = Y / Z,  r^2 = x^2 + y^2
//   radial factor                      a = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   distorted normalized point         x_d = x a + 2 p1 x y + p2 (r^2 + 2 x^2)
//                                      y_d = y a + p1 (r^2 + 2 y^2) + 2 p2 x y
//   pixel                              u = fx x_d + cx,  v = fy y_d + cy
//
// There is no skew term. The intrinsic parameter vector used for Jacobians (and by
// calibration code) is, in this order,
//
//   [fx fy cx cy k1 k2 p1 p2 k3]     (fx, fy, cx, cy in pixels; k*, p* unitless)
//
// Undistortion (pixel -> normalized point) has no closed form; it is solved by
// Newton's method (Gauss-Newton on the square 2x2 system distort(x) = x_d) with a
// backtracking step, starting at x = x_d. See UndistortOptions / UndistortSummary.
// The distortion polynomial is only one-to-one near the optical axis: with barrel
// distortion (k1 < 0) the radial map r -> r a(r) reaches a maximum and folds back,
// so pixels beyond the fold have no preimage and pixels near it have two. Such
// pixels are reported as not converged / not invertible, never as a silent answer.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>

namespace linework::models {

/// OpenCV radial-tangential distortion coefficients, in the order of OpenCV's
/// distortion vector D = [k1 k2 p1 p2 k3]. All unitless (they act on normalized
/// image coordinates). All zero means no distortion.
struct Distortion {
  double k1 = 0.0;  ///< r^2 radial coefficient.
  double k2 = 0.0;  ///< r^4 radial coefficient.
  double p1 = 0.0;  ///< First tangential (decentring) coefficient.
  double p2 = 0.0;  ///< Second tangential (decentring) coefficient.
  double k3 = 0.0;  ///< r^6 radial coefficient.

  bool isZero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};

/// Settings of the iterative undistortion.
struct UndistortOptions {
  /// Stop when the forward residual |K distort(x) - pixel| is at or below this, in
  /// pixels. 1e-9 px is ~1e4 times the rounding of a pixel coordinate of ~1000
  /// (eps * 1000 ~ 2e-13), so it is reachable, and far below any measurement noise.
  double tolerance_px = 1e-9;
  /// Newton iterations at most. Newton converges quadratically, so realistic lenses
  /// need 3-6; more than ~20 only happens near a fold, where the answer is suspect.
  int max_iterations = 20;
  /// Step halvings tried per iteration when the full Newton step does not reduce
  /// the residual.
  int max_step_halvings = 30;

  /// True when the settings can be used (tolerance finite and > 0, iteration counts
  /// >= 1 and >= 0). On false, `why` (if given) says which field is wrong.
  bool isValid(std::string* why = nullptr) const;
};

/// How an undistortion ended.
enum class UndistortTermination {
  kConverged,      ///< Residual <= tolerance at a point where the distortion is invertible.
  kMaxIterations,  ///< Residual still above tolerance after max_iterations.
  kNoProgress,     ///< No step (even halved) reduced the residual: no preimage nearby.
  kNotInvertible,  ///< Converged, but onto the folded part of the distortion (see
                   ///< PinholeCamera::isDistortionInvertibleAt): the answer is not unique.
  kInvalidInput,   ///< The pixel was not finite.
};

/// Short English description of a termination ("converged", ...).
std::string_view toString(UndistortTermination termination);

/// Outcome of an iterative undistortion (DESIGN.md section 4: termination,
/// iterations, final cost, message).
struct UndistortSummary {
  UndistortTermination termination = UndistortTermination::kInvalidInput;
  int iterations = 0;        ///< Newton iterations taken.
  double residual_px = 0.0;  ///< Final |K distort(x) - pixel| in pixels (NaN for bad input).
  bool converged() const { return termination == UndistortTermination::kConverged; }
  std::string_view message() const { return toString(termination); }
};

/// A pixel mapped back to the ideal pinhole (undistorted) image.
struct Undistorted {
  /// Undistorted normalized point (x, y) = (X / Z, Y / Z) on the plane Z = 1 of the
  /// camera frame. Only meaningful when summary.converged(); otherwise it is the last
  /// iterate (NaN for non-finite input), kept for diagnostics.
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();
  /// The same point in pixels of the distortion-free camera: (fx x + cx, fy y + cy).
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  UndistortSummary summary;
};

/// A pixel mapped back to the viewing ray through it.
struct Unprojection {
  /// Unit vector in the camera frame, z > 0, along (x, y, 1). Valid when converged.
  Eigen::Vector3d ray_cam = Eigen::Vector3d::UnitZ();
  /// Undistorted normalized point (x, y); the ray is (x, y, 1) / |(x, y, 1)|.
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();
  UndistortSummary summary;
  bool converged() const { return summary.converged(); }
};

/// A projection with its analytic Jacobians.
struct ProjectionJacobians {
  Eigen::Vector2d pixel;                             ///< (u, v) in pixels.
  Eigen::Matrix<double, 2, 3> d_pixel_d_point;       ///< d(u, v) / d(X, Y, Z), px / m.
  Eigen::Matrix<double, 2, 9> d_pixel_d_intrinsics;  ///< d(u, v) / d[fx fy cx cy k1 k2 p1 p2 k3].
};

/// Pinhole camera with OpenCV radial-tangential distortion. Immutable; the
/// constructor establishes the invariants below, so every instance is valid.
class PinholeCamera {
 public:
  /// Intrinsic parameter vector [fx fy cx cy k1 k2 p1 p2 k3].
  using IntrinsicVector = Eigen::Matrix<double, 9, 1>;

  /// Checks and stores the parameters. Throws std::invalid_argument naming the
  /// parameter and its value (e.g. "PinholeCamera: fx_px must be finite and > 0, got -1")
  /// unless:
  ///  - width_px > 0 and height_px > 0;
  ///  - fx_px, fy_px finite and > 0;
  ///  - cx_px finite and in [-width_px, 2 width_px], cy_px finite and in
  ///    [-height_px, 2 height_px] (the image extended by its size on each side: generous
  ///    enough for any real lens, tight enough to catch swapped or garbage values);
  ///  - every distortion coefficient finite.
  PinholeCamera(int width_px, int height_px, double fx_px, double fy_px, double cx_px, double cy_px,
                const Distortion& distortion = {});

  /// Same, from an intrinsic vector [fx fy cx cy k1 k2 p1 p2 k3].
  static PinholeCamera fromIntrinsics(int width_px, int height_px,
                                      const IntrinsicVector& intrinsics);

  int width() const { return width_px_; }
  int height() const { return height_px_; }
  double fx() const { return fx_px_; }
  double fy() const { return fy_px_; }
  double cx() const { return cx_px_; }
  double cy() const { return cy_px_; }
  const Distortion& distortion() const { return distortion_; }
  /// [fx fy cx cy k1 k2 p1 p2 k3].
  IntrinsicVector intrinsics() const;
  /// K = [fx 0 cx; 0 fy cy; 0 0 1] (OpenCV's camera matrix M).
  Eigen::Matrix3d cameraMatrix() const;

  /// Pixel of a point in the camera frame (metres; any unit works, the result only
  /// depends on direction). Returns std::nullopt when the point is not in front of
  /// the camera (Z <= 0), when any coordinate is not finite, or when the pixel
  /// overflows to a non-finite value (Z tiny against X, Y). A returned pixel may lie
  /// outside the image: check with inImage(). For points far outside the field of view
  /// the polynomial can fold (see the file comment); the pixel is then what the model
  /// gives, but unproject() will not invert it.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_cam) const;

  /// project() with the analytic Jacobians of the pixel with respect to the point and
  /// to the intrinsics (same nullopt cases). With J_d the 2x2 Jacobian of distort():
  ///   d_pixel_d_point      = diag(fx, fy) J_d [1/Z 0 -X/Z^2; 0 1/Z -Y/Z^2]
  ///   d_pixel_d_intrinsics = [x_d 0 1 0 | fx x r^2, fx x r^4, fx 2xy, fx (r^2+2x^2), fx x r^6;
  ///                           0 y_d 0 1 | fy y r^2, fy y r^4, fy (r^2+2y^2), fy 2xy, fy y r^6]
  std::optional<ProjectionJacobians> projectWithJacobians(const Eigen::Vector3d& p_cam) const;

  /// Applies the lens distortion to an undistorted normalized point (x, y) (on the
  /// plane Z = 1), giving the distorted normalized point (x_d, y_d). Pure polynomial,
  /// defined everywhere; to get pixels apply K: (fx x_d + cx, fy y_d + cy).
  Eigen::Vector2d distort(const Eigen::Vector2d& normalized) const;

  /// Jacobian d(x_d, y_d) / d(x, y) of distort() at `normalized`, with
  /// a' = k1 + 2 k2 r^2 + 3 k3 r^4:
  ///   [a + 2x^2 a' + 2 p1 y + 6 p2 x,   2xy a' + 2 p1 x + 2 p2 y;
  ///    2xy a' + 2 p1 x + 2 p2 y,        a + 2y^2 a' + 6 p1 y + 2 p2 x]
  Eigen::Matrix2d distortJacobian(const Eigen::Vector2d& normalized) const;

  /// True when distort() is locally one-to-one at `normalized` and on the principal
  /// branch: det(distortJacobian) > 0 there, and the radial map r -> r a(r) is
  /// strictly increasing on [0, |normalized|] (checked exactly from the polynomial
  /// d(r a)/dr = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6). Tangential terms are only
  /// covered through the determinant, which is adequate for their usual size (<1e-2).
  bool isDistortionInvertibleAt(const Eigen::Vector2d& normalized) const;

  /// Inverse of (K o distort): the undistorted normalized point whose distorted pixel
  /// is `pixel`, found by Newton iterations from x = x_d = ((u - cx)/fx, (v - cy)/fy).
  /// The summary says whether it converged; see UndistortTermination. With no
  /// distortion it is exact in zero iterations. Throws std::invalid_argument only for
  /// invalid `options`.
  Undistorted undistort(const Eigen::Vector2d& pixel, const UndistortOptions& options = {}) const;

  /// The unit viewing ray (camera frame) through `pixel`: undistort() then
  /// (x, y, 1) / |(x, y, 1)|. Check converged() before using the ray.
  Unprojection unproject(const Eigen::Vector2d& pixel, const UndistortOptions& options = {}) const;

  /// True when `pixel` lies on the image: u in [-0.5, width - 0.5), v in
  /// [-0.5, height - 0.5) (pixel centres at integers). False for non-finite input.
  bool inImage(const Eigen::Vector2d& pixel) const;

 private:
  int width_px_;
  int height_px_;
  double fx_px_;
  double fy_px_;
  double cx_px_;
  double cy_px_;
  Distortion distortion_;
};

/// Two cameras with a known rigid transform between them.
struct StereoRig {
  PinholeCamera left;
  PinholeCamera right;
  /// Pose of the right camera frame in the left camera frame: maps points from the
  /// right camera frame to the left one, p_left = T_left_right * p_right (DESIGN.md
  /// section 4). For a usual side-by-side rig the translation is (+baseline, 0, 0).
  /// Note OpenCV's stereoCalibrate gives the inverse: [R|T] maps left to right.
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();

  /// Distance between the optical centres, metres: |translation of T_left_right|.
  double baselineMetres() const { return T_left_right.translation().norm(); }
  /// Pose of the left camera in the right camera frame (inverse of T_left_right).
  Eigen::Isometry3d T_right_left() const;
};

}  // namespace linework::models
