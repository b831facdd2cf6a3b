// `linework replay`, `linework eval` and `linework dataset import|convert` as a user runs
// them, on the committed sample dataset datasets/samples/default_sweep (21 gray stereo
// frames of the default sweep at 5 Hz, rendered with 1 grey level of noise, seed 3).
//
// Round trip: the sample (synth -> write -> convert -> read) replayed through the stereo
// tracker from the ground truth of frame 0 and evaluated against that ground truth must
// meet the tracker's own acceptance figures (tests/vision/tracker_test.cpp: mean
// translation <= 1 mm, max <= 3 mm, mean rotation <= 0.3 deg), which hold because 1 mm
// across the view at 1.4 m is 0.4 px and edges are located to ~0.1 px under that noise.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <support/cli.hpp>
#include <support/files.hpp>

#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>

namespace ld = linework::datasets;
namespace fs = std::filesystem;
using linework::testing::readText;
using linework::testing::runLinework;
using ::testing::HasSubstr;

namespace {

const std::string kSample = std::string(LINEWORK_SOURCE_DIR) + "/datasets/samples/default_sweep";

nlohmann::json report(const fs::path& dir) {
  return nlohmann::json::parse(readText(dir / "report.json"));
}

// The last line of the output (ViSP prints the model's contents on stdout first).
std::string lastLine(const std::string& out) {
  std::string s = out;
  while (!s.empty() && s.back() == '\n') s.pop_back();
  const auto nl = s.rfind('\n');
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

// A run folder whose poses are the sample's ground truth T_cam_obj of frames [0, frames),
// moved by X in the camera (X T_cam_obj), and whose point is the true hole.
void writeTruthRun(const fs::path& dir, const ld::Dataset& ds, std::int64_t frames,
                   const Eigen::Isometry3d& X = Eigen::Isometry3d::Identity()) {
  ld::EstimatesWriter w(dir.string());
  for (std::int64_t k = 0; k < frames; ++k) {
    ld::PoseEstimate p;
    p.frame = k;
    p.T_ref_obj =
        X * ds.groundTruthPose(k, "stereo_left")->inverse() * *ds.groundTruthPose(k, "CrossArm");
    w.addPose(p);
    ld::PointEstimate q;
    q.frame = k;
    q.name = "Hole_RoadSide_CrossArm";
    q.p_m = ds.groundTruthPose(k, "stereo_left")->inverse() *
            *ds.groundTruthPoint(k, "Hole_RoadSide_CrossArm");
    w.addPoint(q);
  }
  ld::RunInfo info;
  info.object = "CrossArm";
  w.close(info);
}

}  // namespace

TEST(ReplayEvalCli, SampleRoundTripMeetsTheTrackerAccuracy) {
  const fs::path dir = linework::testing::testTempDir();
  const auto run = runLinework("replay " + kSample + " --object CrossArm --to 9 --rate max " +
                               "--find Hole_RoadSide_CrossArm --find-once --overlay --out " +
                               (dir / "run").string());
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("replayed 10 frames of " + kSample +
                                    " (stereo edge+klt + find Hole_RoadSide_CrossArm)"));
  EXPECT_THAT(run.output, HasSubstr("  tracked 10 of 10 frames\n"));
  EXPECT_TRUE(fs::exists(dir / "run" / "overlay" / "overlay_000009.png"));
  // poses.csv has the columns of `linework track`.
  EXPECT_EQ(readText(dir / "run" / "poses.csv").substr(0, 34),
            "frame,tx,ty,tz,qx,qy,qz,qw,status\n");

