// `linework track` end to end: a short synthetic stereo dataset (linework dataset synth)
// tracked from its first frame's true pose, and the input errors the issue names (a
// missing image, a model that does not parse, an init pose that is not rigid).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/mesh.hpp>
#include <linework/vision/tracker_model.hpp>

#include "support/cli.hpp"

namespace {

using ::testing::HasSubstr;

using linework::testing::runLinework;

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::vector<double> numbers(const std::string& line) {
  std::vector<double> v;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, ',');) {
    try {
      v.push_back(std::stod(f));
    } catch (...) {
      v.push_back(NAN);
    }
  }
  return v;
}

Eigen::Isometry3d pose(const std::vector<double>& v, std::size_t at) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(v[at], v[at + 1], v[at + 2]);
  T.linear() = Eigen::Quaterniond(v[at + 6], v[at + 3], v[at + 4], v[at + 5]).toRotationMatrix();
  return T;
}

// A 9-frame synthetic stereo dataset (2 Hz over the 4 s default sweep), made once, and
// the true T_left_crossarm of each frame from its ground truth.
struct Data {
  std::filesystem::path dir;
  std::map<int, Eigen::Isometry3d> truth;
  std::string init_pose;
  std::string model;  // crossarm + insulators (vision::assemblyTrackerModel)
  static Data& get() {
    static Data d;
    return d;
  }
  ~Data() { std::filesystem::remove_all(dir); }

 private:
  Data() {
    dir = std::filesystem::temp_directory_path() /
          ("linework_track_cli_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    // The sequence is set-up, not the code under test (tests/datasets covers `dataset
    // synth`, leak checks included): its leak check is off. Under the ASan+UBSan suite with
    // two tests at a time, LeakSanitizer's own tracer crashed (signal 11) at the synth's
    // exit in both TrackCli tests of one .ci/run (2026-12-18) after the data were written.
    const auto r =
        runLinework("dataset synth --sweep default --rate 2 --out " + (dir / "seq").string(),
                    "ASAN_OPTIONS=detect_leaks=0");
    EXPECT_EQ(r.status, 0) << r.output;
    std::map<int, Eigen::Isometry3d> left, obj;
    const auto gt = lines((dir / "seq" / "groundtruth" / "poses.csv").string());
    for (std::size_t i = 1; i < gt.size(); ++i) {
      const auto comma = gt[i].find(',');
      const auto comma2 = gt[i].find(',', comma + 1);
      const std::string name = gt[i].substr(comma + 1, comma2 - comma - 1);
      const int frame = std::stoi(gt[i].substr(0, comma));
      const auto v = numbers(gt[i]);
      if (name == "stereo_left") left[frame] = pose(v, 2);
      if (name == "CrossArm") obj[frame] = pose(v, 2);
    }
    for (const auto& [k, T] : left) truth[k] = T.inverse() * obj[k];
    std::ostringstream m;
    m.precision(17);
    const Eigen::Matrix4d M = truth[0].matrix();
    for (int r = 0; r < 4; ++r)
      m << M(r, 0) << ' ' << M(r, 1) << ' ' << M(r, 2) << ' ' << M(r, 3) << '\n';
    model = (dir / "crossarm_assembly.cao").string();
    linework::models::writeCao(
        model,
        linework::vision::assemblyTrackerModel(
            linework::models::Environment::load("models/scenes/pole_crossarm/environment.yaml"),
            "CrossArm"));
    init_pose = (dir / "init_pose.txt").string();
    std::ofstream(init_pose) << m.str();
  }
};

const std::string kModel = "models/scenes/pole_crossarm/crossarm.cao";
const std::string kCalib = "models/robots/lw6_boom/stereo.yaml";

std::string baseArgs(const Data& d) {
  return "track --images " + (d.dir / "seq" / "left" / "%06d.png").string() + " --model " +
         d.model + " --init-pose " + d.init_pose + " --first 0 --last 8";
}

}  // namespace

