// Renderer and SimStereoCamera: geometry of the rendered image against
// models::PinholeCamera, depth, noise reproducibility and latency.
//
// Scenes are small MJCF worlds (World::fromMjcf) lit by an ambient-only headlight
// (ambient 1, no diffuse or specular), so a white geom renders as 255 and the empty
// background as 0, whatever the viewing angle.
//
// Where a rendered point is measured: the intensity-weighted centroid of a thin white
// disc (a cylinder 20 um thick) whose face is parallel to the image plane. A
// fronto-parallel plane figure is imaged by a pinhole camera through a map that is
// affine on that plane (scale fx / Z, fy / Z plus a shift), and an affine map carries
// the area centroid of a figure to the centroid of its image. So the centroid of the
// disc's image is EXACTLY the projection of the disc's centre (a sphere's image would
// not do: its outline is a conic whose centre is pushed away from the axis by about
// tan(theta) sec^2(theta) (r / Z)^2, 0.08 px for a 2 cm sphere at 1 m, 20 deg off
// axis). MuJoCo draws the disc as a regular polygon, whose centroid is its centre too.
// With lens distortion the map is no longer affine; the expected centroid is then
// computed by integrating the distorted pixel over the disc weighted by the area
// Jacobian, and its offset from project(centre) is reported.
//
// Error budget of the 0.1 px tolerance (the figure): GL float32 vertex maths
// < 1e-4 px; the 4x MSAA coverage and 8-bit rounding of the ~80 edge pixels of a
// 12 px disc are errors of up to 1/8 of an edge pixel's value with varying sign, which
// average to ~0.01 px on the centroid; cv::remap's 1/32 px position quantisation moves
// a centroid by at most 1/64 px; linear interpolation (fx != fy) preserves the centroid
// to the rounding of the interpolated values. The measured errors are printed.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/pose.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/sim/world.hpp>

namespace lw = linework;
using lw::models::PinholeCamera;
using lw::sim::Renderer;
using lw::sim::RendererOptions;
using lw::sim::RenderStatus;
using lw::sim::World;

