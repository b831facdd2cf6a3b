// vision/bolt_features.hpp: the held bolt measured in a synthetic stereo pair whose
// silhouette is computed exactly (ray against the chamfered cylinder, 4 x 4 samples per
// pixel), option and input validation by their texts, and lost frames as statuses.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <linework/vision/bolt_features.hpp>

namespace lw = linework;
using lw::vision::BoltMeasureStatus;

namespace {

const lw::vision::BoltShape kShape{0.008, 0.0015};

lw::models::StereoRig testRig() {
  const lw::models::PinholeCamera cam(640, 480, 554.0, 554.0, 319.5, 239.5);
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  T_left_right.translation() = Eigen::Vector3d(0.3, 0, 0);
  return {cam, cam, T_left_right};
}

/// The bolt 1.5 m in front of the rig, its axis tilted across the image and in depth.
Eigen::Isometry3d boltPose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.15, 0.02, 1.5);
  return T;
}

/// Does the ray x = s * r (camera frame) hit the bolt (tip frame T_cam_tip, the shank from
/// z = -length to -chamfer at radius R, the chamfer's cone up to the tip face at R - c)?
bool hits(const Eigen::Vector3d& r, const Eigen::Isometry3d& T_cam_tip, double length_m) {
  const Eigen::Isometry3d T_tip_cam = T_cam_tip.inverse();
  const Eigen::Vector3d o = T_tip_cam.translation(), d = T_tip_cam.linear() * r;
  // Sample the ray where it crosses the bolt's bounding cylinder's length.
  const double R = kShape.shank_radius_m, c = kShape.chamfer_m;
  const double s_mid = -(o.head<2>().dot(d.head<2>())) / d.head<2>().squaredNorm();
  for (int i = -200; i <= 200; ++i) {
    const double s = s_mid + i * 1e-4;
    const Eigen::Vector3d p = o + s * d;
    if (p.z() > 0 || p.z() < -length_m) continue;
    const double profile = p.z() > -c ? R - c - p.z() : R;  // 45 deg: R at -c, R - c at 0
    if (p.head<2>().norm() <= profile) return true;
  }
  return false;
}

/// Grey 90 background, bolt 170, 4 x 4 samples per pixel, Gaussian noise sigma.
lw::models::Image renderBolt(const lw::models::PinholeCamera& cam,
                             const Eigen::Isometry3d& T_cam_tip, double noise_sigma,
                             std::mt19937_64& rng) {
  lw::models::Image im;
  im.width = cam.width();
  im.height = cam.height();
  im.channels = 1;
  im.data.assign(size_t(im.width) * im.height, 90);
  const Eigen::Vector2d tip = *cam.project(T_cam_tip.translation());
  std::normal_distribution<double> n(0.0, noise_sigma);
  for (int v = int(tip.y()) - 40; v <= int(tip.y()) + 40; ++v) {
    for (int u = int(tip.x()) - 40; u <= int(tip.x()) + 40; ++u) {
      int covered = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
          const Eigen::Vector3d r((u - 0.375 + 0.25 * a - cam.cx()) / cam.fx(),
                                  (v - 0.375 + 0.25 * b - cam.cy()) / cam.fy(), 1.0);
          covered += hits(r, T_cam_tip, 0.06);
        }
      const double g = 90 + 80.0 * covered / 16.0 + (noise_sigma > 0 ? n(rng) : 0.0);
      im.data[size_t(v) * im.width + u] = std::uint8_t(std::clamp(std::lround(g), 0L, 255L));
    }
  }
  return im;
}

lw::models::StereoFrame renderPair(const Eigen::Isometry3d& T_left_tip, double noise_sigma,
                                   std::uint64_t seed = 1) {
  const lw::models::StereoRig rig = testRig();
  std::mt19937_64 rng(seed);
  lw::models::StereoFrame f;
  f.left = renderBolt(rig.left, T_left_tip, noise_sigma, rng);
  f.right = renderBolt(rig.right, rig.T_right_left() * T_left_tip, noise_sigma, rng);
  return f;
}

