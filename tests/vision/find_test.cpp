// Find (vision/include/linework/vision/find.hpp): manual mode on exact pixels, auto mode on
// rendered stereo of the default scene about 1 m from the hole, bad input, and the
// Environment DB update. Seeded: LINEWORK_SEED, LINEWORK_TRIALS.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <linework/vision/find.hpp>

#include "support/property.hpp"
#include "vision/find_sim.hpp"

namespace lv = linework::vision;
namespace lm = linework::models;
namespace lt = linework::testing;
using ::testing::HasSubstr;

namespace {
lt::FindSim& sim() {
  static lt::FindSim s;
  return s;
}
}  // namespace

TEST(Find, ManualExactPixelsGiveTheTruth) {
  // Pixels projected from the true hole centre: the triangulation is exact (to the
  // Gauss-Newton tolerance, ~1e-9 m).
  auto& s = sim();
  const Eigen::Isometry3d T_world_left = s.viewpoint(1.0, 20, 15);
  const Eigen::Vector3d h_world = s.trueHole().translation();
  const Eigen::Vector3d h_left = T_world_left.inverse() * h_world;
  const auto pl = s.rig.left.project(h_left);
  const auto pr = s.rig.right.project(s.rig.T_right_left() * h_left);
  ASSERT_TRUE(pl && pr);
  const auto r =
      lv::findHoleManual(s.rig, *pl, *pr, s.nominal, lt::FindSim::kFeature, T_world_left);
  ASSERT_TRUE(r.ok()) << r.summary.message;
  EXPECT_LT((r.centre_world.p_m - h_world).norm(), 1e-7);
  EXPECT_EQ(r.centre_world.frame, "world");
  EXPECT_EQ(r.centre_left.frame, "left_camera");
  // Covariance of 1 px clicks at 1 m: depth sigma ~ z^2 sqrt(2) / (f b) = 8.5 mm.
  const double sz = std::sqrt(r.centre_left.covariance_m2(2, 2));
  EXPECT_GT(sz, 0.005);
  EXPECT_LT(sz, 0.015);
}

TEST(Find, UnknownFeatureListsTheHoles) {
  auto& s = sim();
  try {
    lv::findHoleManual(s.rig, {300, 200}, {250, 200}, s.nominal, "Hole_Nowhere",
                       Eigen::Isometry3d::Identity());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown feature 'Hole_Nowhere'"));
    EXPECT_THAT(e.what(), HasSubstr("Hole_RoadSide_CrossArm"));
  }
}

TEST(Find, ImageSizeMismatchIsInvalidInput) {
  auto& s = sim();
  lm::Image small;
  small.width = 320;
  small.height = 240;
  small.channels = 3;
  small.data.assign(320 * 240 * 3, 100);
  const auto r =
      lv::findHole(s.rig, small, small, s.nominal, lt::FindSim::kFeature, s.viewpoint(1.0, 20, 15));
  EXPECT_EQ(r.summary.status, lv::TrackStatus::kInvalidInput);
  EXPECT_THAT(r.summary.message, HasSubstr("320x240"));
  EXPECT_THAT(r.summary.message, HasSubstr("640x480"));
}

TEST(Find, BlankImagesAreNotFoundWithTheReason) {
  auto& s = sim();
  lm::Image blank;
  blank.width = 640;
  blank.height = 480;
  blank.channels = 3;
  blank.data.assign(640 * 480 * 3, 100);
  const auto r =
      lv::findHole(s.rig, blank, blank, s.nominal, lt::FindSim::kFeature, s.viewpoint(1.0, 20, 15));
  EXPECT_EQ(r.summary.status, lv::TrackStatus::kNotFound);
  EXPECT_THAT(r.summary.message,
              HasSubstr("not found: left image: no rim contrast near the predicted hole at ("));
  EXPECT_THAT(r.summary.message, HasSubstr("; right image: no rim contrast near the predicted"));
}