namespace {

// Known clipping planes for the depth formula (RendererOptions overrides MuJoCo's).
constexpr double kNear_m = 0.05;
constexpr double kFar_m = 20.0;
// Eigen::Isometry3d{} is uninitialised: spell the identity out.
const Eigen::Isometry3d kIdentity = Eigen::Isometry3d::Identity();

RendererOptions testOptions() {
  RendererOptions options;
  options.max_width_px = 2048;  // a supersampled (x2) distorted camera needs ~1330
  options.max_height_px = 2048;
  options.znear_m = kNear_m;
  options.zfar_m = kFar_m;
  return options;
}

/// An arbitrary, non-axis-aligned camera pose, so that frame conversions are exercised.
Eigen::Isometry3d testCameraPose() {
  return lw::models::fromRpy(Eigen::Vector3d(0.1, -0.2, 0.5), Eigen::Vector3d(0.3, -0.2, 0.5));
}

std::string pose(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  std::ostringstream s;
  s.precision(17);
  s << "pos=\"" << T.translation().x() << " " << T.translation().y() << " " << T.translation().z()
    << "\" quat=\"" << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << "\"";
  return s.str();
}

constexpr const char* kHeader =
    "<mujoco><visual><headlight ambient=\"1 1 1\" diffuse=\"0 0 0\" specular=\"0 0 0\"/>"
    "<quality numslices=\"64\"/></visual><worldbody>";

struct Disc {
  Eigen::Vector3d centre_cam;  ///< In the LEFT camera frame, metres.
  double radius_m;
};

/// Discs in the plane Z = 1 m of the camera, spread over the image, facing the camera.
std::vector<Disc> discGrid() {
  std::vector<Disc> discs;
  for (double x : {-0.42, -0.21, 0.0, 0.21, 0.42}) {
    for (double y : {-0.33, -0.11, 0.11, 0.33}) {
      discs.push_back({Eigen::Vector3d(x + 0.013 * y, y - 0.007 * x, 1.0), 0.02});
    }
  }
  return discs;
}

/// MJCF with the discs (white), a site "cam" at T_world_cam and, optionally, extra XML.
std::string discScene(const Eigen::Isometry3d& T_world_cam, const std::vector<Disc>& discs) {
  std::ostringstream s;
  s << kHeader << "<site name=\"cam\" " << pose(T_world_cam) << " size=\"0.001\"/>";
  for (const Disc& d : discs) {
    Eigen::Isometry3d T_cam_disc = Eigen::Isometry3d::Identity();
    T_cam_disc.translation() = d.centre_cam;
    s << "<geom type=\"cylinder\" size=\"" << d.radius_m << " 0.00001\" "
      << pose(T_world_cam * T_cam_disc) << " rgba=\"1 1 1 1\" contype=\"0\" conaffinity=\"0\"/>";
  }
  s << "</worldbody></mujoco>";
  return s.str();
}

struct Centroid {
  Eigen::Vector2d pixel = Eigen::Vector2d::Constant(std::nan(""));
  double mass = 0;
  bool border_clear = false;  ///< The window's border is black: the blob is all inside.
};

/// Intensity-weighted centroid (sum of the channels) in a square window.
Centroid measureCentroid(const lw::models::Image& image, const Eigen::Vector2d& guess,
                         int half_window) {
  Centroid c;
  const int u0 = static_cast<int>(std::lround(guess.x())) - half_window;
  const int v0 = static_cast<int>(std::lround(guess.y())) - half_window;
  double su = 0, sv = 0, s = 0, border = 0;
  for (int v = v0; v <= v0 + 2 * half_window; ++v) {
    for (int u = u0; u <= u0 + 2 * half_window; ++u) {
      if (u < 0 || v < 0 || u >= image.width || v >= image.height) return c;
      double value = 0;
      for (int ch = 0; ch < image.channels; ++ch) {
        value += image.data[(static_cast<size_t>(v) * image.width + u) * image.channels + ch];
      }
      if (u == u0 || v == v0 || u == u0 + 2 * half_window || v == v0 + 2 * half_window) {
        border += value;
      }
      su += value * u;
      sv += value * v;
      s += value;
    }
  }
  c.mass = s;
  c.border_clear = border == 0;
  if (s > 0) c.pixel = Eigen::Vector2d(su / s, sv / s);
  return c;
}

struct ErrorStats {
  double max_px = 0;
  double rms_px = 0;
  int n = 0;
  void add(double e) {
    max_px = std::max(max_px, e);
    rms_px += e * e;
    ++n;
  }
  double rms() const { return n ? std::sqrt(rms_px / n) : 0; }
};

/// Checks every disc's centroid against `predict` (pixel of the disc's centroid).
template <typename Predict>
ErrorStats checkDiscs(const lw::models::Image& image, const std::vector<Disc>& discs,
                      double max_focal_px, Predict predict, double tolerance_px, const char* what) {
  ErrorStats stats;
  for (const Disc& d : discs) {
    const Eigen::Vector2d expected = predict(d);
    const int half =
        static_cast<int>(std::ceil(1.15 * max_focal_px * d.radius_m / d.centre_cam.z())) + 4;
    const Centroid c = measureCentroid(image, expected, half);
    EXPECT_TRUE(c.border_clear) << what << ": blob at " << expected.transpose()
                                << " not isolated in its window";
    EXPECT_GT(c.mass, 0) << what << ": nothing rendered near " << expected.transpose();
    if (!(c.mass > 0)) continue;
    const double e = (c.pixel - expected).norm();
    EXPECT_LT(e, tolerance_px) << what << ": disc at " << d.centre_cam.transpose() << " measured "
                               << c.pixel.transpose() << " expected " << expected.transpose();
    stats.add(e);
  }
  std::printf("%s: %d discs, centroid error max %.4f px, rms %.4f px\n", what, stats.n,
              stats.max_px, stats.rms());
  return stats;
}

/// Expected centroid of the distorted image of a fronto-parallel disc: the distorted
/// pixel p(x) = K distort(x) averaged over the disc (normalized plane, radius r / Z)
/// with weight |det dp/dx| (area element of the output image). Midpoint rule on a
/// 201 x 201 grid; against a 1601 x 1601 grid it differs by ~1e-5 px for these discs.
Eigen::Vector2d distortedDiscCentroid(const PinholeCamera& camera,
                                      const Eigen::Vector3d& centre_cam, double radius_m) {
  const Eigen::Vector2d c(centre_cam.x() / centre_cam.z(), centre_cam.y() / centre_cam.z());
  const double rho = radius_m / centre_cam.z();
  constexpr int n = 201;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d o(rho * (2.0 * (i + 0.5) / n - 1.0), rho * (2.0 * (j + 0.5) / n - 1.0));
      if (o.squaredNorm() > rho * rho) continue;
      const Eigen::Vector2d x = c + o;
      const Eigen::Vector2d xd = camera.distort(x);
      const Eigen::Vector2d p(camera.fx() * xd.x() + camera.cx(),
                              camera.fy() * xd.y() + camera.cy());
      const double w = std::abs(camera.distortJacobian(x).determinant());
      sum += w * p;
      weight += w;
    }
  }
  return sum / weight;
}

/// The mild lens of the distorted-camera tests: barrel k1 -0.05, k2 0.01, and a little
/// decentring (p1 0.0008, p2 -0.0005).
lw::models::Distortion mildLens() {
  lw::models::Distortion lens;
  lens.k1 = -0.05;
  lens.k2 = 0.01;
  lens.p1 = 0.0008;
  lens.p2 = -0.0005;
  return lens;
}

Eigen::Vector2d projectOrDie(const PinholeCamera& camera, const Eigen::Vector3d& p_cam) {
  const auto pixel = camera.project(p_cam);
  EXPECT_TRUE(pixel.has_value());
  return pixel.value_or(Eigen::Vector2d::Zero());
}

}  // namespace