/// The bolt's true image axis in one camera: the projected tip, the unit direction from a
/// point 20 mm behind it to the tip, and its normal.
struct ImageAxis {
  Eigen::Vector2d tip, d, n;
};
ImageAxis trueImageAxis(const lw::models::PinholeCamera& cam, const Eigen::Isometry3d& T_cam_tip) {
  ImageAxis a;
  a.tip = *cam.project(T_cam_tip.translation());
  a.d = (a.tip - *cam.project(T_cam_tip * Eigen::Vector3d(0, 0, -0.02))).normalized();
  a.n = Eigen::Vector2d(-a.d.y(), a.d.x());
  return a;
}

}  // namespace

// The measured points against the true projection, from a prediction 3 mm and 1 deg off.
// Error budget per coordinate: the 4 x 4 coverage quantises an edge to 1/32 px; the
// parabola through gradient samples 0.25 px apart biases a peak by at most h / 4 = 0.06
// px; the two edges average into the axis and the tip's end offset is computed exactly at
// the (1 deg off) predicted pose (its change with 1 deg is ~0.02 px): 0.15 px for the tip.
// The tail point lies 50 mm (about 2.5 shank lengths used) behind: the direction error
// of lines fitted over the used ~9 px, 0.1 px at their ends, grows to ~0.3 px there.
TEST(BoltFeatures, SyntheticBoltIsMeasuredWithinTheBudget) {
  const lw::models::StereoRig rig = testRig();
  const Eigen::Isometry3d T_true = boltPose();
  const lw::models::StereoFrame frame = renderPair(T_true, 0.0);
  Eigen::Isometry3d T_pred = T_true;
  T_pred.translation() += Eigen::Vector3d(0.003, -0.002, 0.001);
  T_pred.linear() = Eigen::AngleAxisd(M_PI / 180, Eigen::Vector3d::UnitX()) * T_pred.linear();
  const lw::vision::BoltMeasurement m = lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05);
  ASSERT_TRUE(m.ok()) << m.message;
  const Eigen::Vector3d tail = T_true * Eigen::Vector3d(0, 0, -0.05);
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  const Eigen::Vector2d true_tip[2] = {*rig.left.project(T_true.translation()),
                                       *rig.right.project(T_rl * T_true.translation())};
  const Eigen::Vector2d true_tail[2] = {*rig.left.project(tail), *rig.right.project(T_rl * tail)};
  for (int c = 0; c < 2; ++c) {
    EXPECT_LT((m.points.tip_px[c] - true_tip[c]).norm(), 0.15) << "camera " << c;
    EXPECT_LT((m.points.tail_px[c] - true_tail[c]).norm(), 0.3) << "camera " << c;
    EXPECT_NEAR(m.fit[c].width_px, 2 * 0.008 * 554.0 / 1.5, 0.3) << "camera " << c;
  }
  // The axis in 3-D: within the tail's pixel budget over 50 mm at 1.5 m (0.3 px = 0.8 mm).
  EXPECT_LT(std::acos(std::min(1.0, m.axis_left.dot(T_true.linear().col(2)))), 0.0008 / 0.05);
}

TEST(BoltFeatures, NoBoltNearThePredictionIsNotFound) {
  const lw::models::StereoRig rig = testRig();
  lw::models::StereoFrame frame = renderPair(boltPose(), 0.0);
  Eigen::Isometry3d far = boltPose();
  far.translation() += Eigen::Vector3d(0.0, 0.12, 0.0);  // 44 px below: nothing there
  const lw::vision::BoltMeasurement m = lw::vision::measureBolt(frame, rig, far, kShape, 0.05);
  EXPECT_EQ(m.status, BoltMeasureStatus::kNotFound);
  EXPECT_EQ(m.message.rfind("bolt, left image: no bolt within 6 px of the prediction", 0), 0u)
      << m.message;
}