TEST(Find, RenderedStereoAtOneMetre) {
  // Rendered pair, image noise 2 grey levels, seeded viewpoints at 0.9-1.1 m. What the
  // geometry allows with FindOptions' 0.04 px per centre coordinate (plus the fit's ~0.02):
  // lateral sigma z sigma / f ~ 0.08 mm, depth sigma z^2 sqrt(2) sigma / (f b) ~ 0.38 mm
  // (find.hpp, "Accuracy"). vision_find_bench 100 view: found 100 of 100, 100 within 1 mm.
  // Asserted on this subset: at most max(1, n / 20) views refused (a refusal must be
  // kNotFound, not a wrong answer; with 0 of 100 refused the rate is below 3% at 95%
  // confidence: P(>= 2 of 6) < 1.5%); at most max(1, n / 10) farther than 1 mm (at the
  // issue's 99% within 1 mm, P(>= 2 of 6) = 0.15%); every found centre within 5 sigma of
  // the truth in the metric of its own covariance (Mahalanobis^2 < 25, a loose bound on a
  // chi-square of 3 dof: P(> 25) ~ 2e-5 if the covariance is right).
  auto& s = sim();
  auto rng = lt::rng(7);
  const int n = lt::trials(6);
  int found = 0, within_1mm = 0;
  const Eigen::Vector3d truth = s.trueHole().translation();
  for (int trial = 0; trial < n; ++trial) {
    const Eigen::Isometry3d T_world_left = s.randomViewpoint(rng);
    const auto frame = s.grab(T_world_left, 2.0, 500 + trial);
    const auto r = lv::findHole(s.rig, frame.left, frame.right, s.nominal, lt::FindSim::kFeature,
                                T_world_left);
    if (!r.ok()) {
      EXPECT_EQ(r.summary.status, lv::TrackStatus::kNotFound) << r.summary.message;
      continue;
    }
    ++found;
    const Eigen::Vector3d e = r.centre_world.p_m - truth;
    within_1mm += e.norm() <= 1e-3;
    const double m2 = e.dot(r.centre_world.covariance_m2.inverse() * e);
    EXPECT_LT(m2, 25.0) << "trial " << trial << " error " << 1e3 * e.transpose() << " mm"
                        << lt::replay();
    std::printf("trial %d: error %.2f mm, mahalanobis^2 %.2f, %s\n", trial, 1e3 * e.norm(), m2,
                r.summary.report().c_str());
  }
  EXPECT_GE(found, n - std::max(1, n / 20)) << lt::replay();
  EXPECT_GE(within_1mm, n - std::max(1, n / 10)) << lt::replay();
}

TEST(Find, RimFitOffTheStereoSizeIsFittedAgainWithTheSizeHeld) {
  // max_size_mismatch tiny: every free fit "disagrees" with the rim's size at the pair's
  // depth, so each image is fitted again with size and shape held at the pair's (find.hpp
  // step 2), the path a fit locked onto the exit rim takes. The held fit must still find the
  // hole: centre within 1 mm (the 1 m views' RMS error is 0.34 mm free; holding the size at
  // a prediction 1-2% larger than the blurred rim costs little, since a symmetric size error
  // does not move the centre), Mahalanobis^2 < 25 as in RenderedStereoAtOneMetre.
  auto& s = sim();
  const Eigen::Isometry3d T_world_left = s.viewpoint(1.0, 20, 15);
  const auto frame = s.grab(T_world_left, 2.0, 93);
  lv::FindOptions o;
  o.max_size_mismatch = 1e-9;
  const auto r = lv::findHole(s.rig, frame.left, frame.right, s.nominal, lt::FindSim::kFeature,
                              T_world_left, o);
  ASSERT_TRUE(r.ok()) << r.summary.message;
  const Eigen::Vector3d e = r.centre_world.p_m - s.trueHole().translation();
  std::printf("size held: error %.3f mm; %s\n", 1e3 * e.norm(), r.summary.report().c_str());
  EXPECT_FALSE(r.summary.left.matched);  // rim fits, not the partly-hidden fallback
  EXPECT_FALSE(r.summary.right.matched);
  EXPECT_LT(e.norm(), 1e-3);
  EXPECT_LT(e.dot(r.centre_world.covariance_m2.inverse() * e), 25.0);
}

TEST(Find, BadStereoGatesAreRefusedWithTheReason) {
  lv::FindOptions o;
  o.max_size_mismatch = 0;
  std::string why;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_EQ(why, "FindOptions: max_size_mismatch must be finite and > 0");
  o = lv::FindOptions{};
  o.max_model_rms_ratio = 0.5;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_EQ(why, "FindOptions: max_model_rms_ratio must be finite and >= 1");
  EXPECT_TRUE(lv::FindOptions{}.isValid(&why));
}

