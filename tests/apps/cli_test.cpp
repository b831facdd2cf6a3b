// The `linework` executable as a user meets it: exit statuses and the first line
// of what it prints for bad input.
#include "support/cli.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <linework/calibration/calibration_file.hpp>

namespace {

using linework::testing::runLinework;

std::string tempFile(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "linework_cli_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

}  // namespace

TEST(Cli, HelpListsTheSubcommands) {
  const auto r = runLinework("--help");
  EXPECT_EQ(r.status, 0);
  for (const char* sub : {"models", "inspect"}) {
    EXPECT_NE(r.output.find(sub), std::string::npos) << sub << " missing from:\n" << r.output;
  }
  const auto m = runLinework("models --help");
  EXPECT_EQ(m.status, 0);
  EXPECT_NE(m.output.find("show"), std::string::npos);
  EXPECT_NE(m.output.find("import"), std::string::npos);
}

TEST(Cli, ShowSummarisesTheDefaultRobotAndScene) {
  const auto robot = runLinework("models show models/robots/lw6_boom/robot.yaml");
  EXPECT_EQ(robot.status, 0) << robot.output;
  EXPECT_NE(robot.output.find("lw6_boom"), std::string::npos) << robot.output;
  const auto scene = runLinework("models show models/scenes/pole_crossarm/environment.yaml");
  EXPECT_EQ(scene.status, 0) << scene.output;
  EXPECT_NE(scene.output.find("Hole_RoadSide_CrossArm"), std::string::npos) << scene.output;
}

TEST(Cli, BadFilesPrintFileAndLineAndExitWith2) {
  // YAML syntax error on line 3.
  const std::string broken = tempFile("broken.yaml", "version: 1\nname: x\narm: [unclosed\n");
  auto r = runLinework("models show " + broken);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output.rfind(broken + ":", 0), 0u) << r.output;
  // Neither kind of DB.
  const std::string neither = tempFile("neither.yaml", "version: 1\nname: x\n");
  r = runLinework("models show " + neither);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output, neither +
                          ":1:1: neither a Robot DB (no 'arm:' key) nor an Environment DB (no "
                          "'objects:' key)\n");
  // A file that does not exist.
  r = runLinework("models show /nonexistent/robot.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output, "/nonexistent/robot.yaml: cannot open file\n");
}

TEST(Cli, BadArgumentsExitWith2) {
  EXPECT_EQ(runLinework("").status, 2);
  EXPECT_EQ(runLinework("no-such-command").status, 2);
  EXPECT_EQ(runLinework("models show").status, 2);
  EXPECT_EQ(runLinework("models import x.obj").status, 2);  // --out is required
}

