// ROS 1 bags (datasets/rosbag.hpp): bags are written here with rosbag_storage itself
// (rosbag_test_bags.hpp), imported, and the dataset read back: images byte for byte,
// stamps, the calibration from CameraInfo, interpolated ground truth; an export imports
// back to the same dataset; the same frames imported from an image sequence give the
// same dataset and the same evaluation figures. Bad bags give the documented messages.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <support/error_text.hpp>
#include <support/files.hpp>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/evaluation.hpp>
#include <linework/datasets/import.hpp>
#include <linework/datasets/rosbag.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

#include "rosbag_test_bags.hpp"

namespace ld = linework::datasets;
namespace lm = linework::models;
namespace lc = linework::calibration;
namespace fs = std::filesystem;

namespace {

using linework::testing::errorOf;
using linework::testing::TestBag;
constexpr int kW = 32, kH = 24;
constexpr std::int64_t kT0 = 100'000'000'123;  // ns: 100 s and a few odd nanoseconds
constexpr std::int64_t kPeriod = 100'000'007;  // ns
constexpr std::int64_t kSkew = 200'000;        // ns, right after left (0.2 ms < 1 ms)
constexpr int kFrames = 5;
// Ground truth: T_world_cam at 100.05 s (identity) and 101.05 s (t = (1, 2, 3) m, 90 deg
// about z): frame 0 (100.0000001 s) is before the span, frames 1..4 inside.
constexpr std::int64_t kGt0 = 100'050'000'000, kGt1 = 101'050'000'000;

std::int64_t leftStamp(int k) { return kT0 + k * kPeriod; }

std::vector<std::uint8_t> noise(std::mt19937_64& rng, std::size_t n) {
  std::vector<std::uint8_t> v(n);
  std::uniform_int_distribution<int> byte(0, 255);
  for (auto& b : v) b = static_cast<std::uint8_t>(byte(rng));
  return v;
}

lm::StereoRig testRig() {
  const Eigen::Isometry3d T_left_right =
      lm::fromRotationVector({0.1, 0.002, -0.001}, {0.01, -0.02, 0.005});
  return {lm::PinholeCamera(kW, kH, 30, 31, 16.2, 11.8, {0.01, -0.002, 0.0005, -0.0003, 0.0001}),
          lm::PinholeCamera(kW, kH, 29.5, 30.5, 15.5, 12.1, {-0.02, 0.003, 0, 0.0002, 0}),
          T_left_right};
}

template <int R, int C>
std::array<double, R * C> rowMajor(const Eigen::Matrix<double, R, C>& M) {
  std::array<double, R * C> a{};
  for (int i = 0; i < R * C; ++i) a[static_cast<std::size_t>(i)] = M(i / C, i % C);
  return a;
}

std::vector<double> distortion(const lm::PinholeCamera& c) {
  const lm::Distortion& d = c.distortion();
  return {d.k1, d.k2, d.p1, d.p2, d.k3};
}

// The hand-computable truth at `ns`: s = (ns - kGt0) / 1 s along t = s (1, 2, 3) m and
// s * 90 deg about z.
Eigen::Isometry3d expectedTruth(std::int64_t ns) {
  const double s = static_cast<double>(ns - kGt0) * 1e-9;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(s * std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).matrix();
  T.translation() = s * Eigen::Vector3d(1, 2, 3);
  return T;
}

struct StereoBag {
  std::string path;
  std::vector<std::vector<std::uint8_t>> left, right;  // per frame, mono8
};

// The second hand-computable truth (topic /mocap/body): t = (5 - s, 0, 2 s) m and
// s * 60 deg about x, s as in expectedTruth.
Eigen::Isometry3d expectedBodyTruth(std::int64_t ns) {
  const double s = static_cast<double>(ns - kGt0) * 1e-9;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(s * std::numbers::pi / 3, Eigen::Vector3d::UnitX()).matrix();
  T.translation() = Eigen::Vector3d(5 - s, 0, 2 * s);
  return T;
}

// kFrames stereo mono8 pairs (written in reverse bag order), one extra left image without
// a partner (after the last frame), one extra right image (before the first), camera
// info of testRig() rectified, ground truth at kGt0 and kGt1 (/mocap/camera; with
// `body_truth` also /mocap/body, expectedBodyTruth).
StereoBag writeStereoBag(const fs::path& dir, bool transform_truth = false,
                         bool body_truth = false) {
  StereoBag b;
  b.path = (dir / "stereo.bag").string();
  std::mt19937_64 rng(7);
  TestBag bag(b.path);
  for (int k = 0; k < kFrames; ++k) {
    b.left.push_back(noise(rng, kW * kH));
    b.right.push_back(noise(rng, kW * kH));
  }
  for (int k = kFrames - 1; k >= 0; --k) {
    bag.image("/cam/left/image_raw", leftStamp(k), "mono8", kW, kH, kW, b.left[k]);
    bag.image("/cam/right/image_raw", leftStamp(k) + kSkew, "mono8", kW, kH, kW, b.right[k]);
  }
  bag.image("/cam/left/image_raw", leftStamp(kFrames) + kPeriod / 2, "mono8", kW, kH, kW,
            noise(rng, kW * kH));
  bag.image("/cam/right/image_raw", kT0 - kPeriod / 2, "mono8", kW, kH, kW, noise(rng, kW * kH));
  const lm::StereoRig rig = testRig();
  const lc::StereoRectification rect = lc::computeRectification(rig);
  for (int k = 0; k < 2; ++k) {
    bag.cameraInfo("/cam/left/camera_info", leftStamp(k), kW, kH, "plumb_bob", distortion(rig.left),
                   rowMajor(rig.left.cameraMatrix()), rowMajor(rect.R1), rowMajor(rect.P1));
    bag.cameraInfo("/cam/right/camera_info", leftStamp(k), kW, kH, "plumb_bob",
                   distortion(rig.right), rowMajor(rig.right.cameraMatrix()), rowMajor(rect.R2),
                   rowMajor(rect.P2));
  }
  const double h = std::sqrt(0.5);
  bag.pose("/mocap/camera", kGt1, {1, 2, 3}, {0, 0, h, h}, transform_truth);
  bag.pose("/mocap/camera", kGt0, {0, 0, 0}, {0, 0, 0, 1}, transform_truth);
  if (body_truth) {
    bag.pose("/mocap/body", kGt0, {5, 0, 0}, {0, 0, 0, 1}, false);
    bag.pose("/mocap/body", kGt1, {4, 0, 2}, {0.5, 0, 0, std::sqrt(0.75)}, false);
  }
  bag.imu("/imu", kT0);
  return b;
}

ld::RosbagImportOptions stereoOptions() {
  ld::RosbagImportOptions o;
  o.left_topic = "/cam/left/image_raw";
  o.right_topic = "/cam/right/image_raw";
  o.left_info_topic = "/cam/left/camera_info";
  o.right_info_topic = "/cam/right/camera_info";
  o.ground_truth = {{"/mocap/camera", "stereo_left"}};
  return o;
}

// Pose difference: translation (m) and rotation angle (rad).
void expectPoseNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol_m,
                    double tol_rad, const std::string& what) {
  EXPECT_LT((a.translation() - b.translation()).norm(), tol_m) << what;
  EXPECT_LT(lm::rotationDistance(a.linear(), b.linear()), tol_rad) << what;
}

