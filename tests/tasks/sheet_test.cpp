// Task sheets: lexing, typing against the schemas and the DBs, the shipped InsertBolt
// sheet, and the error texts a user sees.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/tasks/registry.hpp>
#include <linework/tasks/sheet.hpp>

#include "support/files.hpp"

namespace {

using ::testing::HasSubstr;
using namespace linework;
using tasks::CommandTable;

constexpr const char* kRobot = "models/robots/lw6_boom/robot.yaml";
constexpr const char* kScene = "models/scenes/pole_crossarm/environment.yaml";
constexpr const char* kSheet = "tasks/sheets/TaskOrder_InsertBolt.txt";
// The paper's MoveP line (section IV-B-2), verbatim.
constexpr const char* kPaperMoveP =
    "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/0.000000/-0.000001/0.999999/"
    "41.198987/0.000003/-1.000000/-0.000001/-0.001019/1.000000/0.000003/0.000000/63.992144/0/"
    "0/0/1/FALSH";
constexpr const char* kMoveVF =
    "MoveVF/RobotArm/Hole_RoadSide_CrossArm/Adaptive/1.0/0.3/30/0/0.5/5/2/20000/2/10";
constexpr const char* kMoveFC =
    "MoveFC/RobotArm/Hole_RoadSide_CrossArm/10/20/30/1/3/5/15000/2/1.0/0.5/0.2/50";

const tasks::SheetContext& context() {
  static const tasks::SheetContext c = tasks::SheetContext::load(kRobot, kScene);
  return c;
}
const tasks::CommandRegistry& registry() {
  static const tasks::CommandRegistry r = tasks::CommandRegistry::withBuiltins();
  return r;
}
CommandTable build(const std::string& text, const tasks::SheetContext& c = context()) {
  return tasks::buildCommandTable(text, "s.txt", registry(), c);
}
std::vector<std::string> errors(const CommandTable& t) {
  std::vector<std::string> e;
  for (const auto& d : t.diagnostics)
    if (d.severity == tasks::Severity::Error) e.push_back(d.str());
  return e;
}
// The only error of `text`; fails the test when there is not exactly one.
std::string oneError(const std::string& text, const tasks::SheetContext& c = context()) {
  const auto e = errors(build(text, c));
  EXPECT_EQ(e.size(), 1u) << build(text, c).diagnosticsText();
  return e.empty() ? std::string() : e.front();
}

TEST(Lexer, CommentsBlanksCrLfAndColumns) {
  const auto sheet = tasks::lexSheet(
      "# a comment\n\n   \t\nWait/10   # trailing comment\r\n  Gripper / RobotArm /Open\n", "f");
  EXPECT_TRUE(sheet.diagnostics.empty());
  ASSERT_EQ(sheet.lines.size(), 2u);
  EXPECT_EQ(sheet.lines[0].where.line, 4);
  EXPECT_EQ(sheet.lines[0].text, "Wait/10");
  ASSERT_EQ(sheet.lines[1].fields.size(), 3u);
  EXPECT_EQ(sheet.lines[1].where.line, 5);
  EXPECT_EQ(sheet.lines[1].fields[0].text, "Gripper");
  EXPECT_EQ(sheet.lines[1].fields[0].column, 3);
  EXPECT_EQ(sheet.lines[1].fields[1].text, "RobotArm");
  EXPECT_EQ(sheet.lines[1].fields[1].column, 13);
  EXPECT_EQ(sheet.lines[1].fields[2].column, 23);
}

TEST(Lexer, EmptyFieldsAndControlCharactersAreErrors) {
  auto s = tasks::lexSheet("Wait//10\nWait/10/\n/x\nWa\x01it/3\n", "f");
  ASSERT_EQ(s.diagnostics.size(), 4u);
  EXPECT_EQ(s.diagnostics[0].str(), "f:1:6: empty field 2 (two '/' in a row)");
  EXPECT_EQ(s.diagnostics[1].str(), "f:2:9: empty field 3 (a '/' ends the line)");
  EXPECT_EQ(s.diagnostics[2].str(), "f:3:1: empty command name before '/'");
  EXPECT_EQ(s.diagnostics[3].str(), "f:4:3: control character 0x01 in a command line");
  EXPECT_TRUE(s.lines.empty());
}

TEST(Sheet, ThePapersMovePLineParsesAsItIs) {
  const CommandTable t = build(kPaperMoveP);
  ASSERT_TRUE(t.ok()) << t.diagnosticsText();
  ASSERT_EQ(t.commands.size(), 1u);
  const auto& m = t.commands[0];
  EXPECT_EQ(m.command, "MoveP");
  EXPECT_EQ(m.agent, "MotionPlanner");
  EXPECT_EQ(m.word("arm"), "RobotArm");
  EXPECT_EQ(m.word("frame"), "Hole_RoadSide_CrossArm");
  // Unit conversions are exact decimal scalings: compare to the double rounding.
  EXPECT_DOUBLE_EQ(m.number("velocity"), 0.05);
  EXPECT_DOUBLE_EQ(m.number("angular_velocity"), 10 * std::numbers::pi / 180);
  EXPECT_DOUBLE_EQ(m.number("sampling_time"), 0.1);
  EXPECT_EQ(m.word("control"), "Position");
  EXPECT_FALSE(m.flag("obstacle_avoidance"));
  const Eigen::Vector3d t_m = m.pose("target").translation();
  EXPECT_NEAR(t_m.x(), 0.41198987, 1e-15);
  EXPECT_NEAR(t_m.y(), -0.00001019, 1e-15);
  EXPECT_NEAR(t_m.z(), 0.63992144, 1e-15);
  // The printed rotation is orthonormal to ~1e-6 (six decimals); the nearest rotation
  // differs from it by about that much.
  EXPECT_NEAR(m.pose("target").linear()(0, 2), 1.0, 2e-6);
  EXPECT_NEAR(m.pose("target").linear()(1, 1), -1.0, 2e-6);
  EXPECT_TRUE(models::isRotation(m.pose("target").linear(), 1e-12));
  // FALSH is a warning, and so is the missing IK.
  ASSERT_EQ(t.warningCount(), 2u) << t.diagnosticsText();
  EXPECT_THAT(t.diagnosticsText(),
              HasSubstr("s.txt:1:1: warning: MoveP target reachability not checked: no inverse "
                        "kinematics in this context"));
  EXPECT_THAT(t.diagnosticsText(),
              HasSubstr("s.txt:1:179: warning: MoveP field 24 (obstacle_avoidance): 'FALSH' read "
                        "as FALSE (the paper's spelling); write FALSE"));
}

TEST(Sheet, TheShippedInsertBoltSheetIsFindMovePMoveVFMoveFC) {
  const CommandTable t = tasks::loadCommandTable(kSheet, registry(), context());
  EXPECT_EQ(t.task, "InsertBolt");
  ASSERT_EQ(t.commands.size(), 4u);
  EXPECT_EQ(t.errorCount(), 0u);
  EXPECT_EQ(t.warningCount(), 1u) << t.diagnosticsText();  // only: IK not wired here
  const char* names[] = {"Find", "MoveP", "MoveVF", "MoveFC"};
  const char* agents[] = {"VisionSystem", "MotionPlanner", "ArmController", "ArmController"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(t.commands[i].command, names[i]);
    EXPECT_EQ(t.commands[i].agent, agents[i]);
  }
  const auto& vf = t.commands[2];
  EXPECT_DOUBLE_EQ(vf.number("approach"), 0.02);
  EXPECT_DOUBLE_EQ(vf.number("timeout"), 30.0);
  EXPECT_DOUBLE_EQ(vf.number("max_velocity"), 0.02);
  const auto& fc = t.commands[3];
  EXPECT_DOUBLE_EQ(fc.number("depth"), 0.02);
  EXPECT_DOUBLE_EQ(fc.number("lateral_stiffness"), 500.0);  // 0.5 N/mm
  EXPECT_DOUBLE_EQ(fc.number("spiral_radius"), 0.003);
}

// The MoveP target puts the bolt tip 5 cm before the hole entry (MoveVF then brings it to
// 2 cm), on the hole axis and pointing in, and the arm reaches it: a damped least-squares IK from
// the shipped state converges within the joint limits.
TEST(Sheet, TheInsertBoltMovePTargetIsFiveCentimetresBeforeTheHoleAndReachable) {
  const CommandTable t = tasks::loadCommandTable(kSheet, registry(), context());
  const auto& movep = t.commands[1];
  const auto& env = *context().environment;
  const models::Kinematics kin(*context().robot);
  const Eigen::VectorXd q0 = kin.armPositions(context().robot->state);
  const Eigen::Isometry3d T_tool_tip = kin.fk(q0, "tool").inverse() * kin.fk(q0, "bolt_tip");
  const Eigen::Isometry3d T_world_hole = env.worldPose("Hole_RoadSide_CrossArm");
  const Eigen::Isometry3d T_world_tool = T_world_hole * movep.pose("target");
  const Eigen::Isometry3d T_world_tip = T_world_tool * T_tool_tip;
  // Decimal inputs, a few products: exact to ~1e-15 m.
  EXPECT_LT((T_world_tip.translation() - Eigen::Vector3d(0.95, 0.0, 0.6)).norm(), 1e-12);
  EXPECT_LT((T_world_tip.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  const Eigen::Vector3d tip_in_hole = T_world_hole.inverse() * T_world_tip.translation();
  EXPECT_NEAR(tip_in_hole.z(), -0.05, 1e-12);
  EXPECT_NEAR(tip_in_hole.head<2>().norm(), 0.0, 1e-12);

  // IK by damped least squares on the pose error (position m, rotation vector rad).
  const Eigen::Isometry3d T_base_tool =
      kin.worldBase(kin.platformPositions(context().robot->state)).inverse() * T_world_tool;
  Eigen::VectorXd q = q0;
  Eigen::Matrix<double, 6, 1> e;
  for (int it = 0; it < 200; ++it) {
    const Eigen::Isometry3d T = kin.fk(q, "tool");
    e.head<3>() = T_base_tool.translation() - T.translation();
    e.tail<3>() = models::toRotationVector(T_base_tool.linear() * T.linear().transpose());
    if (e.norm() < 1e-10) break;
    const auto J = kin.jacobian(q, "tool");
    const Eigen::MatrixXd JJt = J * J.transpose() + 1e-6 * Eigen::MatrixXd::Identity(6, 6);
    q += J.transpose() * JJt.ldlt().solve(e);
  }
  EXPECT_LT(e.norm(), 1e-9);
  const auto joints = kin.armJointNames();
  for (int i = 0; i < q.size(); ++i) {
    const auto* j = context().robot->findJoint(joints[static_cast<std::size_t>(i)]);
    EXPECT_GE(q[i], j->position_lower) << j->name;
    EXPECT_LE(q[i], j->position_upper) << j->name;
  }
}

TEST(Sheet, UnknownCommandSuggestsTheNearestName) {
  EXPECT_EQ(oneError("Wait/1\n  MoveQ/RobotArm\n"),
            "s.txt:2:3: unknown command 'MoveQ'; did you mean 'MoveP'? (known: Find, Gripper, "
            "MoveFC, MoveP, MoveVF, MoveVehicle, Wait)");
  EXPECT_EQ(oneError("Teleport/x"),
            "s.txt:1:1: unknown command 'Teleport' (known: Find, Gripper, MoveFC, MoveP, MoveVF, "
            "MoveVehicle, Wait)");
}

TEST(Sheet, WrongFieldCountsSayHowManyAndWhere) {
  EXPECT_EQ(oneError("Gripper/RobotArm"),
            "s.txt:1:17: Gripper takes 2 fields after the command name, found 1 (usage: "
            "Gripper/arm/Open|Close)");
  EXPECT_EQ(oneError("Gripper/RobotArm/Open/now"),
            "s.txt:1:23: Gripper takes 2 fields after the command name, found 3 (usage: "
            "Gripper/arm/Open|Close)");
  EXPECT_THAT(oneError("MoveP/RobotArm/world/5/10/100/Position/1/0/0/0/FALSE"),
              HasSubstr("s.txt:1:53: MoveP takes 23 fields after the command name, found 11"));
  EXPECT_THAT(oneError("MoveVehicle/Vehicle"),
              HasSubstr("MoveVehicle takes at least 3 fields after the command name, found 1"));
}

TEST(Sheet, ValuesOutOfRangeOrNotNumbersAreErrorsAtTheirColumn) {
  EXPECT_EQ(oneError("Wait/-5"),
            "s.txt:1:6: Wait field 2 (duration): -5 ms is out of range [0, "
            "3600000] ms");
  EXPECT_EQ(oneError("Wait/1.5"),
            "s.txt:1:6: Wait field 2 (duration): '1.5' is not a whole number");
  EXPECT_EQ(oneError("Wait/ten"), "s.txt:1:6: Wait field 2 (duration): 'ten' is not a number");
  EXPECT_EQ(oneError("Wait/nan"), "s.txt:1:6: Wait field 2 (duration): 'nan' is not a number");
  const std::string fast =
      "MoveP/RobotArm/world/500/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/0/0/0/0/1/FALSE";
  EXPECT_EQ(oneError(fast),
            "s.txt:1:22: MoveP field 4 (velocity): 500 cm/s is out of range (0, "
            "100] cm/s");
  const std::string zero_speed = kMoveVF;
  std::string vf = zero_speed;
  vf.replace(vf.rfind("/2/10"), 5, "/0/10");
  EXPECT_EQ(oneError(vf),
            "s.txt:1:76: MoveVF field 13 (max_velocity): 0 cm/s is out of range (0, "
            "25] cm/s");
}

TEST(Sheet, NamesAreCheckedAgainstTheRobotAndEnvironmentDBs) {
  EXPECT_EQ(oneError("Gripper/LeftArm/Open"),
            "s.txt:1:9: Gripper field 2 (arm): unknown arm 'LeftArm'; the Robot DB 'lw6_boom' has "
            "one arm: RobotArm (or lw6_boom)");
  EXPECT_EQ(oneError("Gripper/RobotArm/open"),
            "s.txt:1:18: Gripper field 3 (action): 'open' is not one of Open, Close (spelling is "
            "case-sensitive: write 'Open')");
  EXPECT_EQ(oneError("MoveP/RobotArm/Hole_Nowhere/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/0/0/0/0/"
                     "1/FALSE"),
            "s.txt:1:16: MoveP field 3 (frame): unknown frame 'Hole_Nowhere': not 'world', an "
            "object or feature of the Environment DB 'pole_crossarm', nor a link or frame of the "
            "Robot DB 'lw6_boom'");
  // A robot frame is a valid instruction frame.
  EXPECT_TRUE(build("MoveP/RobotArm/base_link/5/10/100/Position/1/0/0/50/0/1/0/0/0/0/1/50/0/0/0/1/"
                    "FALSE")
                  .ok());
  std::string vf = kMoveVF;
  vf.replace(vf.find("Hole_RoadSide_CrossArm"), 22, "Pole_Top");
  EXPECT_EQ(oneError(vf), "s.txt:1:17: MoveVF field 3 (target): 'Pole_Top' is a point, not a hole");
  EXPECT_THAT(oneError("Find/Hole/Hole_Missing/Auto"),
              HasSubstr("s.txt:1:11: Find field 3 (target): no feature 'Hole_Missing' in the "
                        "Environment DB 'pole_crossarm'"));
  EXPECT_EQ(oneError("Find/Object/Hole_RoadSide_CrossArm/Auto"),
            "s.txt:1:13: Find field 3 (target): no object 'Hole_RoadSide_CrossArm' in the "
            "Environment DB 'pole_crossarm'");
  EXPECT_TRUE(build("Find/Bolt/bolt_tip/Auto\nFind/Object/CrossArm/Manual").ok());
  // Without DBs the checks that need them fail instead of passing silently.
  EXPECT_EQ(oneError("Gripper/RobotArm/Open", tasks::SheetContext{}),
            "s.txt:1:9: Gripper field 2 (arm): no Robot DB to check the arm 'RobotArm' against");
}

TEST(Sheet, ABadTargetMatrixNamesTheNumber) {
  // Entry 9 (row 3, column 1) breaks the rotation; the rotation is reported at the
  // matrix's first number.
  EXPECT_THAT(
      oneError("MoveP/RobotArm/world/5/10/100/Position/1/0/0/0/0/1/0/0/0.5/0/1/0/0/0/0/1/FALSE"),
      HasSubstr("s.txt:1:40: MoveP fields 8-23 (target, a 4x4 matrix with the translation in cm): "
                "4x4 value"));
  EXPECT_EQ(
      oneError("MoveP/RobotArm/world/5/10/100/Position/1/0/0/0/0/1/0/x/0/0/1/0/0/0/0/1/FALSE"),
      "s.txt:1:54: MoveP field 15 (target value 8 of 16): 'x' is not a number");
  EXPECT_EQ(
      oneError("MoveP/RobotArm/world/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/0/0/0/0/1/MAYBE"),
      "s.txt:1:72: MoveP field 24 (obstacle_avoidance): 'MAYBE' is not TRUE or FALSE");
}

TEST(Sheet, AnUnreachableMovePTargetIsAnErrorWithTheReason) {
  tasks::SheetContext c = context();
  std::string seen_frame;
  Eigen::Isometry3d seen_pose;
  c.reachable = [&](const std::string& arm, const Eigen::Isometry3d& T,
                    const std::string& frame) -> std::optional<std::string> {
    EXPECT_EQ(arm, "RobotArm");
    seen_frame = frame;
    seen_pose = T;
    if (T.translation().norm() > 1.0) return std::string("beyond the arm's reach (1.55 m)");
    return std::nullopt;
  };
  const std::string near =
      "MoveP/RobotArm/world/5/10/100/Position/1/0/0/50/0/1/0/0/0/0/1/50/0/0/0/1/FALSE";
  const CommandTable ok = build(near, c);
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(ok.warningCount(), 0u) << ok.diagnosticsText();
  EXPECT_EQ(seen_frame, "world");
  EXPECT_NEAR(seen_pose.translation().x(), 0.5, 1e-15);
  EXPECT_EQ(oneError("MoveP/RobotArm/world/5/10/100/Position/1/0/0/300/0/1/0/0/0/0/1/50/0/0/0/1/"
                     "FALSE",
                     c),
            "s.txt:1:40: MoveP target (fields 8-23) is not reachable in frame 'world': beyond the "
            "arm's reach (1.55 m)");
}

TEST(Sheet, MoveVFAndMoveFCCrossFieldChecks) {
  std::string vf = kMoveVF;  // Adaptive with lambda_inf >= lambda_0
  vf.replace(vf.find("/1.0/0.3/"), 9, "/0.3/1.0/");
  EXPECT_EQ(oneError(vf),
            "s.txt:1:53: MoveVF field 6 (lambda_inf): an adaptive gain needs "
            "lambda_inf < lambda_0 (1.0 >= 0.3)");
  std::string constant = kMoveVF;
  constant.replace(constant.find("Adaptive"), 8, "Constant");
  const CommandTable c = build(constant);
  EXPECT_TRUE(c.ok());
  EXPECT_THAT(c.diagnosticsText(), HasSubstr("warning: MoveVF fields 6-7 (lambda_inf, "
                                             "lambda_slope_0) are not used by a Constant gain"));

  std::string fc = kMoveFC;  // force limit below the push
  fc.replace(fc.find("/10/20/30/"), 10, "/10/20/8/");
  EXPECT_EQ(oneError(fc),
            "s.txt:1:46: MoveFC field 6 (force_limit): 8 N must exceed the insertion "
            "force 10 N");
  fc = kMoveFC;  // deeper than the 60 mm bolt
  fc.replace(fc.find("/10/20/30/"), 10, "/10/70/30/");
  EXPECT_EQ(oneError(fc),
            "s.txt:1:43: MoveFC field 5 (depth): 70 mm is longer than the held bolt "
            "(60 mm)");
  fc = kMoveFC;  // beyond the F/T sensor's 400 N axial range
  fc.replace(fc.find("/10/20/30/"), 10, "/10/20/450/");
  EXPECT_EQ(oneError(fc),
            "s.txt:1:46: MoveFC field 6 (force_limit): 450 N exceeds the F/T "
            "sensor's axial range 400 N");
  fc = kMoveFC;  // a spiral without pitch
  fc.replace(fc.find("/30/1/3/"), 8, "/30/0/3/");
  EXPECT_EQ(oneError(fc),
            "s.txt:1:49: MoveFC field 7 (spiral_pitch): a spiral search of radius 3 "
            "mm needs a pitch > 0");
}

TEST(Sheet, MoveVehicleTakesPlatformJointsInTheirUnitsWithinLimits) {
  const CommandTable t = build("MoveVehicle/Vehicle/boom_slew/-30/boom_lift/770");
  ASSERT_TRUE(t.ok()) << t.diagnosticsText();
  const auto& joints = t.commands[0].field("joints").joints;
  ASSERT_EQ(joints.size(), 2u);
  EXPECT_EQ(joints[0].first, "boom_slew");
  EXPECT_DOUBLE_EQ(joints[0].second, -30 * std::numbers::pi / 180);
  EXPECT_DOUBLE_EQ(joints[1].second, 7.7);
  EXPECT_EQ(oneError("MoveVehicle/Vehicle/boom_lift/1200"),
            "s.txt:1:31: MoveVehicle field 3 (joints): boom_lift = 1200 cm is outside its limits "
            "[0, 1000] cm");
  EXPECT_EQ(oneError("MoveVehicle/Vehicle/joint_1/0"),
            "s.txt:1:21: MoveVehicle field 3 (joints): 'joint_1' is not a movable platform joint "
            "of the Robot DB 'lw6_boom' (boom_slew, boom_lift)");
  EXPECT_EQ(oneError("MoveVehicle/Vehicle/boom_slew/0/boom_slew/5"),
            "s.txt:1:33: MoveVehicle field 3 (joints): joint 'boom_slew' is given twice");
  EXPECT_EQ(oneError("MoveVehicle/Truck/boom_slew/0"),
            "s.txt:1:13: MoveVehicle field 2 (vehicle): unknown vehicle 'Truck'; the Robot DB has "
            "one: Vehicle (or lw6_boom)");
}

TEST(Sheet, EveryErrorOfASheetIsReportedInLineOrderAndNothingIsKept) {
  const CommandTable t = build("Wait/1\nWait/x\nMoveQ\nGripper/RobotArm/Open\nWait/-1\n");
  const auto e = errors(t);
  ASSERT_EQ(e.size(), 3u);
  EXPECT_THAT(e[0], HasSubstr("s.txt:2:6:"));
  EXPECT_THAT(e[1], HasSubstr("s.txt:3:1:"));
  EXPECT_THAT(e[2], HasSubstr("s.txt:5:6:"));
  EXPECT_FALSE(t.ok());
  EXPECT_EQ(t.commands.size(), 2u);  // the good lines are typed, but the table does not run
}

TEST(Sheet, LoadThrowsTheFirstErrorAsParseError) {
  const auto dir = linework::testing::testTempDir();
  const std::string path = (dir / "TaskOrder_Bad.txt").string();
  linework::testing::writeText(path, "# bad\nWait/10\nWait/9000000\n");
  try {
    tasks::loadCommandTable(path, registry(), context());
    FAIL() << "no throw";
  } catch (const models::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ":3:6: Wait field 2 (duration): 9000000 ms is out of range [0, 3600000] ms");
  }
  const CommandTable missing =
      tasks::readCommandTable((dir / "none.txt").string(), registry(), context());
  ASSERT_EQ(missing.diagnostics.size(), 1u);
  EXPECT_EQ(missing.diagnostics[0].str(),
            (dir / "none.txt").string() + ": cannot read the task sheet");
}

TEST(TaskDb, ListsTaskOrderFilesAndNamesAMissingTask) {
  const auto dir = linework::testing::testTempDir();
  linework::testing::writeText(dir / "TaskOrder_B.txt", "Wait/1\n");
  linework::testing::writeText(dir / "TaskOrder_A.txt", "Wait/1\n");
  linework::testing::writeText(dir / "notes.txt", "x\n");
  const tasks::TaskDb db(dir.string());
  const auto list = db.list();
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].name, "A");
  EXPECT_EQ(list[1].name, "B");
  EXPECT_EQ(db.sheetPath("B"), (dir / "TaskOrder_B.txt").string());
  try {
    db.sheetPath("InsertNut");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "no task 'InsertNut' in " + dir.string() +
                                         " (no TaskOrder_InsertNut.txt); tasks: A, B");
  }
  EXPECT_THROW(tasks::TaskDb((dir / "nope").string()), std::invalid_argument);
  const tasks::TaskDb shipped("tasks/sheets");
  ASSERT_FALSE(shipped.list().empty());
  EXPECT_EQ(shipped.list()[0].name, "InsertBolt");
}

}  // namespace
