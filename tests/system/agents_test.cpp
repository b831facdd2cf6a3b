// The eight agents on fake hardware (tests/support/fake_hardware.hpp), without the
// simulator: the task flow through the bus, the one path of the hole's state, refusals of
// hardware that cannot move, and the typed messages' error texts.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <linework/agents/agent.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/system/replay_hardware.hpp>
#include <linework/system/system.hpp>

#include "support/fake_hardware.hpp"
#include "support/files.hpp"

namespace ls = linework::system;
namespace la = linework::agents;
namespace lt = linework::tasks;
using linework::testing::FakeHardware;
using linework::testing::testTempDir;
using linework::testing::writeText;
using ::testing::HasSubstr;

namespace {

// TCP poses in the hole frame (cm): 11.5 cm before the entry puts the tip 5 cm before it
// (the TCP is 65 mm behind the tip); 16.5 cm is 5 cm further back.
const char* kBackAndIn =
    "Find/Hole/Hole_RoadSide_CrossArm/Manual\n"
    "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-11.5/0/0/0/1/"
    "FALSE\n"
    "MoveVF/RobotArm/Hole_RoadSide_CrossArm/Constant/1.0/0/0/200/0.02/5/2/30000/2/10\n"
    "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-16.5/0/0/0/1/"
    "FALSE\n"
    "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-11.5/0/0/0/1/"
    "FALSE\n";

struct FakeRun {
  std::filesystem::path dir = testTempDir();
  ls::SystemConfig config;
  FakeHardware* fake = nullptr;
  std::unique_ptr<ls::AgentHost> host;
  std::unique_ptr<la::AgentLink> tester;  ///< One link: a name is registered once.

  FakeRun(const std::string& task, const std::string& sheet, bool can_move = true,
          const Eigen::Vector3d& bolt_offset_m = Eigen::Vector3d::Zero(),
          const std::string& bolt_features = "hardware", bool with_stereo = true) {
    writeText(dir / ("TaskOrder_" + task + ".txt"), sheet);
    config.task_db = dir.string();
    config.pictures = false;
    config.bolt_features = bolt_features;
    std::vector<std::string> names;
    for (const auto& n : ls::agentNames())
      if (n != "Man-machineInterface") names.push_back(n);
    host = std::make_unique<ls::AgentHost>(
        config, names, true, nullptr,
        [this, can_move, bolt_offset_m, with_stereo](
            const ls::SystemConfig&, const linework::models::RobotModel& robot,
            const linework::models::Environment& env, const linework::models::StereoRig& rig) {
          auto hw = std::make_unique<FakeHardware>(robot, env, rig);
          if (!can_move) hw->setCanMove(false, "the hardware is a test's recording");
          if (!with_stereo) hw->removeStereo();
          hw->setBoltOffset(bolt_offset_m);
          fake = hw.get();
          return std::unique_ptr<ls::HardwareInstance>(std::move(hw));
        });
    tester = std::make_unique<la::AgentLink>(host->context(), "Tester", host->endpoints());
  }

  lt::TaskReport run(const std::string& task) {
    la::AgentLink mmi(host->context(), "Man-machineInterface", host->endpoints());
    return ls::sendTaskInstruction(mmi, task, std::chrono::seconds(300));
  }

  std::vector<std::string> query(const std::string& agent, const std::string& name) {
    const la::RequestResult r = tester->request(
        agent, la::Message{"Tester", "QueryEnvironmentDB", {name}}, std::chrono::seconds(10));
    EXPECT_EQ(r.status, la::RequestStatus::kOk) << agent << ": " << r.reason;
    return r.result.fields;
  }

  la::RequestResult send(const std::string& agent, const std::string& command,
                         const std::vector<std::string>& fields) {
    return tester->request(agent, la::Message{"Tester", command, fields}, std::chrono::seconds(10));
  }
};

std::string value(const lt::CommandRecord& r, const std::string& key) {
  for (const auto& [k, v] : r.values)
    if (k == key) return v;
  ADD_FAILURE() << "no result '" << key << "' in " << r.command;
  return "";
}

}  // namespace

