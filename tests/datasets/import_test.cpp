// Importers (datasets/import.hpp): small inputs are written here (PGM/PNG images with
// OpenCV, pose text files, EuRoC CSV and sensor.yaml), imported, and the dataset read
// back: images byte for byte, stamps, calibration and ground truth. Bad inputs give
// the documented messages, naming the file, the line and the frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <support/files.hpp>
#include <support/property.hpp>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/import.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

namespace ld = linework::datasets;
namespace lm = linework::models;
namespace fs = std::filesystem;
using linework::testing::writeText;

namespace {

constexpr int kW = 32, kH = 24;

cv::Mat noise(std::mt19937_64& rng, int w = kW, int h = kH) {
  cv::Mat m(h, w, CV_8UC1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < w * h; ++i) m.data[i] = static_cast<std::uint8_t>(byte(rng));
  return m;
}

std::string matrixText(const Eigen::Isometry3d& T) {
  std::ostringstream s;
  s.precision(17);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) s << T.matrix()(r, c) << (c < 3 ? " " : "\n");
  }
  return s.str();
}

std::vector<std::uint8_t> bytes(const cv::Mat& m) { return {m.data, m.data + m.total()}; }

// A stereo calibration for kW x kH images with a 0.1 m baseline.
std::string writeCalibration(const fs::path& dir) {
  lm::StereoRig rig{lm::PinholeCamera(kW, kH, 30, 30, 16, 12),
                    lm::PinholeCamera(kW, kH, 31, 31, 15.5, 12),
                    lm::fromRpy({0.1, 0, 0}, {0, 0, 0})};
  const std::string path = (dir / "stereo.yaml").string();
  linework::calibration::writeStereoCalibration(path,
                                                linework::calibration::makeStereoCalibration(rig));
  return path;
}

// Frames 0..n-1: Images/Image_%04d.pgm, Right/R_%04d.pgm, Poses/pose_%04d.txt.
struct Sequence {
  std::vector<cv::Mat> left, right;
  std::vector<Eigen::Isometry3d> poses;
};
Sequence writeSequence(const fs::path& dir, int n) {
  auto rng = linework::testing::rng();
  std::normal_distribution<double> g(0, 1);
  Sequence s;
  fs::create_directories(dir / "Images");
  fs::create_directories(dir / "Right");
  for (int k = 0; k < n; ++k) {
    char name[64];
    s.left.push_back(noise(rng));
    s.right.push_back(noise(rng));
    s.poses.push_back(
        lm::fromRpy({g(rng), g(rng), 1 + std::abs(g(rng))}, {g(rng), g(rng), g(rng)}));
    std::snprintf(name, sizeof name, "Images/Image_%04d.pgm", k);
    cv::imwrite((dir / name).string(), s.left.back());
    std::snprintf(name, sizeof name, "Right/R_%04d.pgm", k);
    cv::imwrite((dir / name).string(), s.right.back());
    std::snprintf(name, sizeof name, "Poses/pose_%04d.txt", k);
    writeText(dir / name, matrixText(s.poses.back()));
  }
  return s;
}

ld::SequenceImportOptions sequenceOptions(const fs::path& dir) {
  ld::SequenceImportOptions o;
  o.left_pattern = (dir / "Images/Image_%04d.pgm").string();
  o.right_pattern = (dir / "Right/R_%04d.pgm").string();
  o.pose_pattern = (dir / "Poses/pose_%04d.txt").string();
  o.object_name = "CrossArm";
  o.calibration_file = writeCalibration(dir);
  o.rate_hz = 4.0;
  return o;
}

template <typename F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(ImportSequence, StereoWithCamObjPosesReadsBack) {
  const fs::path dir = linework::testing::testTempDir();
  const Sequence seq = writeSequence(dir, 4);
  const ld::ImportSummary s = ld::importSequence(sequenceOptions(dir), (dir / "out").string());
  EXPECT_EQ(s.frames, 4);
  const ld::Dataset ds = ld::Dataset::open((dir / "out").string(), {.decode_images = true});
  ASSERT_EQ(ds.size(), 4);
  EXPECT_TRUE(ds.info().has_right);
  EXPECT_EQ(ds.info().channels, 1);
  const auto rig = linework::calibration::readStereoCalibration(ds.calibrationPath()).rig;
  EXPECT_DOUBLE_EQ(rig.right.fx(), 31.0);
  for (int k = 0; k < 4; ++k) {
    const lm::StereoFrame f = ds.loadFrame(k);
    EXPECT_EQ(f.left.data, bytes(seq.left[k]));
    EXPECT_EQ(f.right.data, bytes(seq.right[k]));
    EXPECT_DOUBLE_EQ(ds.frame(k).stamp_s, k / 4.0);
    // World = the camera frame of each frame: camera identity, object = T_cam_obj. The
    // pose text has 17 digits and parseMatrixText re-orthonormalises: 1e-12.
    EXPECT_TRUE(ds.groundTruthPose(k, "stereo_left")->isApprox(Eigen::Isometry3d::Identity()));
    EXPECT_TRUE(ds.groundTruthPose(k, "CrossArm")->isApprox(seq.poses[k], 1e-12));
  }
}

