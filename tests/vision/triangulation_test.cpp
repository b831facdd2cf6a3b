// Triangulation (vision/include/linework/vision/triangulation.hpp): exactness without
// noise, statistics with noise against the predicted covariance, optimality of the
// reprojection error, degenerate cases, batch API. Seeded: LINEWORK_SEED and
// LINEWORK_TRIALS (see tests/support/property.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/vision/triangulation.hpp>

#include "support/property.hpp"

namespace lv = linework::vision;
namespace lm = linework::models;

namespace {

// The nominal lw6_boom rig: 640 x 480, f = 554.26 px, k1 = -0.05, k2 = 0.01, baseline
// 0.30 m along +x, parallel axes.
const lm::StereoRig& nominalRig() {
  static const lm::StereoRig rig =
      linework::calibration::readStereoCalibration(std::string(LINEWORK_SOURCE_DIR) +
                                                   "/models/robots/lw6_boom/stereo.yaml")
          .rig;
  return rig;
}

constexpr lv::TriangulationMethod kMethods[] = {lv::TriangulationMethod::kDlt,
                                                lv::TriangulationMethod::kMidpoint,
                                                lv::TriangulationMethod::kOptimal};

struct Sample {
  Eigen::Vector3d p_left;
  Eigen::Vector2d m1, m2;  // noise-free raw pixels
};

// A point seen by both cameras: a left pixel drawn on the image (20 px margin), a depth
// in [z_min, z_max]; kept only if the right camera also sees it inside its image.
Sample drawSample(std::mt19937_64& rng, const lm::StereoRig& rig, double z_min, double z_max) {
  std::uniform_real_distribution<double> u(20.0, rig.left.width() - 21.0);
  std::uniform_real_distribution<double> v(20.0, rig.left.height() - 21.0);
  std::uniform_real_distribution<double> z(z_min, z_max);
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  while (true) {
    const Eigen::Vector2d m1(u(rng), v(rng));
    const auto un = rig.left.undistort(m1);
    if (!un.summary.converged()) continue;
    const double depth = z(rng);
    const Eigen::Vector3d p = depth * Eigen::Vector3d(un.normalized.x(), un.normalized.y(), 1.0);
    const auto m1p = rig.left.project(p);
    const auto m2p = rig.right.project(T_rl * p);
    if (!m1p || !m2p || !rig.right.inImage(*m2p)) continue;
    return {p, *m1p, *m2p};
  }
}

lv::TriangulationOptions withMethod(lv::TriangulationMethod method) {
  lv::TriangulationOptions o;
  o.method = method;
  return o;
}

}  // namespace

// Without noise every method must return the point that was projected. Tolerance 1e-9
// relative: the only error source is the undistortion, converged to 1e-9 px, i.e.
// 1e-9 / 554 ~ 2e-12 in normalized coordinates; the depth error relative to depth is the
// disparity error over the disparity (>= f b / z_max = 554 * 0.3 / 3 ~ 55 px), so
// ~2e-11; the DLT's SVD adds ~cond * eps ~ 1e-13. 1e-9 leaves a margin of ~50.
TEST(Triangulation, NoiseFreePointsAreRecoveredByEveryMethod) {
  const auto& rig = nominalRig();
  auto rng = linework::testing::rng();
  const int n = linework::testing::trials(500);
  for (int i = 0; i < n; ++i) {
    const Sample s = drawSample(rng, rig, 0.5, 3.0);
    for (const auto method : kMethods) {
      const auto r = lv::triangulate(rig, s.m1, s.m2, withMethod(method));
      ASSERT_EQ(r.status, lv::TriangulationStatus::kOk)
          << lv::toString(method) << " trial " << i << " seed " << linework::testing::seed();
      EXPECT_LE((r.p_left_m - s.p_left).norm(), 1e-9 * s.p_left.norm())
          << lv::toString(method) << " trial " << i << " truth " << s.p_left.transpose() << " got "
          << r.p_left_m.transpose();
      // Reprojection of the exact point: ~1e-9 px from the undistortion tolerance.
      EXPECT_LE(r.reprojection_error_px, 1e-7) << lv::toString(method);
      EXPECT_TRUE(r.covariance_m2.allFinite()) << lv::toString(method);
    }
  }
}

