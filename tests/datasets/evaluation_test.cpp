// Offline evaluation (datasets/evaluation.hpp): the statistics are the textbook ones,
// the ground truth evaluated against itself gives exactly zero, known perturbations of
// the truth give back their size (translation in mm, geodesic angle in degrees), drift
// is the slope of a growing error, and missing truth is an error naming the frame.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <support/files.hpp>
#include <support/property.hpp>

#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>
#include <linework/datasets/evaluation.hpp>
#include <linework/models/pose.hpp>

namespace ld = linework::datasets;
namespace lm = linework::models;
namespace fs = std::filesystem;

namespace {

constexpr int kFrames = 12;

// A tiny dataset whose ground truth has a moving camera, an object and a point.
ld::Dataset makeDataset(const fs::path& dir) {
  auto rng = linework::testing::rng();
  std::normal_distribution<double> g(0, 1);
  ld::DatasetInfo info;
  info.name = "eval";
  info.has_right = false;
  {
    ld::DatasetWriter w(dir.string(), info);
    for (int k = 0; k < kFrames; ++k) {
      lm::StereoFrame f;
      f.left = lm::Image{4, 3, 1, std::vector<std::uint8_t>(12, static_cast<std::uint8_t>(k))};
      w.addFrame(0.1 * k, f);
      w.addGroundTruthPose(k, "stereo_left",
                           lm::fromRpy({g(rng), g(rng), g(rng)}, {g(rng), g(rng), g(rng)}));
      w.addGroundTruthPose(k, "CrossArm",
                           lm::fromRpy({g(rng), g(rng), g(rng)}, {g(rng), g(rng), g(rng)}));
      w.addGroundTruthPoint(k, "Hole", Eigen::Vector3d(g(rng), g(rng), g(rng)));
    }
    w.close();
  }
  return ld::Dataset::open(dir.string());
}

// The estimates a perfect vision system would give: T_cam_obj and the point in the camera.
ld::Estimates truthEstimates(const ld::Dataset& ds) {
  ld::Estimates e;
  e.info.object = "CrossArm";
  for (int k = 0; k < ds.size(); ++k) {
    const Eigen::Isometry3d T_world_cam = *ds.groundTruthPose(k, "stereo_left");
    ld::PoseEstimate p;
    p.frame = k;
    p.T_ref_obj = T_world_cam.inverse() * *ds.groundTruthPose(k, "CrossArm");
    e.poses.push_back(p);
    ld::PointEstimate q;
    q.frame = k;
    q.name = "Hole";
    q.p_m = T_world_cam.inverse() * *ds.groundTruthPoint(k, "Hole");
    q.covariance_m2 = Eigen::Matrix3d::Identity() * 1e-6;
    e.points.push_back(q);
  }
  return e;
}

}  // namespace

TEST(ErrorStats, AreMeanMedianRmseAndMax) {
  const ld::ErrorStats s = ld::errorStats({3, 4, 0, 5});
  EXPECT_EQ(s.count, 4);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.median, 3.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(50.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.max, 5.0);
  EXPECT_DOUBLE_EQ(ld::errorStats({2, 9, 1}).median, 2.0);
  EXPECT_EQ(ld::errorStats({}).count, 0);
  EXPECT_DOUBLE_EQ(ld::slope({0, 1, 2, 3}, {1, 3, 5, 7}), 2.0);
  EXPECT_DOUBLE_EQ(ld::slope({1}, {1}), 0.0);
}