TEST(Cli, InspectLocatesTheHoleInBothImages) {
  const auto r = runLinework("inspect");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Hole_RoadSide_CrossArm"), std::string::npos) << r.output;
  // The default set-up is meant to show the hole to both cameras.
  EXPECT_NE(r.output.find("left camera sees the hole at  pixel"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("right camera sees the hole at pixel"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("OUTSIDE"), std::string::npos) << r.output;
}

TEST(Cli, RenderWritesAPngAndRefusesBadViews) {
  const auto dir = std::filesystem::temp_directory_path() / "linework_cli_test";
  std::filesystem::create_directories(dir);
  const std::string png = (dir / "overview.png").string();
  std::filesystem::remove(png);
  const auto r = runLinework("render --width 160 --height 120 --out " + png);
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(std::filesystem::exists(png));
  // A PNG starts with its 8-byte signature; width and height are in the IHDR chunk.
  std::ifstream in(png, std::ios::binary);
  unsigned char head[24] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  EXPECT_EQ(head[1], 'P');
  EXPECT_EQ((head[16] << 24) | (head[17] << 16) | (head[18] << 8) | head[19], 160);
  EXPECT_EQ((head[20] << 24) | (head[21] << 16) | (head[22] << 8) | head[23], 120);
  EXPECT_EQ(runLinework("render --view nowhere --out " + png).status, 2);
}

TEST(Cli, DatasetSynthThenShow) {
  const auto dir = std::filesystem::temp_directory_path() / "linework_cli_test" / "synth";
  std::filesystem::remove_all(dir);
  const std::string traj = tempFile("traj.csv", "time_s,joint_1\n0,0\n0.2,0.01\n");
  const auto w =
      runLinework("dataset synth --trajectory " + traj + " --rate 10 --out " + dir.string());
  ASSERT_EQ(w.status, 0) << w.output;
  const auto s = runLinework("dataset show " + dir.string());
  ASSERT_EQ(s.status, 0) << s.output;
  EXPECT_NE(s.output.find("3 frames, 640x480x3, stereo"), std::string::npos) << s.output;
  // Writing again without --overwrite is refused; a folder that is no dataset is bad input.
  EXPECT_NE(runLinework("dataset synth --trajectory " + traj + " --out " + dir.string()).status, 0);
  const auto bad = runLinework("dataset show " + (dir / "left").string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.output, (dir / "left" / "dataset.yaml").string() +
                            ": no dataset.yaml: not a Linework dataset\n");
}

TEST(Cli, TriangulateRecoversProjectedPointsAndNamesBadLines) {
  const std::string calib = "models/robots/lw6_boom/stereo.yaml";
  const auto rig = linework::calibration::readStereoCalibration(calib).rig;
  // Points about 1-2 m in front of the left camera, projected exactly (no noise).
  const std::vector<Eigen::Vector3d> truth = {
      {0.05, -0.02, 1.2}, {-0.2, 0.1, 1.6}, {0.3, 0.05, 2.0}, {0.0, 0.0, 1.0}};
  std::ostringstream csv;
  csv.precision(17);
  csv << "u_left,v_left,u_right,v_right\n";
  for (const auto& p : truth) {
    const auto l = rig.left.project(p);
    const auto r = rig.right.project(rig.T_right_left() * p);
    ASSERT_TRUE(l && r);
    csv << l->x() << "," << l->y() << "," << r->x() << "," << r->y() << "\n";
  }
  const std::string pixels = tempFile("pairs.csv", csv.str());
  const std::string out = tempFile("points.csv", "");
  const auto r =
      runLinework("triangulate --calib " + calib + " --pixels " + pixels + " --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "x_m,y_m,z_m,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,reprojection_px,status");
  for (const auto& p : truth) {
    ASSERT_TRUE(std::getline(in, line));
    double v[10];
    char status[32] = {};
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%31s", &v[0],
                          &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7], &v[8], &v[9], status),
              11)
        << line;
    // Exact projections printed with 17 digits: the triangulation is exact to the
    // undistortion tolerance (1e-9 px, about 2e-12 rad at f = 554 px), i.e. nm at 2 m.
    EXPECT_LT((Eigen::Vector3d(v[0], v[1], v[2]) - p).norm(), 1e-8) << line;
    EXPECT_GT(v[8], 0.0) << "cov_zz is positive";
    EXPECT_LT(v[9], 1e-6) << "reprojection error";
    EXPECT_STREQ(status, "ok");
  }
  const std::string bad = tempFile("bad.csv", "1,2,3,4\n1,2,x,4\n");
  const auto b = runLinework("triangulate --calib " + calib + " --pixels " + bad + " --out " + out);
  EXPECT_EQ(b.status, 2);
  EXPECT_EQ(b.output,
            bad + ":2: expected u_left,v_left,u_right,v_right (four numbers), got '1,2,x,4'\n");
}

// Issue 23: a result already in --out is kept, the same way by every command that
// writes a folder of results, until --overwrite is given. The check comes before any work
// (here nothing else is valid: no dataset, no run), so the texts are the whole output.
TEST(Cli, EveryCommandKeepsAnEarlierResultWithoutOverwrite) {
  const auto dir = std::filesystem::temp_directory_path() / "linework_cli_test" / "kept";
  std::filesystem::create_directories(dir);
  for (const char* name : {"report.json", "summary.json", "run.yaml"}) {
    std::ofstream(dir / name) << "{}\n";
  }
  const std::string out = dir.string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"run tasks/sheets/TaskOrder_InsertBolt.txt --out " + out, "a run report"},
      {"eval datasets/samples/default_sweep --estimates " + out + " --out " + out,
       "an evaluation report"},
      {"tune-vf --gains constant:1 --trials 1 --out " + out, "a tune-vf result"},
      {"replay datasets/samples/default_sweep --object CrossArm --out " + out, "estimates"},
  };
  for (const auto& [args, what] : cases) {
    const auto r = runLinework(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_EQ(r.output, "linework: " + out + ": already holds " + what + " (give --overwrite)\n")
        << args;
  }
  // The files are untouched.
  std::ifstream in(dir / "report.json");
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "{}");
}
