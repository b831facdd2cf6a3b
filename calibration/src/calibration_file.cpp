#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

#include "cv_convert.hpp"

namespace linework::calibration {

namespace {

using detail::distortionToCv;
using detail::toCv;
using detail::toEigen;

using models::ParseError;
using models::SourceLocation;

/// Tolerance for "is a rotation" on read (files print 17 digits, so 1e-6 only catches
/// real mistakes) and on write (our own isometries are orthonormal to ~1e-15).
constexpr double kReadRotationTolerance = 1e-6;
constexpr double kWriteRotationTolerance = 1e-9;
/// E and F must match the matrices recomputed from R, T, M1, M2 up to scale and sign.
constexpr double kEpipolarTolerance = 1e-6;

std::string numberText(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

std::string shapeText(int rows, int cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

// --- Eigen <-> OpenCV ------------------------------------------------------------

// --- Geometry shared by reader and writer -------------------------------------

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::Matrix3d essentialFrom(const Eigen::Matrix3d& R, const Eigen::Vector3d& T) {
  return skew(T) * R;
}

Eigen::Matrix3d fundamentalFrom(const Eigen::Matrix3d& E, const Eigen::Matrix3d& M1,
                                const Eigen::Matrix3d& M2) {
  return M2.inverse().transpose() * E * M1.inverse();
}

/// |A/|A| - s B/|B|| with the sign s that makes it smallest; infinity if either is zero.
double scaleFreeDifference(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (!(na > 0) || !(nb > 0)) return std::numeric_limits<double>::infinity();
  const Eigen::Matrix3d A = a / na, B = b / nb;
  return std::min((A - B).norm(), (A + B).norm());
}

void checkRectifiable(const models::StereoRig& rig, const RectifyOptions& options) {
  if (rig.left.width() != rig.right.width() || rig.left.height() != rig.right.height()) {
    throw std::invalid_argument("stereo rig: cameras have different image sizes (left " +
                                shapeText(rig.left.width(), rig.left.height()) + ", right " +
                                shapeText(rig.right.width(), rig.right.height()) +
                                "); the calibration file stores one image size");
  }
  if (!rig.T_left_right.matrix().allFinite() ||
      !models::isRotation(rig.T_left_right.linear(), kWriteRotationTolerance)) {
    throw std::invalid_argument("stereo rig: the rotation of T_left_right is not a rotation");
  }
  if (!(rig.baselineMetres() > 0.0)) {
    throw std::invalid_argument("stereo rig: zero baseline (T_left_right has no translation)");
  }
  if (!(options.alpha == -1.0 || (options.alpha >= 0.0 && options.alpha <= 1.0))) {
    throw std::invalid_argument("RectifyOptions: alpha must be -1 or in [0, 1], got " +
                                numberText(options.alpha));
  }
}

// --- Reading -------------------------------------------------------------------

/// The file text, parsed by OpenCV, plus the line of each top-level key for messages
/// (FileNode does not know its line).
class Reader {
 public:
  Reader(std::string path, const std::string& text) : path_(std::move(path)) {
    std::istringstream lines(text);
    std::string line;
    static const std::regex kTopLevelKey(R"(^([A-Za-z_][A-Za-z0-9_]*)\s*:)");
    for (int number = 1; std::getline(lines, line); ++number) {
      std::smatch m;
      if (std::regex_search(line, m, kTopLevelKey)) key_lines_.emplace(m[1].str(), number);
    }
    try {
      fs_.open(text,
               cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    } catch (const cv::Exception& e) {
      // OpenCV puts the line in the function name: "... in function '(3): Missing ,'".
      static const std::regex kLine(R"(\((\d+)\): ([^']*))");
      std::smatch m;
      const std::string what = e.what();
      if (std::regex_search(what, m, kLine)) {
        throw ParseError({path_, std::stoi(m[1].str())}, "YAML syntax error: " + m[2].str());
      }
      throw ParseError({path_},
                       "not an OpenCV FileStorage YAML file (it must start with "
                       "\"%YAML:1.0\"): " +
                           e.err);
    }
    if (!fs_.isOpened()) throw ParseError({path_}, "not an OpenCV FileStorage YAML file");
  }

  const std::string& path() const { return path_; }

  SourceLocation at(const std::string& key) const {
    const auto it = key_lines_.find(key);
    return {path_, it == key_lines_.end() ? 0 : it->second};
  }

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw ParseError(at(key), message);
  }

  bool has(const std::string& key) const { return !fs_[key].empty(); }

  cv::FileNode require(const std::string& key, const std::string& what) const {
    const cv::FileNode node = fs_[key];
    if (node.empty()) fail(key, "missing key '" + key + "' (" + what + ")");
    return node;
  }

  int positiveInt(const std::string& key, const std::string& what) const {
    const cv::FileNode node = require(key, what);
    if (!node.isInt()) fail(key, "key '" + key + "' must be an integer (" + what + ")");
    const int value = int(node);
    if (value <= 0) fail(key, "key '" + key + "' must be > 0, got " + std::to_string(value));
    return value;
  }

  double nonNegativeReal(const std::string& key) const {
    const cv::FileNode node = fs_[key];
    if (!node.isReal() && !node.isInt()) fail(key, "key '" + key + "' must be a number");
    const double value = double(node);
    if (!std::isfinite(value) || value < 0) {
      fail(key, "key '" + key + "' must be finite and >= 0, got " + numberText(value));
    }
    return value;
  }

  /// Any !!opencv-matrix, converted to double; checks finiteness.
  Eigen::MatrixXd anyMatrix(const std::string& key, const std::string& what) const {
    const cv::FileNode node = require(key, what);
    if (!node.isMap()) {
      fail(key, "key '" + key + "' must be an !!opencv-matrix (" + what + ")");
    }
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception& e) {
      fail(key, "key '" + key + "' is not a valid !!opencv-matrix: " + e.err);
    }
    if (m.empty() || m.channels() != 1) {
      fail(key, "key '" + key + "' is not a valid single-channel !!opencv-matrix");
    }
    m.convertTo(m, CV_64F);
    Eigen::MatrixXd out = toEigen(m);
    for (int r = 0; r < out.rows(); ++r) {
      for (int c = 0; c < out.cols(); ++c) {
        if (!std::isfinite(out(r, c))) {
          fail(key, key + "(" + std::to_string(r) + "," + std::to_string(c) +
                        ") is not finite: " + numberText(out(r, c)));
        }
      }
    }
    return out;
  }

  /// A rows x cols matrix; a vector (rows or cols == 1) is also accepted transposed.
  Eigen::MatrixXd matrix(const std::string& key, int rows, int cols,
                         const std::string& what) const {
    Eigen::MatrixXd m = anyMatrix(key, what);
    if (m.rows() == rows && m.cols() == cols) return m;
    if ((rows == 1 || cols == 1) && m.rows() == cols && m.cols() == rows) {
      return m.transpose();
    }
    fail(key, key + " must be a " + shapeText(rows, cols) + " matrix (" + what + "), got " +
                  shapeText(int(m.rows()), int(m.cols())));
  }

  Eigen::Matrix3d rotation(const std::string& key, const std::string& what) const {
    const Eigen::Matrix3d R = matrix(key, 3, 3, what);
    if (!models::isRotation(R, kReadRotationTolerance)) {
      fail(key, key + " is not a rotation matrix (R^T R = I and det R = +1 within 1e-6)");
    }
    return models::nearestRotation(R);
  }

  models::Distortion distortion(const std::string& key, const std::string& what) const {
    const Eigen::MatrixXd m = anyMatrix(key, what);
    const auto n = m.size();
    const bool vector = m.rows() == 1 || m.cols() == 1;
    if (!vector || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)) {
      fail(key, key + " must be a 1x5 matrix [k1 k2 p1 p2 k3] (" + what + "), got " +
                    shapeText(int(m.rows()), int(m.cols())));
    }
    static const std::array<const char*, 14> kNames = {
        "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4", "tau_x", "tau_y"};
    for (Eigen::Index i = 5; i < n; ++i) {
      if (m(i) != 0.0) {
        fail(key, key + " has " + kNames[i] + " = " + numberText(m(i)) +
                      ": OpenCV's rational, thin-prism and tilt terms are not supported "
                      "(models::PinholeCamera has k1 k2 p1 p2 k3 only)");
      }
    }
    return {m(0), m(1), m(2), m(3), n > 4 ? m(4) : 0.0};
  }

  models::PinholeCamera camera(const std::string& m_key, const std::string& d_key,
                               const std::string& name, int width, int height) const {
    const Eigen::Matrix3d M = matrix(m_key, 3, 3, "camera matrix of " + name);
    const models::Distortion d = distortion(d_key, "distortion of " + name);
    const double tol = 1e-12;
    if (std::abs(M(0, 1)) > tol * std::abs(M(0, 0)) || std::abs(M(1, 0)) > tol ||
        std::abs(M(2, 0)) > tol || std::abs(M(2, 1)) > tol || std::abs(M(2, 2) - 1.0) > tol) {
      fail(m_key, m_key + " must have the form [fx 0 cx; 0 fy cy; 0 0 1] (no skew), got [" +
                      numberText(M(0, 0)) + " " + numberText(M(0, 1)) + " " + numberText(M(0, 2)) +
                      "; " + numberText(M(1, 0)) + " " + numberText(M(1, 1)) + " " +
                      numberText(M(1, 2)) + "; " + numberText(M(2, 0)) + " " + numberText(M(2, 1)) +
                      " " + numberText(M(2, 2)) + "]");
    }
    try {
      return models::PinholeCamera(width, height, M(0, 0), M(1, 1), M(0, 2), M(1, 2), d);
    } catch (const std::invalid_argument& e) {
      fail(m_key, name + " (" + m_key + ", " + d_key + "): " + e.what());
    }
  }

  template <int N>
  std::optional<Eigen::Matrix<double, N, 1>> optionalStdDevs(const std::string& key,
                                                             const std::string& what) const {
    if (!has(key)) return std::nullopt;
    const Eigen::MatrixXd m = matrix(key, 1, N, what);
    for (int i = 0; i < N; ++i) {
      if (m(0, i) < 0) {
        fail(key, key + "(0," + std::to_string(i) + ") is negative: " + numberText(m(0, i)));
      }
    }
    return Eigen::Matrix<double, N, 1>(m.transpose());
  }

 private:
  std::string path_;
  std::map<std::string, int> key_lines_;
  cv::FileStorage fs_;
};

// --- Writing -------------------------------------------------------------------

void validateStdDevs(const StereoCalibration& c) {
  if (c.rms_px && !(std::isfinite(*c.rms_px) && *c.rms_px >= 0)) {
    throw std::invalid_argument("rms_px must be finite and >= 0, got " + numberText(*c.rms_px));
  }
  const auto check = [](const auto& v, const char* name) {
    if (v && !(v->allFinite() && v->minCoeff() >= 0)) {
      throw std::invalid_argument(std::string(name) + " must be finite and >= 0");
    }
  };
  check(c.std_devs.intrinsics_left, "std_devs.intrinsics_left");
  check(c.std_devs.intrinsics_right, "std_devs.intrinsics_right");
  check(c.std_devs.extrinsics, "std_devs.extrinsics");
}

[[noreturn]] void writeFailed(const std::string& path, const std::string& what, int error) {
  throw std::runtime_error("cannot write calibration file '" + path + "': " + what + ": " +
                           std::strerror(error));
}

/// Writes `text` to a temporary file beside `path`, flushes it to disk and renames it
/// over `path`, so a reader sees the old file or the new one, never a partial file.
void writeFileAtomically(const std::string& path, const std::string& text) {
  std::string name = path + ".tmp-XXXXXX";
  const int fd = ::mkstemp(name.data());
  if (fd < 0) writeFailed(path, "cannot create a temporary file", errno);
  const auto abandon = [&](const std::string& what) {
    const int error = errno;
    ::close(fd);
    ::unlink(name.c_str());
    writeFailed(path, what, error);
  };
  if (::fchmod(fd, 0644) != 0) abandon("cannot set permissions");
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) abandon("write failed");
    done += std::size_t(n);
  }
  if (::fsync(fd) != 0) abandon("fsync failed");
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(name.c_str());
    writeFailed(path, "close failed", error);
  }
  if (std::rename(name.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(name.c_str());
    writeFailed(path, "rename failed", error);
  }
  // Make the rename itself durable (best effort: not every file system allows it).
  const std::string folder = std::filesystem::path(path).parent_path().string();
  const int dir = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

}  // namespace

