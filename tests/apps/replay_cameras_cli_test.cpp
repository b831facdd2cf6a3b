// `linework replay --cameras` (apps/src/replay_command.cpp) on Aravis's in-process
// simulated Fake pair. Its cameras show a fixed test pattern, never the model, so nothing
// is tracked (see track_cameras_cli_test.cpp): what is asserted is that the live frames go
// through the replay into a finished run folder (one poses.csv line per pair, frame
// numbers the pair indices, run.yaml naming the cameras and counting the same frames),
// that a stop signal ends the run with its folder intact, that Find without a tracked
// pose measures nothing live, and the texts of the refusals. Replaying datasets is tested
// in datasets_cli_test.cpp.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <support/cli.hpp>
#include <support/files.hpp>
#include <vector>

#include <linework/datasets/estimates.hpp>

namespace fs = std::filesystem;
using linework::testing::runLinework;

namespace {

const std::string kModel = "models/scenes/pole_crossarm/crossarm.cao";
const std::string kCameras = "cameras/config/fake_stereo.yaml";

/// The crossarm 2 m straight ahead of the left camera (T_cam_obj, 4x4 row-major).
fs::path writeInitPose(const fs::path& dir) {
  const fs::path path = dir / "init_pose.txt";
  linework::testing::writeText(path, "1 0 0 0\n0 1 0 0\n0 0 1 2\n0 0 0 1\n");
  return path;
}

std::string liveArgs(const fs::path& dir, const fs::path& run) {
  return "replay --cameras " + kCameras + " --model " + kModel + " --init-pose " +
         writeInitPose(dir).string() + " --out " + run.string();
}

}  // namespace

TEST(ReplayCamerasCli, LiveFramesMakeAFinishedRunFolder) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path run = dir / "run";
  const auto r = runLinework(liveArgs(dir, run) + " --frames 10");
  EXPECT_EQ(r.status, 1) << r.output;  // nothing tracked on the test pattern
  EXPECT_NE(r.output.find("linework replay: aravis: left 'Fake_1', right 'Fake_1', 320x240 "
                          "Mono8, 30.0 Hz free\n"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("replayed 10 frames of " + kCameras + " (stereo edge+klt live) in "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("  tracked 0 of 10 frames\n"), std::string::npos) << r.output;

  const auto csv = linework::testing::readLines(run / "poses.csv");
  ASSERT_EQ(csv.size(), 11u);
  for (int k = 0; k < 10; ++k) {
    const std::string& line = csv[k + 1];
    EXPECT_EQ(line.substr(0, line.find(',')), std::to_string(k)) << line;
    EXPECT_EQ(line.substr(line.rfind(',') + 1), "lost") << line;
  }
  const linework::datasets::Estimates e = linework::datasets::readEstimates(run.string());
  EXPECT_EQ(e.info.dataset, "cameras:" + kCameras);
  EXPECT_EQ(e.info.mode, "stereo edge+klt live");
  EXPECT_EQ(e.info.frames, 10);
  EXPECT_EQ(e.info.first_frame, 0);
  EXPECT_EQ(e.info.last_frame, 9);
  // The Fake pair runs at 30 Hz: 10 frames span 10 periods (N * span / (N - 1)), to the
  // stamps' jitter of a few ms.
  EXPECT_NEAR(e.info.dataset_duration_s, 10.0 / 30.0, 0.02);
  EXPECT_EQ(e.poses.size(), 10u);
}

TEST(ReplayCamerasCli, StopSignalEndsTheRunWithItsFolderIntact) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path run = dir / "run";
  // SIGTERM 2 s after an unlimited live replay said it began (its handlers are installed
  // by then, however loaded the machine); its own exit status is 1, nothing tracked.
  const auto r = linework::testing::runLineworkAndSignal(
      liveArgs(dir, run), SIGTERM, "linework replay: aravis", 2.0, (dir / "replay.log").string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("; stopped by a signal\n"), std::string::npos) << r.output;
  const linework::datasets::Estimates e = linework::datasets::readEstimates(run.string());
  EXPECT_GT(e.info.frames, 0);
  EXPECT_EQ(static_cast<std::int64_t>(e.poses.size()), e.info.frames);
}

TEST(ReplayCamerasCli, FindWithoutATrackedPoseMeasuresNothingLive) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path run = dir / "run";
  const auto r = runLinework("replay --cameras " + kCameras +
                             " --object CrossArm --find Hole_RoadSide_CrossArm --init-pose " +
                             writeInitPose(dir).string() + " --frames 3 --out " + run.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("  found Hole_RoadSide_CrossArm in 0 of 3 frames\n"), std::string::npos)
      << r.output;
  const linework::datasets::Estimates e = linework::datasets::readEstimates(run.string());
  ASSERT_EQ(e.points.size(), 3u);
  for (const auto& p : e.points) {
    EXPECT_EQ(p.status, "no_pose");
    EXPECT_TRUE(std::isnan(p.p_m.x()));
  }
}

TEST(ReplayCamerasCli, BadInputExitsTwo) {
  const fs::path dir = linework::testing::testTempDir();
  const std::string out = " --out " + (dir / "run").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"replay --model " + kModel + out,
       "linework: give the frames: a dataset DIR or --cameras CONFIG\n"},
      {"replay --cameras " + kCameras + " --model " + kModel + out,
       "linework: --cameras: give --init-pose FILE (T_cam_obj of the first frame: 4x4 row-major "
       "in m, or a ViSP .0.pos); there is no ground truth live\n"},
      {"replay --cameras " + kCameras + " --find Hole_RoadSide_CrossArm" + out,
       "linework: --find Hole_RoadSide_CrossArm with --cameras: track the object that owns it "
       "(its tracked pose is the hole's prior; there is no ground truth of the camera live)\n"},
      {"replay --cameras " + kCameras + " --rate 1 --model " + kModel + out,
       "--cameras excludes --rate\nRun with --help for more information.\n"},
      {"replay datasets/samples/default_sweep --cameras " + kCameras + " --model " + kModel + out,
       "DIR excludes --cameras\nRun with --help for more information.\n"},
  };
  for (const auto& [args, text] : cases) {
    const auto r = runLinework(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_EQ(r.output, text) << args;
  }
  EXPECT_FALSE(fs::exists(dir / "run" / "run.yaml"));
}
