// Pose refinement of the crossarm on one rendered stereo pair (vision/pose_refinement.hpp)
// in the main job's Find situation: the lw6_boom robot at its present state, the crossarm
// ~1.55 m away, seeded draws of sim/perturbations/default.yaml (the crossarm 20 mm / 1 deg
// per axis off the Environment DB, camera mount, intrinsics and T_left_right errors), the
// prior what the controller believes (tests/vision/pose_refinement_sim.hpp). Ground
// truth: the simulation's true left camera and crossarm.
//
// Tolerances (the long run: bench/vision_pose_refinement_bench):
//  - Hole axis (the crossarm's +x carried by the pose) within 0.5 deg. Noise: the
//    refinement's own 1-sigma is ~0.06 deg (~900 sub-pixel edge samples at 0.2 px RMS over
//    a bar 1.8 m long, 1 px = 2.8 mm at 1.55 m). Calibration: the rotation is taken from
//    each camera alone, so the focal-length errors (0.8 px, which tilt the STEREO depth
//    along the bar by up to 0.5 deg) do not enter; cx, cy errors of 0.2 px turn it by
//    0.2 / 554 rad = 0.02 deg. Modelling: a systematic ~0.15 deg (rendered edges vs the
//    .cao model) measured with the true calibration. 0.5 deg is ~2x the sum.
//  - Translation within 20 mm: the default calibration errors give a disparity error of
//    ~0.3 px (default.yaml), z^2 / (f b) = 14.5 mm per px at 1.55 m, i.e. ~4 mm, up to
//    ~13 mm at 3 sigma, plus a focal-length scale of 0.8 / 554 * 1.55 m = 2 mm.
//  - A refusal is allowed (it is not a wrong answer); at most one in the small subset.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <map>
#include <memory>

#include <linework/vision/find.hpp>
#include <linework/vision/pose_refinement.hpp>

#include "support/property.hpp"
#include "vision/pose_refinement_sim.hpp"

namespace lw = linework;
using ::testing::HasSubstr;

