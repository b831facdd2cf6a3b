// The view selection rule of `linework capture --target` (apps/src/view_selection.hpp) on
// synthetic detections: a chessboard 9x6 (30 mm squares, 0.24 m x 0.15 m) imaged by an
// ideal pinhole f = 600 px, 640 x 480, board 1 m in front of the camera. Fronto-parallel it
// spans 144 x 90 px, so centred on the image it lies inside the centre 3x3 region
// (u 213..426, v 160..320) and coverage alone cannot keep a second view there.
#include "view_selection.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include <linework/calibration/targets.hpp>

namespace lc = linework::calibration;
using linework::apps::BoardDescriptor;
using linework::apps::describeBoard;
using linework::apps::ViewSelectionOptions;
using linework::apps::ViewSelector;
using linework::apps::ViewVerdict;

namespace {

const lc::TargetSpec kBoard = lc::parseTargetSpec("chessboard:9x6:0.03");
constexpr double kF = 600.0;
constexpr int kWidth = 640, kHeight = 480;

/// The board, its centre at (cu, cv) px (1 m away), turned by yaw about its y axis and
/// pitch about its x axis (radians), projected without noise. found = true.
lc::TargetDetection board(double cu, double cv, double yaw = 0.0, double pitch = 0.0) {
  lc::TargetDetection d;
  d.found = true;
  d.image_width = kWidth;
  d.image_height = kHeight;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d centre(0.12, 0.075, 0.0);  // Middle of the 8 x 5 squares.
  const Eigen::Vector3d t((cu - kWidth / 2.0) / kF, (cv - kHeight / 2.0) / kF, 1.0);
  const auto points = lc::targetPoints(kBoard);
  for (int id = 0; id < static_cast<int>(points.size()); ++id) {
    // Board frame y up, camera frame y down (image v): flip y and z (seen from the front).
    const Eigen::Vector3d p = R * (points[id] - centre);
    const Eigen::Vector3d c(p.x() + t.x(), -p.y() + t.y(), t.z() - p.z());
    d.ids.push_back(id);
    d.pixels.emplace_back(kWidth / 2.0 + kF * c.x() / c.z(), kHeight / 2.0 + kF * c.y() / c.z());
  }
  return d;
}

}  // namespace

TEST(ViewSelection, SameBoardTwiceIsKeptOnce) {
  ViewSelector s(kBoard);
  const auto d = board(320, 240);
  EXPECT_EQ(s.consider(d, d), ViewVerdict::kKeptFirst);
  EXPECT_EQ(s.consider(d, d), ViewVerdict::kRedundant);
  EXPECT_EQ(s.seen(), 2);
  EXPECT_EQ(s.seenBoth(), 2);
  EXPECT_EQ(s.kept(), 1);
  // All 54 corners in the centre region (index 4) of each camera.
  const std::array<int, 9> centre_only = {0, 0, 0, 0, 54, 0, 0, 0, 0};
  EXPECT_EQ(s.regionCounts(0), centre_only);
  EXPECT_EQ(s.regionCounts(1), centre_only);
}

TEST(ViewSelection, BoardInANewRegionIsKeptForCoverage) {
  ViewSelector s(kBoard);
  EXPECT_EQ(s.consider(board(320, 240), board(320, 240)), ViewVerdict::kKeptFirst);
  // Centred at (100, 80): u 28..172, v 35..125, all in the top-left region, which holds
  // 0 < 0.25 * 54 / 9 corners.
  EXPECT_EQ(s.consider(board(100, 80), board(100, 80)), ViewVerdict::kKeptCoverage);
  EXPECT_EQ(s.consider(board(100, 80), board(100, 80)), ViewVerdict::kRedundant);
  // Only the right camera sees the board in a new region (bottom-right): still coverage.
  EXPECT_EQ(s.consider(board(320, 240), board(540, 400)), ViewVerdict::kKeptCoverage);
  EXPECT_EQ(s.kept(), 3);
  EXPECT_EQ(s.seen(), 4);
  EXPECT_EQ(s.regionCounts(0)[0], 54);
  EXPECT_EQ(s.regionCounts(0)[4], 108);
  EXPECT_EQ(s.regionCounts(1)[8], 54);
  EXPECT_EQ(s.keptCorners(0), 162);
}

TEST(ViewSelection, TiltedBoardIsKeptForItsPose) {
  ViewSelector s(kBoard);
  const double yaw = 35.0 * M_PI / 180.0;
  EXPECT_EQ(s.consider(board(320, 240), board(320, 240)), ViewVerdict::kKeptFirst);
  // Same place, turned 35 degrees about the board's y axis: aspect log cos 35 = -0.20
  // (threshold 0.10); the board still lies in the centre region, so not coverage.
  EXPECT_EQ(s.consider(board(320, 240, yaw), board(320, 240, yaw)), ViewVerdict::kKeptPose);
  // Turned the other way: same aspect, opposite sign of tilt_x.
  EXPECT_EQ(s.consider(board(320, 240, -yaw), board(320, 240, -yaw)), ViewVerdict::kKeptPose);
  EXPECT_EQ(s.consider(board(320, 240, -yaw), board(320, 240, -yaw)), ViewVerdict::kRedundant);
  // A 5 degree tilt is within every threshold of the first view.
  const double small = 5.0 * M_PI / 180.0;
  EXPECT_EQ(s.consider(board(320, 240, 0, small), board(320, 240, 0, small)),
            ViewVerdict::kRedundant);
  EXPECT_EQ(s.kept(), 3);
}

