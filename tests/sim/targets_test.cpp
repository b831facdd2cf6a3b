// Calibration targets: the layouts against coordinates worked out by hand (Kalibr's
// AprilGrid formula), textures against their own geometry (exact black area, OpenCV and
// libapriltag finding every corner where pixelOf() puts it), sweeps keeping the target in
// view and covering the image, and rendered targets detected where
// PinholeCamera::project puts the true corners.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include <linework/calibration/targets.hpp>
#include <linework/models/camera.hpp>
#include <linework/models/pose.hpp>
#include <linework/sim/targets.hpp>

namespace lm = linework::models;
namespace ls = linework::sim;
namespace lc = linework::calibration;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// The lw6_boom cameras (models/robots/lw6_boom/stereo.yaml): 640 x 480, 60 deg
/// horizontal field of view, mild barrel distortion.
lm::PinholeCamera lw6Camera(bool distortion = true) {
  return lm::PinholeCamera(640, 480, 554.2562584220407, 554.2562584220407, 319.5, 239.5,
                           distortion ? lm::Distortion{-0.05, 0.01, 0, 0, 0} : lm::Distortion{});
}

/// The calibration module's chessboard detector (the detectors live there; the sim
/// only makes the images) on a sim ChessboardSpec: the corners, or none when not found.
std::vector<Eigen::Vector2d> detectChessboardCorners(const lm::Image& image,
                                                     const ls::ChessboardSpec& spec) {
  lc::TargetSpec target;
  target.kind = lc::TargetKind::kChessboard;
  target.cols = spec.inner_cols;
  target.rows = spec.inner_rows;
  target.size_m = spec.square_m;
  const lc::TargetDetection d = lc::detectTarget(image, target);
  return d.found ? d.pixels : std::vector<Eigen::Vector2d>{};
}

/// For each detected pixel, the distance to the nearest expected pixel; fails unless the
/// pairing is one-to-one (the chessboard's 180 degree symmetry leaves OpenCV's starting
/// corner open, so corners are paired by position, not by order).
std::vector<double> pairedErrors(const std::vector<Eigen::Vector2d>& detected,
                                 const std::vector<Eigen::Vector2d>& expected) {
  std::vector<double> errors;
  std::set<size_t> used;
  for (const auto& d : detected) {
    size_t best = 0;
    double best_d = 1e300;
    for (size_t i = 0; i < expected.size(); ++i) {
      const double e = (d - expected[i]).norm();
      if (e < best_d) {
        best_d = e;
        best = i;
      }
    }
    used.insert(best);
    errors.push_back(best_d);
  }
  EXPECT_EQ(used.size(), detected.size()) << "pairing is not one-to-one";
  return errors;
}

double rms(const std::vector<double>& e) {
  double s = 0;
  for (double v : e) s += v * v;
  return e.empty() ? 0.0 : std::sqrt(s / e.size());
}
double maxOf(const std::vector<double>& e) {
  return e.empty() ? 0.0 : *std::max_element(e.begin(), e.end());
}

// ---------------------------------------------------------------------------
// Layouts.

