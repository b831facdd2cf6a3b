// Real circle-grid images: the four photographs of ViSP's 6 x 6 dot grid that Debian ships
// in visp-images-data (ViSP-images/calibration/grid36-0{1..4}.pgm, a 640 x 480 camera;
// the grid of ViSP-images/calibration/grid2d.fig: centres 0.03 m apart, as ViSP's
// calibrate2dGrid example says, and dots 2/3 of the spacing across, 0.02 m, from the
// figure's 1350-unit spacing and 900-unit diameter).
//
// Linework's mono calibration (calibrateMono: OpenCV's initialisation, then the blob
// centres corrected for the perspective bias of a circle's centroid, then Ceres on the
// same reprojection model) against cv::calibrateCamera alone on the same raw detections
// (the same 5-coefficient model, no flags). Both RMS figures are the root mean square of
// the residual vector norms over all points (cv::calibrateCamera's returned value is this
// definition), so they compare directly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <string>
#include <vector>

#include <linework/calibration/stereo_calibration.hpp>
#include <linework/calibration/targets.hpp>

namespace lc = linework::calibration;
namespace fs = std::filesystem;

namespace {

const fs::path kImages = "/usr/share/visp-images-data/ViSP-images/calibration";
const char* kTarget = "circles:6x6:0.03:0.02";

std::vector<lc::CalibrationView> detectViews(const lc::TargetSpec& target) {
  std::vector<lc::CalibrationView> views;
  for (int k = 1; k <= 4; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "grid36-%02d.pgm", k);
    lc::CalibrationView view;
    view.name = name;
    view.left = lc::detectTarget(lc::readGrayImage((kImages / name).string()), target);
    views.push_back(view);
  }
  return views;
}

struct OpenCvMono {
  double rms_px = 0;
  cv::Matx33d K;
};

/// cv::calibrateCamera alone on the raw detections.
OpenCvMono calibrateWithOpenCv(const std::vector<lc::CalibrationView>& views,
                               const lc::TargetSpec& target) {
  const std::vector<Eigen::Vector3d> board = lc::targetPoints(target);
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const auto& v : views) {
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img;
    for (std::size_t i = 0; i < v.left.ids.size(); ++i) {
      const Eigen::Vector3d& p = board[v.left.ids[i]];
      obj.emplace_back(p.x(), p.y(), p.z());
      img.emplace_back(v.left.pixels[i].x(), v.left.pixels[i].y());
    }
    object_points.push_back(obj);
    image_points.push_back(img);
  }
  OpenCvMono out;
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  out.rms_px = cv::calibrateCamera(object_points, image_points,
                                   cv::Size(views[0].left.image_width, views[0].left.image_height),
                                   K, dist, rvecs, tvecs);
  out.K = K;
  return out;
}

}  // namespace

TEST(VispCircleGrid, RmsNoWorseThanOpenCvOnTheSameDetections) {
  if (!fs::exists(kImages / "grid36-01.pgm")) {
    GTEST_SKIP() << kImages << " is missing: scripts/install-deps.sh installs visp-images-data";
  }
  const lc::TargetSpec target = lc::parseTargetSpec(kTarget);
  const std::vector<lc::CalibrationView> views = detectViews(target);
  for (const auto& v : views) {
    ASSERT_TRUE(v.left.found) << v.name << ": " << v.left.message;
    EXPECT_EQ(v.left.ids.size(), 36u) << v.name;
  }
  const OpenCvMono cv_mono = calibrateWithOpenCv(views, target);

  lc::CalibrationOptions options;
  options.cross_validation_folds = 0;  // 4 views: nothing to hold out
  const lc::CalibrationResult r = lc::calibrateMono(views, target, options);
  ASSERT_TRUE(r.summary.ok()) << r.summary.report();
  const auto& cam = r.cameras[0];
  const auto& sd = r.camera_results[0].std_dev;
  std::printf(
      "linework rms %.4f px (fx %.2f +- %.2f, fy %.2f +- %.2f, cx %.2f +- %.2f, cy %.2f +- %.2f; "
      "largest centre correction %.3f px)\nopencv   rms %.4f px (fx %.2f, fy %.2f, cx %.2f, cy "
      "%.2f)\n",
      r.rms_px, cam.fx(), sd[0], cam.fy(), sd[1], cam.cx(), sd[2], cam.cy(), sd[3],
      r.circle_centre_offset_max_px, cv_mono.rms_px, cv_mono.K(0, 0), cv_mono.K(1, 1),
      cv_mono.K(0, 2), cv_mono.K(1, 2));

  EXPECT_EQ(r.per_view.size(), 4u);
  EXPECT_TRUE(r.views_rejected.empty());
  // The criterion: no worse than OpenCV's RMS. The 1e-6 px allows for the two
  // solvers' stopping tolerances only.
  EXPECT_LE(r.rms_px, cv_mono.rms_px + 1e-6);
  // The same camera: the centre correction moves a point by at most the offset printed
  // (0.64 px at the most tilted view), a small fraction of the spread of 144 points, so
  // the intrinsics agree with OpenCV's within 3 of Linework's standard deviations (a
  // difference of two estimates from nearly the same data; 3 sigma leaves room for the
  // correlated shift the correction causes).
  EXPECT_NEAR(cam.fx(), cv_mono.K(0, 0), 3 * sd[0]);
  EXPECT_NEAR(cam.fy(), cv_mono.K(1, 1), 3 * sd[1]);
  EXPECT_NEAR(cam.cx(), cv_mono.K(0, 2), 3 * sd[2]);
  EXPECT_NEAR(cam.cy(), cv_mono.K(1, 2), 3 * sd[3]);
}