void expectSameCamera(const lm::PinholeCamera& a, const lm::PinholeCamera& b) {
  // The calibration file keeps doubles to 16 significant digits (OpenCV FileStorage), so
  // 1e-12 px is far above its rounding and far below any real difference.
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  EXPECT_NEAR(a.fx(), b.fx(), 1e-12);
  EXPECT_NEAR(a.fy(), b.fy(), 1e-12);
  EXPECT_NEAR(a.cx(), b.cx(), 1e-12);
  EXPECT_NEAR(a.cy(), b.cy(), 1e-12);
  const auto da = distortion(a), db = distortion(b);
  for (std::size_t i = 0; i < da.size(); ++i) EXPECT_NEAR(da[i], db[i], 1e-15) << "D " << i;
}

void expectSameRig(const lm::StereoRig& a, const lm::StereoRig& b) {
  expectSameCamera(a.left, b.left);
  expectSameCamera(a.right, b.right);
  // T_left_right from R and P: a few products of rotations and a division by fx'
  // (~30): double round-off ~1e-15 relative; 1e-12 m / rad leaves room.
  expectPoseNear(a.T_left_right, b.T_left_right, 1e-12, 1e-12, "T_left_right");
}

// Images byte for byte, stamps to 1e-9 s, ground truth poses to 1e-12 (the CSV keeps
// the shortest text of each double, and quaternion / matrix round trips cost ~1e-16).
void expectSameDatasets(const ld::Dataset& a, const ld::Dataset& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.info().channels, b.info().channels);
  EXPECT_EQ(a.info().has_right, b.info().has_right);
  for (std::int64_t k = 0; k < a.size(); ++k) {
    EXPECT_NEAR(a.frame(k).stamp_s, b.frame(k).stamp_s, 1e-9) << "frame " << k;
    const lm::StereoFrame fa = a.loadFrame(k), fb = b.loadFrame(k);
    EXPECT_EQ(fa.left.data, fb.left.data) << "frame " << k;
    EXPECT_EQ(fa.right.data, fb.right.data) << "frame " << k;
  }
  ASSERT_EQ(a.groundTruthPoses().size(), b.groundTruthPoses().size());
  for (const ld::PoseSample& s : a.groundTruthPoses()) {
    const auto other = b.groundTruthPose(s.frame, s.name);
    ASSERT_TRUE(other) << s.name << " at frame " << s.frame;
    expectPoseNear(s.T_world_x, *other, 1e-12, 1e-12, s.name);
  }
}

}  // namespace

