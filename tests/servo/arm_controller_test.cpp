// The arm and vehicle controllers: limit checks refuse with the reason (text asserted),
// the periodic update streams a path to a models::Arm (a fake for the logic, the MuJoCo
// world for the physics), reports tracking errors, and writes the Robot DB state (round
// trip through saveRobotState on a temporary copy of the default robot file).
// Run from the source tree (models/ paths are relative to it).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <support/files.hpp>

#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/servo/arm_controller.hpp>
#include <linework/servo/vehicle_controller.hpp>
#include <linework/sim/world.hpp>

#include "support/default_models.hpp"

// Counts heap allocations (operator new and, outside sanitizer builds, malloc: Eigen
// allocates with malloc), to check that the periodic update does not allocate.
#if defined(__SANITIZE_ADDRESS__)
#define LW_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#define LW_COUNT_MALLOC 0
#endif
#endif
#ifndef LW_COUNT_MALLOC
#define LW_COUNT_MALLOC 1
#endif
namespace {
std::atomic<long> g_allocations{0};
}
#if LW_COUNT_MALLOC
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
#endif

namespace {

using namespace linework;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr double kDeg = M_PI / 180.0;
// The simulated arm's servo bandwidth (sim/src/mjcf_builder.hpp: 10 Hz, critically
// damped): omega = 2 pi 10 rad/s. A critically damped loop lags a ramp of speed v by
// 2 v / omega.
constexpr double kOmegaArm = 2.0 * M_PI * 10.0;

const char* kRobotFile = "models/robots/lw6_boom/robot.yaml";

const models::RobotModel& lw6() {
  static const models::RobotModel robot = models::loadRobot(kRobotFile);
  return robot;
}
const models::Environment& scene() { return linework::testing::poleCrossarm(); }

/// A minimum-jerk (quintic) joint path from q0 to q1 over duration T, sampled at dt; its
/// peak speed is 1.875 |q1 - q0| / T at T / 2.
servo::JointPath quintic(const Eigen::VectorXd& q0, const Eigen::VectorXd& q1, double T,
                         double dt) {
  servo::JointPath p;
  p.period_s = dt;
  const int n = int(std::ceil(T / dt - 1e-9)) + 1;
  p.positions.resize(q0.size(), n);
  for (int k = 0; k < n; ++k) {
    const double s = std::min(1.0, k * dt / T);
    const double b = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    p.positions.col(k) = q0 + b * (q1 - q0);
  }
  return p;
}

/// An ideal arm: the measured position is the last command (for the controller's logic).
class FakeArm final : public models::Arm {
 public:
  explicit FakeArm(std::vector<std::string> names, Eigen::VectorXd q)
      : names_(std::move(names)), q_(std::move(q)) {}
  int dof() const override { return int(names_.size()); }
  const std::vector<std::string>& jointNames() const override { return names_; }
  models::DeviceStatus read(models::ArmState& s) override {
    if (fail_read) return models::DeviceStatus::kFault;
    s.position = q_;
    s.velocity = Eigen::VectorXd::Zero(dof());
    s.effort = Eigen::VectorXd::Zero(dof());
    return models::DeviceStatus::kOk;
  }
  models::DeviceStatus commandPosition(const Eigen::VectorXd& q) override {
    ++commands;
    if (!stuck) q_ = q;
    return models::DeviceStatus::kOk;
  }
  std::string lastError() const override { return fail_read ? "encoder cable cut" : ""; }
  bool stuck = false;
  bool fail_read = false;
  int commands = 0;

 private:
  std::vector<std::string> names_;
  Eigen::VectorXd q_;
};

Eigen::VectorXd q0() { return models::Kinematics(lw6()).armPositions(lw6().state); }

FakeArm fakeArm() { return FakeArm(lw6().armJointNames(), q0()); }

// --- Options and construction ------------------------------------------------------------

TEST(ArmController, OptionsAndDeviceMismatchAreRefusedWithTheReason) {
  std::string why;
  servo::ArmControllerOptions o;
  EXPECT_TRUE(o.isValid(&why)) << why;
  o.joint.velocity_scale = 1.5;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_THAT(why, HasSubstr("velocity_scale must be in (0, 1]"));
  o = {};
  o.max_ik_step_rad = 0;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_THAT(why, HasSubstr("max_ik_step_rad"));

  FakeArm wrong({"a", "b", "c", "d", "e", "f"}, Eigen::VectorXd::Zero(6));
  try {
    servo::ArmController c(lw6(), wrong);
    FAIL() << "accepted a device with other joints";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("device joint 0 is 'a', the model's is 'joint_1'"));
  }
  FakeArm three({"a", "b", "c"}, Eigen::VectorXd::Zero(3));
  EXPECT_THROW(servo::ArmController(lw6(), three), std::invalid_argument);
}