// Find, MoveP, MoveVF, MoveP 5 cm back, MoveP in again: every line succeeds (the second and
// third MoveP plan in the hole frame that the MoveVF re-placed, and the ArmController
// executes against the same DB), and every agent's Environment DB holds the same numbers
// for the hole, bit for bit (one update path, applied from the message as it travels).
// The true bolt is 2 mm off the model's across its axis, so MoveVF moves the hole by about
// 2 mm: an agent that kept Find's hole would plan a goal 2 mm from the others'.
TEST(AgentsOnFakeHardware, MovePAfterMoveVFAndEveryDbAgreesOnTheHole) {
  FakeRun r("BackAndIn", kBackAndIn, true, Eigen::Vector3d(0.002, 0, 0));
  const lt::TaskReport report = r.run("BackAndIn");
  ASSERT_EQ(report.status, lt::TaskStatus::Succeeded) << report.summary();
  ASSERT_EQ(report.records.size(), 5u);
  for (const auto& c : report.records)
    EXPECT_EQ(c.status, lt::CommandStatus::Succeeded) << c.command << ": " << c.message;
  EXPECT_EQ(value(report.records[2], "feature_source"), "fake");
  // MoveVF puts the TRUE tip on the hole axis: the model's tip, and so the re-placed hole,
  // moves by the 2 mm offset (to MoveVF's image tolerance, 0.02 px ~ 0.03 mm at 1.5 m).
  EXPECT_NEAR(std::stod(value(report.records[2], "hole_update_mm")), 2.0, 0.1);
  // The fake arm tracks exactly: each MoveP ends on its model target to the controller's
  // settle tolerance (2e-6 rad per joint over a < 2 m arm: < 0.02 mm).
  for (int i : {1, 3, 4})
    EXPECT_LT(std::stod(value(report.records[std::size_t(i)], "model_final_error_mm")), 0.02);
  const std::vector<std::string> reference = r.query("MotionPlanner", "Hole_RoadSide_CrossArm");
  ASSERT_EQ(reference.size(), 2u);  // name, T_world; MoveVF's update has no covariance
  for (const char* agent : {"ArmController", "VisionSystem", "CGDisplay", "VehicleController"})
    EXPECT_EQ(r.query(agent, "Hole_RoadSide_CrossArm"), reference) << agent;
}

// MoveVF on the images (bolt_features: images) measures the bolt in the stereo frames: on
// hardware without a stereo camera it is refused before anything moves, naming the
// hardware; on frames where no bolt is to be seen (the fake camera's uniform grey: a bolt
// missing from the gripper) every frame is lost, and after the sheet's max_lost_frames the
// arm stops with the measurement's reason.
TEST(AgentsOnFakeHardware, MoveVFOnImagesWithoutACameraOrABoltStopsWithTheReason) {
  const std::string sheet =
      "MoveVF/RobotArm/Hole_RoadSide_CrossArm/Constant/1.0/0/0/200/0.02/5/2/30000/2/10\n";
  {
    FakeRun r("NoCamera", sheet, true, Eigen::Vector3d::Zero(), "images", false);
    const lt::TaskReport report = r.run("NoCamera");
    ASSERT_EQ(report.status, lt::TaskStatus::Failed);
    EXPECT_EQ(report.records.at(0).message,
              "MoveVF: bolt_features: images, but fake hardware has no stereo camera");
    EXPECT_EQ(r.fake->arm().commands(), 0);
  }
  FakeRun r("NoBolt", sheet, true, Eigen::Vector3d::Zero(), "images");
  const lt::TaskReport report = r.run("NoBolt");
  ASSERT_EQ(report.status, lt::TaskStatus::Failed);
  EXPECT_THAT(report.records.at(0).message,
              HasSubstr("MoveVF features lost: features lost: MoveVF: features lost for 5 "
                        "consecutive frames (bolt, left image: no bolt within 14 px of the "
                        "prediction (best edge score 0.00 < min_search_score 2.00)); arm stopped"));
  EXPECT_EQ(value(report.records.at(0), "feature_source"), "images");
}

// Find's update carries its covariance to every agent: Manual Find knows the triangulated
// centre's (position block, finite), not the axis's (from the DB: NaN), and every agent's
// DB holds the same, NaN included.
TEST(AgentsOnFakeHardware, FindSendsItsCovarianceWithThePose) {
  FakeRun r("FindOnly", "Find/Hole/Hole_RoadSide_CrossArm/Manual\n");
  const lt::TaskReport report = r.run("FindOnly");
  ASSERT_EQ(report.status, lt::TaskStatus::Succeeded) << report.summary();
  const std::vector<std::string> reference = r.query("VisionSystem", "Hole_RoadSide_CrossArm");
  ASSERT_EQ(reference.size(), 3u);  // name, T_world, covariance
  EXPECT_EQ(reference[2].rfind("covariance=", 0), 0u);
  EXPECT_THAT(reference[2], HasSubstr("nan"));  // the rotation block
  // The centre's variance along world x, which is nearly the cameras' line of sight: a
  // click's sigma is 1 px (FindOptions::manual_sigma_px), the disparity's sqrt(2) px, and
  // the rig gives 15 mm of depth per px of disparity at 1.56 m: sigma ~ 21 mm. Between
  // (10 mm)^2 and (40 mm)^2.
  const double var_x = std::stod(reference[2].substr(std::string("covariance=").size()));
  EXPECT_GT(var_x, 1e-4);
  EXPECT_LT(var_x, 1.6e-3);
  for (const char* agent : {"MotionPlanner", "ArmController", "CGDisplay", "VehicleController"})
    EXPECT_EQ(r.query(agent, "Hole_RoadSide_CrossArm"), reference) << agent;
}

