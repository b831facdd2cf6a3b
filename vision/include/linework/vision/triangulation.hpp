// Triangulation of matched pixels from a calibrated stereo pair, with a first-order
// covariance.
//
// Frames (DESIGN.md section 4): the result is in the LEFT camera frame (x right, y down,
// z forward), metres. The right camera maps to the left one by rig.T_left_right; write
// (R, t) = rig.T_right_left(), so p_right = R p_left + t, and c = rig.T_left_right
// translation for the right optical centre in the left frame.
//
// Pipeline, for one raw (distorted) pixel pair (m1 left, m2 right):
//  1. Both pixels are undistorted with the cameras' own model
//     (models::PinholeCamera::undistort, Newton iterations to options.undistort.tolerance_px)
//     into normalized points x1, x2 (homogeneous, z = 1): rays d1 = x1 (left frame) and
//     d2 = R^T x2 (right ray expressed in the left frame), from 0 and from c.
//  2. Parallax check: the angle between d1 and d2 must be at least
//     options.min_parallax_rad, else kParallelRays (see "Degenerate cases").
//  3. The chosen method (below) gives p = p_left_m.
//  4. Cheirality: the depth of p must be > 0 in both cameras, else kBehindCamera.
//  5. reprojection_error_px = sqrt((|proj1(p) - m1|^2 + |proj2(p) - m2|^2) / 2): the RMS
//     over both images of the reprojection residual in RAW (distorted) pixels.
//  6. Covariance (options.compute_covariance): covariance_m2 = J Sigma J^T, Sigma =
//     pixel_sigma_px^2 I_4 on the raw pixels (u1, v1, u2, v2), J = dp / d(u1, v1, u2, v2)
//     the 3x4 Jacobian of the method's result (see "Covariance").
//
// Methods (TriangulationMethod):
//  - kDlt: linear triangulation (Hartley & Zisserman, "Multiple View Geometry", 2nd ed.,
//    section 12.2). With P1 = [I | 0], P2 = [R | t] and normalized x_i = (u_i, v_i, 1), the
//    4x4 system A X = 0 with rows u_i P_i^3 - P_i^1 and v_i P_i^3 - P_i^2 is solved for the
//    homogeneous X as the right singular vector of the smallest singular value (each row
//    scaled to unit norm first; computed as the eigenvector of the smallest eigenvalue of
//    A^T A); p = X(0:2) / X(3). Minimises an algebraic error, not a
//    geometric one. Same answer as cv::triangulatePoints on undistorted points.
//  - kMidpoint: the midpoint of the shortest segment between the two rays s d1 and
//    c + r d2: with a = d1.d1, b = d1.d2, e = d2.d2, w = -c, f = d1.w, g = d2.w and
//    D = a e - b^2 (> 0 unless the rays are parallel), s = (b g - e f) / D,
//    r = (a g - b f) / D and p = (s d1 + c + r d2) / 2. Cheap, not optimal.
//  - kOptimal: the maximum-likelihood point for isotropic Gaussian pixel noise, i.e. the
//    point minimising the reprojection error in raw pixels. First Lindstrom's niter2
//    (P. Lindstrom, "Triangulation made easy", CVPR 2010): with the essential matrix
//    E = [t]x R (x2^T E x1 = 0), S = [I_2 | 0] and E~ = S E S^T, it finds the smallest
//    corrections of (x1, x2) in normalized coordinates that satisfy the epipolar
//    constraint exactly (two iterations of its closed-form update, which Lindstrom shows to
//    be optimal to machine precision for practical noise levels; it is Hartley-Sturm's
//    optimum without the sextic):
//        n1 = S E^T x2, n2 = S E x1, a = n2^T E~ n1, b = (n1.n1 + n2.n2) / 2,
//        c = x2^T E x1, d = sqrt(b^2 - a c), l = c / (b + d),
//        dx1 = l n1, dx2 = l n2, n1 -= E~^T dx2, n2 -= E~ dx1,
//        l *= 2 d / (n1.n1 + n2.n2), x1^ = x1 - S^T l n1, x2^ = x2 - S^T l n2.
//    The corrected rays meet exactly; their intersection is computed linearly, depth in
//    the left camera z1 = -((x2^ x t) . (x2^ x R x1^)) / |x2^ x R x1^|^2, p = z1 x1^.
//    niter2 is optimal for the metric of NORMALIZED coordinates; with lens distortion
//    (and fx != fy) that differs slightly from the raw-pixel metric in which the noise is
//    isotropic, so p is then polished by Gauss-Newton on the raw-pixel reprojection error
//    (3x3 normal equations with the analytic projection Jacobians; a step is kept only
//    if it lowers the error; stops after max_refine_iterations or when the step is
//    below 1e-12 of |p|; usually 1-2 iterations, 0 when refinement is off). The result
//    is therefore never worse in raw-pixel reprojection error than niter2's point.
//
// Covariance:
//  - kOptimal: the first-order covariance of the maximum-likelihood estimate,
//    sigma^2 (J_p^T J_p)^-1, J_p the 4x3 Jacobian of the raw pixels (both cameras) with
//    respect to p at the estimate. At the minimum this equals J Sigma J^T with J the
//    Jacobian of the estimate with respect to the pixels (zero-residual approximation).
//  - kDlt, kMidpoint: J = J_method * J_undistort. J_undistort (4x4, block diagonal) is
//    analytic: the inverse of d(pixel)/d(normalized) = diag(fx, fy) * distortJacobian at
//    the undistorted point. J_method = dp / d(x1, y1, x2, y2) (3x4) is computed by central
//    differences in normalized coordinates with step h = 1e-6 (about 5e-4 px for
//    f ~ 500 px): the truncation error is O(h^2) relative (~1e-12) and the rounding error
//    ~ eps |p| / h ~ 2e-10 relative, both far below what a covariance needs. For kDlt the
//    perturbed solutions come from two steps of inverse iteration started at the DLT point
//    (error ~1e-10 relative), not from new eigendecompositions.
//
// Degenerate cases and what is returned (no exceptions are thrown by this file's
// functions; every outcome is a status):
//  - kInvalidInput: a pixel is not finite, or the options are invalid
//    (TriangulationOptions::isValid). p_left_m, covariance_m2 and
//    reprojection_error_px are NaN.
//  - kUndistortFailed: a pixel's undistortion did not converge (beyond the fold of a
//    barrel lens, or off any preimage; see models::UndistortTermination). All NaN.
//  - kParallelRays: the two rays make an angle below options.min_parallax_rad (point at
//    infinity, or identical directions: with a 0.3 m baseline the default 1e-6 rad is a
//    range of ~300 km, a disparity ~5e-4 px). No finite point is defined: p_left_m is NaN,
//    covariance_m2 and reprojection_error_px NaN. For kOptimal the check is repeated on
//    the epipolar-corrected rays.
//  - kBehindCamera: the rays (as lines) meet at depth <= 0 in at least one camera (rays
//    diverging, e.g. mismatched pixels, or noise on a far point). p_left_m holds the
//    method's point (with its non-positive depth) for diagnostics; covariance_m2 and
//    reprojection_error_px are NaN.
//  - kOk: everything is filled in (covariance_m2 NaN only if compute_covariance is off).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/camera.hpp>

