// Tests of stereo rectification (calibration/rectification.hpp): exact row alignment of
// projected points, and on a rendered stereo pair of a chessboard (sim TargetRenderer)
// the detected corners of the rectified images on the same rows.
//
// Tolerances. Projected points: rectification is exact geometry (Newton undistortion to
// 1e-9 px, a few 3x3 products), so the vertical disparity is < 1e-6 px. Rendered pair:
// the reference detector finds corners of these renders to sigma_d ~ 0.05 px per
// coordinate (sim targets_test; measured again here on the raw images), so the vertical
// disparity of two independent detections has sigma sqrt(2) sigma_d; the rectified images
// are resampled once more (bilinear, float maps: <= ~0.02 px), so we accept
// 3 sqrt(2) sigma_d + 0.05 px rms. A rig rotated by 0.3 deg about its baseline-normal
// axis must show ~ f 0.3 deg = 2.9 px of vertical disparity: we require > 1.5 px.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <support/property.hpp>

#include <linework/calibration/calibration_file.hpp>
#include <linework/calibration/rectification.hpp>
#include <linework/calibration/targets.hpp>
#include <linework/models/pose.hpp>
#include <linework/sim/targets.hpp>

namespace lc = linework::calibration;
namespace lm = linework::models;
namespace ls = linework::sim;
using linework::testing::replay;
using linework::testing::uniform;
using ::testing::HasSubstr;

namespace {

constexpr double kDeg = M_PI / 180.0;

lm::StereoRig lw6Rig() {
  return lc::readStereoCalibration("models/robots/lw6_boom/stereo.yaml").rig;
}

/// A rig whose right camera is also rotated and offset, so rectification has work to do.
lm::StereoRig skewedRig() {
  lm::StereoRig rig = lw6Rig();
  rig.T_left_right = lm::fromRotationVector(Eigen::Vector3d(0.3, 0.01, -0.005),
                                            Eigen::Vector3d(0.02, -0.03, 0.015));
  return rig;
}

/// The calibration module's chessboard detector: the corners, or none when not found.
std::vector<Eigen::Vector2d> detectCorners(const lm::Image& image, const ls::ChessboardSpec& spec) {
  lc::TargetSpec target;
  target.kind = lc::TargetKind::kChessboard;
  target.cols = spec.inner_cols;
  target.rows = spec.inner_rows;
  target.size_m = spec.square_m;
  const lc::TargetDetection d = lc::detectTarget(image, target);
  return d.found ? d.pixels : std::vector<Eigen::Vector2d>{};
}

/// Detected corners matched to the nearest expected point (detector order is ambiguous).
std::vector<Eigen::Vector2d> matchTo(const std::vector<Eigen::Vector2d>& found,
                                     const std::vector<Eigen::Vector2d>& expected) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& e : expected) {
    Eigen::Vector2d best = found.front();
    for (const auto& f : found) {
      if ((f - e).norm() < (best - e).norm()) best = f;
    }
    out.push_back(best);
  }
  return out;
}

double rms(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]).squaredNorm();
  return std::sqrt(s / (2.0 * a.size()));  // per coordinate
}

}  // namespace