TEST(Renderer, PinholeCentroidsMatchProjectionWithOffCentrePrincipalPoint) {
  const Eigen::Isometry3d T_world_cam = testCameraPose();
  const std::vector<Disc> discs = discGrid();
  World world = World::fromMjcf(discScene(T_world_cam, discs));
  Renderer renderer(world, testOptions());
  // fx == fy: the exact off-centre frustum, no resampling.
  const PinholeCamera camera(640, 480, 600.0, 600.0, 300.3, 250.7);
  lw::models::Image rgb;
  ASSERT_EQ(renderer.renderPinhole(world, camera, T_world_cam, rgb), RenderStatus::kOk)
      << renderer.lastError();
  ASSERT_EQ(rgb.width, 640);
  ASSERT_EQ(rgb.height, 480);
  ASSERT_EQ(rgb.channels, 3);
  // The background is black and a disc's inside white (the lighting the file comment
  // promises), or the centroids would be biased.
  EXPECT_EQ(rgb.data[0], 0);
  const Eigen::Vector2d c0 = projectOrDie(camera, discs[0].centre_cam);
  const size_t inside = (static_cast<size_t>(std::lround(c0.y())) * 640 + std::lround(c0.x())) * 3;
  EXPECT_EQ(rgb.data[inside], 255);
  checkDiscs(
      rgb, discs, 600.0, [&](const Disc& d) { return projectOrDie(camera, d.centre_cam); }, 0.1,
      "fx == fy, cx, cy off-centre");
}

TEST(Renderer, PinholeCentroidsMatchProjectionWithUnequalFocalLengths) {
  const Eigen::Isometry3d T_world_cam = testCameraPose();
  const std::vector<Disc> discs = discGrid();
  World world = World::fromMjcf(discScene(T_world_cam, discs));
  Renderer renderer(world, testOptions());
  for (const PinholeCamera& camera : {PinholeCamera(640, 480, 620.0, 580.0, 330.8, 228.2),
                                      PinholeCamera(640, 480, 575.0, 615.0, 309.6, 246.1)}) {
    lw::models::Image rgb;
    ASSERT_EQ(renderer.renderPinhole(world, camera, T_world_cam, rgb), RenderStatus::kOk)
        << renderer.lastError();
    char what[96];
    std::snprintf(what, sizeof what, "fx %.0f fy %.0f (row resampling)", camera.fx(), camera.fy());
    checkDiscs(
        rgb, discs, std::max(camera.fx(), camera.fy()),
        [&](const Disc& d) { return projectOrDie(camera, d.centre_cam); }, 0.1, what);
  }
}

TEST(SimStereoCamera, DistortedCentroidsMatchTheTrueLensInBothCameras) {
  const Eigen::Isometry3d T_world_left = testCameraPose();
  std::vector<Disc> discs = discGrid();
  World world = World::fromMjcf(discScene(T_world_left, discs));
  Renderer renderer(world, testOptions());

  const lw::models::Distortion lens = mildLens();
  const PinholeCamera true_left(640, 480, 610.0, 590.0, 322.4, 236.9, lens);
  const PinholeCamera true_right(640, 480, 596.0, 603.0, 315.2, 243.3, lens);
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  T_left_right.translation() = Eigen::Vector3d(0.06, 0.0, 0.0);
  lw::sim::SimStereoCameraSetup setup{
      lw::models::StereoRig{PinholeCamera(640, 480, 600, 600, 319.5, 239.5),
                            PinholeCamera(640, 480, 600, 600, 319.5, 239.5), T_left_right},
      lw::models::StereoRig{true_left, true_right, T_left_right}, "cam",
      Eigen::Isometry3d::Identity()};
  lw::sim::SimStereoCamera camera(world, renderer, setup);
  EXPECT_EQ(camera.invalidPixelCount(0), 0);
  EXPECT_EQ(camera.invalidPixelCount(1), 0);
  EXPECT_DOUBLE_EQ(camera.rig().left.fx(), 600.0);  // rig() is the believed calibration
  lw::models::StereoFrame frame;
  ASSERT_EQ(camera.grab(frame), lw::models::DeviceStatus::kOk) << camera.lastError();

  double max_bias_px = 0;
  const auto expected_left = [&](const Disc& d) {
    const Eigen::Vector2d c = distortedDiscCentroid(true_left, d.centre_cam, d.radius_m);
    max_bias_px = std::max(max_bias_px, (c - projectOrDie(true_left, d.centre_cam)).norm());
    return c;
  };
  checkDiscs(frame.left, discs, 610.0, expected_left, 0.1, "distorted left");
  const Eigen::Isometry3d T_right_left = lw::models::inverse(T_left_right);
  const auto expected_right = [&](const Disc& d) {
    const Eigen::Vector3d p_right = T_right_left * d.centre_cam;
    const Eigen::Vector2d c = distortedDiscCentroid(true_right, p_right, d.radius_m);
    max_bias_px = std::max(max_bias_px, (c - projectOrDie(true_right, p_right)).norm());
    return c;
  };
  checkDiscs(frame.right, discs, 603.0, expected_right, 0.1, "distorted right");
  std::printf("distorted disc centroid vs project(centre): at most %.4f px apart\n", max_bias_px);
  // The centroid offset of a 2 cm disc under this mild lens is small: project() of the
  // centre itself is within the same tolerance.
  EXPECT_LT(max_bias_px, 0.05);
}

