// Tests of the ViSP / ROS exports and of minimal OpenCV input
// (calibration/camera_export.hpp, calibration_file.hpp): round trips, what each format
// can and cannot carry, and the error messages of malformed files.
//
// Tolerances: the files print 17 significant digits, so values round-trip to ~1 ulp;
// derived quantities (rig from ROS R/P, E/F) go through a few 3x3 products and
// inversions, ~1e-12 relative. Seeded: LINEWORK_SEED; trials LINEWORK_TRIALS (20).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <support/error_text.hpp>
#include <support/files.hpp>
#include <support/property.hpp>

#include <linework/calibration/calibration_file.hpp>
#include <linework/calibration/camera_export.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

namespace lc = linework::calibration;
namespace lm = linework::models;
namespace fs = std::filesystem;
using linework::testing::errorOf;
using linework::testing::readText;
using linework::testing::replay;
using linework::testing::uniform;
using linework::testing::writeText;
using ::testing::HasSubstr;

namespace {

lm::PinholeCamera randomCamera(std::mt19937_64& rng, bool full_distortion = true) {
  const double fx = uniform(rng, 450, 700);
  lm::Distortion d{uniform(rng, -0.2, 0.05), 0, 0, 0, 0};
  if (full_distortion) {
    d = {d.k1, uniform(rng, -0.02, 0.08), uniform(rng, -1e-3, 1e-3), uniform(rng, -1e-3, 1e-3),
         uniform(rng, -0.01, 0.01)};
  }
  return lm::PinholeCamera(640, 480, fx, fx * uniform(rng, 0.99, 1.01),
                           319.5 + uniform(rng, -15, 15), 239.5 + uniform(rng, -15, 15), d);
}

lm::StereoRig randomRig(std::mt19937_64& rng) {
  const Eigen::Vector3d t(uniform(rng, 0.1, 0.5), uniform(rng, -0.01, 0.01),
                          uniform(rng, -0.01, 0.01));
  const Eigen::Vector3d rotvec(uniform(rng, -0.05, 0.05), uniform(rng, -0.05, 0.05),
                               uniform(rng, -0.05, 0.05));
  return {randomCamera(rng), randomCamera(rng), lm::fromRotationVector(t, rotvec)};
}

void expectSameCamera(const lm::PinholeCamera& a, const lm::PinholeCamera& b, double tol) {
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  EXPECT_LE((a.intrinsics() - b.intrinsics()).cwiseAbs().maxCoeff(),
            tol * a.intrinsics().cwiseAbs().maxCoeff());
}

void expectSameRig(const lm::StereoRig& a, const lm::StereoRig& b, double tol) {
  expectSameCamera(a.left, b.left, tol);
  expectSameCamera(a.right, b.right, tol);
  EXPECT_LE((a.T_left_right.matrix() - b.T_left_right.matrix()).cwiseAbs().maxCoeff(), tol);
}

/// 1-based line of the first line starting with `prefix`.
int lineOf(const std::string& text, const std::string& prefix) {
  int line = 1;
  for (std::size_t at = 0; at < text.size(); at = text.find('\n', at) + 1, ++line) {
    if (text.compare(at, prefix.size(), prefix) == 0) return line;
    if (text.find('\n', at) == std::string::npos) break;
  }
  return 0;
}

class CameraExport : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = linework::testing::testTempDir(); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

const char* kMinimal = R"(%YAML:1.0
---
image_width: 640
image_height: 480
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 554.25, 0., 319.5, 0., 554.25, 239.5, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.05, 0.01, 0., 0., 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 555.0, 0., 320.5, 0., 555.0, 240.5, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.04, 0.01, 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -0.3, 0., 0. ]
)";

}  // namespace

// A file with only M1 D1 M2 D2 R T and the image size is valid input; E, F and the
// rectification are computed exactly as the writer would.
TEST_F(CameraExport, MinimalOpenCvFileIsValidInput) {
  writeText(file("min.yaml"), kMinimal);
  const lc::StereoCalibration c = lc::readStereoCalibration(file("min.yaml"));
  EXPECT_NEAR(c.rig.baselineMetres(), 0.3, 1e-15);
  EXPECT_EQ(c.rig.right.cx(), 320.5);
  const lc::StereoCalibration expected = lc::makeStereoCalibration(c.rig);
  EXPECT_LE((c.E - expected.E).norm(), 1e-12);
  EXPECT_LE((c.F - expected.F).norm(), 1e-12 * expected.F.norm());
  EXPECT_LE((c.rectification.P2 - expected.rectification.P2).norm(), 1e-9);
  EXPECT_LE((c.rectification.Q - expected.rectification.Q).norm(), 1e-9);
  // Written back, it is a complete file that reads the same.
  lc::writeStereoCalibration(file("full.yaml"), c);
  const std::string full = readText(file("full.yaml"));
  for (const char* key : {"E:", "F:", "R1:", "R2:", "P1:", "P2:", "Q:"}) {
    EXPECT_THAT(full, HasSubstr(key));
  }
  expectSameRig(lc::readStereoCalibration(file("full.yaml")).rig, c.rig, 1e-15);
}

