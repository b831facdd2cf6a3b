// Robot DB and kinematics: FK against poses worked out by hand and by composing
// Eigen transforms independently of the library, the Jacobian against finite
// differences of FK, load/write/load round trips, and every validation error by
// its full text (file:line:column: message).
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <linework/models/errors.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/models/robot.hpp>

#include "support/property.hpp"

namespace lm = linework::models;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const char* const kDefaultRobot = "models/robots/lw6_boom/robot.yaml";

/// A small arm: two revolute joints about z and a prismatic joint along x.
/// Line numbers matter: the validation tests below name them.
const std::string kTiny = R"(version: 1
name: tiny
arm:
  base_link: base
  joints:
    - name: j1
      type: revolute
      parent: base
      child: l1
      origin: {xyz: [0, 0, 0.5]}
      axis: [0, 0, 1]
      limits: {lower_deg: -90, upper_deg: 90, velocity_deg_s: 30}
    - name: j2
      type: revolute
      parent: l1
      child: l2
      origin: {xyz: [0.4, 0, 0]}
      axis: [0, 0, 1]
      limits: {lower_deg: -120, upper_deg: 120, velocity_deg_s: 30}
    - name: j3
      type: prismatic
      parent: l2
      child: l3
      origin: {xyz: [0.3, 0, 0]}
      axis: [1, 0, 0]
      limits: {lower_m: 0, upper_m: 0.2, velocity_m_s: 0.1}
links:
  - name: base
  - name: l1
  - name: l2
  - name: l3
    shapes:
      - {type: box, size_m: [0.1, 0.1, 0.1]}
frames:
  - {name: tip, link: l3, origin: {xyz: [0.1, 0, 0]}}
state:
  revolute_deg: {j1: 10}
  prismatic_m: {j3: 0.05}
)";

/// `text` with the single occurrence of `from` replaced by `to`.
std::string with(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the text";
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "'" << from << "' occurs twice";
  if (at == std::string::npos) return text;
  return text.substr(0, at) + to + text.substr(at + from.size());
}

Eigen::Isometry3d pose(const Eigen::Vector3d& t, const Eigen::Matrix3d& R) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

