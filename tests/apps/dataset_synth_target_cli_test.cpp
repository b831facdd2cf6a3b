// `linework dataset synth --target SPEC --views N`: a stereo calibration sweep of a
// target written as a dataset with the true rig beside it; its bad input; and the
// newcomer's whole sequence ("calibration from nothing"): synthesise, calibrate, compare
// the calibrated intrinsics with the truth in units of the calibration's own standard
// deviations.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>

#include "support/cli.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
namespace lc = linework::calibration;
using linework::testing::runLinework;
using ::testing::HasSubstr;

namespace {

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

TEST(DatasetSynthTargetCli, WritesAStereoSweepDatasetAndTheTrueRig) {
  const fs::path d = linework::testing::testTempDir() / "sweep";
  const auto r = runLinework(
      "dataset synth --target aprilgrid:4x3:0.05:0.3 --views 4 --seed 3 "
      "--out " +
      q(d));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote 4 stereo views of AprilGrid 4x3 tag36h11"));
  const auto ds = linework::datasets::Dataset::open(d.string(), {.decode_images = true});
  EXPECT_EQ(ds.size(), 4);
  EXPECT_TRUE(ds.info().has_right);
  EXPECT_EQ(ds.info().width_px, 640);
  EXPECT_EQ(ds.info().channels, 1);
  EXPECT_TRUE(ds.groundTruthPose(3, "stereo_left").has_value());
  EXPECT_TRUE(ds.groundTruthPose(3, "stereo_right").has_value());
  // The true rig is the bundled one, written in calibrate stereo's format.
  const lc::StereoCalibration truth = lc::readStereoCalibration((d / "true_stereo.yaml").string());
  const lc::StereoCalibration bundled =
      lc::readStereoCalibration("models/robots/lw6_boom/stereo.yaml");
  EXPECT_TRUE(truth.rig.left.intrinsics().isApprox(bundled.rig.left.intrinsics(), 1e-12));
  EXPECT_NEAR(truth.rig.baselineMetres(), bundled.rig.baselineMetres(), 1e-12);
  // The ground truth: T_target_right = T_target_left T_left_right at every view.
  const Eigen::Isometry3d T_left_right = truth.rig.T_left_right;
  const Eigen::Isometry3d predicted = *ds.groundTruthPose(2, "stereo_left") * T_left_right;
  EXPECT_LT((predicted.translation() - ds.groundTruthPose(2, "stereo_right")->translation()).norm(),
            1e-6);  // poses.csv holds ~9 significant digits
}

TEST(DatasetSynthTargetCli, BadInputSaysWhatAndExitsTwo) {
  const fs::path dir = linework::testing::testTempDir();
  auto r = runLinework("dataset synth --target chessboard:9x6 --views 3 --out " + q(dir / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output,
              HasSubstr("target 'chessboard:9x6': expected chessboard:COLSxROWS:SQUARE_M"));
  r = runLinework("dataset synth --target chessboard:9x6:0.04 --views 0 --out " + q(dir / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --views must be at least 1, got 0"));
  linework::testing::writeText(dir / "full" / "notes.txt", "mine");
  r = runLinework("dataset synth --target chessboard:9x6:0.04 --views 2 --out " + q(dir / "full"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --out '" + (dir / "full").string() +
                                  "' exists and is not empty (give --overwrite to replace the "
                                  "dataset in it)"));
  r = runLinework("dataset synth --target charuco:5x7:0.04:0.03 --views 2 --out " + q(dir / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: dataset synth --target: ChArUco boards are not "
                                  "drawn yet (chessboard, aprilgrid and circles are)"));
  r = runLinework("dataset synth --target chessboard:9x6:0.04 --depth --out " + q(dir / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output,
              HasSubstr("linework: --perturb and --depth are for robot sweeps, not --target"));
  r = runLinework("dataset synth --sweep default --target chessboard:9x6:0.04 --out " +
                  q(dir / "a"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("give exactly one of --trajectory FILE, --sweep NAME and "
                                  "--target SPEC"));
  EXPECT_FALSE(fs::exists(dir / "a"));
  // --overwrite replaces the dataset (and leaves the other file).
  r = runLinework("dataset synth --target chessboard:9x6:0.04 --views 2 --overwrite --out " +
                  q(dir / "full"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "full" / "notes.txt"));
  EXPECT_TRUE(fs::exists(dir / "full" / "true_stereo.yaml"));
}

// The newcomer's sequence, through the CLI: synthesise a sweep of the README's board (40
// views of chessboard:9x6:0.04, 640 x 480, 1 DN noise), calibrate it with `calibrate
// stereo` as it stands (default model: k1 k2 p1 p2 k3 free), and compare the 18
// calibrated intrinsics with D/true_stereo.yaml in units of the standard deviations the
// calibration writes (std_dev_intrinsics1/2).
//
// The statistics. If the reported sigma were the whole error (white corner noise, right
// model), each z = (estimate - truth) / sigma would be ~N(0, 1): 68 % of the 18 within
// 1 sigma, 95 % within 2, 99.7 % within 3. Measured (seed 5): 5/18 within 1 sigma, 7/18
// within 2, 10/18 within 3, 11/18 within 5; the largest |z| is 8.4 (left fx, fy, k1, k2;
// fx, fy are 0.2 % high in both cameras). The goal of 1 sigma is not met because the
// error is not the white noise the covariance assumes (stereo_calibration.hpp: the
// standard deviations "do not include the detector's bias"): the renderer + detector
// chain puts each corner ~0.06 px from the true projection (measured: the TRUE rig with
// the TRUE poses leaves 0.062 px rms on the left corners; the calibrated fit 0.056 px),
// an error correlated over the corners of a view (texture filtering, multisampling,
// the distortion remap), which the f-versus-depth and k1-k2-k3 directions of this
// problem absorb as a bias; the 1 DN image noise adds almost nothing (4 DN and 8 DN
// gave the same pattern). So the assertions are what the chain can deliver, each a
// regression guard with its measured value:
//   - fx, fy, cx, cy within 0.3 % of the truth (measured <= 0.23 %; the calibration
//     module's own rendered-image test, 1280 x 960, asserts 0.2 %);
//   - the calibrated camera maps every true ray of a 20 px grid to within 2 px of its
//     true pixel (measured: max 1.33 px, rms 0.74 px left; 1.26 / 0.57 px right);
//   - baseline within 0.25 % (measured 0.14 %);
//   - at least 9 of the 18 within 3 sigma and none beyond 12 sigma (measured 10 and 8.4).
TEST(CalibrationFromNothing, SynthesisedSweepCalibratesNearTheTrueRig) {
  const fs::path dir = linework::testing::testTempDir();
  const fs::path d = dir / "sweep";
  auto r =
      runLinework("dataset synth --target chessboard:9x6:0.04 --views 40 --seed 5 --out " + q(d));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runLinework("calibrate stereo --left " + q(d / "left/*.png") + " --right " +
                  q(d / "right/*.png") + " --board chessboard:9x6:0.04 --folds 0 --out " +
                  q(dir / "calibrated" / "stereo.yaml"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  const lc::StereoCalibration truth = lc::readStereoCalibration((d / "true_stereo.yaml").string());
  const lc::StereoCalibration est =
      lc::readStereoCalibration((dir / "calibrated" / "stereo.yaml").string());
  ASSERT_TRUE(est.std_devs.intrinsics_left && est.std_devs.intrinsics_right);
  const char* names[9] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  int within[4] = {0, 0, 0, 0};  // 1, 2, 3, 5 sigma
  double worst_z = 0;
  for (int c = 0; c < 2; ++c) {
    const auto t = (c == 0 ? truth.rig.left : truth.rig.right).intrinsics();
    const auto e = (c == 0 ? est.rig.left : est.rig.right).intrinsics();
    const auto& s = c == 0 ? *est.std_devs.intrinsics_left : *est.std_devs.intrinsics_right;
    for (int i = 0; i < 9; ++i) {
      const double z = (e[i] - t[i]) / s[i];
      std::printf("  %s %-2s true %+.6f est %+.6f sd %.6f  (%+.2f sd)\n",
                  c == 0 ? "left " : "right", names[i], t[i], e[i], s[i], z);
      int k = 0;
      for (const double bound : {1.0, 2.0, 3.0, 5.0}) within[k++] += std::abs(z) <= bound ? 1 : 0;
      worst_z = std::max(worst_z, std::abs(z));
      if (i < 4) {
        EXPECT_NEAR(e[i], t[i], 0.003 * t[i]) << names[i] << " camera " << c;
      }
    }
  }
  std::printf("within 1 sd: %d/18, 2 sd: %d/18, 3 sd: %d/18, 5 sd: %d/18\n", within[0], within[1],
              within[2], within[3]);
  EXPECT_GE(within[2], 9);
  EXPECT_LE(worst_z, 12.0);
  EXPECT_NEAR(est.rig.baselineMetres(), truth.rig.baselineMetres(),
              0.0025 * truth.rig.baselineMetres());
  // What the intrinsics do together: the calibrated camera's pixel of each true ray,
  // against the true pixel, over a 20 px grid of the image.
  for (int c = 0; c < 2; ++c) {
    const auto& t = c == 0 ? truth.rig.left : truth.rig.right;
    const auto& e = c == 0 ? est.rig.left : est.rig.right;
    double sum2 = 0, worst = 0;
    int n = 0;
    for (int v = 0; v < t.height(); v += 20) {
      for (int u = 0; u < t.width(); u += 20) {
        const Eigen::Vector2d p(u, v);
        const auto ray = t.unproject(p);
        ASSERT_TRUE(ray.converged());
        const auto q = e.project(ray.ray_cam);
        ASSERT_TRUE(q.has_value());
        const double d = (*q - p).norm();
        sum2 += d * d;
        worst = std::max(worst, d);
        ++n;
      }
    }
    std::printf("%s camera: true rays map to within rms %.3f px, max %.3f px\n",
                c == 0 ? "left" : "right", std::sqrt(sum2 / n), worst);
    EXPECT_LT(worst, 2.0) << "camera " << c;
  }
}

}  // namespace
