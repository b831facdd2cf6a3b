// Mono and stereo calibration against simulated truth: rendered stereo images (accuracy
// against the true rig, and against the calibration's own standard deviations), exact
// projections with seeded noise (standard deviations against the Monte-Carlo spread,
// outlier rejection, warnings), OpenCV's stereoCalibrate on the same corners, and the
// errors of bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "calibration/stereo_scene.hpp"
#include "support/property.hpp"

namespace lc = linework::calibration;
namespace lm = linework::models;
namespace lt = linework::testing;
using ::testing::HasSubstr;

namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;

/// fx fy cx cy of both cameras and the baseline, as one vector (estimate or std dev).
Eigen::Matrix<double, 9, 1> keyParameters(const lc::CalibrationResult& r) {
  Eigen::Matrix<double, 9, 1> p;
  p << r.cameras[0].intrinsics().head<4>(), r.cameras[1].intrinsics().head<4>(), r.baseline_m;
  return p;
}
Eigen::Matrix<double, 9, 1> keyStdDevs(const lc::CalibrationResult& r) {
  Eigen::Matrix<double, 9, 1> p;
  p << r.camera_results[0].std_dev.head<4>(), r.camera_results[1].std_dev.head<4>(),
      r.baseline_std_m;
  return p;
}
Eigen::Matrix<double, 9, 1> keyTruth(const lm::StereoRig& rig) {
  Eigen::Matrix<double, 9, 1> p;
  p << rig.left.intrinsics().head<4>(), rig.right.intrinsics().head<4>(), rig.baselineMetres();
  return p;
}
const char* kNames[9] = {"fx_L", "fy_L", "cx_L", "cy_L",    "fx_R",
                         "fy_R", "cx_R", "cy_R", "baseline"};

TEST(StereoCalibration, RenderedImagesRecoverTheTrueRig) {
  // Issue 4's acceptance scenario: images rendered by the simulator (TargetRenderer) of a
  // known rig (1280 x 960, 60 deg field of view: see trueRig; calibrated with the truth's
  // lens model, k1 k2), corners detected by the calibration module, sigma = 0.2 px noise added to
  // every corner coordinate. Truth: fx, fy, cx, cy within 0.2% and within 3 reported
  // standard deviations (a 3-sigma bound fails 0.3% of the time per parameter for an
  // unbiased estimator; the rendering adds a ~0.05 px detector error, small against 0.2
  // px), baseline within 0.1%.
  const lm::StereoRig rig = lt::trueRig();
  const auto poses = lt::scenePoses(rig, 20, 7);
  ASSERT_EQ(poses.size(), 20u);
  int missed = 0;
  const auto views = lt::renderedViews(rig, poses, 0.2, lt::seed(41), &missed);
  ASSERT_GE(views.size(), 18u) << missed << " pairs not detected";
  const lc::CalibrationResult r = lc::calibrateStereo(views, lt::sceneTarget(), lt::sceneOptions());
  ASSERT_TRUE(r.summary.ok()) << r.summary.report();
  std::printf(
      "%s\nrms %.3f px (left %.3f, right %.3f), sigma %.3f px, cv %.3f px, transfer %.3f px, "
      "epipolar %.3f px\n",
      r.summary.report().c_str(), r.rms_px, r.camera_results[0].rms_px, r.camera_results[1].rms_px,
      r.sigma_px, r.cross_validation_px, r.cross_validation_transfer_px, r.epipolar_rms_px);
  const auto est = keyParameters(r), sd = keyStdDevs(r), truth = keyTruth(rig);
  for (int i = 0; i < 9; ++i) {
    const double err = est[i] - truth[i];
    std::printf("  %-8s true %.5f est %.5f err %+.5f sd %.5f (%.2f sd, %.4f%%)\n", kNames[i],
                truth[i], est[i], err, sd[i], err / sd[i], 100 * std::abs(err / truth[i]));
    EXPECT_GT(sd[i], 0) << kNames[i];
    EXPECT_LT(std::abs(err), 3 * sd[i]) << kNames[i] << lt::replay();
    if (i < 8) {
      EXPECT_LT(std::abs(err), 0.002 * truth[i]) << kNames[i];
    } else {
      EXPECT_LT(std::abs(err), 0.001 * truth[i]) << "baseline";
    }
  }
  // RMS of the norm of 2-D residuals with sigma = 0.2 px per coordinate is ~sqrt(2) 0.2
  // = 0.28 px (a little less: the fit absorbs p of the 2N degrees of freedom).
  EXPECT_NEAR(r.rms_px, 0.2 * std::sqrt(2.0), 0.05);
  EXPECT_NEAR(r.sigma_px, 0.2, 0.03);
  EXPECT_TRUE(r.rejected.empty() || r.rejected.size() < 5u);
  // Held-out views are predicted about as well as the fitted ones.
  EXPECT_GT(r.cross_validation_px, 0.9 * r.rms_px);
  EXPECT_LT(r.cross_validation_px, 1.3 * r.rms_px);
  // Rectified vertical disparity: ~sqrt(2) sigma.
  EXPECT_NEAR(r.epipolar_rms_px, 0.2 * std::sqrt(2.0), 0.08);
}