Eigen::Matrix3d Rz(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

/// Max abs difference of the 4x4 matrices.
double poseError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = fs::temp_directory_path() /
           ("linework_robot_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  static std::string read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  /// what() of the ParseError that loading `text` throws ("" if it loads).
  std::string loadError(const std::string& text, const std::string& name = "robot.yaml") {
    const std::string path = write(name, text);
    try {
      lm::loadRobot(path);
    } catch (const lm::ParseError& e) {
      return e.what();
    }
    return "";
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// ---------------------------------------------------------------------------
// Forward kinematics against hand-computed poses

using HandChain = TempDir;

TEST_F(HandChain, PlanarChainMatchesTrigonometry) {
  const lm::Kinematics kin(lm::loadRobot(write("tiny.yaml", kTiny)));
  ASSERT_EQ(kin.armDof(), 3);
  // q = (30 deg, 60 deg, 0.05 m): the links 0.4 m and 0.3 + 0.05 + 0.1 m long.
  //   x = 0.4 cos 30 + 0.45 cos 90 = 0.346410161513775, y = 0.4 sin 30 + 0.45 sin 90 = 0.65,
  //   z = 0.5, R = Rz(90 deg).
  Eigen::VectorXd q(3);
  q << 30 * kDeg, 60 * kDeg, 0.05;
  const Eigen::Isometry3d expected = pose(
      {0.346410161513775, 0.65, 0.5}, (Eigen::Matrix3d() << 0, -1, 0, 1, 0, 0, 0, 0, 1).finished());
  EXPECT_LT(poseError(kin.fk(q, "tip"), expected), 1e-12);
  // q = (-45 deg, 90 deg, 0.2 m): x = 0.4 cos(-45) + 0.6 cos 45 = 0.707106781186548,
  //   y = 0.4 sin(-45) + 0.6 sin 45 = 0.141421356237310, R = Rz(45 deg).
  q << -45 * kDeg, 90 * kDeg, 0.2;
  EXPECT_LT(
      poseError(kin.fk(q, "tip"), pose({0.707106781186548, 0.141421356237310, 0.5}, Rz(kPi / 4))),
      1e-12);
  // The world frame is the base when there is no platform.
  EXPECT_LT(poseError(kin.fkWorld(Eigen::VectorXd(0), q, "tip"), kin.fk(q, "tip")), 1e-15);
}

TEST_F(HandChain, PlanarChainJacobianByHand) {
  const lm::Kinematics kin(lm::loadRobot(write("tiny.yaml", kTiny)));
  Eigen::VectorXd q(3);
  q << 30 * kDeg, 60 * kDeg, 0.05;
  // Tip at p = (0.3464, 0.65, 0.5). Joint 1: axis z through (0, 0, 0.5): v = z x (p - p1)
  // = (-0.65, 0.3464, 0). Joint 2: axis z through (0.3464, 0.2, 0.5): v = z x (0, 0.45, 0)
  // = (-0.45, 0, 0). Joint 3 slides along l2's x, which points along base y at 30 + 60 deg.
  Eigen::Matrix<double, 6, 3> expected;
  expected << -0.65, -0.45, 0,  //
      0.346410161513775, 0, 1,  //
      0, 0, 0,                  //
      0, 0, 0,                  //
      0, 0, 0,                  //
      1, 1, 0;
  EXPECT_LT((kin.jacobian(q, "tip") - expected).cwiseAbs().maxCoeff(), 1e-12)
      << kin.jacobian(q, "tip");
}

TEST_F(HandChain, TiltedOriginAndXAxis) {
  const std::string text = R"(version: 1
name: tilt
arm:
  base_link: b
  joints:
    - name: j
      type: revolute
      parent: b
      child: c
      origin: {xyz: [0.1, 0.2, 0.3], rpy_deg: [0, 0, 90]}
      axis: [1, 0, 0]
      limits: {lower_deg: -180, upper_deg: 180, velocity_deg_s: 10}
links: [{name: b}, {name: c}]
frames: [{name: f, link: c, origin: {xyz: [0, 0, 0.2]}}]
)";
  const lm::Kinematics kin(lm::loadRobot(write("tilt.yaml", text)));
  // q = 90 deg: R = Rz(90) Rx(90), whose columns are x -> (0,1,0), y -> (0,0,1),
  // z -> (1,0,0); the frame's offset (0, 0, 0.2) becomes (0.2, 0, 0).
  Eigen::VectorXd q(1);
  q << 90 * kDeg;
  const Eigen::Matrix3d R = (Eigen::Matrix3d() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished();
  EXPECT_LT(poseError(kin.fk(q, "f"), pose({0.3, 0.2, 0.3}, R)), 1e-12);
  // At q = 0 it is the origin pose plus the offset along the joint frame's z.
  q << 0;
  EXPECT_LT(poseError(kin.fk(q, "f"), pose({0.1, 0.2, 0.5}, Rz(kPi / 2))), 1e-12);
}

TEST_F(HandChain, PlatformPlacesTheBaseInTheWorld) {
  const std::string text = R"(version: 1
name: on_truck
platform:
  T_world_vehicle: {xyz: [1, 2, 0], rpy_deg: [0, 0, 90]}
  root_link: truck
  joints:
    - {name: lift, type: prismatic, parent: truck, child: deck, origin: {xyz: [0.5, 0, 1]}, axis: [0, 0, 1], limits: {lower_m: 0, upper_m: 5, velocity_m_s: 0.1}}
    - {name: mount, type: fixed, parent: deck, child: b, origin: {rpy_deg: [0, 0, 180]}}
arm:
  base_link: b
  joints:
    - {name: j, type: revolute, parent: b, child: c, axis: [0, 0, 1], limits: {lower_deg: -180, upper_deg: 180, velocity_deg_s: 10}}
links: [{name: truck}, {name: deck}, {name: b}, {name: c}]
frames: [{name: f, link: c, origin: {xyz: [0.2, 0, 0]}}]
)";
  const lm::Kinematics kin(lm::loadRobot(write("truck.yaml", text)));
  ASSERT_EQ(kin.platformDof(), 1);
  Eigen::VectorXd lift(1), q(1);
  lift << 2.0;
  q << 90 * kDeg;
  // Deck at (0.5, 0, 1 + 2) in the truck, rotated by Rz(90) into the world and moved by
  // (1, 2, 0): (1, 2.5, 3). The base is turned by 90 + 180 deg, the joint adds 90: the
  // frame's axes are the world's and its offset (0.2, 0, 0) stays along world x.
  EXPECT_LT(poseError(kin.worldBase(lift), pose({1, 2.5, 3}, Rz(270 * kDeg))), 1e-12);
  EXPECT_LT(poseError(kin.fkWorld(lift, q, "f"), pose({1.2, 2.5, 3}, Eigen::Matrix3d::Identity())),
            1e-12);
  // The deck is rigid with the base (fixed mount): fk answers with a constant pose
  // and its Jacobian is zero. The truck moves with the lift: fk refuses.
  EXPECT_LT(poseError(kin.fk(q, "deck"), pose({0, 0, 0}, Rz(kPi))), 1e-12);
  EXPECT_EQ(kin.jacobian(q, "deck").cwiseAbs().maxCoeff(), 0.0);
  try {
    kin.fk(q, "truck");
    FAIL() << "fk of a frame that moves with the platform must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "fk: frame 'truck' moves relative to the arm base with the platform joints; use "
                 "fkWorld()");
  }
}

// ---------------------------------------------------------------------------
// The default robot against an independent composition of Eigen transforms

/// T_base_link6 of the IRB 2400-class arm, written from the numbers in its source
/// (ROS-Industrial irb2400_macro.xacro), not from the robot file.
Eigen::Isometry3d irb2400_T_base_link6(const Eigen::VectorXd& q) {
  using T = Eigen::Translation3d;
  using A = Eigen::AngleAxisd;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  return Eigen::Isometry3d(A(q[0], Z) * T(0.1, 0, 0.615) * A(q[1], Y) * T(0, 0, 0.705) *
                           A(q[2], Y) * T(0.258, 0, 0.135) * A(q[3], X) * T(0.497, 0, 0) *
                           A(q[4], Y) * T(0.085, 0, 0) * A(q[5], X));
}
/// Flange: z out of the flange = link_6 x, i.e. Ry(90 deg).
Eigen::Isometry3d T_link6_flange() {
  return Eigen::Isometry3d(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()));
}
/// Along the flange z: F/T sensor 33.3 mm, TCP 140 mm into the gripper, bolt tip
/// 145 + 60 mm into it.
Eigen::Isometry3d T_flange_tool() {
  return Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.0333 + 0.14));
}
Eigen::Isometry3d T_flange_bolt_tip() {
  return Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.0333 + 0.145 + 0.06));
}

Eigen::VectorXd randomWithin(const lm::RobotModel& m, const std::vector<std::string>& names,
                             std::mt19937_64& rng) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(names.size()));
  for (size_t i = 0; i < names.size(); ++i) {
    const lm::JointSpec* j = m.findJoint(names[i]);
    q[static_cast<Eigen::Index>(i)] =
        std::uniform_real_distribution<double>(j->position_lower, j->position_upper)(rng);
  }
  return q;
}