TEST(TrackCli, TracksASyntheticStereoSequenceAndWritesPosesAndOverlays) {
  Data& d = Data::get();
  const auto out = (d.dir / "poses_stereo.csv").string();
  const auto overlay = (d.dir / "overlay");
  const auto r = runLinework(baseArgs(d) + " --right-images " +
                             (d.dir / "seq" / "right" / "%06d.png").string() + " --calib " +
                             kCalib + " --out " + out + " --overlay " + overlay.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("tracked 9 of 9 frames (stereo, edge+klt)"));
  const auto rows = lines(out);
  ASSERT_EQ(rows.size(), 10u);
  EXPECT_EQ(rows[0], "frame,tx,ty,tz,qx,qy,qz,qw,status");
  for (int k = 0; k <= 8; ++k) {
    const auto v = numbers(rows[k + 1]);
    EXPECT_EQ(static_cast<int>(v[0]), k);
    EXPECT_THAT(rows[k + 1], ::testing::EndsWith(",ok"));
    // Loose (5 mm): frames are 0.5 s apart here; the library test checks the 1 mm goal.
    const Eigen::Isometry3d T = pose(v, 1);
    EXPECT_LT((T.translation() - d.truth[k].translation()).norm(), 0.005) << "frame " << k;
    EXPECT_TRUE(std::filesystem::exists(overlay / ("overlay_00000" + std::to_string(k) + ".png")));
  }
}

TEST(TrackCli, TracksMonoWithIntrinsics) {
  Data& d = Data::get();
  const auto out = (d.dir / "poses_mono.csv").string();
  const auto r =
      runLinework(baseArgs(d) + " --intrinsics 554.2562584220407,554.2562584220407,319.5,239.5" +
                  " --features edge --out " + out);
  EXPECT_LE(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("(mono, edge)"));
  EXPECT_EQ(lines(out).size(), 10u);
}