TEST(ViewSelection, BoardDescriptorFollowsTheGeometry) {
  const auto points = lc::targetPoints(kBoard);
  const BoardDescriptor flat = describeBoard(board(320, 240), points);
  // Exact for a fronto-parallel board (the projection is affine): centre (0.5, 0.5), scale
  // f / Z = 600 px/m, equal spacings, no tilt. 1e-9: rounding only.
  EXPECT_NEAR(flat.centre_u, 0.5, 1e-9);
  EXPECT_NEAR(flat.centre_v, 0.5, 1e-9);
  EXPECT_NEAR(flat.log_scale, std::log(600.0), 1e-9);
  EXPECT_NEAR(flat.aspect, 0.0, 1e-9);
  EXPECT_NEAR(flat.tilt_x, 0.0, 1e-9);
  EXPECT_NEAR(flat.tilt_y, 0.0, 1e-9);
  const double yaw = 35.0 * M_PI / 180.0;
  const BoardDescriptor left = describeBoard(board(320, 240, yaw), points);
  const BoardDescriptor right = describeBoard(board(320, 240, -yaw), points);
  // Foreshortening: spacing along x times cos 35 to first order; perspective adds terms of
  // order (half width sin 35 / Z)^2 = (0.12 * 0.57)^2 = 0.005, hence 0.01.
  EXPECT_NEAR(left.aspect, std::log(std::cos(yaw)), 0.01);
  // The two halves' scales differ with their depths: half centres 0.075 m either side of
  // the middle, at depths 1 -+ 0.075 sin 35 = 1 -+ 0.043 m, so |tilt_x| is about
  // log(1.043 / 0.957) = 0.09 or more (a homography's local scale falls faster than 1 /
  // depth); the selection threshold is 0.05. Opposite signs for opposite turns (mirror
  // images of each other about the board's y axis), equal up to rounding.
  EXPECT_GT(std::abs(left.tilt_x), 0.05);
  EXPECT_NEAR(left.tilt_x, -right.tilt_x, 1e-9);
  EXPECT_NEAR(left.tilt_y, 0.0, 0.01);
}

TEST(ViewSelection, TargetMissingInOneImageIsNotSeen) {
  ViewSelector s(kBoard);
  lc::TargetDetection missing;
  missing.message = "chessboard not found";
  EXPECT_EQ(s.consider(board(320, 240), missing), ViewVerdict::kNotSeen);
  EXPECT_EQ(s.consider(missing, missing), ViewVerdict::kNotSeen);
  EXPECT_EQ(s.seen(), 2);
  EXPECT_EQ(s.seenLeft(), 1);
  EXPECT_EQ(s.seenRight(), 0);
  EXPECT_EQ(s.kept(), 0);
  EXPECT_EQ(linework::apps::coverageSummary(s),
            "left  camera: 0 corners; per 3x3 region (rows top to bottom): 0 0 0 | 0 0 0 | 0 0 0\n"
            "right camera: 0 corners; per 3x3 region (rows top to bottom): 0 0 0 | 0 0 0 | 0 0 "
            "0\n");
}

TEST(ViewSelection, CoverageSummaryWarnsLikeTheCalibration) {
  ViewSelector s(kBoard);
  s.consider(board(320, 240), board(100, 80));
  EXPECT_EQ(linework::apps::coverageSummary(s),
            "left  camera: 54 corners; per 3x3 region (rows top to bottom): 0 0 0 | 0 54 0 | 0 0 "
            "0\n"
            "right camera: 54 corners; per 3x3 region (rows top to bottom): 54 0 0 | 0 0 0 | 0 0 "
            "0\n"
            "warning: left camera: no or few corners in the top-left (0), top (0), top-right "
            "(0), left (0), right (0), bottom-left (0), bottom (0), bottom-right (0) of the image "
            "(~6 expected per region): add views with the target in those regions\n"
            "warning: right camera: no or few corners in the top (0), top-right (0), left (0), "
            "centre (0), right (0), bottom-left (0), bottom (0), bottom-right (0) of the image "
            "(~6 expected per region): add views with the target in those regions\n");
}

TEST(ViewSelection, BadOptionsAreRefused) {
  ViewSelectionOptions o;
  o.size_ratio_threshold = 1.0;
  try {
    ViewSelector s(kBoard, o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "view selection: size_ratio_threshold must be > 1");
  }
}