TEST_F(CameraExport, PartialRectificationIsRejected) {
  std::string text = kMinimal;
  text +=
      "R1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., "
      "0., 0., 0., 1. ]\n";
  writeText(file("partial.yaml"), text);
  EXPECT_EQ(errorOf([&] { lc::readStereoCalibration(file("partial.yaml")); }),
            file("partial.yaml") +
                ": missing key 'R2': give all of R1 R2 P1 P2 Q or none (then they are computed)");
  std::string no_t = kMinimal;
  no_t.resize(no_t.find("T: !!"));
  writeText(file("no_t.yaml"), no_t);
  EXPECT_THAT(errorOf([&] { lc::readStereoCalibration(file("no_t.yaml")); }),
              HasSubstr("missing key 'T'"));
}

// ROS camera_info: plumb_bob is OpenCV's model, so a stereo pair round-trips exactly
// (to the rounding of 17 digits through a few matrix products).
TEST_F(CameraExport, RosStereoRoundTrip) {
  auto rng = linework::testing::rng();
  const int n = linework::testing::trials(20);
  for (int i = 0; i < n; ++i) {
    const lc::StereoCalibration calib = lc::makeStereoCalibration(randomRig(rng));
    lc::writeRosStereo(file("left.yaml"), file("right.yaml"), calib);
    const lc::StereoCalibration read = lc::readRosStereo(file("left.yaml"), file("right.yaml"));
    SCOPED_TRACE("trial " + std::to_string(i) + replay());
    expectSameRig(read.rig, calib.rig, 1e-12);
    EXPECT_LE((read.rectification.Q - calib.rectification.Q).norm(),
              1e-9 * calib.rectification.Q.norm());
    EXPECT_LE((read.F / read.F.norm() - calib.F / calib.F.norm()).norm(), 1e-9);
  }
  const std::string left = readText(file("left.yaml"));
  for (const char* key :
       {"image_width: 640", "image_height: 480", "camera_name: left",
        "camera_matrix:", "distortion_model: plumb_bob", "distortion_coefficients:",
        "rectification_matrix:", "projection_matrix:", "rows: 3", "cols: 4"}) {
    EXPECT_THAT(left, HasSubstr(key));
  }
  // Mono camera_info.
  const lm::PinholeCamera cam = randomCamera(rng);
  lc::writeRosCameraInfo(file("mono.yaml"), cam, "wrist");
  const lc::RosCameraInfo info = lc::readRosCameraInfo(file("mono.yaml"));
  expectSameCamera(info.camera, cam, 1e-15);
  EXPECT_EQ(info.camera_name, "wrist");
  EXPECT_TRUE(info.rectification.isIdentity());
  EXPECT_EQ(info.projection.leftCols<3>(), cam.cameraMatrix());
}