Eigen::Matrix3d essentialMatrix(const models::StereoRig& rig) {
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  return essentialFrom(T_right_left.linear(), T_right_left.translation());
}

Eigen::Matrix3d fundamentalMatrix(const models::StereoRig& rig) {
  return fundamentalFrom(essentialMatrix(rig), rig.left.cameraMatrix(), rig.right.cameraMatrix());
}

StereoRectification computeRectification(const models::StereoRig& rig,
                                         const RectifyOptions& options) {
  checkRectifiable(rig, options);
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  const Eigen::Matrix3d R = T_right_left.linear();
  const Eigen::Vector3d T = T_right_left.translation();
  const cv::Size size(rig.left.width(), rig.left.height());
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(toCv(rig.left.cameraMatrix()), distortionToCv(rig.left.distortion()),
                    toCv(rig.right.cameraMatrix()), distortionToCv(rig.right.distortion()), size,
                    toCv(R), toCv(T), R1, R2, P1, P2, Q,
                    options.zero_disparity ? cv::CALIB_ZERO_DISPARITY : 0, options.alpha, size);
  StereoRectification out;
  out.R1 = toEigen(R1);
  out.R2 = toEigen(R2);
  out.P1 = toEigen(P1);
  out.P2 = toEigen(P2);
  out.Q = toEigen(Q);
  return out;
}

