// `linework calibrate target SPEC --out FILE`: printable targets at exact scale. The scale
// is checked as a user would with a ruler, but with the calibration's own detector on
// the file rasterised at a known resolution: PNG as written (its pixels at --dpi), PDF
// through poppler's pdftoppm (and its page size through pdfinfo).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <linework/calibration/targets.hpp>

#include "support/cli.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
namespace lc = linework::calibration;
using linework::testing::runLinework;
using ::testing::HasSubstr;

namespace {

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

/// Mean distance between neighbouring points (ids a, b) of a detection, px.
struct Spacing {
  double mean_px = 0.0;
  double max_deviation_px = 0.0;
  int pairs = 0;
};
Spacing spacing(const lc::TargetDetection& d, const std::vector<std::pair<int, int>>& neighbours) {
  std::vector<double> lengths;
  for (const auto& [a, b] : neighbours) {
    const auto ia = std::find(d.ids.begin(), d.ids.end(), a);
    const auto ib = std::find(d.ids.begin(), d.ids.end(), b);
    if (ia == d.ids.end() || ib == d.ids.end()) continue;
    lengths.push_back((d.pixels[ia - d.ids.begin()] - d.pixels[ib - d.ids.begin()]).norm());
  }
  Spacing s;
  s.pairs = static_cast<int>(lengths.size());
  for (const double l : lengths) s.mean_px += l / lengths.size();
  for (const double l : lengths)
    s.max_deviation_px = std::max(s.max_deviation_px, std::abs(l - s.mean_px));
  return s;
}

/// Horizontal and vertical neighbours of a cols x rows grid with ids r cols + c.
std::vector<std::pair<int, int>> gridNeighbours(int cols, int rows) {
  std::vector<std::pair<int, int>> n;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (c + 1 < cols) n.emplace_back(r * cols + c, r * cols + c + 1);
      if (r + 1 < rows) n.emplace_back(r * cols + c, (r + 1) * cols + c);
    }
  }
  return n;
}

constexpr double kMmPerInch = 25.4;

// The chessboard's corners are found by cornerSubPix on a sharp, antialiased, noise-free
// image. Measured: single spacings (two corners each) deviate from their mean by up to
// 0.11 px (PNG) and 0.24 px (PDF through poppler), i.e. a corner error of a few
// hundredths of a pixel, so the mean of the 58 spacings is good to ~0.01 px (measured
// 0.013 px and 0.007 px from the stated size). The bound, 0.05 px, is 0.02 % of a 236 px
// square (6 um on paper): that sub-pixel accuracy with margin, far below any print error.
constexpr double kChessboardSpacingTolPx = 0.05;

TEST(CalibrateTargetCli, PngChessboardHasItsSquaresAtTheStatedScale) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path out = dir / "new" / "folder" / "target.png";  // folders made
  const auto r =
      runLinework("calibrate target chessboard:7x5:0.03 --paper A4 --dpi 200 --out " + q(out));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("on A4 landscape at 200.0 dpi, pattern 240.0 x 180.0 mm "
                                  "(one square = 30.0 mm)"));
  EXPECT_THAT(r.output, HasSubstr("OpenCV's PNG writer records no DPI (no pHYs chunk)"));
  const linework::models::Image page = lc::readGrayImage(out.string());
  EXPECT_EQ(page.width, static_cast<int>(std::lround(297 / kMmPerInch * 200)));
  EXPECT_EQ(page.height, static_cast<int>(std::lround(210 / kMmPerInch * 200)));
  const lc::TargetSpec spec = lc::parseTargetSpec("chessboard:7x5:0.03");
  const lc::TargetDetection d = lc::detectTarget(page, spec);
  ASSERT_TRUE(d.found) << d.message;
  const Spacing s = spacing(d, gridNeighbours(7, 5));
  EXPECT_EQ(s.pairs, 6 * 5 + 7 * 4);
  const double expected_px = 30.0 / kMmPerInch * 200;
  std::printf("PNG square %.4f px (expected %.4f), largest deviation %.4f px\n", s.mean_px,
              expected_px, s.max_deviation_px);
  EXPECT_NEAR(s.mean_px, expected_px, kChessboardSpacingTolPx);
}

/// pdftoppm -gray at `dpi` to PGM; the path of the image.
fs::path rasterise(const fs::path& pdf, int dpi) {
  const fs::path stem = pdf.parent_path() / "page";
  const std::string cmd =
      "pdftoppm -gray -r " + std::to_string(dpi) + " -singlefile " + q(pdf) + " " + q(stem);
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return stem.string() + ".pgm";
}

std::string pdfInfo(const fs::path& pdf) {
  const std::string cmd = "pdfinfo " + q(pdf) + " > " + q(pdf.string() + ".info");
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return linework::testing::readText(pdf.string() + ".info");
}