  const auto ev = runLinework("eval " + kSample + " --estimates " + (dir / "run").string() +
                              " --out " + (dir / "report").string());
  ASSERT_EQ(ev.status, 0) << ev.output;
  const auto j = report(dir / "report");
  SCOPED_TRACE(ev.output);
  EXPECT_EQ(j["poses"]["object"], "CrossArm");
  EXPECT_EQ(j["poses"]["ok"], 10);
  EXPECT_LE(j["poses"]["translation_mm"]["mean"].get<double>(), 1.0);
  EXPECT_LE(j["poses"]["translation_mm"]["max"].get<double>(), 3.0);
  EXPECT_LE(j["poses"]["rotation_deg"]["mean"].get<double>(), 0.3);
  // Drift: over 10 frames of a tracker whose per-frame error is ~1 mm, a trend of more
  // than 0.1 mm/frame would be 1 mm over the run, i.e. the size of the error itself.
  EXPECT_LE(std::abs(j["poses"]["drift"]["translation_mm_per_frame"].get<double>()), 0.1);
  // Find at the hole's ~1.6 m depth: stereo alone fixes depth to z^2 sqrt(2) sigma / (f b)
  // = 1.6^2 * 1.41 * 0.3 px / (554 px * 0.3 m) ~ 6.5 mm (find.hpp); 3 sigma.
  EXPECT_EQ(j["points"]["ok"], 1);
  EXPECT_LE(j["points"]["error_mm"]["max"].get<double>(), 3 * 6.5);
  for (const char* png : {"pose_errors.png", "pose_histogram.png", "point_errors.png"}) {
    EXPECT_GT(fs::file_size(dir / "report" / png), 1000u) << png;
  }
}

TEST(ReplayEvalCli, GroundTruthAgainstItselfIsZero) {
  const fs::path dir = linework::testing::testTempDir();
  writeTruthRun(dir / "truth", ld::Dataset::open(kSample), 21);
  const auto ev = runLinework("eval " + kSample + " --estimates " + (dir / "truth").string() +
                              " --out " + (dir / "report").string() + " --no-plots");
  ASSERT_EQ(ev.status, 0) << ev.output;
  const auto j = report(dir / "report");
  EXPECT_EQ(j["poses"]["ok"], 21);
  // Exactly zero up to the decimal round trip of poses.csv (17 significant digits of
  // ~1 m numbers and the quaternion re-normalisation: ~1e-16 m and rad).
  EXPECT_LE(j["poses"]["translation_mm"]["max"].get<double>(), 1e-9);
  EXPECT_LE(j["poses"]["rotation_deg"]["max"].get<double>(), 1e-9);
  EXPECT_LE(j["points"]["error_mm"]["max"].get<double>(), 1e-9);
  EXPECT_TRUE(j["motion_commands"].is_null());
}