// Issue 21: a rendered circle-grid sweep calibrates within the chessboard test's bounds
// (the same rig, poses drawn for the circle board, the same 0.2 px added noise, the
// same 0.2% / 3 sd / 0.1% bounds and their reasons). The blob centroids' perspective
// offset (targets.hpp: f (R/Z)^2 sin cos, ~0.05-0.1 px here) is corrected by step 3b and
// must have been non-zero; stereo views whose right grid came rotated are relabelled.
TEST(StereoCalibration, RenderedCircleGridRecoversTheTrueRig) {
  const lm::StereoRig rig = lt::trueRig();
  const auto poses =
      lt::scenePoses(rig, 20, 7, linework::sim::circleGridGeometry(lt::sceneCircleBoard()));
  ASSERT_EQ(poses.size(), 20u);
  int missed = 0;
  const auto views = lt::renderedViews(
      rig, poses, 0.2, lt::seed(41), &missed,
      linework::sim::circleGridTexture(lt::sceneCircleBoard(), 4000.0), lt::sceneCircleTarget());
  ASSERT_GE(views.size(), 18u) << missed << " pairs not detected";
  const lc::CalibrationResult r =
      lc::calibrateStereo(views, lt::sceneCircleTarget(), lt::sceneOptions());
  ASSERT_TRUE(r.summary.ok()) << r.summary.report();
  std::printf(
      "circles: %s\nrms %.3f px, sigma %.3f px, largest centre offset %.3f px, %zu "
      "relabelled\n",
      r.summary.report().c_str(), r.rms_px, r.sigma_px, r.circle_centre_offset_max_px,
      r.views_relabelled.size());
  EXPECT_GT(r.circle_centre_offset_max_px, 0.01);
  EXPECT_EQ(r.per_view.size(), views.size());
  const auto est = keyParameters(r), sd = keyStdDevs(r), truth = keyTruth(rig);
  for (int i = 0; i < 9; ++i) {
    const double err = est[i] - truth[i];
    std::printf("  %-8s true %.5f est %.5f err %+.5f sd %.5f (%.2f sd, %.4f%%)\n", kNames[i],
                truth[i], est[i], err, sd[i], err / sd[i], 100 * std::abs(err / truth[i]));
    EXPECT_LT(std::abs(err), 3 * sd[i]) << kNames[i] << lt::replay();
    EXPECT_LT(std::abs(err), (i < 8 ? 0.002 : 0.001) * truth[i]) << kNames[i];
  }
  EXPECT_NEAR(r.rms_px, 0.2 * std::sqrt(2.0), 0.05);
}

