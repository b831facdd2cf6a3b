// MoveFC (servo/move_fc.hpp) on the lw6_boom arm in the simulated default world: the M16
// bolt (16 mm, 1.5 mm chamfer) into the crossarm's 18 mm hole from lateral and tilt errors
// (tests/servo/move_fc_trial.hpp), the blocked and missed holes, and request checks. The
// 100-trial figures are in bench/servo_move_fc_bench.cpp; here a seeded subset.
// Run from the source tree.
#include <gtest/gtest.h>

#include <cstdio>
#include <support/property.hpp>

#include "move_fc_trial.hpp"

namespace {

using namespace linework;
using namespace linework::testing::fc;
using servo::MoveFCStatus;
constexpr double kDeg = M_PI / 180.0;

// Issue 7's bound on the contact force during the insertion (the judged figure is the
// simulator's true contact force on the bolt at every 1 ms step).
constexpr double kForceBound_N = 30.0;
// The controller's depth is along the believed axis, whose entry centre lies on the true
// entry plane: the truth is 20 mm cos(2 deg) = 19.988 mm, and the tilt compliance turns the
// bolt towards the true axis (< 2 deg). 0.2 mm covers that with a margin for the 0.1 mm
// contact penetration bound of tests/sim/world_test.cpp.
constexpr double kDepthTolerance_m = 0.0002;
// "Arm stopped": 0.2 s after run() returns (two time constants of the 10 Hz joint servos,
// sim/src/sim_devices.hpp) no joint moves faster than 1e-3 rad/s (0.1 mm/s at 0.1 m).
constexpr double kStoppedSpeed_radps = 1e-3;

void figure(const std::string& name, const TrialResult& r) {
  std::printf(
      "[ figure   ] %s: %s | true peak %.1f N, true tip (%.2f, %.2f, %.2f) mm, joint "
      "speed after %.1e rad/s, control %.1f us/period\n",
      name.c_str(), r.summary.report().c_str(), r.true_peak_force_N, r.tip_in_hole.x() * 1e3,
      r.tip_in_hole.y() * 1e3, r.tip_in_hole.z() * 1e3, r.joint_speed_after_radps,
      r.control_s / std::max(1, r.summary.periods) * 1e6);
}

// The four 2 mm / 2 deg corners (tilt about the offset direction and across it, both
// signs) and two seeded random draws inside the 2 mm / 2 deg box.
TEST(MoveFC, InsertsFromTheCornersAndSeededErrors) {
  std::vector<TrialSetup> list;
  for (int i = 0; i < 4; ++i) {
    TrialSetup s;
    s.lateral_m = 0.002;
    s.tilt_rad = 2 * kDeg;
    s.tilt_dir_rad = i * M_PI / 2;
    s.seed = std::uint64_t(i + 1);
    list.push_back(s);
  }
  auto rng = linework::testing::rng();
  for (int i = 0; i < 2; ++i) {
    TrialSetup s;
    s.lateral_m = linework::testing::uniform(rng, 0.0, 0.002);
    s.lateral_dir_rad = linework::testing::uniform(rng, -M_PI, M_PI);
    s.tilt_rad = linework::testing::uniform(rng, 0.0, 2 * kDeg);
    s.tilt_dir_rad = linework::testing::uniform(rng, -M_PI, M_PI);
    s.seed = std::uint64_t(10 + i);
    list.push_back(s);
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const TrialSetup& s = list[i];
    char name_buf[96];
    std::snprintf(name_buf, sizeof name_buf, "lateral %.2f mm, tilt %.2f deg (about %.0f deg)",
                  s.lateral_m * 1e3, s.tilt_rad / kDeg, s.tilt_dir_rad / kDeg);
    const std::string name = name_buf;
    const TrialResult r = runTrial(s);
    figure(name, r);
    SCOPED_TRACE(name + linework::testing::replay());
    ASSERT_EQ(r.summary.status, MoveFCStatus::kInserted) << r.summary.report();
    EXPECT_GE(r.summary.depth_m, 0.020);
    EXPECT_GE(r.tip_in_hole.z(), 0.020 - kDepthTolerance_m) << "true depth";
    // In the bore: within the 1 mm radial clearance of the true axis (+ the 0.1 mm contact
    // penetration bound of tests/sim/world_test.cpp).
    EXPECT_LE(r.tip_in_hole.head<2>().norm(), 0.0011);
    EXPECT_LE(r.true_peak_force_N, kForceBound_N);
    EXPECT_LE(r.summary.peak_force_N, kForceBound_N) << "sensed";
    EXPECT_LE(r.joint_speed_after_radps, kStoppedSpeed_radps);
    EXPECT_LT(r.summary.duration_s, servo::MoveFCRequest{}.timeout_s);
    ASSERT_FALSE(r.summary.history.empty());
    EXPECT_GE(r.summary.history.back().depth_m, 0.020);
  }
}

// A 12 mm box in the bore from 10 mm deep: the bolt enters, lands on it, stalls and backs
// off. The sensed push there is the regulated force_N (10 N); the stall ends it.
TEST(MoveFC, BlockedBoreAbortsAndBacksOff) {
  TrialSetup s;
  s.lateral_m = 0.0005;
  s.plug_depth_m = 0.010;
  const TrialResult r = runTrial(s);
  figure("blocked bore", r);
  ASSERT_EQ(r.summary.status, MoveFCStatus::kTimeout) << r.summary.report();
  EXPECT_EQ(r.summary.message.rfind("stalled 10.", 0), 0u) << r.summary.message;
  EXPECT_NE(r.summary.message.find("the bore is blocked"), std::string::npos) << r.summary.message;
  // Stalled on the plug (10 mm; the tip face sits on it within the 0.1 mm penetration).
  EXPECT_NEAR(r.summary.depth_m, 0.010, 0.0002);
  // Backed off 2 mm (backoff_m) from there, arm stopped.
  EXPECT_NEAR(r.tip_in_hole.z(), 0.010 - servo::MoveFCRequest{}.backoff_m, 0.0005);
  EXPECT_LE(r.joint_speed_after_radps, kStoppedSpeed_radps);
  EXPECT_FALSE(r.summary.searched);
}

// The same plug with the force limit 1 N above the push: the bolt strikes the plug at the
// 5 mm/s bore speed and the arm's effective tip mass (~16 kg) is stopped within the 4 ms
// contact time constant, an impulse far above the 1 N margin (BlockedBoreAbortsAndBacksOff
// prints ~14 N sensed after the 50 Hz filter, ~39 N true), so the limit trips at the plug:
// hold, back off, hold.
TEST(MoveFC, ForceLimitBacksOffAndHolds) {
  TrialSetup s;
  s.lateral_m = 0.0005;
  s.plug_depth_m = 0.010;
  const TrialResult r = runTrial(s, [](servo::MoveFCRequest& q) { q.force_limit_N = 11.0; });
  figure("blocked bore, 11 N limit", r);
  ASSERT_EQ(r.summary.status, MoveFCStatus::kForceLimit) << r.summary.report();
  EXPECT_EQ(r.summary.message.rfind("force ", 0), 0u) << r.summary.message;
  EXPECT_NE(r.summary.message.find(" N above the 11 N limit at depth 10."), std::string::npos)
      << r.summary.message;
  EXPECT_GT(r.summary.peak_force_N, 11.0);
  EXPECT_NEAR(r.summary.depth_m, 0.010, 0.0002);
  EXPECT_NEAR(r.tip_in_hole.z(), 0.010 - servo::MoveFCRequest{}.backoff_m, 0.0005);
  EXPECT_LE(r.joint_speed_after_radps, kStoppedSpeed_radps);
}

// Aimed 5 mm off the hole: the tip face lands on the solid crossarm face (5 + 6.5 > 9 mm),
// and a 1 mm spiral cannot bring the chamfer within the 2.5 mm it catches (world_test).
TEST(MoveFC, SpiralTooSmallReportsSearchFailed) {
  TrialSetup s;
  s.lateral_m = 0.005;
  const TrialResult r = runTrial(s, [](servo::MoveFCRequest& q) { q.spiral_radius_m = 0.001; });
  figure("5 mm off, 1 mm spiral", r);
  ASSERT_EQ(r.summary.status, MoveFCStatus::kSearchFailed) << r.summary.report();
  EXPECT_EQ(r.summary.message.rfind("spiral searched out to 1.00 mm without finding the hole", 0),
            0u)
      << r.summary.message;
  EXPECT_TRUE(r.summary.searched);
  EXPECT_NEAR(r.summary.depth_m, 0.0, 0.0002) << "on the face";
  EXPECT_LT(r.tip_in_hole.z(), -0.001) << "backed off";
  EXPECT_LE(r.joint_speed_after_radps, kStoppedSpeed_radps);
}

// 3.5 mm off: the tip face lands beside the chamfer's reach; the default 3 mm spiral finds
// the hole and the bolt goes in.
TEST(MoveFC, SpiralFindsTheHole) {
  TrialSetup s;
  s.lateral_m = 0.0035;
  s.lateral_dir_rad = 1.0;
  const TrialResult r = runTrial(s);
  figure("3.5 mm off, 3 mm spiral", r);
  ASSERT_EQ(r.summary.status, MoveFCStatus::kInserted) << r.summary.report();
  EXPECT_TRUE(r.summary.searched);
  EXPECT_GE(r.tip_in_hole.z(), 0.020 - kDepthTolerance_m);
}

// The believed entry 4 mm short of the true face (a Find depth error) and 3.5 mm off the
// axis: the tip lands on the face 4 mm "deep" by the belief. Within entry_uncertainty_m
// (5 mm) that is a landing, not a blocked bore: the spiral finds the hole, the entry plane
// is re-referenced to the face (entry_correction_m = 4 mm to within the chamfer contact,
// 1 mm), and the true depth is the asked 20 mm (kDepthTolerance_m).
TEST(MoveFC, LandingBeyondTheBelievedEntryReReferencesTheDepth) {
  TrialSetup s;
  s.lateral_m = 0.0035;
  s.lateral_dir_rad = 1.0;
  s.axial_m = 0.004;
  const TrialResult r = runTrial(s);
  figure("3.5 mm off, entry 4 mm deeper than believed", r);
  ASSERT_EQ(r.summary.status, MoveFCStatus::kInserted) << r.summary.report();
  EXPECT_TRUE(r.summary.searched);
  EXPECT_NEAR(r.summary.entry_correction_m, 0.004, 0.001);
  EXPECT_GE(r.tip_in_hole.z(), 0.020 - kDepthTolerance_m);
}

// Invalid requests: refused before anything moves (wait_next_period is never called).
TEST(MoveFC, InvalidRequestsAreRefusedBeforeMoving) {
  const models::RobotModel& robot = linework::testing::lw6();
  sim::World world = sim::World::build(robot, linework::testing::poleCrossarm());
  servo::PoseStreamer streamer(robot, world.arm(), "bolt_tip");
  ASSERT_EQ(streamer.start(), servo::StreamStatus::kOk);
  const servo::MoveFC fc(robot);
  int waits = 0;
  auto wait = [&] {
    ++waits;
    return true;
  };
  struct Case {
    std::function<void(servo::MoveFCRequest&)> edit;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](auto& r) { r.force_limit_N = 10.0; },
       "force_limit_N (10) must be greater than force_N (10)"},
      {[](auto& r) { r.force_limit_N = 5.0; },
       "force_limit_N (5) must be greater than force_N (10)"},
      {[](auto& r) { r.depth_m = -0.01; }, "depth_m (-0.01) must be > 0"},
      {[](auto& r) { r.force_N = 0.0; }, "force_N (0) must be > 0"},
      {[](auto& r) { r.timeout_s = NAN; }, "timeout_s (nan) is not finite"},
      {[](auto& r) { r.damping_ratio = -1.0; }, "damping_ratio (-1) must be > 0"},
      {[](auto& r) { r.lateral_stiffness_Npm = -1.0; }, "lateral_stiffness_Npm (-1) must be >= 0"},
      {[](auto& r) { r.spiral_pitch_m = 0.0; },
       "spiral_pitch_m (0) must be > 0 when spiral_radius_m > 0"},
      {[](auto& r) { r.search_force_N = 20.0; },
       "search_force_N (20) must not exceed force_N (10)"},
      {[](auto& r) { r.entry_speed_mps = 0.01; },
       "entry_speed_mps (0.01) must not exceed max_axial_speed_mps (0.005)"},
      {[](auto& r) { r.T_base_hole.linear() *= 2.0; },
       "T_base_hole is not a rigid transform (its rotation is not orthonormal)"},
  };
  for (const Case& c : cases) {
    servo::MoveFCRequest r;
    r.T_base_hole = streamer.commandedPose();
    c.edit(r);
    EXPECT_EQ(servo::validate(r), c.message);
    const servo::MoveFCSummary s = fc.run(r, streamer, world.forceTorque(), wait);
    EXPECT_EQ(s.status, MoveFCStatus::kInvalidRequest);
    EXPECT_EQ(s.message, c.message);
  }
  EXPECT_EQ(waits, 0) << "nothing moved";
  // A spiral of radius 0 needs no pitch.
  servo::MoveFCRequest r;
  r.spiral_radius_m = 0.0;
  r.spiral_pitch_m = 0.0;
  EXPECT_EQ(servo::validate(r), "");
  // The streamer must command the bolt tip.
  servo::PoseStreamer tool(robot, world.arm(), "tool");
  ASSERT_EQ(tool.start(), servo::StreamStatus::kOk);
  const servo::MoveFCSummary s = fc.run({}, tool, world.forceTorque(), wait);
  EXPECT_EQ(s.status, MoveFCStatus::kInvalidRequest);
  EXPECT_EQ(s.message, "the streamer commands frame 'tool', MoveFC needs the bolt tip 'bolt_tip'");
  EXPECT_EQ(waits, 0);
}

