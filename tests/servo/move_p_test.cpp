// MoveP in simulation: the bolt tip reaches a target given in the frame of an Environment
// DB feature (Hole_RoadSide_CrossArm), judged against the simulation's ground truth; and
// the refusals (out of reach, joint limit, joint velocity, bad request) with their text.
// Run from the source tree (models/ paths are relative to it). LINEWORK_TRIALS sets the
// number of seeded random targets, LINEWORK_SEED the seed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <support/property.hpp>

#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/servo/move_p.hpp>
#include <linework/servo/vehicle_controller.hpp>
#include <linework/sim/world.hpp>

#include "support/default_models.hpp"

namespace {

using namespace linework;
using ::testing::HasSubstr;
namespace lt = linework::testing;

constexpr double kDeg = M_PI / 180.0;
const char* kHole = "Hole_RoadSide_CrossArm";

using linework::testing::lw6;
const models::Environment& scene() { return linework::testing::poleCrossarm(); }

struct Rig {
  sim::World world = sim::World::build(lw6(), scene());
  servo::ArmController controller{lw6(), world.arm()};
  servo::MoveP move_p{lw6(), scene()};
  std::function<bool()> wait(double period_s) {
    const int n = int(std::lround(period_s / 0.001));
    return [this, n] {
      world.step(n);
      return true;
    };
  }
};

servo::MovePRequest approach(double standoff_m = 0.02, double roll = 0.0) {
  servo::MovePRequest r;
  r.instruction_frame = kHole;
  r.T_frame_target = servo::approachPose(standoff_m, roll);
  r.robot_frame = "bolt_tip";
  r.motion = {5.0, 10.0, 100.0};  // the paper's example: 5 cm/s, 10 deg/s, 100 ms
  return r;
}

/// Error of the simulated (true) pose of the bolt tip against the target, both from the
/// simulation: T_world_hole(true) * T_hole_target.
void trueError(const sim::World& w, const servo::MovePRequest& r, double& dp_m, double& dr_rad) {
  const Eigen::Isometry3d T_target = w.trueWorldPose(r.instruction_frame) * r.T_frame_target;
  const Eigen::Isometry3d T_tip = w.trueWorldPose(r.robot_frame);
  dp_m = (T_tip.translation() - T_target.translation()).norm();
  dr_rad = models::rotationDistance(T_tip.rotation(), T_target.rotation());
}

// Acceptance (issue 6): within 0.5 mm and 0.1 deg of the target when the simulated robot
// equals its model. What the chain leaves: the controller settles every joint within
// settle_tolerance = 2e-6 rad, i.e. at most 6 * 2e-6 rad * 1.7 m (the arm's reach) = 20 um
// and 6 * 2e-6 rad = 0.0007 deg; the platform servo's sag moves the base by a few um. The
// acceptance bounds are far above that, so the test asserts them as they are.
constexpr double kAcceptPosition_m = 0.5e-3;
constexpr double kAcceptRotation_rad = 0.1 * kDeg;

TEST(MovePSim, BoltTipEndsTwoCentimetresBeforeTheHoleOnItsAxis) {
  Rig rig;
  const servo::MovePRequest r = approach();
  const servo::MovePSummary s = rig.move_p.run(r, rig.controller, rig.wait(r.control_period_s));
  std::printf("[ figure   ] %s\n", s.report().c_str());
  ASSERT_EQ(s.status, servo::MovePStatus::kDone) << s.report();
  double dp, dr;
  trueError(rig.world, r, dp, dr);
  std::printf("[ figure   ] true error %.4f mm %.5f deg\n", dp * 1e3, dr / kDeg);
  EXPECT_LT(dp, kAcceptPosition_m);
  EXPECT_LT(dr, kAcceptRotation_rad);
  // The same in the words of the issue: the tip on the hole axis, 2 cm before the entry,
  // the bolt axis along the hole axis.
  const Eigen::Isometry3d T_hole_tip =
      rig.world.trueWorldPose(kHole).inverse() * rig.world.trueWorldPose("bolt_tip");
  EXPECT_LT(T_hole_tip.translation().head<2>().norm(), kAcceptPosition_m);
  EXPECT_NEAR(T_hole_tip.translation().z(), -0.02, kAcceptPosition_m);
  EXPECT_LT(std::acos(std::min(1.0, T_hole_tip.linear().col(2).z())), kAcceptRotation_rad);
  // The paper's average speed: 48 mm at 5 cm/s is 0.96 s (limitsFromPaper).
  EXPECT_NEAR(s.planned_duration_s, s.path_length_m / 0.05, 1e-6);
  // The controller's own (model FK) report agrees with the truth.
  EXPECT_LT(s.tracking.final_position_error_m, kAcceptPosition_m);
}

TEST(MovePSim, SeededTargetsAroundTheHoleAreReachedWithinTolerance) {
  Rig rig;
  auto rng = lt::rng();
  const int n = lt::trials(3);
  for (int t = 0; t < n; ++t) {
    // A standoff of 2..6 cm, the axis shifted up to 1.5 cm sideways and tilted up to
    // 5 deg, any roll within +-45 deg: the approach poses a Find error would give.
    servo::MovePRequest r =
        approach(lt::uniform(rng, 0.02, 0.06), lt::uniform(rng, -45, 45) * kDeg);
    const Eigen::Vector3d shift(lt::uniform(rng, -0.015, 0.015), lt::uniform(rng, -0.015, 0.015),
                                0.0);
    const Eigen::Vector3d tilt(lt::uniform(rng, -5, 5) * kDeg, lt::uniform(rng, -5, 5) * kDeg, 0.0);
    r.T_frame_target = models::fromRotationVector(shift, tilt) * r.T_frame_target;
    r.motion.velocity_cmps = lt::uniform(rng, 2.0, 10.0);
    const servo::MovePSummary s = rig.move_p.run(r, rig.controller, rig.wait(r.control_period_s));
    ASSERT_EQ(s.status, servo::MovePStatus::kDone) << s.report() << lt::replay();
    double dp, dr;
    trueError(rig.world, r, dp, dr);
    EXPECT_LT(dp, kAcceptPosition_m) << "trial " << t << lt::replay();
    EXPECT_LT(dr, kAcceptRotation_rad) << "trial " << t << lt::replay();
  }
}

TEST(MovePSim, AfterAPlatformMoveTheTargetIsResolvedAtTheMeasuredPlatformJoints) {
  Rig rig;
  // Lift the boom 4 cm and slew it 0.5 deg: the arm base moves, the hole does not.
  servo::VehicleController vehicle(lw6(), rig.world.platform());
  std::string why;
  ASSERT_TRUE(vehicle.moveTo(Eigen::Vector2d(0.5 * kDeg, 7.74), 0.01, &why)) << why;
  // Step the arm's servos too (they hold the arm's joints while the platform moves).
  ASSERT_EQ(vehicle.run(rig.wait(0.01)), servo::ControlStatus::kDone);
  servo::MovePRequest r = approach();
  r.q_platform = vehicle.measured().position;
  const servo::MovePSummary s = rig.move_p.run(r, rig.controller, rig.wait(r.control_period_s));
  ASSERT_EQ(s.status, servo::MovePStatus::kDone) << s.report();
  double dp, dr;
  trueError(rig.world, r, dp, dr);
  std::printf("[ figure   ] after the platform move: true error %.4f mm %.5f deg\n", dp * 1e3,
              dr / kDeg);
  EXPECT_LT(dp, kAcceptPosition_m);
  EXPECT_LT(dr, kAcceptRotation_rad);
}

// --- Refusals -----------------------------------------------------------------------------

TEST(MoveP, UnreachableTargetIsRefusedNamingTheTarget) {
  Rig rig;
  servo::MovePRequest r = approach();
  r.T_frame_target.translation() = Eigen::Vector3d(0, 0, -3.0);  // 3 m before the hole
  const servo::MovePSummary s = rig.move_p.run(r, rig.controller, rig.wait(0.01));
  std::printf("[ message  ] %s\n", s.message.c_str());
  EXPECT_EQ(s.status, servo::MovePStatus::kRefused);
  EXPECT_THAT(s.message, HasSubstr("MoveP refused: target of bolt_tip in "
                                   "Hole_RoadSide_CrossArm (in the arm base: (-2000.0, 0.0, "
                                   "600.0) mm, rpy (0.00, 90.00, -0.00) deg)"));
  EXPECT_THAT(s.message, HasSubstr("is out of reach: outside the arm's workspace"));
  EXPECT_EQ(s.tracking.periods, 0) << "nothing moved";
}

TEST(MoveP, PathThroughAJointLimitIsRefusedNamingTheJointItsLimitAndTheValue) {
  Rig rig;
  // Pull the tip 25 cm back toward the arm: the folded elbow (joint_3 at 60 of 65 deg)
  // must fold further, past its limit.
  servo::MovePRequest r = approach(0.30);
  const servo::MovePSummary s = rig.move_p.run(r, rig.controller, rig.wait(0.01));
  std::printf("[ message  ] %s\n", s.message.c_str());
  EXPECT_EQ(s.status, servo::MovePStatus::kRefused);
  EXPECT_THAT(s.message, HasSubstr("joint_3 would reach 65.0"));
  EXPECT_THAT(s.message, HasSubstr("beyond its upper limit 65.000 deg at t ="));
  EXPECT_EQ(s.tracking.periods, 0);
}

TEST(MoveP, TooFastIsRefusedNamingTheJointAndItsVelocityLimit) {
  Rig rig;
  servo::MovePRequest r = approach();
  r.T_frame_target = servo::approachPose(0.02, 170 * kDeg);  // roll the bolt 170 deg
  // 1000 deg/s on average (and 100 cm/s, so that the 48 mm do not set the time): joint_6
  // would need 4/3 * 1000 deg/s at the peak, its limit is 450 deg/s.
  r.motion.velocity_cmps = 100.0;
  r.motion.angular_velocity_degps = 1000.0;
  const servo::MovePSummary s = rig.move_p.run(r, rig.controller, rig.wait(0.01));
  std::printf("[ message  ] %s\n", s.message.c_str());
  EXPECT_EQ(s.status, servo::MovePStatus::kRefused);
  EXPECT_THAT(s.message, HasSubstr("joint_6 would move at"));
  EXPECT_THAT(s.message, HasSubstr("above its velocity limit 450.00 deg/s"));
}

TEST(MoveP, BadRequestsAreRefusedWithTheReason) {
  Rig rig;
  servo::MovePRequest r = approach();
  r.instruction_frame = "Hole_Nowhere";
  servo::MovePPlan p = rig.move_p.plan(r, rig.controller);
  EXPECT_FALSE(p.ok());
  EXPECT_THAT(p.message, HasSubstr("unknown instruction frame 'Hole_Nowhere'"));
  r = approach();
  r.robot_frame = "no_frame";
  EXPECT_THAT(rig.move_p.plan(r, rig.controller).message,
              HasSubstr("unknown robot frame 'no_frame'"));
  r = approach();
  r.motion.velocity_cmps = -1;
  EXPECT_THAT(rig.move_p.plan(r, rig.controller).message, HasSubstr("motion parameters"));
  r = approach();
  r.q_platform = Eigen::VectorXd::Zero(3);
  EXPECT_THAT(rig.move_p.plan(r, rig.controller).message,
              HasSubstr("3 platform joint positions for 2 platform joints"));
}

// free_roll (move_p.hpp, "A free roll"): the bolt is axisymmetric, so a target refused at
// its requested roll because a joint would pass its limit is planned at another roll. Set
// up: joint_6 turned to 385 of its 400 deg (roll 0 of approachPose is joint_6 0 or 360
// deg here); a target rolled +60 deg needs joint_6 at 420 deg (the roll about the tool
// axis is joint_6 alone: the bolt axis is the flange axis). With free_roll the planner takes a roll
// that keeps every joint inside its limits over the whole path, and the bolt still ends on the hole
// axis (the acceptance bounds).
TEST(MovePSim, AFreeRollMakesATargetBeyondAJointLimitReachable) {
  Rig rig;
  ASSERT_TRUE(rig.controller.readNow());
  Eigen::VectorXd q = rig.controller.measured().position;
  q[5] = 385 * kDeg;
  std::string why;
  servo::JointMoveOptions slow;  // 45 deg/s: the simulated joint servo tracks it
  slow.velocity_scale = 0.1;
  ASSERT_TRUE(rig.controller.moveJoints(q, 0.01, &why, slow)) << why;
  ASSERT_EQ(rig.controller.run(rig.wait(0.01)), servo::ControlStatus::kDone)
      << rig.controller.lastError();

  servo::MovePRequest r = approach(0.02, 60 * kDeg);
  const servo::MovePPlan fixed = rig.move_p.plan(r, rig.controller);
  std::printf("[ message  ] %s\n", fixed.message.c_str());
  ASSERT_FALSE(fixed.ok());
  // The IK keeps joint_6 inside its limit by flipping the wrist on the way: refused.
  EXPECT_THAT(fixed.message, ::testing::StartsWith("MoveP refused: target of bolt_tip in "
                                                   "Hole_RoadSide_CrossArm"));

  r.free_roll.enabled = true;
  const servo::MovePPlan p = rig.move_p.plan(r, rig.controller);
  ASSERT_TRUE(p.ok()) << p.message;
  std::printf("[ figure   ] roll %.1f deg, margin %.4f (%s)\n", p.roll_rad / kDeg, p.joint_margin,
              p.margin_joint.c_str());
  // 15 deg steps: -15 deg would end joint_6 at 405 deg; -30 deg ends it at 390 deg, margin
  // 10 / 800 = 0.0125; -45 deg and beyond have more (the start's 385 deg caps it at
  // 15 / 800 = 0.019), but -30 deg is within the 0.01 tolerance of that and nearer.
  EXPECT_NEAR(p.roll_rad, -30 * kDeg, 1e-9);
  EXPECT_EQ(p.margin_joint, "joint_6");
  EXPECT_NEAR(p.joint_margin, 10.0 / 800.0, 1e-6);
  // Every joint inside its limits on every sample, and the reported margin is the path's.
  const auto& joints = rig.controller.joints();
  double margin = INFINITY;
  for (int i = 0; i < rig.controller.dof(); ++i)
    for (int k = 0; k < p.joint_path.samples(); ++k) {
      const double qi = p.joint_path.positions(i, k);
      EXPECT_GE(qi, joints[i].position_lower) << joints[i].name << " sample " << k;
      EXPECT_LE(qi, joints[i].position_upper) << joints[i].name << " sample " << k;
      margin =
          std::min(margin, std::min(qi - joints[i].position_lower, joints[i].position_upper - qi) /
                               (joints[i].position_upper - joints[i].position_lower));
    }
  EXPECT_NEAR(p.joint_margin, margin, 1e-12);
  EXPECT_GT(p.joint_margin, 0.0);
  const servo::MovePSummary s = rig.move_p.execute(p, rig.controller, rig.wait(r.control_period_s));
  ASSERT_EQ(s.status, servo::MovePStatus::kDone) << s.report();
  // On the hole axis, 2 cm before the entry, at the requested roll plus the chosen one.
  servo::MovePRequest taken = r;
  taken.T_frame_target = servo::approachPose(0.02, 60 * kDeg + p.roll_rad);
  double dp, dr;
  trueError(rig.world, taken, dp, dr);
  EXPECT_LT(dp, kAcceptPosition_m);
  EXPECT_LT(dr, kAcceptRotation_rad);
}

// A target that needs no other roll keeps the requested one (rolls within the margin
// tolerance of the best are equivalent; the nearest the requested is taken).
TEST(MovePSim, AFreeRollKeepsTheRequestedRollWhenItIsAsGood) {
  Rig rig;
  servo::MovePRequest r = approach();
  r.free_roll.enabled = true;
  const servo::MovePPlan p = rig.move_p.plan(r, rig.controller);
  ASSERT_TRUE(p.ok()) << p.message;
  EXPECT_EQ(p.roll_rad, 0.0);
  // The ready pose's joint_3 (60 of 65 deg, range 125 deg) sets the margin: 5 / 125.
  EXPECT_EQ(p.margin_joint, "joint_3");
  EXPECT_NEAR(p.joint_margin, 5.0 / 125.0, 1e-9);
}

// When no roll helps (the folded elbow's joint_3 limit, as in the test above) the refusal
// says so and gives the requested roll's reason; a bad free_roll is refused with its field.
TEST(MoveP, AFreeRollThatCannotHelpIsRefusedWithTheRequestedRollsReason) {
  Rig rig;
  servo::MovePRequest r = approach(0.30);
  r.free_roll.enabled = true;
  const servo::MovePSummary s = rig.move_p.run(r, rig.controller, rig.wait(0.01));
  std::printf("[ message  ] %s\n", s.message.c_str());
  EXPECT_EQ(s.status, servo::MovePStatus::kRefused);
  EXPECT_THAT(s.message,
              ::testing::StartsWith("MoveP refused: no roll about the target's z axis is "
                                    "reachable (24 rolls, 15 deg apart); at the requested roll: "
                                    "target of bolt_tip in Hole_RoadSide_CrossArm"));
  EXPECT_THAT(s.message, HasSubstr("joint_3 would reach 65.0"));
  EXPECT_EQ(s.tracking.periods, 0) << "nothing moved";
  r = approach();
  r.free_roll.enabled = true;
  r.free_roll.samples = 0;
  EXPECT_EQ(rig.move_p.plan(r, rig.controller).message,
            "MoveP refused: free_roll.samples must be >= 1, got 0");
  r.free_roll.samples = 24;
  r.free_roll.margin_tolerance = -1;
  EXPECT_EQ(rig.move_p.plan(r, rig.controller).message,
            "MoveP refused: free_roll.margin_tolerance must be finite and >= 0");
  // A refusal no roll can change (the request itself) is given as it is.
  r = approach();
  r.free_roll.enabled = true;
  r.robot_frame = "no_frame";
  EXPECT_EQ(rig.move_p.plan(r, rig.controller).message,
            "MoveP refused: unknown robot frame 'no_frame'");
}

TEST(MoveP, TargetResolvesThroughTheEnvironmentAndThePlatform) {
  const servo::MoveP m(lw6(), scene());
  servo::MovePRequest r = approach();
  // Default DBs: the arm base is the world origin, the hole entry at (1.0, 0, 0.6) with its
  // axis +x, so the target is (0.98, 0, 0.6) with the tip's z along +x.
  Eigen::Isometry3d T = m.resolveTarget(r);
  EXPECT_LT((T.translation() - Eigen::Vector3d(0.98, 0, 0.6)).norm(), 1e-12);
  EXPECT_LT((T.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  // Lift the platform 10 cm: the same world target is 10 cm lower in the arm base.
  r.q_platform = Eigen::Vector2d(0.0, 7.8);
  T = m.resolveTarget(r);
  EXPECT_LT((T.translation() - Eigen::Vector3d(0.98, 0, 0.5)).norm(), 1e-12);
}

}  // namespace
