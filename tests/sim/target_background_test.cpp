// sim::TargetRenderOptions::background_gray: a uniform gray behind the board, exactly the
// gray asked for (the board's emissive texture unchanged), with and without lens
// distortion, and a close-up that OpenCV's classic detector (histogram equalisation on)
// misses on black but finds on gray.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include <linework/calibration/targets.hpp>
#include <linework/sim/targets.hpp>

namespace lc = linework::calibration;
namespace lm = linework::models;
namespace ls = linework::sim;

namespace {

lm::PinholeCamera lw6Camera(bool distortion) {
  return lm::PinholeCamera(640, 480, 554.2562584220407, 554.2562584220407, 319.5, 239.5,
                           distortion ? lm::Distortion{-0.05, 0.01, 0, 0, 0} : lm::Distortion{});
}

/// The board fronto-parallel, its centre on the optical axis at `depth_m`.
Eigen::Isometry3d frontoParallel(const ls::TargetGeometry& g, double depth_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d centre(0.5 * (g.board.x_min_m + g.board.x_max_m),
                               0.5 * (g.board.y_min_m + g.board.y_max_m), 0);
  T.translation() = Eigen::Vector3d(0, 0, depth_m) - T.linear() * centre;
  return T;
}

int at(const lm::Image& image, int u, int v) { return image.data[v * image.width + u]; }

TEST(TargetBackground, IsTheGrayAskedForAndLeavesTheBoardAsItIs) {
  const ls::ChessboardSpec spec;  // 9 x 6, 40 mm squares, 40 mm margin
  const ls::TargetGeometry g = ls::chessboardGeometry(spec);
  ls::TargetRenderOptions o;
  for (const int background : {30, 110, 200}) {
    o.background_gray = background;
    ls::TargetRenderer renderer(ls::chessboardTexture(spec, 2000.0), o);
    for (const bool distortion : {false, true}) {
      const lm::PinholeCamera camera = lw6Camera(distortion);
      lm::Image image;
      ASSERT_EQ(renderer.render(camera, frontoParallel(g, 1.5), image), ls::RenderStatus::kOk)
          << renderer.lastError();
      // At 1.5 m the 0.48 m board spans ~177 px around the centre: the image corners and
      // edges see the background only (exactly its gray).
      for (const auto& [u, v] : {std::pair{2, 2}, {637, 2}, {2, 477}, {637, 477}, {320, 10}})
        EXPECT_EQ(at(image, u, v), background) << u << "," << v << (distortion ? " distorted" : "");
      // The margin just inside the board's edge is white, as without a background.
      const Eigen::Vector2d margin =
          *camera.project(frontoParallel(g, 1.5) *
                          Eigen::Vector3d(g.pattern.x_min_m - 0.5 * spec.margin_m, 0.1, 0));
      EXPECT_EQ(at(image, static_cast<int>(margin.x()), static_cast<int>(margin.y())), 255);
      // And a black square stays black.
      const Eigen::Vector2d black = *camera.project(
          frontoParallel(g, 1.5) * Eigen::Vector3d(-0.5 * spec.square_m, -0.5 * spec.square_m, 0));
      EXPECT_EQ(at(image, static_cast<int>(std::lround(black.x())),
                   static_cast<int>(std::lround(black.y()))),
                0);
    }
  }
  EXPECT_EQ(o.validate(), "");
  o.background_gray = 256;
  EXPECT_EQ(o.validate(), "TargetRenderOptions: background_gray must be in [0, 255], got 256");
}

TEST(TargetBackground, CloseUpOnGrayIsFound) {
  // A close-up on the gray background is found by the classic detector (on black, with
  // 1 DN of noise, most such views were missed: see TargetRenderOptions).
  const ls::ChessboardSpec spec;
  const ls::TargetGeometry g = ls::chessboardGeometry(spec);
  lc::TargetSpec target = lc::parseTargetSpec("chessboard:9x6:0.04");
  ls::TargetRenderOptions gray;
  gray.background_gray = 110;
  const auto on_gray =
      std::make_unique<ls::TargetRenderer>(ls::chessboardTexture(spec, 2000.0), gray);
  lm::Image image;
  ASSERT_EQ(on_gray->render(lw6Camera(true), frontoParallel(g, 0.8), image), ls::RenderStatus::kOk);
  EXPECT_TRUE(lc::detectTarget(image, target).found);
}

}  // namespace