TEST(CalibrateTargetCli, PdfChessboardHasTheStatedPageAndSquares) {
  const fs::path dir = linework::testing::testTempDir();
  const auto r = runLinework("calibrate target chessboard:7x5:0.03 --out " + q(dir / "t.pdf"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("on A4 landscape, pattern 240.0 x 180.0 mm"));
  // A4 landscape in points (1 pt = 1/72 in): 841.89 x 595.276.
  EXPECT_THAT(pdfInfo(dir / "t.pdf"), HasSubstr("841.89 x 595.276 pts (A4)"));
  const linework::models::Image page = lc::readGrayImage(rasterise(dir / "t.pdf", 200).string());
  EXPECT_EQ(page.width, 2339);  // poppler: ceil-ish of 297 mm at 200 dpi
  const lc::TargetDetection d = lc::detectTarget(page, lc::parseTargetSpec("chessboard:7x5:0.03"));
  ASSERT_TRUE(d.found) << d.message;
  const Spacing s = spacing(d, gridNeighbours(7, 5));
  const double expected_px = 30.0 / kMmPerInch * 200;
  std::printf("PDF square %.4f px (expected %.4f), largest deviation %.4f px\n", s.mean_px,
              expected_px, s.max_deviation_px);
  // poppler's antialiased edges are as sharp as the PNG's box filter: the same bound.
  EXPECT_NEAR(s.mean_px, expected_px, kChessboardSpacingTolPx);
}

TEST(CalibrateTargetCli, PdfCircleGridHasItsCentresAtTheStatedSpacing) {
  const fs::path dir = linework::testing::testTempDir();
  const auto r = runLinework("calibrate target circles:6x5:0.03:0.015 --out " + q(dir / "c.pdf"));
  ASSERT_EQ(r.status, 0) << r.output;
  const linework::models::Image page = lc::readGrayImage(rasterise(dir / "c.pdf", 100).string());
  const lc::TargetDetection d =
      lc::detectTarget(page, lc::parseTargetSpec("circles:6x5:0.03:0.015"));
  ASSERT_TRUE(d.found) << d.message;
  const Spacing s = spacing(d, gridNeighbours(6, 5));
  const double expected_px = 30.0 / kMmPerInch * 100;
  std::printf("PDF circle spacing %.4f px (expected %.4f), largest deviation %.4f px\n", s.mean_px,
              expected_px, s.max_deviation_px);
  // At 100 dpi (OpenCV's blob detector keeps blobs of at most 5000 px^2: a 15 mm disc is
  // 3480 px^2 here). Blob centroids of fronto-parallel discs are unbiased; the centroid
  // of an antialiased 59 px disc is good to ~0.01 px: the chessboard's bound.
  EXPECT_NEAR(s.mean_px, expected_px, kChessboardSpacingTolPx);
}

TEST(CalibrateTargetCli, PngAprilGridHasItsTagsAtTheStatedSize) {
  const fs::path dir = linework::testing::testTempDir();
  const auto r =
      runLinework("calibrate target aprilgrid:4x3:0.05:0.3 --dpi 150 --out " + q(dir / "a.png"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("(one tag = 50.0 mm)"));
  const lc::TargetDetection d = lc::detectTarget(lc::readGrayImage((dir / "a.png").string()),
                                                 lc::parseTargetSpec("aprilgrid:4x3:0.05:0.3"));
  ASSERT_TRUE(d.found) << d.message;
  // A tag's bottom edge: grid points (2tc, 2tr) and (2tc + 1, 2tr), ids gr 8 + gc.
  std::vector<std::pair<int, int>> edges;
  for (int tr = 0; tr < 3; ++tr)
    for (int tc = 0; tc < 4; ++tc) edges.emplace_back(2 * tr * 8 + 2 * tc, 2 * tr * 8 + 2 * tc + 1);
  const Spacing s = spacing(d, edges);
  EXPECT_EQ(s.pairs, 12);
  const double expected_px = 50.0 / kMmPerInch * 150;
  std::printf("PNG tag edge %.4f px (expected %.4f)\n", s.mean_px, expected_px);
  // libapriltag's corners are biased by ~0.1-0.2 px (targets.hpp), each end of an edge:
  // the tag's size is good to 2 x 0.2 px, the bound.
  EXPECT_NEAR(s.mean_px, expected_px, 0.4);
}

TEST(CalibrateTargetCli, BadInputSaysWhatAndExitsTwo) {
  const fs::path dir = linework::testing::testTempDir();
  auto r = runLinework("calibrate target chessboard:9x6:0.04 --out " + q(dir / "t.pdf"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: target 'chessboard:9x6:0.04' is 400.0 x 280.0 mm; "
                                  "with 5.0 mm margins and a 10.0 mm text band it needs 410.0 x "
                                  "295.0 mm, but A4 paper is 210.0 x 297.0 mm (either way up): "
                                  "use a larger --paper or a smaller target"));
  r = runLinework("calibrate target chessboard:9x6:0.04 --paper A3 --out " + q(dir / "t.pdf"));
  EXPECT_EQ(r.status, 0) << r.output;  // the same board fits A3
  r = runLinework("calibrate target chessboard:7x5:0.03 --paper A5 --out " + q(dir / "x.pdf"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --paper must be A4 or A3, got 'A5'"));
  r = runLinework("calibrate target chessboard:7x5:0.03 --out " + q(dir / "x.jpg"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --out '" + (dir / "x.jpg").string() +
                                  "': the file must end in .png or .pdf"));
  r = runLinework("calibrate target chessboard:7x5:0.03 --dpi 20 --out " + q(dir / "x.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --dpi must be in [72, 1200], got 20.0"));
  r = runLinework("calibrate target chessboard:7x5 --out " + q(dir / "x.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output,
              HasSubstr("target 'chessboard:7x5': expected chessboard:COLSxROWS:SQUARE_M"));
  EXPECT_FALSE(fs::exists(dir / "x.png"));
  EXPECT_FALSE(fs::exists(dir / "x.pdf"));
}

}  // namespace
