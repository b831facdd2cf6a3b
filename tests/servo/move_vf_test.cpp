// MoveVF in simulation (issue 7): the bolt tip servoed onto the hole axis by stereo
// eye-to-hand visual servoing, judged against the simulation's ground truth; lost
// features, timeout and invalid requests with their texts. Run from the source tree.
// LINEWORK_TRIALS sets the number of seeded perturbed trials (3 by default; the 100-trial
// figure is bench/servo_move_vf_bench.cpp), LINEWORK_SEED the first seed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <support/property.hpp>

#include "support/movevf_rig.hpp"

namespace {

using namespace linework;
namespace lt = linework::testing;
namespace vf = linework::apps::vf;

constexpr double kDeg = M_PI / 180.0;

vf::Scenario scenario(const std::string& spec) {
  return vf::loadScenario("models/robots/lw6_boom/robot.yaml",
                          "models/scenes/pole_crossarm/environment.yaml",
                          "sim/perturbations/" + spec + ".yaml");
}

/// The acceptance request (also the bench's): constant gain 1/s, 0.2 s feature filter,
/// tolerance 0.015 px on the controllable error for 10 frames (sideways 1 px = Z / f =
/// 1.56 / 554 = 2.8 mm, and a lateral shift d of both points gives an RMS over the 8
/// coordinates of about d / (2.8 mm * sqrt 2): 0.015 px ~ 0.06 mm; depth is 6x coarser),
/// then the default settle phase (hand-over at 0.1 px, averaged until the standard error
/// of the controllable error is 0.004 px).
servo::MoveVFRequest acceptanceRequest() {
  servo::MoveVFRequest r;
  r.gain = {servo::GainLaw::kConstant, 1.0, 0.0, 0.0};
  r.filter_time_constant_s = 0.2;
  r.tolerance_px = 0.015;
  r.hold_frames = 10;
  r.timeout_s = 20.0;
  return r;
}

/// Prints a trial's figures (MoveP's and MoveVF's end errors) and expects it aligned.
void expectAligned(const vf::Trial& t) {
  std::printf("[ figure   ] seed %llu: MoveP %.2f mm %.3f deg -> MoveVF %.4f mm %.4f deg; %s\n",
              static_cast<unsigned long long>(t.seed), t.movep_axis_error_m * 1e3,
              t.movep_angle_rad / kDeg, t.axis_error_m * 1e3, t.angle_rad / kDeg,
              t.vf.report().c_str());
  EXPECT_EQ(t.vf.status, servo::MoveVFStatus::kAligned) << t.vf.report() << lt::replay();
}

// The simulated Find (sim::measureHoleForServo): the centre's pixel noise moves the
// measured centre but not the axis, which Find takes from the tracked crossarm's rotation
// (independent of the centre's detection). With the rotation error off, the axis of a
// noisy measurement must equal the noise-free one to rounding (1e-12), while the centre
// moves by about the depth noise: 0.5 px per coordinate is sqrt(2) 0.5 px of disparity,
// 15 mm per px at 1.56 m, ~10 mm; more than 1 mm expected.
TEST(MoveVFSim, TheHoleMeasurementsCentreNoiseDoesNotTiltItsAxis) {
  const vf::Scenario sc = scenario("movevf");
  const sim::Perturbation p = sim::drawPerturbation(*sc.spec, 7, sc.robot, sc.scene);
  const sim::World world = sim::World::build(
      sim::perturbRobot(sc.robot, p), sim::perturbEnvironment(sc.scene, p), sim::worldOptions(p));
  const sim::SimStereoCameraSetup setup = sim::simCameraSetup(sc.rig, p, sc.robot.stereo->frame);
  sim::HoleMeasurementOptions exact;
  exact.position_sigma_px = 0.0;
  exact.rotation_sigma_rad = 0.0;
  sim::HoleMeasurementOptions noisy = exact;
  noisy.position_sigma_px = 0.5;
  const sim::HoleMeasurement a = sim::measureHoleForServo(world, setup, sc.hole, exact);
  const sim::HoleMeasurement b = sim::measureHoleForServo(world, setup, sc.hole, noisy);
  ASSERT_TRUE(a.ok && b.ok) << a.message << b.message;
  EXPECT_LT((a.T_left_hole.linear() - b.T_left_hole.linear()).norm(), 1e-12);
  EXPECT_GT((a.T_left_hole.translation() - b.T_left_hole.translation()).norm(), 1e-3);
  const sim::HoleMeasurement missing =
      sim::measureHoleForServo(world, setup, "Hole_Nowhere", exact);
  EXPECT_FALSE(missing.ok);
  EXPECT_THAT(missing.message, ::testing::HasSubstr("measureHoleForServo: "));
  EXPECT_THAT(missing.message, ::testing::HasSubstr("Hole_Nowhere"));
}

// Exactness: with the truth equal to the models and no noise the only errors left are the
// joint servos' settling (micrometres) and the stop tolerance: 0.02 px ~ 0.08 mm is an
// upper bound of the image of the remaining error, so the tip must be within 0.1 mm and
// the axis within 0.1 deg (0.1 mm over the 50 mm between the servoed points is 0.11 deg).
TEST(MoveVFSim, WithoutErrorsTheTipEndsOnTheHoleAxis) {
  vf::Scenario sc = scenario("none");
  sc.bolt_sigma_px = 0.0;
  sc.hole_sigma_px = 0.0;
  sc.hole_rotation_sigma_rad = 0.0;
  sc.movep_offset_m = Eigen::Vector3d(0.01, -0.005, 0.0);
  const vf::Trial t = vf::runTrial(sc, 1, acceptanceRequest());
  ASSERT_TRUE(t.setup_ok) << t.message;
  std::printf("[ figure   ] %s; axis %.4f mm, angle %.4f deg, depth %.4f mm\n",
              t.vf.report().c_str(), t.axis_error_m * 1e3, t.angle_rad / kDeg,
              t.depth_error_m * 1e3);
  ASSERT_EQ(t.vf.status, servo::MoveVFStatus::kAligned) << t.vf.report();
  EXPECT_LT(t.axis_error_m, 0.1e-3);
  EXPECT_LT(t.angle_rad, 0.1 * kDeg);
  EXPECT_LT(std::abs(t.depth_error_m), 0.1e-3);
}

// What MoveVF corrects (issue 7): kinematics off by 2 mm / 0.5 deg, mount by 5 mm / 1 deg,
// intrinsics, T_left_right and the grasp off too (sim/perturbations/movevf.yaml), one frame
// of latency, but noise-free pixels: the end point then depends on the images only, so the
// tip must end on the true axis to the stop tolerance. 0.001 px of controllable image error
// is at most ~0.015 mm of depth (15 mm per px of disparity at 1.56 m, see move_vf.hpp) and
// 0.003 mm sideways; 0.02 mm and 0.02 deg (0.02 mm over the 50 mm tip-tail) leave margin.
TEST(MoveVFSim, PerturbedRobotMountAndCalibrationAreCorrectedExactly) {
  vf::Scenario sc = scenario("movevf");
  sc.bolt_sigma_px = 0.0;
  sc.hole_sigma_px = 0.0;
  sc.hole_rotation_sigma_rad = 0.0;
  servo::MoveVFRequest r = acceptanceRequest();
  r.tolerance_px = 0.001;
  const int n = lt::trials(3);
  const std::uint64_t seed0 = lt::seed(11);
  for (int i = 0; i < n; ++i) {
    const vf::Trial t = vf::runTrial(sc, seed0 + i, r);
    ASSERT_TRUE(t.setup_ok) << t.message << lt::replay();
    expectAligned(t);
    EXPECT_GE(t.movep_axis_error_m, 3e-3) << "MoveP alone is off by the model errors";
    EXPECT_LT(t.axis_error_m, 0.02e-3) << "seed " << t.seed << lt::replay();
    EXPECT_LT(t.angle_rad, 0.02 * kDeg) << "seed " << t.seed << lt::replay();
  }
}

// The same with image noise (0.1 px per bolt coordinate and frame, 0.01 px on the hole
// centre, 0.119 deg per axis of hole orientation error; see tune_vf_scenario.hpp): the end
// point is then noise-limited. Bound, from the noise and the settle phase's averaging:
// the hole's 0.014 px of disparity noise is 0.2 mm of depth, 0.13 mm off the axis
// (sin 40 deg); the bolt's ~2 mm of depth per frame averaged over the settle phase's
// >= 400 frames (SE 0.004 px of a ~0.085 px per-frame error) is <= 0.1 mm, 0.065 mm off
// the axis; 3 sigma of their sum is 0.45 mm -> 0.5 mm. The angle: 0.119 deg per axis of
// orientation error, the hole's 0.2 mm of depth over the 7 cm of its measured axis
// (0.1 deg), the bolt's relative tip-tail depth 0.14 mm * sin 40 over 50 mm (0.1 deg):
// 0.18 deg per axis, 3 sigma of its 2-D length ~0.6 deg -> 0.7 deg. And at least 20
// times closer to the axis than MoveP left it.
TEST(MoveVFSim, WithImageNoiseTheEndPointIsNoiseLimited) {
  const vf::Scenario sc = scenario("movevf");
  servo::MoveVFRequest r = acceptanceRequest();
  r.timeout_s = 30.0;
  const int n = lt::trials(3);
  const std::uint64_t seed0 = lt::seed(11);
  for (int i = 0; i < n; ++i) {
    const vf::Trial t = vf::runTrial(sc, seed0 + i, r);
    ASSERT_TRUE(t.setup_ok) << t.message << lt::replay();
    expectAligned(t);
    EXPECT_LE(t.vf.final_standard_error_px, r.settle_error_px) << t.vf.report();
    EXPECT_LT(t.axis_error_m, 0.5e-3) << "seed " << t.seed << lt::replay();
    EXPECT_LT(t.angle_rad, 0.7 * kDeg) << "seed " << t.seed << lt::replay();
    EXPECT_LT(t.axis_error_m * 20, t.movep_axis_error_m) << "seed " << t.seed << lt::replay();
  }
}

// The settle phase alone: bolt noise 0.1 px, the hole exact (no position or orientation
// error), so the end point's error is the bolt's averaged noise. Per frame the tip's depth
// noise is 15 mm/px * 0.14 px = 2.1 mm, 1.35 mm off the axis (sin 40 deg); the settle
// phase averages >= 400 frames (asserted: SE 0.004 px of a ~0.085 px per-frame error),
// so sigma <= 0.07 mm off the axis and, for the 50 mm tip-tail direction, 1.35 mm * sqrt 2
// / sqrt 400 / 50 mm = 0.11 deg per axis: 4 sigma, 0.28 mm and 0.45 deg (of a 2-D angle).
// Without the settle phase (settle_error_px = 0) the same trials stop at the servo's test.
TEST(MoveVFSim, TheSettlePhaseAveragesTheBoltNoise) {
  vf::Scenario sc = scenario("movevf");
  sc.hole_sigma_px = 0.0;
  sc.hole_rotation_sigma_rad = 0.0;
  const servo::MoveVFRequest r = acceptanceRequest();
  const int n = lt::trials(3);
  const std::uint64_t seed0 = lt::seed(21);
  for (int i = 0; i < n; ++i) {
    const vf::Trial t = vf::runTrial(sc, seed0 + i, r);
    ASSERT_TRUE(t.setup_ok) << t.message << lt::replay();
    std::printf(
        "[ figure   ] seed %llu: %.4f mm %.4f deg, settle from %.2f s, %d frames, %d "
        "corrections; %s\n",
        static_cast<unsigned long long>(t.seed), t.axis_error_m * 1e3, t.angle_rad / kDeg,
        t.vf.settle_start_s, t.vf.settle_frames, t.vf.settle_corrections, t.vf.report().c_str());
    ASSERT_EQ(t.vf.status, servo::MoveVFStatus::kAligned) << t.vf.report() << lt::replay();
    EXPECT_GE(t.vf.settle_start_s, 0.0);
    EXPECT_GE(t.vf.settle_frames, 400) << "SE 0.004 px of ~0.085 px per frame";
    EXPECT_LE(t.vf.final_standard_error_px, r.settle_error_px);
    EXPECT_LT(t.vf.final_controllable_error_px, r.tolerance_px);
    EXPECT_LT(t.axis_error_m, 0.28e-3) << "seed " << t.seed << lt::replay();
    EXPECT_LT(t.angle_rad, 0.45 * kDeg) << "seed " << t.seed << lt::replay();
    // The settle decisions are in the history, with their standard errors.
    int decisions = 0;
    for (const servo::MoveVFSample& h : t.vf.history) decisions += h.settling;
    EXPECT_GE(decisions, t.vf.settle_frames / r.settle_batch_frames);
  }
}

// A source that states a systematic error b (ServoFeatureSource::systematicError_px): the
// settle phase averages only to b / 10 (the noise then adds under 0.5 % to the bias' RMS)
// and reports the bias in the tip covariance. Same seed with b = 0 and b = 0.1 px: the
// standard error goal goes from 0.004 to 0.01 px, so the frames needed shrink as the
// square, (0.004 / 0.01)^2 = 0.16 (asserted under 0.5: batches of 20 frames and the
// corrections' re-weighting); the covariance's bias term b^2 against the noise term SE^2
// per coordinate is (0.1 / 0.004)^2 = 625 times larger (asserted over 100).
TEST(MoveVFSim, ASourcesStatedBiasEndsTheSettleSooner) {
  vf::Scenario sc = scenario("movevf");
  sc.hole_sigma_px = 0.0;
  sc.hole_rotation_sigma_rad = 0.0;
  const servo::MoveVFRequest r = acceptanceRequest();
  const std::uint64_t seed = lt::seed(21);
  const vf::Trial plain = vf::runTrial(sc, seed, r);
  sc.stated_bias_px = 0.1;
  const vf::Trial biased = vf::runTrial(sc, seed, r);
  ASSERT_TRUE(plain.setup_ok && biased.setup_ok) << plain.message << biased.message;
  ASSERT_EQ(plain.vf.status, servo::MoveVFStatus::kAligned) << plain.vf.report();
  ASSERT_EQ(biased.vf.status, servo::MoveVFStatus::kAligned) << biased.vf.report();
  std::printf(
      "[ figure   ] seed %llu: settle %d frames (SE %.4f px) without, %d (SE %.4f px) "
      "with 0.1 px stated\n",
      static_cast<unsigned long long>(seed), plain.vf.settle_frames,
      plain.vf.final_standard_error_px, biased.vf.settle_frames, biased.vf.final_standard_error_px);
  EXPECT_LE(biased.vf.final_standard_error_px, 0.01);
  EXPECT_GT(biased.vf.final_standard_error_px, r.settle_error_px);
  EXPECT_LT(biased.vf.settle_frames, 0.5 * plain.vf.settle_frames)
      << biased.vf.settle_frames << " against " << plain.vf.settle_frames;
  EXPECT_GT(biased.vf.final_tip_covariance_left_m2.trace(),
            100 * plain.vf.final_tip_covariance_left_m2.trace());
}

// The set-up's MoveP (tune_vf_scenario.hpp, Scenario::movep_standoff_m): the largest
// standoff of 8 .. 2 cm that MoveP plans with 1 deg of joint margin, free roll about the
// hole axis. Seed 1025's believed hole lies 5.1 cm behind the true one along its axis: at
// the former fixed 5 cm the bolt hit the crossarm (MoveP "not settled"); at 8 cm the true
// tip stays before the entry (the crossarm face is the entry's plane, z = 0 of the hole
// frame). Seed 1051's lies 7.9 cm before it: joint_3 would pass its limit at 5 cm,
// so a smaller standoff is taken and reached. Both then align.
TEST(MoveVFSim, TheSetUpTakesTheLargestStandoffTheArmReaches) {
  const vf::Scenario sc = scenario("movevf");
  const servo::MoveVFRequest r = acceptanceRequest();
  const vf::Trial far = vf::runTrial(sc, 1025, r);
  ASSERT_TRUE(far.setup_ok) << far.message;
  EXPECT_EQ(far.movep_standoff_m, sc.movep_standoff_m);
  // 8 cm - 5.1 cm = 2.9 cm before the face, less MoveP's own few mm: at least 1 cm.
  EXPECT_LT(far.movep_along_m, -0.01) << "the bolt stays before the crossarm's face";
  EXPECT_EQ(far.vf.status, servo::MoveVFStatus::kAligned) << far.vf.report();
  const vf::Trial near = vf::runTrial(sc, 1051, r);
  ASSERT_TRUE(near.setup_ok) << near.message;
  std::printf("[ figure   ] seed 1051: MoveP standoff %.0f mm, roll %.0f deg\n",
              near.movep_standoff_m * 1e3, near.movep_roll_rad / kDeg);
  EXPECT_LT(near.movep_standoff_m, 0.05);
  EXPECT_GE(near.movep_standoff_m, sc.movep_min_standoff_m);
  EXPECT_EQ(near.vf.status, servo::MoveVFStatus::kAligned) << near.vf.report();
}

// Lost features in the settle phase stop the arm too: the bolt disappears at 10 s (the
// hand-over comes after ~5 s, asserted; the settle phase lasts ~11 s).
TEST(MoveVFSim, LostFeaturesInTheSettlePhaseStopTheArm) {
  vf::Scenario sc = scenario("movevf");
  sc.hide_from_frame = 400;
  const servo::MoveVFRequest r = acceptanceRequest();
  const vf::Trial t = vf::runTrial(sc, 4, r);
  ASSERT_TRUE(t.setup_ok) << t.message;
  EXPECT_EQ(t.vf.status, servo::MoveVFStatus::kFeaturesLost) << t.vf.report();
  EXPECT_GE(t.vf.settle_start_s, 0.0) << "the bolt was lost in the settle phase";
  EXPECT_LT(t.vf.settle_start_s, 400 * sc.frame_period_s);
  EXPECT_THAT(t.vf.message, ::testing::EndsWith("); arm stopped"));
  EXPECT_LT(t.stop_drift_m, 0.5e-3) << "held: at most one frame at the speed limit";
}

// Lost features: the bolt disappears at frame 10; after max_lost_frames frames MoveVF
// stops the arm (hold) and says why; "stopped" is checked on the truth.
TEST(MoveVFSim, LostFeaturesStopTheArmWithAReport) {
  vf::Scenario sc = scenario("movevf");
  sc.hide_from_frame = 10;
  servo::MoveVFRequest r = acceptanceRequest();
  r.max_lost_frames = 4;
  const vf::Trial t = vf::runTrial(sc, 3, r);
  ASSERT_TRUE(t.setup_ok) << t.message;
  EXPECT_EQ(t.vf.status, servo::MoveVFStatus::kFeaturesLost);
  EXPECT_THAT(t.vf.message,
              ::testing::StartsWith("MoveVF: features lost for 4 consecutive frames (bolt not seen "
                                    "in both images (frame "));
  EXPECT_THAT(t.vf.message, ::testing::EndsWith("); arm stopped"));
  EXPECT_EQ(t.vf.lost_frames, 4 + 1) << "one latency frame at the start, then 4";
  // Stopped: hold() commands the measured joints, so the tip moves only by the servos'
  // lag behind the last command: at most the 20 mm/s speed limit for a frame (25 ms), 0.5 mm.
  std::printf("[ figure   ] drift after the stop %.4f mm\n", t.stop_drift_m * 1e3);
  EXPECT_LT(t.stop_drift_m, 0.5e-3);
}

TEST(MoveVFSim, TimeoutStopsTheArm) {
  const vf::Scenario sc = scenario("movevf");
  servo::MoveVFRequest r = acceptanceRequest();
  r.timeout_s = 0.5;  // 20 frames: far too short for the ~30 mm MoveP leaves
  const vf::Trial t = vf::runTrial(sc, 5, r);
  ASSERT_TRUE(t.setup_ok) << t.message;
  EXPECT_EQ(t.vf.status, servo::MoveVFStatus::kTimeout);
  EXPECT_EQ(t.vf.iterations, 20);
  EXPECT_THAT(t.vf.message, ::testing::StartsWith("MoveVF: not aligned within 0.5 s (error "));
  EXPECT_THAT(t.vf.message, ::testing::EndsWith(" px, tolerance 0.015 px)"));
}

TEST(MoveVF, InvalidRequestsAreRefusedBeforeMoving) {
  const vf::Scenario sc = scenario("none");
  const auto refused = [&](servo::MoveVFRequest r) {
    const vf::Trial t = vf::runTrial(sc, 1, r);
    EXPECT_TRUE(t.setup_ok) << t.message;
    EXPECT_EQ(t.vf.status, servo::MoveVFStatus::kInvalidRequest);
    EXPECT_EQ(t.vf.iterations, 0);
    return t.vf.message;
  };
  servo::MoveVFRequest r = acceptanceRequest();
  r.gain.lambda_0 = -1;
  EXPECT_EQ(refused(r), "MoveVF: invalid request: gain.lambda_0 must be finite and > 0, got -1");
  r = acceptanceRequest();
  r.gain = {servo::GainLaw::kAdaptive, 2.0, 3.0, 30.0};
  EXPECT_EQ(refused(r),
            "MoveVF: invalid request: gain.lambda_inf must be below gain.lambda_0 (2), got 3");
  r = acceptanceRequest();
  r.tolerance_px = 0;
  EXPECT_EQ(refused(r), "MoveVF: invalid request: tolerance_px must be finite and > 0, got 0");
  r = acceptanceRequest();
  r.hold_frames = 0;
  EXPECT_EQ(refused(r), "MoveVF: invalid request: hold_frames must be >= 1, got 0");
  r = acceptanceRequest();
  r.max_velocity_mps = NAN;
  EXPECT_EQ(refused(r),
            "MoveVF: invalid request: max_velocity_mps must be finite and > 0, got nan");
  r = acceptanceRequest();
  r.filter_time_constant_s = -0.1;
  EXPECT_EQ(refused(r),
            "MoveVF: invalid request: filter_time_constant_s must be finite and >= 0, got -0.1");
  r = acceptanceRequest();
  r.settle_error_px = -0.001;
  EXPECT_EQ(refused(r),
            "MoveVF: invalid request: settle_error_px must be finite and >= 0, got -0.001");
  r = acceptanceRequest();
  r.settle_start_px = INFINITY;
  EXPECT_EQ(refused(r),
            "MoveVF: invalid request: settle_start_px must be finite and >= 0, got inf");
  r = acceptanceRequest();
  r.settle_batch_frames = 1;
  EXPECT_EQ(refused(r), "MoveVF: invalid request: settle_batch_frames must be >= 2, got 1");
  r = acceptanceRequest();
  r.settle_wait_frames = -1;
  EXPECT_EQ(refused(r), "MoveVF: invalid request: settle_wait_frames must be >= 0, got -1");
  r = acceptanceRequest();
  r.approach_m = 5.0;  // the goal would be 5 m in front of the hole: behind the cameras' view
  EXPECT_EQ(refused(r),
            "MoveVF: invalid request: the desired tip point (T_left_hole, approach_m) is not in "
            "the left image");
}

TEST(MoveVF, InvalidPoseIsRefused) {
  const vf::Scenario sc = scenario("none");
  // runTrial overwrites the poses; test the check directly on a streamer-free request.
  servo::MoveVFRequest r = acceptanceRequest();
  r.T_left_hole.linear() *= 2.0;  // not a rotation
  sim::World world = sim::World::build(sc.robot, sc.scene);
  servo::PoseStreamer streamer(sc.robot, world.arm(), "bolt_tip");
  sim::SimBoltFeatures features(world, sim::SimStereoCameraSetup{sc.rig, sc.rig});
  const servo::MoveVFSummary s =
      servo::MoveVF(sc.rig).run(r, streamer, features, [] { return true; });
  EXPECT_EQ(s.status, servo::MoveVFStatus::kInvalidRequest);
  EXPECT_EQ(s.message, "MoveVF: invalid request: T_left_hole is not a finite rigid transform");
}

}  // namespace