TEST(BoltFeatures, BadInputIsRefusedWithTheReason) {
  const lw::models::StereoRig rig = testRig();
  lw::models::StereoFrame frame = renderPair(boltPose(), 0.0);
  frame.right.width = 320;
  lw::vision::BoltMeasurement m = lw::vision::measureBolt(frame, rig, boltPose(), kShape, 0.05);
  EXPECT_EQ(m.status, BoltMeasureStatus::kInvalidInput);
  EXPECT_EQ(m.message, "bolt: the right image is 320 x 480 x 1, the rig's camera is 640 x 480");
  lw::vision::BoltMeasureOptions o;
  o.width_tolerance = 1.5;
  EXPECT_EQ(o.validate(), "BoltMeasureOptions: width_tolerance must be in (0, 1), got 1.50");
  m = lw::vision::measureBolt(renderPair(boltPose(), 0.0), rig, boltPose(), kShape, 0.05, o);
  EXPECT_EQ(m.status, BoltMeasureStatus::kInvalidInput);
  Eigen::Isometry3d behind = boltPose();
  behind.translation().z() = -1.0;
  m = lw::vision::measureBolt(renderPair(boltPose(), 0.0), rig, behind, kShape, 0.05);
  EXPECT_EQ(m.message,
            "bolt: the predicted bolt is not in front of the left camera, or is seen end-on");
}

TEST(BoltFeatures, ShapeComesFromTheRobotsHeldObject) {
  lw::models::RobotModel robot;
  robot.name = "r";
  try {
    (void)lw::vision::BoltShape::fromRobot(robot);
    FAIL() << "no held object accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "robot r: tool.held_object is missing");
  }
  robot.tool.held_object =
      lw::models::HeldObjectSpec{"bolt", "M16", "bolt", "bolt_tip", 0.016, 0.06, 0.0015};
  const lw::vision::BoltShape s = lw::vision::BoltShape::fromRobot(robot);
  EXPECT_DOUBLE_EQ(s.shank_radius_m, 0.008);
  EXPECT_DOUBLE_EQ(s.chamfer_m, 0.0015);
}

namespace {

/// A stereo camera that shows the synthetic bolt at `T_left_tip` (whole frames, stamped
/// `stamp_s`) and keeps the regions of interest it was given.
class SyntheticBoltCamera final : public lw::models::StereoCamera {
 public:
  Eigen::Isometry3d T_left_tip = boltPose();
  double stamp_s = 0.0;
  lw::models::PixelRegion regions[2];
  const lw::models::StereoRig& rig() const override { return rig_; }
  lw::models::DeviceStatus grab(lw::models::StereoFrame& frame) override {
    frame = renderPair(T_left_tip, 0.0);
    frame.index = index_++;
    frame.stamp_s = frame.left.stamp_s = frame.right.stamp_s = stamp_s;
    return lw::models::DeviceStatus::kOk;
  }
  lw::models::DeviceStatus setRegionsOfInterest(const lw::models::PixelRegion& left,
                                                const lw::models::PixelRegion& right) override {
    regions[0] = left, regions[1] = right;
    return lw::models::DeviceStatus::kOk;
  }
  std::string lastError() const override { return ""; }

 private:
  lw::models::StereoRig rig_ = testRig();
  std::int64_t index_ = 0;
};

bool holds(const lw::models::PixelRegion& r, const Eigen::Vector2d& px) {
  return px.x() >= r.x && px.y() >= r.y && px.x() < r.x + r.width && px.y() < r.y + r.height;
}

}  // namespace