TEST(RosbagImport, StereoBagRoundTrips) {
  const fs::path dir = linework::testing::testTempDir();
  const StereoBag bag = writeStereoBag(dir);
  const ld::RosbagImportSummary s =
      ld::importRosbag(bag.path, (dir / "ds").string(), stereoOptions());
  EXPECT_EQ(s.frames, kFrames);
  EXPECT_EQ(s.unpaired_left, 1);
  EXPECT_EQ(s.unpaired_right, 1);
  EXPECT_EQ(s.skipped, 2);
  EXPECT_EQ(s.truth_frames, kFrames - 1);
  EXPECT_EQ(s.truth_outside, 1);

  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string(), {.decode_images = true});
  ASSERT_EQ(ds.size(), kFrames);
  EXPECT_TRUE(ds.info().has_right);
  EXPECT_EQ(ds.info().channels, 1);
  for (int k = 0; k < kFrames; ++k) {
    // stamp_s = ns * 1e-9 of the LEFT image; at ~100 s a double resolves ~1.4e-14 s.
    EXPECT_NEAR(ds.frame(k).stamp_s, static_cast<double>(leftStamp(k)) * 1e-9, 1e-9);
    const lm::StereoFrame f = ds.loadFrame(k);
    EXPECT_EQ(f.left.data, bag.left[static_cast<std::size_t>(k)]) << "frame " << k;
    EXPECT_EQ(f.right.data, bag.right[static_cast<std::size_t>(k)]) << "frame " << k;
  }
  // Calibration: what the CameraInfo were made from.
  const lc::StereoCalibration calib = lc::readStereoCalibration(ds.calibrationPath());
  expectSameRig(calib.rig, testRig());
  // Ground truth: frame 0 is before the span; the others interpolated by hand.
  EXPECT_FALSE(ds.groundTruthPose(0, "stereo_left"));
  for (int k = 1; k < kFrames; ++k) {
    const auto T = ds.groundTruthPose(k, "stereo_left");
    ASSERT_TRUE(T) << "frame " << k;
    // Slerp and lerp in double: ~1e-15; the CSV round-trips doubles exactly.
    expectPoseNear(*T, expectedTruth(leftStamp(k)), 1e-12, 1e-12, "frame " + std::to_string(k));
  }
}