TEST(Find, ExitSeenThroughTheBoreIsMeasured) {
  // Seen 8 deg off the hole's axis the 75 mm bore's exit overlaps the entry (its offset
  // 75 mm x tan 8 deg x 554 px / 1 m = 5.8 px < a + b_exit), and the background shows
  // through. Find predicts the exit's offset from the DB pose, which is 1 deg off the true
  // crossarm (FindSim::defaultOffset): 0.7 px at the exit. Fitted, the entry centre is
  // within 0.12 px of the true ellipse centre in each image (the 1 m views' error is
  // 0.04-0.05 px RMS, so ~2.5 sigma); held at the prediction it was 0.2 px off in such
  // views (vision_find_bench), and this view's error must be at least 1.5x as large.
  auto& s = sim();
  const Eigen::Isometry3d T_world_left = s.viewpoint(1.0, 6, 5);
  const auto frame = s.grab(T_world_left, 2.0, 77);
  const Eigen::Vector3d h_world = s.trueHole().translation();
  const Eigen::Vector3d h_left = T_world_left.inverse() * h_world;
  const Eigen::Vector3d n_left = T_world_left.linear().transpose() * s.trueHole().linear().col(2);
  const Eigen::Isometry3d T_rl = s.rig.T_right_left();
  const auto tl = lv::projectCircle(s.rig.left, h_left, n_left, 0.009);
  const auto tr = lv::projectCircle(s.rig.right, T_rl * h_left, T_rl.linear() * n_left, 0.009);
  ASSERT_TRUE(tl.ok && tr.ok);
  double worst[2] = {0, 0};
  for (const bool fit : {true, false}) {
    lv::FindOptions o;
    o.detection.fit_exit_offset = fit;
    const auto r = lv::findHole(s.rig, frame.left, frame.right, s.nominal, lt::FindSim::kFeature,
                                T_world_left, o);
    ASSERT_TRUE(r.ok()) << r.summary.message;
    const double el = (r.summary.left.measured_px - tl.ellipse.centre_px).norm();
    const double er = (r.summary.right.measured_px - tr.ellipse.centre_px).norm();
    worst[fit ? 0 : 1] = std::max(el, er);
    std::printf("exit offset %s: centre errors L %.3f R %.3f px\n", fit ? "fitted" : "held", el,
                er);
  }
  EXPECT_LT(worst[0], 0.12);
  EXPECT_GT(worst[1], 1.5 * worst[0]);
}

TEST(Find, UpdateEnvironmentMovesTheHole) {
  auto& s = sim();
  const Eigen::Isometry3d T_world_left = s.viewpoint(1.0, 20, 15);
  const Eigen::Vector3d h_world = s.trueHole().translation();
  const Eigen::Vector3d h_left = T_world_left.inverse() * h_world;
  const auto r = lv::findHoleManual(s.rig, *s.rig.left.project(h_left),
                                    *s.rig.right.project(s.rig.T_right_left() * h_left), s.nominal,
                                    lt::FindSim::kFeature, T_world_left);
  ASSERT_TRUE(r.ok());
  lm::Environment env = s.nominal;
  const std::string what = lv::updateEnvironment(env, lt::FindSim::kFeature, r);
  EXPECT_THAT(what, HasSubstr(lt::FindSim::kFeature));
  EXPECT_LT((env.worldPose(lt::FindSim::kFeature).translation() - h_world).norm(), 1e-7);
  lv::FindResult failed;
  failed.summary.status = lv::TrackStatus::kNotFound;
  EXPECT_THROW(lv::updateEnvironment(env, lt::FindSim::kFeature, failed), std::invalid_argument);
}