// The source over a camera. The kinematic prediction is 20 mm off the true bolt, across
// its image axis (7.3 px at 1.5 m: inside the acquisition search of 14 px, outside what
// the tracking search of 2 px reaches, 2 + 1 px of offset and 1.5 px of edge window, even
// with a single edge); the first frame measures the bolt within the synthetic budget
// above (0.15 px at the tip) and the camera's regions move onto it. The arm then moves the
// bolt 30 mm across (11 px), the prediction moving with it (the same kinematic error): the
// correction of the last frame and the arm's motion fed forward put the 2 px search on it.
// Control: a source that has no correction (a fresh one searching 2 px) loses that frame.
// A bolt gone from view is a lost frame with the reason, a prediction that fails is a
// fault naming it, and stop() gives the camera its whole images back. A frame taken
// before start() (a camera's latency: the arm was elsewhere) is lost with the reason.
TEST(StereoBoltFeatures, FollowsTheBoltAndFeedsTheArmsMotionForward) {
  SyntheticBoltCamera camera;
  const lw::models::StereoRig rig = testRig();
  // Across the bolt's image axis: perpendicular to the axis and to the viewing ray.
  const Eigen::Vector3d across =
      boltPose().linear().col(2).cross(boltPose().translation()).normalized();
  const Eigen::Vector3d kinematic_error = 0.020 * across;
  Eigen::Vector3d arm_motion = Eigen::Vector3d::Zero();
  bool predict_fails = false;
  double now_s = 0.0;
  const auto predict = [&](Eigen::Isometry3d& T, double& stamp_s, std::string& why) {
    stamp_s = now_s;
    if (predict_fails) {
      why = "the arm's joints: read failed";
      return false;
    }
    T = camera.T_left_tip;
    T.translation() = boltPose().translation() + arm_motion + kinematic_error;
    return true;
  };
  lw::vision::StereoBoltFeaturesOptions options;
  options.measure.search_px = 2.0;
  options.acquire_search_px = 14.0;
  lw::vision::StereoBoltFeatures source(camera, rig, kShape, predict, options);
  EXPECT_EQ(source.sourceName(), "images");
  ASSERT_EQ(source.start(), lw::models::DeviceStatus::kOk) << source.lastError();
  const auto check = [&](const char* when) {
    lw::vision::BoltImagePoints points;
    ASSERT_EQ(source.measure(points), lw::models::DeviceStatus::kOk)
        << when << ": " << source.lastError();
    const Eigen::Vector3d tip = camera.T_left_tip.translation();
    const Eigen::Vector2d true_tip[2] = {*rig.left.project(tip),
                                         *rig.right.project(rig.T_right_left() * tip)};
    for (int c = 0; c < 2; ++c) {
      EXPECT_LT((points.tip_px[c] - true_tip[c]).norm(), 0.15) << when << ", camera " << c;
      EXPECT_TRUE(holds(camera.regions[c], true_tip[c])) << when << ", camera " << c;
    }
  };
  check("first frame");
  arm_motion = 0.03 * across;
  camera.T_left_tip.translation() = boltPose().translation() + arm_motion;
  check("after the arm moved");

  lw::vision::StereoBoltFeaturesOptions narrow = options;
  narrow.acquire_search_px = 2.0;
  lw::vision::StereoBoltFeatures uncorrected(camera, rig, kShape, predict, narrow);
  ASSERT_EQ(uncorrected.start(), lw::models::DeviceStatus::kOk);
  lw::vision::BoltImagePoints points;
  EXPECT_EQ(uncorrected.measure(points), lw::models::DeviceStatus::kNoData);

  camera.T_left_tip.translation().y() += 0.12;  // 44 px away: the bolt is not where predicted
  EXPECT_EQ(source.measure(points), lw::models::DeviceStatus::kNoData);
  EXPECT_EQ(source.lastError().rfind("bolt, left image: no bolt within 2 px of the prediction", 0),
            0u)
      << source.lastError();
  predict_fails = true;
  EXPECT_EQ(source.measure(points), lw::models::DeviceStatus::kFault);
  EXPECT_EQ(source.lastError(),
            "bolt features: no prediction of the bolt: the arm's joints: read failed");
  source.stop();
  EXPECT_TRUE(camera.regions[0].empty());
  EXPECT_TRUE(camera.regions[1].empty());

  predict_fails = false;
  camera.T_left_tip.translation() = boltPose().translation() + arm_motion;
  camera.stamp_s = 9.96;
  now_s = 10.0;
  ASSERT_EQ(source.start(), lw::models::DeviceStatus::kOk);
  EXPECT_EQ(source.measure(points), lw::models::DeviceStatus::kNoData);
  EXPECT_EQ(source.lastError(),
            "bolt features: the frame was taken 40 ms before the measurement started (a camera "
            "latency)");
  camera.stamp_s = 10.0;
  EXPECT_EQ(source.measure(points), lw::models::DeviceStatus::kOk) << source.lastError();
}