TEST(MoveFC, StoppedByTheCallerHolds) {
  int calls = 0;
  // A caller that stops after 75 periods (25 of bias, 50 moving towards a hole 5 cm ahead).
  const models::RobotModel& robot = linework::testing::lw6();
  sim::World world = sim::World::build(robot, linework::testing::poleCrossarm());
  servo::PoseStreamerOptions o;
  o.period_s = 0.004;
  servo::PoseStreamer streamer(robot, world.arm(), "bolt_tip", o);
  ASSERT_EQ(streamer.start(), servo::StreamStatus::kOk);
  servo::MoveFCRequest r;
  r.T_base_hole = streamer.commandedPose() * Eigen::Translation3d(0, 0, 0.05);
  const servo::MoveFCSummary sum = servo::MoveFC(robot).run(r, streamer, world.forceTorque(), [&] {
    world.step(4);
    return ++calls <= 75;
  });
  EXPECT_EQ(sum.status, MoveFCStatus::kStopped);
  EXPECT_EQ(sum.message, "stopped by the caller");
  EXPECT_EQ(sum.periods, 75);
  world.step(200);
  models::ArmState a;
  ASSERT_EQ(world.arm().read(a), models::DeviceStatus::kOk);
  EXPECT_LE(a.velocity.cwiseAbs().maxCoeff(), kStoppedSpeed_radps) << "held";
}

TEST(MoveFC, ConstructorNeedsSensorAndBolt) {
  models::RobotModel robot = linework::testing::lw6();
  robot.ft.reset();
  try {
    servo::MoveFC fc(robot);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "MoveFC: robot '" + robot.name + "' has no F/T sensor (ft)");
  }
}

}  // namespace
