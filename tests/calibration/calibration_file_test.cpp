// Tests of the stereo calibration file (calibration/calibration_file.hpp): round trip,
// epipolar geometry of the written E and F, rectification, and the error messages.
//
// Trials: the file round trip writes and fsyncs a file per trial, so it runs
// LINEWORK_TRIALS / 100 trials (100 by default); the in-memory properties run
// LINEWORK_TRIALS (10000 by default). Seed: LINEWORK_SEED.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <support/files.hpp>
#include <support/property.hpp>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

namespace lc = linework::calibration;
namespace lm = linework::models;
namespace fs = std::filesystem;
using linework::testing::trials;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

using linework::testing::replay;
using linework::testing::uniform;

lm::PinholeCamera randomCamera(std::mt19937_64& rng) {
  const double fx = uniform(rng, 450, 700);
  return lm::PinholeCamera(
      640, 480, fx, fx * uniform(rng, 0.99, 1.01), 319.5 + uniform(rng, -15, 15),
      239.5 + uniform(rng, -15, 15),
      {uniform(rng, -0.2, 0.05), uniform(rng, -0.02, 0.08), uniform(rng, -1e-3, 1e-3),
       uniform(rng, -1e-3, 1e-3), uniform(rng, -0.01, 0.01)});
}

/// A side-by-side rig: right camera at about +0.3 m along x of the left one, axes
/// within a few degrees of parallel.
lm::StereoRig randomRig(std::mt19937_64& rng) {
  const Eigen::Vector3d t(uniform(rng, 0.1, 0.5), uniform(rng, -0.01, 0.01),
                          uniform(rng, -0.01, 0.01));
  const Eigen::Vector3d rotvec(uniform(rng, -0.05, 0.05), uniform(rng, -0.05, 0.05),
                               uniform(rng, -0.05, 0.05));
  return {randomCamera(rng), randomCamera(rng), lm::fromRotationVector(t, rotvec)};
}

lm::StereoRig nominalRig() {
  const double f = 320.0 / std::tan(M_PI / 6);
  const lm::PinholeCamera cam(640, 480, f, f, 319.5, 239.5, {-0.05, 0.01, 0, 0, 0});
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  T_left_right.translation() = Eigen::Vector3d(0.3, 0, 0);
  return {cam, cam, T_left_right};
}

double maxAbsDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

/// A scratch folder, removed at the end of the test.
class CalibrationFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("linework_calibration_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  static std::string readText(const std::string& path) { return linework::testing::readText(path); }
  static void writeText(const std::string& path, const std::string& text) {
    linework::testing::writeText(path, text);
  }

  /// A valid file of the nominal rig, as text.
  std::string nominalText() {
    const std::string path = file("nominal.yaml");
    lc::writeStereoCalibration(path, lc::makeStereoCalibration(nominalRig(), 0.25));
    return readText(path);
  }

  /// 1-based line of the top-level key in `text` (0 if absent).
  static int lineOf(const std::string& text, const std::string& key) {
    std::istringstream in(text);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (line.rfind(key + ":", 0) == 0) return n;
    }
    return 0;
  }

  /// Replaces the block of top-level `key` (its line and the indented lines under it)
  /// by `block` (which may be empty to delete the key).
  static std::string replaceKey(const std::string& text, const std::string& key,
                                const std::string& block) {
    std::istringstream in(text);
    std::string line, out;
    bool inside = false;
    while (std::getline(in, line)) {
      if (line.rfind(key + ":", 0) == 0) {
        inside = true;
        out += block;
        continue;
      }
      if (inside && !line.empty() && line[0] == ' ') continue;
      inside = false;
      out += line + "\n";
    }
    return out;
  }

  /// Where readError() puts the text it reads.
  std::string editedPath() const { return file("edited.yaml"); }

  /// The ParseError's what() when reading `text` as a file (fails the test if none).
  std::string readError(const std::string& text) {
    const std::string path = editedPath();
    writeText(path, text);
    try {
      lc::readStereoCalibration(path);
    } catch (const lm::ParseError& e) {
      EXPECT_EQ(e.where().file, path);
      return e.what();
    }
    ADD_FAILURE() << "no ParseError for\n" << text;
    return "";
  }

  fs::path dir_;
};

}  // namespace