TEST(ReplayEvalCli, SeveralRunsSideBySideWithAlignment) {
  // The truth, and the truth moved by a known rigid offset in the camera (10 mm, 2 deg): the
  // absolute errors see the offset, se3 alignment removes it, the RPE never sees it
  // (relative_pose_error.hpp: P = X Q cancels).
  const fs::path dir = linework::testing::testTempDir();
  const ld::Dataset ds = ld::Dataset::open(kSample);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.006, 0, 0.008);
  writeTruthRun(dir / "truth", ds, 21);
  writeTruthRun(dir / "moved", ds, 21, X);
  const std::string runs =
      " --estimates " + (dir / "truth").string() + " " + (dir / "moved").string() + " --out ";
  const auto raw = runLinework("eval " + kSample + runs + (dir / "raw").string() + " --no-plots");
  ASSERT_EQ(raw.status, 0) << raw.output;
  const auto r = report(dir / "raw");
  ASSERT_EQ(r["runs"].size(), 2u);
  EXPECT_EQ(r["runs"][1]["estimates"], (dir / "moved").string());
  EXPECT_EQ(r["runs"][1]["poses"]["alignment"]["method"], "none");
  // The rotation turns the ~1.4 m object position by 2 deg: ~49 mm, plus the 10 mm shift.
  EXPECT_GT(r["runs"][1]["poses"]["translation_mm"]["mean"].get<double>(), 20.0);
  EXPECT_NEAR(r["runs"][1]["poses"]["rotation_deg"]["mean"].get<double>(), 2.0, 1e-9);
  // Relative motions exact in both runs: rounding of poses.csv's 17 digits (~1e-16 m).
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(r["runs"][k]["poses"]["rpe"]["pairs"], 20);
    EXPECT_LE(r["runs"][k]["poses"]["rpe"]["translation_mm"]["max"].get<double>(), 1e-9);
  }
  // Each run's own report folder, and the side-by-side table.
  EXPECT_EQ(report(dir / "raw" / "run_2")["estimates"], (dir / "moved").string());
  EXPECT_THAT(raw.output, HasSubstr("run 2: " + (dir / "moved").string() + "\n"));
  EXPECT_THAT(raw.output,
              HasSubstr("\nrun" + std::string((dir / "moved").string().size() - 3, ' ') +
                        "     ok  t mean mm"));

  // se3: the offset comes back (X^-1: 2 deg) and the errors vanish; with plots, one plot
  // of both runs' errors.
  const auto al = runLinework("eval " + kSample + runs + (dir / "se3").string() + " --align se3");
  ASSERT_EQ(al.status, 0) << al.output;
  const auto a = report(dir / "se3")["runs"][1]["poses"];
  EXPECT_EQ(a["alignment"]["method"], "se3");
  EXPECT_NEAR(a["alignment"]["rotation_deg"].get<double>(), 2.0, 1e-9);
  EXPECT_LE(a["translation_mm"]["max"].get<double>(), 1e-6);
  EXPECT_LE(a["rotation_deg"]["max"].get<double>(), 1e-6);
  EXPECT_GT(fs::file_size(dir / "se3" / "translation_errors.png"), 1000u);
  EXPECT_GT(fs::file_size(dir / "se3" / "run_1" / "pose_errors.png"), 1000u);

  // Too few ok frames to align: the run is named when there are several.
  writeTruthRun(dir / "two", ds, 2);
  const auto few = runLinework("eval " + kSample + " --estimates " + (dir / "two").string() +
                               " --align sim3 --no-plots --out " + (dir / "few").string());
  EXPECT_EQ(few.status, 2);
  EXPECT_EQ(lastLine(few.output),
            "linework: --align sim3 needs at least 3 ok frames of 'CrossArm', got 2");
  const auto few2 = runLinework("eval " + kSample + " --estimates " + (dir / "truth").string() +
                                " " + (dir / "two").string() + " --align se3 --no-plots --out " +
                                (dir / "few").string());
  EXPECT_EQ(few2.status, 2);
  EXPECT_EQ(lastLine(few2.output),
            "linework: " + (dir / "two").string() +
                ": --align se3 needs at least 3 ok frames of 'CrossArm', got 2");
}