TEST(ImportSequence, MonoWithIntrinsicsAndWorldCamPoses) {
  const fs::path dir = linework::testing::testTempDir();
  const Sequence seq = writeSequence(dir, 3);
  ld::SequenceImportOptions o = sequenceOptions(dir);
  o.right_pattern.clear();
  o.calibration_file.clear();
  o.intrinsics_px = std::array<double, 4>{30, 29, 16.5, 11.5};
  o.pose_kind = ld::PoseFileKind::kWorldCam;
  o.first = 1;  // frames 1..2 (last = -1: until an image is missing)
  writeText(dir / "stamps.txt", "# seconds\n10.5\n10.75\n");
  o.stamps_file = (dir / "stamps.txt").string();
  ld::importSequence(o, (dir / "out").string());
  const ld::Dataset ds = ld::Dataset::open((dir / "out").string());
  ASSERT_EQ(ds.size(), 2);
  EXPECT_FALSE(ds.info().has_right);
  EXPECT_TRUE(ds.info().calibration_file.empty());
  ASSERT_TRUE(ds.info().left_intrinsics_px.has_value());
  EXPECT_EQ(*ds.info().left_intrinsics_px, (std::array<double, 4>{30, 29, 16.5, 11.5}));
  EXPECT_EQ(ds.frame(0).stamp_s, 10.5);
  EXPECT_EQ(ds.frame(1).stamp_s, 10.75);
  EXPECT_EQ(ds.loadFrame(0).left.data, bytes(seq.left[1]));
  EXPECT_TRUE(ds.groundTruthPose(1, "stereo_left")->isApprox(seq.poses[2], 1e-12));
  EXPECT_FALSE(ds.groundTruthPose(1, "CrossArm").has_value());
}

TEST(ImportSequence, BadInputsNameTheFrameAndTheFile) {
  const fs::path dir = linework::testing::testTempDir();
  writeSequence(dir, 3);
  const std::string out = (dir / "out").string();
  ld::SequenceImportOptions o = sequenceOptions(dir);

  o.left_pattern = (dir / "Images/Image.pgm").string();
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            "--left: pattern '" + o.left_pattern +
                "' must have exactly one integer conversion (e.g. Image_%04d.pgm)");
  o.left_pattern = (dir / "Images/Image_%s.pgm").string();
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            "--left: pattern '" + o.left_pattern + "' must use an integer conversion such as %04d");

  o = sequenceOptions(dir);
  o.calibration_file.clear();
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            "a stereo sequence needs a stereo calibration file (--calib)");

  o = sequenceOptions(dir);
  o.last = 3;  // frame 3 does not exist
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            "frame 3: image '" + (dir / "Images/Image_0003.pgm").string() +
                "' is missing (--left " + o.left_pattern + ")");
  fs::remove(dir / "Right/R_0001.pgm");
  o.last = -1;
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            "frame 1: right image '" + (dir / "Right/R_0001.pgm").string() +
                "' is missing (--right " + o.right_pattern + ")");
  EXPECT_FALSE(fs::exists(dir / "out" / "dataset.yaml"));  // nothing half-written

  writeSequence(dir, 3);
  writeText(dir / "Images/Image_0001.pgm", "P5 not an image");
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            (dir / "Images/Image_0001.pgm").string() + ": frame 1: unreadable image");

  writeSequence(dir, 3);
  auto rng = linework::testing::rng();
  cv::imwrite((dir / "Right/R_0002.pgm").string(), noise(rng, 16, 12));
  o.overwrite = true;
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            (dir / "Right/R_0002.pgm").string() +
                ": frame 2: image is 16x12x1, the first image is 32x24x1");

  writeSequence(dir, 3);
  writeText(dir / "Poses/pose_0001.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            (dir / "Poses/pose_0001.txt").string() +
                ":3: frame 1: pose file: expected 16 numbers for a 4x4 matrix, found 12");

  writeSequence(dir, 3);
  o.stamps_file = (dir / "stamps.txt").string();
  writeText(dir / "stamps.txt", "0\n0.5\n0.5\n");
  EXPECT_EQ(errorOf([&] { ld::importSequence(o, out); }),
            (dir / "stamps.txt").string() + ":3: frame 2: stamp 0.5 s is not after 0.5 s");
}