// The file prints doubles with 17 significant digits (OpenCV's "%.16e"), which parse back
// to the same double, so intrinsics, E, F and the rectification come back bit-exact.
// T_left_right goes through two inversions and a re-orthonormalisation (SVD), each
// exact to a few eps on unit-size numbers: 1e-12 leaves a 1000x margin.
TEST_F(CalibrationFile, WriteThenReadRoundTripIsExact) {
  auto rng = linework::testing::rng(31);
  const std::string path = file("stereo.yaml");
  for (int i = 0, n = std::max(1, trials(10000) / 100); i < n; ++i) {
    const lm::StereoRig rig = randomRig(rng);
    lc::StereoStdDevs sd;
    if (i % 2 == 0) {
      sd.intrinsics_left = Eigen::Matrix<double, 9, 1>::Random().cwiseAbs();
      sd.extrinsics = Eigen::Matrix<double, 6, 1>::Random().cwiseAbs();
    }
    if (i % 3 == 0) sd.intrinsics_right = Eigen::Matrix<double, 9, 1>::Random().cwiseAbs();
    const std::optional<double> rms = i % 4 == 3 ? std::nullopt : std::optional(uniform(rng, 0, 1));
    const auto written = lc::makeStereoCalibration(rig, rms, sd);
    lc::writeStereoCalibration(path, written);
    const auto read = lc::readStereoCalibration(path);

    ASSERT_EQ(read.rig.left.width(), 640);
    ASSERT_EQ(read.rig.right.height(), 480);
    ASSERT_LE(maxAbsDiff(read.rig.left.intrinsics(), rig.left.intrinsics()), 1e-12)
        << i << replay();
    ASSERT_LE(maxAbsDiff(read.rig.right.intrinsics(), rig.right.intrinsics()), 1e-12) << i;
    ASSERT_LE(maxAbsDiff(read.rig.T_left_right.matrix(), rig.T_left_right.matrix()), 1e-12) << i;
    ASSERT_EQ(read.rms_px.has_value(), rms.has_value());
    if (rms) {
      ASSERT_EQ(*read.rms_px, *rms);
    }
    ASSERT_EQ(read.std_devs.intrinsics_left.has_value(), sd.intrinsics_left.has_value());
    ASSERT_EQ(read.std_devs.intrinsics_right.has_value(), sd.intrinsics_right.has_value());
    ASSERT_EQ(read.std_devs.extrinsics.has_value(), sd.extrinsics.has_value());
    if (sd.intrinsics_left) {
      ASSERT_EQ(*read.std_devs.intrinsics_left, *sd.intrinsics_left);
    }
    if (sd.intrinsics_right) {
      ASSERT_EQ(*read.std_devs.intrinsics_right, *sd.intrinsics_right);
    }
    if (sd.extrinsics) {
      ASSERT_EQ(*read.std_devs.extrinsics, *sd.extrinsics);
    }
    // Derived products: the writer recomputed them from the rig, exactly as
    // makeStereoCalibration did.
    const auto rel = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
      return maxAbsDiff(a, b) / std::max(1.0, b.cwiseAbs().maxCoeff());
    };
    ASSERT_LE(rel(read.E, written.E), 1e-12) << i;
    ASSERT_LE(rel(read.F, written.F), 1e-12) << i;
    ASSERT_LE(rel(read.rectification.R1, written.rectification.R1), 1e-12) << i;
    ASSERT_LE(rel(read.rectification.R2, written.rectification.R2), 1e-12) << i;
    ASSERT_LE(rel(read.rectification.P1, written.rectification.P1), 1e-12) << i;
    ASSERT_LE(rel(read.rectification.P2, written.rectification.P2), 1e-12) << i;
    ASSERT_LE(rel(read.rectification.Q, written.rectification.Q), 1e-12) << i;
  }
  // Nothing but the file itself is left in the folder (the temporary was renamed).
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, 1);
}

