// The controller assembled (system/): the eight agents in one process on the inproc bus,
// running task sheets in simulation.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <linework/agents/agent.hpp>
#include <linework/system/run.hpp>
#include <linework/system/system.hpp>

#include "support/files.hpp"

namespace ls = linework::system;
namespace la = linework::agents;
namespace lt = linework::tasks;
using linework::testing::readText;
using linework::testing::testTempDir;
using linework::testing::writeText;

namespace {

const char* kFindMoveP =
    "# Find the hole, then MoveP the bolt tip 2 cm before it (the InsertBolt sheet's first two "
    "lines).\n"
    "Find/Hole/Hole_RoadSide_CrossArm/Auto\n"
    "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-8.5/0/0/0/1/"
    "FALSE\n";

double value(const lt::CommandRecord& r, const std::string& key) {
  for (const auto& [k, v] : r.values)
    if (k == key) return std::stod(v);
  ADD_FAILURE() << "no result '" << key << "' in " << r.command;
  return NAN;
}

ls::RunOptions options(const std::filesystem::path& dir, const std::string& sheet_text,
                       const std::string& name, const std::string& perturbation) {
  ls::RunOptions o;
  o.sheet = (dir / ("TaskOrder_" + name + ".txt")).string();
  writeText(o.sheet, sheet_text);
  o.config.out_dir = (dir / "out").string();
  o.config.perturbation_file = perturbation;
  o.config.seed = 1;
  return o;
}

}  // namespace

// With the nominal truth (no perturbation) the only error left is Find's: MoveP lands
// the model's tip on the hole frame as the Environment DB holds it after Find (the
// controller settles to micro-radians), so the true tip error equals the Find error of
// the hole centre (the hole frame keeps its orientation, so the 85 mm lever adds nothing).
TEST(SystemRun, FindThenMovePOnTheNominalScene) {
  const auto dir = testTempDir();
  const ls::RunOptions o = options(dir, kFindMoveP, "FindMoveP", "");
  const ls::RunOutcome out = ls::runTask(o);
  ASSERT_EQ(out.trials.size(), 1u);
  const lt::TaskReport& r = out.trials[0].report;
  ASSERT_EQ(r.status, lt::TaskStatus::Succeeded) << r.message;
  ASSERT_EQ(r.records.size(), 2u);
  EXPECT_EQ(r.records[0].command, "Find");
  EXPECT_EQ(r.records[0].agent, "VisionSystem");
  EXPECT_EQ(r.records[1].agent, "MotionPlanner");
  const double find_mm = value(r.records[0], "error_mm");
  const double sigma_mm = value(r.records[0], "sigma_mm");
  // Find's own covariance: the error is within 3 sigma (sigma_mm is the norm of the
  // per-axis standard deviations, which bounds any one direction's sigma).
  EXPECT_LE(find_mm, 3.0 * sigma_mm);
  EXPECT_GT(sigma_mm, 0.0);
  // MoveP: model tracking error at micrometres; true tip error = Find's error (values are
  // printed to 1 um, hence the 0.01 mm).
  EXPECT_LT(value(r.records[1], "model_final_error_mm"), 0.01);
  EXPECT_NEAR(value(r.records[1], "true_tip_error_mm"), find_mm, 0.01);
  EXPECT_LT(value(r.records[1], "true_tip_error_deg"), 0.01);

  // report.json holds the same.
  const auto j = nlohmann::json::parse(readText(out.report_file));
  EXPECT_TRUE(j["success"].get<bool>());
  ASSERT_EQ(j["commands"].size(), 2u);
  EXPECT_EQ(j["commands"][0]["status"], "succeeded");
  EXPECT_DOUBLE_EQ(j["commands"][0]["results"]["error_mm"].get<double>(), find_mm);
  EXPECT_EQ(j["commands"][1]["where"], o.sheet + ":3:1");
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "fig9a_find.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "view_02_MoveP.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "perturbation.yaml"));
}