TEST(RosbagImport, TransformStampedTruthAndGtFrame) {
  const fs::path dir = linework::testing::testTempDir();
  const StereoBag bag = writeStereoBag(dir, /*transform_truth=*/true);
  ld::RosbagImportOptions o = stereoOptions();
  o.ground_truth[0].name = "body";
  ld::importRosbag(bag.path, (dir / "ds").string(), o);
  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string());
  const auto T = ds.groundTruthPose(2, "body");
  ASSERT_TRUE(T);
  expectPoseNear(*T, expectedTruth(leftStamp(2)), 1e-12, 1e-12, "frame 2");
  EXPECT_FALSE(ds.groundTruthPose(2, "stereo_left"));
}

TEST(RosbagImport, SeveralGroundTruthTopics) {
  const fs::path dir = linework::testing::testTempDir();
  const StereoBag bag = writeStereoBag(dir, false, /*body_truth=*/true);
  ld::RosbagImportOptions o = stereoOptions();
  o.ground_truth.push_back({"/mocap/body", "body"});
  const ld::RosbagImportSummary s = ld::importRosbag(bag.path, (dir / "ds").string(), o);
  // Both topics span kGt0..kGt1: frames 1..4 get both poses, frame 0 neither.
  EXPECT_EQ(s.truth_poses, 2 * (kFrames - 1));
  EXPECT_EQ(s.truth_frames, kFrames - 1);
  EXPECT_EQ(s.truth_outside, 1);
  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string());
  EXPECT_EQ(ds.groundTruthPoses().size(), 2u * (kFrames - 1));
  EXPECT_FALSE(ds.groundTruthPose(0, "body"));
  for (int k = 1; k < kFrames; ++k) {
    const std::string at = "frame " + std::to_string(k);
    const auto cam = ds.groundTruthPose(k, "stereo_left");
    const auto body = ds.groundTruthPose(k, "body");
    ASSERT_TRUE(cam && body) << at;
    // Lerp / slerp in double (~1e-15), as in StereoBagRoundTrips.
    expectPoseNear(*cam, expectedTruth(leftStamp(k)), 1e-12, 1e-12, at);
    expectPoseNear(*body, expectedBodyTruth(leftStamp(k)), 1e-12, 1e-12, at);
  }

  // One name twice, an empty topic: refused before the bag is opened.
  o.ground_truth[1].name = "stereo_left";
  EXPECT_EQ(errorOf([&] { ld::importRosbag(bag.path, (dir / "ds2").string(), o); }),
            "ground-truth name 'stereo_left' is given twice (--gt-frame): one name per "
            "--gt-topic");
  o.ground_truth[1] = {"", "body"};
  EXPECT_EQ(errorOf([&] { ld::importRosbag(bag.path, (dir / "ds2").string(), o); }),
            "--gt-topic of ground-truth name 'body' is empty");
  o.ground_truth[1] = {"/mocap/body", "a,b"};
  EXPECT_EQ(errorOf([&] { ld::importRosbag(bag.path, (dir / "ds2").string(), o); }),
            "--gt-frame must be a name without commas, got 'a,b'");
  EXPECT_FALSE(fs::exists(dir / "ds2"));
}