namespace {

lw::testing::PoseRefinementSim& scenario() {
  static lw::testing::PoseRefinementSim s;
  return s;
}

struct Trial {
  std::uint64_t seed = 0;
  lw::testing::PerturbedFindSim::Draw draw;
  lw::vision::PoseRefinementResult result;
};

// The seeded draws, rendered and refined once for the suite.
const std::vector<Trial>& trials() {
  static const std::vector<Trial> all = [] {
    std::vector<Trial> out;
    const int n = lw::testing::trials(4);
    const std::uint64_t first = lw::testing::seed(1);
    auto& s = scenario();
    for (int k = 0; k < n; ++k) {
      Trial t;
      t.seed = first + k;
      t.draw = s.sim.draw(t.seed);
      t.result = lw::vision::refineObjectPose(s.sim.rig, t.draw.frame, s.model_file, s.prior());
      out.push_back(std::move(t));
    }
    return out;
  }();
  return all;
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

}  // namespace

TEST(PoseRefinement, RefinesTheCrossarmFromTheDbPriorOrRefuses) {
  auto& s = scenario();
  int ok = 0;
  double prior_axis = 0, refined_axis = 0;
  for (const Trial& t : trials()) {
    const auto e = s.errors(t.result.pose.T_frame_obj, t.draw);
    const auto pe = s.errors(s.prior(), t.draw);
    SCOPED_TRACE("seed " + std::to_string(t.seed) + ": " + t.result.summary.report() +
                 "; axis error " + std::to_string(e.axis_deg) + " deg, translation " +
                 std::to_string(e.translation_mm) + " mm (prior " + std::to_string(pe.axis_deg) +
                 " deg, " + std::to_string(pe.translation_mm) + " mm)");
    std::printf("seed %llu: %s; axis %.3f deg (prior %.3f), translation %.2f mm (prior %.1f)\n",
                static_cast<unsigned long long>(t.seed), t.result.summary.report().c_str(),
                e.axis_deg, pe.axis_deg, e.translation_mm, pe.translation_mm);
    if (!t.result.ok()) {
      EXPECT_EQ(t.result.pose.status, lw::vision::TrackStatus::kLost);
      EXPECT_FALSE(t.result.summary.message.empty());
      continue;
    }
    ++ok;
    prior_axis += pe.axis_deg;
    refined_axis += e.axis_deg;
    EXPECT_LE(e.axis_deg, 0.5);
    EXPECT_LE(e.translation_mm, 20.0);
    EXPECT_EQ(t.result.pose.frame, "left_camera");
    EXPECT_EQ(t.result.pose.object, "linework_pose_refinement_" + std::to_string(::getpid()));
    EXPECT_LE(t.result.summary.residual_px, 1.0);
    ASSERT_TRUE(t.result.pose.covariance.allFinite());
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(t.result.pose.covariance);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
  const int n = static_cast<int>(trials().size());
  EXPECT_GE(ok, n - std::max(1, n / 20)) << lw::testing::replay();
  ASSERT_GT(ok, 0);
  // The prior's axis is ~1.2 deg off on average (1 deg per axis, two axes matter): the
  // refinement must take out most of it.
  EXPECT_LT(refined_axis / ok, 0.3 * prior_axis / ok);
}

TEST(PoseRefinement, FindTakesTheHoleAxisFromTheRefinedPose) {
  // findHole with the refined crossarm pose (find.hpp, tracked-object input): the hole's
  // axis is the pose's rotation times the DB's T_crossarm_hole, closer to the true drilled
  // hole than the DB's axis. The true hole also has its own drilling error (0.3 deg per
  // axis in default.yaml), common to both: compared in the mean over the draws.
  auto& s = scenario();
  double db = 0, refined = 0;
  int n = 0;
  for (const Trial& t : trials()) {
    if (!t.result.ok()) continue;
    const auto& d = t.draw;
    const Eigen::Isometry3d T_world_left = s.sim.believedWorldLeft();
    const auto f0 = lw::vision::findHole(s.sim.rig, d.frame.left, d.frame.right, s.sim.nominal,
                                         lw::testing::PerturbedFindSim::kFeature, T_world_left);
    const auto f1 = lw::vision::findHole(s.sim.rig, d.frame.left, d.frame.right, s.sim.nominal,
                                         lw::testing::PerturbedFindSim::kFeature, T_world_left, {},
                                         &t.result.pose);
    if (!f0.ok() || !f1.ok()) continue;
    const Eigen::Vector3d truth = (d.T_world_left_true.inverse() * d.trueHole()).linear().col(2);
    const Eigen::Vector3d expected = t.result.pose.T_frame_obj.linear() * s.holeAxisInObject();
    EXPECT_LT(angleDeg(f1.hole_left.T_frame_obj.linear().col(2), expected), 1e-6);
    db += angleDeg(f0.hole_left.T_frame_obj.linear().col(2), truth);
    refined += angleDeg(f1.hole_left.T_frame_obj.linear().col(2), truth);
    ++n;
  }
  ASSERT_GT(n, 0);
  std::printf("findHole axis vs the true hole over %d draws: DB %.3f deg, refined pose %.3f deg\n",
              n, db / n, refined / n);
  EXPECT_LT(refined, db);
}

TEST(PoseRefinement, RefusesAPriorFarOff) {
  auto& s = scenario();
  const Trial& t = trials().front();
  // 0.25 m along the bar: the crossarm looks alike along its length, but wherever the
  // edges take it the result is farther from the prior than the prior's error bound
  // (0.15 m), so it is refused, never returned.
  // One schedule (the fall-backs would refuse the same way, only later).
  lw::vision::PoseRefinementOptions options;
  options.schedules = {{16, 8, 4}};
  Eigen::Isometry3d along = s.prior();
  along.translation() += along.linear() * Eigen::Vector3d(0, 0.25, 0);
  const auto r =
      lw::vision::refineObjectPose(s.sim.rig, t.draw.frame, s.model_file, along, options);
  EXPECT_EQ(r.summary.status, lw::vision::TrackStatus::kLost) << r.summary.report();
  EXPECT_THAT(r.summary.message, HasSubstr("from the prior"));
  EXPECT_FALSE(r.ok());

  // 5 m sideways: nothing of the model is in view (the view is 1.8 m wide at 1.55 m).
  Eigen::Isometry3d away = s.prior();
  away.translation().x() += 5.0;
  const auto r2 =
      lw::vision::refineObjectPose(s.sim.rig, t.draw.frame, s.model_file, away, options);
  EXPECT_EQ(r2.summary.status, lw::vision::TrackStatus::kLost);
  EXPECT_THAT(r2.summary.message,
              HasSubstr("coarse search: too little of the model projects into the images ("));

  // A frame with nothing at the model's place (a flat grey pair): refused.
  lw::models::StereoFrame flat = t.draw.frame;
  std::fill(flat.left.data.begin(), flat.left.data.end(), 90);
  std::fill(flat.right.data.begin(), flat.right.data.end(), 90);
  const auto r3 = lw::vision::refineObjectPose(s.sim.rig, flat, s.model_file, s.prior(), options);
  EXPECT_EQ(r3.summary.status, lw::vision::TrackStatus::kLost) << r3.summary.report();
}

TEST(PoseRefinement, RefusesBadInputWithAClearMessage) {
  auto& s = scenario();
  const Trial& t = trials().front();
  Eigen::Isometry3d scaled = s.prior();
  scaled.linear() *= 1.1;
  auto r = lw::vision::refineObjectPose(s.sim.rig, t.draw.frame, s.model_file, scaled);
  EXPECT_EQ(r.summary.status, lw::vision::TrackStatus::kInvalidInput);
  EXPECT_EQ(r.summary.message, "the prior pose is not a rigid transform");

  Eigen::Isometry3d behind = s.prior();
  behind.translation().z() = -1.5;
  r = lw::vision::refineObjectPose(s.sim.rig, t.draw.frame, s.model_file, behind);
  EXPECT_EQ(r.summary.status, lw::vision::TrackStatus::kInvalidInput);
  EXPECT_EQ(r.summary.message,
            "the prior puts the object's origin behind the left camera (z = -1.500 m)");

  lw::models::StereoFrame no_right = t.draw.frame;
  no_right.right = {};
  r = lw::vision::refineObjectPose(s.sim.rig, no_right, s.model_file, s.prior());
  EXPECT_EQ(r.summary.status, lw::vision::TrackStatus::kInvalidInput);
  EXPECT_EQ(r.summary.message, "coarse search: stereo tracking needs the right image");

  lw::vision::PoseRefinementOptions options;
  options.schedules = {{16, 0}};
  try {
    lw::vision::refineObjectPose(s.sim.rig, t.draw.frame, s.model_file, s.prior(), options);
    ADD_FAILURE() << "bad options accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "PoseRefinementOptions: schedules[0][1] must be in [1, 100] px");
  }
  options = {};
  options.min_edge_support = 1.5;
  std::string why;
  EXPECT_FALSE(options.isValid(&why));
  EXPECT_EQ(why, "PoseRefinementOptions: min_edge_support must be in [0, 1]");
}