StereoCalibration makeStereoCalibration(const models::StereoRig& rig, std::optional<double> rms_px,
                                        const StereoStdDevs& std_devs,
                                        const RectifyOptions& options) {
  StereoCalibration out(rig);
  out.rms_px = rms_px;
  out.std_devs = std_devs;
  out.rectification = computeRectification(rig, options);
  out.E = essentialMatrix(rig);
  out.F = fundamentalMatrix(rig);
  return out;
}

StereoCalibration readStereoCalibration(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ParseError({path}, std::string("cannot open calibration file: ") + std::strerror(errno));
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const Reader file(path, buffer.str());

  const int width = file.positiveInt("image_width", "image width in pixels");
  const int height = file.positiveInt("image_height", "image height in pixels");
  models::PinholeCamera left = file.camera("M1", "D1", "camera 1 (left)", width, height);
  models::PinholeCamera right = file.camera("M2", "D2", "camera 2 (right)", width, height);

  const Eigen::Matrix3d R = file.rotation("R", "rotation from camera 1 to camera 2");
  const Eigen::Vector3d T = file.matrix("T", 3, 1, "translation from camera 1 to camera 2, m");
  if (!(T.norm() > 0)) file.fail("T", "T is zero: the two cameras have no baseline");
  Eigen::Isometry3d T_right_left = Eigen::Isometry3d::Identity();
  T_right_left.linear() = R;
  T_right_left.translation() = T;

  StereoCalibration calib(models::StereoRig{left, right, models::inverse(T_right_left)});
  const Eigen::Matrix3d E_expected = essentialFrom(R, T);
  const Eigen::Matrix3d F_expected =
      fundamentalFrom(E_expected, left.cameraMatrix(), right.cameraMatrix());
  // E and F are optional (a minimal file has M1 D1 M2 D2 R T and the size): computed
  // when absent, checked against R, T, M1, M2 when present.
  calib.E =
      file.has("E") ? Eigen::Matrix3d(file.matrix("E", 3, 3, "essential matrix")) : E_expected;
  calib.F =
      file.has("F") ? Eigen::Matrix3d(file.matrix("F", 3, 3, "fundamental matrix")) : F_expected;
  if (const double d = scaleFreeDifference(calib.E, E_expected); !(d <= kEpipolarTolerance)) {
    file.fail("E", "E is not proportional to [T]x R (scale-free difference " + numberText(d) +
                       " > 1e-6): E does not belong to this R and T");
  }
  if (const double d = scaleFreeDifference(calib.F, F_expected); !(d <= kEpipolarTolerance)) {
    file.fail("F", "F is not proportional to M2^-T [T]x R M1^-1 (scale-free difference " +
                       numberText(d) + " > 1e-6): F does not belong to this M1, M2, R and T");
  }

  // R1 R2 P1 P2 Q: all or none; none -> computeRectification with default options.
  static const std::array<const char*, 5> kRectKeys = {"R1", "R2", "P1", "P2", "Q"};
  int rect_keys = 0;
  for (const char* key : kRectKeys) rect_keys += file.has(key) ? 1 : 0;
  auto& rect = calib.rectification;
  if (rect_keys == 0) {
    try {
      rect = computeRectification(calib.rig);
    } catch (const std::invalid_argument& e) {
      file.fail(
          "R", std::string("cannot compute the rectification (R1 R2 P1 P2 Q absent): ") + e.what());
    }
  } else {
    for (const char* key : kRectKeys) {
      if (!file.has(key)) {
        file.fail(key, std::string("missing key '") + key +
                           "': give all of R1 R2 P1 P2 Q or none (then they are computed)");
      }
    }
    rect.R1 = file.rotation("R1", "rectifying rotation of camera 1");
    rect.R2 = file.rotation("R2", "rectifying rotation of camera 2");
    rect.P1 = file.matrix("P1", 3, 4, "rectified projection of camera 1");
    rect.P2 = file.matrix("P2", 3, 4, "rectified projection of camera 2");
    rect.Q = file.matrix("Q", 4, 4, "disparity-to-depth matrix");
  }

  if (file.has("rms_px")) calib.rms_px = file.nonNegativeReal("rms_px");
  calib.std_devs.intrinsics_left =
      file.optionalStdDevs<9>("std_dev_intrinsics1", "[fx fy cx cy k1 k2 p1 p2 k3] of camera 1");
  calib.std_devs.intrinsics_right =
      file.optionalStdDevs<9>("std_dev_intrinsics2", "[fx fy cx cy k1 k2 p1 p2 k3] of camera 2");
  calib.std_devs.extrinsics =
      file.optionalStdDevs<6>("std_dev_extrinsics", "[rx ry rz tx ty tz] of R and T");
  return calib;
}