TEST(StereoCalibration, StdDevsAgreeWithTheMonteCarloSpread) {
  // Same poses, new noise per seed (exact projections + sigma = 0.2 px isolate the
  // estimator from the detector). For each parameter the sample standard deviation of the
  // estimates over n seeds, divided by the mean reported standard deviation, must be
  // within the 99% chi-square interval of a sample std of n draws: sqrt(chi2_{n-1}(q) /
  // (n - 1)), q = 0.005, 0.995 ([0.49, 1.56] for n = 12). The benchmark runs >= 20
  // seeds against the issue's [0.7, 1.4].
  const int n = lt::trials(12);
  const lm::StereoRig rig = lt::trueRig();
  const auto poses = lt::scenePoses(rig, 12, 3);
  lc::CalibrationOptions o = lt::sceneOptions();
  o.cross_validation_folds = 0;
  std::vector<Eigen::Matrix<double, 9, 1>> est;
  Eigen::Matrix<double, 9, 1> sd_mean = Eigen::Matrix<double, 9, 1>::Zero();
  double z2 = 0;
  for (int k = 0; k < n; ++k) {
    const auto views = lt::syntheticViews(rig, poses, 0.2, lt::seed(100) + k);
    const auto r = lc::calibrateStereo(views, lt::sceneTarget(), o);
    est.push_back(keyParameters(r));
    sd_mean += keyStdDevs(r) / n;
    z2 += (keyParameters(r) - keyTruth(rig)).cwiseQuotient(keyStdDevs(r)).squaredNorm();
  }
  Eigen::Matrix<double, 9, 1> mean = Eigen::Matrix<double, 9, 1>::Zero();
  for (const auto& e : est) mean += e / n;
  // chi-square quantiles for n - 1 = 11 (the default) from tables; other n: normal approx.
  double lo = 0.486, hi = 1.56;
  if (n != 12) {
    const double s = std::sqrt(1.0 / (2.0 * (n - 1)));
    lo = std::max(0.0, 1 - 2.58 * s);
    hi = 1 + 2.58 * s;
  }
  for (int i = 0; i < 9; ++i) {
    double var = 0;
    for (const auto& e : est) var += (e[i] - mean[i]) * (e[i] - mean[i]) / (n - 1);
    const double ratio = std::sqrt(var) / sd_mean[i];
    std::printf("  %-8s spread %.5f reported %.5f ratio %.2f\n", kNames[i], std::sqrt(var),
                sd_mean[i], ratio);
    EXPECT_GT(ratio, lo) << kNames[i] << lt::replay();
    EXPECT_LT(ratio, hi) << kNames[i] << lt::replay();
  }
  // Pooled: the errors in units of their reported std dev have RMS ~1 (9 n values).
  const double z_rms = std::sqrt(z2 / (9.0 * n));
  std::printf("pooled normalised error rms %.2f over %d seeds\n", z_rms, n);
  EXPECT_GT(z_rms, 0.6);
  EXPECT_LT(z_rms, 1.45);
}

TEST(StereoCalibration, OutliersAreRejectedAndListed) {
  const lm::StereoRig rig = lt::trueRig();
  const auto poses = lt::scenePoses(rig, 12, 5);
  auto views = lt::syntheticViews(rig, poses, 0.2, lt::seed(9));
  // Five gross errors (3-8 px) at known places.
  const int bad[5][3] = {{0, 0, 3}, {2, 1, 17}, {5, 0, 40}, {7, 1, 0}, {9, 0, 53}};
  for (const auto& b : bad) {
    auto& d = b[1] == 0 ? views[b[0]].left : views[b[0]].right;
    d.pixels[b[2]] += Eigen::Vector2d(3.0 + b[2] % 5, -2.0);
  }
  const auto r = lc::calibrateStereo(views, lt::sceneTarget(), lt::sceneOptions());
  ASSERT_EQ(r.rejected.size(), 5u);
  for (const auto& b : bad) {
    bool listed = false;
    for (const auto& x : r.rejected) listed |= x.view == b[0] && x.camera == b[1] && x.id == b[2];
    EXPECT_TRUE(listed) << "view " << b[0] << " camera " << b[1] << " id " << b[2];
  }
  EXPECT_LT(r.rms_px, 0.35);
  const lm::StereoRig truth = lt::trueRig();
  EXPECT_NEAR(r.baseline_m, truth.baselineMetres(), 4 * r.baseline_std_m);
  bool warned = false;
  for (const auto& w : r.warnings) warned |= w.find("rejected") != std::string::npos;
  EXPECT_TRUE(warned);
}