// OpenCV's convention in the file: p_right = R p_left + T. For the nominal rig (right
// camera 0.3 m along +x of the left) that is R = I, T = (-0.3, 0, 0).
TEST_F(CalibrationFile, FollowsOpenCvExtrinsicConvention) {
  const std::string text = nominalText();
  EXPECT_NE(
      text.find("R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., "
                "0., 1., 0., 0., 0., 1. ]"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ "
                      "-2.9999999999999999e-01, 0., 0. ]"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.rfind("%YAML:1.0\n---\n", 0), 0u);
  const auto read = lc::readStereoCalibration(file("nominal.yaml"));
  EXPECT_LT((read.rig.T_left_right.translation() - Eigen::Vector3d(0.3, 0, 0)).norm(), 1e-15);
  EXPECT_NEAR(read.rig.baselineMetres(), 0.3, 1e-15);
  EXPECT_EQ(*read.rms_px, 0.25);
}

// x2^T E x1 = 0 and m2^T F m1 = 0 for the undistorted projections of any point. In
// floating point each of the 9 products E_ij x2_i x1_j carries a relative error of a
// few eps (from E or F itself: a product of R, T and, for F, two inverted camera
// matrices; from the transform of the point; from the product), so the residual is
// bounded by c eps |x2|^T |E| |x1| with |.| elementwise. c = 64 covers those few eps
// per factor with a margin; a wrong convention (R^T, -T, E^T) gives residuals ~1e-1 of
// that scale.
TEST_F(CalibrationFile, EssentialAndFundamentalSatisfyTheEpipolarConstraint) {
  auto rng = linework::testing::rng(37);
  const std::string path = file("stereo.yaml");
  const int rigs = 20;
  const int points_per_rig = std::max(1, trials(10000) / rigs);
  double worst_ratio = 0;
  for (int r = 0; r < rigs; ++r) {
    lc::writeStereoCalibration(path, lc::makeStereoCalibration(randomRig(rng)));
    const auto calib = lc::readStereoCalibration(path);
    const Eigen::Isometry3d T_right_left = calib.rig.T_right_left();
    const Eigen::Matrix3d K1 = calib.rig.left.cameraMatrix(), K2 = calib.rig.right.cameraMatrix();
    for (int i = 0; i < points_per_rig; ++i) {
      const Eigen::Vector3d p_left(uniform(rng, -3, 3), uniform(rng, -2, 2), uniform(rng, 0.5, 20));
      const Eigen::Vector3d p_right = T_right_left * p_left;
      const Eigen::Vector3d x1 = p_left / p_left.z(), x2 = p_right / p_right.z();
      const double e_residual = std::abs(x2.dot(calib.E * x1));
      const double e_scale = x2.norm() * calib.E.norm() * x1.norm();
      ASSERT_LE(e_residual, 64 * kEps * e_scale) << "rig " << r << " point " << i << replay();
      const Eigen::Vector3d m1 = K1 * x1, m2 = K2 * x2;
      const double f_residual = std::abs(m2.dot(calib.F * m1));
      const double f_scale = m2.norm() * calib.F.norm() * m1.norm();
      ASSERT_LE(f_residual, 64 * kEps * f_scale) << "rig " << r << " point " << i << replay();
      worst_ratio =
          std::max({worst_ratio, e_residual / (kEps * e_scale), f_residual / (kEps * f_scale)});
    }
  }
  RecordProperty("worst_residual_in_eps", std::to_string(worst_ratio));
}

// The rectification makes epipolar lines rows: the rectified projections of a point have
// the same v in both images, and Q maps (u1, v1, u1 - u2) back to the point in the
// rectified left frame. Both hold to rounding (~1e-12 px on 1e3 px; ~1e-12 relative).
TEST_F(CalibrationFile, RectificationAlignsRowsAndQReprojects) {
  auto rng = linework::testing::rng(41);
  for (int r = 0; r < 20; ++r) {
    const auto calib = lc::makeStereoCalibration(randomRig(rng));
    const auto& rect = calib.rectification;
    EXPECT_TRUE(lm::isRotation(rect.R1));
    EXPECT_TRUE(lm::isRotation(rect.R2));
    for (int i = 0, n = std::max(1, trials(10000) / 20); i < n; ++i) {
      const Eigen::Vector3d p_left(uniform(rng, -3, 3), uniform(rng, -2, 2), uniform(rng, 1, 20));
      const Eigen::Vector3d p_rect1 = rect.R1 * p_left;
      // R2 p_right and R1 p_left differ only by the rectified baseline along x.
      const Eigen::Vector3d p_rect2 = rect.R2 * (calib.rig.T_right_left() * p_left);
      ASSERT_LT(std::abs(p_rect2.y() - p_rect1.y()) + std::abs(p_rect2.z() - p_rect1.z()),
                1e-12 * 20);
      const Eigen::Vector3d m1 = rect.P1 * p_rect1.homogeneous();
      const Eigen::Vector3d m2 = rect.P2 * p_rect1.homogeneous();
      const Eigen::Vector2d u1 = m1.hnormalized(), u2 = m2.hnormalized();
      ASSERT_LT(std::abs(u1.y() - u2.y()), 1e-9) << r << " " << i;
      const Eigen::Vector4d X = rect.Q * Eigen::Vector4d(u1.x(), u1.y(), u1.x() - u2.x(), 1.0);
      ASSERT_LT((X.hnormalized() - p_rect1).norm(), 1e-9 * p_rect1.norm()) << r << " " << i;
    }
  }
}

TEST_F(CalibrationFile, CommentIsWrittenAfterTheHeader) {
  const std::string path = file("commented.yaml");
  lc::WriteOptions options;
  options.comment = "Nominal design.\nSecond line.";
  lc::writeStereoCalibration(path, lc::makeStereoCalibration(nominalRig()), options);
  EXPECT_EQ(readText(path).rfind(
                "%YAML:1.0\n---\n# Nominal design.\n# Second line.\nimage_width: 640\n", 0),
            0u);
  EXPECT_NO_THROW(lc::readStereoCalibration(path));
}

TEST_F(CalibrationFile, WriteReplacesAnExistingFileAndReportsUnwritablePaths) {
  const std::string path = file("stereo.yaml");
  writeText(path, "old contents\n");
  lc::writeStereoCalibration(path, lc::makeStereoCalibration(nominalRig()));
  EXPECT_NO_THROW(lc::readStereoCalibration(path));
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                fs::perms::others_read);
  const std::string bad = file("no_such_folder/stereo.yaml");
  try {
    lc::writeStereoCalibration(bad, lc::makeStereoCalibration(nominalRig()));
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write calibration file '" + bad +
                  "': cannot create a temporary file: No such file or directory");
  }
}