TEST(Targets, ChessboardLayout) {
  ls::ChessboardSpec spec;  // 9 x 6 inner corners, 40 mm squares, 40 mm margin
  const ls::TargetGeometry g = ls::chessboardGeometry(spec);
  ASSERT_EQ(g.points.size(), 54u);
  EXPECT_EQ(g.points[0].p_target_m, Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(g.points[8].p_target_m, Eigen::Vector3d(0.32, 0, 0));
  EXPECT_EQ(g.points[9].p_target_m, Eigen::Vector3d(0, 0.04, 0));
  EXPECT_EQ(g.points[53].id, 53);
  EXPECT_NEAR(g.points[53].p_target_m.x(), 0.32, 1e-15);
  EXPECT_NEAR(g.points[53].p_target_m.y(), 0.20, 1e-15);
  // Squares from -1 to 9 (x) and -1 to 6 (y) squares; margin 40 mm beyond.
  EXPECT_NEAR(g.pattern.x_min_m, -0.04, 1e-15);
  EXPECT_NEAR(g.pattern.x_max_m, 0.36, 1e-15);
  EXPECT_NEAR(g.pattern.y_max_m, 0.24, 1e-15);
  EXPECT_NEAR(g.board.x_min_m, -0.08, 1e-15);
  EXPECT_NEAR(g.board.y_max_m, 0.28, 1e-15);
  EXPECT_EQ(g.description, "chessboard 9x6 inner corners, 40 mm squares");
  ls::ChessboardSpec bad;
  bad.inner_rows = 1;
  EXPECT_EQ(bad.validate(), "ChessboardSpec: at least 2 x 2 inner corners, got 9 x 1");
  EXPECT_THROW(ls::chessboardGeometry(bad), std::invalid_argument);
}

TEST(Targets, AprilGridLayoutIsKalibrs) {
  // Kalibr's 6 x 6 grid of 88 mm tags with spacing 0.3: gap 26.4 mm, pitch 114.4 mm.
  ls::AprilGridSpec spec;
  const ls::TargetGeometry g = ls::aprilGridGeometry(spec);
  ASSERT_EQ(g.points.size(), 144u);  // 4 corners per tag, a 12 x 12 grid of points
  // Point (gc, gr) = (3, 0): tag 1's bottom-right corner, x = 1 * 0.1144 + 0.088.
  EXPECT_NEAR(g.points[3].p_target_m.x(), 0.2024, 1e-15);
  EXPECT_EQ(g.points[3].p_target_m.y(), 0.0);
  // Point (0, 13)? No: the grid is 12 wide, so id 12 is (0, 1), tag 0's top-left corner.
  EXPECT_NEAR(g.points[12].p_target_m.y(), 0.088, 1e-15);
  EXPECT_EQ(g.points[12].p_target_m.x(), 0.0);
  // The last point is tag 35's top-right: 5 * 0.1144 + 0.088 = 0.66 both ways.
  EXPECT_NEAR(g.points[143].p_target_m.x(), 0.66, 1e-15);
  EXPECT_NEAR(g.points[143].p_target_m.y(), 0.66, 1e-15);
  // The pattern is the tags; the margin 20 mm beyond. Corner squares reach one gap
  // beyond the tags.
  EXPECT_EQ(g.pattern.x_min_m, 0.0);
  EXPECT_NEAR(g.board.x_max_m, 0.66 + 0.02, 1e-15);
  ls::AprilGridSpec squares = spec;
  squares.corner_squares = true;
  const ls::TargetGeometry gs = ls::aprilGridGeometry(squares);
  EXPECT_NEAR(gs.pattern.x_min_m, -0.0264, 1e-15);
  EXPECT_NEAR(gs.board.y_max_m, 0.66 + 0.0264 + 0.02, 1e-15);
  EXPECT_EQ(gs.points.size(), g.points.size());
  const auto tags = ls::aprilGridTags(spec);
  ASSERT_EQ(tags.size(), 36u);
  // Tag 7 is column 1, row 1: its bottom-left corner at (0.1144, 0.1144), and its corners
  // in libapriltag's order are grid points (2, 2), (3, 2), (3, 3), (2, 3).
  EXPECT_EQ(tags[7].id, 7);
  EXPECT_NEAR(tags[7].corners_target_m[0].x(), 0.1144, 1e-15);
  EXPECT_NEAR(tags[7].corners_target_m[0].y(), 0.1144, 1e-15);
  EXPECT_NEAR(tags[7].corners_target_m[2].x(), 0.2024, 1e-15);
  EXPECT_EQ(tags[7].corner_point_ids, (std::array<int, 4>{26, 27, 39, 38}));
  for (const auto& t : tags) {
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(t.corners_target_m[k], g.points[t.corner_point_ids[k]].p_target_m);
    }
  }
  ls::AprilGridSpec bad;
  bad.first_id = 580;
  EXPECT_EQ(bad.validate(), "AprilGridSpec: ids 580..615 are not all tag36h11 codes (0..586)");
}

// ---------------------------------------------------------------------------
// Textures.