// ---------------------------------------------------------------------------
// EuRoC

namespace {

// T_BS of cam0 (a rotation and an offset) and of cam1 = cam0 shifted 0.11 m along x.
const Eigen::Isometry3d kT_B_cam0 = lm::fromRpy({-0.02, -0.06, 0.01}, {0.01, -0.02, 1.55});
const Eigen::Isometry3d kT_B_cam1 = kT_B_cam0 * lm::fromRpy({0.11, 0, 0}, {0, 0, 0});

std::string sensorYaml(const Eigen::Isometry3d& T_BS, const std::string& distortion_model) {
  std::ostringstream s;
  s.precision(17);
  s << "# General sensor definitions.\nsensor_type: camera\ncomment: test camera\n\n"
    << "# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int i = 0; i < 16; ++i) s << (i ? ", " : "") << T_BS.matrix()(i / 4, i % 4);
  s << "]\n\n# Camera specific definitions.\nrate_hz: 20\nresolution: [" << kW << ", " << kH
    << "]\ncamera_model: pinhole\nintrinsics: [30.5, 30.25, 16.25, 11.75] #fu, fv, cu, cv\n"
    << "distortion_model: " << distortion_model
    << "\ndistortion_coefficients: [-0.1, 0.01, 0.001, -0.002]\n";
  return s.str();
}

// Stamps 1e18 + k * 5e7 ns (20 Hz); cam1 lacks frame 2. Body truth at 200 Hz.
void writeEuroc(const fs::path& root, int n) {
  auto rng = linework::testing::rng();
  const fs::path mav0 = root / "mav0";
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(mav0 / cam / "data");
    std::string csv = "#timestamp [ns],filename\n";
    for (int k = 0; k < n; ++k) {
      if (std::string(cam) == "cam1" && k == 2) continue;
      const std::string stamp = std::to_string(1403636579763555584LL + 50000000LL * k);
      cv::imwrite((mav0 / cam / "data" / (stamp + ".png")).string(), noise(rng));
      csv += stamp + "," + stamp + ".png\r\n";  // EuRoC files have CRLF line ends
    }
    writeText(mav0 / cam / "data.csv", csv);
    writeText(mav0 / cam / "sensor.yaml",
              sensorYaml(std::string(cam) == "cam0" ? kT_B_cam0 : kT_B_cam1, "radial-tangential"));
  }
  std::ostringstream gt;
  gt.precision(17);
  gt << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
        "q_RS_z [], v_RS_R_x [m s^-1]\n";
  for (int j = 0; j <= 10 * (n - 1); ++j) {
    // Body moving 1 m/s along x, rotating 0.5 rad/s about z.
    const double t = 0.005 * j;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()));
    gt << 1403636579763555584LL + 5000000LL * j << "," << 1.0 * t << ",2,3," << q.w() << ","
       << q.x() << "," << q.y() << "," << q.z() << ",1\n";
  }
  writeText(mav0 / "state_groundtruth_estimate0" / "data.csv", gt.str());
}

}  // namespace