TEST_F(CalibrationFile, RigsThatCannotBeWrittenAreRejected) {
  auto rig = nominalRig();
  rig.T_left_right.translation().setZero();
  EXPECT_THROW(lc::makeStereoCalibration(rig), std::invalid_argument);
  lc::StereoCalibration calib(nominalRig());
  calib.rms_px = -1;
  EXPECT_THROW(lc::writeStereoCalibration(file("x.yaml"), calib), std::invalid_argument);
  auto mixed = nominalRig();
  mixed.right = lm::PinholeCamera(800, 600, 500, 500, 399.5, 299.5);
  try {
    lc::computeRectification(mixed);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "stereo rig: cameras have different image sizes (left 640x480, right 800x600); the "
              "calibration file stores one image size");
  }
  EXPECT_FALSE(fs::exists(file("x.yaml")));
}

TEST_F(CalibrationFile, MissingFileIsAParseErrorNamingTheFile) {
  const std::string path = file("absent.yaml");
  try {
    lc::readStereoCalibration(path);
    ADD_FAILURE() << "no error";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": cannot open calibration file: No such file or directory");
    EXPECT_EQ(e.where().file, path);
  }
}

TEST_F(CalibrationFile, MissingKeyIsNamed) {
  const std::string text = nominalText();
  const std::string path = editedPath();
  EXPECT_EQ(readError(replaceKey(text, "image_height", "")),
            path + ": missing key 'image_height' (image height in pixels)");
  // E, F and the rectification are derived when absent (issue 4: a minimal file is valid
  // input), but the rectification is all or nothing.
  EXPECT_EQ(readError(replaceKey(text, "Q", "")),
            path + ": missing key 'Q': give all of R1 R2 P1 P2 Q or none (then they are computed)");
  EXPECT_EQ(readError(replaceKey(text, "D2", "")),
            path + ": missing key 'D2' (distortion of camera 2 (right))");
  // The optional keys may be left out.
  writeText(path, replaceKey(text, "rms_px", ""));
  EXPECT_FALSE(lc::readStereoCalibration(path).rms_px.has_value());
}