TEST(Evaluate, GroundTruthAgainstItselfIsExactlyZero) {
  const ld::Dataset ds = makeDataset(linework::testing::testTempDir() / "ds");
  const ld::Evaluation ev = ld::evaluate(ds, truthEstimates(ds));
  EXPECT_EQ(ev.poses.frames, kFrames);
  EXPECT_EQ(ev.poses.ok, kFrames);
  EXPECT_EQ(ev.poses.translation_mm.max, 0.0);
  EXPECT_EQ(ev.poses.rotation_deg.max, 0.0);
  EXPECT_EQ(ev.poses.drift_translation_mm_per_frame, 0.0);
  EXPECT_EQ(ev.points.ok, kFrames);
  EXPECT_EQ(ev.points.error_mm.max, 0.0);
  EXPECT_EQ(ev.points.mean_nees, 0.0);
}

TEST(Evaluate, KnownPerturbationsComeBackAsTheirSize) {
  const ld::Dataset ds = makeDataset(linework::testing::testTempDir() / "ds");
  ld::Estimates e = truthEstimates(ds);
  auto rng = linework::testing::rng();
  std::normal_distribution<double> g(0, 1);
  std::vector<double> t_mm, r_deg;
  for (auto& p : e.poses) {
    // Translation error of 1 + frame mm in a random direction (drift 1 mm/frame), a
    // rotation of (frame + 1) * 0.1 deg about a random axis applied on the right.
    const double tk = 1.0 + p.frame, rk = 0.1 * (p.frame + 1);
    const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d t = p.T_ref_obj.translation() + dir * tk * 1e-3;
    p.T_ref_obj = p.T_ref_obj * lm::fromRotationVector({0, 0, 0}, axis * rk * M_PI / 180.0);
    p.T_ref_obj.translation() = t;
    t_mm.push_back(tk);
    r_deg.push_back(rk);
  }
  e.poses[3].status = "lost";  // not in the statistics
  t_mm.erase(t_mm.begin() + 3);
  r_deg.erase(r_deg.begin() + 3);
  e.points[0].p_m += Eigen::Vector3d(0.003, 0, 0.004);  // 5 mm, NEES 25e-6 / 1e-6 = 25
  const ld::Evaluation ev = ld::evaluate(ds, e);
  EXPECT_EQ(ev.poses.ok, kFrames - 1);
  const ld::ErrorStats st = ld::errorStats(t_mm), sr = ld::errorStats(r_deg);
  // Rounding of sums of ~1 m numbers: 1e-9 mm / 1e-9 deg is ~1e3 times the double epsilon.
  EXPECT_NEAR(ev.poses.translation_mm.mean, st.mean, 1e-9);
  EXPECT_NEAR(ev.poses.translation_mm.median, st.median, 1e-9);
  EXPECT_NEAR(ev.poses.translation_mm.rmse, st.rmse, 1e-9);
  EXPECT_NEAR(ev.poses.translation_mm.max, 12.0, 1e-9);
  EXPECT_NEAR(ev.poses.rotation_deg.mean, sr.mean, 1e-9);
  EXPECT_NEAR(ev.poses.rotation_deg.max, 1.2, 1e-9);
  EXPECT_NEAR(ev.poses.drift_translation_mm_per_frame, 1.0, 1e-9);
  EXPECT_NEAR(ev.poses.drift_rotation_deg_per_frame, 0.1, 1e-9);
  // First and last quarter of the 11 ok frames (2 each): frames 0,1 and 10,11.
  EXPECT_NEAR(ev.poses.drift_translation_end_minus_start_mm, (11 + 12 - 1 - 2) / 2.0, 1e-9);
  EXPECT_NEAR(ev.points.error_mm.max, 5.0, 1e-9);
  EXPECT_NEAR(ev.points.per_point[0].nees, 25.0, 1e-6);
}