TEST(DefaultRobot, ZeroPoseMatchesTheDrawing) {
  const lm::Kinematics kin(lm::loadRobot(kDefaultRobot));
  ASSERT_EQ(kin.armDof(), 6);
  ASSERT_EQ(kin.platformDof(), 2);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  // At q = 0 the forearm points forward: flange at (0.1 + 0.258 + 0.497 + 0.085, 0,
  // 0.615 + 0.705 + 0.135) with z forward and x down (the ISO 9787 home pose).
  const Eigen::Matrix3d R = (Eigen::Matrix3d() << 0, 0, 1, 0, 1, 0, -1, 0, 0).finished();
  EXPECT_LT(poseError(kin.fk(q, "flange"), pose({0.94, 0, 1.455}, R)), 1e-12);
  EXPECT_LT(poseError(kin.fk(q, "bolt_tip"), pose({0.94 + 0.2383, 0, 1.455}, R)), 1e-12);
  // The wrist centre (joint 5's origin) is where axes 4, 5 and 6 meet.
  EXPECT_LT((kin.fk(q, "link_5").translation() - Eigen::Vector3d(0.855, 0, 1.455)).norm(), 1e-12);
}

TEST(DefaultRobot, FkMatchesIndependentComposition) {
  const lm::RobotModel model = lm::loadRobot(kDefaultRobot);
  const lm::Kinematics kin(model);
  // The shipped ready pose first, then seeded random ones within the limits.
  std::vector<Eigen::VectorXd> configs{kin.armPositions(model.state)};
  auto rng = linework::testing::rng();
  for (int i = 0; i < linework::testing::trials(200); ++i) {
    configs.push_back(randomWithin(model, kin.armJointNames(), rng));
  }
  for (const Eigen::VectorXd& q : configs) {
    const Eigen::Isometry3d T_base_flange = irb2400_T_base_link6(q) * T_link6_flange();
    EXPECT_LT(poseError(kin.fk(q, "flange"), T_base_flange), 1e-12) << q.transpose();
    EXPECT_LT(poseError(kin.fk(q, "tool"), T_base_flange * T_flange_tool()), 1e-12);
    EXPECT_LT(poseError(kin.fk(q, "bolt_tip"), T_base_flange * T_flange_bolt_tip()), 1e-12);
    EXPECT_LT(poseError(kin.fk(q, "ft_frame"), T_base_flange * Eigen::Translation3d(0, 0, 0.0333)),
              1e-12);
  }
  // The shipped ready pose in numbers: bolt along +x, tip 928 mm ahead and 557 mm above
  // the base, 71.5 mm short of and 42.6 mm below the scene's hole entry at (1.0, 0, 0.6)
  // (out of the stereo pair's line of sight to the hole, robot.yaml).
  const Eigen::Isometry3d T_base_tip = kin.fk(configs[0], "bolt_tip");
  EXPECT_NEAR(T_base_tip.translation().x(), 0.9285, 1e-4);
  EXPECT_NEAR(T_base_tip.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(T_base_tip.translation().z(), 0.5574, 1e-4);
  EXPECT_LT((T_base_tip.linear().col(2) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
}

TEST(DefaultRobot, WorldPoseIncludesTheBoom) {
  const lm::RobotModel model = lm::loadRobot(kDefaultRobot);
  const lm::Kinematics kin(model);
  auto rng = linework::testing::rng(7);
  for (int i = 0; i < linework::testing::trials(50); ++i) {
    const Eigen::VectorXd qp = randomWithin(model, kin.platformJointNames(), rng);
    const Eigen::VectorXd qa = randomWithin(model, kin.armJointNames(), rng);
    // Vehicle parked at (-1.5, 0, -8.9); slew about z 1.2 m up, platform 1.5 m out,
    // lifted by qp[1].
    const Eigen::Isometry3d T_world_base = Eigen::Translation3d(-1.5, 0, -8.9 + 1.2) *
                                           Eigen::AngleAxisd(qp[0], Eigen::Vector3d::UnitZ()) *
                                           Eigen::Translation3d(1.5, 0, qp[1]);
    EXPECT_LT(poseError(kin.worldBase(qp), T_world_base), 1e-12);
    EXPECT_LT(poseError(kin.fkWorld(qp, qa, "tool"), T_world_base * irb2400_T_base_link6(qa) *
                                                         T_link6_flange() * T_flange_tool()),
              1e-12);
  }
  // Shipped state: the base is the world origin (the scene's convention), 8.9 m above
  // the ground.
  EXPECT_LT(
      poseError(kin.worldBase(kin.platformPositions(model.state)), Eigen::Isometry3d::Identity()),
      1e-12);
}

TEST(DefaultRobot, StereoPairIsFixedToTheBaseAndLooksAtTheWork) {
  const lm::RobotModel model = lm::loadRobot(kDefaultRobot);
  const lm::Kinematics kin(model);
  auto rng = linework::testing::rng(3);
  const Eigen::VectorXd q1 = randomWithin(model, kin.armJointNames(), rng);
  const Eigen::VectorXd q2 = randomWithin(model, kin.armJointNames(), rng);
  const Eigen::Isometry3d T_base_left = kin.fk(q1, "stereo_left");
  EXPECT_EQ(poseError(T_base_left, kin.fk(q2, "stereo_left")), 0.0);
  EXPECT_EQ(kin.jacobian(q1, "stereo_left").cwiseAbs().maxCoeff(), 0.0);
  // Mast top at (-0.2, 0.6, 1.4), bar yawed -26.6 and pitched 30.8 deg, left camera 0.15 m
  // to the bar's left, optical axes x right, y down, z along the bar.
  const Eigen::Isometry3d T_base_bar = Eigen::Translation3d(-0.2, 0.6, 1.4) *
                                       Eigen::AngleAxisd(-26.6 * kDeg, Eigen::Vector3d::UnitZ()) *
                                       Eigen::AngleAxisd(30.8 * kDeg, Eigen::Vector3d::UnitY());
  Eigen::Matrix3d R_bar_left;
  R_bar_left << 0, 0, 1, -1, 0, 0, 0, -1,
      0;  // columns: x_cam = -y_bar, y_cam = -z_bar, z_cam = x_bar
  EXPECT_LT(poseError(T_base_left, T_base_bar * pose({0, 0.15, 0}, R_bar_left)), 1e-12);
  // The bar aims at the scene's hole (1.0, 0, 0.6): seen from the middle of the
  // pair (0.15 m to the left camera's right) it lies within 0.5 deg of the optical
  // axis (yaw and pitch are rounded to 0.1 deg).
  const Eigen::Vector3d p_left = lm::inverse(T_base_left) * Eigen::Vector3d(1.0, 0, 0.6);
  const Eigen::Vector3d p_mid = p_left - Eigen::Vector3d(0.15, 0, 0);
  EXPECT_LT(std::atan2(p_mid.head<2>().norm(), p_mid.z()), 0.5 * kDeg) << p_left.transpose();
  // The bolt tip of the ready pose is in view too.
  const Eigen::Vector3d tip_left =
      lm::inverse(T_base_left) * kin.fk(kin.armPositions(model.state), "bolt_tip").translation();
  EXPECT_GT(tip_left.z(), 0.5);
  EXPECT_LT(std::abs(tip_left.x() / tip_left.z()), std::tan(30 * kDeg));
  EXPECT_LT(std::abs(tip_left.y() / tip_left.z()), std::tan(22.5 * kDeg));
}

// ---------------------------------------------------------------------------
// Jacobian against finite differences

TEST(Jacobian, MatchesCentralDifferencesOfFk) {
  const lm::RobotModel model = lm::loadRobot(kDefaultRobot);
  const lm::Kinematics kin(model);
  // Central differences with step h: truncation error h^2/6 |d3p/dq3| <= ~1e-12 m for
  // a 2 m arm, rounding error ~ eps * 2 m / h = 4e-10; 1e-8 leaves a 20x margin.
  const double h = 1e-6, tolerance = 1e-8;
  auto rng = linework::testing::rng();
  const int trials = linework::testing::trials(200);
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::VectorXd q = randomWithin(model, kin.armJointNames(), rng);
    for (const std::string frame : {"flange", "tool", "bolt_tip", "ft_frame", "link_3", "link_1"}) {
      const Eigen::Matrix<double, 6, Eigen::Dynamic> J = kin.jacobian(q, frame);
      ASSERT_EQ(J.cols(), 6);
      for (int i = 0; i < 6; ++i) {
        Eigen::VectorXd qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const Eigen::Isometry3d Tp = kin.fk(qp, frame), Tm = kin.fk(qm, frame);
        Eigen::Matrix<double, 6, 1> fd;
        fd.head<3>() = (Tp.translation() - Tm.translation()) / (2 * h);
        // R(q+h) R(q-h)^T = exp([w]x 2h): the angular velocity in the base frame.
        fd.tail<3>() = lm::toRotationVector(Tp.linear() * Tm.linear().transpose()) / (2 * h);
        EXPECT_LT((J.col(i) - fd).cwiseAbs().maxCoeff(), tolerance)
            << "seed " << linework::testing::seed() << " trial " << trial << " frame " << frame
            << " joint " << i << "\nJ col " << J.col(i).transpose() << "\nfd    " << fd.transpose();
      }
    }
  }
}

TEST(Jacobian, RevoluteColumnsAreAxisCrossLever) {
  // Column i = [a_i x (p_f - p_i); a_i] with the axis a_i and the point p_i of joint i
  // in the base frame, here read off fk of the joint's child link.
  const lm::RobotModel model = lm::loadRobot(kDefaultRobot);
  const lm::Kinematics kin(model);
  auto rng = linework::testing::rng(11);
  const Eigen::VectorXd q = randomWithin(model, kin.armJointNames(), rng);
  const Eigen::Isometry3d T_base_tip = kin.fk(q, "bolt_tip");
  const Eigen::Matrix<double, 6, Eigen::Dynamic> J = kin.jacobian(q, "bolt_tip");
  for (int i = 0; i < 6; ++i) {
    const lm::JointSpec* j = model.findJoint(kin.armJointNames()[i]);
    const Eigen::Isometry3d T_base_child = kin.fk(q, j->child_link);
    const Eigen::Vector3d a = T_base_child.linear() * j->axis;
    const Eigen::Vector3d p = T_base_child.translation();
    EXPECT_LT((J.col(i).head<3>() - a.cross(T_base_tip.translation() - p)).norm(), 1e-12);
    EXPECT_LT((J.col(i).tail<3>() - a).norm(), 1e-12);
  }
  // A frame on link_3 does not move with joints 4..6.
  EXPECT_EQ(kin.jacobian(q, "link_3").rightCols(3).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Kinematics, BadInputThrowsWithAMessage) {
  const lm::Kinematics kin(lm::loadRobot(kDefaultRobot));
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no exception)");
  };
  EXPECT_EQ(message([&] { kin.fk(Eigen::VectorXd::Zero(5), "tool"); }),
            "fk: q_arm has 5 entries; robot 'lw6_boom' has 6 (joint_1, joint_2, joint_3, joint_4, "
            "joint_5, joint_6)");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[2] = std::nan("");
  EXPECT_EQ(message([&] { kin.jacobian(q, "tool"); }),
            "jacobian: q_arm[2] (joint_3) is not finite");
  q[2] = INFINITY;
  EXPECT_EQ(message([&] { kin.fk(q, "tool"); }), "fk: q_arm[2] (joint_3) is not finite");
  EXPECT_EQ(message([&] { kin.worldBase(Eigen::VectorXd::Zero(3)); }),
            "worldBase: q_platform has 3 entries; robot 'lw6_boom' has 2 (boom_slew, boom_lift)");
  const std::string unknown = message([&] { kin.fk(Eigen::VectorXd::Zero(6), "tcp"); });
  EXPECT_EQ(unknown.rfind("fk: unknown frame 'tcp' (known: vehicle, turret, boom_platform, ", 0),
            0u)
      << unknown;
  // A copy answers like the original.
  const lm::Kinematics copy = kin;
  EXPECT_EQ(poseError(copy.fk(Eigen::VectorXd::Zero(6), "tool"),
                      kin.fk(Eigen::VectorXd::Zero(6), "tool")),
            0.0);
}

TEST(Kinematics, ConcurrentCallsAgreeWithSerialOnes) {
  // KDL caches joint poses in mutable members; Kinematics serialises its KDL calls.
  const lm::RobotModel model = lm::loadRobot(kDefaultRobot);
  const lm::Kinematics kin(model);
  auto rng = linework::testing::rng(5);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < 200; ++i) qs.push_back(randomWithin(model, kin.armJointNames(), rng));
  std::vector<Eigen::Isometry3d> serial;
  for (const auto& q : qs) serial.push_back(kin.fk(q, "bolt_tip"));
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 20; ++round) {
        for (size_t i = 0; i < qs.size(); ++i) {
          const size_t k = (i * 7 + static_cast<size_t>(t) * 13) % qs.size();
          if (poseError(kin.fk(qs[k], "bolt_tip"), serial[k]) != 0.0) ++mismatches[t];
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(mismatches, std::vector<int>(4, 0));
}

// ---------------------------------------------------------------------------
// Round trips

using RoundTrip = TempDir;

TEST_F(RoundTrip, WriteRobotThenLoadGivesAnEqualModel) {
  const lm::RobotModel original = lm::loadRobot(kDefaultRobot);
  const std::string out = path("copy/robot.yaml");
  fs::create_directories(dir_ / "copy");
  lm::writeRobot(out, original);
  const lm::RobotModel again = lm::loadRobot(out);
  EXPECT_EQ(lm::compareRobots(original, again), "");
  // Paths are written relative to the new file and still name the same files.
  EXPECT_EQ(again.stereo->calibration_path, original.stereo->calibration_path);
  // And the written file is itself a fixed point.
  lm::writeRobot(path("copy/robot2.yaml"), again);
  EXPECT_EQ(lm::compareRobots(again, lm::loadRobot(path("copy/robot2.yaml"))), "");
}

TEST_F(RoundTrip, WriteRobotBesideItsFilesWritesRelativePaths) {
  fs::copy(fs::path(kDefaultRobot).parent_path(), dir_ / "lw6_boom", fs::copy_options::recursive);
  const lm::RobotModel original = lm::loadRobot((dir_ / "lw6_boom" / "robot.yaml").string());
  const std::string out = (dir_ / "lw6_boom" / "rewritten.yaml").string();
  lm::writeRobot(out, original);
  const std::string text = read(out);
  EXPECT_NE(text.find("{type: mesh, file: meshes/bolt_m16x60.obj}"), std::string::npos) << text;
  EXPECT_NE(text.find("    calibration: stereo.yaml\n"), std::string::npos) << text;
  EXPECT_EQ(lm::compareRobots(original, lm::loadRobot(out)), "");
}

TEST_F(RoundTrip, WriteRobotOfAModelBuiltInCode) {
  lm::RobotModel m;
  m.name = "coded";
  m.arm.base_link = "b";
  lm::JointSpec j;
  j.name = "j";
  j.type = lm::JointType::prismatic;
  j.parent_link = "b";
  j.child_link = "c";
  j.T_parent_joint = lm::fromRpy({0.1, 0, 0.2}, {0.1, -0.2, 0.3});
  j.axis = Eigen::Vector3d(0, 0.6, 0.8);
  j.position_lower = -0.1;
  j.position_upper = 0.3;
  j.velocity_limit = 0.25;
  j.effort_limit = 150;
  m.arm.joints.push_back(j);
  m.links = {{"b", {}, {0.1, 0.2, 0.3, 1}, 2.5}, {"c", {}, {1, 1, 1, 0.5}, std::nullopt}};
  lm::LinkShape s;
  s.type = lm::ShapeType::cylinder;
  s.radius_m = 0.05;
  s.length_m = 0.3;
  s.T_link_shape = lm::fromRpy({0, 0, 0.15}, {kPi / 2, 0, 0});
  m.links[1].shapes.push_back(s);
  m.frames.push_back(
      {"end", "c", lm::fromQuaternion({0, 0, 0.3}, Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5))});
  m.state.positions["j"] = 0.125;
  const std::string out = path("coded.yaml");
  lm::writeRobot(out, m);
  const lm::RobotModel again = lm::loadRobot(out);
  EXPECT_EQ(lm::compareRobots(m, again), "") << read(out);
  EXPECT_NE(
      read(out).find("limits: {lower_m: -0.1, upper_m: 0.3, velocity_m_s: 0.25, effort_N: 150}"),
      std::string::npos)
      << read(out);
}

