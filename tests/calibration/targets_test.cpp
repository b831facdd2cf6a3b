// Calibration targets: spec parsing and its errors, point layouts, and detection on the
// simulator's exact textures and renders, where the truth is known: every corner must get
// the id whose target point it is (also for a board turned upside down), at the position
// pixelOf() gives; AprilGrid corners likewise; the detection cache.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/aruco/charuco.hpp>
#include <string>

#include <linework/calibration/targets.hpp>
#include <linework/sim/targets.hpp>

#include "support/files.hpp"

namespace lc = linework::calibration;
namespace lm = linework::models;
namespace ls = linework::sim;
using ::testing::HasSubstr;

namespace {

std::string parseError(const std::string& text) {
  try {
    lc::parseTargetSpec(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(TargetSpec, ParsesTheCommandLineForms) {
  const auto c = lc::parseTargetSpec("chessboard:9x6:0.030");
  EXPECT_EQ(c.kind, lc::TargetKind::kChessboard);
  EXPECT_EQ(c.cols, 9);
  EXPECT_EQ(c.rows, 6);
  EXPECT_DOUBLE_EQ(c.size_m, 0.03);
  EXPECT_EQ(c.toString(), "chessboard:9x6:0.03");
  EXPECT_EQ(lc::parseTargetSpec(c.toString()).toString(), c.toString());
  const auto a = lc::parseTargetSpec("aprilgrid:6x5:0.04:0.3");
  EXPECT_EQ(a.kind, lc::TargetKind::kAprilGrid);
  EXPECT_EQ(a.cols, 6);
  EXPECT_EQ(a.rows, 5);
  EXPECT_DOUBLE_EQ(a.spacing, 0.3);
  const auto h = lc::parseTargetSpec("charuco:5x7:0.04:0.03:DICT_5X5_100");
  EXPECT_EQ(h.kind, lc::TargetKind::kCharuco);
  EXPECT_EQ(h.charuco_dictionary, "DICT_5X5_100");
  EXPECT_EQ(lc::targetPoints(h).size(), 4u * 6u);  // inner corners of 5 x 7 squares
}

TEST(TargetSpec, ErrorsSayWhatIsWrong) {
  EXPECT_THAT(parseError("chessboard:9x6"), HasSubstr("expected chessboard:COLSxROWS:SQUARE_M"));
  EXPECT_THAT(parseError("chessbord:9x6:0.03"), HasSubstr("unknown kind 'chessbord'"));
  EXPECT_THAT(parseError("chessboard:9by6:0.03"), HasSubstr("size '9by6' must be COLSxROWS"));
  EXPECT_THAT(parseError("chessboard:9xa:0.03"), HasSubstr("rows 'a' is not an integer"));
  EXPECT_THAT(parseError("chessboard:9x6:abc"), HasSubstr("square size 'abc' is not a number"));
  EXPECT_THAT(parseError("chessboard:9x6:30"), HasSubstr("sizes are in metres"));
  EXPECT_THAT(parseError("chessboard:1x6:0.03"), HasSubstr("at least 2x2 inner corners"));
  EXPECT_THAT(parseError("chessboard:9x6:-0.03"), HasSubstr("square size must be > 0"));
  EXPECT_THAT(parseError("aprilgrid:6x6:0.04"),
              HasSubstr("expected aprilgrid:COLSxROWS:TAG_M:SPACING"));
  EXPECT_THAT(parseError("aprilgrid:6x6:0.04:1.5"),
              HasSubstr("spacing (gap / tag size) must be in (0, 1]"));
  EXPECT_THAT(parseError("aprilgrid:30x30:0.04:0.3"), HasSubstr("not all tag36h11 codes"));
  EXPECT_THAT(parseError("charuco:5x7:0.04:0.05"),
              HasSubstr("marker size must be > 0 and smaller"));
  EXPECT_THAT(parseError("charuco:5x7:0.04:0.03:DICT_9X9"),
              HasSubstr("unknown dictionary 'DICT_9X9'"));
}

TEST(TargetPoints, MatchTheSimulatorsGeometry) {
  // Both modules document the same frames and ids; the calibration module must not depend
  // on sim, so the layouts are computed twice and compared here.
  ls::ChessboardSpec cs;
  cs.inner_cols = 7;
  cs.inner_rows = 4;
  cs.square_m = 0.025;
  const auto sim_c = ls::chessboardGeometry(cs);
  const auto cal_c = lc::targetPoints(lc::parseTargetSpec("chessboard:7x4:0.025"));
  ASSERT_EQ(cal_c.size(), sim_c.points.size());
  for (size_t i = 0; i < cal_c.size(); ++i)
    EXPECT_LT((cal_c[i] - sim_c.points[i].p_target_m).norm(), 1e-12);
  ls::AprilGridSpec as;
  as.tag_cols = 4;
  as.tag_rows = 3;
  as.tag_size_m = 0.05;
  as.tag_spacing = 0.25;
  const auto sim_a = ls::aprilGridGeometry(as);
  const auto cal_a = lc::targetPoints(lc::parseTargetSpec("aprilgrid:4x3:0.05:0.25"));
  ASSERT_EQ(cal_a.size(), sim_a.points.size());
  for (size_t i = 0; i < cal_a.size(); ++i)
    EXPECT_LT((cal_a[i] - sim_a.points[i].p_target_m).norm(), 1e-12);
}

/// Turns an image by 180 degrees (a board seen upside down).
lm::Image turned(const lm::Image& in) {
  lm::Image out = in;
  std::reverse(out.data.begin(), out.data.end());
  return out;
}

TEST(ChessboardDetection, IdsFollowTheBoardNotTheImage) {
  // 9 x 6 (9 + 6 odd: not colour-symmetric). Upright and turned by 180 degrees, every
  // corner must carry the id of its target point: its pixel must be pixelOf(point) (or,
  // turned, the point reflected through the image centre). cornerSubPix at 1000 px/m puts
  // corners on pixel corners, exact to < 1e-3 px (see sim's targets test).
  ls::ChessboardSpec spec;
  const ls::TargetGeometry g = ls::chessboardGeometry(spec);
  const ls::TargetTexture tex = ls::chessboardTexture(spec, 1000.0);
  const auto target = lc::parseTargetSpec("chessboard:9x6:0.04");
  for (const bool turn : {false, true}) {
    const lm::Image image = turn ? turned(tex.image) : tex.image;
    const lc::TargetDetection d = lc::detectTarget(image, target);
    ASSERT_TRUE(d.found) << d.message;
    ASSERT_EQ(d.ids.size(), g.points.size());
    // Squares are 40 px: the window is sized to them, not fixed.
    EXPECT_EQ(d.subpix_half_window_px, 15);
    for (size_t k = 0; k < d.ids.size(); ++k) {
      Eigen::Vector2d expected = tex.pixelOf(g.points[d.ids[k]].p_target_m);
      if (turn) expected = Eigen::Vector2d(image.width - 1, image.height - 1) - expected;
      EXPECT_LT((d.pixels[k] - expected).norm(), 1e-3)
          << "id " << d.ids[k] << (turn ? " turned" : "");
    }
  }
}

TEST(CircleGrid, SpecPointsAndErrors) {
  const auto c = lc::parseTargetSpec("circles:7x6:0.03:0.015");
  EXPECT_EQ(c.kind, lc::TargetKind::kCircleGrid);
  EXPECT_FALSE(c.asymmetric);
  EXPECT_EQ(c.toString(), "circles:7x6:0.03:0.015");
  EXPECT_EQ(c.describe(), "symmetric circle grid 7x6, 30 mm spacing, 15 mm circles");
  const auto a = lc::parseTargetSpec("circles:4x11:0.02:0.015:asymmetric");
  EXPECT_TRUE(a.asymmetric);
  EXPECT_EQ(lc::parseTargetSpec(a.toString()).toString(), "circles:4x11:0.02:0.015:asymmetric");
  // The layouts are the simulator's (computed twice: calibration does not depend on sim).
  for (const bool asym : {false, true}) {
    ls::CircleGridSpec cs;
    cs.cols = 4;
    cs.rows = 5;
    cs.spacing_m = 0.02;
    cs.diameter_m = 0.012;
    cs.asymmetric = asym;
    const auto sim = ls::circleGridGeometry(cs);
    const auto cal = lc::targetPoints(
        lc::parseTargetSpec(std::string("circles:4x5:0.02:0.012") + (asym ? ":asymmetric" : "")));
    ASSERT_EQ(cal.size(), sim.points.size());
    for (size_t i = 0; i < cal.size(); ++i)
      EXPECT_LT((cal[i] - sim.points[i].p_target_m).norm(), 1e-12) << i;
  }
  EXPECT_EQ(parseError("circles:7x6:0.03"),
            "target 'circles:7x6:0.03': expected circles:COLSxROWS:SPACING_M:DIAMETER_M"
            "[:asymmetric] (circles, metres), e.g. circles:7x6:0.03:0.015");
  EXPECT_EQ(parseError("circles:7x6:0.03:0.015:skew"),
            "target 'circles:7x6:0.03:0.015:skew': expected circles:COLSxROWS:SPACING_M:"
            "DIAMETER_M[:asymmetric] (circles, metres), e.g. circles:7x6:0.03:0.015");
  EXPECT_EQ(parseError("circles:7x6:0.03:0.03"),
            "target 'circles:7x6:0.03:0.03': circles: diameter must be > 0 and below the "
            "nearest centre distance (0.03 m), got 0.03");
  EXPECT_EQ(parseError("circles:4x2:0.03:0.01:asymmetric"),
            "target 'circles:4x2:0.03:0.01:asymmetric': circles: at least 2x3 circles, got 4x2");
  EXPECT_THAT(parseError("circle:7x6:0.03:0.015"),
              HasSubstr("(expected chessboard, aprilgrid, charuco or circles)"));
}

TEST(CircleGrid, DetectionFindsEveryCentreWithItsId) {
  // On the exact texture (fronto-parallel, no perspective: the blob centroid IS the
  // centre's image) every centre must carry the id of its point, at pixelOf(point),
  // upright and, for the asymmetric grid, turned by 180 degrees (then the point reflected
  // through the image centre). OpenCV's blob detector averages the contours' centroids
  // over its threshold steps; on the 16 x 16-sampled anti-aliased rim of a 24 px disc
  // that is within 0.05 px of the centre (measured below 1e-4 px on these textures).
  for (const bool asym : {false, true}) {
    ls::CircleGridSpec spec;
    spec.cols = asym ? 4 : 7;
    spec.rows = asym ? 9 : 6;
    spec.spacing_m = 0.03;
    spec.diameter_m = 0.02;
    spec.asymmetric = asym;
    const ls::TargetGeometry g = ls::circleGridGeometry(spec);
    const ls::TargetTexture tex = ls::circleGridTexture(spec, 1200.0);
    const auto target = lc::parseTargetSpec(std::string(asym ? "circles:4x9" : "circles:7x6") +
                                            ":0.03:0.02" + (asym ? ":asymmetric" : ""));
    // A symmetric grid turned by 180 degrees is the same image (its ids follow the image,
    // as a colour-symmetric chessboard's do), so only the asymmetric one is turned.
    for (const bool turn : {false, true}) {
      if (turn && !asym) continue;
      const lm::Image image = turn ? turned(tex.image) : tex.image;
      const lc::TargetDetection d = lc::detectTarget(image, target);
      ASSERT_TRUE(d.found) << d.message;
      ASSERT_EQ(d.ids.size(), g.points.size());
      double worst = 0;
      for (size_t k = 0; k < d.ids.size(); ++k) {
        Eigen::Vector2d expected = tex.pixelOf(g.points[d.ids[k]].p_target_m);
        if (turn) expected = Eigen::Vector2d(image.width - 1, image.height - 1) - expected;
        worst = std::max(worst, (d.pixels[k] - expected).norm());
      }
      std::printf("%s%s: worst centre %.4f px\n", asym ? "asymmetric" : "symmetric",
                  turn ? " turned" : "", worst);
      EXPECT_LT(worst, 0.05) << (asym ? "asymmetric" : "symmetric") << (turn ? " turned" : "");
    }
  }
}

TEST(ChessboardDetection, SmallSquaresGetASmallWindowAndTheSectorDetectorWorks) {
  // Squares of 9 px: h = floor(0.4 * 9) = 3, a 7 x 7 window (an 11 x 11 one would reach
  // the neighbouring corners). Corners at every sub-pixel phase (1 px = 1/225 m):
  // cornerSubPix's phase bias is ~0.1 px (sim's test), bound 0.25 px. The sector-based
  // detector must find the same corners with the same ids.
  ls::ChessboardSpec spec;
  const ls::TargetGeometry g = ls::chessboardGeometry(spec);
  const ls::TargetTexture tex = ls::chessboardTexture(spec, 226.3);
  const auto target = lc::parseTargetSpec("chessboard:9x6:0.04");
  lc::DetectOptions classic, sector;
  sector.sector_based = true;
  for (const auto* o : {&classic, &sector}) {
    const lc::TargetDetection d = lc::detectTarget(tex.image, target, *o);
    ASSERT_TRUE(d.found) << d.message;
    if (!o->sector_based) {
      EXPECT_EQ(d.subpix_half_window_px, 3);
    }
    double worst = 0;
    for (size_t k = 0; k < d.ids.size(); ++k)
      worst = std::max(worst, (d.pixels[k] - tex.pixelOf(g.points[d.ids[k]].p_target_m)).norm());
    // The sector-based detector is less precise on these sharp, aliased edges (measured
    // 0.44 px worst): 0.6 px, still far below the 9 px that a wrong id would give.
    EXPECT_LT(worst, o->sector_based ? 0.6 : 0.25) << d.message;
  }
}

TEST(AprilGridDetection, CornersCarryKalibrGridIds) {
  ls::AprilGridSpec spec;
  spec.tag_cols = 5;
  spec.tag_rows = 4;
  spec.tag_size_m = 0.05;
  spec.tag_spacing = 0.3;
  const auto g = ls::aprilGridGeometry(spec);
  const ls::TargetTexture tex = ls::aprilGridTexture(spec, 1600.0);  // 8 px per bit
  const lc::TargetDetection d =
      lc::detectTarget(tex.image, lc::parseTargetSpec("aprilgrid:5x4:0.05:0.3"));
  ASSERT_TRUE(d.found) << d.message;
  ASSERT_EQ(d.ids.size(), g.points.size());  // 20 tags, 4 corners each
  for (size_t k = 0; k < d.ids.size(); ++k) {
    // libapriltag's corners are biased inwards by up to ~0.3 px (see AprilTagDetection).
    EXPECT_LT((d.pixels[k] - tex.pixelOf(g.points[d.ids[k]].p_target_m)).norm(), 0.5) << d.ids[k];
  }
  // Too few tags: not found, and the message says how many were decoded.
  lc::DetectOptions strict;
  strict.min_tags = 21;
  const auto none =
      lc::detectTarget(tex.image, lc::parseTargetSpec("aprilgrid:5x4:0.05:0.3"), strict);
  EXPECT_FALSE(none.found);
  EXPECT_THAT(none.message, HasSubstr("20 of its tags decoded (21 needed)"));
  const auto tags = lc::detectAprilTags(tex.image);
  ASSERT_EQ(tags.size(), 20u);
  EXPECT_EQ(tags.front().id, 0);
  EXPECT_EQ(tags.back().id, 19);
}

TEST(CharucoDetection, FindsEveryInnerCornerOfOpenCvsOwnBoardImage) {
  // OpenCV draws the board (5 x 7 squares of 80 px, markers of 60 px, 40 px margin); every
  // inner corner must be found, neighbouring ids 80 px apart (the image scale).
  const auto spec = lc::parseTargetSpec("charuco:5x7:0.04:0.03:DICT_4X4_250");
  const auto board = cv::aruco::CharucoBoard::create(
      5, 7, 0.04f, 0.03f, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_250));
  cv::Mat drawn;
  board->draw(cv::Size(480, 640), drawn, 40, 1);
  lm::Image image;
  image.width = drawn.cols;
  image.height = drawn.rows;
  image.channels = 1;
  image.data.assign(drawn.data, drawn.data + drawn.total());
  const lc::TargetDetection d = lc::detectTarget(image, spec);
  ASSERT_TRUE(d.found) << d.message;
  ASSERT_EQ(d.ids.size(), 24u);
  for (size_t k = 0; k + 1 < d.ids.size(); ++k) {
    if (d.ids[k] % 4 == 3) continue;  // end of a row of 4 inner corners
    EXPECT_NEAR((d.pixels[k + 1] - d.pixels[k]).norm(), 80.0, 0.3) << d.ids[k];
  }
}

TEST(DetectionCache, DetectsOnceAndReadsBackFromDisk) {
  const auto dir = linework::testing::testTempDir();
  // A PGM written by hand (readGrayImage goes through OpenCV).
  const ls::TargetTexture tex = ls::chessboardTexture({}, 1000.0);
  const auto file = dir / "board.pgm";
  {
    std::ofstream out(file, std::ios::binary);
    out << "P5\n" << tex.image.width << " " << tex.image.height << "\n255\n";
    out.write(reinterpret_cast<const char*>(tex.image.data.data()), tex.image.data.size());
  }
  const auto target = lc::parseTargetSpec("chessboard:9x6:0.04");
  lc::DetectionCache first((dir / "cache").string());
  const auto a = first.detect(file.string(), target);
  const auto b = first.detect(file.string(), target);
  EXPECT_EQ(first.misses(), 1);
  EXPECT_EQ(first.hits(), 1);
  lc::DetectionCache second((dir / "cache").string());
  const auto c = second.detect(file.string(), target);
  EXPECT_EQ(second.hits(), 1);
  EXPECT_EQ(second.misses(), 0);
  ASSERT_TRUE(a.found && c.found);
  ASSERT_EQ(a.ids, c.ids);
  for (size_t k = 0; k < a.pixels.size(); ++k) EXPECT_EQ(a.pixels[k], c.pixels[k]);
  EXPECT_EQ(b.ids, a.ids);
  // Another target is another entry.
  second.detect(file.string(), lc::parseTargetSpec("chessboard:8x5:0.04"));
  EXPECT_EQ(second.misses(), 1);
  // Unreadable files say so.
  linework::testing::writeText(dir / "junk.png", "junk");
  try {
    second.detect((dir / "junk.png").string(), target);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot read image '" + (dir / "junk.png").string() + "'"));
  }
  try {
    lc::readGrayImage((dir / "missing.png").string());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("no such file"));
  }
}

}  // namespace
