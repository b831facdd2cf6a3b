// Detection of a circular hole (its entry rim) in one image, in a region predicted from a
// prior: the ellipse the rim is expected to project to. Used by Find (find.hpp).
//
// What a hole looks like. The entry rim of a drilled hole in a flat face projects to an
// ellipse. Inside it the camera sees the bore wall (lit on one side, shadowed on the
// other) or, for a through-hole seen along its axis, what is behind: the interior is
// NOT uniform and can be brighter or darker than the face, so the rim is an edge of
// either polarity, and of no contrast where the interior happens to match the face.
// At the working range the rim is small (an 18 mm hole at 1 m with f = 554 px is a
// 10 px ellipse; at the robot's default state, 1.55 m, 6.4 x 4.6 px), so the detector
// works at sub-pixel level on a few tens to a few hundred pixels.
//
// Rim model (HoleDetectionMethod::kRimModel, the default). Instead of edge points, the
// whole patch around the rim is fitted with an intensity model, so that every pixel
// counts and a rim with contrast on one side only still pins the ellipse:
//   I(x) = F (1 - w(x)) + P(x) w(x),  w(x) = Phi(-d(x) / sigma_e)
// with d(x) the radial distance of pixel x to the ellipse (negative inside), sigma_e the
// rim's blur (optics, anti-aliasing, resampling), F the face level, and P the interior.
// The patch is every pixel inside the start ellipse or at most max(3, 0.7 a) px outside
// it (enough face to fix F).
// Interior model P (options.interior):
//  - kBore (default): the bore wall. A ray that enters the rim at a point of the face
//    travels, in the face plane, along the line of sight's projection onto the face, and
//    meets the wall (or, seen nearly along the axis, the exit) at the wall point of the same
//    coordinate across that direction. So the interior is constant along the image of that
//    direction (options.shading_angle_rad, from Find's prior; NaN: the minor axis, which is
//    that image for an affine camera), and varies across it only through the wall point's
//    azimuth phi, sin(phi) = s (s the coordinate across, normalised to [-1, 1] by the
//    ellipse's half-width). With directional lights without shadows (the renderer's
//    headlight and sun) a Lambert wall is max(0, l . n(phi)) per light: cos(phi) for the
//    headlight (dark where the wall is seen edge-on, s = +-1), a clamped cosine of phi for
//    the sun. P = c0 + sum_k (a_k sin(k phi) + b_k cos(k phi)), k = 1..3, + c t (t the
//    normalised coordinate along the lines: perspective); the clamped cosine's Fourier
//    series beyond k = 3 is below 3% of its amplitude. In u alone these are not
//    polynomials (cos(phi) = sqrt(1 - s^2) is steep at s = +-1), which is why a quadratic
//    in (u, v) put the centre 0.1-0.2 px off, up to 1 px where one half of the bore was
//    lit brighter than the face and the other dark. For a through-hole seen nearly along
//    its axis, or a blind hole's floor, options.exit_offset_px / exit_scale place the exit
//    rim (its ellipse, moved and scaled) and, where it overlaps the entry, the background
//    (floor) seen through it is one more constant: P (1 - w_exit) + B w_exit.
//  - kQuadratic: a quadratic polynomial in the ellipse's normalised coordinates (u, v).
//  a. Coarse search: the predicted shape at centres within search_radius_px (grid step
//     0.5 px, 1 px beyond a 12 px radius) and 5 scales in +-size_tolerance; per candidate F
//     and an affine P are solved by linear least squares (sigma_e = 0.7 px) and the score is
//     the explained energy over the residual energy plus (4 grey levels)^2 per pixel: a hole
//     in a uniform face leaves noise, a straight edge (the crossarm's border) leaves the
//     half of the ring that is not the face level, however strong. The former score
//     (explained energy per pixel x explained fraction) ranked the strong edge first: in 15
//     of 100 views at 1 m (vision_find_bench) the crossarm's top or end edge took all the
//     candidates of one image and the hole was not found. Up to max_candidates
//     maxima at least a semi-axis apart are kept (HoleDetection::candidates); Find pairs
//     them across the two images.
//  b. Fine fit (refineHole): Levenberg-Marquardt on the geometry (centre, sigma_e, and the
//     semi-major axis when a >= fit_scale_min_px, the axis ratio and angle when b >=
//     free_shape_min_px, else those stay the start's; with the exit in view also its
//     offset, started at exit_offset_px and kept within max(2 px, a / 2) of it: a prior
//     1 deg off moves a 75 mm bore's exit by ~0.7 px at 1 m, and held fixed that error
//     went into the entry's centre) with F and P eliminated by variable
//     projection (solved by weighted least squares at every evaluation); Huber weights
//     (k = 2 robust sigmas) in 3 rounds keep other structures in the patch from pulling.
//  c. Covariance of the centre: s^2 (J^T W J)^-1 (centre block), J the numeric Jacobian of
//     the projected residual (Golub-Pereyra), s^2 the weighted residual variance; it
//     sees image noise only (0.02-0.04 px at 1 m), not the model's mismatch to the bore
//     (find.hpp adds that).
//  d. Acceptance: rim contrast (RMS of P - F along the rim) >= min_contrast_dn; size and
//     shape as in step 6 below; RMS residual <= max_model_rms_dn; centre inside the search
//     region. A blank region: kNotFound "no rim contrast near the predicted hole ...".
// Known limit: the bore model is exact for an affine camera and directional lights without
// shadows; the rendered scene adds the 32-sided bore's facets, per-vertex lighting and
// perspective. Measured (vision_find_bench, 1 m views, supersampled renders): 0.04-0.05 px
// RMS per centre coordinate, nearly independent between the two images (find.hpp,
// "Accuracy"); 0.08-0.12 px on renders with 4 MSAA samples per pixel and no supersampling.
//
// Edge method (HoleDetectionMethod::kEdges, steps 1-6):
//  1. Grey image (mean of the channels), Gaussian blur sigma = options.blur_sigma_px
//     (symmetric, so it moves no edge of a straight or gently curved step).
//  2. Coarse search: a rim template with the PREDICTED shape (axes ratio and angle) is
//     moved over centres c within options.search_radius_px of the predicted centre (grid
//     step 0.5 px) and scales s in [1 - size_tolerance, 1 + size_tolerance] (7 steps).
//     The score is the mean over 32 rim samples of |dI/dn|, the directional derivative
//     across the template rim of D = |I - I_face| (falling outwards). The best (c, s) wins.
//  3. Edge points: at options.edge_samples points of the coarse rim, the profile of
//     -dD/dn of D = |I - I_face| (I_face the median level of a ring around the coarse rim)
//     along the rim normal over +-options.edge_search_px is sampled every 0.25 px
//     (bilinear intensity, central difference of half-width 0.5 px). From the outermost
//     sample of at least max(options.min_edge_gradient_dn, 0.4 x the profile's maximum) it
//     climbs inwards to the top of that hill (the rim, not an edge inside the bore); the
//     edge point is where D crosses the level half-way between the interior just inside
//     (max of D within 1.5 px) and the face outside (mean of D beyond 1.25 px), linearly
//     interpolated: unbiased for a symmetric blur of a straight step. On a curved rim the
//     blur shrinks the half-level contour by ~sigma^2 / (2 R) (~0.1 px here; it does not
//     move the centre).
//  4. Ellipse fit: an algebraic fit (OpenCV fitEllipseAMS) to start, then Gauss-Newton
//     on the five parameters (centre, semi-axes, angle) minimising the Sampson distance
//     (first-order geometric distance |Q(x)| / |grad Q(x)| of the conic Q) of the edge
//     points; points farther than max(3 x 1.4826 MAD, options.min_outlier_px) from the
//     ellipse are dropped and the fit repeated (3 rounds).
//  5. Covariance of the centre: s^2 (J^T J)^-1 (centre block), J the Jacobian of the
//     distances with respect to the five parameters and s^2 = sum d^2 / (n - 5) the
//     residual variance: the first-order covariance of a least-squares fit with
//     independent equal edge noise (correlation between neighbouring edge points through
//     the blur is ignored, so it is optimistic by up to sqrt(blur support / spacing)).
//  6. Acceptance (else kNotFound with the reason): at least options.min_edge_points
//     inliers and at least options.min_inlier_fraction of the edge points found; the
//     semi-major axis within size_tolerance of the prediction; the axis ratio b/a within
//     options.shape_tolerance of the predicted one; the RMS distance of the inliers at
//     most options.max_fit_rms_px; the centre inside the search region.
//
// The ellipse centre is not the projection of the circle centre (perspective bias of
// conics): see projectCircle() and find.hpp, which corrects for it.
//
// Degenerate input: an empty or mis-sized image, a prediction that is not finite or whose
// search region leaves the image: kInvalidInput with the reason. Never throws.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>