// Step 2b, the shank model, on the synthetic bolt (flat grey 170 on 90: the model's
// shading terms fit it with k1 = k2 = 0; the 4 x 4 coverage is a 1 px box blur, which
// with the bilinear sampling of the fit is sigma ~0.5 px against the held 0.45). Each
// image's axis line against the true projected axis, across it, at the tip and 10 px
// behind: the coverage quantises grey levels to 5 (80 / 16), 1.4 rms, over ~200 samples
// of 80 grey levels of contrast: ~0.01 px; 0.05 px allows the blur's shape mismatch.
TEST(BoltFeatures, ShankModelPutsTheAxisOnTheSyntheticBolt) {
  const lw::models::StereoRig rig = testRig();
  const Eigen::Isometry3d T_true = boltPose();
  const lw::models::StereoFrame frame = renderPair(T_true, 0.0);
  Eigen::Isometry3d T_pred = T_true;
  T_pred.translation() += Eigen::Vector3d(0.003, -0.002, 0.001);
  lw::vision::BoltMeasureOptions o;
  o.shank_model = true;
  const lw::vision::BoltMeasurement m =
      lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, o);
  ASSERT_TRUE(m.ok()) << m.message;
  const Eigen::Isometry3d T_cam[2] = {T_true, rig.T_right_left() * T_true};
  const lw::models::PinholeCamera* cams[2] = {&rig.left, &rig.right};
  for (int c = 0; c < 2; ++c) {
    const auto [tip, d, n] = trueImageAxis(*cams[c], T_cam[c]);
    const lw::vision::BoltImageFit& f = m.fit[c];
    EXPECT_GT(f.model_sections, 3) << "camera " << c;
    for (double s : {0.0, 10.0}) {
      const Eigen::Vector2d q = f.axis_point_px - s * f.axis_dir;
      EXPECT_LT(std::abs((q - tip).dot(n)), 0.05) << "camera " << c << ", " << s << " px back";
    }
  }
  o.max_model_rms = -1;
  EXPECT_EQ(o.validate(), "BoltMeasureOptions: max_model_rms must be > 0");
  o.max_model_rms = 6;
  o.shank_blur_px = 0;
  EXPECT_EQ(o.validate(), "BoltMeasureOptions: shank_blur_px must be > 0");
}

// A tip in front of a surface of its own grey: the synthetic pair with every pixel from
// 0.5 px behind the tip centre forward (along the image axis) painted the bolt's grey, so
// that the shank's end has no contrast in either image. Refused by default with the reason; with
// end_from_prediction the tip's place along the axis is the prediction's (here 2 mm
// ahead of the truth along the axis, 1 mm across it): the across error is the images'
// (the synthetic budget, 0.15 px), the along error the prediction's 2 mm (0.74 px at
// 1.5 m times the axis' projection, under 0.74 px + the across budget).
TEST(BoltFeatures, EndWithoutContrastTakesThePredictionsPlaceAlongTheAxis) {
  const lw::models::StereoRig rig = testRig();
  const Eigen::Isometry3d T_true = boltPose();
  lw::models::StereoFrame frame = renderPair(T_true, 0.0);
  const Eigen::Isometry3d T_cam[2] = {T_true, rig.T_right_left() * T_true};
  const lw::models::PinholeCamera* cams[2] = {&rig.left, &rig.right};
  lw::models::Image* images[2] = {&frame.left, &frame.right};
  Eigen::Vector2d true_tip[2], d[2], n[2];
  for (int c = 0; c < 2; ++c) {
    const ImageAxis a = trueImageAxis(*cams[c], T_cam[c]);
    true_tip[c] = a.tip, d[c] = a.d, n[c] = a.n;
    lw::models::Image& im = *images[c];
    for (int v = 0; v < im.height; ++v)
      for (int u = 0; u < im.width; ++u)
        if ((Eigen::Vector2d(u, v) - true_tip[c]).dot(d[c]) > -0.5 &&
            (Eigen::Vector2d(u, v) - true_tip[c]).norm() < 30)
          im.data[size_t(v) * im.width + u] = 170;
  }
  Eigen::Isometry3d T_pred = T_true;
  const Eigen::Vector3d axis = T_true.linear().col(2);
  const Eigen::Vector3d across = axis.cross(T_true.translation()).normalized();
  T_pred.translation() += 0.002 * axis + 0.001 * across;
  lw::vision::BoltMeasurement m = lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05);
  EXPECT_EQ(m.status, BoltMeasureStatus::kImplausible);
  EXPECT_EQ(m.message, "bolt: the end of the shank has no contrast in either image");
  lw::vision::BoltMeasureOptions o;
  o.end_from_prediction = true;
  m = lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, o);
  ASSERT_TRUE(m.ok()) << m.message;
  EXPECT_TRUE(m.end_predicted);
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector2d e = m.points.tip_px[c] - true_tip[c];
    EXPECT_LT(std::abs(e.dot(n[c])), 0.15) << "camera " << c;
    EXPECT_GT(e.dot(d[c]), 0.0) << "camera " << c;  // ahead, as the prediction
    EXPECT_LT(e.dot(d[c]), 0.002 * 554.0 / 1.5 + 0.15) << "camera " << c;
  }
  lw::vision::StereoBoltFeaturesOptions so;
  so.region_margin_px = -1;
  EXPECT_EQ(so.validate(), "StereoBoltFeaturesOptions: region_margin_px must be >= 0");
}