TEST(SimStereoCamera, SupersamplingAveragesEachPixelOverItsArea) {
  // The distorted left camera of the test above at supersampling 1 (the renderer's 4 MSAA
  // samples per pixel) and 2 (16): the disc centroids against the exact lens
  // (distortedDiscCentroid). A pixel's value is then the mean of 16 coverage samples, not
  // 4, so the edge quantisation that moves a centroid should drop at least 2x (1/sqrt(4) for
  // independent rounding errors; measured 0.022 -> 0.007 px RMS): asserted, the RMS error at
  // 2 is at most 0.6 of that at 1 and below 0.02 px, and the image is the same scene (the
  // mean grey level within 1%).
  const Eigen::Isometry3d T_world_left = testCameraPose();
  std::vector<Disc> discs = discGrid();
  World world = World::fromMjcf(discScene(T_world_left, discs));
  Renderer renderer(world, testOptions());
  const PinholeCamera cam(640, 480, 610.0, 590.0, 322.4, 236.9, mildLens());
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  T_left_right.translation() = Eigen::Vector3d(0.06, 0.0, 0.0);
  const lw::models::StereoRig rig{cam, cam, T_left_right};
  double rms[2] = {0, 0}, mean_grey[2] = {0, 0};
  for (const int ss : {1, 2}) {
    lw::sim::SimStereoCameraOptions options;
    options.supersampling = ss;
    lw::sim::SimStereoCamera camera(world, renderer, {rig, rig, "cam", kIdentity}, options);
    lw::models::StereoFrame frame;
    ASSERT_EQ(camera.grab(frame), lw::models::DeviceStatus::kOk) << camera.lastError();
    char what[64];
    std::snprintf(what, sizeof what, "supersampling %d", ss);
    rms[ss - 1] =
        checkDiscs(
            frame.left, discs, 610.0,
            [&](const Disc& d) { return distortedDiscCentroid(cam, d.centre_cam, d.radius_m); },
            0.1, what)
            .rms();
    double sum = 0;
    for (const std::uint8_t v : frame.left.data) sum += v;
    mean_grey[ss - 1] = sum / frame.left.data.size();
  }
  EXPECT_LE(rms[1], 0.6 * rms[0]);
  EXPECT_LT(rms[1], 0.02);
  EXPECT_NEAR(mean_grey[1], mean_grey[0], 0.01 * mean_grey[0]);
}

TEST(SimStereoCamera, BadSupersamplingIsRefusedWithTheRange) {
  for (const int ss : {0, 5}) {
    lw::sim::SimStereoCameraOptions options;
    options.supersampling = ss;
    EXPECT_EQ(
        options.validate(),
        "SimStereoCameraOptions: supersampling must be 1, 2, 3 or 4, got " + std::to_string(ss));
  }
}

TEST(SimStereoCamera, UndistortionFailuresAreMarkedAndBlack) {
  const Eigen::Isometry3d T_world_left = testCameraPose();
  World world = World::fromMjcf(std::string(kHeader) + "<site name=\"cam\" " + pose(T_world_left) +
                                " size=\"0.001\"/><geom type=\"box\" size=\"5 5 0.01\" " +
                                pose(T_world_left * Eigen::Translation3d(0, 0, 2.0)) +
                                " rgba=\"1 1 1 1\"/></worldbody></mujoco>");
  Renderer renderer(world, testOptions());
  lw::models::Distortion strong_barrel;
  strong_barrel.k1 = -0.5;  // r (1 - 0.5 r^2) folds at r = 0.816, distorted r 0.544
  // A small image (undistortion beyond the fold is slow to give up, and the geometry is
  // the same at any scale): 160 x 120, f = 137.5 px.
  const PinholeCamera lens(160, 120, 137.5, 137.5, 79.5, 59.5, strong_barrel);
  lw::sim::SimStereoCameraSetup setup{lw::models::StereoRig{lens, lens, kIdentity},
                                      lw::models::StereoRig{lens, lens, kIdentity}, "cam",
                                      kIdentity};
  setup.believed_rig.T_left_right.translation().x() = 0.1;
  setup.true_rig.T_left_right.translation().x() = 0.1;
  lw::sim::SimStereoCamera camera(world, renderer, setup);
  // The corners, at distorted radius 100 / 137.5 = 0.73 > 0.544, have no preimage.
  EXPECT_GT(camera.invalidPixelCount(0), 0);
  const lw::models::Image mask = camera.validMask(0);
  ASSERT_EQ(mask.width, 160);
  EXPECT_EQ(mask.data[0], 0);                // corner: invalid
  EXPECT_EQ(mask.data[60 * 160 + 80], 255);  // centre: valid
  lw::models::StereoFrame frame;
  ASSERT_EQ(camera.grab(frame), lw::models::DeviceStatus::kOk) << camera.lastError();
  int invalid_lit = 0, valid_dark = 0;
  for (size_t i = 0; i < mask.data.size(); ++i) {
    const int value = frame.left.data[3 * i];
    if (mask.data[i] == 0 && value != 0) ++invalid_lit;
    if (mask.data[i] == 255 && value == 0) ++valid_dark;
  }
  EXPECT_EQ(invalid_lit, 0);
  std::printf("strong barrel: %d of %d pixels invalid; %d valid pixels dark (edge of the map)\n",
              camera.invalidPixelCount(0), 160 * 120, valid_dark);
}