// With sigma = 0.3 px Gaussian noise at ~1 m:
//  - the optimal method's RMS 3D error is within 5% of sqrt(mean trace(covariance)).
//    The error is dominated by depth (sigma_z ~ z^2 / (f b) * sigma * sqrt(2) ~ 2.5 mm, the
//    lateral ones are ~0.5 mm), so |e|^2 ~ sigma_z^2 chi^2_1 per point: the mean of N such
//    terms has relative standard deviation sqrt(2 / N) (2.2% at N = 4000), the RMS half of
//    that (1.1%), so 5% is more than 4 standard deviations. The first-order bias is
//    ~(sigma_z / z)^2 ~ 1e-5, negligible;
//  - its RMS is never above the DLT's (the ML estimate is the efficient one);
//  - per point, its raw-pixel reprojection error is <= the DLT's + 1e-9 px (it minimises
//    that error; 1e-9 px covers the Gauss-Newton stopping rule, whose last step is
//    < 1e-12 |p|, and rounding).
TEST(Triangulation, NoisyPointsMatchPredictedCovarianceAndOptimalBeatsDlt) {
  const auto& rig = nominalRig();
  auto rng = linework::testing::rng();
  const int n = std::max(2000, linework::testing::trials(4000));
  constexpr double kSigma = 0.3;
  std::normal_distribution<double> noise(0.0, kSigma);
  lv::TriangulationOptions opt = withMethod(lv::TriangulationMethod::kOptimal);
  opt.pixel_sigma_px = kSigma;
  lv::TriangulationOptions dlt = withMethod(lv::TriangulationMethod::kDlt);
  dlt.pixel_sigma_px = kSigma;
  lv::TriangulationOptions mid = withMethod(lv::TriangulationMethod::kMidpoint);
  mid.pixel_sigma_px = kSigma;

  double sq_opt = 0, sq_dlt = 0, sq_mid = 0, trace_opt = 0, trace_dlt = 0, trace_mid = 0;
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const Sample s = drawSample(rng, rig, 0.8, 1.2);
    const Eigen::Vector2d m1 = s.m1 + Eigen::Vector2d(noise(rng), noise(rng));
    const Eigen::Vector2d m2 = s.m2 + Eigen::Vector2d(noise(rng), noise(rng));
    const auto ro = lv::triangulate(rig, m1, m2, opt);
    const auto rd = lv::triangulate(rig, m1, m2, dlt);
    const auto rm = lv::triangulate(rig, m1, m2, mid);
    ASSERT_TRUE(ro.ok() && rd.ok() && rm.ok()) << "trial " << i;
    EXPECT_LE(ro.reprojection_error_px, rd.reprojection_error_px + 1e-9)
        << "trial " << i << " seed " << linework::testing::seed();
    sq_opt += (ro.p_left_m - s.p_left).squaredNorm();
    sq_dlt += (rd.p_left_m - s.p_left).squaredNorm();
    sq_mid += (rm.p_left_m - s.p_left).squaredNorm();
    trace_opt += ro.covariance_m2.trace();
    trace_dlt += rd.covariance_m2.trace();
    trace_mid += rm.covariance_m2.trace();
    ++count;
  }
  const double rms_opt = std::sqrt(sq_opt / count), rms_dlt = std::sqrt(sq_dlt / count);
  const double rms_mid = std::sqrt(sq_mid / count);
  const double pred_opt = std::sqrt(trace_opt / count), pred_dlt = std::sqrt(trace_dlt / count);
  std::printf(
      "N=%d rms 3D error [mm]: optimal %.4f (predicted %.4f), dlt %.4f (predicted %.4f),"
      " midpoint %.4f\n",
      count, 1e3 * rms_opt, 1e3 * pred_opt, 1e3 * rms_dlt, 1e3 * pred_dlt, 1e3 * rms_mid);
  EXPECT_NEAR(rms_opt / pred_opt, 1.0, 0.05);
  // On this rig (parallel optical axes) a point has the same depth in both cameras, so the
  // DLT's algebraic residuals (depth times normalized residual) weight both images equally
  // and the DLT equals the ML estimate to first order: the two RMS differ by ~1e-4
  // relative with either sign depending on the seed (12 seeds tried: |diff| <= 2.5e-4).
  // "Not worse" is therefore tested with a 1e-3 relative margin here, and strictly on a
  // verged rig below, where the DLT's weighting differs from the ML one.
  EXPECT_LE(rms_opt, rms_dlt * (1.0 + 1e-3));
  // The DLT's and midpoint's covariances come from a different computation (central
  // differences, analytic undistortion Jacobian) than the optimal one's (ML information
  // matrix); on this rig all three estimators agree to first order, so their predicted
  // RMS must agree closely (observed ~1e-4; 1% allowed) and the DLT's must also predict
  // its own error within the same 5% as above.
  const double pred_mid = std::sqrt(trace_mid / count);
  EXPECT_NEAR(pred_dlt / pred_opt, 1.0, 0.01);
  EXPECT_NEAR(pred_mid / pred_opt, 1.0, 0.01);
  EXPECT_NEAR(rms_dlt / pred_dlt, 1.0, 0.05);
  EXPECT_NEAR(rms_mid / pred_mid, 1.0, 0.05);
}