TEST(Targets, ChessboardTextureIsExactAndItsCornersAreWherePixelOfSays) {
  ls::ChessboardSpec spec;
  spec.square_m = 0.03;
  spec.margin_m = 0.03;
  // 1013.7 px/m puts the corners at every sub-pixel phase (30.411 px squares).
  const ls::TargetTexture t = ls::chessboardTexture(spec, 1013.7);
  const ls::TargetGeometry g = ls::chessboardGeometry(spec);
  EXPECT_EQ(t.image.width, static_cast<int>(std::ceil(g.board.width_m() * 1013.7)));
  EXPECT_EQ(t.image.height, static_cast<int>(std::ceil(g.board.height_m() * 1013.7)));
  EXPECT_NEAR(t.area.width_m(), t.image.width / 1013.7, 1e-15);
  // Black area by the image: sum of (255 - g) / 255 pixel areas. Each pixel is rounded to
  // 1/255, so the sum is exact to half a level per partly covered pixel.
  double black_px = 0;
  int partial = 0;
  for (std::uint8_t v : t.image.data) {
    black_px += (255.0 - v) / 255.0;
    if (v != 0 && v != 255) ++partial;
  }
  const double black_m2 = black_px / (1013.7 * 1013.7);
  const int black_squares = 35;  // of the 10 x 7, (i + j) even
  EXPECT_NEAR(black_m2, black_squares * 0.03 * 0.03, partial * (0.5 / 255) / (1013.7 * 1013.7));
  // The bottom-left square is black, its neighbours white (pixel centres well inside).
  auto at = [&](double x, double y) {
    const Eigen::Vector2d p = t.pixelOf(Eigen::Vector3d(x, y, 0));
    return t.image.data[std::lround(p.y()) * t.image.width + std::lround(p.x())];
  };
  EXPECT_EQ(at(-0.015, -0.015), 0);
  EXPECT_EQ(at(0.015, -0.015), 255);
  EXPECT_EQ(at(-0.015, 0.015), 255);
  EXPECT_EQ(at(0.015, 0.015), 0);
  EXPECT_EQ(at(-0.045, 0.1), 255);  // margin

  // The corners are where pixelOf() says. cornerSubPix on an unblurred box-filtered
  // edge has a bias that depends on the edge's sub-pixel phase ("pixel locking": its
  // gradients come from differences over a one-pixel transition), so the mapping is
  // checked twice: (1) at 1000 px/m every corner falls on a pixel corner, where the
  // pattern is symmetric and cornerSubPix is exact: error < 1e-3 px; (2) at 1013.7 px/m
  // (every phase) no corner is off by more than the phase bias, measured 0.11 px, bound
  // 0.15 px, and the errors average out (|mean| < 0.02 px): no offset of the mapping.
  for (const double ppm : {1000.0, 1013.7}) {
    const ls::TargetTexture tex = ls::chessboardTexture(spec, ppm);
    const auto found = detectChessboardCorners(tex.image, spec);
    ASSERT_EQ(found.size(), g.points.size());
    std::vector<Eigen::Vector2d> expected;
    for (const auto& p : g.points) expected.push_back(tex.pixelOf(p.p_target_m));
    const auto errors = pairedErrors(found, expected);
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& d : found) {
      Eigen::Vector2d nearest = expected[0];
      for (const auto& e : expected) {
        if ((d - e).norm() < (d - nearest).norm()) nearest = e;
      }
      mean += (d - nearest) / found.size();
    }
    std::printf(
        "chessboard texture at %.1f px/m: corner error rms %.4f px, max %.4f px, mean "
        "(%.4f, %.4f) px\n",
        ppm, rms(errors), maxOf(errors), mean.x(), mean.y());
    EXPECT_LT(maxOf(errors), ppm == 1000.0 ? 1e-3 : 0.15);
    EXPECT_LT(mean.norm(), 0.02);
  }
}

/// Detects the texture's tags and checks ids and corners; with `all`, every tag must be
/// found, else at least 75% (see the corner squares test).
void checkAprilGridTexture(const ls::AprilGridSpec& spec, double ppm, bool all) {
  const ls::TargetTexture t = ls::aprilGridTexture(spec, ppm);
  lc::AprilTagDetectOptions options;
  options.border_bits = spec.border_bits;
  const auto detections = lc::detectAprilTags(t.image, options);
  const auto tags = ls::aprilGridTags(spec);
  if (all) {
    ASSERT_EQ(detections.size(), tags.size());
  } else {
    EXPECT_GE(detections.size() * 4, tags.size() * 3);
  }
  double worst = 0;
  for (const auto& d : detections) {
    ASSERT_GE(d.id, spec.first_id);
    ASSERT_LT(d.id - spec.first_id, static_cast<int>(tags.size()));
    const ls::AprilGridTag& tag = tags[d.id - spec.first_id];
    EXPECT_EQ(d.hamming, 0) << d.id;
    for (int k = 0; k < 4; ++k) {
      const double e = (d.corners_px[k] - t.pixelOf(tag.corners_target_m[k])).norm();
      worst = std::max(worst, e);
      EXPECT_LT(e, 0.5) << "tag " << d.id << " corner " << k;
    }
  }
  std::printf(
      "AprilGrid %dx%d border %d%s, %.2f px/bit: %zu of %zu tags decoded, worst corner "
      "%.3f px\n",
      spec.tag_cols, spec.tag_rows, spec.border_bits,
      spec.corner_squares ? " with corner squares" : "",
      ppm * spec.tag_size_m / (6 + 2 * spec.border_bits), detections.size(), tags.size(), worst);
}