TEST(ImportEuroc, StereoCalibrationFramesAndInterpolatedTruth) {
  const fs::path dir = linework::testing::testTempDir();
  writeEuroc(dir / "MH_01", 5);
  const ld::ImportSummary s = ld::importEuroc((dir / "MH_01").string(), (dir / "out").string());
  EXPECT_EQ(s.frames, 4);  // frame 2 has no right image
  EXPECT_EQ(s.skipped, 1);
  EXPECT_EQ(s.truth_frames, 4);
  const ld::Dataset ds = ld::Dataset::open((dir / "out").string(), {.decode_images = true});
  ASSERT_EQ(ds.size(), 4);
  const auto rig = linework::calibration::readStereoCalibration(ds.calibrationPath()).rig;
  // T_left_right = inverse(T_B_cam0) T_B_cam1 = a 0.11 m shift along x.
  EXPECT_TRUE(rig.T_left_right.isApprox(lm::fromRpy({0.11, 0, 0}, {0, 0, 0}), 1e-9));
  EXPECT_DOUBLE_EQ(rig.left.fx(), 30.5);
  EXPECT_DOUBLE_EQ(rig.left.cy(), 11.75);
  EXPECT_DOUBLE_EQ(rig.left.distortion().p2, -0.002);
  // Stamps in seconds; the 3rd frame is source frame 3 (0.15 s after the first).
  EXPECT_NEAR(ds.frame(2).stamp_s - ds.frame(0).stamp_s, 0.15, 1e-6);
  // Truth at source frame 3 (t = 0.15 s): body at x = 0.15 m, yaw 0.075 rad; camera =
  // body * T_B_cam0.
  const Eigen::Isometry3d T_R_B = lm::fromRpy({0.15, 2, 3}, {0, 0, 0.075});
  EXPECT_TRUE(ds.groundTruthPose(2, "body")->isApprox(T_R_B, 1e-9));
  EXPECT_TRUE(ds.groundTruthPose(2, "stereo_left")->isApprox(T_R_B * kT_B_cam0, 1e-9));
}

TEST(ImportEuroc, BadInputsNameTheFileAndLine) {
  const fs::path dir = linework::testing::testTempDir();
  const std::string out = (dir / "out").string();
  EXPECT_EQ(errorOf([&] { ld::importEuroc((dir / "nothing").string(), out); }),
            (dir / "nothing" / "mav0").string() + ": not a EuRoC folder (no mav0/)");

  writeEuroc(dir / "A", 3);
  const fs::path cam0 = dir / "A" / "mav0" / "cam0";
  fs::remove(cam0 / "data" / "1403636579813555584.png");
  EXPECT_EQ(errorOf([&] { ld::importEuroc((dir / "A").string(), out); }),
            (cam0 / "data.csv").string() +
                ":3: image 'cam0/data/1403636579813555584.png' does not exist");

  writeEuroc(dir / "B", 3);
  const fs::path yaml = dir / "B" / "mav0" / "cam1" / "sensor.yaml";
  writeText(yaml, sensorYaml(kT_B_cam1, "equidistant"));
  EXPECT_EQ(errorOf([&] { ld::importEuroc((dir / "B").string(), out); }),
            yaml.string() +
                ":16:19: distortion_model 'equidistant' is not supported (radial-tangential)");

  writeEuroc(dir / "C", 3);
  writeText(dir / "C" / "mav0" / "cam0" / "data.csv", "#timestamp [ns],filename\n12x,a.png\n");
  EXPECT_EQ(errorOf([&] { ld::importEuroc((dir / "C").string(), out); }),
            (dir / "C" / "mav0" / "cam0" / "data.csv").string() +
                ":2: timestamp '12x' is not a non-negative integer (ns)");
}

TEST(ConvertDataset, GrayFrameRangeWithRenumberedTruth) {
  const fs::path dir = linework::testing::testTempDir();
  writeSequence(dir, 4);
  ld::importSequence(sequenceOptions(dir), (dir / "seq").string());
  ld::ConvertOptions o;
  o.first = 1;
  o.last = 2;
  ld::convertDataset((dir / "seq").string(), (dir / "cut").string(), o);
  const ld::Dataset in = ld::Dataset::open((dir / "seq").string());
  const ld::Dataset cut = ld::Dataset::open((dir / "cut").string());
  ASSERT_EQ(cut.size(), 2);
  EXPECT_EQ(cut.frame(0).stamp_s, in.frame(1).stamp_s);
  EXPECT_EQ(cut.loadFrame(1).right.data, in.loadFrame(2).right.data);
  // Poses are re-written from their quaternion: equal to the last bits (1e-12).
  EXPECT_TRUE(
      cut.groundTruthPose(0, "CrossArm")->isApprox(*in.groundTruthPose(1, "CrossArm"), 1e-12));
  o.last = 4;
  EXPECT_EQ(
      errorOf([&] { ld::convertDataset((dir / "seq").string(), (dir / "cut2").string(), o); }),
      "--from and --to must satisfy 0 <= from <= to < 4 (got 1, 4)");
}