TEST(RosbagImport, MaxSkewDecidesThePairs) {
  const fs::path dir = linework::testing::testTempDir();
  const StereoBag bag = writeStereoBag(dir);
  ld::RosbagImportOptions o = stereoOptions();
  o.max_skew_s = 1e-4;  // below the 0.2 ms skew of every pair
  EXPECT_EQ(errorOf([&] { ld::importRosbag(bag.path, (dir / "ds").string(), o); }),
            bag.path +
                ": no left/right pairs within --max-skew 1e-04 s (6 images on "
                "/cam/left/image_raw, 6 on /cam/right/image_raw)");
  EXPECT_FALSE(fs::exists(dir / "ds" / "frames.csv"));  // nothing written
}

TEST(RosbagImport, EncodingsAndCompressedImages) {
  // bgr8 with row padding, rgba8, and PNG CompressedImage all become the same RGB bytes.
  const fs::path dir = linework::testing::testTempDir();
  std::mt19937_64 rng(3);
  const std::string path = (dir / "colour.bag").string();
  std::vector<std::vector<std::uint8_t>> rgb;
  {
    TestBag bag(path);
    for (int k = 0; k < 3; ++k) {
      rgb.push_back(noise(rng, kW * kH * 3));
      const auto& px = rgb.back();
      const int step = kW * 3 + 5;  // 5 bytes of padding per row
      std::vector<std::uint8_t> bgr(static_cast<std::size_t>(step * kH), 0xEE);
      std::vector<std::uint8_t> rgba(static_cast<std::size_t>(kW * kH * 4));
      cv::Mat bgr_png(kH, kW, CV_8UC3);
      for (int i = 0; i < kW * kH; ++i) {
        const int r = i / kW, c = i % kW;
        for (int ch = 0; ch < 3; ++ch) {
          const std::uint8_t v = px[static_cast<std::size_t>(i * 3 + ch)];
          bgr[static_cast<std::size_t>(r * step + c * 3 + (2 - ch))] = v;
          rgba[static_cast<std::size_t>(i * 4 + ch)] = v;
          bgr_png.at<cv::Vec3b>(r, c)[2 - ch] = v;
        }
        rgba[static_cast<std::size_t>(i * 4 + 3)] = 255;
      }
      std::vector<std::uint8_t> png;
      cv::imencode(".png", bgr_png, png);
      const std::int64_t t = leftStamp(k);
      bag.image("/left", t, k == 0 ? "bgr8" : "rgba8", kW, kH, k == 0 ? step : kW * 4,
                k == 0 ? bgr : rgba);
      bag.compressed("/right", t, "bgr8; png compressed bgr8", png);
    }
  }
  ld::RosbagImportOptions o;
  o.left_topic = "/left";
  o.right_topic = "/right";
  const ld::RosbagImportSummary s = ld::importRosbag(path, (dir / "ds").string(), o);
  EXPECT_EQ(s.frames, 3);
  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string());
  EXPECT_EQ(ds.info().channels, 3);
  EXPECT_TRUE(ds.calibrationPath().empty());
  for (int k = 0; k < 3; ++k) {
    const lm::StereoFrame f = ds.loadFrame(k);
    EXPECT_EQ(f.left.data, rgb[static_cast<std::size_t>(k)]) << "frame " << k;
    EXPECT_EQ(f.right.data, rgb[static_cast<std::size_t>(k)]) << "frame " << k;
  }
}

