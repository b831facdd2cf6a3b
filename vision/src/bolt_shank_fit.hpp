// The held bolt's shank fitted as a shaded cylinder to the grey levels across it: step 2b
// of vision/bolt_features.hpp (internal to vision/src).
//
// The silhouette edges' gradient peaks are biased where the shading falls off toward a
// limb: the rendered bolt's lit limb shades down to about the background's grey, so the
// step seen there lies inside the silhouette (the exact silhouette of the true pose is
// centred on the true axis within 0.001 px; the edges' mid-line was 0.1-0.6 px off it).
// This fit models the profile instead. Across the shank, at u = (t - t_c(s)) / R (t the
// across coordinate, R the shank's radius in px, t_c(s) = a + b s the axis at s px behind
// the tip end):
//
//   inside (|u| < 1):  I = k0 + k1 u + k2 sqrt(1 - u^2)
//                      (ambient plus a distant light on a Lambertian cylinder, unclamped)
//   outside:           I = background_left(s) or background_right(s), one per section
//
// blurred by a Gaussian of blur_px (the camera's): the backgrounds exactly (normal CDF),
// the inside by 12-point Gauss-Legendre over the blur window's part inside the shank, so
// that the model is smooth in the axis' place. It is linear in k0..k2 and the backgrounds
// (a pair per section: the background changes along the shank), which are solved for by
// least squares at each (a, b) (variable projection, Golub and Pereyra 1973); a
// Levenberg-Marquardt step on (a, b) uses central differences of the projected residual.
// The blur is held: free, it trades off against the shading near the limbs and the axis
// moves with it. The sections are grown from the tip while each new one fits as well as
// those before it (within 3x their worst RMS): the gripper's fingers behind the shank end
// it.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>

namespace linework::vision::detail {

struct ShankSamples {
  /// Grey level at raw pixel p (bilinear); false outside the read-out.
  std::function<bool(const Eigen::Vector2d& p, double& grey)> grey;
  Eigen::Vector2d origin;          ///< The tip end on the axis estimate: s = 0, t = 0.
  Eigen::Vector2d d, n;            ///< Unit directions: tail to tip, and across (t grows along n).
  double radius_px = 0;            ///< R.
  double s_first = 1, s_last = 8;  ///< Sections every 1 px in [s_first, s_last].
  double blur_px = 0;              ///< sigma, held (a camera property), > 0; the caller's.
};

struct ShankFit {
  double a = 0, b = 0;  ///< Axis t_c(s) = a + b s (s backwards from origin, along -d).
  double rms = 0;       ///< Grey levels, over the samples used.
  int sections = 0;     ///< Used (grown from the tip).
};

/// Fits from the initial (a, b) (the edge lines' axis). "" on success, else why.
std::string fitShank(const ShankSamples& in, ShankFit& fit);

}  // namespace linework::vision::detail