TEST(Evaluate, MissingTruthAndForeignFramesAreErrorsNamingTheFrame) {
  const ld::Dataset ds = makeDataset(linework::testing::testTempDir() / "ds");
  ld::Estimates e = truthEstimates(ds);
  for (auto& p : e.poses) p.object = "CrossArm";
  e.points.clear();
  ld::EvaluationOptions pole;
  pole.object = "Pole";
  try {
    ld::evaluate(ds, e, pole);
    FAIL();
  } catch (const std::invalid_argument& x) {
    EXPECT_EQ(std::string(x.what()),
              "nothing to evaluate: no pose estimate of 'Pole' and no point estimate");
  }
  e = truthEstimates(ds);  // poses without an object name are of the evaluated object
  try {
    ld::evaluate(ds, e, pole);
    FAIL();
  } catch (const std::invalid_argument& x) {
    EXPECT_EQ(std::string(x.what()), "frame 0: no ground truth of 'Pole'");
  }
  e = truthEstimates(ds);
  e.poses.back().frame = kFrames;
  try {
    ld::evaluate(ds, e);
    FAIL();
  } catch (const std::invalid_argument& x) {
    EXPECT_EQ(std::string(x.what()),
              "frame 12: pose estimate of a frame that is not in the dataset (12 frames)");
  }
  e = truthEstimates(ds);
  e.points[2].name = "Bolt";
  try {
    ld::evaluate(ds, e);
    FAIL();
  } catch (const std::invalid_argument& x) {
    EXPECT_EQ(std::string(x.what()), "frame 2: no ground-truth point 'Bolt'");
  }
}

