// `linework track --cameras` (apps/src/track_command.cpp) on Aravis's in-process simulated
// Fake pair. Its cameras show a fixed test pattern, never the tracked model, so nothing can
// be tracked: what is asserted is that the live frames are read (one poses.csv line per
// pair, frame numbers the pair indices 0, 1, ...), that every line says the tracker's
// status "lost", and that the exit status (1) and the last line say so. Tracking itself is
// tested on image sequences in track_cli_test.cpp.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <support/cli.hpp>
#include <support/files.hpp>
#include <vector>

namespace fs = std::filesystem;
using linework::testing::runLinework;

namespace {

const std::string kModel = "models/scenes/pole_crossarm/crossarm.cao";

/// The Fake pair (as cameras/config/fake_stereo.yaml) with a 15 ms pairing limit (see
/// capture_cli_test.cpp: the simulated cameras stamp when their threads fill a frame).
fs::path writeConfig(const fs::path& dir) {
  const fs::path path = dir / "cams.yaml";
  linework::testing::writeText(
      path,
      "driver: aravis\nleft: Fake_1\nright: Fake_1\nexposure_us: 10000\ngain_db: 0\n"
      "pixel_format: Mono8\nframe_rate_hz: 30\ntrigger: free\nmax_pair_skew_s: 0.015\n"
      "calibration: " +
          fs::absolute("cameras/config/fake_stereo_calibration.yaml").string() + "\n");
  return path;
}

/// The crossarm 2 m straight ahead of the left camera (T_cam_obj, 4x4 row-major).
fs::path writeInitPose(const fs::path& dir) {
  const fs::path path = dir / "init_pose.txt";
  linework::testing::writeText(path, "1 0 0 0\n0 1 0 0\n0 0 1 2\n0 0 0 1\n");
  return path;
}

std::string args(const fs::path& dir, const fs::path& out) {
  return "track --cameras " + writeConfig(dir).string() + " --model " + kModel + " --init-pose " +
         writeInitPose(dir).string() + " --out " + out.string();
}

}  // namespace

TEST(TrackCamerasCli, FakePairIsReadAndEveryFrameIsLost) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path out = dir / "poses.csv";
  const auto r = runLinework(args(dir, out) + " --frames 10");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("linework track: aravis: left 'Fake_1', right 'Fake_1', 320x240 "
                          "Mono8, 30.0 Hz free (stereo)\n"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("tracked 0 of 10 frames (stereo, edge+klt) from cameras " +
                          (dir / "cams.yaml").string() + " -> " + out.string() +
                          "; not tracked: 10 lost\n"),
            std::string::npos)
      << r.output;
  const auto csv = linework::testing::readLines(out);
  ASSERT_EQ(csv.size(), 11u);
  EXPECT_EQ(csv[0], "frame,tx,ty,tz,qx,qy,qz,qw,status");
  for (int k = 0; k < 10; ++k) {
    const std::string& line = csv[k + 1];
    EXPECT_EQ(line.substr(0, line.find(',')), std::to_string(k)) << line;
    EXPECT_EQ(line.substr(line.rfind(',') + 1), "lost") << line;
  }
}

TEST(TrackCamerasCli, InterruptWritesThePosesSoFar) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path out = dir / "poses.csv";
  // SIGINT 3 s after an unlimited run said it began (its handlers are installed by then,
  // however loaded the machine; the 3 s are for the model to load and frames to come).
  const auto r = linework::testing::runLineworkAndSignal(
      args(dir, out), SIGINT, "linework track: aravis", 3.0, (dir / "track.log").string());
  EXPECT_EQ(r.status, 1) << r.output;
  const std::regex last(
      "tracked 0 of ([0-9]+) frames \\(stereo, edge\\+klt\\) from cameras .* -> " + out.string() +
      "; not tracked: ([0-9]+) lost; stopped by a signal\n");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, last)) << r.output;
  EXPECT_EQ(m[1].str(), m[2].str());
  EXPECT_GT(std::stoi(m[1].str()), 0);
  EXPECT_EQ(linework::testing::readLines(out).size(), std::stoul(m[1].str()) + 1);
}

TEST(TrackCamerasCli, CamerasExcludeTheImageOptions) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path out = dir / "poses.csv";
  const auto images = runLinework(args(dir, out) + " --images a%d.png");
  EXPECT_EQ(images.status, 2) << images.output;
  EXPECT_EQ(images.output, "--images excludes --cameras\nRun with --help for more information.\n");
  const auto calib = runLinework(args(dir, out) + " --calib " + kModel);
  EXPECT_EQ(calib.status, 2) << calib.output;
  EXPECT_EQ(calib.output, "--calib excludes --cameras\nRun with --help for more information.\n");
  const auto frames = runLinework("track --images a%d.png --first 0 --last 1 --frames 3 --model " +
                                  kModel + " --init-pose x --out " + out.string());
  EXPECT_EQ(frames.status, 2) << frames.output;
  EXPECT_EQ(frames.output, "--frames requires --cameras\nRun with --help for more information.\n");
  const auto none = runLinework("track --model " + kModel + " --init-pose x --out " + out.string());
  EXPECT_EQ(none.status, 2) << none.output;
  EXPECT_EQ(none.output,
            "linework: give the frames: --images PATTERN with --first and --last, or --cameras "
            "CONFIG\n");
  EXPECT_FALSE(fs::exists(out));
}
