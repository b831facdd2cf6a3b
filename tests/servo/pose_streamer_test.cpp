// PoseStreamer: online Cartesian commands of the bolt tip on the simulated lw6 arm.
// Properties (LINEWORK_TRIALS random targets, LINEWORK_SEED): every period's step
// respects the speed limits, the commanded joints reproduce the commanded pose through
// the model FK, the commanded pose reaches the target, and the simulated arm follows it.
// Refusals (not started, non-finite, unreachable, joint position and speed limits) are
// asserted with their text and leave the command unchanged.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <support/property.hpp>

#include <linework/models/pose.hpp>
#include <linework/servo/pose_streamer.hpp>
#include <linework/sim/world.hpp>

#include "support/default_models.hpp"

namespace {

using namespace linework;
using ::testing::HasSubstr;
using ::testing::StartsWith;
namespace lt = linework::testing;
using lt::lw6;

constexpr double kDeg = M_PI / 180.0;

struct Rig {
  sim::World world = sim::World::build(lw6(), lt::poleCrossarm());
  servo::PoseStreamer streamer;
  explicit Rig(const servo::PoseStreamerOptions& o = {})
      : streamer(lw6(), world.arm(), "bolt_tip", o) {}
  void period() { world.step(int(std::lround(streamer.options().period_s / 0.001))); }
};

TEST(PoseStreamer, StepsRespectTheSpeedLimitsAndReachTheTarget) {
  auto rng = lt::rng();
  const int n = lt::trials(4);
  for (int trial = 0; trial < n; ++trial) {
    Rig rig;
    ASSERT_EQ(rig.streamer.start(), servo::StreamStatus::kOk);
    const Eigen::Isometry3d T0 = rig.streamer.commandedPose();
    // A target within 3 cm and 3 deg of the start (the size of a MoveVF correction).
    Eigen::Isometry3d T_goal = T0;
    const Eigen::Vector3d dp(lt::uniform(rng, -0.03, 0.03), lt::uniform(rng, -0.03, 0.03),
                             lt::uniform(rng, -0.03, 0.03));
    const Eigen::Vector3d axis = Eigen::Vector3d::Random().normalized();
    T_goal.translation() += dp;
    T_goal.linear() =
        (Eigen::AngleAxisd(lt::uniform(rng, 0, 3) * kDeg, axis) * T0.linear()).matrix();
    const auto& o = rig.streamer.options();
    Eigen::Isometry3d T_prev = T0;
    int periods = 0;
    for (; periods < 2000; ++periods) {
      const servo::StreamStatus s = rig.streamer.commandPose(T_goal);
      ASSERT_TRUE(servo::commanded(s)) << servo::toString(s) << ": " << rig.streamer.lastError();
      const Eigen::Isometry3d& T = rig.streamer.commandedPose();
      // Limits: the step of one period, with 1e-12 of rounding.
      EXPECT_LE((T.translation() - T_prev.translation()).norm(),
                o.max_linear_mps * o.period_s + 1e-12);
      EXPECT_LE(models::rotationDistance(T.linear(), T_prev.linear()),
                o.max_angular_radps * o.period_s + 1e-12);
      // The joints commanded are an exact IK of the commanded pose (closed form: 1e-9).
      const Eigen::Isometry3d T_fk =
          rig.streamer.kinematics().fk(rig.streamer.commandedJoints(), "bolt_tip");
      EXPECT_LT((T_fk.translation() - T.translation()).norm(), 1e-6);
      T_prev = T;
      rig.period();
      if (s == servo::StreamStatus::kOk) break;  // the last step was not shortened: at goal
    }
    EXPECT_LT((rig.streamer.commandedPose().translation() - T_goal.translation()).norm(), 1e-9);
    // Periods needed: distance / (v dt), within one period of rounding.
    const double d = dp.norm() / (o.max_linear_mps * o.period_s);
    const double a =
        models::rotationDistance(T_goal.linear(), T0.linear()) / (o.max_angular_radps * o.period_s);
    EXPECT_LE(periods, int(std::ceil(std::max(d, a))) + 1);
    // The simulated arm (equal to its model here) follows: after 1 s of holding the
    // command, the position servo (10 Hz bandwidth, sim_devices.hpp) has settled far below
    // 0.1 mm.
    for (int k = 0; k < 100; ++k) {
      rig.streamer.commandPose(T_goal);
      rig.period();
    }
    const Eigen::Isometry3d T_true = rig.world.trueWorldPose("bolt_tip");
    const Eigen::Isometry3d T_base =
        rig.world.trueWorldPose(lw6().arm.base_link);  // the arm base in the world
    EXPECT_LT(((T_base.inverse() * T_true).translation() - T_goal.translation()).norm(), 1e-4)
        << "trial " << trial << lt::replay();
  }
}

TEST(PoseStreamer, TwistIntegratesOverOnePeriod) {
  Rig rig;
  ASSERT_EQ(rig.streamer.start(), servo::StreamStatus::kOk);
  const Eigen::Isometry3d T0 = rig.streamer.commandedPose();
  servo::Twist v;
  v << 0.01, -0.02, 0.005, 0.0, 0.05, 0.0;  // 2.3 cm/s, 2.9 deg/s: under the limits
  ASSERT_EQ(rig.streamer.commandTwist(v), servo::StreamStatus::kOk);
  const Eigen::Isometry3d& T = rig.streamer.commandedPose();
  const double dt = rig.streamer.options().period_s;
  EXPECT_LT((T.translation() - (T0.translation() + v.head<3>() * dt)).norm(), 1e-12);
  EXPECT_NEAR(models::rotationDistance(T.linear(), T0.linear()), 0.05 * dt, 1e-12);
}

TEST(PoseStreamer, RefusalsSayWhyAndCommandNothing) {
  {
    Rig rig;
    EXPECT_EQ(rig.streamer.commandPose(Eigen::Isometry3d::Identity()),
              servo::StreamStatus::kNotStarted);
    EXPECT_EQ(rig.streamer.lastError(), "the streamer was not started");
  }
  Rig rig;
  ASSERT_EQ(rig.streamer.start(), servo::StreamStatus::kOk);
  const Eigen::VectorXd q0 = rig.streamer.commandedJoints();
  Eigen::Isometry3d bad = rig.streamer.commandedPose();
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(rig.streamer.commandPose(bad), servo::StreamStatus::kInvalidInput);
  EXPECT_EQ(rig.streamer.lastError(), "the target pose is not finite");
  servo::Twist t = servo::Twist::Zero();
  t[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(rig.streamer.commandTwist(t), servo::StreamStatus::kInvalidInput);
  EXPECT_EQ(rig.streamer.lastError(), "the twist is not finite");
  EXPECT_EQ(rig.streamer.commandedJoints(), q0);

  // Unreachable: march the tip straight out of the workspace (0.5 m/s: 5 mm per 10 ms
  // period; the arm reaches 1.7 m, 340 periods).
  servo::PoseStreamerOptions fast;
  fast.max_linear_mps = 0.5;
  Rig far_rig(fast);
  ASSERT_EQ(far_rig.streamer.start(), servo::StreamStatus::kOk);
  servo::StreamStatus s = servo::StreamStatus::kOk;
  Eigen::Isometry3d T_start = Eigen::Isometry3d::Identity();
  for (int k = 0; k < 1000 && servo::commanded(s); ++k) {
    Eigen::Isometry3d far = far_rig.streamer.commandedPose();
    if (k == 0) T_start = far;
    far.translation() += Eigen::Vector3d(1.0, 0.0, 0.0);
    s = far_rig.streamer.commandPose(far);
  }
  EXPECT_TRUE(s == servo::StreamStatus::kUnreachable || s == servo::StreamStatus::kJointLimit)
      << servo::toString(s);
  const std::string why = far_rig.streamer.lastError();
  if (s == servo::StreamStatus::kUnreachable)
    EXPECT_THAT(why, StartsWith("no IK solution for bolt_tip"));
  else
    EXPECT_TRUE(why.find("beyond its") != std::string::npos ||
                why.find("would move at") != std::string::npos)
        << why;
  std::printf("[ figure   ] marching out stopped after the tip moved %.3f m: %s\n",
              (far_rig.streamer.commandedPose().translation() - T_start.translation()).norm(),
              why.c_str());
}

TEST(PoseStreamer, JointSpeedLimitIsNamed) {
  servo::PoseStreamerOptions o;
  o.velocity_scale = 1e-4;  // a joint may move 1e-4 of its limit: any 5 mm step exceeds it
  Rig rig(o);
  ASSERT_EQ(rig.streamer.start(), servo::StreamStatus::kOk);
  Eigen::Isometry3d T = rig.streamer.commandedPose();
  T.translation().z() += 0.005;
  EXPECT_EQ(rig.streamer.commandPose(T), servo::StreamStatus::kJointLimit);
  EXPECT_THAT(rig.streamer.lastError(), HasSubstr("would move at"));
  EXPECT_THAT(rig.streamer.lastError(), HasSubstr("deg/s, above its limit"));
}

TEST(PoseStreamer, InvalidConstructionThrowsWithTheReason) {
  sim::World world = sim::World::build(lw6(), lt::poleCrossarm());
  servo::PoseStreamerOptions o;
  o.period_s = 0;
  try {
    servo::PoseStreamer s(lw6(), world.arm(), "bolt_tip", o);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "PoseStreamer: period_s must be > 0");
  }
  try {
    servo::PoseStreamer s(lw6(), world.arm(), "no_such_frame");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "PoseStreamer: unknown robot frame 'no_such_frame'");
  }
}

}  // namespace