// A verged rig (right camera toed in by 30 degrees, 0.6 m baseline) with close points off
// to the side: the depths in the two cameras differ by up to ~2x, the DLT weights the
// images unequally and is measurably worse than the optimal method.
TEST(Triangulation, OptimalBeatsDltOnVergedRig) {
  lm::Distortion dist;
  dist.k1 = -0.05;
  dist.k2 = 0.01;
  const lm::PinholeCamera cam(640, 480, 554.2562584220407, 554.2562584220407, 319.5, 239.5, dist);
  lm::StereoRig rig{cam, cam, Eigen::Isometry3d::Identity()};
  rig.T_left_right.linear() =
      Eigen::AngleAxisd(-30.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY())
          .toRotationMatrix();
  rig.T_left_right.translation() = Eigen::Vector3d(0.6, 0, 0);
  auto rng = linework::testing::rng();
  const int n = std::max(2000, linework::testing::trials(4000));
  constexpr double kSigma = 0.3;
  std::normal_distribution<double> noise(0.0, kSigma);
  lv::TriangulationOptions opt = withMethod(lv::TriangulationMethod::kOptimal);
  opt.pixel_sigma_px = kSigma;
  const lv::TriangulationOptions dlt = withMethod(lv::TriangulationMethod::kDlt);
  double sq_opt = 0, sq_dlt = 0, trace_opt = 0;
  for (int i = 0; i < n; ++i) {
    const Sample s = drawSample(rng, rig, 0.4, 1.0);
    const Eigen::Vector2d m1 = s.m1 + Eigen::Vector2d(noise(rng), noise(rng));
    const Eigen::Vector2d m2 = s.m2 + Eigen::Vector2d(noise(rng), noise(rng));
    const auto ro = lv::triangulate(rig, m1, m2, opt);
    const auto rd = lv::triangulate(rig, m1, m2, dlt);
    ASSERT_TRUE(ro.ok() && rd.ok()) << "trial " << i;
    EXPECT_LE(ro.reprojection_error_px, rd.reprojection_error_px + 1e-9) << "trial " << i;
    sq_opt += (ro.p_left_m - s.p_left).squaredNorm();
    sq_dlt += (rd.p_left_m - s.p_left).squaredNorm();
    trace_opt += ro.covariance_m2.trace();
  }
  const double rms_opt = std::sqrt(sq_opt / n), rms_dlt = std::sqrt(sq_dlt / n);
  const double pred_opt = std::sqrt(trace_opt / n);
  std::printf("verged rig N=%d rms 3D error [mm]: optimal %.4f (predicted %.4f), dlt %.4f\n", n,
              1e3 * rms_opt, 1e3 * pred_opt, 1e3 * rms_dlt);
  EXPECT_NEAR(rms_opt / pred_opt, 1.0, 0.05);
  EXPECT_LE(rms_opt, rms_dlt);
}

