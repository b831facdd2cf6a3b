// `linework tasks list|show|check` as a user meets it: exit statuses and the texts of
// bad sheets (nothing runs: exit 2 with file:line:column messages).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

#include "support/cli.hpp"
#include "support/files.hpp"

namespace {

using ::testing::HasSubstr;

using linework::testing::runLinework;

std::string sheet(const std::string& name, const std::string& text) {
  const auto path = linework::testing::testTempDir() / name;
  linework::testing::writeText(path, text);
  return path.string();
}

TEST(TasksCli, ListShowsTheShippedTasks) {
  const auto r = runLinework("tasks list --db tasks/sheets");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("InsertBolt  (4 commands)  Find -> MoveP -> MoveVF -> MoveFC"));
}

TEST(TasksCli, ShowPrintsTheTypedCommandTable) {
  const auto r = runLinework("tasks show InsertBolt --db tasks/sheets");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output,
              HasSubstr("InsertBolt (tasks/sheets/TaskOrder_InsertBolt.txt): 4 commands"));
  EXPECT_THAT(r.output, HasSubstr("MoveP -> MotionPlanner"));
  EXPECT_THAT(r.output, HasSubstr("velocity              5 cm/s  (0.05 m/s)"));
  EXPECT_THAT(r.output, HasSubstr("xyz [m] (0, 0, -0.115)"));
  EXPECT_THAT(r.output, HasSubstr("lateral_stiffness     0.5 N/mm  (500 N/m)"));
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("warning")));  // the IK is wired in
  const auto missing = runLinework("tasks show InsertNut --db tasks/sheets");
  EXPECT_EQ(missing.status, 2);
  EXPECT_THAT(
      missing.output,
      HasSubstr("linework: no task 'InsertNut' in tasks/sheets (no TaskOrder_InsertNut.txt); "
                "tasks: InsertBolt"));
}

// The shipped sheet passes every check, reachability by servo's IK included. The paper's
// MoveP line parses as it is (FALSH with a warning), but its target, written for the
// paper's robot and frames, is out of this arm's reach in the default scene: an error.
TEST(TasksCli, CheckAcceptsTheShippedSheetAndChecksThePapersMovePLine) {
  auto r = runLinework("tasks check tasks/sheets/TaskOrder_InsertBolt.txt");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output,
              HasSubstr("tasks/sheets/TaskOrder_InsertBolt.txt: ok, 4 commands, 0 warnings"));
  const std::string paper = sheet(
      "TaskOrder_Paper.txt",
      "Find/Hole/Hole_RoadSide_CrossArm/Manual\n"
      "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/0.000000/-0.000001/0.999999/"
      "41.198987/0.000003/-1.000000/-0.000001/-0.001019/1.000000/0.000003/0.000000/63.992144/0/0/"
      "0/1/FALSH\n");
  r = runLinework("tasks check " + paper);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output,
              HasSubstr(paper + ":2:179: warning: MoveP field 24 (obstacle_avoidance): "
                                "'FALSH' read as FALSE (the paper's spelling); write FALSE"));
  EXPECT_THAT(r.output, HasSubstr(paper + ":2:57: MoveP target (fields 8-23) is not reachable in "
                                          "frame 'Hole_RoadSide_CrossArm': unreachable"));
  EXPECT_THAT(r.output, HasSubstr(paper + ": 1 error; nothing would run"));
}

TEST(TasksCli, BadSheetsExitWith2AndEveryErrorWithItsLocation) {
  const std::string bad =
      sheet("TaskOrder_Bad.txt",
            "# a malformed line, an unknown command, a value out of range\n"
            "Wait//5\n"
            "Grab/RobotArm\n"
            "MoveVF/RobotArm/Hole_RoadSide_CrossArm/Adaptive/1.0/0.3/30/0/0.5/5/"
            "2/20000/40/10\n");
  const auto r = runLinework("tasks check " + bad);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(bad + ":2:6: empty field 2 (two '/' in a row)\n"));
  EXPECT_THAT(r.output,
              HasSubstr(bad + ":3:1: unknown command 'Grab' (known: Find, Gripper, MoveFC, "
                              "MoveP, MoveVF, MoveVehicle, Wait)\n"));
  EXPECT_THAT(r.output, HasSubstr(bad + ":4:76: MoveVF field 13 (max_velocity): 40 cm/s is out of "
                                        "range (0, 25] cm/s\n"));
  EXPECT_THAT(r.output, HasSubstr(bad + ": 3 errors; nothing would run"));
  const auto missing = runLinework("tasks check /nonexistent/TaskOrder_X.txt");
  EXPECT_EQ(missing.status, 2);
  EXPECT_THAT(missing.output,
              HasSubstr("/nonexistent/TaskOrder_X.txt: cannot read the task sheet"));
}

TEST(TasksCli, APluginAddsCommandsToCheck) {
  const std::string beep = sheet("TaskOrder_Beep.txt", "Beep/440/100\nWait/10\n");
  auto r = runLinework("tasks check " + beep);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr(":1:1: unknown command 'Beep'"));
  r = runLinework("tasks check " + beep + " --plugin " + LINEWORK_TEST_PLUGIN);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr(": ok, 2 commands, 0 warnings"));
  r = runLinework("tasks check " + beep + " --plugin /nonexistent/libfoo.so");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output,
              HasSubstr("linework: cannot load plugin '/nonexistent/libfoo.so': no such file"));
}

}  // namespace