TEST(Targets, AprilGridTextureDecodesEveryIdAtItsCorners) {
  // Every id decodes with libapriltag and every corner is within 0.5 px of pixelOf()
  // (libapriltag's corners are biased by ~0.1 px, see detectAprilTags). Kalibr's 2-bit
  // border at 10 px per bit (aligned) and 8.37 px per bit (edges at every phase); a 1-bit
  // border (libapriltag's own images), ids from 100, a 5 x 3 grid at 7.3 px per bit.
  ls::AprilGridSpec kalibr;
  kalibr.tag_size_m = 0.08;
  kalibr.tag_spacing = 0.25;
  checkAprilGridTexture(kalibr, 1250.0, true);
  checkAprilGridTexture(kalibr, 8.37 * 10 / 0.08, true);
  ls::AprilGridSpec other;
  other.tag_cols = 5;
  other.tag_rows = 3;
  other.tag_size_m = 0.06;
  other.first_id = 100;
  other.border_bits = 1;
  checkAprilGridTexture(other, 7.3 * 8 / 0.06, true);
}

TEST(Targets, AprilGridCornerSquaresAreKalibrsAndLibapriltagDecodesMostTags) {
  ls::AprilGridSpec kalibr;
  kalibr.tag_size_m = 0.08;
  kalibr.tag_spacing = 0.25;
  kalibr.corner_squares = true;
  const ls::TargetTexture t = ls::aprilGridTexture(kalibr, 1250.0);  // 25 px gaps
  auto at = [&](double x, double y) {
    const Eigen::Vector2d p = t.pixelOf(Eigen::Vector3d(x, y, 0));
    return t.image.data[std::lround(p.y()) * t.image.width + std::lround(p.x())];
  };
  // Squares of side g = 20 mm at the crossings of the gaps, e.g. centred at (-10, -10)
  // mm and (90, 90) mm; the gaps beside them are white.
  EXPECT_EQ(at(-0.01, -0.01), 0);
  EXPECT_EQ(at(0.09, 0.09), 0);
  EXPECT_EQ(at(0.09, 0.04), 255);
  EXPECT_EQ(at(0.04, -0.01), 255);
  EXPECT_EQ(at(-0.025, 0.2), 255);  // margin beyond the squares
  // libapriltag does not support the squares (they break the white ring it segments,
  // AprilRobotics/apriltag issue 141): it drops some tags, but what it decodes is right.
  checkAprilGridTexture(kalibr, 1250.0, false);
}

// ---------------------------------------------------------------------------
// Sweeps.

TEST(Targets, SweepKeepsTheTargetInViewAndCoversTheImage) {
  const lm::PinholeCamera camera = lw6Camera();
  ls::AprilGridSpec grid;
  grid.tag_size_m = 0.04;  // a 0.3 m board
  const ls::TargetGeometry target = ls::aprilGridGeometry(grid);
  ls::SweepOptions options;
  options.count = 45;
  options.seed = 11;
  const ls::SweepSummary sweep = ls::generateSweep(target, camera, options);
  std::printf("%s\n", sweep.message.c_str());
  ASSERT_TRUE(sweep.complete) << sweep.message;
  ASSERT_EQ(sweep.poses.size(), 45u);
  std::vector<int> per_region(9, 0);
  double max_tilt = 0;
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const auto& pose : sweep.poses) {
    ++per_region[pose.region];
    // Independent of targetInView: every corner projects inside the image, the board's
    // centre projects into its region, and the tilt is the angle between the board's
    // normal and the reversed optical axis.
    for (const auto& p : target.points) {
      const auto px = camera.project(pose.T_cam_target * p.p_target_m);
      ASSERT_TRUE(px.has_value());
      EXPECT_TRUE(camera.inImage(*px));
      lo = lo.cwiseMin(*px);
      hi = hi.cwiseMax(*px);
    }
    const Eigen::Vector3d centre(0.5 * (target.board.x_min_m + target.board.x_max_m),
                                 0.5 * (target.board.y_min_m + target.board.y_max_m), 0);
    const auto c = camera.project(pose.T_cam_target * centre);
    ASSERT_TRUE(c.has_value());
    const int col = static_cast<int>((c->x() + 0.5) / (640.0 / 3));
    const int row = static_cast<int>((c->y() + 0.5) / (480.0 / 3));
    EXPECT_EQ(row * 3 + col, pose.region);
    const Eigen::Vector3d normal_cam = pose.T_cam_target.linear() * Eigen::Vector3d::UnitZ();
    const double tilt = std::acos(std::clamp(-normal_cam.z(), -1.0, 1.0)) / kDeg;
    EXPECT_NEAR(tilt, pose.tilt_deg, 1e-9);
    EXPECT_LE(tilt, 45.0 + 1e-9);
    max_tilt = std::max(max_tilt, tilt);
    EXPECT_TRUE(ls::targetInView(target, camera, pose.T_cam_target));
  }
  for (int r = 0; r < 9; ++r) EXPECT_EQ(per_region[r], 5) << "region " << r;
  EXPECT_GT(max_tilt, 30.0);
  // The corners reach within 10% of every image border over the sweep.
  EXPECT_LT(lo.x(), 64);
  EXPECT_LT(lo.y(), 48);
  EXPECT_GT(hi.x(), 576);
  EXPECT_GT(hi.y(), 432);
  // A seed gives the same sweep.
  const ls::SweepSummary again = ls::generateSweep(target, camera, options);
  ASSERT_EQ(again.poses.size(), sweep.poses.size());
  for (size_t i = 0; i < sweep.poses.size(); ++i) {
    EXPECT_EQ(again.poses[i].T_cam_target.matrix(), sweep.poses[i].T_cam_target.matrix());
  }
}