TEST(Renderer, DepthOfAFrontoParallelPlaneIsZAlongTheAxis) {
  const Eigen::Isometry3d T_world_cam = testCameraPose();
  constexpr double kPlaneZ_m = 2.0;
  // A large box whose near face is the plane z = 2 m of the camera.
  World world = World::fromMjcf(std::string(kHeader) + "<site name=\"cam\" " + pose(T_world_cam) +
                                " size=\"0.001\"/><geom type=\"box\" size=\"5 5 0.05\" " +
                                pose(T_world_cam * Eigen::Translation3d(0, 0, kPlaneZ_m + 0.05)) +
                                " rgba=\"0.5 0.5 0.5 1\"/></worldbody></mujoco>");
  Renderer renderer(world, testOptions());
  const PinholeCamera camera(640, 480, 500.0, 520.0, 330.0, 230.0);  // fx != fy path too
  // Tolerance: the 24-bit depth buffer step dz = z^2 (f - n) / (n f) 2^-24 plus float32
  // rounding of the projection (~2^-23 in d): 4 (2^-24 + 2^-23) z^2 (f - n) / (n f).
  const double dz_per_d = kPlaneZ_m * kPlaneZ_m * (kFar_m - kNear_m) / (kNear_m * kFar_m);
  const double tolerance_m = 4.0 * (std::ldexp(1.0, -24) + std::ldexp(1.0, -23)) * dz_per_d;
  for (const PinholeCamera& cam : {camera, PinholeCamera(640, 480, 500, 500, 319.5, 239.5)}) {
    lw::models::Image rgb;
    lw::models::DepthImage depth;
    ASSERT_EQ(renderer.renderPinhole(world, cam, T_world_cam, rgb, &depth), RenderStatus::kOk);
    ASSERT_EQ(depth.width, 640);
    ASSERT_EQ(depth.height, 480);
    double max_error_m = 0;
    for (float z : depth.depth_m) max_error_m = std::max(max_error_m, std::abs(z - kPlaneZ_m));
    std::printf(
        "plane at %.3f m (fx %.0f fy %.0f): max depth error %.3g m (tolerance %.3g m; "
        "along the ray the corners would read %.3f m)\n",
        kPlaneZ_m, cam.fx(), cam.fy(), max_error_m, tolerance_m,
        kPlaneZ_m * std::hypot(320.0 / cam.fx(), 240.0 / cam.fy(), 1.0));
    EXPECT_LT(max_error_m, tolerance_m);
  }

  // Nothing hit: 0.
  lw::models::Image rgb;
  lw::models::DepthImage depth;
  ASSERT_EQ(renderer.renderPinhole(world, camera,
                                   T_world_cam * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()),
                                   rgb, &depth),
            RenderStatus::kOk);
  for (float z : depth.depth_m) ASSERT_EQ(z, 0.0f);

  // Through SimStereoCamera with distortion (nearest-neighbour registration): still z.
  lw::models::Distortion lens;
  lens.k1 = -0.05;
  lens.k2 = 0.01;
  const PinholeCamera distorted(640, 480, 500.0, 500.0, 319.5, 239.5, lens);
  lw::sim::SimStereoCameraOptions options;
  options.depth = true;
  lw::sim::SimStereoCamera sim(
      world, renderer,
      {lw::models::StereoRig{distorted, distorted, kIdentity},
       lw::models::StereoRig{distorted, distorted, kIdentity}, "cam", kIdentity},
      options);
  lw::models::StereoFrame frame;
  ASSERT_EQ(sim.grab(frame), lw::models::DeviceStatus::kOk) << sim.lastError();
  ASSERT_EQ(frame.depth_left.depth_m.size(), 640u * 480u);
  double max_error_m = 0;
  for (float z : frame.depth_left.depth_m)
    max_error_m = std::max(max_error_m, std::abs(z - kPlaneZ_m));
  EXPECT_LT(max_error_m, tolerance_m);
}

namespace {

/// A grey plane (uniform under ambient light) filling the view, for noise statistics.
std::string greyPlaneScene(const Eigen::Isometry3d& T_world_cam) {
  return std::string(kHeader) + "<site name=\"cam\" " + pose(T_world_cam) +
         " size=\"0.001\"/><geom type=\"box\" size=\"5 5 0.05\" " +
         pose(T_world_cam * Eigen::Translation3d(0, 0, 2.05)) +
         " rgba=\"0.5 0.5 0.5 1\"/><geom type=\"sphere\" size=\"0.1\" " +
         pose(T_world_cam * Eigen::Translation3d(0.1, 0.05, 1.0)) +
         " rgba=\"1 0.3 0.1 1\"/></worldbody></mujoco>";
}

lw::sim::SimStereoCameraSetup plainSetup() {
  lw::models::Distortion lens;
  lens.k1 = -0.05;
  lens.k2 = 0.01;
  // 320 x 240, 60 deg horizontal field of view (the shipped rig at half size).
  const PinholeCamera camera(320, 240, 277.13, 277.13, 159.5, 119.5, lens);
  lw::models::StereoRig rig{camera, camera, kIdentity};
  rig.T_left_right.translation().x() = 0.3;
  return {rig, rig, "cam", kIdentity};
}

}  // namespace

