// `linework tasks teach`: jogging the simulated arm moves the recorded MoveP target by the
// jog, the recorded line checks against the DBs, --append keeps the sheet valid (or leaves
// it unchanged), and bad jogs are refused with their text before anything moves.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli.hpp"
#include "support/files.hpp"

namespace {

using linework::testing::runLinework;
using ::testing::HasSubstr;

// The 16 numbers of the MoveP line printed by teach (fields 8-23).
std::vector<double> target(const std::string& output) {
  const auto at = output.find("MoveP/RobotArm/");
  EXPECT_NE(at, std::string::npos) << output;
  std::string line = output.substr(at, output.find('\n', at) - at);
  std::vector<std::string> fields;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, '/');) fields.push_back(f);
  std::vector<double> m;
  for (int k = 7; k < 23 && k < int(fields.size()); ++k) m.push_back(std::stod(fields[k]));
  EXPECT_EQ(m.size(), 16u) << line;
  return m;
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(TasksTeach, AJogMovesTheRecordedTargetByTheJog) {
  const auto r0 = runLinework("tasks teach");
  ASSERT_EQ(r0.status, 0) << r0.output;
  const auto r1 = runLinework("tasks teach --jog 'z+1cm,x-5mm'");
  ASSERT_EQ(r1.status, 0) << r1.output;
  const auto a = target(r0.output), b = target(r1.output);
  // Tool-frame jogs: z along the tool axis (= the hole axis for the shipped state, whose
  // tool axes are the hole's to within the 1.6 mm / small-angle offset of the DB state),
  // so the translation column moves by R * (-0.5, 0, 1) cm. The recorded pose is the FK of
  // the measured joints after a 1 s hold: the sim servo (10 Hz, gravity feed-forward)
  // settles to micrometres, and the line prints cm to 4 decimals (1 um): 0.01 mm bound.
  for (int r = 0; r < 3; ++r) {
    const double expected = a[4 * r + 3] + a[4 * r + 0] * -0.5 + a[4 * r + 2] * 1.0;
    EXPECT_NEAR(b[4 * r + 3], expected, 1e-3) << "row " << r << "\n" << r1.output;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(b[4 * r + c], a[4 * r + c], 2e-6);
  }
}

TEST(TasksTeach, AppendKeepsTheSheetValid) {
  const auto dir = linework::testing::testTempDir();
  const std::string sheet = (dir / "TaskOrder_Taught.txt").string();
  linework::testing::writeText(sheet, "Find/Hole/Hole_RoadSide_CrossArm/Auto\n");
  const auto r = runLinework("tasks teach --jog 'rz+5deg' --append " + sheet);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string text = readText(sheet);
  EXPECT_THAT(text, HasSubstr("Find/Hole/Hole_RoadSide_CrossArm/Auto\n# taught by linework tasks "
                              "teach\nMoveP/RobotArm/"));
  const auto c = runLinework("tasks check " + sheet);
  EXPECT_EQ(c.status, 0) << c.output;
  EXPECT_THAT(c.output, HasSubstr("ok, 2 commands"));
}

TEST(TasksTeach, AppendToABrokenSheetLeavesItUnchanged) {
  const auto dir = linework::testing::testTempDir();
  const std::string sheet = (dir / "TaskOrder_Broken.txt").string();
  const std::string before = "Find/Hole/NoSuchHole/Auto\n";
  linework::testing::writeText(sheet, before);
  const auto r = runLinework("tasks teach --append " + sheet);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(sheet + ":1:"));
  EXPECT_THAT(
      r.output,
      HasSubstr(sheet + ": the sheet would not check with the taught line; left unchanged"));
  EXPECT_EQ(readText(sheet), before);
}

TEST(TasksTeach, BadJogsAreRefusedBeforeAnythingMoves) {
  struct Case {
    std::string jog, message;
  };
  const std::vector<Case> cases = {
      {"q+1cm", "linework: jog 'q+1cm': unknown axis 'q' (x, y, z, rx, ry, rz)"},
      {"z1cm", "linework: jog 'z1cm': a sign (+ or -) must follow the axis"},
      {"z+cm", "linework: jog 'z+cm': no number after the sign"},
      {"z+1deg", "linework: jog 'z+1deg': a translation needs a unit mm, cm or m (got 'deg')"},
      {"rx+5cm", "linework: jog 'rx+5cm': a rotation needs the unit deg (got 'cm')"},
      {"x+80cm", "linework: jog 'x+80cm': one jog moves at most 50 cm"},
  };
  for (const Case& c : cases) {
    const auto r = runLinework("tasks teach --jog '" + c.jog + "'");
    EXPECT_EQ(r.status, 2) << c.jog << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message));
    EXPECT_THAT(r.output, ::testing::Not(HasSubstr("start:"))) << "moved before refusing";
  }
  const auto f = runLinework("tasks teach --frame NoSuchFrame");
  EXPECT_EQ(f.status, 2);
  EXPECT_THAT(f.output, HasSubstr("--frame 'NoSuchFrame' is not an object or feature of"));
}

TEST(TasksTeach, InteractiveJogsAndRecords) {
  const auto input = linework::testing::testTempDir() / "teach_input.txt";
  linework::testing::writeText(input, "z+1cm\nbogus\npose\nrecord\nquit\n");
  const auto r = runLinework("tasks teach --interactive < " + input.string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("jog 'bogus': unknown axis 'bogus'"));
  // `pose` after z+1cm: the start's z plus 1 cm (the start is printed first).
  double x = 0, y = 0, z = 0;
  const auto at = r.output.find("start: tool in Hole_RoadSide_CrossArm: (");
  ASSERT_NE(at, std::string::npos) << r.output;
  ASSERT_EQ(std::sscanf(r.output.c_str() + at,
                        "start: tool in Hole_RoadSide_CrossArm: (%lf, %lf, %lf)", &x, &y, &z),
            3);
  char expected[128];
  std::snprintf(expected, sizeof expected, "tool in Hole_RoadSide_CrossArm: (%.2f, %.2f, %.2f) cm",
                x, y + 0.0, z + 1.0);
  EXPECT_THAT(r.output, HasSubstr(expected));
  EXPECT_THAT(r.output, HasSubstr("MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/"));
}

}  // namespace