// Point at infinity: both rays have the same direction -> kParallelRays, all NaN.
TEST(Triangulation, ParallelRaysAreReported) {
  const auto& rig = nominalRig();
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  for (const Eigen::Vector3d& d : {Eigen::Vector3d(0.1, -0.05, 1.0), Eigen::Vector3d(0, 0, 1)}) {
    const auto m1 = rig.left.project(d);
    const auto m2 = rig.right.project(T_rl.linear() * d);  // direction only: at infinity
    ASSERT_TRUE(m1 && m2);
    for (const auto method : kMethods) {
      const auto r = lv::triangulate(rig, *m1, *m2, withMethod(method));
      EXPECT_EQ(r.status, lv::TriangulationStatus::kParallelRays) << lv::toString(method);
      EXPECT_TRUE(r.p_left_m.array().isNaN().all());
      EXPECT_TRUE(std::isnan(r.reprojection_error_px));
    }
  }
}

// A point behind both cameras: the pixels of the lines through it (the rays' backward
// extensions meet there) -> kBehindCamera, with the point itself returned.
TEST(Triangulation, PointBehindCameraIsReported) {
  const auto& rig = nominalRig();
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  const Eigen::Vector3d X(0.05, 0.02, -1.0);
  const auto m1 = rig.left.project(-X);
  const auto m2 = rig.right.project(-(T_rl * X));
  ASSERT_TRUE(m1 && m2);
  for (const auto method : kMethods) {
    const auto r = lv::triangulate(rig, *m1, *m2, withMethod(method));
    EXPECT_EQ(r.status, lv::TriangulationStatus::kBehindCamera) << lv::toString(method);
    EXPECT_LE((r.p_left_m - X).norm(), 1e-9)
        << lv::toString(method) << " " << r.p_left_m.transpose();
    EXPECT_TRUE(std::isnan(r.reprojection_error_px));
    EXPECT_TRUE(r.covariance_m2.array().isNaN().all());
  }
}

TEST(Triangulation, InvalidInputIsReported) {
  const auto& rig = nominalRig();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto method : kMethods) {
    auto r = lv::triangulate(rig, {nan, 100}, {200, 100}, withMethod(method));
    EXPECT_EQ(r.status, lv::TriangulationStatus::kInvalidInput);
    EXPECT_TRUE(r.p_left_m.array().isNaN().all());
    r = lv::triangulate(rig, {300, 100}, {200, INFINITY}, withMethod(method));
    EXPECT_EQ(r.status, lv::TriangulationStatus::kInvalidInput);
  }
  lv::TriangulationOptions bad;
  bad.pixel_sigma_px = -1;
  std::string why;
  EXPECT_FALSE(bad.isValid(&why));
  EXPECT_NE(why.find("pixel_sigma_px"), std::string::npos);
  EXPECT_EQ(lv::triangulate(rig, {300, 100}, {200, 100}, bad).status,
            lv::TriangulationStatus::kInvalidInput);
}

// An undistortion that cannot converge: strong barrel distortion folds at r ~ 0.82
// (d(r a)/dr = 1 - 1.5 r^2 < 0 beyond), so a far corner pixel has no preimage.
TEST(Triangulation, UndistortFailureIsReported) {
  lm::Distortion strong;
  strong.k1 = -0.5;
  const lm::PinholeCamera cam(640, 480, 300, 300, 319.5, 239.5, strong);
  lm::StereoRig rig{cam, cam, Eigen::Isometry3d::Identity()};
  rig.T_left_right.translation() = Eigen::Vector3d(0.3, 0, 0);
  const auto r = lv::triangulate(rig, {-2000, -2000}, {200, 100});
  EXPECT_EQ(r.status, lv::TriangulationStatus::kUndistortFailed);
}