// rosStereoCalibration, the R/P -> rig step of readRosStereo and of the ROS bag importer:
// the rig of a rectified pair comes back (1e-12 as RosStereoRoundTrip); an offset common
// to both P (t_l = t_r + baseline, t_l != 0) gives the same rig, since only t_l - t_r
// enters; degenerate pairs give the documented texts.
TEST_F(CameraExport, RosStereoCalibrationFromRAndP) {
  auto rng = linework::testing::rng();
  const int n = linework::testing::trials(20);
  for (int i = 0; i < n; ++i) {
    const lm::StereoRig rig = randomRig(rng);
    const lc::StereoRectification rect = lc::computeRectification(rig);
    lc::RosCameraInfo left(rig.left), right(rig.right);
    left.rectification = rect.R1;
    left.projection = rect.P1;
    right.rectification = rect.R2;
    right.projection = rect.P2;
    SCOPED_TRACE("trial " + std::to_string(i) + replay());
    const lc::StereoCalibration c = lc::rosStereoCalibration(left, right);
    expectSameRig(c.rig, rig, 1e-12);
    EXPECT_EQ(c.rectification.P2, rect.P2);
    EXPECT_EQ(c.rectification.R1, rect.R1);
    // Shift both rectified centres by (0.7, -0.2, 0) m: P(0,3) += fx' 0.7, P(1,3) += fy' (-0.2).
    for (lc::RosCameraInfo* info : {&left, &right}) {
      info->projection(0, 3) += info->projection(0, 0) * 0.7;
      info->projection(1, 3) += info->projection(1, 1) * -0.2;
    }
    expectSameRig(lc::rosStereoCalibration(left, right).rig, rig, 1e-12);
  }
  const lm::PinholeCamera cam = randomCamera(rng);
  lc::RosCameraInfo mono(cam);
  mono.projection.leftCols<3>() = cam.cameraMatrix();
  EXPECT_EQ(errorOf([&] { lc::rosStereoCalibration(mono, mono); }),
            "no stereo baseline (P(0,3) and P(1,3) are the same in both cameras; the CameraInfo "
            "of a rectified stereo pair is needed for the extrinsics)");
  lc::RosCameraInfo no_focal = mono;
  no_focal.projection(0, 0) = 0;
  EXPECT_EQ(errorOf([&] { lc::rosStereoCalibration(no_focal, mono); }),
            "the left camera's projection_matrix has no positive focal length");
  EXPECT_EQ(errorOf([&] { lc::rosStereoCalibration(mono, no_focal); }),
            "the right camera's projection_matrix has no positive focal length");
  const lc::RosCameraInfo small(lm::PinholeCamera(320, 240, 300, 300, 160, 120));
  EXPECT_EQ(errorOf([&] { lc::rosStereoCalibration(mono, small); }),
            "the right camera's image size 320x240 differs from the left camera's (640x480)");
}

// The ViSP XML is read back by ViSP's own vpXmlParserCamera (readVispCamera uses it).
// Without distortion the intrinsics are exact; with k1 only, kud = k1 exactly (the same
// polynomial), so the read-back camera equals the original.
TEST_F(CameraExport, VispRoundTripThroughVpXmlParserCamera) {
  auto rng = linework::testing::rng();
  const lm::PinholeCamera radial = randomCamera(rng, /*full_distortion=*/false);
  const lc::VispDistortionFit fit = lc::writeVispCamera(file("cam.xml"), radial, "wrist");
  EXPECT_NEAR(fit.kud, radial.distortion().k1, 1e-12);
  EXPECT_LE(fit.forward_max_px, 1e-9);
  EXPECT_GT(fit.grid_points, 400);
  expectSameCamera(lc::readVispCamera(file("cam.xml"), "wrist"), radial, 1e-15);
  const lm::PinholeCamera ideal =
      lc::readVispCamera(file("cam.xml"), "wrist", lc::VispModel::kWithoutDistortion);
  EXPECT_TRUE(ideal.distortion().isZero());
  EXPECT_EQ(ideal.fx(), radial.fx());
  EXPECT_EQ(ideal.cy(), radial.cy());
  EXPECT_THAT(readText(file("cam.xml")), HasSubstr("<type>perspectiveProjWithDistortion</type>"));
  // kdu inverts kud to first order: kdu ~ -kud.
  EXPECT_NEAR(fit.kdu, -fit.kud, 0.5 * std::abs(fit.kud) + 1e-3);

  // A stereo export with extrinsics round-trips the rig; the intrinsics become ViSP's
  // k1-only model, whose fit error is reported.
  const lc::StereoCalibration calib = lc::makeStereoCalibration(randomRig(rng));
  const lc::VispExport out = lc::writeVispStereo(file("stereo.xml"), calib, file("rMl.txt"));
  EXPECT_GT(out.left.forward_rms_px, 0.0);
  EXPECT_THAT(out.left.report(), HasSubstr("px rms"));
  const lc::StereoCalibration read =
      lc::readVispStereo(file("stereo.xml"), file("rMl.txt"), lc::VispModel::kWithoutDistortion);
  EXPECT_LE(
      (read.rig.T_left_right.matrix() - calib.rig.T_left_right.matrix()).cwiseAbs().maxCoeff(),
      1e-15);
  EXPECT_EQ(read.rig.right.fx(), calib.rig.right.fx());
  EXPECT_EQ(lc::readVispStereo(file("stereo.xml"), file("rMl.txt")).rig.left.distortion().k1,
            out.left.kud);
}