// One image takes another edge for the shank's end: the left image's background painted
// the bolt's grey for 4.2 px ahead of the tip centre and then dark, so its end is found
// ~1.8 px beyond the silhouette's (the search reaches 2 px beyond). The two ends disagree:
// refused with the reason; with end_from_prediction and the prediction 1 mm off, the right
// image's end (the one near the prediction) is taken. The right image, whose end it is,
// is held to the synthetic budget (0.15 px). The left tip comes from that end through the
// 3-D axis, with no second end to average with, and is not held to it (0.150 px measured
// here); what the test asserts for it is which end was taken: the fake one lies ~1.8 px
// ahead along the axis, so an error under half of that says it was not.
TEST(BoltFeatures, DisagreeingEndsKeepTheOneNearThePrediction) {
  const lw::models::StereoRig rig = testRig();
  const Eigen::Isometry3d T_true = boltPose();
  lw::models::StereoFrame frame = renderPair(T_true, 0.0);
  const auto [tip, d, n] = trueImageAxis(rig.left, T_true);
  for (int v = 0; v < frame.left.height; ++v)
    for (int u = 0; u < frame.left.width; ++u) {
      const Eigen::Vector2d q = Eigen::Vector2d(u, v) - tip;
      if (std::abs(q.dot(n)) > 8 || q.dot(d) < -0.5 || q.dot(d) > 12) continue;
      frame.left.data[size_t(v) * frame.left.width + u] = q.dot(d) < 4.2 ? 170 : 20;
    }
  Eigen::Isometry3d T_pred = T_true;
  T_pred.translation() += 0.001 * T_true.linear().col(2);
  lw::vision::BoltMeasurement m = lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05);
  EXPECT_EQ(m.status, BoltMeasureStatus::kImplausible);
  EXPECT_EQ(m.message.rfind("bolt: the two images put the tip ", 0), 0u) << m.message;
  lw::vision::BoltMeasureOptions o;
  o.end_from_prediction = true;
  m = lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, o);
  ASSERT_TRUE(m.ok()) << m.message;
  EXPECT_FALSE(m.end_predicted);
  const Eigen::Vector2d true_right = *rig.right.project(rig.T_right_left() * T_true.translation());
  EXPECT_LT((m.points.tip_px[1] - true_right).norm(), 0.15);
  EXPECT_LT((m.points.tip_px[0] - tip).norm(), 0.9);
}