TEST(SimStereoCamera, NoiseIsSeededBitwiseReproducibleAndHasTheStatedSigma) {
  const Eigen::Isometry3d T_world_cam = testCameraPose();
  World world = World::fromMjcf(greyPlaneScene(T_world_cam));
  Renderer renderer(world, testOptions());
  lw::sim::SimStereoCameraOptions noisy;
  noisy.pixel_noise_sigma = 4.0;
  noisy.seed = 42;
  lw::sim::SimStereoCamera a(world, renderer, plainSetup(), noisy);
  lw::sim::SimStereoCamera b(world, renderer, plainSetup(), noisy);
  noisy.seed = 43;
  lw::sim::SimStereoCamera c(world, renderer, plainSetup(), noisy);
  lw::sim::SimStereoCamera clean(world, renderer, plainSetup());

  lw::models::StereoFrame fa, fb, fc, f0;
  for (int grab = 0; grab < 2; ++grab) {
    ASSERT_EQ(a.grab(fa), lw::models::DeviceStatus::kOk);
    ASSERT_EQ(b.grab(fb), lw::models::DeviceStatus::kOk);
    ASSERT_EQ(c.grab(fc), lw::models::DeviceStatus::kOk);
    EXPECT_EQ(fa.left.data, fb.left.data) << "same seed, grab " << grab;
    EXPECT_EQ(fa.right.data, fb.right.data) << "same seed, grab " << grab;
    EXPECT_NE(fa.left.data, fc.left.data) << "different seed, grab " << grab;
  }
  ASSERT_EQ(clean.grab(f0), lw::models::DeviceStatus::kOk);
  // Statistics over the grey plane (value ~128, far from the clamps): noisy = round(clean
  // + n) with integer clean, so the difference is round(n), of variance sigma^2 + 1/12.
  // With N ~ 4e5 samples (both images) the relative standard error of the standard
  // deviation is 1 / sqrt(2 N) ~ 1.1e-3 and that of the mean sigma / sqrt(N) ~ 6e-3 grey
  // levels: test at 1 % and 0.05 grey levels (> 5 standard errors).
  double sum = 0, sum_sq = 0;
  long n = 0;
  for (const auto& [noisy, clean_image] :
       {std::pair{&fa.left, &f0.left}, std::pair{&fa.right, &f0.right}}) {
    for (size_t i = 0; i < clean_image->data.size(); ++i) {
      const int clean_value = clean_image->data[i];
      if (clean_value < 100 || clean_value > 156) continue;  // the plane, not the sphere
      const double diff = double(noisy->data[i]) - clean_value;
      sum += diff;
      sum_sq += diff * diff;
      ++n;
    }
  }
  ASSERT_GT(n, 350000);
  const double mean = sum / n;
  const double sd = std::sqrt(sum_sq / n - mean * mean);
  const double expected_sd = std::sqrt(16.0 + 1.0 / 12.0);
  std::printf("noise sigma 4: %ld samples, mean %.4f, sd %.4f (expected %.4f)\n", n, mean, sd,
              expected_sd);
  EXPECT_NEAR(mean, 0.0, 0.05);
  EXPECT_NEAR(sd, expected_sd, 0.01 * expected_sd);
}

TEST(SimStereoCamera, RenderingIsDeterministicWithoutNoise) {
  const Eigen::Isometry3d T_world_cam = testCameraPose();
  World world = World::fromMjcf(greyPlaneScene(T_world_cam));
  Renderer renderer(world, testOptions());
  lw::sim::SimStereoCamera camera(world, renderer, plainSetup());
  lw::models::StereoFrame first, second;
  ASSERT_EQ(camera.grab(first), lw::models::DeviceStatus::kOk);
  ASSERT_EQ(camera.grab(second), lw::models::DeviceStatus::kOk);
  EXPECT_EQ(first.left.data, second.left.data);
  EXPECT_EQ(first.right.data, second.right.data);
  EXPECT_EQ(first.index, 0);
  EXPECT_EQ(second.index, 1);
  EXPECT_TRUE(first.depth_left.depth_m.empty());  // depth off by default
}