namespace linework::vision {

/// Triangulation method; see the file comment.
enum class TriangulationMethod {
  kDlt,       ///< Linear (homogeneous SVD) triangulation: algebraic error.
  kMidpoint,  ///< Midpoint of the common perpendicular of the two rays.
  kOptimal,   ///< Lindstrom niter2 + raw-pixel Gauss-Newton polish: minimal reprojection error.
};

/// Short English name ("dlt", "midpoint", "optimal").
std::string_view toString(TriangulationMethod method);

/// Settings of triangulate() / triangulateBatch().
struct TriangulationOptions {
  TriangulationMethod method = TriangulationMethod::kOptimal;
  /// 1-sigma isotropic noise of every raw pixel coordinate, pixels, for the covariance.
  double pixel_sigma_px = 0.5;
  /// Rays closer to parallel than this angle (radians) give kParallelRays.
  double min_parallax_rad = 1e-6;
  /// kOptimal only: Gauss-Newton iterations at most on the raw-pixel reprojection error
  /// after niter2 (0: niter2 + linear triangulation only, optimal in normalized
  /// coordinates).
  int max_refine_iterations = 5;
  /// Fill covariance_m2 (costs 8 extra triangulations for kDlt and kMidpoint, little for
  /// kOptimal). Off: covariance_m2 is NaN.
  bool compute_covariance = true;
  /// How the pixels are undistorted.
  models::UndistortOptions undistort;

  /// True when usable: pixel_sigma_px finite and >= 0, min_parallax_rad finite and in
  /// [0, pi/2), max_refine_iterations >= 0, undistort valid. On false `why` says which.
  bool isValid(std::string* why = nullptr) const;
};

/// Outcome of one triangulation; see the file comment, "Degenerate cases".
enum class TriangulationStatus {
  kOk,
  kParallelRays,
  kBehindCamera,
  kUndistortFailed,
  kInvalidInput,
};

/// Short English description ("ok", "parallel rays", ...).
std::string_view toString(TriangulationStatus status);

/// A triangulated point. Fields that a status leaves undefined are NaN.
struct TriangulatedPoint {
  /// The point in the left camera frame, metres.
  Eigen::Vector3d p_left_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// First-order covariance of p_left_m, m^2 (left camera frame).
  Eigen::Matrix3d covariance_m2 =
      Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// RMS over both images of the reprojection residual, raw (distorted) pixels.
  double reprojection_error_px = std::numeric_limits<double>::quiet_NaN();
  TriangulationStatus status = TriangulationStatus::kInvalidInput;
  bool ok() const { return status == TriangulationStatus::kOk; }
};

/// Triangulates one raw (distorted) pixel pair of `rig`. Never throws.
TriangulatedPoint triangulate(const models::StereoRig& rig, const Eigen::Vector2d& pixel_left_raw,
                              const Eigen::Vector2d& pixel_right_raw,
                              const TriangulationOptions& options = {});

/// Triangulates many pairs, each (u_left, v_left, u_right, v_right) in raw pixels.
/// `out` is resized to pixel_pairs.size() (its capacity is reused, so calling again with
/// the same vector does not allocate) and out[i] is the result of pair i, exactly what
/// triangulate() gives. The rig-dependent quantities (R, t, E, ...) are computed once.
/// Never throws (except std::bad_alloc when growing `out`).
void triangulateBatch(const models::StereoRig& rig, std::span<const Eigen::Vector4d> pixel_pairs,
                      const TriangulationOptions& options, std::vector<TriangulatedPoint>& out);

/// Same, with the left and right pixels in two sequences of equal length; if the lengths
/// differ every result is kInvalidInput (out sized to the longer one).
void triangulateBatch(const models::StereoRig& rig,
                      std::span<const Eigen::Vector2d> pixels_left_raw,
                      std::span<const Eigen::Vector2d> pixels_right_raw,
                      const TriangulationOptions& options, std::vector<TriangulatedPoint>& out);

}  // namespace linework::vision