namespace {

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

// Step 4b, the kinematic prior, on the synthetic pair with 1 grey level of noise. The
// measurement alone (no prior) is step 4's axis; with the prior its fit is a Gaussian
// posterior, so: with sigma 0 the result is step 4's exactly; with the true axis as prior
// (0.6 deg) the result lies within 3 of its own posterior sigmas of the truth, and that
// sigma is under the prior's (information only adds); with a prior 3 deg off in depth
// (about the image axis' normal in the image, which the images hardly see) the result
// stays nearer the prior than the images' own axis is to it (the images are weaker there)
// but is pulled off the prior towards them. Bad priors are refused by their text.
TEST(BoltFeatures, KinematicPriorHoldsTheAxisWhereTheImagesAreWeak) {
  const lw::models::StereoRig rig = testRig();
  const Eigen::Isometry3d T_true = boltPose();
  const lw::models::StereoFrame frame = renderPair(T_true, 1.0);
  Eigen::Isometry3d T_pred = T_true;
  T_pred.translation() += Eigen::Vector3d(0.002, -0.001, 0.001);
  const Eigen::Vector3d z_true = T_true.linear().col(2);
  const lw::vision::BoltMeasurement alone =
      lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05);
  ASSERT_TRUE(alone.ok()) << alone.message;

  lw::vision::BoltAxisPrior prior;
  prior.axis_left = z_true;
  prior.sigma_rad = 0.0;
  const lw::vision::BoltMeasurement off =
      lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, {}, prior);
  ASSERT_TRUE(off.ok()) << off.message;
  EXPECT_EQ(off.tip_left_m, alone.tip_left_m);
  EXPECT_EQ(off.axis_left, alone.axis_left);
  EXPECT_EQ(off.axis_sigma_rad, 0.0);

  prior.sigma_rad = 0.6 * M_PI / 180;
  const lw::vision::BoltMeasurement on =
      lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, {}, prior);
  ASSERT_TRUE(on.ok()) << on.message;
  EXPECT_GT(on.axis_sigma_rad, 0.0);
  EXPECT_LT(on.axis_sigma_rad, prior.sigma_rad);
  EXPECT_LT(angleBetween(on.axis_left, z_true), 3 * on.axis_sigma_rad);
  const double tip_sigma_m = std::sqrt(on.tip_covariance_left_m2.trace());
  EXPECT_GT(tip_sigma_m, 0.0);
  EXPECT_LT((on.tip_left_m - T_true.translation()).norm(), 3 * tip_sigma_m);

  // 3 deg in depth: about the axis normal to the bolt and to the left camera's ray.
  const Eigen::Vector3d in_depth = z_true.cross(T_true.translation()).normalized();
  prior.axis_left = Eigen::AngleAxisd(3 * M_PI / 180, in_depth) * z_true;
  const lw::vision::BoltMeasurement tilted =
      lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, {}, prior);
  ASSERT_TRUE(tilted.ok()) << tilted.message;
  const double to_prior = angleBetween(tilted.axis_left, prior.axis_left);
  EXPECT_GT(to_prior, 0.0);
  EXPECT_LT(to_prior, angleBetween(alone.axis_left, prior.axis_left));
  EXPECT_LT(angleBetween(tilted.axis_left, z_true), 3 * M_PI / 180);

  prior.axis_left = 2 * z_true;
  lw::vision::BoltMeasurement bad =
      lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, {}, prior);
  EXPECT_EQ(bad.status, BoltMeasureStatus::kInvalidInput);
  EXPECT_EQ(bad.message, "bolt: the axis prior needs a unit axis and a finite sigma_rad >= 0");
  prior.axis_left = z_true;
  prior.sigma_rad = -1;
  bad = lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, {}, prior);
  EXPECT_EQ(bad.status, BoltMeasureStatus::kInvalidInput);
  prior.sigma_rad = 0.01;
  prior.tip_sigma_m = -1;
  bad = lw::vision::measureBolt(frame, rig, T_pred, kShape, 0.05, {}, prior);
  EXPECT_EQ(bad.status, BoltMeasureStatus::kInvalidInput);
  EXPECT_EQ(bad.message, "bolt: the tip prior needs a finite place and a finite tip_sigma_m >= 0");
  lw::vision::BoltMeasureOptions o;
  o.axis_floor_px = 0;
  EXPECT_EQ(o.validate(), "BoltMeasureOptions: axis_floor_px must be > 0");
  lw::vision::StereoBoltFeaturesOptions so;
  so.axis_prior_sigma_rad = -0.1;
  EXPECT_EQ(so.validate(),
            "StereoBoltFeaturesOptions: axis_prior_sigma_rad must be finite and >= 0");
  so.axis_prior_sigma_rad = 0.01;
  so.tip_prior_sigma_m = NAN;
  EXPECT_EQ(so.validate(), "StereoBoltFeaturesOptions: tip_prior_sigma_m must be finite and >= 0");
  so.tip_prior_sigma_m = 0.03;
  so.lost_frames_before_search = 0;
  EXPECT_EQ(so.validate(), "StereoBoltFeaturesOptions: lost_frames_before_search must be >= 1");
}

