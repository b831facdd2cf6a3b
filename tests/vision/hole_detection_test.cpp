// Hole rim detection (vision/include/linework/vision/hole_detection.hpp): projectCircle on
// exact geometry, the ellipse fit on synthetic rims, and detectHole on rendered stereo
// images of the default scene (tests/vision/find_sim.hpp). Seeded: LINEWORK_SEED,
// LINEWORK_TRIALS.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <linework/vision/hole_detection.hpp>

#include "support/property.hpp"
#include "vision/find_sim.hpp"

namespace lv = linework::vision;
namespace lm = linework::models;
namespace lt = linework::testing;
using ::testing::HasSubstr;

namespace {

lv::CircleProjection project(const lm::PinholeCamera& cam, const Eigen::Isometry3d& T_cam_world,
                             const Eigen::Isometry3d& T_world_hole, double radius) {
  return lv::projectCircle(cam, T_cam_world * T_world_hole.translation(),
                           T_cam_world.linear() * T_world_hole.linear().col(2), radius);
}

// A grey image with a disc-like ellipse of `inside` on `face`, anti-aliased by 8x8
// supersampling.
lm::Image syntheticHole(const lv::Ellipse& e, int w, int h, double face, double inside) {
  lm::Image img;
  img.width = w;
  img.height = h;
  img.channels = 1;
  img.data.resize(w * h);
  const Eigen::Matrix3d C = e.conic();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      int in = 0;
      for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j) {
          const Eigen::Vector3d x(u - 0.5 + (i + 0.5) / 8, v - 0.5 + (j + 0.5) / 8, 1);
          in += x.dot(C * x) < 0;
        }
      img.data[v * w + u] =
          static_cast<std::uint8_t>(std::lround(face + (inside - face) * in / 64.0));
    }
  return img;
}

}  // namespace

TEST(ProjectCircle, FrontalCircleIsACentredCircle) {
  // A circle facing an undistorted camera on its axis projects to a circle of radius f r / z
  // centred on the principal point: exact, no bias.
  const lm::PinholeCamera cam(640, 480, 500, 500, 319.5, 239.5);
  const auto p = lv::projectCircle(cam, {0, 0, 1.0}, {0, 0, 1}, 0.01);
  ASSERT_TRUE(p.ok);
  EXPECT_NEAR(p.ellipse.centre_px.x(), 319.5, 1e-9);
  EXPECT_NEAR(p.ellipse.centre_px.y(), 239.5, 1e-9);
  EXPECT_NEAR(p.ellipse.semi_major_px, 5.0, 1e-9);
  EXPECT_NEAR(p.ellipse.semi_minor_px, 5.0, 1e-9);
}

TEST(ProjectCircle, TiltedCircleCentreBiasIsSmallAndOfTheExpectedOrder) {
  // Tilted by 40 deg off axis at 1 m: the ellipse centre differs from the projected centre
  // by O(f r^2 sin cos / z^2) = 500 * 1e-4 * 0.49 ~ 0.025 px for r = 10 mm.
  const lm::PinholeCamera cam(640, 480, 500, 500, 319.5, 239.5);
  const Eigen::Vector3d n =
      Eigen::AngleAxisd(40 * M_PI / 180, Eigen::Vector3d::UnitY()) * Eigen::Vector3d(0, 0, -1);
  const auto p = lv::projectCircle(cam, {0.2, 0.0, 1.0}, n, 0.01);
  ASSERT_TRUE(p.ok);
  const double bias = (p.ellipse.centre_px - p.centre_px).norm();
  EXPECT_GT(bias, 0.003);
  EXPECT_LT(bias, 0.1);
}

TEST(HoleDetection, SyntheticEllipseIsFoundToSubPixel) {
  // A uniform dark ellipse (a = 6, b = 4 px) on a face, 8x8 supersampled: the only error is
  // 8-bit rounding (0.5 DN on a 60 DN step ~ 0.01 px per edge point) and the blur's
  // shrinking of a curved contour (~sigma^2 / 2R ~ 0.1 px on the axes, symmetric, so not on
  // the centre). Measured: centre 0.05 px off, axes 0.05-0.13 px short; bounds 0.1 px
  // centre, 0.2 px axes.
  lv::Ellipse truth;
  truth.centre_px = {40.3, 35.7};
  truth.semi_major_px = 6;
  truth.semi_minor_px = 4;
  truth.angle_rad = 0.4;
  const lm::Image img = syntheticHole(truth, 80, 70, 120, 60);
  lv::Ellipse prior = truth;
  prior.centre_px += Eigen::Vector2d(2.5, -1.5);
  prior.semi_major_px *= 1.05;
  prior.semi_minor_px *= 1.05;
  const auto d = lv::detectHole(img, prior);
  ASSERT_TRUE(d.ok()) << d.reason;
  std::printf("synthetic: centre error %.4f px, a %.3f, b %.3f\n",
              (d.ellipse.centre_px - truth.centre_px).norm(), d.ellipse.semi_major_px,
              d.ellipse.semi_minor_px);
  EXPECT_LT((d.ellipse.centre_px - truth.centre_px).norm(), 0.1);
  EXPECT_NEAR(d.ellipse.semi_major_px, 6, 0.2);
  EXPECT_NEAR(d.ellipse.semi_minor_px, 4, 0.2);
  EXPECT_GT(d.inliers, 30);
}