TEST_F(RoundTrip, SaveStateRewritesOnlyTheStateBlock) {
  fs::copy(fs::path(kDefaultRobot).parent_path(), dir_ / "lw6_boom", fs::copy_options::recursive);
  const std::string file = (dir_ / "lw6_boom" / "robot.yaml").string();
  const std::string before = read(file);
  const lm::RobotModel original = lm::loadRobot(file);

  lm::JointState update;
  update.positions["joint_2"] = 25 * kDeg;
  update.positions["joint_6"] = -123.456 * kDeg;
  update.positions["boom_lift"] = 7.25;
  lm::saveRobotState(file, update);

  const std::string after = read(file);
  const lm::RobotModel again = lm::loadRobot(file);
  lm::RobotModel expected = original;
  for (const auto& [name, q] : update.positions) expected.state.positions[name] = q;
  EXPECT_EQ(lm::compareRobots(expected, again), "");
  // Everything above `state:` is byte for byte the same, comments included.
  const auto cut = before.find("\nstate:\n");
  ASSERT_NE(cut, std::string::npos);
  EXPECT_EQ(after.substr(0, cut), before.substr(0, cut));
  EXPECT_NE(after.find("# As shipped: the platform lifted"), std::string::npos);
  EXPECT_NE(after.find("    joint_2: 25\n"), std::string::npos) << after.substr(cut);
  EXPECT_NE(after.find("    joint_6: -123.456\n"), std::string::npos) << after.substr(cut);
  EXPECT_NE(after.find("    boom_lift: 7.25\n"), std::string::npos) << after.substr(cut);
  // Saving the same state again changes nothing.
  lm::saveRobotState(file, update);
  EXPECT_EQ(read(file), after);
  EXPECT_FALSE(fs::exists(file + ".tmp"));
}