TEST_F(CameraExport, MalformedRosFilesSayWhereAndWhat) {
  auto rng = linework::testing::rng();
  lc::writeRosCameraInfo(file("ok.yaml"), randomCamera(rng));
  const std::string ok = readText(file("ok.yaml"));
  const auto errorFor = [&](const std::string& text) {
    writeText(file("bad.yaml"), text);
    return errorOf([&] { lc::readRosCameraInfo(file("bad.yaml")); });
  };
  const std::string bad = file("bad.yaml");
  EXPECT_EQ(errorOf([&] { lc::readRosCameraInfo(file("absent.yaml")); }),
            file("absent.yaml") + ": cannot open camera_info file: No such file or directory");
  std::string no_width = ok;
  no_width.erase(0, no_width.find('\n') + 1);
  EXPECT_THAT(errorFor(no_width), HasSubstr("missing key 'image_width'"));
  std::string shape = ok;
  shape.replace(shape.find("rows: 3\n  cols: 4"), 17, "rows: 3\n  cols: 3");
  EXPECT_EQ(errorFor(shape), bad + ":" + std::to_string(lineOf(shape, "projection_matrix:")) +
                                 ": projection_matrix must be 3x4, got 3x3");
  std::string model = ok;
  model.replace(model.find("plumb_bob"), 9, "equidistant");
  EXPECT_THAT(errorFor(model),
              HasSubstr(bad + ":" + std::to_string(lineOf(model, "distortion_model:")) + ":"));
  EXPECT_THAT(errorFor(model), HasSubstr("distortion_model 'equidistant' is not supported"));
  std::string list_model = ok;
  list_model.replace(list_model.find("plumb_bob"), 9, "[plumb_bob]");
  EXPECT_THAT(errorFor(list_model), HasSubstr("key 'distortion_model' must be a string"));
  std::string data = ok;
  data.replace(data.find("data: [") + 7, 0, "1, ");
  EXPECT_THAT(errorFor(data), HasSubstr("camera_matrix: data has 10 numbers, rows x cols = 9"));
  EXPECT_THAT(errorFor("image_width: [640\n"), HasSubstr(bad + ":2:"));
  EXPECT_THAT(errorFor("image_width: [640\n"), HasSubstr("YAML syntax error"));
  std::string fx = ok;
  fx.replace(fx.find("data: [") + 7, 0, "-");
  EXPECT_THAT(errorFor(fx), HasSubstr("fx_px must be finite and > 0"));
  // A mono file is not a stereo pair: no baseline.
  lc::writeRosCameraInfo(file("ok2.yaml"), randomCamera(rng));
  EXPECT_THAT(errorOf([&] { lc::readRosStereo(file("ok.yaml"), file("ok2.yaml")); }),
              HasSubstr("no baseline"));
}

TEST_F(CameraExport, MalformedVispFilesSayWhat) {
  auto rng = linework::testing::rng();
  const lm::PinholeCamera cam = randomCamera(rng);
  lc::writeVispCamera(file("cam.xml"), cam, "left");
  EXPECT_EQ(errorOf([&] { lc::readVispCamera(file("cam.xml"), "right"); }),
            file("cam.xml") +
                ": no <camera> named 'right' with a <model> of type perspectiveProjWithDistortion "
                "(vpXmlParserCamera::parse failed)");
  writeText(file("junk.xml"), "hello\n");
  EXPECT_EQ(errorOf([&] { lc::readVispCamera(file("junk.xml"), "left"); }),
            file("junk.xml") + ": not a ViSP camera XML file (no <root> element)");
  writeText(file("rMl.txt"), "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  lc::writeVispStereo(file("stereo.xml"), lc::makeStereoCalibration(randomRig(rng)));
  EXPECT_EQ(errorOf([&] { lc::readVispStereo(file("stereo.xml"), file("rMl.txt")); }),
            file("rMl.txt") + ": expected 16 numbers (a 4x4 vpHomogeneousMatrix), got 12");
  writeText(file("rMl.txt"), "1 0 0 -0.3\n0 1 0 0\n0 0 2 0\n0 0 0 1\n");
  EXPECT_EQ(errorOf([&] { lc::readVispStereo(file("stereo.xml"), file("rMl.txt")); }),
            file("rMl.txt") + ": not a rigid transform (rotation within 1e-6, last row 0 0 0 1)");
  EXPECT_THAT(errorOf([&] { lc::writeVispCamera(file("x.xml"), cam, "a<b"); }),
              HasSubstr("camera name must be non-empty"));
  EXPECT_FALSE(fs::exists(file("x.xml")));
}

// A failed write leaves nothing at the target path (writers are atomic).
TEST_F(CameraExport, FailedWriteLeavesNoFile) {
  auto rng = linework::testing::rng();
  const std::string path = file("no/such/folder/left.yaml");
  EXPECT_THAT(errorOf([&] { lc::writeRosCameraInfo(path, randomCamera(rng)); }),
              HasSubstr("cannot write camera_info file '" + path + "'"));
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir_));
}