// The 180 degree ambiguity of a rectangular chessboard: one view's right image lists
// its corners in the rotated order (corner (c, r) under the id of (cols-1-c, rows-1-r),
// id -> N-1-id), as a detector does for a board seen upside down. That view must be
// relabelled and used: the calibration is then the one of the correctly labelled set
// (the same corners and pixels; only the order of the residuals differs, so 1e-9
// relative covers the floating-point reordering), and its RMS is no worse than with the
// view left out (the RMS of ~2600 residual norms has a relative standard error of
// ~1/sqrt(2 * 2600) = 1.4%; 5% is 3.5 of them).
TEST(StereoCalibration, ARightImageInRotatedOrderIsRelabelledAndUsed) {
  const lm::StereoRig rig = lt::trueRig();
  const auto poses = lt::scenePoses(rig, 12, 5);
  const auto views = lt::syntheticViews(rig, poses, 0.2, lt::seed(9));
  const int n = static_cast<int>(lc::targetPoints(lt::sceneTarget()).size());
  for (const int flipped : {0, 4, 11}) {
    auto reversed = views;
    lc::TargetDetection& d = reversed[static_cast<size_t>(flipped)].right;
    std::vector<std::pair<int, Eigen::Vector2d>> corners;
    for (size_t k = 0; k < d.ids.size(); ++k) corners.emplace_back(n - 1 - d.ids[k], d.pixels[k]);
    std::sort(corners.begin(), corners.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t k = 0; k < corners.size(); ++k) {
      d.ids[k] = corners[k].first;
      d.pixels[k] = corners[k].second;
    }
    auto dropped = views;
    dropped.erase(dropped.begin() + flipped);
    const auto truth = lc::calibrateStereo(views, lt::sceneTarget(), lt::sceneOptions());
    const auto r = lc::calibrateStereo(reversed, lt::sceneTarget(), lt::sceneOptions());
    const auto without = lc::calibrateStereo(dropped, lt::sceneTarget(), lt::sceneOptions());
    ASSERT_EQ(r.views_relabelled.size(), 1u) << flipped;
    EXPECT_EQ(r.views_relabelled[0],
              "pair " + std::to_string(flipped) +
                  ": the right image's corners came in the order rotated by 180 deg; relabelled "
                  "to match the left");
    EXPECT_TRUE(r.views_rejected.empty()) << flipped;
    EXPECT_EQ(r.per_view.size(), views.size()) << flipped;
    const auto est = keyParameters(r), want = keyParameters(truth);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(est[i], want[i], 1e-9 * std::abs(want[i])) << kNames[i];
    EXPECT_NEAR(r.rms_px, truth.rms_px, 1e-9);
    EXPECT_LE(r.rms_px, 1.05 * without.rms_px) << flipped;
    EXPECT_TRUE(truth.views_relabelled.empty());
  }
}

TEST(StereoCalibration, WarnsWhenPairsAreNotSynchronised) {
  // The right image of every other pair is taken while the board has moved by 5 mm and
  // 0.5 deg: each image alone fits its camera (low mono RMS) but no rigid rig explains
  // the pairs.
  const lm::StereoRig rig = lt::trueRig();
  const auto poses = lt::scenePoses(rig, 12, 5);
  auto views = lt::syntheticViews(rig, poses, 0.2, lt::seed(10));
  std::mt19937_64 rng(3);
  for (size_t i = 0; i < views.size(); i += 2) {
    Eigen::Isometry3d moved = poses[i];
    moved.translate(Eigen::Vector3d(0.005, -0.003, 0.002));
    moved.rotate(Eigen::AngleAxisd(0.009, Eigen::Vector3d(1, 1, 0).normalized()));
    views[i].right = lt::projectCorners(rig.right, rig.T_right_left() * moved, 0.2, rng);
  }
  const auto r = lc::calibrateStereo(views, lt::sceneTarget(), lt::sceneOptions());
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  std::printf("%s", all.c_str());
  EXPECT_THAT(all, HasSubstr("stereo geometry inconsistent"));
  EXPECT_THAT(all, HasSubstr("synchronised"));
}