TEST(SimStereoCamera, LatencyOfOneFrameReturnsThePreviousFrame) {
  const Eigen::Isometry3d T_world_cam = testCameraPose();
  // A ball falling through the view on a slide joint (gravity along world -z).
  const std::string mjcf =
      std::string(kHeader) + "<site name=\"cam\" " + pose(T_world_cam) +
      " size=\"0.001\"/><geom type=\"box\" size=\"5 5 0.05\" " +
      pose(T_world_cam * Eigen::Translation3d(0, 0, 2.05)) + " rgba=\"0.5 0.5 0.5 1\"/><body " +
      pose(T_world_cam * Eigen::Translation3d(0, 0, 1.0)) +
      "><joint type=\"slide\" axis=\"0 0 1\"/><geom type=\"sphere\" size=\"0.05\" "
      "rgba=\"1 0.2 0.2 1\" mass=\"1\"/></body></worldbody></mujoco>";
  World world = World::fromMjcf(mjcf);
  Renderer renderer(world, testOptions());
  lw::sim::SimStereoCamera now(world, renderer, plainSetup());
  lw::sim::SimStereoCameraOptions delayed_options;
  delayed_options.latency_frames = 1;
  lw::sim::SimStereoCamera delayed(world, renderer, plainSetup(), delayed_options);

  lw::models::StereoFrame previous, current, late;
  ASSERT_EQ(now.grab(previous), lw::models::DeviceStatus::kOk);
  EXPECT_EQ(delayed.grab(late), lw::models::DeviceStatus::kNoData);  // nothing rendered before
  EXPECT_TRUE(late.left.empty());                                    // outputs unchanged
  for (int k = 1; k <= 3; ++k) {
    world.step(30);  // 30 ms: the ball falls a few pixels
    ASSERT_EQ(now.grab(current), lw::models::DeviceStatus::kOk);
    ASSERT_EQ(delayed.grab(late), lw::models::DeviceStatus::kOk) << delayed.lastError();
    EXPECT_NE(current.left.data, previous.left.data) << "the scene did not change, k = " << k;
    EXPECT_EQ(late.left.data, previous.left.data) << "k = " << k;
    EXPECT_EQ(late.right.data, previous.right.data) << "k = " << k;
    EXPECT_EQ(late.index, k - 1);
    EXPECT_DOUBLE_EQ(late.stamp_s, previous.stamp_s);
    EXPECT_LT(late.stamp_s, current.stamp_s);
    std::swap(previous, current);
  }
}

TEST(Renderer, BufferGrowsWithoutChangingTheImage) {
  // The offscreen buffer starts at 640 x 480 and is remade larger on demand; an image
  // must not depend on the buffer it was drawn in.
  const Eigen::Isometry3d T_world_cam = testCameraPose();
  World world = World::fromMjcf(greyPlaneScene(T_world_cam));
  Renderer renderer(world, testOptions());
  const PinholeCamera small(320, 240, 300.0, 300.0, 160.2, 119.7);
  const PinholeCamera large(1200, 900, 1100.0, 1100.0, 599.5, 449.5);
  lw::models::Image before, big, after;
  ASSERT_EQ(renderer.renderPinhole(world, small, T_world_cam, before), RenderStatus::kOk);
  ASSERT_EQ(renderer.renderPinhole(world, large, T_world_cam, big), RenderStatus::kOk)
      << renderer.lastError();
  ASSERT_EQ(big.width, 1200);
  ASSERT_EQ(renderer.renderPinhole(world, small, T_world_cam, after), RenderStatus::kOk);
  EXPECT_EQ(before.data, after.data);
  // Beyond the options' maximum (2048 x 2048): refused, not drawn.
  EXPECT_EQ(renderer.renderPinhole(world, PinholeCamera(2100, 900, 1100, 1100, 1049.5, 449.5),
                                   T_world_cam, big),
            RenderStatus::kInvalidInput);
  EXPECT_EQ(renderer.maxWidth(), 2048);
}

TEST(Renderer, ViewAndInvalidInput) {
  const Eigen::Isometry3d T_world_cam = testCameraPose();
  World world = World::fromMjcf(greyPlaneScene(T_world_cam));
  Renderer renderer(world, testOptions());
  // Look at the sphere from 1.5 m: its colour at the image centre.
  const Eigen::Vector3d ball = T_world_cam * Eigen::Vector3d(0.1, 0.05, 1.0);
  lw::models::Image rgb;
  ASSERT_EQ(
      renderer.renderView(world, ball + Eigen::Vector3d(-1.0, 0.3, 1.0), ball, 320, 240, 40.0, rgb),
      RenderStatus::kOk)
      << renderer.lastError();
  ASSERT_EQ(rgb.width, 320);
  const size_t centre = (120 * 320 + 160) * 3;
  EXPECT_GT(rgb.data[centre], 200);     // red
  EXPECT_LT(rgb.data[centre + 2], 60);  // little blue
  // The camera of a view has image up along world +z.
  const Eigen::Isometry3d T = Renderer::lookAt(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0));
  EXPECT_TRUE(T.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(T.linear().col(0).isApprox(-Eigen::Vector3d::UnitY()));

  EXPECT_EQ(renderer.renderView(world, ball, ball, 320, 240, 40.0, rgb),
            RenderStatus::kInvalidInput);
  EXPECT_EQ(renderer.renderView(world, ball, ball * 2, 4000, 240, 40.0, rgb),
            RenderStatus::kInvalidInput);
  EXPECT_EQ(renderer.renderView(world, ball, ball * 2, 320, 240, 180.0, rgb),
            RenderStatus::kInvalidInput);
  Eigen::Isometry3d not_rigid = T_world_cam;
  not_rigid.linear() *= 1.1;
  EXPECT_EQ(
      renderer.renderPinhole(world, PinholeCamera(64, 48, 50, 50, 31.5, 23.5), not_rigid, rgb),
      RenderStatus::kInvalidInput);
  World other = World::fromMjcf(greyPlaneScene(T_world_cam));
  EXPECT_EQ(
      renderer.renderPinhole(other, PinholeCamera(64, 48, 50, 50, 31.5, 23.5), T_world_cam, rgb),
      RenderStatus::kInvalidInput);
  EXPECT_NE(renderer.lastError().find("different world"), std::string::npos);
  EXPECT_THROW(lw::sim::SimStereoCamera(
                   world, renderer,
                   {plainSetup().believed_rig, plainSetup().true_rig, "no_such_frame", kIdentity}),
               std::invalid_argument);
}