// --- Limit checks (before moving) ----------------------------------------------------------

TEST(ArmController, JointLimitViolationIsRefusedNamingJointLimitAndValue) {
  FakeArm arm = fakeArm();
  servo::ArmController c(lw6(), arm);
  Eigen::VectorXd q1 = q0();
  q1[2] = 70 * kDeg;  // joint_3: 60 -> 70 deg, its upper limit is 65 deg
  const servo::JointPath p = quintic(q0(), q1, 2.0, 0.01);
  std::string why;
  EXPECT_FALSE(c.load(p, &why));
  EXPECT_THAT(why, HasSubstr("joint_3 would reach"));
  EXPECT_THAT(why, HasSubstr("beyond its upper limit 65.000 deg"));
  // The first sample beyond 65 deg is reported, so its value lies in (65, 65 + step].
  EXPECT_EQ(c.status(), servo::ControlStatus::kIdle);
  EXPECT_EQ(arm.commands, 0) << "a refused path must not move the arm";

  q1 = q0();
  q1[3] = -210 * kDeg;  // joint_4 lower limit -200 deg
  EXPECT_FALSE(c.load(quintic(q0(), q1, 4.0, 0.01), &why));
  EXPECT_THAT(why, HasSubstr("joint_4 would reach"));
  EXPECT_THAT(why, HasSubstr("beyond its lower limit -200.000 deg"));
}

TEST(ArmController, TooFastPathIsRefusedNamingJointAndVelocityLimit) {
  FakeArm arm = fakeArm();
  servo::ArmController c(lw6(), arm);
  Eigen::VectorXd q1 = q0();
  q1[0] = 90 * kDeg;  // joint_1: peak 1.875 * 90 / 0.5 = 337 deg/s > 150 deg/s
  std::string why;
  EXPECT_FALSE(c.load(quintic(q0(), q1, 0.5, 0.01), &why));
  EXPECT_THAT(why, HasSubstr("joint_1 would move at"));
  EXPECT_THAT(why, HasSubstr("above its velocity limit 150.00 deg/s"));
  // The same path at 2 s (84 deg/s peak) is fine, but not at 50 % of the limit (75 deg/s).
  EXPECT_TRUE(c.load(quintic(q0(), q1, 2.0, 0.01), &why)) << why;
  servo::ArmControllerOptions slow;
  slow.joint.velocity_scale = 0.5;
  servo::ArmController c2(lw6(), arm, slow);
  EXPECT_FALSE(c2.load(quintic(q0(), q1, 2.0, 0.01), &why));
  EXPECT_THAT(why, HasSubstr("above its velocity limit 75.00 deg/s (50% of the joint's)"));
}

TEST(ArmController, PathNotStartingAtThePresentPositionOrMalformedIsRefused) {
  FakeArm arm = fakeArm();
  servo::ArmController c(lw6(), arm);
  Eigen::VectorXd qa = q0();
  qa[1] += 5 * kDeg;
  std::string why;
  EXPECT_FALSE(c.load(quintic(qa, qa, 1.0, 0.01), &why));
  EXPECT_THAT(why, HasSubstr("the path starts 5.000 deg away from the present position of "
                             "joint_2 (20.000 deg measured, 25.000 deg at the start)"));
  servo::JointPath bad = quintic(q0(), q0(), 1.0, 0.01);
  bad.period_s = 0;
  EXPECT_FALSE(c.load(bad, &why));
  EXPECT_THAT(why, HasSubstr("period must be > 0"));
  bad = quintic(q0(), q0(), 1.0, 0.01);
  bad.positions(4, 7) = NAN;
  EXPECT_FALSE(c.load(bad, &why));
  EXPECT_THAT(why, HasSubstr("joint_5 has a non-finite target at t = 0.070 s"));
  bad.positions.resize(5, 3);
  EXPECT_FALSE(c.load(bad, &why));
  EXPECT_THAT(why, HasSubstr("the path has 5 joints, the group 6"));
}