TEST_F(CalibrationFile, WrongShapeIsNamedWithTheLine) {
  const std::string text = nominalText();
  const std::string path = editedPath();
  const std::string edited = replaceKey(
      text, "T", "T: !!opencv-matrix\n   rows: 2\n   cols: 1\n   dt: d\n   data: [ -0.3, 0. ]\n");
  EXPECT_EQ(readError(edited),
            path + ":" + std::to_string(lineOf(edited, "T")) +
                ": T must be a 3x1 matrix (translation from camera 1 to camera 2, m), got 2x1");
  const std::string p2 = replaceKey(text, "P2",
                                    "P2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   "
                                    "data: [ 1, 0, 0, 0, 1, 0, 0, 0, 1 ]\n");
  EXPECT_EQ(readError(p2),
            path + ":" + std::to_string(lineOf(p2, "P2")) +
                ": P2 must be a 3x4 matrix (rectified projection of camera 2), got 3x3");
  const std::string scalar = replaceKey(text, "M1", "M1: 554.0\n");
  EXPECT_EQ(readError(scalar),
            path + ":" + std::to_string(lineOf(scalar, "M1")) +
                ": key 'M1' must be an !!opencv-matrix (camera matrix of camera 1 (left))");
  const std::string short_data = replaceKey(
      text, "R1", "R1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1, 0, 0 ]\n");
  EXPECT_NE(readError(short_data)
                .find(":" + std::to_string(lineOf(short_data, "R1")) +
                      ": key 'R1' is not a valid !!opencv-matrix"),
            std::string::npos);
  const std::string width = replaceKey(text, "image_width", "image_width: wide\n");
  EXPECT_EQ(readError(width), path + ":" + std::to_string(lineOf(width, "image_width")) +
                                  ": key 'image_width' must be an integer (image width in pixels)");
}

TEST_F(CalibrationFile, CameraValidationFailuresBecomeParseErrors) {
  const std::string text = nominalText();
  const std::string path = editedPath();
  const std::string negative = replaceKey(text, "M1",
                                          "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n "
                                          "  data: [ -554., 0., 319.5, 0., 554., "
                                          "239.5, 0., 0., 1. ]\n");
  EXPECT_EQ(
      readError(negative),
      path + ":" + std::to_string(lineOf(negative, "M1")) +
          ": camera 1 (left) (M1, D1): PinholeCamera: fx_px must be finite and > 0, got -554");
  const std::string skewed = replaceKey(text, "M2",
                                        "M2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   "
                                        "data: [ 554., 0.5, 319.5, 0., 554., "
                                        "239.5, 0., 0., 1. ]\n");
  EXPECT_EQ(readError(skewed),
            path + ":" + std::to_string(lineOf(skewed, "M2")) +
                ": M2 must have the form [fx 0 cx; 0 fy cy; 0 0 1] (no skew), got "
                "[554 0.5 319.5; 0 554 239.5; 0 0 1]");
  const std::string rational = replaceKey(text, "D1",
                                          "D1: !!opencv-matrix\n   rows: 1\n   cols: 8\n   dt: d\n "
                                          "  data: [ -0.05, 0.01, 0., 0., 0., 0.1, 0., 0. ]\n");
  EXPECT_EQ(readError(rational),
            path + ":" + std::to_string(lineOf(rational, "D1")) +
                ": D1 has k4 = 0.1: OpenCV's rational, thin-prism and tilt terms are not supported "
                "(models::PinholeCamera has k1 k2 p1 p2 k3 only)");
  // Eight coefficients with zero rational terms, or four (k3 = 0), read fine.
  const std::string eight = replaceKey(text, "D1",
                                       "D1: !!opencv-matrix\n   rows: 1\n   cols: 8\n   dt: d\n   "
                                       "data: [ -0.05, 0.01, 0., 0., 0., 0., 0., 0. ]\n");
  writeText(path, eight);
  EXPECT_EQ(lc::readStereoCalibration(path).rig.left.distortion().k1, -0.05);
  const std::string four = replaceKey(
      text, "D2",
      "D2: !!opencv-matrix\n   rows: 4\n   cols: 1\n   dt: d\n   data: [ -0.05, 0.01, 0., 0. ]\n");
  writeText(path, four);
  EXPECT_EQ(lc::readStereoCalibration(path).rig.right.distortion().k3, 0.0);
  const std::string nan = replaceKey(
      text, "D2",
      "D2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ .nan, 0., 0., 0., 0. ]\n");
  EXPECT_EQ(readError(nan),
            path + ":" + std::to_string(lineOf(nan, "D2")) + ": D2(0,0) is not finite: nan");
}

