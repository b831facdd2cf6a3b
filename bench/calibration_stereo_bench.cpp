// Stereo calibration accuracy benchmark (prints figures, never fails on time):
//  1. Monte-Carlo over >= 20 seeds (LINEWORK_TRIALS, default 24) of exact projections with
//     sigma = 0.2 px noise: spread of the estimates / reported standard deviation for fx,
//     fy, cx, cy of both cameras and the baseline (issue 4: ratio in [0.7, 1.4]).
//  2. Images rendered by the simulator (20 pairs, sigma = 0.2 px added to the detected
//     corners): errors against the truth, in % and in reported standard deviations.
//  3. On the same detections, Linework's calibrateStereo against OpenCV's stereoCalibrate
//     (CALIB_USE_INTRINSIC_GUESS after calibrateCamera, all parameters free): RMS by the
//     same definition and wall time.
// Scene: tests/calibration/stereo_scene.hpp.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "calibration/stereo_scene.hpp"
#include "support/property.hpp"

namespace lc = linework::calibration;
namespace lm = linework::models;
namespace lt = linework::testing;

namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;
const char* kNames[9] = {"fx_L", "fy_L", "cx_L", "cy_L",    "fx_R",
                         "fy_R", "cx_R", "cy_R", "baseline"};

Vec9 params(const lc::CalibrationResult& r) {
  Vec9 p;
  p << r.cameras[0].intrinsics().head<4>(), r.cameras[1].intrinsics().head<4>(), r.baseline_m;
  return p;
}
Vec9 stdDevs(const lc::CalibrationResult& r) {
  Vec9 p;
  p << r.camera_results[0].std_dev.head<4>(), r.camera_results[1].std_dev.head<4>(),
      r.baseline_std_m;
  return p;
}
Vec9 truthOf(const lm::StereoRig& rig) {
  Vec9 p;
  p << rig.left.intrinsics().head<4>(), rig.right.intrinsics().head<4>(), rig.baselineMetres();
  return p;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void compare(const char* label, const std::vector<lc::CalibrationView>& views,
             const lc::CalibrationOptions& options) {
  lc::CalibrationOptions o = options;
  o.cross_validation_folds = 0;
  auto t0 = std::chrono::steady_clock::now();
  const auto ours = lc::calibrateStereo(views, lt::sceneTarget(), o);
  const double t_ours = seconds(t0);
  t0 = std::chrono::steady_clock::now();
  const auto cv = lc::calibrateStereoOpenCv(views, lt::sceneTarget(), options);
  const double t_cv = seconds(t0);
  std::printf(
      "%-34s Linework rms %.6f px (%.2f s, incl. OpenCV init and covariance) | OpenCV "
      "stereoCalibrate rms %.6f px (reports %.6f) (%.2f s) | Linework <= OpenCV: %s\n",
      label, ours.rms_px, t_ours, cv.rms_px, cv.opencv_reported_rms_px, t_cv,
      ours.rms_px <= cv.rms_px + 1e-9 ? "yes" : "NO");
}

}  // namespace

int main() {
  const lm::StereoRig rig = lt::trueRig();
  const lc::CalibrationOptions options = lt::sceneOptions();
  std::printf("truth: %dx%d, fx_L %.1f, baseline %.4f m; model k1 k2 (k3, p1, p2 held at 0)\n",
              rig.left.width(), rig.left.height(), rig.left.fx(), rig.baselineMetres());

  // 1. Monte-Carlo.
  const int n = lt::trials(24);
  const auto poses = lt::scenePoses(rig, 20, 3);
  std::vector<Vec9> est;
  Vec9 sd_mean = Vec9::Zero();
  lc::CalibrationOptions mc = options;
  mc.cross_validation_folds = 0;
  double z2 = 0;
  const auto t_mc = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) {
    const auto views = lt::syntheticViews(rig, poses, 0.2, 1000 + k);
    const auto r = lc::calibrateStereo(views, lt::sceneTarget(), mc);
    est.push_back(params(r));
    sd_mean += stdDevs(r) / n;
    z2 += (params(r) - truthOf(rig)).cwiseQuotient(stdDevs(r)).squaredNorm();
  }
  Vec9 mean = Vec9::Zero();
  for (const auto& e : est) mean += e / n;
  std::printf("\n1. Monte-Carlo: %d seeds, %zu pairs, exact corners + N(0, 0.2^2) px (%.1f s)\n", n,
              poses.size(), seconds(t_mc));
  std::printf("   %-8s %12s %12s %12s %8s\n", "param", "bias", "MC spread", "reported sd", "ratio");
  for (int i = 0; i < 9; ++i) {
    double var = 0;
    for (const auto& e : est) var += (e[i] - mean[i]) * (e[i] - mean[i]) / (n - 1);
    std::printf("   %-8s %12.6f %12.6f %12.6f %8.2f\n", kNames[i], mean[i] - truthOf(rig)[i],
                std::sqrt(var), sd_mean[i], std::sqrt(var) / sd_mean[i]);
  }
  std::printf("   pooled rms of (estimate - truth) / reported sd: %.3f (1 expected)\n",
              std::sqrt(z2 / (9.0 * n)));

  // 2. Rendered images.
  const auto t_render = std::chrono::steady_clock::now();
  int missed = 0;
  const auto rendered = lt::renderedViews(rig, lt::scenePoses(rig, 20, 7), 0.2, 41, &missed);
  std::printf("\n2. Rendered: %zu pairs detected (%d not), %.1f s to render and detect\n",
              rendered.size(), missed, seconds(t_render));
  const auto r = lc::calibrateStereo(rendered, lt::sceneTarget(), options);
  const Vec9 e = params(r), s = stdDevs(r), t = truthOf(rig);
  for (int i = 0; i < 9; ++i) {
    std::printf("   %-8s err %+10.5f (%.4f%%, %+.2f sd)\n", kNames[i], e[i] - t[i],
                100 * std::abs(e[i] - t[i]) / t[i], (e[i] - t[i]) / s[i]);
  }
  std::printf(
      "   rms %.4f px, sigma %.4f px, cross-validation %.4f px, transfer %.4f px, "
      "epipolar %.4f px; %s\n",
      r.rms_px, r.sigma_px, r.cross_validation_px, r.cross_validation_transfer_px,
      r.epipolar_rms_px, r.summary.report().c_str());

  // 3. Against OpenCV on the same detections.
  std::printf("\n3. Linework vs cv::stereoCalibrate on the same detections\n");
  compare("rendered, k1 k2 model", rendered, options);
  lc::CalibrationOptions full;
  compare("rendered, full 5-term model", rendered, full);
  compare("synthetic seed 1000, k1 k2 model", lt::syntheticViews(rig, poses, 0.2, 1000), options);
  return 0;
}
