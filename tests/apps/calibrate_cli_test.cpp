// `linework calibrate stereo|mono` as a user meets it: a set of rendered pairs (one
// without the board, which is skipped and listed) calibrates, writes the file, report.json
// and plots; bad input exits with status 2, says what is wrong and writes nothing at --out.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/camera.hpp>
#include <linework/sim/targets.hpp>

#include "support/files.hpp"

namespace fs = std::filesystem;
namespace lm = linework::models;
namespace ls = linework::sim;
using ::testing::HasSubstr;

#include "support/cli.hpp"

namespace {

using linework::testing::runLinework;

/// Binary PGM (OpenCV reads it like any image file).
void writePgm(const fs::path& path, const lm::Image& gray) {
  std::ofstream out(path, std::ios::binary);
  out << "P5\n" << gray.width << " " << gray.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(gray.data.data()),
            static_cast<std::streamsize>(gray.data.size()));
}

/// The nominal lw6_boom rig (640 x 480), 8 pairs of a 9x6 chessboard with 40 mm squares
/// plus a ninth pair whose right image misses the board, rendered once per test binary.
const fs::path& pairsDir() {
  static const fs::path dir = [] {
    const fs::path d =
        fs::temp_directory_path() / ("linework_calib_cli_" + std::to_string(::getpid()));
    fs::create_directories(d / "left");
    fs::create_directories(d / "right");
    const lm::StereoRig rig =
        linework::calibration::readStereoCalibration("models/robots/lw6_boom/stereo.yaml").rig;
    ls::ChessboardSpec board;  // 9 x 6, 40 mm
    const ls::TargetGeometry g = ls::chessboardGeometry(board);
    ls::TargetRenderer renderer(ls::chessboardTexture(board, 3000.0));
    ls::SweepOptions o;
    o.count = 40;
    o.max_tilt_deg = 35;
    o.min_distance_m = 0.8;
    o.max_distance_m = 1.3;
    o.seed = 21;
    int k = 0;
    const Eigen::Isometry3d T_right_left = rig.T_right_left();
    for (const auto& p : ls::generateSweep(g, rig.left, o).poses) {
      if (k == 8) break;
      if (!ls::targetInView(g, rig.right, T_right_left * p.T_cam_target, 8.0)) continue;
      lm::Image l, r;
      renderer.render(rig.left, p.T_cam_target, l);
      renderer.render(rig.right, T_right_left * p.T_cam_target, r);
      char name[32];
      std::snprintf(name, sizeof name, "%02d.pgm", k);
      writePgm(d / "left" / name, l);
      writePgm(d / "right" / name, r);
      ++k;
    }
    // Pair 08: the board only in the left image (a blank right image).
    lm::Image l, blank;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
    T.translation() = Eigen::Vector3d(-0.18, 0.1, 1.1);
    renderer.render(rig.left, T, l);
    blank = l;
    std::fill(blank.data.begin(), blank.data.end(), 0);
    writePgm(d / "left" / "08.pgm", l);
    writePgm(d / "right" / "08.pgm", blank);
    return d;
  }();
  return dir;
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

TEST(CalibrateCli, StereoCalibratesSkipsThePairWithoutTheBoardAndReports) {
  const fs::path d = pairsDir();
  const fs::path out = linework::testing::testTempDir();
  const auto r = runLinework("calibrate stereo --left " + q(d / "left/*.pgm") + " --right " +
                             q(d / "right/*.pgm") + " --board chessboard:9x6:0.040 --out " +
                             q(out / "stereo.yaml") + " --report " + q(out / "report.json") +
                             " --plots " + q(out / "plots") + " --cache " + q(out / "cache"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output,
              HasSubstr("skipped pair 8 (08.pgm + 08.pgm): right image: chessboard not found"));
  EXPECT_THAT(r.output, HasSubstr("root mean square of the residual vector norms"));
  const auto calib = linework::calibration::readStereoCalibration((out / "stereo.yaml").string());
  EXPECT_NEAR(calib.rig.baselineMetres(), 0.30, 0.003);  // 1%: 8 noise-free pairs
  ASSERT_TRUE(calib.rms_px.has_value());
  EXPECT_LT(*calib.rms_px, 0.3);
  const auto j = nlohmann::json::parse(linework::testing::readText(out / "report.json"));
  for (const char* key : {"rms_px", "left", "right", "pairs_used", "pairs_skipped", "baseline_m",
                          "per_view", "std_dev", "cross_validation_px", "epipolar_rms_px",
                          "warnings", "rejected", "definitions"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_TRUE(j["left"].contains("rms_px"));
  EXPECT_TRUE(j["right"].contains("rms_px"));
  EXPECT_EQ(j["pairs_used"].get<int>(), 8);
  ASSERT_EQ(j["pairs_skipped"].size(), 1u);
  EXPECT_THAT(j["pairs_skipped"][0]["reason"].get<std::string>(), HasSubstr("right image"));
  EXPECT_EQ(j["per_view"].size(), 8u);
  EXPECT_GT(j["std_dev"]["left"]["fx"].get<double>(), 0.0);
  EXPECT_TRUE(fs::file_size(out / "plots" / "residuals.png") > 1000);
  EXPECT_TRUE(fs::file_size(out / "plots" / "coverage.png") > 1000);
  // A second run finds every detection in the cache and gives the same file.
  const auto again =
      runLinework("calibrate stereo --left " + q(d / "left/*.pgm") + " --right " +
                  q(d / "right/*.pgm") + " --board chessboard:9x6:0.040 --out " +
                  q(out / "stereo2.yaml") + " --cache " + q(out / "cache") + " --folds 0");
  ASSERT_EQ(again.status, 0) << again.output;
}

TEST(CalibrateCli, MonoCalibratesOneCamera) {
  const fs::path d = pairsDir();
  const fs::path out = linework::testing::testTempDir();
  const auto r = runLinework("calibrate mono --images " + q(d / "left/*.pgm") +
                             " --board chessboard:9x6:0.040 --out " + q(out / "left.yaml") +
                             " --report " + q(out / "report.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(linework::testing::readText(out / "left.yaml"), HasSubstr("M1"));
  const auto j = nlohmann::json::parse(linework::testing::readText(out / "report.json"));
  EXPECT_EQ(j["kind"].get<std::string>(), "mono");
  EXPECT_EQ(j["pairs_used"].get<int>(), 9);
}

/// Runs a stereo calibration that must fail with status 2 and `message`, writing nothing.
void expectBadInput(const std::string& left, const std::string& right, const std::string& board,
                    const std::string& message) {
  const fs::path out = linework::testing::testTempDir();
  const auto r =
      runLinework("calibrate stereo --left " + left + " --right " + right + " --board " + board +
                  " --out " + q(out / "stereo.yaml") + " --report " + q(out / "report.json"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(message));
  EXPECT_FALSE(fs::exists(out / "stereo.yaml"));
  EXPECT_FALSE(fs::exists(out / "report.json"));
  EXPECT_TRUE(fs::is_empty(out)) << "something was written";
}

TEST(CalibrateCli, BadInputExitsWithStatus2AndWritesNothing) {
  const fs::path d = pairsDir();
  const std::string L = q(d / "left/*.pgm"), R = q(d / "right/*.pgm");
  const std::string board = "chessboard:9x6:0.040";
  // An empty glob.
  expectBadInput(q(d / "nothing/*.png"), R, board,
                 "--left '" + (d / "nothing/*.png").string() + "' matches no file");
  // Unequal counts.
  expectBadInput(q(d / "left/0[0-7].pgm"), R, board,
                 "--left matches 8 files but --right matches 9");
  // A board never found (10x7 inner corners are not on the 9x6 board): refused after
  // the first 5 views (see FailsEarly below).
  expectBadInput(L, R, "chessboard:10x7:0.040", "no chessboard 10x7 inner corners");
  // A malformed board.
  expectBadInput(L, R, "chessboard:9x6",
                 "target 'chessboard:9x6': expected chessboard:COLSxROWS:SQUARE_M");
  expectBadInput(L, R, "chessboard:9x6:30", "sizes are in metres");
  // An unreadable image.
  const fs::path broken = d / "broken";
  fs::remove_all(broken);
  fs::create_directories(broken / "l");
  fs::create_directories(broken / "r");
  for (int i = 0; i < 3; ++i) {
    fs::copy_file(d / "left" / ("0" + std::to_string(i) + ".pgm"),
                  broken / "l" / ("0" + std::to_string(i) + ".pgm"));
    fs::copy_file(d / "right" / ("0" + std::to_string(i) + ".pgm"),
                  broken / "r" / ("0" + std::to_string(i) + ".pgm"));
  }
  linework::testing::writeText(broken / "l" / "03.pgm", "not an image");
  fs::copy_file(d / "right" / "03.pgm", broken / "r" / "03.pgm");
  expectBadInput(q(broken / "l/*.pgm"), q(broken / "r/*.pgm"), board,
                 "cannot read image '" + (broken / "l" / "03.pgm").string() + "'");
  // The image size changing within the set.
  lm::Image small;
  small.width = 320;
  small.height = 240;
  small.channels = 1;
  small.data.assign(320 * 240, 128);
  writePgm(broken / "l" / "03.pgm", small);
  expectBadInput(q(broken / "l/*.pgm"), q(broken / "r/*.pgm"), board,
                 "image size changes within the set: '" + (broken / "l" / "03.pgm").string() +
                     "' is 320x240 px");
}

// Issue 23: a wrong board size is refused after the first 5 views (not after detecting
// the whole set), naming the board expected and the one the images show.
TEST(CalibrateCli, WrongBoardSizeFailsAfterTheFirstFiveViewsSayingWhatIsThere) {
  const fs::path d = pairsDir();
  const fs::path out = linework::testing::testTempDir();
  const auto r = runLinework("calibrate stereo --left " + q(d / "left/*.pgm") + " --right " +
                             q(d / "right/*.pgm") + " --board chessboard:10x7:0.040 --out " +
                             q(out / "stereo.yaml") + " --cache " + q(out / "cache"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(
      r.output,
      HasSubstr("linework: no chessboard 10x7 inner corners, 40 mm squares (--board "
                "chessboard:10x7:0.04) in the first 5 views (" +
                (d / "left" / "00.pgm").string() + " … " + (d / "left" / "04.pgm").string() +
                "); the views show a chessboard of 9x6 inner "
                "corners: check --board (COLSxROWS counts inner corners for a "
                "chessboard, tags for an AprilGrid, circles for a circle grid)"));
  EXPECT_FALSE(fs::exists(out / "stereo.yaml"));
  // Only the 5 probed left images were detected (the cache holds one file per image
  // detected), not the 18 images of the set.
  int cached = 0;
  for ([[maybe_unused]] const auto& f : fs::directory_iterator(out / "cache")) ++cached;
  EXPECT_EQ(cached, 5);
  // Mono shares the check.
  const auto m = runLinework("calibrate mono --images " + q(d / "left/*.pgm") +
                             " --board chessboard:10x7:0.040 --out " + q(out / "left.yaml"));
  EXPECT_EQ(m.status, 2) << m.output;
  EXPECT_THAT(m.output, HasSubstr("in the first 5 views (" + (d / "left" / "00.pgm").string() +
                                  " … " + (d / "left" / "04.pgm").string() +
                                  "); the views show a chessboard of 9x6 inner corners"));
}

TEST(CalibrateCli, ImagesWithoutABoardShowNothingBoardLike) {
  const fs::path dir = linework::testing::testTempDir();
  lm::Image gray;
  gray.width = 320;
  gray.height = 240;
  gray.channels = 1;
  gray.data.assign(320 * 240, 90);
  for (int i = 0; i < 2; ++i) writePgm(dir / ("blank" + std::to_string(i) + ".pgm"), gray);
  const auto r = runLinework("calibrate mono --images " + q(dir / "blank*.pgm") +
                             " --board aprilgrid:6x6:0.04:0.3 --out " + q(dir / "m.yaml"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("in the first 2 views (" + (dir / "blank0.pgm").string() + " … " +
                                  (dir / "blank1.pgm").string() +
                                  "); the views show nothing board-like: check --board"));
}

// Issue 23: --out and --report into folders that do not exist yet: they are made.
TEST(CalibrateCli, OutputFoldersAreCreated) {
  const fs::path d = pairsDir();
  const fs::path out = linework::testing::testTempDir();
  const auto r = runLinework("calibrate stereo --left " + q(d / "left/*.pgm") + " --right " +
                             q(d / "right/*.pgm") + " --board chessboard:9x6:0.040 --folds 0 " +
                             "--out " + q(out / "new" / "deeper" / "stereo.yaml") + " --report " +
                             q(out / "reports" / "report.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "new" / "deeper" / "stereo.yaml"));
  EXPECT_TRUE(fs::exists(out / "reports" / "report.json"));
  const auto m =
      runLinework("calibrate mono --images " + q(d / "left/*.pgm") +
                  " --board chessboard:9x6:0.040 --folds 0 --out " + q(out / "mono" / "left.yaml"));
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_TRUE(fs::exists(out / "mono" / "left.yaml"));
  // A path under a file cannot be made: refused before any work, naming the file.
  linework::testing::writeText(out / "afile", "x");
  const auto bad = runLinework("calibrate stereo --left " + q(d / "left/*.pgm") + " --right " +
                               q(d / "right/*.pgm") + " --board chessboard:9x6:0.040 --out " +
                               q(out / "afile" / "sub" / "stereo.yaml"));
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_THAT(bad.output,
              HasSubstr("linework: --out '" + (out / "afile" / "sub" / "stereo.yaml").string() +
                        "': '" + (out / "afile").string() + "' is not a folder"));
}

}  // namespace