TEST_F(RoundTrip, SaveStateInTheMiddleOfAFileAndWithoutOne) {
  // A state block followed by a commented key: the comment stays with that key.
  const std::string middle = with(
      with(kTiny, "state:\n  revolute_deg: {j1: 10}\n  prismatic_m: {j3: 0.05}\n", ""), "links:\n",
      "state:\n  # old comment\n  revolute_deg: {j1: 10}\n\n# The links.\nlinks:\n");
  const std::string file = write("middle.yaml", middle);
  lm::JointState s;
  s.positions["j2"] = -30 * kDeg;
  lm::saveRobotState(file, s);
  const std::string after = read(file);
  EXPECT_NE(after.find("    j2: -30\n  prismatic_m:\n    j3: 0\n\n# The links.\nlinks:\n"),
            std::string::npos)
      << after;
  EXPECT_EQ(after.find("old comment"), std::string::npos) << after;
  const lm::RobotModel m = lm::loadRobot(file);
  EXPECT_NEAR(m.state.positions.at("j1"), 10 * kDeg, 1e-12);
  EXPECT_NEAR(m.state.positions.at("j2"), -30 * kDeg, 1e-12);
  EXPECT_NEAR(m.state.positions.at("j3"), 0.0, 1e-12);

  // No state block: one is appended, and absent joints are written at 0.
  const std::string none =
      write("none.yaml",
            with(kTiny, "state:\n  revolute_deg: {j1: 10}\n  prismatic_m: {j3: 0.05}\n", ""));
  s.positions = {{"j3", 0.125}};
  lm::saveRobotState(none, s);
  EXPECT_NE(read(none).find("state:\n"), std::string::npos);
  const lm::RobotModel n = lm::loadRobot(none);
  EXPECT_NEAR(n.state.positions.at("j1"), 0.0, 1e-15);
  EXPECT_NEAR(n.state.positions.at("j3"), 0.125, 1e-15);
}

