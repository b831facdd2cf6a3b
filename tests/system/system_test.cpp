// The controller assembled (system/): the eight agents in one process on the inproc bus,
// running task sheets in simulation.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <numbers>
#include <thread>

#include <linework/agents/agent.hpp>
#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>
#include <linework/datasets/evaluation.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim_system/sim_hardware.hpp>
#include <linework/sim_system/truth_observer.hpp>
#include <linework/system/replay_hardware.hpp>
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
  o.hardware = linework::sim_system::simHardwareFactory();
  return o;
}

}  // namespace

// With the nominal truth (no perturbation) the only error left is Find's: MoveP lands
// the model's tip on the hole frame as the Environment DB holds it after Find (the
// controller settles to micro-radians), so the true tip error is the Find error of the
// hole centre plus what Find's axis error (from the refined crossarm pose) turns over the
// tip's lever, at most the 85 mm from the hole to the TCP: |error - find| <= 85 mm * angle.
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
  const double axis_deg = value(r.records[0], "true_axis_error_deg");
  EXPECT_LT(axis_deg, 0.5);  // pose_refinement.hpp: p95 0.27 deg under the default errors
  EXPECT_NEAR(value(r.records[1], "true_tip_error_mm"), find_mm,
              85.0 * axis_deg * std::numbers::pi / 180 + 0.01);
  EXPECT_NEAR(value(r.records[1], "true_tip_error_deg"), axis_deg, 0.002);  // 3 decimals each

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

// In simulation too (default perturbations, seed 1): Find, MoveP, MoveVF, MoveP 5 cm back
// along the hole axis, MoveP in again. MoveVF re-places the hole (hole_update_mm:
// millimetres, the mount error that Find's world pose carries) on the model tip's axis, 2 cm
// ahead of the tip, so in that frame the TCP (65 mm behind the tip) is at -8.5 cm: planned
// in the re-placed frame, each MoveP is a straight 50 mm (the path is the model's; 0.05 mm
// for the arm settling to 2e-6 rad per joint over the 1.5 m arm). A MotionPlanner that had
// kept Find's hole would plan moves that differ from 50 mm by up to the hole's update.
TEST(SystemRun, MovePBackAndInAgainAfterMoveVF) {
  const auto dir = testTempDir();
  ls::RunOptions o = options(
      dir,
      "Find/Hole/Hole_RoadSide_CrossArm/Auto\n"
      "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-11.5/0/0/0/"
      "1/FALSE\n"
      "MoveVF/RobotArm/Hole_RoadSide_CrossArm/Constant/1.0/0/0/200/0.02/5/2/30000/2/10\n"
      "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-13.5/0/0/0/"
      "1/FALSE\n"
      "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-8.5/0/0/0/1/"
      "FALSE\n",
      "BackAndIn", "sim/perturbations/default.yaml");
  o.config.pictures = false;
  const ls::RunOutcome out = ls::runTask(o);
  const lt::TaskReport& r = out.trials.at(0).report;
  ASSERT_EQ(r.status, lt::TaskStatus::Succeeded) << r.summary();
  EXPECT_GT(value(r.records[2], "hole_update_mm"), 1.0);
  // MoveVF's predicted error across the axis (servo/move_vf_error.hpp): the across part of
  // Find's centre covariance is at most its whole (sigma_mm = sqrt of its trace); the axis
  // term adds the 20 mm approach times Find's axis error (under 0.5 deg here: 0.17 mm) and
  // the bolt's settled share (under 0.1 mm); the truth observer scores it (NEES >= 0).
  const double predicted = value(r.records[2], "predicted_axis_sigma_mm");
  EXPECT_GT(predicted, 0.0);
  EXPECT_LT(predicted, std::hypot(value(r.records[0], "sigma_mm"), 0.17, 0.1));
  EXPECT_GE(value(r.records[2], "true_axis_nees"), 0.0);
  EXPECT_NEAR(value(r.records[3], "path_length_mm"), 50.0, 0.05);
  EXPECT_NEAR(value(r.records[4], "path_length_mm"), 50.0, 0.05);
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
  // Well formed, but wrong for the agent (positional fields where its schema wants
  // key=value): the agent rejects it with the schema's first error and runs on.
  id = tester.sendRaw("MotionPlanner", "Tester/UpdateEnvironmentDB/Hole_RoadSide_CrossArm/1/2");
  EXPECT_EQ(rejection(id),
            "MotionPlanner/Rejected/MotionPlanner failed UpdateEnvironmentDB: <UpdateEnvironmentDB "
            "from Tester>:1:1: expected name=value, got 'Hole_RoadSide_CrossArm' (and 5 more)");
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

// A hardware agent without the others is refused: the hardware is one process.
TEST(SystemHost, HardwareAgentsMustShareAProcess) {
  ls::SystemConfig c;
  try {
    ls::AgentHost host(c, {"ArmController", "VisionSystem"}, true, nullptr,
                       linework::sim_system::simHardwareFactory());
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "the hardware lives in one process: ArmController, VehicleController, "
              "VisionSystem and CGDisplay must be started together");
  }
}