TEST_F(CalibrationFile, InconsistentExtrinsicsAreRejected) {
  const std::string text = nominalText();
  const std::string path = editedPath();
  // T edited by hand without E and F.
  const std::string moved = replaceKey(
      text, "T",
      "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.3, 0.05, 0. ]\n");
  const std::string e = readError(moved);
  EXPECT_EQ(
      e.rfind(path + ":" + std::to_string(lineOf(moved, "E")) + ": E is not proportional to [T]x R",
              0),
      0u)
      << e;
  const std::string not_rotation =
      replaceKey(text, "R",
                 "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0.1, 0., "
                 "0., 1., 0., 0., 0., 1. ]\n");
  EXPECT_EQ(readError(not_rotation),
            path + ":" + std::to_string(lineOf(not_rotation, "R")) +
                ": R is not a rotation matrix (R^T R = I and det R = +1 within 1e-6)");
  const std::string zero = replaceKey(
      text, "T", "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ 0., 0., 0. ]\n");
  EXPECT_EQ(readError(zero), path + ":" + std::to_string(lineOf(zero, "T")) +
                                 ": T is zero: the two cameras have no baseline");
  const std::string rms = replaceKey(text, "rms_px", "rms_px: -1.\n");
  EXPECT_EQ(readError(rms), path + ":" + std::to_string(lineOf(rms, "rms_px")) +
                                ": key 'rms_px' must be finite and >= 0, got -1");
}

TEST_F(CalibrationFile, NotFileStorageYamlIsRejected) {
  const std::string path = editedPath();
  EXPECT_EQ(
      readError("image_width: 640\n").rfind(path + ": not an OpenCV FileStorage YAML file", 0), 0u);
  EXPECT_EQ(readError("%YAML:1.0\n---\nimage_width: 640\nM1: [ 1, 2\n"),
            path + ":4: YAML syntax error: Missing , between the elements");
  EXPECT_EQ(readError("").rfind(path + ": not an OpenCV FileStorage YAML file", 0), 0u);
}

// The committed nominal calibration of the lw6_boom pair reads and has the design values.
TEST(NominalCalibration, Lw6BoomStereoFileHasTheDesignValues) {
  const auto calib = lc::readStereoCalibration(std::string(LINEWORK_SOURCE_DIR) +
                                               "/models/robots/lw6_boom/stereo.yaml");
  const double f = 320.0 / std::tan(M_PI / 6);
  for (const auto* cam : {&calib.rig.left, &calib.rig.right}) {
    EXPECT_EQ(cam->width(), 640);
    EXPECT_EQ(cam->height(), 480);
    EXPECT_NEAR(cam->fx(), f, 1e-9);
    EXPECT_NEAR(cam->fy(), f, 1e-9);
    EXPECT_EQ(cam->cx(), 319.5);
    EXPECT_EQ(cam->cy(), 239.5);
    EXPECT_EQ(cam->distortion().k1, -0.05);
    EXPECT_EQ(cam->distortion().k2, 0.01);
  }
  EXPECT_LT((calib.rig.T_left_right.translation() - Eigen::Vector3d(0.3, 0, 0)).norm(), 1e-15);
  EXPECT_TRUE(calib.rig.T_left_right.linear().isIdentity(1e-15));
  EXPECT_FALSE(calib.rms_px.has_value());  // a design, not a measurement
}