TEST(Evaluate, AlignmentRemovesAKnownSimilarityOfTheWholeEstimate) {
  const ld::Dataset ds = makeDataset(linework::testing::testTempDir() / "ds");
  ld::Estimates e = truthEstimates(ds);
  // Each estimate is S^-1 applied to the truth, S = (s, R, t): R(P) = R^T R(Q),
  // t(P) = R^T (t(Q) - t) / s, so S P = Q (trajectory_alignment.hpp).
  const Eigen::Matrix3d R = lm::fromRpy({0, 0, 0}, {0.1, 0.2, -0.3}).linear();
  const Eigen::Vector3d t(0.05, -0.02, 0.1);
  const double s = 0.8;
  for (auto& p : e.poses) {
    Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
    P.linear() = R.transpose() * p.T_ref_obj.linear();
    P.translation() = R.transpose() * (p.T_ref_obj.translation() - t) / s;
    p.T_ref_obj = P;
  }
  const ld::Evaluation raw = ld::evaluate(ds, e);
  EXPECT_GT(raw.poses.translation_mm.max, 10.0);  // 20% of ~1 m positions
  EXPECT_EQ(raw.poses.alignment.method, ld::AlignmentMethod::kNone);
  ld::EvaluationOptions o;
  o.align = ld::AlignmentMethod::kSim3;
  const ld::Evaluation ev = ld::evaluate(ds, e, o);
  // Noiseless, 12 random poses: exact to rounding (~1e-15); 1e-9 is the margin used above.
  EXPECT_NEAR(ev.poses.alignment.scale, s, 1e-9);
  EXPECT_LE((ev.poses.alignment.R - R).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((ev.poses.alignment.t_m - t).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE(ev.poses.translation_mm.max, 1e-9);
  EXPECT_LE(ev.poses.rotation_deg.max, 1e-9);
  // The RPE is of the aligned estimate: exact motions.
  EXPECT_EQ(ev.poses.rpe.pairs.size(), static_cast<std::size_t>(kFrames - 1));
  EXPECT_LE(ev.poses.rpe.translation_mm.max, 1e-9);
  const std::string report = ev.report();
  EXPECT_NE(report.find("  aligned (sim3, Umeyama on 12 frames): rotation "), std::string::npos)
      << report;
  EXPECT_NE(report.find("scale 0.8; fit residual "), std::string::npos) << report;
  const std::string json = ev.toJson("ds", "run");
  EXPECT_NE(json.find("\"alignment\": {\"method\": \"sim3\", \"frames\": 12, \"scale\": 0.8"),
            std::string::npos)
      << json;
}

TEST(Evaluate, RelativePoseErrorPairsSkipLostFrames) {
  const ld::Dataset ds = makeDataset(linework::testing::testTempDir() / "ds");
  ld::Estimates e = truthEstimates(ds);
  e.poses[3].status = "lost";
  // Delta 1 over frames 0..11 without 3: (0,1), (1,2), then (4,5) ... (10,11): 2 + 7 pairs.
  const ld::Evaluation ev = ld::evaluate(ds, e);
  EXPECT_EQ(ev.poses.rpe.pairs.size(), 9u);
  EXPECT_EQ(ev.poses.rpe.pairs[2].first_frame, 4);
  EXPECT_LE(ev.poses.rpe.translation_mm.max, 1e-9);
  EXPECT_NE(ev.report().find("  RPE at 1 frame: 9 pairs; translation mean "), std::string::npos)
      << ev.report();
  ld::EvaluationOptions o;
  o.rpe.delta_m = 1e6;  // far longer than the path: no pair, said so
  EXPECT_NE(ld::evaluate(ds, e, o).report().find(
                "  RPE at 1e+06 m: no pair of ok frames at that delta\n"),
            std::string::npos);
}

TEST(Evaluate, NeesOutsideItsBandIsAWarning) {
  const ld::Dataset ds = makeDataset(linework::testing::testTempDir() / "ds");
  ld::Estimates e = truthEstimates(ds);
  // 5 mm off with a stated 1 mm sigma per axis: NEES 25 at every point, far above the 95%
  // band of 12 points, [chi2_inv(0.025; 36), chi2_inv(0.975; 36)] / 12 = [21.34, 54.44] / 12.
  for (auto& q : e.points) q.p_m += Eigen::Vector3d(0.003, 0, 0.004);
  const ld::Evaluation ev = ld::evaluate(ds, e);
  ASSERT_TRUE(ev.points.nees_band.has_value());
  EXPECT_EQ(ev.points.nees_band->verdict, ld::NeesBand::Verdict::kAbove);
  const std::string report = ev.report();
  EXPECT_NE(report.find("; warning: covariance too small: mean NEES 25 above the 95% band "
                        "[1.78, 4.54] for 12 points\n"),
            std::string::npos)
      << report;
  EXPECT_NE(ev.toJson("ds", "run")
                .find("\"verdict\": \"above\", \"warning\": \"covariance too "
                      "small: mean NEES 25 above"),
            std::string::npos);
  // The truth itself (NEES 0) is below the band: the covariance is too large for it.
  EXPECT_EQ(ld::evaluate(ds, truthEstimates(ds)).points.nees_band->verdict,
            ld::NeesBand::Verdict::kBelow);
}

TEST(Evaluate, TooFewFramesToAlignAndRepeatedFramesAreErrors) {
  const ld::Dataset ds = makeDataset(linework::testing::testTempDir() / "ds");
  ld::Estimates e = truthEstimates(ds);
  for (std::size_t k = 2; k < e.poses.size(); ++k) e.poses[k].status = "lost";
  ld::EvaluationOptions o;
  o.align = ld::AlignmentMethod::kSe3;
  try {
    ld::evaluate(ds, e, o);
    FAIL();
  } catch (const std::invalid_argument& x) {
    EXPECT_EQ(std::string(x.what()), "--align se3 needs at least 3 ok frames of 'CrossArm', got 2");
  }
  e = truthEstimates(ds);
  e.poses[5].frame = 4;
  try {
    ld::evaluate(ds, e);
    FAIL();
  } catch (const std::invalid_argument& x) {
    EXPECT_EQ(std::string(x.what()), "frame 4: two ok pose estimates of 'CrossArm'");
  }
  o = {};
  o.rpe.delta_frames = 0;
  try {
    ld::evaluate(ds, truthEstimates(ds), o);
    FAIL();
  } catch (const std::invalid_argument& x) {
    EXPECT_EQ(std::string(x.what()), "--delta must be a whole number of frames >= 1, got 0");
  }
}