// The regions of interest of the stereo camera of the seam reach the simulated camera
// (also before its first grab, which makes it): a frame holds the set regions only (0
// outside them), an empty pair gives whole frames again, and a region outside an image is
// refused naming it, leaving the camera as it was.
TEST(SystemHardware, RegionsOfInterestReachTheSimulatedCamera) {
  namespace lm = linework::models;
  ls::SystemConfig c;
  c.perturbation_file = "";
  const lm::RobotModel robot = lm::loadRobot(c.robot_file);
  const lm::Environment env = lm::Environment::load(c.scene_file);
  const lm::StereoRig rig =
      linework::calibration::readStereoCalibration(robot.stereo->calibration_path).rig;
  const auto hw = linework::sim_system::simHardwareFactory()(c, robot, env, rig);
  lm::StereoCamera& camera = *hw->devices().stereo;
  EXPECT_EQ(camera.setRegionsOfInterest({600, 10, 64, 64}, {}), lm::DeviceStatus::kInvalidInput);
  EXPECT_EQ(camera.lastError(),
            "SimStereoCamera: the left region of interest 64 x 64 at (600, 10) is not inside "
            "the 640 x 480 image");
  const lm::PixelRegion left{300, 200, 64, 48}, right{200, 210, 40, 30};
  ASSERT_EQ(camera.setRegionsOfInterest(left, right), lm::DeviceStatus::kOk);
  const auto grab = [&](lm::StereoFrame& f) {
    for (int i = 0; i < 5; ++i)
      if (camera.grab(f) == lm::DeviceStatus::kOk) return true;  // after the latency
    return false;
  };
  lm::StereoFrame f;
  ASSERT_TRUE(grab(f)) << camera.lastError();
  const lm::PixelRegion set[2] = {left, right};
  const lm::Image* images[2] = {&f.left, &f.right};
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(f.region[k].x, set[k].x);
    EXPECT_EQ(f.region[k].y, set[k].y);
    EXPECT_EQ(f.region[k].width, set[k].width);
    EXPECT_EQ(f.region[k].height, set[k].height);
    const lm::Image& im = *images[k];
    double inside = 0, outside = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const bool in = x >= set[k].x && x < set[k].x + set[k].width && y >= set[k].y &&
                        y < set[k].y + set[k].height;
        const double v = im.data[(size_t(y) * im.width + x) * im.channels];
        (in ? inside : outside) += v;
      }
    EXPECT_EQ(outside, 0.0) << "camera " << k;
    EXPECT_GT(inside / (set[k].width * set[k].height), 20.0) << "camera " << k;  // the scene
  }
  ASSERT_EQ(camera.setRegionsOfInterest({}, {}), lm::DeviceStatus::kOk);
  ASSERT_TRUE(grab(f)) << camera.lastError();
  EXPECT_TRUE(f.region[0].empty());
  EXPECT_TRUE(f.region[1].empty());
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

// ---------------------------------------------------------------------------------------
// Recording (`linework run --record`).

namespace {

const char* kHole = "Hole_RoadSide_CrossArm";

// Find then MoveP, recorded, no pictures.
ls::RunOutcome recordedRun(const std::filesystem::path& dir, const std::string& perturbation) {
  ls::RunOptions o = options(dir,
                             "Find/Hole/Hole_RoadSide_CrossArm/Auto\n"
                             "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/"
                             "0/0/0/0/1/-8.5/0/0/0/1/FALSE\n",
                             "FindMoveP", perturbation);
  o.config.pictures = false;
  o.record_dir = (dir / "rec").string();
  return ls::runTask(o);
}

}  // namespace