void writeStereoCalibration(const std::string& path, const StereoCalibration& calibration,
                            const WriteOptions& options) {
  const models::StereoRig& rig = calibration.rig;
  validateStdDevs(calibration);
  const StereoRectification rect = computeRectification(rig, options.rectify);
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  const Eigen::Matrix3d R = T_right_left.linear();
  const Eigen::Vector3d T = T_right_left.translation();
  const Eigen::Matrix3d E = essentialFrom(R, T);
  const Eigen::Matrix3d F = fundamentalFrom(E, rig.left.cameraMatrix(), rig.right.cameraMatrix());

  std::string text;
  try {
    cv::FileStorage fs(
        ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!options.comment.empty()) fs.writeComment(options.comment, false);
    fs << "image_width" << rig.left.width();
    fs << "image_height" << rig.left.height();
    fs << "M1" << toCv(rig.left.cameraMatrix());
    fs << "D1" << distortionToCv(rig.left.distortion());
    fs << "M2" << toCv(rig.right.cameraMatrix());
    fs << "D2" << distortionToCv(rig.right.distortion());
    fs << "R" << toCv(R);
    fs << "T" << toCv(T);
    fs << "E" << toCv(E);
    fs << "F" << toCv(F);
    fs << "R1" << toCv(rect.R1);
    fs << "R2" << toCv(rect.R2);
    fs << "P1" << toCv(rect.P1);
    fs << "P2" << toCv(rect.P2);
    fs << "Q" << toCv(rect.Q);
    if (calibration.rms_px) fs << "rms_px" << *calibration.rms_px;
    const auto& sd = calibration.std_devs;
    if (sd.intrinsics_left) fs << "std_dev_intrinsics1" << toCv(sd.intrinsics_left->transpose());
    if (sd.intrinsics_right) {
      fs << "std_dev_intrinsics2" << toCv(sd.intrinsics_right->transpose());
    }
    if (sd.extrinsics) fs << "std_dev_extrinsics" << toCv(sd.extrinsics->transpose());
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write calibration file '" + path + "': OpenCV: " + e.err);
  }
  writeFileAtomically(path, text);
}

}  // namespace linework::calibration