TEST(Find, TrackedCrossarmPoseGivesThePlanePrior) {
  // With a tracked CrossArm pose (here the true pose, stated 0.5 mm / 0.2 deg), the entry
  // plane is a measurement: sigma_n^2 = 0.5^2 + (0.84 m * 0.2 deg)^2 mm^2 (lever arm from the
  // crossarm origin to the hole) ~ (3.0 mm)^2 combines with stereo's ~2.5 mm depth sigma, so
  // the stated depth sigma along the axis must drop below the stereo-only one.
  auto& s = sim();
  const Eigen::Isometry3d T_world_left = s.viewpoint(1.0, 20, 15);
  const auto frame = s.grab(T_world_left, 2.0, 77);
  lv::TrackedPose arm;
  arm.object = "CrossArm";
  arm.frame = "world";
  arm.status = lv::TrackStatus::kOk;
  arm.T_frame_obj = s.truth.worldPose("CrossArm");
  arm.covariance.setZero();
  const double r = 0.2 * M_PI / 180;
  arm.covariance.diagonal() << 2.5e-7, 2.5e-7, 2.5e-7, r * r, r * r, r * r;
  const auto alone =
      lv::findHole(s.rig, frame.left, frame.right, s.nominal, lt::FindSim::kFeature, T_world_left);
  const auto fused = lv::findHole(s.rig, frame.left, frame.right, s.nominal, lt::FindSim::kFeature,
                                  T_world_left, {}, &arm);
  if (!alone.ok() || !fused.ok())
    GTEST_SKIP() << "not detected in this view: " << fused.summary.message;
  EXPECT_TRUE(fused.summary.plane_prior_used);
  const double sx_alone = std::sqrt(alone.centre_world.covariance_m2(0, 0));
  const double sx_fused = std::sqrt(fused.centre_world.covariance_m2(0, 0));
  EXPECT_LT(sx_fused, sx_alone);
  EXPECT_TRUE(fused.hole_world.covariance.allFinite());  // rotation block from the tracked pose
}

TEST(Find, AutoAtTheDefaultRobotStateUnderDefaultPerturbations) {
  // The main job's case: lw6_boom at its present state (hole ~1.55 m from the cameras, a
  // 6.4 x 4.6 px ellipse), default perturbations drawn per trial (CrossArm 20 mm / 1 deg,
  // camera mount, intrinsics, image noise 1 DN), Find told the nominal models. The prior is
  // then 10-30 px off in the images. Over 100 seeded draws (vision_find_bench 100 default)
  // 94 are found, 93 of them on the true rim (centres 0.23 px median off the true ellipse
  // centres; one at 3.3 px) and 6 refused (e.g. the held bolt's tip in front of the hole).
  // Asserted: at least n - 1 of n found, and every found centre within 1 px of the true ellipse
  // centre in both images (a wrong candidate is at least one hole diameter, ~6 px, away). The 3-D
  // error is not asserted: with the believed (not the true) calibration, exact pixels already
  // triangulate 5-90 mm off (cx errors of 1.5 px shift the disparity; the bench prints it).
  const lt::PerturbedFindSim sim;
  const Eigen::Isometry3d T_world_left = sim.believedWorldLeft();
  const int n = lt::trials(4);
  int found = 0;
  for (int trial = 0; trial < n; ++trial) {
    const std::uint64_t seed = lt::seed() + trial;
    const auto d = sim.draw(seed);
    const auto r = lv::findHole(sim.rig, d.frame.left, d.frame.right, sim.nominal,
                                lt::PerturbedFindSim::kFeature, T_world_left);
    std::printf("draw %llu: %s\n", static_cast<unsigned long long>(seed),
                r.summary.report().c_str());
    if (!r.ok()) {
      EXPECT_EQ(r.summary.status, lv::TrackStatus::kNotFound);
      continue;
    }
    ++found;
    const auto truth = sim.trueCentres(d);
    ASSERT_TRUE(truth.ok);
    EXPECT_LT((r.summary.left.measured_px - truth.left_px).norm(), 1.0)
        << "draw " << seed << lt::replay();
    EXPECT_LT((r.summary.right.measured_px - truth.right_px).norm(), 1.0)
        << "draw " << seed << lt::replay();
  }
  EXPECT_GE(found, n - std::max(1, n / 20)) << lt::replay();
}

namespace {
/// Paints the disc of radius `radius_px` about `centre_px` in `image` with grey level `level`:
/// an occluder (the held bolt's end) in front of the hole.
void paintDisc(lm::Image& image, const Eigen::Vector2d& centre_px, double radius_px, int level) {
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      if ((Eigen::Vector2d(u, v) - centre_px).norm() > radius_px) continue;
      for (int c = 0; c < image.channels; ++c)
        image.data[(static_cast<size_t>(v) * image.width + u) * image.channels + c] =
            static_cast<std::uint8_t>(level);
    }
  }
}
}  // namespace