TEST(StereoCalibration, WarnsAboutImageRegionsWithoutCorners) {
  // Boards only near the centre of the image: the corners never reach the corners.
  const lm::StereoRig rig = lt::trueRig();
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 8; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(0.3 * std::sin(i), Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(0.3 * std::cos(i), Eigen::Vector3d::UnitY()))
                     .toRotationMatrix() *
                 Eigen::Vector3d(1, -1, -1).asDiagonal();
    T.translation() = Eigen::Vector3d(-0.02, 0.0, 1.6) - T.linear() * Eigen::Vector3d(0.16, 0.1, 0);
    poses.push_back(T);
  }
  const auto views = lt::syntheticViews(rig, poses, 0.2, lt::seed(11));
  const auto r = lc::calibrateStereo(views, lt::sceneTarget(), lt::sceneOptions());
  std::string all;
  for (const auto& w : r.warnings) all += w + "\n";
  std::printf("%s", all.c_str());
  EXPECT_THAT(all, HasSubstr("left camera: no or few corners in the top-left"));
  EXPECT_THAT(all, HasSubstr("bottom-right"));
  EXPECT_THAT(all, ::testing::Not(HasSubstr("centre (")));
}

TEST(StereoCalibration, LineworkRmsIsAtMostOpenCvs) {
  // Same detections: Linework's joint refinement minimises the same sum of squares that
  // stereoCalibrate does (over all parameters), so it cannot end higher unless OpenCV's
  // LM stopped early; 1e-6 px of slack for the solvers' tolerances.
  const lm::StereoRig rig = lt::trueRig();
  const auto views = lt::syntheticViews(rig, lt::scenePoses(rig, 12, 8), 0.2, lt::seed(12));
  const auto ours = lc::calibrateStereo(views, lt::sceneTarget(), lt::sceneOptions());
  const auto cv = lc::calibrateStereoOpenCv(views, lt::sceneTarget(), lt::sceneOptions());
  std::printf("Linework %.6f px, OpenCV %.6f px (OpenCV reports %.6f)\n", ours.rms_px, cv.rms_px,
              cv.opencv_reported_rms_px);
  EXPECT_LE(ours.rms_px, cv.rms_px + 1e-6);
  EXPECT_NEAR(cv.rms_px, cv.opencv_reported_rms_px, 0.01);
}

TEST(MonoCalibration, RecoversTheCameraWithinItsStdDevs) {
  const lm::StereoRig rig = lt::trueRig();
  const auto views = lt::syntheticViews(rig, lt::scenePoses(rig, 12, 4), 0.2, lt::seed(13));
  const auto r = lc::calibrateMono(views, lt::sceneTarget(), lt::sceneOptions());
  ASSERT_EQ(r.cameras.size(), 1u);
  EXPECT_FALSE(r.stereo());
  const Vec9 est = r.cameras[0].intrinsics(), truth = rig.left.intrinsics();
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(std::abs(est[i] - truth[i]), 4 * r.camera_results[0].std_dev[i]) << i;
    EXPECT_LT(std::abs(est[i] - truth[i]), 0.003 * truth[i]) << i;
  }
  EXPECT_NEAR(r.rms_px, 0.2 * std::sqrt(2.0), 0.05);
  EXPECT_GT(r.cross_validation_px, r.rms_px * 0.9);
}

TEST(StereoCalibration, BadInputIsRefusedWithAClearMessage) {
  const lm::StereoRig rig = lt::trueRig();
  const auto views = lt::syntheticViews(rig, lt::scenePoses(rig, 4, 8), 0.2, 1);
  try {
    lc::calibrateStereo({views[0], views[1]}, lt::sceneTarget());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("2 view(s) with the chessboard 11x8"));
    EXPECT_THAT(e.what(), HasSubstr("at least 3 needed"));
  }
  auto resized = views;
  resized[2].right.image_width = 800;
  try {
    lc::calibrateStereo(resized, lt::sceneTarget());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("pair 2 (right) is 800x960 px but the other images are 1280x960"));
  }
  lc::CalibrationOptions o;
  o.cross_validation_folds = 1;
  try {
    lc::calibrateStereo(views, lt::sceneTarget(), o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("cross_validation_folds"));
  }
}

}  // namespace