// Under the default perturbations (seed 1) Find and MoveP succeed. Find's error against the
// truth is then dominated by the camera's calibration and mount errors, which its covariance
// does not model (a 1.5 px principal-point error moves the depth at 1.56 m by ~2 cm), so it
// is not bounded by sigma here. MoveP still lands the MODEL tip on the found frame to
// micrometres, and the true tip error differs from Find's error by the robot's own errors
// (arm joints ~1 mm at the flange, bolt grasp 0.5/0.5/1 mm and 0.5 deg over the 60 mm bolt:
// within 6 mm at 3 sigma).
TEST(SystemRun, FindThenMovePUnderTheDefaultPerturbations) {
  const auto dir = testTempDir();
  const ls::RunOptions o = options(dir, kFindMoveP, "FindMoveP", "sim/perturbations/default.yaml");
  const ls::RunOutcome out = ls::runTask(o);
  const lt::TaskReport& r = out.trials.at(0).report;
  ASSERT_EQ(r.status, lt::TaskStatus::Succeeded) << r.message;
  const double find_mm = value(r.records[0], "error_mm");
  EXPECT_LT(value(r.records[1], "model_final_error_mm"), 0.01);
  EXPECT_NEAR(value(r.records[1], "true_tip_error_mm"), find_mm, 6.0);
  EXPECT_NE(readText(out.trials[0].perturbation_file).find("format: linework-perturbation"),
            std::string::npos);
}

// A line that fails when it runs stops the task there, named by file:line; the rest is skipped.
// Slewing the boom by 90 degrees swings the arm base 1.5 m sideways, so the hole (reachable
// from the parked boom, which is what the sheet check sees) is out of the arm's reach.
TEST(SystemRun, AFailingLineStopsTheTaskNamingIt) {
  const auto dir = testTempDir();
  const ls::RunOptions o = options(
      dir,
      "MoveVehicle/Vehicle/boom_slew/90\n"
      "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-8.5/0/0/0/1/"
      "FALSE\n"
      "Wait/10\n",
      "SlewThenMoveP", "");
  const ls::RunOutcome out = ls::runTask(o);
  const lt::TaskReport& r = out.trials.at(0).report;
  EXPECT_FALSE(out.success);
  EXPECT_EQ(r.status, lt::TaskStatus::Failed);
  ASSERT_TRUE(r.stopped_at.has_value());
  EXPECT_EQ(*r.stopped_at, 1u);
  ASSERT_EQ(r.records.size(), 3u);
  EXPECT_EQ(r.records[0].status, lt::CommandStatus::Succeeded);
  EXPECT_EQ(r.records[1].status, lt::CommandStatus::Failed);
  EXPECT_EQ(r.records[2].status, lt::CommandStatus::Skipped);
  EXPECT_EQ(r.message.rfind(o.sheet + ":2: MoveP failed: MotionPlanner: MoveP refused: ", 0), 0u)
      << r.message;
  EXPECT_NE(r.message.find("out of reach"), std::string::npos) << r.message;
}

TEST(SystemRun, ABadSheetRunsNothing) {
  const auto dir = testTempDir();
  const ls::RunOptions o =
      options(dir, "Find/Hole/Hole_RoadSide_CrossArm/Auto\nMoveQ/RobotArm\n", "Bad", "");
  try {
    ls::runTask(o);
    FAIL() << "no error";
  } catch (const linework::models::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              o.sheet +
                  ":2:1: unknown command 'MoveQ'; did you mean 'MoveP'? (known: Find, "
                  "Gripper, MoveFC, MoveP, MoveVF, MoveVehicle, Wait)");
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "report.json"));
}