TEST(Targets, TargetInViewRejectsWhatACameraCannotSee) {
  const lm::PinholeCamera camera = lw6Camera(false);
  const ls::TargetGeometry target = ls::chessboardGeometry({});
  // Fronto-parallel, 1 m away, centred: in view.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d centre(0.14, 0.10, 0);
  T.translation() = Eigen::Vector3d(0, 0, 1.0) - T.linear() * centre;
  EXPECT_TRUE(ls::targetInView(target, camera, T));
  // Seen from behind (turned 180 deg about y): not in view.
  Eigen::Isometry3d back = T;
  back.linear() = T.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  back.translation() = Eigen::Vector3d(0, 0, 1.0) - back.linear() * centre;
  EXPECT_FALSE(ls::targetInView(target, camera, back));
  // Too close (the 0.52 m board fills more than the 60 deg field at 0.3 m) or half out.
  Eigen::Isometry3d close = T;
  close.translation() = Eigen::Vector3d(0, 0, 0.3) - T.linear() * centre;
  EXPECT_FALSE(ls::targetInView(target, camera, close));
  Eigen::Isometry3d aside = T;
  aside.translation() = Eigen::Vector3d(0.5, 0, 1.0) - T.linear() * centre;
  EXPECT_FALSE(ls::targetInView(target, camera, aside));
}

// ---------------------------------------------------------------------------
// Rendering through the simulator.

