// Issue 23, "honest replay": on a rendered boom slew that takes the crossarm beyond what
// the tracker can follow, no frame whose true error is above 10 mm is marked ok. The
// sequence as a user runs it: `dataset synth --trajectory`, `replay`, `eval`, then
// eval's pose_errors.csv (frame, ok, translation_mm, ...) against the bound.
//
// The trajectory: boom_slew 0 -> 8 deg -> -2.9 deg and back, boom_lift 7.7 -> 9.2 -> 6.9
// -> 7.7 deg, over 4 s at 10 Hz, with the default perturbation. Without the tracker's
// edge-support check 15 frames 15-410 mm off were ok (the model slid along the bar whose
// end the arm hides); with it 13 frames are ok, within 4.5 mm. The 10 mm bound is the
// issue's; the lower bound on ok frames (8, of the 13 before the slide) keeps the test
// from passing by losing every frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <support/cli.hpp>
#include <support/files.hpp>

namespace fs = std::filesystem;
using linework::testing::runLinework;

TEST(ReplaySlewCli, NoFrameFarOffIsMarkedOk) {
  const fs::path dir = linework::testing::testTempDir();
  linework::testing::writeText(dir / "slew.csv",
                               "time_s,boom_slew,boom_lift\n0,0,0.134\n1.5,0.14,0.16\n"
                               "3,-0.05,0.12\n4,0,0.134\n");
  const auto synth = runLinework("dataset synth --trajectory " + (dir / "slew.csv").string() +
                                 " --rate 10 --perturb sim/perturbations/default.yaml --out " +
                                 (dir / "ds").string());
  ASSERT_EQ(synth.status, 0) << synth.output;
  const auto replay = runLinework("--log-level off replay " + (dir / "ds").string() +
                                  " --object CrossArm --out " + (dir / "run").string());
  ASSERT_EQ(replay.status, 1) << replay.output;  // some frames lost, as expected
  // The last line says why, with the first lost frame's reason: the edge support.
  const std::string last =
      replay.output.substr(replay.output.rfind('\n', replay.output.size() - 2) + 1);
  EXPECT_EQ(last.rfind("replay failed: ", 0), 0u) << replay.output;
  EXPECT_NE(last.find(" of 41 frames not tracked (the first, frame "), std::string::npos) << last;
  EXPECT_NE(last.find(": lost, edge support "), std::string::npos) << last;
  const auto eval =
      runLinework("eval " + (dir / "ds").string() + " --estimates " + (dir / "run").string() +
                  " --out " + (dir / "eval").string() + " --no-plots");
  ASSERT_EQ(eval.status, 0) << eval.output;

  std::ifstream csv(dir / "eval" / "pose_errors.csv");
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line.rfind("frame,ok,translation_mm,", 0), 0u) << line;
  int frames = 0, ok = 0;
  while (std::getline(csv, line)) {
    std::istringstream cells(line);
    std::string frame, ok_text, translation_mm;
    std::getline(cells, frame, ',');
    std::getline(cells, ok_text, ',');
    std::getline(cells, translation_mm, ',');
    ++frames;
    if (ok_text != "1") continue;
    ++ok;
    EXPECT_LE(std::stod(translation_mm), 10.0) << "frame " << frame << " is ok";
  }
  EXPECT_EQ(frames, 41);
  EXPECT_GE(ok, 8) << replay.output;
}