TEST(HoleDetection, BlankImageIsNotFoundWithAReason) {
  lm::Image img;
  img.width = 80;
  img.height = 70;
  img.channels = 1;
  img.data.assign(80 * 70, 100);
  lv::Ellipse prior;
  prior.centre_px = {40, 35};
  prior.semi_major_px = 5;
  prior.semi_minor_px = 4;
  const auto d = lv::detectHole(img, prior);
  EXPECT_EQ(d.status, lv::HoleDetectionStatus::kNotFound);
  EXPECT_EQ(d.reason,
            "no rim contrast near the predicted hole at (40.0, 35.0): the region is uniform");
  lv::HoleDetectionOptions edges;
  edges.method = lv::HoleDetectionMethod::kEdges;
  const auto e = lv::detectHole(img, prior, edges);
  EXPECT_EQ(e.status, lv::HoleDetectionStatus::kNotFound);
  EXPECT_THAT(e.reason, HasSubstr("rim edge points"));
}

TEST(HoleDetection, EdgeMethodFindsTheSyntheticEllipse) {
  // The older edge-point method (HoleDetectionMethod::kEdges) on the same synthetic rim:
  // 8-bit rounding and the blur's shrinking of the contour only (see above), 0.1 px.
  lv::Ellipse truth;
  truth.centre_px = {40.3, 35.7};
  truth.semi_major_px = 6;
  truth.semi_minor_px = 4;
  truth.angle_rad = 0.4;
  const lm::Image img = syntheticHole(truth, 80, 70, 120, 60);
  lv::HoleDetectionOptions edges;
  edges.method = lv::HoleDetectionMethod::kEdges;
  const auto d = lv::detectHole(img, truth, edges);
  ASSERT_TRUE(d.ok()) << d.reason;
  EXPECT_LT((d.ellipse.centre_px - truth.centre_px).norm(), 0.1);
}

TEST(HoleDetection, BadInputIsRefused) {
  lm::Image img;
  lv::Ellipse prior;
  prior.centre_px = {40, 35};
  prior.semi_major_px = 5;
  prior.semi_minor_px = 4;
  EXPECT_EQ(lv::detectHole(img, prior).status, lv::HoleDetectionStatus::kInvalidInput);
  img.width = 80;
  img.height = 70;
  img.channels = 1;
  img.data.assign(80 * 70, 100);
  prior.centre_px = {500, 35};
  const auto outside = lv::detectHole(img, prior);
  EXPECT_EQ(outside.status, lv::HoleDetectionStatus::kInvalidInput);
  EXPECT_THAT(outside.reason, HasSubstr("outside the 80x70 image"));
  lv::HoleDetectionOptions bad;
  bad.edge_samples = 2;
  std::string why;
  EXPECT_FALSE(bad.isValid(&why));
  EXPECT_THAT(why, HasSubstr("edge_samples"));
}

TEST(HoleDetection, RenderedHoleCentreAtOneMetre) {
  // The rendered default scene from seeded viewpoints about 1 m from the hole, image noise
  // 2 grey levels. The rim is 9-11 px across; what the bore model does not follow moves the
  // fitted centre by about 0.1 px per coordinate (rim model with the bore interior; here
  // without Find's shading direction, so along the prior's minor axis: measured 0.19 px RMS
  // in 2-D over these 10 images, 0.16 px with the former quadratic interior; the older edge
  // method gave 0.5-0.7 px). Asserted: at least 75% of the images
  // give a detection, the RMS error is below 0.4 px (2.5x the measured, well below the
  // edge method's), and no accepted centre is more than 1 px off (a wrong rim is at least
  // a semi-axis, 5 px, away).
  lt::FindSim sim;
  auto rng = lt::rng();
  const Eigen::Isometry3d T_true_hole = sim.trueHole();
  const Eigen::Isometry3d T_db_hole = sim.nominal.worldPose(lt::FindSim::kFeature);
  const int n = lt::trials(5);
  int found = 0;
  double sum_sq = 0;
  for (int trial = 0; trial < n; ++trial) {
    const Eigen::Isometry3d T_world_left = sim.randomViewpoint(rng);
    const auto frame = sim.grab(T_world_left, 2.0, 100 + trial);
    for (int cam = 0; cam < 2; ++cam) {
      const lm::PinholeCamera& camera = cam == 0 ? sim.rig.left : sim.rig.right;
      const Eigen::Isometry3d T_cam_world =
          (cam == 0 ? T_world_left : T_world_left * sim.rig.T_left_right).inverse();
      const auto truth = project(camera, T_cam_world, T_true_hole, 0.009);
      const auto prior = project(camera, T_cam_world, T_db_hole, 0.009);
      ASSERT_TRUE(truth.ok && prior.ok);
      const auto d = lv::detectHole(cam == 0 ? frame.left : frame.right, prior.ellipse);
      if (!d.ok()) {
        EXPECT_EQ(d.status, lv::HoleDetectionStatus::kNotFound);
        EXPECT_FALSE(d.reason.empty());
        continue;
      }
      ++found;
      const double err = (d.ellipse.centre_px - truth.ellipse.centre_px).norm();
      sum_sq += err * err;
      EXPECT_LT(err, 1.0) << "trial " << trial << " camera " << cam << lt::replay();
    }
  }
  EXPECT_GE(found, 0.75 * 2 * n) << lt::replay();
  EXPECT_LT(std::sqrt(sum_sq / std::max(1, found)), 0.4) << lt::replay();
  std::printf("found %d of %d, RMS centre error %.3f px\n", found, 2 * n,
              std::sqrt(sum_sq / std::max(1, found)));
}