TEST(Targets, RenderedChessboardCornersAreWhereTheCameraProjectsThem) {
  // Bound: the render is exact in geometry (the renderer's frustum is exact to float32,
  // < 1e-4 px); what moves a detected corner is sampling: the texture is resampled by
  // the GPU (bilinear with mipmaps: a symmetric blur, which leaves a saddle point where
  // it is up to the perspective asymmetry of the blur footprint), 4x multisampling
  // quantises edge coverage to quarter pixels, the distortion remap interpolates
  // bilinearly at 1/32 px positions (<= 0.016 px), and 8-bit rounding. cornerSubPix
  // averages the gradients of ~100 pixels, so these sub-pixel errors mostly cancel: we
  // expect ~0.05 px rms and accept 0.1 px rms and 0.2 px for the worst corner.
  ls::ChessboardSpec spec;  // 9 x 6, 40 mm
  const ls::TargetGeometry g = ls::chessboardGeometry(spec);
  const ls::TargetTexture texture = ls::chessboardTexture(spec, 4000.0);  // 0.25 mm texels
  const auto renderer = std::make_unique<ls::TargetRenderer>(texture);
  for (const bool distortion : {false, true}) {
    const lm::PinholeCamera camera = lw6Camera(distortion);
    ls::SweepOptions options;
    options.count = 6;
    options.grid_cols = 3;
    options.grid_rows = 2;
    options.max_tilt_deg = 40;
    options.border_px = 10;
    // Near enough that the squares are >= ~15 px: OpenCV's detector needs them large.
    options.min_distance_m = 0.6;
    options.max_distance_m = 1.2;
    options.seed = 5;
    const ls::SweepSummary sweep = ls::generateSweep(g, camera, options);
    ASSERT_TRUE(sweep.complete) << sweep.message;
    std::vector<double> all;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& pose : sweep.poses) {
      lm::Image image;
      const auto t0 = std::chrono::steady_clock::now();
      ASSERT_EQ(renderer->render(camera, pose.T_cam_target, image), ls::RenderStatus::kOk)
          << renderer->lastError();
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      ASSERT_EQ(image.width, 640);
      ASSERT_EQ(image.channels, 1);
      const auto found = detectChessboardCorners(image, spec);
      ASSERT_EQ(found.size(), g.points.size()) << "tilt " << pose.tilt_deg;
      std::vector<Eigen::Vector2d> expected;
      for (const auto& p : g.points)
        expected.push_back(*camera.project(pose.T_cam_target * p.p_target_m));
      const auto errors = pairedErrors(found, expected);
      all.insert(all.end(), errors.begin(), errors.end());
      for (const auto& d : found) {  // signed error to the nearest true corner
        Eigen::Vector2d nearest = expected[0];
        for (const auto& e : expected) {
          if ((d - e).norm() < (d - nearest).norm()) nearest = e;
        }
        mean += d - nearest;
      }
      std::printf(
          "  %s pose region %d, tilt %4.1f deg, %.2f m: rms %.3f px, max %.3f px (%.0f ms)\n",
          distortion ? "distorted" : "ideal    ", pose.region, pose.tilt_deg, pose.distance_m,
          rms(errors), maxOf(errors), ms);
    }
    mean /= static_cast<double>(all.size());
    std::printf(
        "rendered chessboard (%s): %zu corners, rms %.3f px, max %.3f px, mean (%.3f, "
        "%.3f) px\n",
        distortion ? "with distortion" : "ideal", all.size(), rms(all), maxOf(all), mean.x(),
        mean.y());
    EXPECT_LT(rms(all), 0.1);
    EXPECT_LT(maxOf(all), 0.2);
    // No offset (a half-texel or half-pixel slip of the render would show here: 0.5 px
    // of the image or 0.125 mm of the texture, ~0.07 px at 1 m).
    EXPECT_LT(mean.norm(), 0.03);
  }
}

TEST(Targets, RenderedAprilGridDecodes) {
  // Every id decoding with its corners in libapriltag's order at the projected true
  // corners also shows that the texture is mapped upright and not mirrored. libapriltag's
  // corners come from its edge refinement (a line fit to the thresholded
  // quad's edges), not from a sub-pixel saddle: on renders they are known to be biased
  // by a few tenths of a pixel, so the bound here is 1 px; ids must all decode.
  ls::AprilGridSpec spec;
  spec.tag_size_m = 0.04;
  const auto tags = ls::aprilGridTags(spec);
  const auto renderer = std::make_unique<ls::TargetRenderer>(ls::aprilGridTexture(spec, 4000.0));
  const lm::PinholeCamera camera = lw6Camera();
  ls::SweepOptions options;
  options.count = 4;
  options.grid_cols = 2;
  options.grid_rows = 2;
  options.max_tilt_deg = 35;
  options.max_distance_m = 0.9;
  options.min_distance_m = 0.5;
  options.seed = 3;
  const ls::SweepSummary sweep = ls::generateSweep(ls::aprilGridGeometry(spec), camera, options);
  ASSERT_TRUE(sweep.complete) << sweep.message;
  for (const auto& pose : sweep.poses) {
    lm::Image image;
    ASSERT_EQ(renderer->render(camera, pose.T_cam_target, image), ls::RenderStatus::kOk)
        << renderer->lastError();
    const auto detections = lc::detectAprilTags(image);
    ASSERT_EQ(detections.size(), tags.size()) << "tilt " << pose.tilt_deg;
    double worst = 0;
    for (size_t i = 0; i < tags.size(); ++i) {
      EXPECT_EQ(detections[i].id, tags[i].id);
      for (int k = 0; k < 4; ++k) {
        const auto px = camera.project(pose.T_cam_target * tags[i].corners_target_m[k]);
        worst = std::max(worst, (detections[i].corners_px[k] - *px).norm());
      }
    }
    std::printf("  AprilGrid pose tilt %4.1f deg, %.2f m: 36 ids, worst corner %.3f px\n",
                pose.tilt_deg, pose.distance_m, worst);
    EXPECT_LT(worst, 1.0);
  }
}

}  // namespace