TEST(ArmController, UnreachableCartesianPoseIsRefusedNamingThePose) {
  FakeArm arm = fakeArm();
  servo::ArmController c(lw6(), arm);
  servo::CartesianPath p;
  p.frame = "bolt_tip";
  p.period_s = 0.01;
  p.T_base_frame.push_back(c.kinematics().fk(q0(), "bolt_tip"));
  Eigen::Isometry3d far = p.T_base_frame.back();
  far.translation() = Eigen::Vector3d(3.0, 0.0, 0.6);  // 3 m away; the arm reaches ~1.7 m
  p.T_base_frame.push_back(far);
  std::string why;
  EXPECT_FALSE(c.loadCartesian(p, &why));
  EXPECT_THAT(why, HasSubstr("pose 1 (t = 0.010 s) of bolt_tip at (3000.0, 0.0, 600.0) mm is "
                             "out of reach"));
  EXPECT_EQ(arm.commands, 0);
  p.frame = "no_such_frame";
  EXPECT_FALSE(c.loadCartesian(p, &why));
  EXPECT_THAT(why, HasSubstr("unknown robot frame 'no_such_frame'"));
}

TEST(ArmController, IkBranchChangeAlongAPathIsRefusedAsADiscontinuity) {
  FakeArm arm = fakeArm();
  servo::ArmController c(lw6(), arm);
  const Eigen::Isometry3d T0 = c.kinematics().fk(q0(), "bolt_tip");
  servo::CartesianPath p;
  p.frame = "bolt_tip";
  p.period_s = 0.01;
  for (int k = 0; k < 10; ++k) {
    Eigen::Isometry3d T = T0;
    T.translation().x() += 1e-4 * k;
    p.T_base_frame.push_back(T);
  }
  // An IK that switches to the other wrist solution (q4 + pi, -q5, q6 + pi: the same
  // pose) from pose 5 on, as a solver that does not track the previous joints might.
  const servo::IkFunction exact = servo::makeDefaultIk(lw6(), "bolt_tip");
  int calls = 0;
  const servo::IkFunction flipping = [&](const Eigen::Isometry3d& T, const Eigen::VectorXd& seed,
                                         Eigen::VectorXd& q, std::string* why) {
    if (!exact(T, seed, q, why)) return false;
    if (calls++ == 5) {
      q[3] += M_PI;
      q[4] = -q[4];
      q[5] += M_PI;
    }
    return true;
  };
  servo::JointPath jp;
  const std::string why = c.solvePath(p, q0(), jp, flipping);
  EXPECT_THAT(why, HasSubstr("IK discontinuity at pose 5 (t = 0.050 s) of bolt_tip"));
  EXPECT_THAT(why, HasSubstr("joint_4 jumps 180.000 deg in one period"));
  // The default IK follows the previous joints: no jump, and the path is accepted.
  EXPECT_EQ(c.solvePath(p, q0(), jp), "");
  EXPECT_LT((jp.positions.col(0) - q0()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ArmController, PlannedJointMoveIsWithinTheLimitsAndEndsOnTheTarget) {
  FakeArm arm = fakeArm();
  servo::ArmController c(lw6(), arm);
  Eigen::VectorXd q1 = q0();
  q1 << 30 * kDeg, 0.0, 40 * kDeg, -20 * kDeg, -90 * kDeg, 90 * kDeg;
  servo::JointPath p;
  servo::JointMoveOptions o;  // half the velocity limits
  ASSERT_EQ(servo::planJointMove(c.joints(), q0(), q1, 0.01, o, p), "");
  EXPECT_EQ(p.positions.col(p.samples() - 1), q1);
  EXPECT_EQ(p.positions.col(0), q0());
  servo::ArmControllerOptions half;
  half.joint.velocity_scale = 0.5;
  EXPECT_EQ(servo::ArmController(lw6(), arm, half).checkPath(p), "")
      << "the sampled move keeps every joint within half its velocity limit";
  // joint_6 moves 90 deg at <= 225 deg/s: at least 0.4 s (plus the ramps).
  EXPECT_GT(p.duration_s(), 0.4);
  std::string why;
  ASSERT_TRUE(c.moveJoints(q1, 0.01, &why)) << why;
  EXPECT_EQ(c.run([] { return true; }), servo::ControlStatus::kDone);
  EXPECT_LT((c.measured().position - q1).cwiseAbs().maxCoeff(), 1e-12);

  q1[1] = 120 * kDeg;  // joint_2 upper limit 110 deg
  EXPECT_FALSE(c.moveJoints(q1, 0.01, &why));
  EXPECT_THAT(why, HasSubstr("joint_2 target 120.000 deg is beyond its upper limit 110.000 deg"));
  o.velocity_scale = 0;
  EXPECT_THAT(servo::planJointMove(c.joints(), q0(), q0(), 0.01, o, p),
              HasSubstr("velocity_scale must be in (0, 1]"));
  EXPECT_THROW(servo::sampleJointPath(servo::JerkLimitedTrajectory{}, 0.01), std::invalid_argument);
}

// --- The periodic update -------------------------------------------------------------------

TEST(ArmController, StreamsEverySampleThenSettlesOnAnIdealArm) {
  FakeArm arm = fakeArm();
  servo::ArmController c(lw6(), arm);
  Eigen::VectorXd q1 = q0();
  q1[0] = 10 * kDeg;
  const servo::JointPath p = quintic(q0(), q1, 1.0, 0.01);
  ASSERT_TRUE(c.load(p));
  EXPECT_EQ(c.update(), servo::ControlStatus::kRunning);
  EXPECT_EQ(c.status(), servo::ControlStatus::kRunning);
  const servo::ControlStatus s = c.run([] { return true; });
  EXPECT_EQ(s, servo::ControlStatus::kDone);
  const servo::TrackingReport r = c.tracking();
  // Sample k + 1 is commanded at period k and the ideal arm is there at period k + 1, when
  // it is compared with sample k + 1: no error at all, and every sample was commanded.
  EXPECT_EQ(r.max_error, 0.0);
  EXPECT_TRUE(r.settled);
  EXPECT_EQ(r.final_error, 0.0);
  // N samples: N - 1 streaming periods, then one period on the last sample.
  EXPECT_EQ(r.periods, p.samples());
  EXPECT_EQ(arm.commands, p.samples() - 1);
  EXPECT_THAT(r.report(c.jointNames()), HasSubstr("settled"));
  EXPECT_EQ(c.update(), servo::ControlStatus::kDone) << "a finished motion stays done";
}

TEST(ArmController, PeriodicUpdateDoesNotAllocate) {
  if (!LW_COUNT_MALLOC) GTEST_SKIP() << "malloc is the sanitizer's in this build";
  {  // The counter sees Eigen's allocations.
    const long a = g_allocations.load();
    Eigen::VectorXd v(100);
    v.setZero();
    ASSERT_GT(g_allocations.load(), a);
  }
  FakeArm arm = fakeArm();
  servo::ArmController c(lw6(), arm);
  Eigen::VectorXd q1 = q0();
  q1[4] = -60 * kDeg;
  ASSERT_TRUE(c.load(quintic(q0(), q1, 0.5, 0.01)));
  const long before = g_allocations.load();
  servo::ControlStatus s = servo::ControlStatus::kRunning;
  int periods = 0;
  while (s == servo::ControlStatus::kRunning || s == servo::ControlStatus::kSettling) {
    s = c.update();
    ++periods;
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << "over " << periods << " periods";
  EXPECT_EQ(s, servo::ControlStatus::kDone);
}

TEST(ArmController, TrackingErrorAbortsAndDeviceFaultIsReported) {
  FakeArm arm = fakeArm();
  servo::ArmControllerOptions o;
  o.joint.max_tracking_error = 0.01;
  servo::ArmController c(lw6(), arm, o);
  Eigen::VectorXd q1 = q0();
  q1[1] = 30 * kDeg;
  ASSERT_TRUE(c.load(quintic(q0(), q1, 1.0, 0.01)));
  arm.stuck = true;  // the arm stops following: the error grows past 0.01 rad
  EXPECT_EQ(c.run([] { return true; }), servo::ControlStatus::kTrackingError);
  EXPECT_GT(c.tracking().max_error, 0.01);
  EXPECT_LT(c.tracking().max_error, 0.01 + 0.015) << "aborted within a period of the limit";

  arm.stuck = false;
  ASSERT_TRUE(c.load(quintic(q0(), q0(), 0.2, 0.01)));
  arm.fail_read = true;
  EXPECT_EQ(c.update(), servo::ControlStatus::kDeviceFault);
  EXPECT_EQ(c.lastError(), "encoder cable cut");
  std::string why;
  EXPECT_FALSE(c.load(quintic(q0(), q0(), 0.2, 0.01), &why));
  EXPECT_THAT(why, HasSubstr("encoder cable cut"));
}

// --- In the simulation -----------------------------------------------------------------------

/// Steps of the world per control period.
int stepsPer(double period_s, double timestep_s = 0.001) {
  return int(std::lround(period_s / timestep_s));
}

TEST(ArmControllerSim, JointPathTracksWithinTheServoLagAndStoresTheRobotDbState) {
  sim::World w = sim::World::build(lw6(), scene());
  servo::ArmController c(lw6(), w.arm());
  Eigen::VectorXd q1 = q0();
  q1 << 8 * kDeg, 5 * kDeg, 55 * kDeg, 10 * kDeg, -70 * kDeg, 15 * kDeg;  // away from the crossarm
  const double T = 1.5, dt = 0.01;
  const servo::JointPath p = quintic(q0(), q1, T, dt);
  std::string why;
  ASSERT_TRUE(c.load(p, &why)) << why;
  const servo::ControlStatus s = c.run([&] {
    w.step(stepsPer(dt));
    return true;
  });
  ASSERT_EQ(s, servo::ControlStatus::kDone) << c.lastError();
  const servo::TrackingReport r = c.tracking();
  std::printf("[ figure   ] sim joint path: %s\n", r.report(c.jointNames()).c_str());
  // Lag bound: the servo lags a ramp of speed v by 2 v / omega; the fastest joint here
  // moves 15 deg at a peak of 1.875 * 15 deg / 1.5 s = 18.75 deg/s, so 2 v / omega =
  // 10.4 mrad; the factor 1.5 covers the coupling of the joints' inertias that the
  // diagonal servo gains ignore.
  const double v_peak = 1.875 * 15 * kDeg / T;
  EXPECT_LT(r.max_error, 1.5 * 2.0 * v_peak / kOmegaArm);
  EXPECT_TRUE(r.settled) << r.report();
  EXPECT_LE(r.final_error, c.options().settle_tolerance);

  // Leading the command by 3 periods (30 ms, about the servo's ramp lag 2 / omega = 32 ms)
  // cuts the tracking error of the same path (back from q1 to q0) at least in half.
  {
    servo::ArmControllerOptions lead;
    lead.joint.lead_periods = 3;
    servo::ArmController cl(lw6(), w.arm(), lead);
    ASSERT_TRUE(cl.load(quintic(q1, q0(), T, dt), &why)) << why;
    ASSERT_EQ(cl.run([&] {
      w.step(stepsPer(dt));
      return true;
    }),
              servo::ControlStatus::kDone);
    std::printf("[ figure   ] with a 3-period lead: %s\n",
                cl.tracking().report(cl.jointNames()).c_str());
    EXPECT_LT(cl.tracking().max_error, 0.5 * r.max_error);
    EXPECT_TRUE(cl.tracking().settled);
    ASSERT_TRUE(c.readNow());
  }

  // The simulated joints equal the controller's measured ones; the model FK of them is
  // the simulation's truth relative to the simulated base (the world equals the model;
  // the platform's own servo error moves the base by microns) to rounding.
  const Eigen::Isometry3d T_fk = c.measuredPose("bolt_tip");
  const Eigen::Isometry3d T_true =
      w.trueWorldPose("base_link").inverse() * w.trueWorldPose("bolt_tip");
  EXPECT_LT((T_fk.translation() - T_true.translation()).norm(), 1e-9);

  // Robot DB: store in memory, save to a copy of the file, load it back.
  models::RobotModel robot = lw6();
  c.storeState(robot);
  const fs::path dir = linework::testing::testTempDir();
  fs::copy(fs::path(kRobotFile).parent_path(), dir / "lw6_boom", fs::copy_options::recursive);
  const std::string file = (dir / "lw6_boom" / "robot.yaml").string();
  models::saveRobotState(file, robot.state);
  const models::RobotModel back = models::loadRobot(file);
  const Eigen::VectorXd q_back = models::Kinematics(back).armPositions(back.state);
  // The file holds degrees with enough digits for 1e-9 rad (robot.hpp: "to 1e-9 rad").
  EXPECT_LT((q_back - c.measured().position).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(back.state.positions.at("boom_lift"), lw6().state.positions.at("boom_lift"));
}

TEST(ArmControllerSim, CartesianLineOfTheBoltTipEndsOnItsLastPoseInTheTruth) {
  sim::World w = sim::World::build(lw6(), scene());
  servo::ArmController c(lw6(), w.arm());
  // The tip moves 30 mm along the bolt axis (+x, toward the hole) and 10 mm up with a
  // quintic time law over 1 s, rolling 20 deg about its axis.
  const Eigen::Isometry3d T0 = c.kinematics().fk(q0(), "bolt_tip");
  servo::CartesianPath p;
  p.frame = "bolt_tip";
  p.period_s = 0.01;
  for (int k = 0; k <= 100; ++k) {
    const double s = k / 100.0, b = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    Eigen::Isometry3d T = T0;
    T.translation() += b * Eigen::Vector3d(0.03, 0.0, 0.01);
    T.linear() = T0.linear() * Eigen::AngleAxisd(b * 20 * kDeg, Eigen::Vector3d::UnitZ());
    p.T_base_frame.push_back(T);
  }
  std::string why;
  ASSERT_TRUE(c.loadCartesian(p, &why)) << why;
  ASSERT_EQ(c.run([&] {
    w.step(stepsPer(p.period_s));
    return true;
  }),
            servo::ControlStatus::kDone);
  const servo::TrackingReport r = c.tracking();
  std::printf("[ figure   ] sim Cartesian line: %s\n", r.report(c.jointNames()).c_str());
  EXPECT_TRUE(r.settled);
  // Settled joints within 2e-6 rad each: at most 6 * 2e-6 rad * 1.7 m = 20 um, 7e-4 deg.
  EXPECT_LT(r.final_position_error_m, 20e-6);
  EXPECT_LT(r.final_rotation_error_rad, 12e-6);
  // Truth (relative to the simulated base): the same bound.
  const Eigen::Isometry3d T_true =
      w.trueWorldPose("base_link").inverse() * w.trueWorldPose("bolt_tip");
  EXPECT_LT((T_true.translation() - p.T_base_frame.back().translation()).norm(), 20e-6);
  EXPECT_LT(models::rotationDistance(T_true.rotation(), p.T_base_frame.back().rotation()), 12e-6);
}

// --- Vehicle controller -----------------------------------------------------------------------

TEST(VehicleControllerSim, MovesThePlatformAndTheArmBaseFollows) {
  sim::World w = sim::World::build(lw6(), scene());
  servo::VehicleController v(lw6(), w.platform());
  Eigen::VectorXd target(2);
  target << 3 * kDeg, 7.75;  // slew 3 deg, lift 5 cm
  const double dt = 0.01;
  std::string why;
  ASSERT_TRUE(v.moveTo(target, dt, &why)) << why;
  const servo::ControlStatus s = v.run([&] {
    w.step(stepsPer(dt));
    return true;
  });
  ASSERT_EQ(s, servo::ControlStatus::kDone) << v.lastError();
  EXPECT_TRUE(v.tracking().settled) << v.tracking().report();
  std::printf("[ figure   ] sim platform move: %s\n", v.tracking().report(v.jointNames()).c_str());
  // The arm base is where the model puts it for the measured platform joints (settled
  // within settle_tolerance 2e-6 rad / m: 2e-6 * 1.5 m lever + 2e-6 m = 5 um).
  const Eigen::Isometry3d T_world_base = v.measuredWorldBase();
  EXPECT_LT((T_world_base.translation() - w.trueWorldPose("base_link").translation()).norm(), 5e-6);
  models::RobotModel robot = lw6();
  v.storeState(robot);
  EXPECT_NEAR(robot.state.positions.at("boom_lift"), 7.75, 2e-6);
  EXPECT_NEAR(robot.state.positions.at("boom_slew"), 3 * kDeg, 2e-6);

  // Limits: lift 10 m is the top; 10.5 m is refused naming the joint and its limit.
  target << 0.0, 10.5;
  EXPECT_FALSE(v.moveTo(target, dt, &why));
  EXPECT_THAT(why, HasSubstr("boom_lift"));
  EXPECT_THAT(why, HasSubstr("upper limit 10.0000 m"));
}

}  // namespace