// The bus refuses bad messages with the reason, logs and counts them, and the agents run on.
TEST(SystemBus, MalformedAndOversizedMessagesAreRejectedAndTheAgentsKeepRunning) {
  ls::SystemConfig c;
  c.perturbation_file = "";
  ls::AgentHost host(c, {"TaskPlanner", "TaskTeachingEditor", "MotionPlanner"}, true);
  la::AgentLink tester(host.context(), "Tester", host.endpoints());
  const auto rejection = [&](std::uint64_t id) {
    la::Envelope e;
    while (tester.receive(e, std::chrono::seconds(5)) == la::ReceiveStatus::kOk) {
      if (e.id == id && e.kind == la::Kind::kReject) return e.text;
      if (e.id == id && e.kind == la::Kind::kResult) return "result: " + e.text;
    }
    return std::string("nothing");
  };
  // A control character inside a field.
  std::uint64_t id =
      tester.sendRaw("MotionPlanner", std::string("Tester/UpdateRobotDB/joint_1=0\x01"));
  EXPECT_EQ(rejection(id),
            "Bus/Rejected/malformed message from 'Tester' at byte 30: control character 0x01 "
            "in contents");
  // 9000 bytes: over the 8192-byte limit.
  id = tester.sendRaw("MotionPlanner", "Tester/UpdateRobotDB/" + std::string(8979, 'x'));
  EXPECT_EQ(rejection(id),
            "Bus/Rejected/message from 'Tester' to 'MotionPlanner' is 9000 bytes, more than the "
            "limit of 8192");
  // Well formed, but wrong for the agent: the agent rejects it and runs on.
  id = tester.sendRaw("MotionPlanner", "Tester/UpdateEnvironmentDB/Hole_RoadSide_CrossArm/1/2");
  EXPECT_EQ(rejection(id),
            "MotionPlanner/Rejected/MotionPlanner failed UpdateEnvironmentDB: UpdateEnvironmentDB "
            "needs <feature>\\/<16 numbers T_world_feature>");
  const auto info = host.brokerInfo();
  EXPECT_EQ(info.rejected, 2u);
  // Still running: a request is answered.
  const la::RequestResult r = tester.request(
      "TaskTeachingEditor", la::Message{"Tester", "ListTasks", {}}, std::chrono::seconds(10));
  ASSERT_EQ(r.status, la::RequestStatus::kOk) << r.reason;
  EXPECT_NE(std::find(r.result.fields.begin(), r.result.fields.end(), "InsertBolt"),
            r.result.fields.end());
  const la::RequestResult u =
      tester.request("MotionPlanner", la::Message{"Tester", "UpdateRobotDB", {"joint_1=0"}},
                     std::chrono::seconds(10));
  ASSERT_EQ(u.status, la::RequestStatus::kOk) << u.reason;
  EXPECT_EQ(u.result.fields, (std::vector<std::string>{"updated", "1"}));
}

// A hardware agent without the others is refused: the simulated hardware is one process.
TEST(SystemHost, HardwareAgentsMustShareAProcess) {
  ls::SystemConfig c;
  try {
    ls::AgentHost host(c, {"ArmController", "VisionSystem"}, true);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "the simulated hardware lives in one process: ArmController, VehicleController, "
              "VisionSystem and CGDisplay must be started together");
  }
}

TEST(SystemReport, EncodesAndDecodesTheTaskReport) {
  lt::TaskReport r;
  r.task = "InsertBolt";
  r.source_file = "tasks/sheets/TaskOrder_InsertBolt.txt";
  r.status = lt::TaskStatus::Failed;
  r.message = "tasks/sheets/TaskOrder_InsertBolt.txt:27: MoveVF failed: lost features";
  r.stopped_at = 1;
  lt::CommandRecord a;
  a.index = 0;
  a.command = "Find";
  a.agent = "VisionSystem";
  a.where = {"tasks/sheets/TaskOrder_InsertBolt.txt", 20, 1};
  a.status = lt::CommandStatus::Succeeded;
  a.duration_s = 0.5;
  a.message = "ok";
  a.values = {{"error_mm", "0.412"}};
  lt::CommandRecord b = a;
  b.index = 1;
  b.command = "MoveVF";
  b.status = lt::CommandStatus::Failed;
  b.values.clear();
  r.records = {a, b};
  const lt::TaskReport d = ls::decodeTaskReport(ls::encodeTaskReport(r));
  EXPECT_EQ(d.task, r.task);
  EXPECT_EQ(d.status, r.status);
  EXPECT_EQ(d.message, r.message);
  EXPECT_EQ(d.stopped_at, r.stopped_at);
  ASSERT_EQ(d.records.size(), 2u);
  EXPECT_EQ(d.records[0].where.str(), "tasks/sheets/TaskOrder_InsertBolt.txt:20:1");
  EXPECT_EQ(d.records[0].values, a.values);
  EXPECT_EQ(d.records[1].status, lt::CommandStatus::Failed);
}
