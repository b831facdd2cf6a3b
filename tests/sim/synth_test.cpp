// Synthetic datasets (sim/synth.hpp): what the simulation writes, the dataset reader
// reads back with its ground truth, and the truth agrees with the world it came from.
#include <gtest/gtest.h>

#include <support/files.hpp>

#include <linework/datasets/dataset.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/synth.hpp>

namespace lm = linework::models;
namespace ls = linework::sim;
namespace ld = linework::datasets;

namespace {
const std::string kRobot = "models/robots/lw6_boom/robot.yaml";
const std::string kScene = "models/scenes/pole_crossarm/environment.yaml";

lm::StereoRig nominalRig() {
  // The default robot's nominal calibration (see models/robots/lw6_boom/stereo.yaml).
  const double f = 320.0 / std::tan(M_PI / 6.0);
  const lm::Distortion d{-0.05, 0.01, 0.0, 0.0, 0.0};
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  T_left_right.translation() = Eigen::Vector3d(0.3, 0, 0);
  return {lm::PinholeCamera(640, 480, f, f, 319.5, 239.5, d),
          lm::PinholeCamera(640, 480, f, f, 319.5, 239.5, d), T_left_right};
}

ls::JointTrajectory shortMove(const lm::RobotModel& robot) {
  ls::JointTrajectory t;
  t.joints = {"joint_1", "boom_slew"};
  const double q1 = robot.state.positions.at("joint_1");
  const double s = robot.state.positions.at("boom_slew");
  t.time_s = {0.0, 0.3};
  t.positions = {{q1, s}, {q1 + 0.02, s + 0.01}};
  return t;
}
}  // namespace

TEST(Synth, DatasetReadsBackWithItsGroundTruth) {
  const lm::RobotModel robot = lm::loadRobot(kRobot);
  const lm::Environment scene = lm::Environment::load(kScene);
  const auto dir = linework::testing::testTempDir() / "synth";
  ls::SynthOptions options;
  options.frame_rate_hz = 10.0;
  options.calibration_file = robot.stereo->calibration_path;
  const auto summary =
      ls::synthesizeDataset(robot, scene, nominalRig(), shortMove(robot), dir.string(), options);
  EXPECT_EQ(summary.frames, 4);  // t = 0, 0.1, 0.2, 0.3 s

  const ld::Dataset ds = ld::Dataset::open(dir.string(), {.decode_images = true});
  ASSERT_EQ(ds.size(), 4);
  EXPECT_EQ(ds.info().width_px, 640);
  EXPECT_TRUE(ds.info().has_right);
  const lm::Kinematics kinematics(robot);
  for (std::int64_t k = 0; k < ds.size(); ++k) {
    // Stamps are the simulation time of each exposure: 0.1 s apart to the step (1 ms).
    EXPECT_NEAR(ds.frame(k).stamp_s, 0.1 * static_cast<double>(k), 1e-9);
    // Truth equals the model here, so the hole is where the Environment DB says.
    const auto hole = ds.groundTruthPose(k, "Hole_RoadSide_CrossArm");
    ASSERT_TRUE(hole.has_value());
    EXPECT_LT((hole->matrix() - scene.worldPose("Hole_RoadSide_CrossArm").matrix()).norm(), 1e-12);
    // ... and the believed tool pose (nominal FK at the measured joints) is the true one:
    // the same kinematics in double precision, ~1e-15 m apart.
    const auto tool = ds.groundTruthPose(k, "tool");
    ASSERT_TRUE(tool.has_value());
    EXPECT_LT((tool->matrix() - ds.frame(k).T_world_tool->matrix()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_TRUE(ds.groundTruthPoint(k, "bolt_tip").has_value());
    EXPECT_TRUE(ds.groundTruthPose(k, "stereo_left").has_value());
  }
  // The commanded joint_1 rises by 0.02 rad over 0.3 s; the joint servo (10 Hz
  // bandwidth, ~16 ms time constant) follows with a lag of a few ms, so by the last
  // frame the measured joint has moved by more than half of it.
  const Eigen::Index j1 = 0;
  EXPECT_GT(ds.frame(3).joint_positions[j1] - ds.frame(0).joint_positions[j1], 0.01);
}

TEST(Synth, BadInputIsRefusedWithTheReason) {
  const lm::RobotModel robot = lm::loadRobot(kRobot);
  const lm::Environment scene = lm::Environment::load(kScene);
  const auto dir = linework::testing::testTempDir() / "synth";
  ls::JointTrajectory t = shortMove(robot);
  t.joints[0] = "joint_9";
  try {
    ls::synthesizeDataset(robot, scene, nominalRig(), t, dir.string());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "trajectory joint 'joint_9' is not a movable joint of 'lw6_boom'");
  }
  try {
    ls::namedSweep("spiral", robot);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown sweep 'spiral' (known: default)");
  }
  linework::testing::writeText(dir / "t.csv", "time_s,joint_1\n0,0\n0,0.1\n");
  try {
    ls::readJointTrajectory((dir / "t.csv").string());
    FAIL();
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "t.csv").string() + ":3: time_s 0 is not after 0");
  }
}

TEST(Synth, PerturbedTruthIsRecordedAndDiffersFromTheModel) {
  const lm::RobotModel robot = lm::loadRobot(kRobot);
  const lm::Environment scene = lm::Environment::load(kScene);
  const auto root = linework::testing::testTempDir();
  const auto dir = root / "synth";
  ls::SynthOptions options;
  options.perturbation_file = "sim/perturbations/default.yaml";
  options.seed = 5;
  ls::JointTrajectory still = shortMove(robot);
  still.time_s = {0.0, 0.1};
  ls::synthesizeDataset(robot, scene, nominalRig(), still, dir.string(), options);
  const ld::Dataset ds = ld::Dataset::open(dir.string());
  ASSERT_EQ(ds.size(), 2);
  EXPECT_TRUE(std::filesystem::exists(dir / "groundtruth" / "perturbation.yaml"));
  // default.yaml moves the crossarm by sigma 20 mm per axis: the true hole is away from
  // the model's. (A draw under 0.1 mm in all three axes has probability ~1e-7.)
  const auto hole = ds.groundTruthPose(0, "Hole_RoadSide_CrossArm");
  ASSERT_TRUE(hole.has_value());
  EXPECT_GT((hole->translation() - scene.worldPose("Hole_RoadSide_CrossArm").translation()).norm(),
            1e-4);
  // The same seed gives the same truth.
  const auto dir2 = root / "synth2";
  ls::synthesizeDataset(robot, scene, nominalRig(), still, dir2.string(), options);
  const auto same = [&](const std::string& file) {
    return linework::testing::readText(dir / file) == linework::testing::readText(dir2 / file);
  };
  EXPECT_TRUE(same("groundtruth/poses.csv"));
  EXPECT_TRUE(same("left/000001.png"));  // byte for byte (not printed: binary)
}