// With the nominal truth the simulation's true poses are the DBs' own: the recorded
// ground truth of the hole, the camera and the TCP must be them (to float rounding of the
// physics engine's pose composition, far below 1 nm), and the recorded joints the Robot
// DB's state. One Find grabs one stereo frame, so the dataset has one frame.
TEST(SystemRecord, ARecordedRunIsADatasetWithTheSimulationsTruth) {
  const auto dir = testTempDir();
  const ls::RunOutcome out = recordedRun(dir, "");
  ASSERT_TRUE(out.success) << out.trials.at(0).report.message;
  EXPECT_EQ(out.recording.dir, (dir / "rec").string());
  EXPECT_EQ(out.recording.frames, 1);
  EXPECT_EQ(out.recording.rejected, 0);
  EXPECT_TRUE(out.recording.ok) << out.recording.error;

  const auto ds = linework::datasets::Dataset::open((dir / "rec").string());
  ASSERT_EQ(ds.size(), 1);
  EXPECT_EQ(ds.info().created_by, "linework run --record");
  EXPECT_TRUE(ds.info().has_right);
  EXPECT_FALSE(ds.calibrationPath().empty());
  const auto robot = linework::models::loadRobot(ls::SystemConfig{}.robot_file);
  const auto env = linework::models::Environment::load(ls::SystemConfig{}.scene_file);
  const linework::models::Kinematics kin(robot);
  std::vector<std::string> joints = robot.platformJointNames();
  for (const auto& j : robot.armJointNames()) joints.push_back(j);
  ASSERT_EQ(ds.info().joint_names, joints);
  const auto& f = ds.frame(0);
  for (std::size_t i = 0; i < joints.size(); ++i)
    EXPECT_DOUBLE_EQ(f.joint_positions[Eigen::Index(i)], robot.state.positions.at(joints[i]));
  const auto images = ds.loadFrame(0);
  EXPECT_GT(images.left.width, 0);
  EXPECT_EQ(images.right.width, images.left.width);

  const auto hole = ds.groundTruthPose(0, kHole);
  ASSERT_TRUE(hole.has_value());
  EXPECT_LT((hole->matrix() - env.worldPose(kHole).matrix()).cwiseAbs().maxCoeff(), 1e-9);
  const auto hole_point = ds.groundTruthPoint(0, kHole);
  ASSERT_TRUE(hole_point.has_value());
  EXPECT_LT((*hole_point - env.worldPose(kHole).translation()).norm(), 1e-9);
  const auto camera = ds.groundTruthPose(0, "stereo_left");
  ASSERT_TRUE(camera.has_value());
  EXPECT_LT((camera->matrix() - kin.fkWorld(robot.state, robot.stereo->frame).matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
  const auto tcp = ds.groundTruthPose(0, robot.tool.tcp_frame);
  ASSERT_TRUE(tcp.has_value() && f.T_world_tool.has_value());
  EXPECT_LT((tcp->matrix() - f.T_world_tool->matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(ds.groundTruthPose(0, "CrossArm").has_value());

  const auto j = nlohmann::json::parse(readText(out.report_file));
  EXPECT_EQ(j["record"]["frames"], 1);
  EXPECT_EQ(j["record"]["dir"], (dir / "rec").string());
  EXPECT_EQ(j["record"]["movevf_samples"], 0);  // no MoveVF in this sheet
}

// Under the default perturbations, evaluating the recorded Find estimate against the
// recorded truth gives Find's error_mm of report.json: both are |found centre - true
// centre| in the world; report.json rounds to 1 um, hence 0.5 um.
TEST(SystemRecord, EvalOfTheRecordingGivesFindsErrorOfTheReport) {
  const auto dir = testTempDir();
  const ls::RunOutcome out = recordedRun(dir, "sim/perturbations/default.yaml");
  ASSERT_TRUE(out.success) << out.trials.at(0).report.message;
  const auto j = nlohmann::json::parse(readText(out.report_file));
  const double find_mm = j["commands"][0]["results"]["error_mm"].get<double>();
  EXPECT_GT(find_mm, 0.1);  // the perturbations make it millimetres, not zero

  namespace ld = linework::datasets;
  const auto ds = ld::Dataset::open((dir / "rec").string());
  const ld::Estimates est = ld::readEstimates((dir / "rec" / "estimates").string(), true);
  EXPECT_EQ(est.info.mode, "recorded");
  EXPECT_EQ(est.info.object, kHole);
  const ld::Evaluation ev = ld::evaluate(ds, est);
  ASSERT_EQ(ev.points.ok, 1);
  EXPECT_NEAR(ev.points.error_mm.mean, find_mm, 5e-4);
  // The pose estimate is the found centre with the DB's axis: the same translation error.
  ASSERT_EQ(ev.poses.ok, 1);
  EXPECT_EQ(ev.poses.object, kHole);
  EXPECT_NEAR(ev.poses.translation_mm.mean, find_mm, 5e-4);
}

// The same agents on the recording (--hardware replay:REC): Find runs on the recorded
// frames through the same VisionSystem code, with the recorded joints, and gives the same
// estimate as the recorded run. The frames are lossless PNG and the computation the same,
// so the centres agree to the printed 17 digits; 1e-9 m leaves room for the threads of the
// tracker's OpenMP loops summing in another order. The MoveP is refused: a recording
// cannot move.
TEST(SystemReplay, FindOnTheRecordingGivesTheRecordedEstimate) {
  const auto dir = testTempDir();
  const ls::RunOutcome recorded = recordedRun(dir, "sim/perturbations/default.yaml");
  ASSERT_TRUE(recorded.success) << recorded.trials.at(0).report.message;
  ls::RunOptions o = options(dir / "replay",
                             "Find/Hole/Hole_RoadSide_CrossArm/Auto\n"
                             "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/"
                             "0/0/0/0/1/-8.5/0/0/0/1/FALSE\n",
                             "FindMoveP", "");
  o.config.pictures = false;
  o.config.hardware = "replay:" + (dir / "rec").string();
  o.hardware = ls::replayHardwareFactory((dir / "rec").string());
  const ls::RunOutcome replayed = ls::runTask(o);
  const auto& find = replayed.trials.at(0).report.records.at(0);
  ASSERT_EQ(find.status, lt::CommandStatus::Succeeded) << find.message;
  const auto centre = [](const lt::CommandRecord& r) {
    Eigen::Vector3d c = Eigen::Vector3d::Constant(NAN);
    for (const auto& [k, v] : r.values)
      if (k == "centre_world_m") std::sscanf(v.c_str(), "%lf,%lf,%lf", &c.x(), &c.y(), &c.z());
    return c;
  };
  const Eigen::Vector3d c0 = centre(recorded.trials.at(0).report.records.at(0));
  const Eigen::Vector3d c1 = centre(find);
  ASSERT_TRUE(c0.allFinite() && c1.allFinite());
  EXPECT_LT((c1 - c0).norm(), 1e-9) << c0.transpose() << " vs " << c1.transpose();
  const auto& movep = replayed.trials.at(0).report.records.at(1);
  EXPECT_EQ(movep.status, lt::CommandStatus::Failed);
  EXPECT_NE(movep.message.find("ControlMoveP refused: the hardware is a recording (replay of " +
                               (dir / "rec").string() + "): its arm and platform cannot move"),
            std::string::npos)
      << movep.message;
  // A replay has no truth observer: no true_* figures, no error_mm.
  for (const auto& [k, v] : find.values) EXPECT_NE(k.rfind("true_", 0), 0u) << k;
}

TEST(SystemRecord, RecordWithTrialsOrIntoADatasetIsRefusedBeforeAnythingRuns) {
  const auto dir = testTempDir();
  ls::RunOptions o = options(dir, "Wait/1\n", "W", "");
  o.record_dir = (dir / "rec").string();
  o.trials = 2;
  try {
    ls::runTask(o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "--record cannot be combined with --trials (a recording is one run: record a "
              "trial with --seed)");
  }
  o.trials = 0;
  writeText(dir / "rec" / "dataset.yaml", "format: linework-dataset\n");
  try {
    ls::runTask(o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--record " + o.record_dir + ": already holds a dataset (" +
                                         o.record_dir + "/dataset.yaml); record into a new folder");
  }
  // A recording whose writer died: frames.csv without dataset.yaml.
  o.record_dir = (dir / "dead").string();
  writeText(dir / "dead" / "frames.csv", "frame,stamp_s,left\n");
  try {
    ls::runTask(o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--record " + o.record_dir +
                                         ": holds an unfinished recording (" + o.record_dir +
                                         "/frames.csv without dataset.yaml); record into a new "
                                         "folder");
  }
  o.record_dir = (dir / "file").string();
  writeText(dir / "file", "x");
  try {
    ls::runTask(o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--record " + o.record_dir + ": is a file, not a folder");
  }
  // Not writable: a folder under a regular file cannot be made.
  o.record_dir = (dir / "file" / "rec").string();
  try {
    ls::runTask(o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "--record " + o.record_dir + ": cannot create the folder: Not a directory");
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "report.json"));
}

// ---------------------------------------------------------------------------------------
// Task control over the bus: Pause, Step, Resume, Abort, Status.

namespace {

// A TaskInstruction sent from a thread of its own (a link belongs to one thread).
struct TaskThread {
  lt::TaskReport report;
  std::thread thread;
  TaskThread(ls::AgentHost& host, const std::string& task) {
    thread = std::thread([this, &host, task] {
      la::AgentLink mmi(host.context(), "Man-machineInterface", host.endpoints());
      report = ls::sendTaskInstruction(mmi, task, std::chrono::seconds(120));
    });
  }
  ~TaskThread() {
    if (thread.joinable()) thread.join();
  }
};

std::vector<std::string> control(la::AgentLink& op, const std::string& command) {
  const la::RequestResult r =
      op.request("TaskPlanner", la::Message{op.name(), command, {}}, std::chrono::seconds(10));
  EXPECT_EQ(r.status, la::RequestStatus::kOk) << r.reason;
  return r.result.fields;
}

// Status until its state is `state` (at most 60 s; the states change within seconds).
std::vector<std::string> waitState(la::AgentLink& op, const std::string& state) {
  std::vector<std::string> f;
  for (int i = 0; i < 3000; ++i) {
    f = control(op, "Status");
    if (f.size() > 1 && f[1] == state) return f;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "state " << state << " not reached";
  return f;
}

std::vector<std::string> at(const std::string& what, const std::string& state,
                            const std::string& sheet, int index, const std::string& name,
                            int commands) {
  return {what,
          state,
          "task=" + std::filesystem::path(sheet).stem().string().substr(10),
          "index=" + std::to_string(index),
          "commands=" + std::to_string(commands),
          "name=" + name,
          "line=" + std::to_string(index),
          "where=" + sheet + ":" + std::to_string(index) + ":1"};
}

}  // namespace

// Pause during the first command (a 1.5 s Wait: the Pause, a local message, arrives within
// milliseconds) lets it finish and holds the second: Paused at line 2. Step runs exactly
// that one (Find) and pauses again at line 3; while paused nothing runs (the ArmController,
// which MoveP would drive, handles nothing more). Resume completes the task.
TEST(SystemControl, PauseHoldsTheNextCommandStepRunsOneResumeCompletes) {
  const auto dir = testTempDir();
  const std::string sheet = (dir / "TaskOrder_PauseMe.txt").string();
  writeText(sheet,
            "Wait/1500\n"
            "Find/Hole/Hole_RoadSide_CrossArm/Auto\n"
            "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-8.5/0/"
            "0/0/1/FALSE\n");
  ls::SystemConfig c;
  c.perturbation_file = "";
  c.task_db = dir.string();
  c.pictures = false;
  std::vector<std::string> names;
  for (const auto& n : ls::agentNames())
    if (n != "Man-machineInterface") names.push_back(n);
  ls::AgentHost host(c, names, true, nullptr, linework::sim_system::simHardwareFactory());
  la::AgentLink op(host.context(), "Operator", host.endpoints());
  EXPECT_EQ(control(op, "Status"), (std::vector<std::string>{"status", "Idle"}));
  {
    TaskThread task(host, "PauseMe");
    EXPECT_EQ(waitState(op, "Running"), at("status", "Running", sheet, 1, "Wait", 3));
    EXPECT_EQ(control(op, "Pause"), at("pausing", "Pausing", sheet, 1, "Wait", 3));
    EXPECT_EQ(waitState(op, "Paused"), at("status", "Paused", sheet, 2, "Find", 3));
    const auto vision_before = host.agentCounts("VisionSystem").first;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_EQ(control(op, "Status"), at("status", "Paused", sheet, 2, "Find", 3));
    EXPECT_EQ(host.agentCounts("VisionSystem").first, vision_before);  // Find held

    const auto step = control(op, "Step");
    ASSERT_FALSE(step.empty());
    EXPECT_EQ(step[0], "stepping");
    EXPECT_EQ(waitState(op, "Paused"), at("status", "Paused", sheet, 3, "MoveP", 3));
    const auto arm_after_step = host.agentCounts("ArmController").first;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_EQ(control(op, "Status"), at("status", "Paused", sheet, 3, "MoveP", 3));
    EXPECT_EQ(host.agentCounts("ArmController").first, arm_after_step);  // MoveP held

    const auto resumed = control(op, "Resume");
    ASSERT_FALSE(resumed.empty());
    EXPECT_EQ(resumed[0], "resuming");
    task.thread.join();
    EXPECT_EQ(task.report.status, lt::TaskStatus::Succeeded) << task.report.message;
    ASSERT_EQ(task.report.records.size(), 3u);
    for (const auto& r : task.report.records)
      EXPECT_EQ(r.status, lt::CommandStatus::Succeeded) << r.command;
  }
  EXPECT_EQ(control(op, "Status"), (std::vector<std::string>{"status", "Idle"}));
}

// Pause while idle makes the next task start paused (deterministic single-stepping);
// a second TaskInstruction is refused while one runs; Abort ends the task before line 1.
TEST(SystemControl, PauseWhileIdleStartsTheNextTaskPausedAndAbortEndsIt) {
  const auto dir = testTempDir();
  const std::string sheet = (dir / "TaskOrder_Waits.txt").string();
  writeText(sheet, "Wait/10\nWait/10\n");
  ls::SystemConfig c;
  c.perturbation_file = "";
  c.task_db = dir.string();
  ls::AgentHost host(c, {"TaskPlanner"}, true);
  la::AgentLink op(host.context(), "Operator", host.endpoints());
  EXPECT_EQ(control(op, "Resume"), (std::vector<std::string>{"not running", "Idle"}));
  EXPECT_EQ(control(op, "Pause"),
            (std::vector<std::string>{"armed: the next task starts paused", "Idle"}));
  TaskThread task(host, "Waits");
  EXPECT_EQ(waitState(op, "Paused"), at("status", "Paused", sheet, 1, "Wait", 2));
  const la::RequestResult again =
      op.request("TaskPlanner", la::Message{"Operator", "TaskInstruction", {"Waits"}},
                 std::chrono::seconds(10));
  EXPECT_EQ(again.status, la::RequestStatus::kRejected);
  EXPECT_EQ(again.reason,
            "TaskPlanner failed TaskInstruction: task Waits is running; Abort it or wait for its "
            "end");
  EXPECT_EQ(control(op, "Abort"), at("aborting", "Paused", sheet, 1, "Wait", 2));
  task.thread.join();
  EXPECT_EQ(task.report.status, lt::TaskStatus::Aborted);
  EXPECT_EQ(task.report.message, sheet + ":1: aborted before Wait");
  EXPECT_EQ(control(op, "Status"), (std::vector<std::string>{"status", "Idle"}));
}

// The simulation's truth check of a succeeded task (sim_system/truth_observer.hpp): a MoveFC that
// reached its depth by the model but whose tip is truly outside the bore (pushed into the
// air beside a wrongly found hole) fails the trial; one truly in passes. The bound is half
// the model depth (the entry-plane error is a few mm).
TEST(SystemRun, TruthCheckFailsAMoveFCThatIsNotTrulyInTheBore) {
  lt::TaskReport report;
  report.status = lt::TaskStatus::Succeeded;
  lt::CommandRecord fc;
  fc.command = "MoveFC";
  fc.status = lt::CommandStatus::Succeeded;
  fc.where.file = "TaskOrder_InsertBolt.txt";
  fc.where.line = 42;
  fc.where.column = 1;
  fc.values = {{"true_depth_mm", "19.950"}, {"model_depth_mm", "20.004"}};
  report.records.push_back(fc);
  EXPECT_EQ(linework::sim_system::truthCheck(report), "");
  report.records[0].values = {{"true_depth_mm", "-7.689"}, {"model_depth_mm", "20.004"}};
  EXPECT_EQ(linework::sim_system::truthCheck(report),
            "TaskOrder_InsertBolt.txt:42:1: MoveFC reported 20.00 mm in, but the bolt's tip is "
            "truly -7.69 mm past the true entry (less than half): not inserted");
  report.records[0].values = {{"true_depth_mm", "9.99"}, {"model_depth_mm", "20.0"}};
  EXPECT_NE(linework::sim_system::truthCheck(report), "");
  report.records[0].values = {{"true_depth_mm", "10.01"}, {"model_depth_mm", "20.0"}};
  EXPECT_EQ(linework::sim_system::truthCheck(report), "");
  // A failed task is judged by its own failure, not by the truth.
  report.status = lt::TaskStatus::Failed;
  report.records[0].values = {{"true_depth_mm", "-7.689"}, {"model_depth_mm", "20.004"}};
  EXPECT_EQ(linework::sim_system::truthCheck(report), "");
}