// The batch gives exactly triangulate()'s results, and reuses the output buffer.
TEST(Triangulation, BatchMatchesSingleAndReusesBuffer) {
  const auto& rig = nominalRig();
  auto rng = linework::testing::rng(7);
  const int n = linework::testing::trials(300);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<Eigen::Vector4d> pairs;
  std::vector<Eigen::Vector2d> left, right;
  for (int i = 0; i < n; ++i) {
    const Sample s = drawSample(rng, rig, 0.5, 5.0);
    left.push_back(s.m1 + Eigen::Vector2d(noise(rng), noise(rng)));
    right.push_back(s.m2 + Eigen::Vector2d(noise(rng), noise(rng)));
    pairs.emplace_back(left.back().x(), left.back().y(), right.back().x(), right.back().y());
  }
  std::vector<lv::TriangulatedPoint> out, out2;
  for (const auto method : kMethods) {
    const auto options = withMethod(method);
    lv::triangulateBatch(rig, pairs, options, out);
    const auto* data = out.data();
    lv::triangulateBatch(rig, pairs, options, out);
    EXPECT_EQ(out.data(), data) << "buffer reallocated";
    lv::triangulateBatch(rig, left, right, options, out2);
    ASSERT_EQ(out.size(), pairs.size());
    ASSERT_EQ(out2.size(), pairs.size());
    for (int i = 0; i < n; ++i) {
      const auto single = lv::triangulate(rig, left[i], right[i], options);
      EXPECT_EQ(out[i].status, single.status);
      EXPECT_EQ(out2[i].status, single.status);
      if (single.ok()) {
        EXPECT_EQ(out[i].p_left_m, single.p_left_m);
        EXPECT_EQ(out2[i].p_left_m, single.p_left_m);
        EXPECT_EQ(out[i].covariance_m2, single.covariance_m2);
      }
    }
  }
  left.pop_back();
  lv::triangulateBatch(rig, left, right, {}, out2);
  ASSERT_EQ(out2.size(), right.size());
  EXPECT_EQ(out2.front().status, lv::TriangulationStatus::kInvalidInput);
}

// niter2 alone (no Gauss-Newton polish). Without distortion and with fx = fy, normalized
// coordinates are raw pixels up to the scale f, so niter2's optimum IS the raw-pixel
// optimum: the polish must then move the point by ~nothing. Lindstrom reports niter2's
// error relative to the exact (Hartley-Sturm) optimum at ~1e-10 relative for such noise,
// i.e. ~1e-10 m at 1 m: 1e-8 m allowed. (With the nominal k1 = -0.05 the two optima differ
// by up to ~0.2 mm through the change of metric, which is why kOptimal polishes.) A wrong
// niter2 update would miss by about the noise-induced error, ~3 mm.
TEST(Triangulation, Niter2AloneIsOptimalWithoutDistortion) {
  const auto& nominal = nominalRig();
  const lm::PinholeCamera cam(640, 480, nominal.left.fx(), nominal.left.fx(), 319.5, 239.5);
  const lm::StereoRig rig{cam, cam, nominal.T_left_right};
  auto rng = linework::testing::rng(11);
  const int n = linework::testing::trials(500);
  std::normal_distribution<double> noise(0.0, 0.3);
  lv::TriangulationOptions plain = withMethod(lv::TriangulationMethod::kOptimal);
  plain.max_refine_iterations = 0;
  const lv::TriangulationOptions polished = withMethod(lv::TriangulationMethod::kOptimal);
  double max_diff = 0;
  for (int i = 0; i < n; ++i) {
    const Sample s = drawSample(rng, rig, 0.8, 1.2);
    const auto exact = lv::triangulate(rig, s.m1, s.m2, plain);
    ASSERT_TRUE(exact.ok());
    EXPECT_LE((exact.p_left_m - s.p_left).norm(), 1e-9 * s.p_left.norm());
    const Eigen::Vector2d m1 = s.m1 + Eigen::Vector2d(noise(rng), noise(rng));
    const Eigen::Vector2d m2 = s.m2 + Eigen::Vector2d(noise(rng), noise(rng));
    const auto a = lv::triangulate(rig, m1, m2, plain);
    const auto b = lv::triangulate(rig, m1, m2, polished);
    ASSERT_TRUE(a.ok() && b.ok());
    max_diff = std::max(max_diff, (a.p_left_m - b.p_left_m).norm());
    EXPECT_LE(b.reprojection_error_px, a.reprojection_error_px + 1e-12);
  }
  std::printf("max |niter2 - polished| without distortion = %.3g m\n", max_diff);
  EXPECT_LE(max_diff, 1e-8);
}