TEST(Rectification, ProjectedPointsLandOnTheSameRow) {
  auto rng = linework::testing::rng();
  for (const lm::StereoRig& rig : {lw6Rig(), skewedRig()}) {
    const lc::StereoRectifier rectifier(rig);
    std::vector<Eigen::Vector2d> left, right;
    const int n = linework::testing::trials(500);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p(uniform(rng, -0.5, 0.8), uniform(rng, -0.4, 0.4),
                              uniform(rng, 1.0, 4.0));
      const auto l = rig.left.project(p);
      const auto r = rig.right.project(rig.T_right_left() * p);
      if (!l || !r || !rig.left.inImage(*l) || !rig.right.inImage(*r)) continue;
      left.push_back(*l);
      right.push_back(*r);
      // Triangulating with the rectified rig gives the point in the rectified left frame.
      const auto lr = rectifier.rectifyLeftPixel(*l);
      const auto rr = rectifier.rectifyRightPixel(*r);
      ASSERT_TRUE(lr && rr);
      const double disparity = lr->x() - rr->x();
      const Eigen::Vector3d p_rect = rectifier.rectification().R1 * p;
      const double baseline = rectifier.rectifiedRig().baselineMetres();
      EXPECT_NEAR(disparity, rectifier.rectifiedRig().left.fx() * baseline / p_rect.z(), 1e-6)
          << replay();
    }
    ASSERT_GT(left.size(), 100u);
    const lc::RectifiedPairCheck check = lc::checkRectifiedPairs(rig, left, right);
    EXPECT_EQ(check.points, int(left.size()));
    EXPECT_EQ(check.rejected, 0);
    EXPECT_LT(check.epipolar_rms_px, 1e-6);
    EXPECT_LT(check.max_px, 1e-6);
    EXPECT_THAT(check.report(), HasSubstr("epipolar error after rectification"));
  }
}

TEST(Rectification, RenderedPairDetectsOnTheSameRows) {
  const lm::StereoRig rig = skewedRig();
  ls::ChessboardSpec spec;  // 9 x 6, 40 mm
  const ls::TargetGeometry g = ls::chessboardGeometry(spec);
  const auto renderer = std::make_unique<ls::TargetRenderer>(ls::chessboardTexture(spec, 4000.0));
  const lc::StereoRectifier rectifier(rig);
  // Board ~0.9 m ahead, between the cameras, tilted 20 deg.
  Eigen::Isometry3d T_left_target = Eigen::Isometry3d::Identity();
  T_left_target.linear() = (Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                               .toRotationMatrix();
  T_left_target.translation() =
      Eigen::Vector3d(0.15, 0, 0.9) - T_left_target.linear() * Eigen::Vector3d(0.16, 0.1, 0);
  const Eigen::Isometry3d T_right_target = rig.T_right_left() * T_left_target;
  ASSERT_TRUE(ls::targetInView(g, rig.left, T_left_target, 10));
  ASSERT_TRUE(ls::targetInView(g, rig.right, T_right_target, 10));

  lm::Image left, right;
  ASSERT_EQ(renderer->render(rig.left, T_left_target, left), ls::RenderStatus::kOk)
      << renderer->lastError();
  ASSERT_EQ(renderer->render(rig.right, T_right_target, right), ls::RenderStatus::kOk)
      << renderer->lastError();
  std::vector<Eigen::Vector2d> truth_l, truth_r;
  for (const auto& p : g.points) {
    truth_l.push_back(*rig.left.project(T_left_target * p.p_target_m));
    truth_r.push_back(*rig.right.project(T_right_target * p.p_target_m));
  }
  const auto raw_l = detectCorners(left, spec);
  const auto raw_r = detectCorners(right, spec);
  ASSERT_EQ(raw_l.size(), g.points.size());
  ASSERT_EQ(raw_r.size(), g.points.size());
  const auto det_l = matchTo(raw_l, truth_l), det_r = matchTo(raw_r, truth_r);
  const double sigma_d = std::max(rms(det_l, truth_l), rms(det_r, truth_r));
  std::printf("raw detection error %.3f px per coordinate\n", sigma_d);
  ASSERT_LT(sigma_d, 0.1);
  const double tolerance = 3 * std::sqrt(2.0) * sigma_d + 0.05;

  // Raw corners through the point mapping.
  const lc::RectifiedPairCheck raw_check = rectifier.check(det_l, det_r);
  std::printf("%s\n", raw_check.report().c_str());
  EXPECT_EQ(raw_check.points, int(g.points.size()));
  EXPECT_LT(raw_check.epipolar_rms_px, tolerance);

  // Rectified images: detect again, rows must agree.
  lm::Image left_rect, right_rect;
  std::string why;
  ASSERT_TRUE(rectifier.rectify(left, right, left_rect, right_rect, &why)) << why;
  ASSERT_EQ(left_rect.width, 640);
  const auto rect_l = detectCorners(left_rect, spec);
  const auto rect_r = detectCorners(right_rect, spec);
  ASSERT_EQ(rect_l.size(), g.points.size());
  ASSERT_EQ(rect_r.size(), g.points.size());
  std::vector<Eigen::Vector2d> expect_l, expect_r;
  for (std::size_t i = 0; i < truth_l.size(); ++i) {
    expect_l.push_back(*rectifier.rectifyLeftPixel(truth_l[i]));
    expect_r.push_back(*rectifier.rectifyRightPixel(truth_r[i]));
  }
  const auto m_l = matchTo(rect_l, expect_l), m_r = matchTo(rect_r, expect_r);
  // The rectified images show the corners where the point mapping puts them.
  EXPECT_LT(rms(m_l, expect_l), tolerance);
  EXPECT_LT(rms(m_r, expect_r), tolerance);
  double s = 0;
  for (std::size_t i = 0; i < m_l.size(); ++i) s += std::pow(m_l[i].y() - m_r[i].y(), 2);
  const double rect_rms = std::sqrt(s / m_l.size());
  std::printf("rectified images: vertical disparity %.3f px rms (tolerance %.3f)\n", rect_rms,
              tolerance);
  EXPECT_LT(rect_rms, tolerance);

  // A wrong rig (0.3 deg about the left camera's x axis) shows in the check.
  lm::StereoRig wrong = rig;
  wrong.T_left_right =
      wrong.T_left_right *
      lm::fromRotationVector(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.3 * kDeg, 0, 0));
  EXPECT_GT(lc::checkRectifiedPairs(wrong, det_l, det_r).epipolar_rms_px, 1.5);
}