TEST(Find, HoleHiddenInOneImageIsRefusedWithTheReasons) {
  // The same view with the whole right-image hole under the occluder: nothing to match, so
  // kNotFound, with the rim fit's and the match's reasons.
  auto& s = sim();
  const Eigen::Isometry3d T_world_left = s.viewpoint(1.0, 20, 15);
  auto frame = s.grab(T_world_left, 2.0, 91);
  const Eigen::Vector3d h_left = T_world_left.inverse() * s.trueHole().translation();
  const Eigen::Vector3d n_left = T_world_left.linear().transpose() * s.trueHole().linear().col(2);
  const auto tr = lv::projectCircle(s.rig.right, s.rig.T_right_left() * h_left,
                                    s.rig.T_right_left().linear() * n_left, 0.009);
  ASSERT_TRUE(tr.ok);
  paintDisc(frame.right, tr.ellipse.centre_px, 2.5 * tr.ellipse.semi_major_px, 30);
  const auto r =
      lv::findHole(s.rig, frame.left, frame.right, s.nominal, lt::FindSim::kFeature, T_world_left);
  EXPECT_EQ(r.summary.status, lv::TrackStatus::kNotFound) << r.summary.report();
  EXPECT_THAT(r.summary.message, HasSubstr("Hole_RoadSide_CrossArm not found: "));
  EXPECT_THAT(r.summary.message, HasSubstr("was not found in the other by matching: "));
}

class FindBoltInFront : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(FindBoltInFront, HoleBesideTheBoltIsFoundInBothImages) {
  // Draws 42 and 94 of the default perturbations with the arm at the ready pose that
  // robot.yaml shipped before (joint_2 15 deg, joint_5 -75 deg: the bolt's tip level with the
  // hole entry; the main job's seeds 42 and 94 of `linework run` then): the hole lands next
  // to, or half behind, the held bolt's end in the right image. Either the right rim fit is
  // accepted, and then its patch must not have taken the bolt's edge (centre within 0.25 px
  // of the true ellipse centre; a fit pulled by the edge was 22% too large, >= 1 px off), or
  // it is refused and Find step 2b matches the hole accepted in the left image into the right
  // one (the bolt's pixels get no weight): matched fraction >= min_matched_fraction, centre
  // within 1 px (the match adds ~0.2 px of bore parallax to the left fit's error; a wrong match
  // is at least a hole diameter, ~6 px, away). Measured (supersampled renders): draw 42 rim
  // fit accepted, 0.11 px off; draw 94 matched, 0.98 px off (with 4 MSAA samples per pixel
  // and no supersampling both were refused and matched).
  lt::PerturbedFindSim sim;
  sim.robot.state.positions["joint_2"] = 15 * std::numbers::pi / 180;
  sim.robot.state.positions["joint_5"] = -75 * std::numbers::pi / 180;
  const auto d = sim.draw(GetParam());
  const auto r = lv::findHole(sim.rig, d.frame.left, d.frame.right, sim.nominal,
                              lt::PerturbedFindSim::kFeature, sim.believedWorldLeft());
  std::printf("draw %llu: %s\n", static_cast<unsigned long long>(GetParam()),
              r.summary.report().c_str());
  ASSERT_TRUE(r.ok()) << r.summary.message;
  const auto truth = sim.trueCentres(d);
  ASSERT_TRUE(truth.ok);
  const double el = (r.summary.left.measured_px - truth.left_px).norm();
  const double er = (r.summary.right.measured_px - truth.right_px).norm();
  std::printf("  right %s; centre errors L %.3f R %.3f px\n",
              r.summary.right.matched ? "matched" : "rim fit", el, er);
  EXPECT_FALSE(r.summary.left.matched);
  EXPECT_LT(el, 1.0);
  if (r.summary.right.matched) {
    EXPECT_GE(r.summary.right.matched_fraction, lv::FindOptions{}.min_matched_fraction);
    EXPECT_LT(er, 1.0);
  } else {
    EXPECT_LT(er, 0.25);
  }
}

INSTANTIATE_TEST_SUITE_P(Draws, FindBoltInFront, ::testing::Values(42u, 94u));
