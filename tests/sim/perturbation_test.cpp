// Perturbation specs: fixed amounts apply exactly (FK and world poses against values
// worked out by hand and by composing the documented formulas), seeded draws are
// reproducible and independent of the rest of the spec, their sample statistics match
// the spec within bands derived below, the "none" spec gives the nominal models, the
// ground-truth writer round-trips, and every validation error by its full text.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/perturbation.hpp>

#include "support/property.hpp"

namespace lm = linework::models;
namespace ls = linework::sim;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const char* const kRobotFile = "models/robots/lw6_boom/robot.yaml";
const char* const kSceneFile = "models/scenes/pole_crossarm/environment.yaml";

const lm::RobotModel& robot() {
  static const lm::RobotModel r = lm::loadRobot(kRobotFile);
  return r;
}
const lm::Environment& scene() {
  static const lm::Environment e = lm::Environment::load(kSceneFile);
  return e;
}
lm::StereoRig rig() {
  const lm::PinholeCamera cam(640, 480, 554.2562584220407, 554.2562584220407, 319.5, 239.5,
                              lm::Distortion{-0.05, 0.01, 0, 0, 0});
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  T_left_right.translation() = Eigen::Vector3d(0.3, 0, 0);
  return {cam, cam, T_left_right};
}

const std::string kHeader = "format: linework-perturbation\nversion: 1\n";

ls::Perturbation draw(const std::string& body, std::uint64_t seed = 1) {
  return ls::drawPerturbation(ls::PerturbationSpec::parse(kHeader + body, "t.yaml"), seed, robot(),
                              scene());
}

/// The ParseError text of drawing `text` (the whole file), or "" if it drew.
std::string errorOf(const std::string& text) {
  try {
    ls::drawPerturbation(ls::PerturbationSpec::parse(text, "t.yaml"), 1, robot(), scene());
  } catch (const lm::ParseError& e) {
    return e.what();
  }
  return "";
}

double maxAbs(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

Eigen::Isometry3d rotX(double angle) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return T;
}

// ---------------------------------------------------------------------------
// Fixed amounts apply exactly.