TEST_F(RoundTrip, SaveStateRejectsBadPositionsAndLeavesTheFile) {
  const std::string file = write("tiny.yaml", kTiny);
  const auto message = [&](const std::string& name, double q) {
    lm::JointState s;
    s.positions[name] = q;
    try {
      lm::saveRobotState(file, s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no exception)");
  };
  const std::string w = "saveRobotState(" + file + "): ";
  EXPECT_EQ(message("j9", 0), w + "'j9' is not a joint of robot 'tiny'");
  EXPECT_EQ(message("j1", 95 * kDeg),
            w + "joint 'j1' at 95 deg is outside its limits [-90, 90] deg");
  EXPECT_EQ(message("j3", -0.01), w + "joint 'j3' at -0.01 m is outside its limits [0, 0.2] m");
  EXPECT_EQ(message("j2", std::nan("")),
            w + "joint 'j2' at nan deg is outside its limits [-120, 120] deg");
  EXPECT_EQ(read(file), kTiny);
}

// ---------------------------------------------------------------------------
// Validation: each error by its full text

using Validation = TempDir;

TEST_F(Validation, TheTinyFileLoads) {
  const lm::RobotModel m = lm::loadRobot(write("robot.yaml", kTiny));
  EXPECT_EQ(m.armJointNames(), (std::vector<std::string>{"j1", "j2", "j3"}));
  EXPECT_NEAR(m.state.positions.at("j1"), 10 * kDeg, 1e-15);
  EXPECT_EQ(m.state.positions.at("j2"), 0.0);  // absent: 0
  EXPECT_EQ(m.links[3].shapes.size(), 1u);
}

TEST_F(Validation, LimitsMustBeOrdered) {
  EXPECT_EQ(
      loadError(with(kTiny, "{lower_deg: -90, upper_deg: 90,", "{lower_deg: 90, upper_deg: -90,")),
      path("robot.yaml") +
          ":12:15: joint 'j1': lower limit 90 deg is not below upper limit -90 deg");
  EXPECT_EQ(
      loadError(with(kTiny, "{lower_m: 0, upper_m: 0.2,", "{lower_m: 0.2, upper_m: 0.2,")),
      path("robot.yaml") + ":26:15: joint 'j3': lower limit 0.2 m is not below upper limit 0.2 m");
}

TEST_F(Validation, VelocityLimitMustBePositive) {
  EXPECT_EQ(loadError(with(kTiny, "velocity_m_s: 0.1", "velocity_m_s: 0")),
            path("robot.yaml") + ":26:56: joint 'j3': velocity limit must be > 0, got 0 m/s");
}

TEST_F(Validation, AxesMustBeUnit) {
  EXPECT_EQ(loadError(with(kTiny, "      axis: [1, 0, 0]", "      axis: [1, 0, 0.01]")),
            path("robot.yaml") +
                ":25:13: joint 'j3': axis [1, 0, 0.01] has length 1.00004999875; it "
                "must be a unit vector (within 1e-6)");
  // Hand-typed unit axes (7 digits) pass and are normalised exactly.
  const lm::RobotModel m = lm::loadRobot(write(
      "ok.yaml", with(kTiny, "      axis: [1, 0, 0]", "      axis: [0, 0.7071068, 0.7071068]")));
  EXPECT_NEAR(m.arm.joints[2].axis.norm(), 1.0, 1e-15);
}

TEST_F(Validation, ReferencedFilesMustExist) {
  EXPECT_EQ(loadError(with(kTiny, "{type: box, size_m: [0.1, 0.1, 0.1]}",
                           "{type: mesh, file: meshes/nope.obj}")),
            path("robot.yaml") + ":33:28: link 'l3' shape 1 (mesh): mesh file '" +
                path("meshes/nope.obj") + "' does not exist");
  const std::string stereo =
      kTiny + "sensors:\n  stereo: {link: l1, frame: cam, calibration: ../stereo.yaml}\n";
  EXPECT_EQ(loadError(stereo, "sub/robot.yaml"), path("sub/robot.yaml") +
                                                     ":40:47: stereo: calibration file '" +
                                                     path("stereo.yaml") + "' does not exist");
  write("stereo.yaml", "%YAML:1.0\n");
  EXPECT_EQ(loadError(stereo, "sub/robot.yaml"), "");
}

TEST_F(Validation, NamesMustBeUniqueAndWellFormed) {
  EXPECT_EQ(loadError(with(kTiny, "    - name: j2\n", "    - name: j1\n")),
            path("robot.yaml") + ":13:13: duplicate joint name 'j1' (first at line 6)");
  EXPECT_EQ(loadError(with(kTiny, "  - name: l2\n", "  - name: l1\n")),
            path("robot.yaml") +
                ":30:11: duplicate name 'l1' (links, frames and sensor frames share "
                "names) (first at line 29)");
  EXPECT_EQ(loadError(with(kTiny, "{name: tip, link: l3,", "{name: l2, link: l3,")),
            path("robot.yaml") +
                ":35:12: duplicate name 'l2' (links, frames and sensor frames share "
                "names) (first at line 30)");
  EXPECT_EQ(loadError(with(kTiny, "    - name: j2\n", "    - name: j 2\n")),
            path("robot.yaml") +
                ":13:13: joint name 'j 2' is not valid: use letters, digits, '_', '-' "
                "and '.', starting with a letter or '_'");
}

TEST_F(Validation, JointsMustNameDeclaredLinks) {
  EXPECT_EQ(loadError(with(kTiny, "      parent: l1\n", "      parent: l9\n")),
            path("robot.yaml") + ":15:15: joint 'j2': parent link 'l9' is not declared in links");
  EXPECT_EQ(loadError(with(kTiny, "      child: l3\n", "      child: l4\n")),
            path("robot.yaml") + ":23:14: joint 'j3': child link 'l4' is not declared in links");
  EXPECT_EQ(loadError(with(kTiny, "{name: tip, link: l3,", "{name: tip, link: l7,")),
            path("robot.yaml") + ":35:23: frame 'tip': link 'l7' is not declared in links");
}

TEST_F(Validation, JointsMustMakeATreeFromTheBase) {
  EXPECT_EQ(loadError(with(kTiny, "  - name: base\n", "  - name: base\n  - name: spare\n")),
            path("robot.yaml") +
                ":29:11: link 'spare' is not connected to the root link 'base': no "
                "joint has it as its child");
  EXPECT_EQ(loadError(with(kTiny, "      parent: base\n", "      parent: l3\n")),
            path("robot.yaml") +
                ":29:11: link 'l1' is not connected to the root link 'base': its "
                "joints form a loop");
  EXPECT_EQ(loadError(with(kTiny, "      child: l3\n", "      child: l1\n")),
            path("robot.yaml") +
                ":23:14: joint 'j3': link 'l1' already has the parent joint 'j1' "
                "(line 6); a link has one parent");
  EXPECT_EQ(loadError(with(kTiny, "      child: l2\n", "      child: base\n")),
            path("robot.yaml") +
                ":16:14: joint 'j2': child 'base' is the root link, which has no parent");
}

TEST_F(Validation, ArmJointsFormOneChainInOrder) {
  // j3 hangs on l1 next to j2: not a serial chain.
  EXPECT_EQ(loadError(with(kTiny, "      parent: l2\n", "      parent: l1\n")),
            path("robot.yaml") +
                ":22:15: arm joint 'j3' does not continue the chain after 'j2': its "
                "parent 'l1' is not 'l2' or below it (list arm joints from the base "
                "outwards)");
}

TEST_F(Validation, ToolJointsAreFixedMountsOnTheArmEnd) {
  const std::string tool =
      with(kTiny, "links:\n",
           "tool:\n  joints:\n    - {name: t, type: revolute, parent: l3, child: g, "
           "axis: [0, 0, 1], limits: {lower_deg: -1, upper_deg: 1, velocity_deg_s: 1}}\n"
           "links:\n  - name: g\n");
  EXPECT_EQ(loadError(tool), path("robot.yaml") +
                                 ":29:23: tool joint 't' must be fixed; actuated "
                                 "joints belong in arm.joints");
  const std::string on_base =
      with(kTiny, "links:\n",
           "tool:\n  joints:\n    - {name: t, type: fixed, parent: l1, child: g}\n"
           "links:\n  - name: g\n");
  EXPECT_EQ(loadError(on_base), path("robot.yaml") +
                                    ":29:38: tool joint 't': parent 'l1' is not the "
                                    "arm's last link 'l3' or below it");
}

TEST_F(Validation, PlatformJointsLeadToTheArmBase) {
  const std::string text =
      with(kTiny, "arm:\n",
           "platform:\n  root_link: truck\n  joints:\n"
           "    - {name: mount, type: fixed, parent: truck, child: base}\n"
           "    - {name: crane, type: revolute, parent: truck, child: hook, axis: [0, 0, 1], "
           "limits: {lower_deg: -1, upper_deg: 1, velocity_deg_s: 1}}\n"
           "arm:\n");
  const std::string links = with(text, "links:\n", "links:\n  - name: truck\n  - name: hook\n");
  EXPECT_EQ(loadError(links), path("robot.yaml") +
                                  ":7:14: platform joint 'crane' is not on the chain "
                                  "from the root link 'truck' to the arm base 'base'");
}

TEST_F(Validation, StateNamesAndValues) {
  EXPECT_EQ(loadError(with(kTiny, "{j1: 10}", "{j9: 10}")),
            path("robot.yaml") + ":37:18: state: 'j9' is not a joint of this robot");
  EXPECT_EQ(loadError(with(kTiny, "{j1: 10}", "{j1: 100}")),
            path("robot.yaml") +
                ":37:22: state: joint 'j1' at 100 deg is outside its limits [-90, 90] deg");
  EXPECT_EQ(loadError(with(kTiny, "{j3: 0.05}", "{j1: 0.05}")),
            path("robot.yaml") +
                ":38:17: state: joint 'j1' is revolute; give its position under "
                "revolute_deg");
  EXPECT_EQ(loadError(with(kTiny, "{j1: 10}", "{j1: 10, j1: 20}")),
            path("robot.yaml") + ":37:26: state: joint 'j1' is given twice (first at line 37)");
  // A joint the state leaves out is at 0, which must be within its limits.
  EXPECT_EQ(loadError(with(with(kTiny, "{lower_m: 0,", "{lower_m: 0.1,"),
                           "  prismatic_m: {j3: 0.05}\n", "")),
            path("robot.yaml") +
                ":37:3: state: joint 'j3' is not given and its default 0 m is outside "
                "its limits [0.1, 0.2] m");
}

TEST_F(Validation, UnknownDuplicateAndMissingKeys) {
  EXPECT_EQ(loadError(with(kTiny, "size_m: [0.1", "sise_m: [0.1")),
            path("robot.yaml") +
                ":33:21: unknown key 'sise_m' in link 'l3' shape 1 (box) (expected one "
                "of: type, size_m, origin)");
  EXPECT_EQ(loadError(with(
                kTiny, "      axis: [0, 0, 1]\n      limits: {lower_deg: -90",
                "      axis: [0, 0, 1]\n      axis: [0, 0, 1]\n      limits: {lower_deg: -90")),
            path("robot.yaml") + ":12:7: duplicate key 'axis' in joint 'j1' (first at line 11)");
  EXPECT_EQ(loadError(with(kTiny, "limits: {lower_deg: -90,", "limits: {lower_m: -90,")),
            path("robot.yaml") +
                ":12:16: unknown key 'lower_m' in joint 'j1'.limits (revolute) (expected "
                "one of: lower_deg, upper_deg, velocity_deg_s, effort_Nm)");
  EXPECT_EQ(loadError(with(kTiny, "  base_link: base\n", "")),
            path("robot.yaml") + ":4:3: missing key 'base_link' in arm");
  EXPECT_EQ(loadError(with(kTiny, "version: 1", "version: 2")),
            path("robot.yaml") + ":1:10: unsupported version 2 (this build reads 1)");
  EXPECT_EQ(loadError(with(kTiny, "      type: prismatic", "      type: telescopic")),
            path("robot.yaml") +
                ":21:13: joint 'j3': type must be revolute, prismatic or fixed, got "
                "'telescopic'");
}

TEST_F(Validation, ShapesColoursAndMasses) {
  EXPECT_EQ(loadError(with(kTiny, "size_m: [0.1, 0.1, 0.1]", "size_m: [0.1, 0, 0.1]")),
            path("robot.yaml") +
                ":33:29: link 'l3' shape 1 (box): size_m must be > 0 along every axis, "
                "got [0.1, 0, 0.1]");
  EXPECT_EQ(
      loadError(with(kTiny, "  - name: l3\n", "  - name: l3\n    colour_rgba: [1, 0.5, 2, 1]\n")),
      path("robot.yaml") +
          ":32:18: link 'l3': colour_rgba entries must be in [0, 1], got [1, 0.5, 2, 1]");
  EXPECT_EQ(loadError(with(kTiny, "  - name: l3\n", "  - name: l3\n    mass_kg: -1\n")),
            path("robot.yaml") + ":32:14: link 'l3': mass_kg must be > 0, got -1");
}

TEST_F(Validation, ModelsBuiltInCodeAreCheckedToo) {
  lm::RobotModel m = lm::loadRobot(write("robot.yaml", kTiny));
  m.source_file.clear();
  m.arm.joints[1].position_upper = m.arm.joints[1].position_lower;
  try {
    lm::validate(m);
    FAIL() << "validate must throw";
  } catch (const lm::ParseError& e) {
    EXPECT_STREQ(e.what(),
                 "<input>: joint 'j2': lower limit -120 deg is not below upper limit -120 deg");
  }
  EXPECT_THROW(lm::writeRobot(path("bad.yaml"), m), lm::ParseError);
  EXPECT_FALSE(fs::exists(path("bad.yaml")));
}

// ---------------------------------------------------------------------------

TEST(Describe, SummarisesTheDefaultRobot) {
  const std::string text = lm::describe(lm::loadRobot(kDefaultRobot));
  for (const std::string expected :
       {"Robot 'lw6_boom': ", "Platform: root link 'vehicle'",
        "  boom_lift     prismatic turret -> boom_platform     axis [0, 0, 1]  limits [0, 10000] "
        "mm, 200 mm/s",
        "  joint_2       revolute  link_1 -> link_2            axis [0, 1, 0]  limits [-100, 110] "
        "deg, 150 deg/s",
        "holds bolt 'M16x60 hex bolt (ISO 4017), 45 deg chamfered tip': shank 16 mm, length 60 mm, "
        "chamfer 1.5 mm",
        "  stereo: left camera frame 'stereo_left' on stereo_bar", "calibration stereo.yaml",
        "  joint_5       -80 deg", "  boom_lift     7700 mm",
        "  T_world_tool xyz [863.5, 0, 557.4] mm, rpy [0, 90, 0] deg",
        "  T_world_base xyz [0, 0, 0] mm, rpy [0, 0, 0] deg"}) {
    EXPECT_NE(text.find(expected), std::string::npos) << "missing: " << expected << "\n" << text;
  }
}

}  // namespace