TEST(RosbagExport, ExportImportsBackToTheSameDataset) {
  const fs::path dir = linework::testing::testTempDir();
  const StereoBag bag = writeStereoBag(dir, false, /*body_truth=*/true);
  ld::RosbagImportOptions in = stereoOptions();
  in.ground_truth.push_back({"/mocap/body", "body-1"});  // '-' is not in ROS names
  ld::importRosbag(bag.path, (dir / "ds").string(), in);
  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string());

  // A run: a pose of "world" in left_camera per frame, frame 2 lost.
  {
    ld::EstimatesWriter run((dir / "run").string());
    for (int k = 1; k < kFrames; ++k) {
      ld::PoseEstimate e;
      e.frame = k;
      e.T_ref_obj = lm::inverse(*ds.groundTruthPose(k, "stereo_left"));
      e.status = k == 2 ? "lost" : "ok";
      run.addPose(e);
    }
    ld::RunInfo info;
    info.object = "world";
    run.close(info);
  }
  const std::string out_bag = (dir / "export.bag").string();
  const ld::RosbagExportSummary es =
      ld::exportRosbag((dir / "ds").string(), out_bag, {.estimates_dir = (dir / "run").string()});
  EXPECT_EQ(es.frames, kFrames);
  EXPECT_EQ(es.truth_poses, 2 * (kFrames - 1));
  EXPECT_EQ(es.estimate_poses, 3);
  EXPECT_EQ(es.estimates_skipped, 1);
  EXPECT_FALSE(fs::exists(out_bag + ".tmp"));
  EXPECT_EQ(errorOf([&] { ld::exportRosbag((dir / "ds").string(), out_bag); }),
            out_bag + ": exists (give --overwrite)");

  ld::RosbagImportOptions o;
  o.left_topic = "/linework/left/image_raw";
  o.right_topic = "/linework/right/image_raw";
  o.left_info_topic = "/linework/left/camera_info";
  o.right_info_topic = "/linework/right/camera_info";
  // Every pose name of the dataset, on the topics the export wrote them to.
  o.ground_truth = ld::rosbagTruthTopics((dir / "ds").string());
  ASSERT_EQ(o.ground_truth.size(), 2u);
  EXPECT_EQ(o.ground_truth[0].topic, "/linework/groundtruth/stereo_left");
  EXPECT_EQ(o.ground_truth[0].name, "stereo_left");
  EXPECT_EQ(o.ground_truth[1].topic, "/linework/groundtruth/body_1");
  EXPECT_EQ(o.ground_truth[1].name, "body-1");
  o.max_skew_s = 0;  // the export writes both images with the frame's stamp
  const ld::RosbagImportSummary s = ld::importRosbag(out_bag, (dir / "back").string(), o);
  EXPECT_EQ(s.skipped, 0);
  const ld::Dataset back = ld::Dataset::open((dir / "back").string());
  // The truth is re-interpolated at the same stamps it was sampled at: frames 1..4 exact
  // (both names), frame 0 (no truth exported) outside the spans again.
  EXPECT_EQ(s.truth_poses, 2 * (kFrames - 1));
  expectSameDatasets(ds, back);
  expectSameRig(lc::readStereoCalibration(back.calibrationPath()).rig,
                lc::readStereoCalibration(ds.calibrationPath()).rig);
  // The estimates are in the bag too, on their own topic.
  ld::RosbagImportOptions est = o;
  est.ground_truth = {{"/linework/estimates/world", "estimate"}};
  const ld::RosbagImportSummary se = ld::importRosbag(out_bag, (dir / "est").string(), est);
  EXPECT_EQ(se.truth_frames, 4);  // ok at 1, 3, 4: frames 1..4 in the span (2 interpolated)
}

