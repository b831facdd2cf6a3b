// Clicked initialisation (vision/clicked_pose.hpp): the .init reader's errors, and the
// pose from picked pixels against the truth that made them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>
#include <linework/vision/clicked_pose.hpp>

#include "support/files.hpp"
#include "support/property.hpp"

namespace lw = linework;
namespace lt = linework::testing;

namespace {

const lw::models::PinholeCamera kCamera(640, 480, 554.26, 554.26, 319.5, 239.5,
                                        lw::models::Distortion{-0.05, 0.01, 0.0, 0.0, 0.0});

std::string initError(const std::string& text) {
  const auto path = (lt::testTempDir() / "m.init").string();
  std::ofstream(path) << text;
  try {
    lw::vision::readInitPoints(path);
  } catch (const lw::models::ParseError& e) {
    const std::string what = e.what();
    return what.substr(what.find("m.init"));
  }
  return "no error";
}

}  // namespace

TEST(InitFile, ReadsViSPsLayoutAndNamesTheLineOfAnError) {
  const auto path = (lt::testTempDir() / "cube.init").string();
  std::ofstream(path) << "# a cube's corners\n4\n0 0 0\n# comment between points\n0.1 0 0  top\n"
                         "0 0.1 0\n0 0 0.1\n";
  const auto p = lw::vision::readInitPoints(path);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[1], Eigen::Vector3d(0.1, 0, 0));
  EXPECT_EQ(p[3], Eigen::Vector3d(0, 0, 0.1));
  EXPECT_EQ(initError("3\n0 0 0\n1 0 0\n0 1 0\n"),
            "m.init:1: point count must be an integer in [4, 100000], got 3");
  EXPECT_EQ(initError("4\n0 0 0\n1 0 0\n0 1 0\n"), "m.init:4: expected 4 points, found 3");
  EXPECT_EQ(initError("4\n0 0 0\n1 0 0\n0 1 x\n0 0 1\n"),
            "m.init:4: point coordinate must be a number, got 'x'");
  EXPECT_EQ(initError("4\n0 0 0\n1 0\n0 1 0\n0 0 1\n"), "m.init:3: missing point coordinate");
  EXPECT_EQ(initError("# nothing\n"), "m.init: empty .init file, expected the point count");
}

// Exact pixels give the truth (PnP then LM on the reprojection error: zero residual at
// the truth; 1e-9 m / rad is the solver's convergence). Pixels with sigma = 0.5 px of
// noise (clicks) give an RMS near sigma sqrt(2) sqrt(1 - 6 / 2n) (the fit takes 6 of the
// 2n degrees of freedom), bounded by twice sigma sqrt(2); and a pose whose depth, the
// worst direction, has sigma ~ Z sigma / (L sqrt(n / 2)) = 1.2 * 0.5 / (92 * 2) = 3.3 mm
// (L = 92 px, the points' spread at 1.2 m): the 25 mm bound is 7.5 of those (3000
// trials: largest 14.8 mm).
TEST(ClickedPose, RecoversThePoseFromPickedPixels) {
  auto rng = lt::rng();
  std::normal_distribution<double> noise(0.0, 0.5);
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0},     {0.2, 0, 0},    {0, 0.2, 0},
                                               {0.2, 0.2, 0}, {0, 0, 0.2},    {0.2, 0, 0.2},
                                               {0, 0.2, 0.2}, {0.1, 0.1, 0.3}};
  for (int t = 0, n = lt::trials(50); t < n; ++t) {
    const Eigen::Isometry3d truth = lw::models::fromRotationVector(
        Eigen::Vector3d(lt::uniform(rng, -0.2, 0.1), lt::uniform(rng, -0.2, 0.1),
                        lt::uniform(rng, 0.8, 1.2)),
        Eigen::Vector3d(lt::uniform(rng, -0.5, 0.5), lt::uniform(rng, -0.5, 0.5),
                        lt::uniform(rng, -0.5, 0.5)));
    std::vector<Eigen::Vector2d> exact, clicked;
    for (const auto& p : points) {
      exact.push_back(*kCamera.project(truth * p));
      clicked.push_back(exact.back() + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    const auto e = lw::vision::poseFromClickedPoints(kCamera, points, exact);
    ASSERT_EQ(e.pose.status, lw::vision::TrackStatus::kOk) << e.message << lt::replay();
    EXPECT_LT((e.pose.T_frame_obj.translation() - truth.translation()).norm(), 1e-9) << t;
    EXPECT_LT(lw::models::rotationDistance(e.pose.T_frame_obj.linear(), truth.linear()), 1e-9);
    const auto c = lw::vision::poseFromClickedPoints(kCamera, points, clicked);
    ASSERT_EQ(c.pose.status, lw::vision::TrackStatus::kOk) << c.message << lt::replay();
    EXPECT_LT(c.pose.residual_px, 2 * 0.5 * std::sqrt(2.0)) << t;
    EXPECT_LT((c.pose.T_frame_obj.translation() - truth.translation()).norm(), 0.025) << t;
  }
}

TEST(ClickedPose, RefusesWhatCannotBeAPoseSayingWhy) {
  const std::vector<Eigen::Vector3d> four = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0, 0, 0.1}};
  const std::vector<Eigen::Vector2d> px = {{300, 200}, {350, 200}, {300, 250}, {320, 230}};
  auto r = lw::vision::poseFromClickedPoints(kCamera, {four.begin(), four.begin() + 3}, px);
  EXPECT_EQ(r.pose.status, lw::vision::TrackStatus::kInvalidInput);
  EXPECT_EQ(r.message, "at least 4 points are needed, got 3");
  r = lw::vision::poseFromClickedPoints(kCamera, four, {px.begin(), px.begin() + 3});
  EXPECT_EQ(r.message, "4 points but 3 pixels: give one pixel per point, in order");
  auto bad = px;
  bad[2].x() = NAN;
  r = lw::vision::poseFromClickedPoints(kCamera, four, bad);
  EXPECT_EQ(r.pose.status, lw::vision::TrackStatus::kInvalidInput);
  EXPECT_EQ(r.message, "point 3 is not finite");
}