namespace linework::vision {

/// An ellipse in pixel coordinates: centre, semi-axes a >= b > 0, and the angle of the
/// major axis from +u towards +v, radians. Points: centre + a cos(t) e1 + b sin(t) e2
/// with e1 = (cos angle, sin angle), e2 = (-sin angle, cos angle).
struct Ellipse {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double semi_major_px = std::numeric_limits<double>::quiet_NaN();
  double semi_minor_px = std::numeric_limits<double>::quiet_NaN();
  double angle_rad = 0.0;

  bool isFinite() const;
  Eigen::Vector2d pointAt(double t) const;
  /// Outward unit normal at pointAt(t).
  Eigen::Vector2d normalAt(double t) const;
  /// Symmetric 3x3 conic C with [u v 1] C [u v 1]^T = 0 on the ellipse, < 0 inside,
  /// scaled so that C(2, 2) = -1 at the centre frame (i.e. Q = (x/a)^2 + (y/b)^2 - 1 in
  /// the ellipse's own axes).
  Eigen::Matrix3d conic() const;
};

/// The image of a circle through a camera (with its lens distortion).
struct CircleProjection {
  bool ok = false;  ///< False when a rim point is behind the camera or unprojectable.
  Ellipse ellipse;  ///< Least-squares ellipse through the projected rim.
  Eigen::Vector2d centre_px = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  ///< Projection of the circle's centre; ellipse.centre_px - centre_px is the perspective
  ///< (and distortion) bias of the ellipse centre.
};

/// Projects the circle of `radius_m` about `centre_cam` (camera frame, metres) in the plane
/// of unit normal `normal_cam`: `samples` rim points projected with camera.project (lens
/// distortion included), and the ellipse fitted to them (the same Gauss-Newton fit as
/// detectHole, exact for an undistorted camera since a circle projects to a conic).
CircleProjection projectCircle(const models::PinholeCamera& camera,
                               const Eigen::Vector3d& centre_cam, const Eigen::Vector3d& normal_cam,
                               double radius_m, int samples = 72);

/// How detectHole locates the rim; see the file comment.
enum class HoleDetectionMethod {
  kRimModel,  ///< Intensity model of the whole patch (default; "Rim model" above).
  kEdges,     ///< Edge points + Sampson ellipse fit (steps 1-6 above).
};

/// Interior model of the rim-model fine fit; see the file comment.
enum class HoleInteriorModel {
  kBore,       ///< Shading of the bore wall by its azimuth (default; file comment).
  kQuadratic,  ///< Quadratic polynomial in (u, v).
};

struct HoleDetectionOptions {
  HoleDetectionMethod method = HoleDetectionMethod::kRimModel;
  double blur_sigma_px = 0.8;         ///< Gaussian pre-blur, px (0: none). kEdges only.
  double search_radius_px = 15.0;     ///< How far from the predicted centre the hole may be.
  double size_tolerance = 0.2;        ///< Relative size error of the prediction accepted.
  double shape_tolerance = 0.3;       ///< Accepted |b/a - (b/a)_predicted|.
  int edge_samples = 48;              ///< Edge search normals along the rim.
  double edge_search_px = 2.5;        ///< Half length of each edge search, px.
  double min_edge_gradient_dn = 4.0;  ///< Weakest edge kept, grey levels per pixel.
  int min_edge_points = 10;           ///< Fewest inlier edge points accepted.
  double min_inlier_fraction = 0.5;   ///< Of the edge points found.
  double min_outlier_px = 0.35;       ///< Outlier threshold floor, px.
  double max_fit_rms_px = 0.5;        ///< Largest RMS distance of the inliers, px (kEdges).
  // kRimModel:
  double min_contrast_dn = 8.0;    ///< Least RMS interior-face difference along the rim.
  double max_model_rms_dn = 6.0;   ///< Largest RMS residual of the patch model, grey levels.
  double free_shape_min_px = 5.0;  ///< Axis ratio and angle fitted when b >= this, else fixed.
  double fit_scale_min_px = 2.0;   ///< Size fitted when a >= this, else the start's (prior).
  int max_candidates = 6;          ///< Coarse candidates kept (non-maximum suppressed).
  HoleInteriorModel interior = HoleInteriorModel::kBore;  ///< Fine fit's interior model.
  /// kBore: image angle (from +u towards +v) of the lines of constant bore shading, the
  /// image of the line of sight projected onto the face; NaN: the start's minor axis.
  double shading_angle_rad = std::numeric_limits<double>::quiet_NaN();
  /// kBore, through-hole: where the exit rim is seen, relative to the entry rim: its centre
  /// minus the entry's (px; NaN: no exit) and its size over the entry's. When the two
  /// overlap, the background seen through the exit is a term of the interior.
  Eigen::Vector2d exit_offset_px =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double exit_scale = 1.0;
  /// kBore with the exit in view: fit the exit's offset (true) or hold exit_offset_px.
  bool fit_exit_offset = true;