// A lit limb in front of a background of its own grey: in the left image the background
// on the +n side of the true axis (beyond the silhouette) is painted `grey` (pixels the
// bolt partly covers mixed by their coverage). At 166 (4 grey levels of contrast
// against the bolt's 170: a blurred step's gradient peak under min_contrast 4) that edge has too
// few points and the axis comes from the other edge moved in by the predicted half-width: held to
// the synthetic budget (0.15 px; the half-width's error from the prediction's 1 mm of depth is
// 0.002 px); the right image keeps both edges. At 170 the other edge is not there at all, and the
// lone edge is refused with both reasons; with single_edge off the first is given.
TEST(BoltFeatures, ALimbWithoutContrastLeavesTheOtherEdge) {
  const lw::models::StereoRig rig = testRig();
  const Eigen::Isometry3d T_true = boltPose();
  const auto [tip, d, n] = trueImageAxis(rig.left, T_true);
  const auto paint = [&](double grey) {
    lw::models::StereoFrame frame = renderPair(T_true, 0.0);
    lw::models::Image& im = frame.left;
    for (int v = 0; v < im.height; ++v)
      for (int u = 0; u < im.width; ++u) {
        const Eigen::Vector2d q = Eigen::Vector2d(u, v) - tip;
        if (q.norm() > 40 || q.dot(n) <= 0) continue;
        std::uint8_t& g = im.data[size_t(v) * im.width + u];
        const double covered = (g - 90) / 80.0;  // noise-free: the coverage
        g = std::uint8_t(std::lround(170 * covered + grey * (1 - covered)));
      }
    return frame;
  };
  Eigen::Isometry3d T_pred = T_true;
  T_pred.translation() += Eigen::Vector3d(0.002, -0.001, 0.001);
  const Eigen::Vector2d true_tip[2] = {
      tip, *rig.right.project(rig.T_right_left() * T_true.translation())};

  lw::vision::BoltMeasurement m = lw::vision::measureBolt(paint(166), rig, T_pred, kShape, 0.05);
  ASSERT_TRUE(m.ok()) << m.message;
  EXPECT_NE(m.fit[0].single_edge, 0);
  EXPECT_EQ(m.fit[1].single_edge, 0);
  EXPECT_EQ(m.fit[0].width_px, 0.0);
  for (int c = 0; c < 2; ++c)
    EXPECT_LT((m.points.tip_px[c] - true_tip[c]).norm(), 0.15) << "camera " << c;

  m = lw::vision::measureBolt(paint(170), rig, T_pred, kShape, 0.05);
  EXPECT_EQ(m.status, BoltMeasureStatus::kImplausible);
  EXPECT_NE(m.message.find("bolt, left image: too few points on the "), std::string::npos)
      << m.message;
  EXPECT_NE(m.message.find(" grey levels per px at the shank's width (min_weak_edge_contrast "
                           "1.00)"),
            std::string::npos)
      << m.message;
  lw::vision::BoltMeasureOptions o;
  o.single_edge = false;
  m = lw::vision::measureBolt(paint(166), rig, T_pred, kShape, 0.05, o);
  EXPECT_EQ(m.status, BoltMeasureStatus::kImplausible);
  EXPECT_EQ(m.message.rfind("bolt, left image: too few points on the ", 0), 0u) << m.message;
  o.min_weak_edge_contrast = -1;
  EXPECT_EQ(o.validate(), "BoltMeasureOptions: min_weak_edge_contrast must be >= 0");
  o.min_weak_edge_contrast = 1;
  o.min_search_score = -1;
  EXPECT_EQ(o.validate(), "BoltMeasureOptions: min_search_score must be >= 0");
}