TEST(ReplayEvalCli, BadInputsSayWhatAndExitTwo) {
  const fs::path dir = linework::testing::testTempDir();
  const std::string out = " --out " + (dir / "run").string();
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"replay " + (dir / "none").string() + " --object CrossArm" + out,
       (dir / "none" / "dataset.yaml").string() + ": no dataset.yaml: not a Linework dataset"},
      {"replay " + kSample + out,
       "linework: nothing to replay: give --object NAME or --model FILE.cao (tracking) and/or "
       "--find FEATURE"},
      {"replay " + kSample + " --object CrossArm --from 5 --to 3" + out,
       "linework: --from and --to must satisfy 0 <= from <= to < 21 (got 5, 3)"},
      {"replay " + kSample + " --object CrossArm --to 21" + out,
       "linework: --from and --to must satisfy 0 <= from <= to < 21 (got 0, 21)"},
      {"replay " + kSample + " --object CrossArm --rate fast" + out,
       "linework: --rate must be max or a speed factor > 0 (1 = real time), got 'fast'"},
      {"replay " + kSample + " --object Crossarm" + out,
       "linework: --object: 'Crossarm' is not an object of " + std::string(LINEWORK_SOURCE_DIR) +
           "/models/scenes/pole_crossarm/environment.yaml"},
      {"replay " + kSample + " --object CrossArm --camera-name stereo_right" + out,
       "linework: frame 0: no ground truth of 'stereo_right' for the initial pose: give "
       "--init-pose "
       "FILE (T_cam_obj: 4x4 row-major in m, or a ViSP .0.pos)"},
      {"eval " + kSample + " --estimates " + (dir / "none").string() + out,
       (dir / "none" / "run.yaml").string() + ": no run.yaml: not a Linework run folder"},
      // The options are checked before any run is read.
      {"eval " + kSample + " --estimates " + (dir / "none").string() + " --delta 0" + out,
       "linework: --delta must be a whole number of frames >= 1, got 0"},
      {"eval " + kSample + " --estimates " + (dir / "none").string() + " --delta-m 0" + out,
       "linework: --delta-m must be a distance in metres > 0, got 0"},
      {"eval " + kSample + " --estimates " + (dir / "none").string() + " --delta 2 --delta-m 1" +
           out,
       "linework: give --delta or --delta-m, not both"},
      {"eval " + kSample + " --estimates " + (dir / "none").string() + " --align foo" + out,
       "linework: --align must be none, se3 or sim3, got 'foo'"},
      {"dataset import --format tiff" + out,
       "linework: --format must be sequence, euroc or rosbag, got 'tiff'"},
      {"dataset import --format sequence --left img.pgm --intrinsics 1,1,1,1" + out,
       "linework: --left: pattern 'img.pgm' must have exactly one integer conversion (e.g. "
       "Image_%04d.pgm)"},
      {"dataset import --format sequence --left img_%d.pgm --intrinsics 1,2,3" + out,
       "linework: --intrinsics must be fx,fy,cx,cy (pixels, fx and fy > 0), got '1,2,3'"},
      {"dataset import --format euroc" + out, "linework: --format euroc needs the EuRoC folder"},
  };
  for (const Case& c : cases) {
    const auto r = runLinework(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_EQ(lastLine(r.output), c.message) << c.args;
  }
  // A run folder is not overwritten by accident.
  fs::create_directories(dir / "run");
  linework::testing::writeText(dir / "run" / "poses.csv", "frame\n");
  const auto r = runLinework("replay " + kSample + " --object CrossArm" + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lastLine(r.output),
            "linework: " + (dir / "run").string() + ": already holds estimates (give --overwrite)");
}

TEST(DatasetImportCli, SequenceOfTheSampleImagesWithPoseFiles) {
  // The sample's left images as an image sequence with T_cam_obj pose files, imported as
  // a mono dataset with intrinsics.
  const fs::path dir = linework::testing::testTempDir();
  const ld::Dataset ds = ld::Dataset::open(kSample);
  for (int k = 0; k < 4; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "pose_%02d.txt", k);
    const Eigen::Isometry3d T =
        ds.groundTruthPose(k, "stereo_left")->inverse() * *ds.groundTruthPose(k, "CrossArm");
    std::ostringstream s;
    s.precision(17);
    s << T.matrix() << "\n";
    linework::testing::writeText(dir / "poses" / name, s.str());
  }
  const auto imp =
      runLinework("dataset import --format sequence --left " + kSample + "/left/%06d.png --poses " +
                  (dir / "poses").string() +
                  "/pose_%02d.txt --object CrossArm --intrinsics 554.3,554.3,319.5,239.5 "
                  "--last 3 --rate 5 --out " +
                  (dir / "seq").string());
  ASSERT_EQ(imp.status, 0) << imp.output;
  EXPECT_EQ(lastLine(imp.output),
            "imported 4 mono frames (0..3) with ground-truth poses to " + (dir / "seq").string());
  const ld::Dataset seq = ld::Dataset::open((dir / "seq").string());
  EXPECT_EQ(seq.loadFrame(2).left.data, ds.loadFrame(2).left.data);
  const auto again = runLinework("dataset import --format sequence --left " + kSample +
                                 "/left/%06d.png --intrinsics 554.3,554.3,319.5,239.5 --out " +
                                 (dir / "seq").string());
  EXPECT_EQ(again.status, 2);
  EXPECT_EQ(lastLine(again.output),
            "linework: " + (dir / "seq").string() + ": already holds a dataset (give --overwrite)");
}