// Hardware that cannot move (a recording) refuses the motion with its reason; nothing was
// commanded.
TEST(AgentsOnFakeHardware, HardwareThatCannotMoveRefusesMotion) {
  FakeRun r("Move",
            "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-11.5/"
            "0/0/0/1/FALSE\n",
            false);
  const lt::TaskReport report = r.run("Move");
  ASSERT_EQ(report.status, lt::TaskStatus::Failed);
  EXPECT_THAT(report.records.at(0).message,
              HasSubstr("ControlMoveP refused: the hardware is a test's recording"));
  EXPECT_EQ(r.fake->arm().commands(), 0);
}

// The typed messages refuse what does not type, with the schema's text, and the agent keeps
// running.
TEST(AgentsOnFakeHardware, MalformedTypedMessagesAreRejectedWithTheSchemasText) {
  FakeRun r("Nothing", "Wait/1\n");
  la::RequestResult a = r.send("ArmController", "ControlMoveP", {"frame=world"});
  EXPECT_EQ(a.status, la::RequestStatus::kRejected);
  EXPECT_THAT(a.reason, HasSubstr("ControlMoveP: missing field 'robot_frame'"));
  a = r.send("MotionPlanner", "UpdateEnvironmentDB",
             {"feature=NoSuchHole", "pose=1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1", "source=Find"});
  EXPECT_EQ(a.status, la::RequestStatus::kRejected);
  EXPECT_THAT(a.reason, HasSubstr("NoSuchHole"));
  a = r.send("MotionPlanner", "UpdateEnvironmentDB", {"16 numbers"});
  EXPECT_EQ(a.status, la::RequestStatus::kRejected);
  EXPECT_THAT(a.reason, HasSubstr("expected name=value, got '16 numbers'"));
  // Still running.
  EXPECT_EQ(r.query("MotionPlanner", "Hole_RoadSide_CrossArm").size(), 2u);
}

// MoveVF's bolt points come from the hardware's source or from the images; another word
// says where and what is expected.
TEST(SystemConfig, BoltFeaturesAreHardwareOrImages) {
  const auto dir = testTempDir();
  const auto file = (dir / "system.yaml").string();
  writeText(file, "format: linework-system\nversion: 1\nbolt_features: projected\n");
  try {
    (void)ls::SystemConfig::load(file);
    FAIL() << "no error";
  } catch (const linework::models::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              file + ":3:16: bolt_features: 'projected' is not hardware or images");
  }
  writeText(file, "format: linework-system\nversion: 1\nbolt_features: images\n");
  EXPECT_EQ(ls::SystemConfig::load(file).bolt_features, "images");
  writeText(file, "format: linework-system\nversion: 1\n");
  EXPECT_EQ(ls::SystemConfig::load(file).bolt_features, "hardware");
}

// The hardware is named in system.yaml (`hardware:`) and chosen by name; a wrong name says
// where and what is expected, and "sim" in a build without the simulation says so.
TEST(SystemHardware, TheHardwareIsSimOrReplayByName) {
  const auto dir = testTempDir();
  const auto file = (dir / "system.yaml").string();
  writeText(file, "format: linework-system\nversion: 1\nhardware: robot\n");
  try {
    (void)ls::SystemConfig::load(file);
    FAIL() << "no error";
  } catch (const linework::models::ParseError& e) {
    EXPECT_EQ(std::string(e.what()), file + ":3:11: hardware: 'robot' is not sim or replay:DIR");
  }
  writeText(file, "format: linework-system\nversion: 1\nhardware: replay:/data/rec1\n");
  EXPECT_EQ(ls::SystemConfig::load(file).hardware, "replay:/data/rec1");
  try {
    (void)ls::hardwareFactory("sim", {});
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "hardware sim: this Linework was built without the simulation "
              "(LINEWORK_WITH_SIM=OFF)");
  }
  EXPECT_THROW((void)ls::hardwareFactory("replay:", {}), std::invalid_argument);
  EXPECT_TRUE(bool(ls::hardwareFactory("replay:/data/rec1", {})));
}