TEST(TrackCli, MissingImageIsAClearError) {
  Data& d = Data::get();
  const auto out = (d.dir / "poses_missing.csv").string();
  const auto r = runLinework("track --images " + (d.dir / "seq" / "left" / "%06d.png").string() +
                             " --model " + kModel + " --init-pose " + d.init_pose +
                             " --first 0 --last 12 --calib " + kCalib + " --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("frame 9: image"));
  EXPECT_THAT(r.output, HasSubstr("000009.png' is missing"));
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(TrackCli, ModelThatDoesNotParseIsAClearError) {
  Data& d = Data::get();
  const auto bad = (d.dir / "bad.cao").string();
  std::ofstream(bad) << "V1\n3\n0 0 0\n1 0 0\n";
  const auto r =
      runLinework("track --images " + (d.dir / "seq" / "left" / "%06d.png").string() + " --model " +
                  bad + " --init-pose " + d.init_pose + " --first 0 --last 2 --calib " + kCalib +
                  " --out " + (d.dir / "x.csv").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("bad.cao:"));
}

TEST(TrackCli, InitPoseThatIsNotRigidIsAClearError) {
  Data& d = Data::get();
  const auto pose_file = (d.dir / "scaled_pose.txt").string();
  std::ofstream(pose_file) << "2 0 0 0\n0 1 0 0\n0 0 1 1\n0 0 0 1\n";
  const auto r =
      runLinework("track --images " + (d.dir / "seq" / "left" / "%06d.png").string() + " --model " +
                  kModel + " --init-pose " + pose_file + " --first 0 --last 2 --calib " + kCalib +
                  " --out " + (d.dir / "y.csv").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("scaled_pose.txt"));
  EXPECT_THAT(r.output, HasSubstr("rotation"));
}

TEST(TrackCli, PatternWithoutAFrameNumberIsRefused) {
  Data& d = Data::get();
  const auto r =
      runLinework("track --images img.png --model " + kModel + " --init-pose " + d.init_pose +
                  " --first 0 --last 2 --calib " + kCalib + " --out z.csv");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("exactly one integer conversion"));
}

TEST(TrackCli, InitCloudNeedsAStereoPair) {
  Data& d = Data::get();
  const auto r = runLinework(baseArgs(d) + " --intrinsics 554.2562584220407,554.2562584220407," +
                             "319.5,239.5 --init-cloud --out " + (d.dir / "c.csv").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--init-cloud needs a stereo pair (--right-images, --calib)"));
  EXPECT_FALSE(std::filesystem::exists(d.dir / "c.csv"));
}

// --init-cloud registers the first frame's pose to the stereo cloud (or, refused, says so
// and keeps the pose) and tracks from there: the same 5 mm bound as the stereo test above
// (the tracker's sub-pixel edges, not the cloud, set the tracked pose).
TEST(TrackCli, InitCloudRegistersTheFirstFrameAndTracks) {
  Data& d = Data::get();
  const auto out = (d.dir / "poses_cloud.csv").string();
  const auto r = runLinework("track --images " + (d.dir / "seq" / "left" / "%06d.png").string() +
                             " --right-images " + (d.dir / "seq" / "right" / "%06d.png").string() +
                             " --calib " + kCalib + " --model " + d.model + " --init-pose " +
                             d.init_pose + " --first 0 --last 2 --init-cloud --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("frame 0: "));
  EXPECT_THAT(r.output, HasSubstr("tracked 3 of 3 frames (stereo"));
  const auto rows = lines(out);
  ASSERT_EQ(rows.size(), 4u);
  for (int k = 0; k <= 2; ++k) {
    const Eigen::Isometry3d T = pose(numbers(rows[k + 1]), 1);
    EXPECT_LT((T.translation() - d.truth[k].translation()).norm(), 0.005) << "frame " << k;
  }
}

// ViSP's initial-pose files: the first frame's pose as a .0.pos pose vector, and from a
// .init file's model points with the pixels where they are (exact projections through
// the truth, printed to 1e-9 px, so the clicked pose is the truth to ~1e-9 of the range;
// PnP with exact pixels is exact). Both runs must track like the run from the 4x4
// matrix: the same frame-0 pose within 0.1 mm (tracking from starts 1e-9 m apart
// converges to the same minimum; 0.1 mm is 0.04 px at the 1.4 m range).
TEST(TrackCli, InitialPoseFromViSPPosAndInitFiles) {
  Data& d = Data::get();
  const std::string intrinsics = " --intrinsics 554.2562584220407,554.2562584220407,319.5,239.5";
  const auto reference = (d.dir / "poses_ref.csv").string();
  ASSERT_LE(runLinework(baseArgs(d) + intrinsics + " --features edge --out " + reference).status,
            1);
  const Eigen::Isometry3d T = d.truth.at(0);
  const Eigen::AngleAxisd aa(T.linear());
  const Eigen::Vector3d tu = aa.angle() * aa.axis();
  const auto pos = (d.dir / "init.0.pos").string();
  {
    std::ofstream out(pos);
    out.precision(17);
    out << T.translation().x() << "\n"
        << T.translation().y() << "\n"
        << T.translation().z() << "\n"
        << tu.x() << "\n"
        << tu.y() << "\n"
        << tu.z() << "\n";
  }
  const std::string images = "track --images " + (d.dir / "seq" / "left" / "%06d.png").string() +
                             " --model " + d.model + " --first 0 --last 8" + intrinsics +
                             " --features edge";
  const auto from_pos = (d.dir / "poses_pos.csv").string();
  auto r = runLinework(images + " --init-pose " + pos + " --out " + from_pos);
  ASSERT_LE(r.status, 1) << r.output;

  const linework::models::PinholeCamera camera(640, 480, 554.2562584220407, 554.2562584220407,
                                               319.5, 239.5);
  const auto cao = linework::models::readCao(d.model);
  ASSERT_GE(cao.points_m.size(), 8u);
  const auto init = (d.dir / "crossarm.init").string();
  std::ostringstream pixels;
  pixels.precision(12);
  {
    std::ofstream out(init);
    out.precision(17);
    out << "# 3D points of the crossarm assembly (m)\n8\n";
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d p = cao.points_m[static_cast<size_t>(i)];
      out << p.x() << " " << p.y() << " " << p.z() << "  # point " << i << "\n";
      const auto px = camera.project(T * p);
      ASSERT_TRUE(px.has_value());
      pixels << px->x() << "," << px->y() << " ";
    }
  }
  const auto from_init = (d.dir / "poses_init.csv").string();
  r = runLinework(images + " --init-points " + init + " --init-pixels '" + pixels.str() +
                  "' --out " + from_init);
  ASSERT_LE(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("initial pose from 8 clicked points, RMS "));
  const auto want = numbers(lines(reference)[1]);
  for (const auto& file : {from_pos, from_init}) {
    const auto got = numbers(lines(file)[1]);
    EXPECT_LT((pose(got, 1).translation() - pose(want, 1).translation()).norm(), 1e-4) << file;
  }

  // Clicks in the wrong order do not fit; a pose is required one way or the other.
  std::string shuffled = pixels.str();
  const auto first_space = shuffled.find(' ');
  shuffled = shuffled.substr(first_space + 1) + shuffled.substr(0, first_space);
  r = runLinework(images + " --init-points " + init + " --init-pixels '" + shuffled + "' --out " +
                  from_init);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("linework: --init-points " + init +
                                  " with --init-pixels: the clicks do not fit the points: "));
  r = runLinework(images + " --out " + from_init);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("linework: give the first frame's pose: --init-pose FILE, or "
                                  "--init-points FILE.init with --init-pixels"));
  r = runLinework(images + " --init-points " + init + " --init-pixels '1,2 3' --out " + from_init);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("linework: --init-pixels: '3' is not a pixel u,v"));
}