  /// True when usable; on false `why` says which field is wrong.
  bool isValid(std::string* why = nullptr) const;
};

enum class HoleDetectionStatus { kOk, kNotFound, kInvalidInput };
std::string_view toString(HoleDetectionStatus status);

/// A coarse candidate of the rim-model search: the predicted shape at this centre and scale.
struct HoleCandidate {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  double scale = 1.0;  ///< Of the predicted ellipse.
  double score = 0.0;  ///< Explained over residual energy (+ a floor), step a.
};

struct HoleDetection {
  HoleDetectionStatus status = HoleDetectionStatus::kInvalidInput;
  std::string reason;  ///< Why it was not found / refused; empty when ok.
  Ellipse ellipse;     ///< The fitted rim (when edge points were fitted, even if rejected).
  /// First-order covariance of ellipse.centre_px, px^2 (file comment, step 5).
  Eigen::Matrix2d centre_covariance_px2 =
      Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double fit_rms_px = std::numeric_limits<double>::quiet_NaN();  ///< Inliers' RMS distance.
  double contrast_dn = 0.0;  ///< Mean |dI/dn| of the inlier edge points, grey levels / px.
  int edge_points = 0;       ///< Edge points found (step 3).
  int inliers = 0;           ///< Edge points kept by the fit (step 4).
  std::vector<Eigen::Vector2d> edge_points_px;  ///< The inliers, for overlays.
  /// kRimModel: the coarse candidates, best first (the first one was refined).
  std::vector<HoleCandidate> candidates;
  double model_rms_dn = std::numeric_limits<double>::quiet_NaN();   ///< kRimModel residual.
  double edge_sigma_px = std::numeric_limits<double>::quiet_NaN();  ///< kRimModel rim blur.
  bool ok() const { return status == HoleDetectionStatus::kOk; }
};

/// Detects the rim of a hole predicted at `predicted` in `image` (1 or 3 channels, 8 bit).
/// See the file comment. Never throws.
HoleDetection detectHole(const models::Image& image, const Ellipse& predicted,
                         const HoleDetectionOptions& options = {});

/// kRimModel fine fit only, started at `start` (e.g. a candidate chosen by the caller with
/// the other image), accepted against `predicted` (size, shape) with the search radius of
/// `options` about predicted.centre_px. Never throws.
HoleDetection refineHole(const models::Image& image, const Ellipse& start, const Ellipse& predicted,
                         const HoleDetectionOptions& options = {});

}  // namespace linework::vision