// A region of interest reads out the region's pixels of the whole image: the window render
// is the same rasterisation of the same pixels (an off-centre frustum over them) and the
// maps over the region are the whole image's, shifted by an integer corner (sim_camera.hpp).
// The only allowed difference is the GL pipeline's float rounding at another frustum,
// which can move an MSAA sample across an edge: at most one of the 4 x 4 samples of a
// pixel (2 x 2 supersampling, 4 MSAA samples each), i.e. 255 / 16 < 16 grey levels on an
// edge pixel, and a mean far below 1. Outside the region the image is 0.
TEST(SimStereoCamera, RegionOfInterestHoldsTheWholeImagesPixels) {
  const Eigen::Isometry3d T_world_left = testCameraPose();
  std::vector<Disc> discs = discGrid();
  World world = World::fromMjcf(discScene(T_world_left, discs));
  Renderer renderer(world, testOptions());
  const lw::models::Distortion lens = mildLens();
  const PinholeCamera cam(640, 480, 610.0, 590.0, 322.4, 236.9, lens);
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  T_left_right.translation() = Eigen::Vector3d(0.06, 0.0, 0.0);
  const lw::models::StereoRig rig{cam, cam, T_left_right};
  lw::sim::SimStereoCamera camera(world, renderer, {rig, rig, "cam", kIdentity});
  lw::models::StereoFrame whole, part;
  ASSERT_EQ(camera.grab(whole), lw::models::DeviceStatus::kOk) << camera.lastError();
  EXPECT_TRUE(whole.region[0].empty());
  const lw::models::PixelRegion left{200, 150, 96, 80}, right{0, 400, 64, 80};
  ASSERT_EQ(camera.setRegionsOfInterest(left, right), lw::models::DeviceStatus::kOk);
  ASSERT_EQ(camera.grab(part), lw::models::DeviceStatus::kOk) << camera.lastError();
  const lw::models::PixelRegion regions[2] = {left, right};
  const lw::models::Image* a[2] = {&whole.left, &whole.right};
  const lw::models::Image* b[2] = {&part.left, &part.right};
  for (int c = 0; c < 2; ++c) {
    const lw::models::PixelRegion& r = regions[c];
    EXPECT_EQ(part.region[c].x, r.x);
    EXPECT_EQ(part.region[c].width, r.width);
    ASSERT_EQ(b[c]->width, 640);
    ASSERT_EQ(b[c]->height, 480);
    int max_diff = 0, outside_nonzero = 0;
    double sum = 0;
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) {
        const bool in = u >= r.x && u < r.x + r.width && v >= r.y && v < r.y + r.height;
        for (int k = 0; k < 3; ++k) {
          const size_t i = (size_t(v) * 640 + u) * 3 + k;
          if (!in) {
            outside_nonzero += b[c]->data[i] != 0;
            continue;
          }
          const int d = std::abs(int(a[c]->data[i]) - int(b[c]->data[i]));
          max_diff = std::max(max_diff, d);
          sum += d;
        }
      }
    }
    EXPECT_EQ(outside_nonzero, 0) << "camera " << c;
    EXPECT_LT(max_diff, 16) << "camera " << c;
    EXPECT_LT(sum / (3.0 * r.width * r.height), 0.05) << "camera " << c;
  }
  // Whole images again.
  ASSERT_EQ(camera.setRegionsOfInterest({}, {}), lw::models::DeviceStatus::kOk);
  lw::models::StereoFrame again;
  ASSERT_EQ(camera.grab(again), lw::models::DeviceStatus::kOk);
  EXPECT_EQ(again.left.data, whole.left.data);
}

TEST(SimStereoCamera, RegionOutsideTheImageIsRefusedNamingIt) {
  const Eigen::Isometry3d T_world_left = testCameraPose();
  std::vector<Disc> discs = discGrid();
  World world = World::fromMjcf(discScene(T_world_left, discs));
  Renderer renderer(world, testOptions());
  const PinholeCamera cam(640, 480, 600, 600, 319.5, 239.5);
  const lw::models::StereoRig rig{cam, cam, kIdentity};
  lw::sim::SimStereoCamera camera(world, renderer, {rig, rig, "cam", kIdentity});
  EXPECT_EQ(camera.setRegionsOfInterest({}, {600, 10, 64, 64}),
            lw::models::DeviceStatus::kInvalidInput);
  EXPECT_EQ(camera.lastError(),
            "SimStereoCamera: the right region of interest 64 x 64 at (600, 10) is not inside "
            "the 640 x 480 image");
}