TEST(Perturbation, JointOriginTranslationMovesTheFlangeByThatAmount) {
  // joint_2 sits 1 mm higher than the drawing says: at q = 0 every frame beyond it moves
  // 1 mm up (the joint frame's axes are the base's at q = 0) and keeps its orientation.
  const auto p = draw("robot:\n  joints:\n    joint_2:\n      origin: {xyz_mm: [0, 0, 1]}\n");
  const lm::Kinematics nominal(robot());
  const lm::Kinematics truth(ls::perturbRobot(robot(), p));
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(6);
  const Eigen::Isometry3d T_nom = nominal.fk(q0, "flange");
  const Eigen::Isometry3d T_true = truth.fk(q0, "flange");
  EXPECT_LT((T_nom.translation() - Eigen::Vector3d(0.94, 0, 1.455)).norm(), 1e-12);
  EXPECT_LT((T_true.translation() - Eigen::Vector3d(0.94, 0, 1.456)).norm(), 1e-12);
  EXPECT_LT((T_true.linear() - T_nom.linear()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Perturbation, JointOriginRotationTiltsTheChainAboutTheJointOrigin) {
  // joint_2's frame turned by 0.1 deg about its x axis. The flange is r = (0.84, 0, 0.84)
  // from joint_2's origin (0.1, 0, 0.615) at q = 0, so it moves to joint_2 + Rx(0.1 deg) r:
  // by (0, -0.84 sin(theta), 0.84 (cos(theta) - 1)) = (0, -1.466 mm, -1.28 um), and turns
  // by Rx(theta).
  const double theta = 0.1 * kDeg;
  const auto p = draw("robot:\n  joints:\n    joint_2:\n      origin: {rotvec_deg: [0.1, 0, 0]}\n");
  const lm::RobotModel true_robot = ls::perturbRobot(robot(), p);
  const lm::Kinematics nominal(robot());
  const lm::Kinematics truth(true_robot);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(6);
  const Eigen::Vector3d expected =
      Eigen::Vector3d(0.94, 0, 1.455) +
      Eigen::Vector3d(0, -0.84 * std::sin(theta), 0.84 * (std::cos(theta) - 1));
  EXPECT_LT((truth.fk(q0, "flange").translation() - expected).norm(), 1e-12);
  EXPECT_LT(
      (truth.fk(q0, "flange").linear() - rotX(theta).linear() * nominal.fk(q0, "flange").linear())
          .cwiseAbs()
          .maxCoeff(),
      1e-12);

  // At any q: T_base_f_true(q) = A(q) E A(q)^-1 T_base_f(q), with A(q) the pose of
  // joint_2's (q-independent) origin frame, fk(link_1) * T_parent_joint(joint_2).
  auto rng = linework::testing::rng(3);
  std::uniform_real_distribution<double> angle(-1.0, 1.0);
  const Eigen::Isometry3d E = p.joints.at("joint_2").origin.T_nominal_true();
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(6);
    for (int i = 0; i < 6; ++i) q[i] = angle(rng);
    const Eigen::Isometry3d A =
        nominal.fk(q, "link_1") * robot().findJoint("joint_2")->T_parent_joint;
    const Eigen::Isometry3d predicted = A * E * A.inverse() * nominal.fk(q, "bolt_tip");
    EXPECT_LT(maxAbs(truth.fk(q, "bolt_tip"), predicted), 1e-12) << "trial " << trial;
  }
}

TEST(Perturbation, EncoderOffsetIsAShiftOfTheJointAngle) {
  // joint_3 truly at q3 + 0.5 deg when it reads q3; joint_1 at q1 - 0.2 deg.
  const auto p = draw(
      "robot:\n  joints:\n    joint_3: {encoder_offset_deg: 0.5}\n"
      "    joint_1: {encoder_offset_deg: -0.2}\n");
  EXPECT_DOUBLE_EQ(p.joints.at("joint_3").encoder_offset, 0.5 * kDeg);
  const lm::Kinematics nominal(robot());
  const lm::Kinematics truth(ls::perturbRobot(robot(), p));
  auto rng = linework::testing::rng(4);
  std::uniform_real_distribution<double> angle(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(6);
    for (int i = 0; i < 6; ++i) q[i] = angle(rng);
    Eigen::VectorXd q_true = q;
    q_true[2] += 0.5 * kDeg;
    q_true[0] -= 0.2 * kDeg;
    EXPECT_LT(maxAbs(truth.fk(q, "bolt_tip"), nominal.fk(q_true, "bolt_tip")), 1e-12);
  }
}

TEST(Perturbation, LengthScaleStretchesTheJointOrigin) {
  // joint_3's origin is (0, 0, 0.705) in link_2: +1000 ppm makes the upper arm 0.705 mm
  // longer, so at q = 0 the flange is 0.705 mm higher.
  const auto p = draw("robot:\n  joints:\n    joint_3: {length_scale: 0.001}\n");
  const lm::Kinematics truth(ls::perturbRobot(robot(), p));
  EXPECT_LT((truth.fk(Eigen::VectorXd::Zero(6), "flange").translation() -
             Eigen::Vector3d(0.94, 0, 1.455705))
                .norm(),
            1e-12);
}

TEST(Perturbation, StereoMountErrorIsThePoseOfTheTrueLeftCameraInTheNominalOne) {
  const auto p = draw("camera:\n  mount: {xyz_mm: [1, -2, 3], rotvec_deg: [0.2, -0.1, 0.3]}\n");
  const Eigen::Isometry3d E = lm::fromRotationVector(Eigen::Vector3d(1e-3, -2e-3, 3e-3),
                                                     Eigen::Vector3d(0.2, -0.1, 0.3) * kDeg);
  EXPECT_LT(maxAbs(p.camera.mount.T_nominal_true(), E), 1e-15);
  const lm::Kinematics nominal(robot());
  const lm::Kinematics truth(ls::perturbRobot(robot(), p));
  EXPECT_LT(maxAbs(truth.fkWorld(robot().state, "stereo_left"),
                   nominal.fkWorld(robot().state, "stereo_left") * E),
            1e-12);
  // The arm is untouched.
  EXPECT_LT(
      maxAbs(truth.fkWorld(robot().state, "bolt_tip"), nominal.fkWorld(robot().state, "bolt_tip")),
      1e-15);
}

TEST(Perturbation, HoleErrorIsExpressedInTheHoleFrame) {
  // The hole's frame is Ry(90 deg) in the crossarm (z = world +x, x = world -z, y = world
  // +y). An error of xyz (1, 2, 0) mm moves its entry from (1.0, 0.0, 0.6) by 1 mm down
  // and 2 mm along +y: (1.0, 0.002, 0.599); its axis stays +x.
  const auto p = draw("environment:\n  Hole_RoadSide_CrossArm: {xyz_mm: [1, 2, 0]}\n");
  const lm::Environment truth = ls::perturbEnvironment(scene(), p);
  const Eigen::Isometry3d T = truth.worldPose("Hole_RoadSide_CrossArm");
  EXPECT_LT((T.translation() - Eigen::Vector3d(1.0, 0.002, 0.599)).norm(), 1e-12);
  EXPECT_LT((T.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  // Nothing else moved.
  EXPECT_EQ(truth.worldPose("CrossArm").matrix(), scene().worldPose("CrossArm").matrix());
  EXPECT_EQ(truth.worldPose("Hole_FieldSide_CrossArm").matrix(),
            scene().worldPose("Hole_FieldSide_CrossArm").matrix());
}

TEST(Perturbation, EnvironmentErrorsComposeDownTheTree) {
  // T_world_hole_true = T_world_crossarm * E_crossarm * T_crossarm_hole * E_hole; children
  // and other features of the crossarm follow E_crossarm.
  const auto p = draw(
      "environment:\n"
      "  Hole_RoadSide_CrossArm: {xyz_mm: [0.5, -0.3, 0], rotvec_deg: [0.2, 0.1, 0]}\n"
      "  CrossArm: {xyz_mm: [10, -20, 5], rotvec_deg: [0.5, -1.0, 2.0]}\n");
  const Eigen::Isometry3d E_arm = p.environment.at("CrossArm").error.T_nominal_true();
  const Eigen::Isometry3d E_hole =
      p.environment.at("Hole_RoadSide_CrossArm").error.T_nominal_true();
  EXPECT_LT(maxAbs(E_arm, lm::fromRotationVector(Eigen::Vector3d(0.010, -0.020, 0.005),
                                                 Eigen::Vector3d(0.5, -1.0, 2.0) * kDeg)),
            1e-15);
  const lm::Environment truth = ls::perturbEnvironment(scene(), p);
  const Eigen::Isometry3d T_world_arm = scene().worldPose("CrossArm");
  EXPECT_LT(maxAbs(truth.worldPose("CrossArm"), T_world_arm * E_arm), 1e-12);
  EXPECT_LT(maxAbs(truth.worldPose("Hole_RoadSide_CrossArm"),
                   T_world_arm * E_arm *
                       scene().relativePose("CrossArm", "Hole_RoadSide_CrossArm") * E_hole),
            1e-12);
  EXPECT_LT(
      maxAbs(truth.worldPose("Hole_FieldSide_CrossArm"),
             T_world_arm * E_arm * scene().relativePose("CrossArm", "Hole_FieldSide_CrossArm")),
      1e-12);
  EXPECT_LT(maxAbs(truth.worldPose("Insulator_Pin_Middle"),
                   T_world_arm * E_arm * scene().relativePose("CrossArm", "Insulator_Pin_Middle")),
            1e-12);
  EXPECT_EQ(truth.worldPose("Pole").matrix(), scene().worldPose("Pole").matrix());
}

TEST(Perturbation, RigGetsTheIntrinsicDeltasAndTheExtrinsicError) {
  const auto p = draw(
      "camera:\n"
      "  left: {fx_px: 2.5, cy_px: -1.25, k1: 0.004}\n"
      "  right: {fy_px: -3, cx_px: 0.5, p2: 0.0001}\n"
      "  T_left_right: {xyz_mm: [0.2, 0, 0], rotvec_deg: [0, 0.05, 0]}\n");
  const lm::StereoRig nominal = rig();
  const lm::StereoRig truth = ls::perturbRig(nominal, p);
  EXPECT_EQ(truth.left.fx(), nominal.left.fx() + 2.5);
  EXPECT_EQ(truth.left.fy(), nominal.left.fy());
  EXPECT_EQ(truth.left.cy(), 239.5 - 1.25);
  EXPECT_EQ(truth.left.distortion().k1, -0.05 + 0.004);
  EXPECT_EQ(truth.right.fy(), nominal.right.fy() - 3);
  EXPECT_EQ(truth.right.cx(), 320.0);
  EXPECT_EQ(truth.right.distortion().p2, 0.0001);
  EXPECT_EQ(truth.right.distortion().k1, -0.05);
  // Baseline 0.3 m + 0.2 mm along x, turned 0.05 deg about y.
  EXPECT_LT(
      maxAbs(truth.T_left_right,
             nominal.T_left_right * lm::fromRotationVector(Eigen::Vector3d(0.0002, 0, 0),
                                                           Eigen::Vector3d(0, 0.05 * kDeg, 0))),
      1e-15);
  EXPECT_NEAR(truth.baselineMetres(), 0.3002, 1e-12);
  // A true camera that is not a camera is refused.
  EXPECT_THROW(ls::perturbRig(nominal, draw("camera:\n  left: {fx_px: -600}\n")),
               std::invalid_argument);
}

TEST(Perturbation, SensorsAndWorldOptions) {
  const auto p = draw(
      "sensors:\n"
      "  image_noise_sigma_dn: 1.5\n  latency_frames: 2\n"
      "  ft_bias_force_N: [0.5, -0.25, 1]\n  ft_bias_torque_Nm: [0.01, 0, -0.02]\n"
      "  ft_noise_sigma_force_N: 0.2\n  ft_noise_sigma_torque_Nm: 0.004\n");
  EXPECT_EQ(p.sensors.image_noise_sigma_dn, 1.5);
  EXPECT_EQ(p.sensors.latency_frames, 2);
  ls::WorldOptions base;
  base.seed = 77;
  const ls::WorldOptions o = ls::worldOptions(p, base);
  Eigen::Matrix<double, 6, 1> bias;
  bias << 0.5, -0.25, 1, 0.01, 0, -0.02;
  EXPECT_EQ(o.ft_bias, bias);
  EXPECT_EQ(o.ft_noise_force_N, 0.2);
  EXPECT_EQ(o.ft_noise_torque_Nm, 0.004);
  EXPECT_EQ(o.seed, 77u);
  ls::SimStereoCameraOptions cam_base;
  cam_base.seed = 5;
  const ls::SimStereoCameraOptions c = ls::simCameraOptions(p, cam_base);
  EXPECT_EQ(c.pixel_noise_sigma, 1.5);
  EXPECT_EQ(c.latency_frames, 2);
  EXPECT_EQ(c.seed, 5u);
  const ls::SimStereoCameraSetup setup = ls::simCameraSetup(rig(), p);
  EXPECT_EQ(setup.left_frame, "stereo_left");
  EXPECT_EQ(setup.believed_rig.left.intrinsics(), rig().left.intrinsics());
  EXPECT_TRUE(setup.T_frame_left_true.isApprox(Eigen::Isometry3d::Identity(), 0.0));
}

// ---------------------------------------------------------------------------
// The "none" spec and the shipped default.

TEST(Perturbation, NoneSpecGivesTheNominalModels) {
  const auto p = ls::loadPerturbation("sim/perturbations/none.yaml", 123, robot(), scene());
  EXPECT_TRUE(p.isZero());
  EXPECT_EQ(lm::compareRobots(robot(), ls::perturbRobot(robot(), p), 0.0), "");
  const lm::Environment env = ls::perturbEnvironment(scene(), p);
  for (const auto& o : scene().objects()) {
    EXPECT_EQ(env.worldPose(o.name).matrix(), scene().worldPose(o.name).matrix()) << o.name;
    for (const auto& f : o.features) {
      EXPECT_EQ(env.worldPose(f.name).matrix(), scene().worldPose(f.name).matrix()) << f.name;
    }
  }
  const lm::StereoRig r = ls::perturbRig(rig(), p);
  EXPECT_EQ(r.left.intrinsics(), rig().left.intrinsics());
  EXPECT_EQ(r.right.intrinsics(), rig().right.intrinsics());
  EXPECT_EQ(r.T_left_right.matrix(), rig().T_left_right.matrix());
  EXPECT_EQ(ls::worldOptions(p).ft_bias, (Eigen::Matrix<double, 6, 1>::Zero()));
  EXPECT_EQ(ls::describe(p),
            "Perturbation from sim/perturbations/none.yaml, seed 123: none (the truth is the "
            "nominal model)\n");
}

TEST(Perturbation, DefaultSpecDrawsEveryItemAndApplies) {
  const auto p = ls::loadPerturbation("sim/perturbations/default.yaml", 7, robot(), scene());
  EXPECT_EQ(p.joints.size(), 7u);  // six arm joints and bolt_grasp
  for (const auto& name : robot().armJointNames()) {
    ASSERT_TRUE(p.joints.count(name)) << name;
    EXPECT_NE(p.joints.at(name).encoder_offset, 0.0) << name;
    EXPECT_FALSE(p.joints.at(name).origin.isZero()) << name;
  }
  EXPECT_EQ(p.joints.at("bolt_grasp").encoder_offset, 0.0);  // a fixed joint
  EXPECT_EQ(p.environment.size(), 2u);
  // The hole's z error (along its axis) is fixed at 0 by the spec.
  EXPECT_EQ(p.environment.at("Hole_RoadSide_CrossArm").error.xyz_m.z(), 0.0);
  EXPECT_EQ(p.sensors.latency_frames, 1);
  EXPECT_FALSE(p.camera.mount.isZero());
  // Applies without complaint and changes what it should.
  const lm::RobotModel true_robot = ls::perturbRobot(robot(), p);
  EXPECT_NE(lm::compareRobots(robot(), true_robot), "");
  const lm::Environment env = ls::perturbEnvironment(scene(), p);
  const double moved_mm = (env.worldPose("Hole_RoadSide_CrossArm").translation() -
                           scene().worldPose("Hole_RoadSide_CrossArm").translation())
                              .norm() *
                          1e3;
  EXPECT_GT(moved_mm, 0.0);
  EXPECT_LT(moved_mm, 200.0);  // sigma 20 mm per axis for the crossarm: far inside
  const std::string text = ls::describe(p);
  EXPECT_NE(text.find("joint_1:"), std::string::npos) << text;
  EXPECT_NE(text.find("Hole_RoadSide_CrossArm:"), std::string::npos) << text;
  EXPECT_NE(text.find("latency 1 frame(s)"), std::string::npos) << text;
}

TEST(Perturbation, DescribeSaysWhatDiffersInMillimetresAndDegrees) {
  const auto p = draw(
      "robot:\n  joints:\n    joint_2: {origin: {xyz_mm: [0, 0, 1]}, encoder_offset_deg: 0.05}\n"
      "environment:\n  CrossArm: {rotvec_deg: [0, 0, 2]}\n"
      "sensors:\n  latency_frames: 1\n",
      5);
  EXPECT_EQ(ls::describe(p),
            "Perturbation from t.yaml, seed 5\n"
            "Joints:\n"
            "  joint_2: origin xyz (0.000, 0.000, 1.000) mm, rotvec (0.0000, 0.0000, 0.0000) deg "
            "(1.000 mm, 0.0000 deg); encoder offset 0.0500 deg;\n"
            "Environment (true in nominal, own axes):\n"
            "  CrossArm: xyz (0.000, 0.000, 0.000) mm, rotvec (0.0000, 0.0000, 2.0000) deg "
            "(0.000 mm, 2.0000 deg)\n"
            "Sensors:\n"
            "  latency 1 frame(s)\n");
}

// ---------------------------------------------------------------------------
// Seeded draws.

TEST(Perturbation, SameSeedSameDrawDifferentSeedDifferentDraw) {
  const auto spec = ls::PerturbationSpec::load("sim/perturbations/default.yaml");
  const auto a = ls::drawPerturbation(spec, 42, robot(), scene());
  const auto b = ls::drawPerturbation(spec, 42, robot(), scene());
  const auto c = ls::drawPerturbation(spec, 43, robot(), scene());
  EXPECT_EQ(ls::toYaml(a), ls::toYaml(b));
  EXPECT_NE(ls::toYaml(a), ls::toYaml(c));
  EXPECT_EQ(a.joints.at("joint_4").origin.xyz_m, b.joints.at("joint_4").origin.xyz_m);
  EXPECT_NE(a.joints.at("joint_4").origin.xyz_m, c.joints.at("joint_4").origin.xyz_m);
}

TEST(Perturbation, AnItemsDrawDoesNotDependOnTheRestOfTheSpec) {
  // The same CrossArm and joint_2 items, alone or among others, in another order, or
  // joint_2 given explicitly instead of through all_arm_joints: bit-identical values.
  const auto alone = draw("environment:\n  CrossArm: {xyz_mm: {sigma: 20}}\n", 9);
  const auto crowded = draw(
      "sensors:\n  ft_bias_force_N: {sigma: 1}\n"
      "robot:\n  joints:\n    all_arm_joints: {origin: {xyz_mm: {sigma: 0.3}}}\n"
      "environment:\n  Hole_RoadSide_CrossArm: {xyz_mm: {sigma: 1}}\n"
      "  CrossArm: {xyz_mm: {sigma: 20}, rotvec_deg: {sigma: 1}}\n"
      "camera:\n  left: {fx_px: {sigma: 2}}\n",
      9);
  EXPECT_EQ(alone.environment.at("CrossArm").error.xyz_m,
            crowded.environment.at("CrossArm").error.xyz_m);
  const auto explicit_joint =
      draw("robot:\n  joints:\n    joint_2: {origin: {xyz_mm: {sigma: 0.3}}}\n", 9);
  EXPECT_EQ(explicit_joint.joints.at("joint_2").origin.xyz_m,
            crowded.joints.at("joint_2").origin.xyz_m);
  // A fixed component consumes nothing: y and z draw the same with x fixed or drawn.
  const auto mixed = draw("environment:\n  CrossArm: {xyz_mm: [5, {sigma: 20}, {sigma: 20}]}\n", 9);
  EXPECT_EQ(mixed.environment.at("CrossArm").error.xyz_m.x(), 0.005);
  EXPECT_EQ(mixed.environment.at("CrossArm").error.xyz_m.tail<2>(),
            alone.environment.at("CrossArm").error.xyz_m.tail<2>());
}

TEST(Perturbation, NamedJointKeysReplaceTheGroupsKeyByKey) {
  const auto p = draw(
      "robot:\n  joints:\n"
      "    all_arm_joints: {origin: {xyz_mm: [1, 0, 0], rotvec_deg: [0, 0, 0.1]}, "
      "encoder_offset_deg: 0.05}\n"
      "    joint_5: {origin: {xyz_mm: [0, 2, 0]}}\n");
  EXPECT_EQ(p.joints.size(), 6u);
  EXPECT_EQ(p.joints.at("joint_1").origin.xyz_m, Eigen::Vector3d(0.001, 0, 0));
  EXPECT_EQ(p.joints.at("joint_5").origin.xyz_m, Eigen::Vector3d(0, 0.002, 0));
  EXPECT_EQ(p.joints.at("joint_5").origin.rotvec_rad, Eigen::Vector3d(0, 0, 0.1 * kDeg));
  EXPECT_EQ(p.joints.at("joint_5").encoder_offset, 0.05 * kDeg);
}

// Chi-square quantile by the Wilson-Hilferty approximation: (X/k)^(1/3) is nearly normal
// with mean 1 - 2/(9k) and variance 2/(9k), so chi2_p(k) ~ k (1 - 2/(9k) + z_p
// sqrt(2/(9k)))^3; its relative error is below 1e-3 for k >= 100.
double chiSquareQuantile(double k, double z) {
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + z * std::sqrt(a), 3);
}

TEST(Perturbation, SampleStatisticsMatchTheSpec) {
  // N independent draws (seeds 1..N). Acceptance bands at 99.9% (two-sided, z = 3.2905):
  // - normal with known mean m and sigma s: S = sum (x - m)^2 / s^2 ~ chi2(N), so the
  //   sample sigma sqrt(S s^2 / N) lies in s [sqrt(chi2_0.0005(N) / N), sqrt(chi2_0.9995(N)
  //   / N)] = s [0.9483, 1.0523] for N = 2000; the sample mean in m +- z s / sqrt(N);
  // - uniform on [a, b): every value in [a, b); its 10 equal bins hold counts c_i with
  //   sum (c_i - N/10)^2 / (N/10) ~ chi2(9), below chi2_0.999(9) = 27.877 (one-sided);
  // - two items' streams are independent: the sample correlation r of fx and fy is
  //   ~ N(0, 1/N), so |r| < z / sqrt(N).
  const int n = linework::testing::trials(2000);
  const auto spec = ls::PerturbationSpec::parse(
      kHeader +
          "camera:\n  left: {fx_px: {sigma: 2.0}, fy_px: {sigma: 2.0}, cx_px: {mean: 1.0, "
          "sigma: 0.5}, k1: {uniform: [-0.01, 0.03]}}\n",
      "t.yaml");
  std::vector<double> fx, fy, cx, k1;
  for (int seed = 1; seed <= n; ++seed) {
    const auto p = ls::drawPerturbation(spec, seed, robot(), scene());
    fx.push_back(p.camera.left.fx_px);
    fy.push_back(p.camera.left.fy_px);
    cx.push_back(p.camera.left.cx_px);
    k1.push_back(p.camera.left.distortion.k1);
  }
  const double z = 3.2905;
  const double lo = std::sqrt(chiSquareQuantile(n, -z) / n);
  const double hi = std::sqrt(chiSquareQuantile(n, z) / n);
  auto checkNormal = [&](const std::vector<double>& x, double mean, double sigma,
                         const char* what) {
    double sum = 0, ss = 0;
    for (double v : x) {
      sum += v;
      ss += (v - mean) * (v - mean);
    }
    const double sample_sigma = std::sqrt(ss / n);
    EXPECT_GT(sample_sigma, sigma * lo) << what;
    EXPECT_LT(sample_sigma, sigma * hi) << what;
    EXPECT_LT(std::abs(sum / n - mean), z * sigma / std::sqrt(n)) << what;
    std::printf("%s: sample sigma %.4f in [%.4f, %.4f], mean %.4f (spec %.4f +- %.4f)\n", what,
                sample_sigma, sigma * lo, sigma * hi, sum / n, mean, z * sigma / std::sqrt(n));
  };
  checkNormal(fx, 0.0, 2.0, "fx_px");
  checkNormal(fy, 0.0, 2.0, "fy_px");
  checkNormal(cx, 1.0, 0.5, "cx_px");

  std::vector<int> bins(10, 0);
  for (double v : k1) {
    ASSERT_GE(v, -0.01);
    ASSERT_LT(v, 0.03);
    ++bins[std::min(9, static_cast<int>((v + 0.01) / 0.04 * 10))];
  }
  double chi2 = 0;
  for (int c : bins) chi2 += (c - n / 10.0) * (c - n / 10.0) / (n / 10.0);
  EXPECT_LT(chi2, 27.877);
  std::printf("k1 uniform: chi2 over 10 bins %.2f (< 27.877)\n", chi2);

  double sxy = 0, sxx = 0, syy = 0;
  for (int i = 0; i < n; ++i) {
    sxy += fx[i] * fy[i];
    sxx += fx[i] * fx[i];
    syy += fy[i] * fy[i];
  }
  const double r = sxy / std::sqrt(sxx * syy);
  EXPECT_LT(std::abs(r), z / std::sqrt(n));
  std::printf("corr(fx, fy) %.4f (|r| < %.4f)\n", r, z / std::sqrt(n));
}

// ---------------------------------------------------------------------------
// Ground truth file.

TEST(Perturbation, GroundTruthFileLoadsBackToTheSameTruth) {
  const auto p = ls::loadPerturbation("sim/perturbations/default.yaml", 2024, robot(), scene());
  const fs::path dir = fs::temp_directory_path() / ("lw_pert_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "truth.yaml").string();
  ls::writePerturbation(file, p);
  const auto q = ls::loadPerturbation(file, 1, robot(), scene());  // any seed
  fs::remove_all(dir);
  ASSERT_EQ(q.joints.size(), p.joints.size());
  for (const auto& [name, e] : p.joints) {
    const auto& f = q.joints.at(name);
    EXPECT_LT((f.origin.xyz_m - e.origin.xyz_m).norm(), 1e-18) << name;
    EXPECT_LT((f.origin.rotvec_rad - e.origin.rotvec_rad).norm(), 1e-18) << name;
    EXPECT_NEAR(f.length_scale, e.length_scale, 1e-20) << name;
    EXPECT_NEAR(f.encoder_offset, e.encoder_offset, 1e-18) << name;
  }
  EXPECT_LT((q.camera.mount.xyz_m - p.camera.mount.xyz_m).norm(), 1e-17);
  EXPECT_NEAR(q.camera.left.fx_px, p.camera.left.fx_px, 1e-14);
  EXPECT_NEAR(q.camera.right.distortion.k1, p.camera.right.distortion.k1, 1e-18);
  for (const auto& [name, e] : p.environment) {
    EXPECT_LT((q.environment.at(name).error.xyz_m - e.error.xyz_m).norm(), 1e-17) << name;
    EXPECT_LT((q.environment.at(name).error.rotvec_rad - e.error.rotvec_rad).norm(), 1e-17);
  }
  EXPECT_LT((q.sensors.ft_bias_force_N - p.sensors.ft_bias_force_N).norm(), 1e-15);
  EXPECT_EQ(q.sensors.latency_frames, 1);
  EXPECT_EQ(q.sensors.image_noise_sigma_dn, 1.0);
  // The same truth applied: robots equal to far below a micrometre.
  EXPECT_EQ(lm::compareRobots(ls::perturbRobot(robot(), p), ls::perturbRobot(robot(), q), 1e-15),
            "");
  EXPECT_NE(ls::toYaml(p).find("drawn_from: {spec: \"sim/perturbations/default.yaml\", seed: "
                               "\"2024\"}"),
            std::string::npos);
}

// ---------------------------------------------------------------------------
// Validation errors, by full text.

TEST(PerturbationErrors, StructureAndDistributions) {
  EXPECT_EQ(errorOf("version: 1\n"), "t.yaml:1:1: missing key 'format' in the perturbation spec");
  EXPECT_EQ(errorOf("format: linework-perturbation\nversion: 2\n"),
            "t.yaml:2:10: unsupported version 2 (this build reads 1)");
  EXPECT_EQ(errorOf(kHeader + "robots: {}\n"),
            "t.yaml:3:1: unknown key 'robots' in the perturbation spec (expected one of: "
            "format, version, description, robot, camera, environment, sensors, drawn_from)");
  EXPECT_EQ(errorOf(kHeader + "robot:\n  joints:\n    joint_2:\n      orign: {}\n"),
            "t.yaml:6:7: unknown key 'orign' in robot.joints.joint_2 (expected one of: origin, "
            "length_scale, encoder_offset_deg, encoder_offset_mm)");
  EXPECT_EQ(
      errorOf(kHeader + "robot:\n  joints:\n    joint_2: {encoder_offset_deg: {sigma: -0.1}}\n"),
      "t.yaml:5:43: robot.joints.joint_2.encoder_offset_deg.sigma must be >= 0, got -0.1");
  EXPECT_EQ(errorOf(kHeader + "camera:\n  left: {fx_px: {sgima: 1}}\n"),
            "t.yaml:4:18: unknown key 'sgima' in camera.left.fx_px (expected one of: sigma, "
            "mean, uniform)");
  EXPECT_EQ(errorOf(kHeader + "camera:\n  left: {k1: {uniform: [0.02, 0.01]}}\n"),
            "t.yaml:4:24: camera.left.k1.uniform must be [low, high] with low <= high, got "
            "[0.02, 0.01]");
  EXPECT_EQ(errorOf(kHeader + "camera:\n  left: {k1: {mean: 0.01}}\n"),
            "t.yaml:4:14: camera.left.k1 is not a distribution: give {sigma: s}, {mean: m, "
            "sigma: s} or {uniform: [a, b]}");
  EXPECT_EQ(errorOf(kHeader + "camera:\n  left: {k1: {uniform: [0, 1], sigma: 1}}\n"),
            "t.yaml:4:14: camera.left.k1 mixes uniform with sigma/mean; give one of {sigma: s}, "
            "{mean: m, sigma: s} or {uniform: [a, b]}");
  EXPECT_EQ(errorOf(kHeader + "camera:\n  left: {cx_px: [1, 2]}\n"),
            "t.yaml:4:17: camera.left.cx_px must be a number or a distribution ({sigma: s}, "
            "{mean: m, sigma: s} or {uniform: [a, b]})");
  EXPECT_EQ(errorOf(kHeader + "environment:\n  CrossArm: {xyz_mm: [1, 2]}\n"),
            "t.yaml:4:22: environment.CrossArm.xyz_mm must be a list of 3 numbers or "
            "distributions, got 2 entries");
  EXPECT_EQ(errorOf(kHeader + "environment:\n  CrossArm: {rotvec_deg: [1, 2, x]}\n"),
            "t.yaml:4:33: environment.CrossArm.rotvec_deg[2] must be a number, got 'x'");
  EXPECT_EQ(errorOf(kHeader + "sensors:\n  image_noise_sigma_dn: -1\n"),
            "t.yaml:4:25: sensors.image_noise_sigma_dn must be >= 0, got -1");
  EXPECT_EQ(errorOf(kHeader + "sensors:\n  latency_frames: 0.5\n"),
            "t.yaml:4:19: sensors.latency_frames must be an integer, got '0.5'");
  EXPECT_EQ(errorOf(kHeader + "sensors:\n  ft_noise_sigma_force_N: {sigma: 1}\n"),
            "t.yaml:4:27: sensors.ft_noise_sigma_force_N must be a number");
}

TEST(PerturbationErrors, NamesAreCheckedAgainstTheModels) {
  EXPECT_EQ(errorOf(kHeader + "robot:\n  joints:\n    joint_7: {encoder_offset_deg: 0.1}\n"),
            "t.yaml:5:5: unknown joint 'joint_7' in robot.joints of robot 'lw6_boom' (did you "
            "mean 'joint_1'?)");
  EXPECT_EQ(errorOf(kHeader + "robot:\n  joints:\n    elbow: {encoder_offset_deg: 0.1}\n"),
            "t.yaml:5:5: unknown joint 'elbow' in robot.joints of robot 'lw6_boom'");
  EXPECT_EQ(errorOf(kHeader + "environment:\n  Crossarm: {xyz_mm: [1, 0, 0]}\n"),
            "t.yaml:4:3: unknown object or feature 'Crossarm' in environment of "
            "'pole_crossarm' (did you mean 'CrossArm'?)");
  EXPECT_EQ(errorOf(kHeader + "robot:\n  joints:\n    joint_2: {encoder_offset_mm: 0.1}\n"),
            "t.yaml:5:15: joint 'joint_2' is revolute: give encoder_offset_deg, not "
            "encoder_offset_mm");
  EXPECT_EQ(errorOf(kHeader + "robot:\n  joints:\n    boom_lift: {encoder_offset_deg: 0.1}\n"),
            "t.yaml:5:17: joint 'boom_lift' is prismatic: give encoder_offset_mm, not "
            "encoder_offset_deg");
  EXPECT_EQ(errorOf(kHeader + "robot:\n  joints:\n    ft_mount: {encoder_offset_deg: 0.1}\n"),
            "t.yaml:5:16: joint 'ft_mount' is fixed: it has no encoder offset");
  // The group applies each offset key to the joints of its kind: no error.
  EXPECT_EQ(errorOf(kHeader + "robot:\n  joints:\n    all_arm_joints: {encoder_offset_deg: 0.1, "
                              "encoder_offset_mm: 0.1}\n"),
            "");
}

TEST(PerturbationErrors, ApplyingToAnotherModelNamesTheSpecEntry) {
  // Drawn for lw6_boom, applied to a robot without joint_6 or a stereo mount.
  const auto p = draw(
      "robot:\n  joints:\n    joint_6: {encoder_offset_deg: 0.1}\n"
      "camera:\n  mount: {xyz_mm: [1, 0, 0]}\n");
  lm::RobotModel other = robot();
  other.stereo.reset();
  try {
    ls::perturbRobot(other, p);
    ADD_FAILURE() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              "t.yaml:7:3: camera.mount is given but robot 'lw6_boom' has no stereo mount "
              "(sensors.stereo)");
  }
  auto q = p;
  q.joints["joint_9"] = q.joints.at("joint_6");
  try {
    ls::perturbRobot(robot(), q);
    ADD_FAILURE() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              "t.yaml:5:5: unknown joint 'joint_9' for robot 'lw6_boom' (did you mean "
              "'joint_1'?)");
  }
  // A hole turned too far for its drilled box cannot be applied.
  const auto tilted = draw("environment:\n  Hole_RoadSide_CrossArm: {rotvec_deg: [0, 15, 0]}\n");
  try {
    ls::perturbEnvironment(scene(), tilted);
    ADD_FAILURE() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("t.yaml:4:3: cannot move 'Hole_RoadSide_CrossArm': ", 0),
              0u)
        << e.what();
  }
}

}  // namespace