TEST(RosbagImport, SameFramesAsAnImageSequence) {
  // The bag's frames also as PNG files + stamps + T_world_cam pose files: both imports
  // give the same dataset, and the same evaluation of one run of estimates.
  const fs::path dir = linework::testing::testTempDir();
  const StereoBag bag = writeStereoBag(dir);
  ld::importRosbag(bag.path, (dir / "from_bag").string(), stereoOptions());
  const ld::Dataset from_bag = ld::Dataset::open((dir / "from_bag").string());

  std::ostringstream stamps;
  stamps.precision(17);
  for (int k = 0; k < kFrames; ++k) {
    const auto i = static_cast<std::size_t>(k);
    cv::imwrite((dir / ("left_" + std::to_string(k) + ".png")).string(),
                cv::Mat(kH, kW, CV_8UC1, const_cast<std::uint8_t*>(bag.left[i].data())));
    cv::imwrite((dir / ("right_" + std::to_string(k) + ".png")).string(),
                cv::Mat(kH, kW, CV_8UC1, const_cast<std::uint8_t*>(bag.right[i].data())));
    if (k > 0) {
      stamps << static_cast<double>(leftStamp(k)) * 1e-9 << "\n";  // line i: frame first + i
      linework::testing::writeText(dir / ("pose_" + std::to_string(k) + ".txt"),
                                   lm::toMatrixText(expectedTruth(leftStamp(k))));
    }
  }
  linework::testing::writeText(dir / "stamps.txt", stamps.str());
  ld::SequenceImportOptions so;
  so.left_pattern = (dir / "left_%d.png").string();
  so.right_pattern = (dir / "right_%d.png").string();
  so.calibration_file = from_bag.calibrationPath();
  so.stamps_file = (dir / "stamps.txt").string();
  so.first = 1;  // frame 0 has no truth in the bag: start the sequence at 1 (poses needed)
  so.last = kFrames - 1;
  so.pose_pattern = (dir / "pose_%d.txt").string();
  so.pose_kind = ld::PoseFileKind::kWorldCam;
  ld::importSequence(so, (dir / "from_sequence").string());
  ld::ConvertOptions co;
  co.first = 1;
  ld::convertDataset((dir / "from_bag").string(), (dir / "from_bag_1").string(), co);
  const ld::Dataset a = ld::Dataset::open((dir / "from_bag_1").string());
  const ld::Dataset b = ld::Dataset::open((dir / "from_sequence").string());
  expectSameDatasets(a, b);

  ld::Estimates run;
  run.info.object = "world";
  for (int k = 0; k < a.size(); ++k) {
    ld::PoseEstimate e;
    e.frame = k;
    e.T_ref_obj = lm::compose(lm::inverse(*a.groundTruthPose(k, "stereo_left")),
                              lm::fromRotationVector({0.001 * k, 0, 0.002}, {0, 0.001, 0}));
    run.poses.push_back(e);
  }
  const ld::Evaluation ea = ld::evaluate(a, run), eb = ld::evaluate(b, run);
  // Same truth to 1e-12 m: the figures (mm, deg) agree to 1e-6.
  EXPECT_EQ(ea.poses.ok, eb.poses.ok);
  EXPECT_NEAR(ea.poses.translation_mm.mean, eb.poses.translation_mm.mean, 1e-6);
  EXPECT_NEAR(ea.poses.translation_mm.max, eb.poses.translation_mm.max, 1e-6);
  EXPECT_NEAR(ea.poses.rotation_deg.mean, eb.poses.rotation_deg.mean, 1e-6);
  EXPECT_GT(ea.poses.translation_mm.mean, 1.0);  // the perturbation is seen (2 mm + 1 mm k)
}