TEST(Rectification, BadInputSaysWhat) {
  const lc::StereoRectifier rectifier(lw6Rig());
  lm::Image small{320, 240, 1, std::vector<std::uint8_t>(320 * 240), 0.0};
  lm::Image ok{640, 480, 1, std::vector<std::uint8_t>(640 * 480), 0.0};
  lm::Image out_l, out_r;
  std::string why;
  EXPECT_FALSE(rectifier.rectify(small, ok, out_l, out_r, &why));
  EXPECT_EQ(why, "rectify: left image is 320x240, the rig's cameras are 640x480");
  lm::Image two{640, 480, 2, std::vector<std::uint8_t>(640 * 480 * 2), 0.0};
  EXPECT_FALSE(rectifier.rectify(ok, two, out_l, out_r, &why));
  EXPECT_EQ(why, "rectify: right image has 2 channels (1 or 3 supported)");
  EXPECT_TRUE(rectifier.rectify(ok, ok, out_l, out_r, &why));
  // RGB works too; the outputs keep the input's layout.
  lm::Image rgb{640, 480, 3, std::vector<std::uint8_t>(640 * 480 * 3, 200), 0.0};
  ASSERT_TRUE(rectifier.rectify(rgb, rgb, out_l, out_r, &why)) << why;
  EXPECT_EQ(out_l.channels, 3);
  EXPECT_EQ(out_r.data.size(), rgb.data.size());
  // The image centre maps to a source pixel inside the image: it keeps the input's grey.
  EXPECT_EQ(out_l.data[(240 * 640 + 320) * 3 + 1], 200);
  try {
    rectifier.check({Eigen::Vector2d(1, 1)}, {});
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("1 left pixels but 0 right pixels"));
  }
  lm::StereoRig zero = lw6Rig();
  zero.T_left_right = Eigen::Isometry3d::Identity();
  try {
    lc::StereoRectifier bad(zero);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("zero baseline"));
  }
}