TEST(RosbagImport, BadInputIsRefusedWithItsPlace) {
  const fs::path dir = linework::testing::testTempDir();
  const std::string out = (dir / "ds").string();
  const StereoBag bag = writeStereoBag(dir);
  ld::RosbagImportOptions o = stereoOptions();

  o.left_topic = "/cam/left/image";
  EXPECT_EQ(errorOf([&] { ld::importRosbag(bag.path, out, o); }),
            bag.path +
                ": --left-topic '/cam/left/image' is not in the bag; its topics: "
                "/cam/left/camera_info (sensor_msgs/CameraInfo, 2 messages), /cam/left/image_raw "
                "(sensor_msgs/Image, 6 messages), /cam/right/camera_info (sensor_msgs/CameraInfo, "
                "2 messages), /cam/right/image_raw (sensor_msgs/Image, 6 messages), /imu "
                "(sensor_msgs/Imu, 1 message), /mocap/camera (geometry_msgs/PoseStamped, 2 "
                "messages)");
  o = stereoOptions();
  o.ground_truth.push_back({"/imu", "imu"});
  EXPECT_EQ(errorOf([&] { ld::importRosbag(bag.path, out, o); }),
            bag.path +
                ": --gt-topic '/imu' is a sensor_msgs/Imu topic, expected "
                "geometry_msgs/PoseStamped or geometry_msgs/TransformStamped");
  o = stereoOptions();
  o.right_info_topic.clear();
  EXPECT_EQ(errorOf([&] { ld::importRosbag(bag.path, out, o); }),
            "--camera-info-topics needs two topics, LEFT,RIGHT (got '/cam/left/camera_info,')");

  const std::string no_images = (dir / "imu.bag").string();
  {
    TestBag b(no_images);
    b.imu("/imu", kT0);
    b.imu("/imu", kT0 + kPeriod);
  }
  EXPECT_EQ(errorOf([&] { ld::importRosbag(no_images, out, stereoOptions()); }),
            no_images +
                ": the bag has no images (no sensor_msgs/Image or sensor_msgs/CompressedImage "
                "topic); its topics: /imu (sensor_msgs/Imu, 2 messages)");

  const std::string bayer = (dir / "bayer.bag").string();
  {
    TestBag b(bayer);
    b.image("/l", 100'500'000'000, "bayer_rggb8", kW, kH, kW, std::vector<std::uint8_t>(kW * kH));
    b.image("/r", 100'500'000'000, "bayer_rggb8", kW, kH, kW, std::vector<std::uint8_t>(kW * kH));
  }
  ld::RosbagImportOptions bo;
  bo.left_topic = "/l";
  bo.right_topic = "/r";
  EXPECT_EQ(errorOf([&] { ld::importRosbag(bayer, out, bo); }),
            bayer +
                ": topic '/l', frame 0 (stamp 100.5 s): encoding 'bayer_rggb8' is not supported "
                "(mono8, rgb8, bgr8, rgba8, bgra8, 8UC1)");

  const std::string text = (dir / "notes.bag").string();
  linework::testing::writeText(text, "not a bag\n");
  EXPECT_EQ(errorOf([&] { ld::importRosbag(text, out, stereoOptions()); }),
            text + ": not a ROS 1 bag (rosbag: Error reading version line)");
  EXPECT_EQ(
      errorOf([&] { ld::importRosbag((dir / "missing.bag").string(), out, stereoOptions()); }),
      (dir / "missing.bag").string() +
          ": not a ROS 1 bag (rosbag: Error opening file: " + (dir / "missing.bag").string() + ")");
  EXPECT_FALSE(fs::exists(dir / "ds" / "frames.csv"));  // every check before writing

  // CameraInfo of two mono cameras (R = I, P = [K | 0]) holds no extrinsics.
  const std::string mono = (dir / "mono_info.bag").string();
  {
    TestBag b(mono);
    const lm::StereoRig rig = testRig();
    for (const char* cam : {"left", "right"}) {
      b.image(std::string("/") + cam, kT0, "mono8", kW, kH, kW, std::vector<std::uint8_t>(kW * kH));
      Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
      P.leftCols<3>() = rig.left.cameraMatrix();
      b.cameraInfo(std::string("/") + cam + "_info", kT0, kW, kH, "plumb_bob", {0, 0, 0, 0, 0},
                   rowMajor(rig.left.cameraMatrix()), rowMajor(Eigen::Matrix3d::Identity().eval()),
                   rowMajor(P));
    }
  }
  ld::RosbagImportOptions mo;
  mo.left_topic = "/left";
  mo.right_topic = "/right";
  mo.left_info_topic = "/left_info";
  mo.right_info_topic = "/right_info";
  EXPECT_EQ(errorOf([&] { ld::importRosbag(mono, out, mo); }),
            mono +
                ": camera info '/left_info', '/right_info': no stereo baseline (P(0,3) and P(1,3) "
                "are the same in both cameras; the CameraInfo of a rectified stereo pair is "
                "needed for the extrinsics)");
}
