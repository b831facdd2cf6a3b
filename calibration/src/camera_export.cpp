#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <linework/calibration/camera_export.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

#include "visp_bridge.hpp"

namespace linework::calibration {

namespace {

using models::ParseError;

std::string num(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string shortNum(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

/// Writes `text` to a temporary file beside `path`, then renames it over `path`.
void writeAtomically(const std::string& path, const std::string& text, const char* what) {
  const std::filesystem::path target(path);
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw std::runtime_error(std::string("cannot write ") + what + " '" + path +
                               "': " + std::strerror(errno));
    }
    out << text;
    out.flush();
    if (!out) {
      const int error = errno;
      out.close();
      std::remove(tmp.c_str());
      throw std::runtime_error(std::string("cannot write ") + what + " '" + path +
                               "': " + std::strerror(error));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error(std::string("cannot write ") + what + " '" + path +
                             "': rename failed: " + std::strerror(error));
  }
}

void checkName(const std::string& name) {
  if (name.empty() || name.find_first_of("<>&\"'\n") != std::string::npos) {
    throw std::invalid_argument(
        "camera name must be non-empty without < > & quotes or newlines, got '" + name + "'");
  }
}

// --- ViSP ------------------------------------------------------------------------

std::string vispCameraXml(const models::PinholeCamera& c, const std::string& name,
                          const VispDistortionFit& fit) {
  std::ostringstream o;
  o << "  <camera>\n"
    << "    <name>" << name << "</name>\n"
    << "    <image_width>" << c.width() << "</image_width>\n"
    << "    <image_height>" << c.height() << "</image_height>\n"
    << "    <model>\n"
    << "      <!-- exact for undistorted images -->\n"
    << "      <type>perspectiveProjWithoutDistortion</type>\n"
    << "      <px>" << num(c.fx()) << "</px>\n"
    << "      <py>" << num(c.fy()) << "</py>\n"
    << "      <u0>" << num(c.cx()) << "</u0>\n"
    << "      <v0>" << num(c.cy()) << "</v0>\n"
    << "    </model>\n"
    << "    <model>\n"
    << "      <!-- kud, kdu fitted to OpenCV [k1 k2 p1 p2 k3] = [" << num(c.distortion().k1) << " "
    << num(c.distortion().k2) << " " << num(c.distortion().p1) << " " << num(c.distortion().p2)
    << " " << num(c.distortion().k3) << "]: " << fit.report() << " -->\n"
    << "      <type>perspectiveProjWithDistortion</type>\n"
    << "      <px>" << num(c.fx()) << "</px>\n"
    << "      <py>" << num(c.fy()) << "</py>\n"
    << "      <u0>" << num(c.cx()) << "</u0>\n"
    << "      <v0>" << num(c.cy()) << "</v0>\n"
    << "      <kud>" << num(fit.kud) << "</kud>\n"
    << "      <kdu>" << num(fit.kdu) << "</kdu>\n"
    << "    </model>\n"
    << "  </camera>\n";
  return o.str();
}

std::string vispHeader() {
  return "<?xml version=\"1.0\"?>\n<root>\n"
         "  <!-- Written by Linework (calibration/camera_export.hpp) -->\n";
}

// --- ROS ---------------------------------------------------------------------------

std::string rosMatrix(const char* key, const Eigen::MatrixXd& m) {
  std::string s = std::string(key) + ":\n  rows: " + std::to_string(m.rows()) +
                  "\n  cols: " + std::to_string(m.cols()) + "\n  data: [";
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) {
      if (r || c) s += ", ";
      s += num(m(r, c));
    }
  }
  return s + "]\n";
}

std::string rosText(const models::PinholeCamera& c, const std::string& name,
                    const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P) {
  const models::Distortion& d = c.distortion();
  Eigen::Matrix<double, 1, 5> D;
  D << d.k1, d.k2, d.p1, d.p2, d.k3;
  return "image_width: " + std::to_string(c.width()) +
         "\nimage_height: " + std::to_string(c.height()) + "\ncamera_name: " + name + "\n" +
         rosMatrix("camera_matrix", c.cameraMatrix()) + "distortion_model: plumb_bob\n" +
         rosMatrix("distortion_coefficients", D) + rosMatrix("rectification_matrix", R) +
         rosMatrix("projection_matrix", P);
}

class RosReader {
 public:
  explicit RosReader(std::string path) : path_(std::move(path)) {
    std::ifstream in(path_);
    if (!in)
      throw ParseError({path_},
                       std::string("cannot open camera_info file: ") + std::strerror(errno));
    try {
      root_ = YAML::Load(in);
    } catch (const YAML::Exception& e) {
      throw ParseError({path_, e.mark.line + 1, e.mark.column + 1}, "YAML syntax error: " + e.msg);
    }
    if (!root_.IsMap()) throw ParseError({path_}, "camera_info must be a YAML map");
    for (const auto& entry : root_) {
      if (entry.first.IsScalar()) {
        key_lines_[entry.first.Scalar()] = entry.first.Mark().line + 1;
      }
    }
  }

  /// Error at the line of top-level `key` (no line when the key is absent).
  [[noreturn]] void failKey(const std::string& key, const std::string& message) const {
    const auto it = key_lines_.find(key);
    throw ParseError({path_, it == key_lines_.end() ? 0 : it->second, 0}, message);
  }

  [[noreturn]] void fail(const YAML::Node& node, const std::string& message) const {
    const YAML::Mark m = node.Mark();
    throw ParseError({path_, m.line >= 0 ? m.line + 1 : 0, 0}, message);
  }

  YAML::Node require(const std::string& key) const {
    const YAML::Node node = root_[key];
    if (!node) throw ParseError({path_}, "missing key '" + key + "'");
    return node;
  }

  int positiveInt(const std::string& key) const {
    const YAML::Node node = require(key);
    int v = 0;
    try {
      v = node.as<int>();
    } catch (const YAML::Exception&) {
      failKey(key, "key '" + key + "' must be an integer");
    }
    if (v <= 0) failKey(key, "key '" + key + "' must be > 0, got " + std::to_string(v));
    return v;
  }

  std::string text(const std::string& key, const std::string& fallback) const {
    const YAML::Node node = root_[key];
    if (!node) return fallback;
    if (!node.IsScalar()) failKey(key, "key '" + key + "' must be a string");
    return node.as<std::string>();
  }

  Eigen::MatrixXd matrix(const std::string& key, int rows, int cols) const {
    const YAML::Node node = require(key);
    if (!node.IsMap()) failKey(key, "key '" + key + "' must be a map {rows, cols, data}");
    int r = 0, c = 0;
    try {
      r = node["rows"].as<int>();
      c = node["cols"].as<int>();
    } catch (const YAML::Exception&) {
      failKey(key, "key '" + key + "' must have integer rows and cols");
    }
    if (r != rows || c != cols) {
      failKey(key, key + " must be " + std::to_string(rows) + "x" + std::to_string(cols) +
                       ", got " + std::to_string(r) + "x" + std::to_string(c));
    }
    const YAML::Node data = node["data"];
    if (!data || !data.IsSequence()) failKey(key, key + ": missing 'data' list");
    if (int(data.size()) != rows * cols) {
      fail(data, key + ": data has " + std::to_string(data.size()) +
                     " numbers, rows x cols = " + std::to_string(rows * cols));
    }
    Eigen::MatrixXd m(rows, cols);
    for (int i = 0; i < rows * cols; ++i) {
      double v = 0;
      try {
        v = data[i].as<double>();
      } catch (const YAML::Exception&) {
        fail(data[i], key + ": data[" + std::to_string(i) + "] is not a number");
      }
      if (!std::isfinite(v)) fail(data[i], key + ": data[" + std::to_string(i) + "] is not finite");
      m(i / cols, i % cols) = v;
    }
    return m;
  }

  models::Distortion distortion() const {
    const YAML::Node model = require("distortion_model");
    if (!model.IsScalar()) failKey("distortion_model", "key 'distortion_model' must be a string");
    const std::string name = model.Scalar();
    if (name != "plumb_bob" && name != "rational_polynomial") {
      failKey("distortion_model",
              "distortion_model '" + name +
                  "' is not supported (plumb_bob = OpenCV k1 k2 p1 p2 k3; rational_polynomial "
                  "with zero k4 k5 k6)");
    }
    const YAML::Node node = require("distortion_coefficients");
    const int n = name == "plumb_bob" ? 5 : 8;
    const Eigen::MatrixXd D = matrix("distortion_coefficients", 1, n);
    for (int i = 5; i < n; ++i) {
      if (D(0, i) != 0.0) {
        failKey("distortion_coefficients",
                "distortion_coefficients: k" + std::to_string(i - 1) + " = " + num(D(0, i)) +
                    " is not supported (models::PinholeCamera has k1 k2 p1 p2 k3 only)");
      }
    }
    return {D(0, 0), D(0, 1), D(0, 2), D(0, 3), D(0, 4)};
  }

  const std::string& path() const { return path_; }
  const YAML::Node& root() const { return root_; }

 private:
  std::string path_;
  YAML::Node root_;
  std::map<std::string, int> key_lines_;
};

Eigen::Matrix4d qFromProjections(const Eigen::Matrix<double, 3, 4>& P1,
                                 const Eigen::Matrix<double, 3, 4>& P2) {
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  const double f = P1(0, 0);
  Q(0, 0) = 1;
  Q(1, 1) = 1;
  Q(0, 3) = -P1(0, 2);
  Q(1, 3) = -P1(1, 2);
  Q(2, 3) = f;
  const bool vertical = std::abs(P2(1, 3)) > std::abs(P2(0, 3));
  const double t = vertical ? P2(1, 3) / P2(1, 1) : P2(0, 3) / P2(0, 0);
  Q(3, 2) = -1.0 / t;
  Q(3, 3) = vertical ? (P1(1, 2) - P2(1, 2)) / t : (P1(0, 2) - P2(0, 2)) / t;
  return Q;
}

}  // namespace

// --- ViSP --------------------------------------------------------------------------

std::string VispDistortionFit::report() const {
  return "ViSP radial model kud = " + shortNum(kud) + ", kdu = " + shortNum(kdu) + ": fit error " +
         shortNum(forward_rms_px) + " px rms (" + shortNum(forward_max_px) +
         " max) undistorted->distorted, " + shortNum(inverse_rms_px) + " px rms (" +
         shortNum(inverse_max_px) + " max) distorted->undistorted over " +
         std::to_string(grid_points) + " grid points";
}

VispDistortionFit fitVispDistortion(const models::PinholeCamera& camera) {
  struct Sample {
    Eigen::Vector2d x, xd;
  };
  std::vector<Sample> samples;
  constexpr int kGrid = 21;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      const Eigen::Vector2d pixel((camera.width() - 1) * double(i) / (kGrid - 1),
                                  (camera.height() - 1) * double(j) / (kGrid - 1));
      const models::Undistorted u = camera.undistort(pixel);
      if (!u.summary.converged()) continue;
      const Eigen::Vector2d xd((pixel.x() - camera.cx()) / camera.fx(),
                               (pixel.y() - camera.cy()) / camera.fy());
      samples.push_back({u.normalized, xd});
    }
  }
  const double fx2 = camera.fx() * camera.fx(), fy2 = camera.fy() * camera.fy();
  double num_f = 0, den_f = 0, num_i = 0, den_i = 0;
  for (const Sample& s : samples) {
    const double r2 = s.x.squaredNorm(), rd2 = s.xd.squaredNorm();
    num_f += fx2 * s.x.x() * r2 * (s.xd.x() - s.x.x()) + fy2 * s.x.y() * r2 * (s.xd.y() - s.x.y());
    den_f += (fx2 * s.x.x() * s.x.x() + fy2 * s.x.y() * s.x.y()) * r2 * r2;
    num_i +=
        fx2 * s.xd.x() * rd2 * (s.x.x() - s.xd.x()) + fy2 * s.xd.y() * rd2 * (s.x.y() - s.xd.y());
    den_i += (fx2 * s.xd.x() * s.xd.x() + fy2 * s.xd.y() * s.xd.y()) * rd2 * rd2;
  }
  VispDistortionFit fit;
  fit.grid_points = int(samples.size());
  fit.kud = den_f > 0 ? num_f / den_f : 0.0;
  fit.kdu = den_i > 0 ? num_i / den_i : 0.0;
  double sf = 0, si = 0;
  for (const Sample& s : samples) {
    const Eigen::Vector2d pf = s.x * (1 + fit.kud * s.x.squaredNorm()) - s.xd;
    const Eigen::Vector2d pi = s.xd * (1 + fit.kdu * s.xd.squaredNorm()) - s.x;
    const double ef = std::hypot(camera.fx() * pf.x(), camera.fy() * pf.y());
    const double ei = std::hypot(camera.fx() * pi.x(), camera.fy() * pi.y());
    sf += ef * ef;
    si += ei * ei;
    fit.forward_max_px = std::max(fit.forward_max_px, ef);
    fit.inverse_max_px = std::max(fit.inverse_max_px, ei);
  }
  if (!samples.empty()) {
    fit.forward_rms_px = std::sqrt(sf / samples.size());
    fit.inverse_rms_px = std::sqrt(si / samples.size());
  }
  return fit;
}

VispDistortionFit writeVispCamera(const std::string& path, const models::PinholeCamera& camera,
                                  const std::string& name) {
  checkName(name);
  const VispDistortionFit fit = fitVispDistortion(camera);
  writeAtomically(path, vispHeader() + vispCameraXml(camera, name, fit) + "</root>\n",
                  "ViSP camera file");
  return fit;
}

VispExport writeVispStereo(const std::string& xml_path, const StereoCalibration& calibration,
                           const std::string& extrinsics_path, const std::string& left_name,
                           const std::string& right_name) {
  checkName(left_name);
  checkName(right_name);
  if (left_name == right_name) {
    throw std::invalid_argument("ViSP export: the left and right camera names are both '" +
                                left_name + "'");
  }
  VispExport out;
  out.left = fitVispDistortion(calibration.rig.left);
  out.right = fitVispDistortion(calibration.rig.right);
  const std::string xml = vispHeader() + vispCameraXml(calibration.rig.left, left_name, out.left) +
                          vispCameraXml(calibration.rig.right, right_name, out.right) + "</root>\n";
  std::string extrinsics;
  if (!extrinsics_path.empty()) {
    const Eigen::Matrix4d T = calibration.rig.T_right_left().matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) extrinsics += num(T(r, c)) + (c < 3 ? " " : "\n");
    }
  }
  // Both files are complete in memory first; the extrinsics go last so that a failure on
  // the XML leaves neither.
  writeAtomically(xml_path, xml, "ViSP camera file");
  if (!extrinsics_path.empty()) {
    try {
      writeAtomically(extrinsics_path, extrinsics, "ViSP extrinsics file");
    } catch (...) {
      std::remove(xml_path.c_str());
      throw;
    }
  }
  return out;
}

models::PinholeCamera readVispCamera(const std::string& path, const std::string& name,
                                     VispModel model) {
  if (!std::ifstream(path)) {
    throw ParseError({path}, std::string("cannot open ViSP camera file: ") + std::strerror(errno));
  }
  {
    // vpXmlParserCamera reports a malformed file only on stderr; check the basics first.
    std::ifstream in(path);
    std::stringstream buffer;
    buffer << in.rdbuf();
    const std::string text = buffer.str();
    if (text.find("<root") == std::string::npos || text.find("</root>") == std::string::npos) {
      throw ParseError({path}, "not a ViSP camera XML file (no <root> element)");
    }
  }
  const char* model_name = model == VispModel::kWithDistortion ? "perspectiveProjWithDistortion"
                                                               : "perspectiveProjWithoutDistortion";
  visp_bridge::VispCamera cam;
  std::string why;
  if (!visp_bridge::parseCamera(path, name, model == VispModel::kWithDistortion, cam, why)) {
    throw ParseError({path}, "no <camera> named '" + name + "' with a <model> of type " +
                                 model_name + " (" + why + ")");
  }
  if (cam.width <= 0 || cam.height <= 0) {
    throw ParseError({path}, "camera '" + name + "' has no image_width/image_height");
  }
  models::Distortion d;
  if (model == VispModel::kWithDistortion) d.k1 = cam.kud;
  try {
    return models::PinholeCamera(cam.width, cam.height, cam.px, cam.py, cam.u0, cam.v0, d);
  } catch (const std::invalid_argument& e) {
    throw ParseError({path}, "camera '" + name + "': " + e.what());
  }
}

StereoCalibration readVispStereo(const std::string& xml_path, const std::string& extrinsics_path,
                                 VispModel model, const std::string& left_name,
                                 const std::string& right_name) {
  const models::PinholeCamera left = readVispCamera(xml_path, left_name, model);
  const models::PinholeCamera right = readVispCamera(xml_path, right_name, model);
  std::ifstream in(extrinsics_path);
  if (!in) {
    throw ParseError({extrinsics_path},
                     std::string("cannot open ViSP extrinsics file: ") + std::strerror(errno));
  }
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) {
    std::string token;
    if (!(in >> token)) {
      throw ParseError({extrinsics_path},
                       "expected 16 numbers (a 4x4 vpHomogeneousMatrix), got " + std::to_string(i));
    }
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
      throw ParseError({extrinsics_path}, "number " + std::to_string(i + 1) +
                                              " is not a finite number: '" + token + "'");
    }
    T(i / 4, i % 4) = v;
  }
  if (std::string extra; in >> extra) {
    throw ParseError({extrinsics_path}, "more than 16 numbers (a 4x4 vpHomogeneousMatrix)");
  }
  if (!(T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).isZero(1e-12) ||
      !models::isRotation(T.topLeftCorner<3, 3>(), 1e-6)) {
    throw ParseError({extrinsics_path},
                     "not a rigid transform (rotation within 1e-6, last row 0 0 0 1)");
  }
  Eigen::Isometry3d T_right_left = Eigen::Isometry3d::Identity();
  T_right_left.linear() = models::nearestRotation(T.topLeftCorner<3, 3>());
  T_right_left.translation() = T.topRightCorner<3, 1>();
  try {
    return makeStereoCalibration(models::StereoRig{left, right, models::inverse(T_right_left)});
  } catch (const std::invalid_argument& e) {
    throw ParseError({extrinsics_path}, e.what());
  }
}

// --- ROS -----------------------------------------------------------------------------

void writeRosCameraInfo(const std::string& path, const models::PinholeCamera& camera,
                        const std::string& camera_name) {
  checkName(camera_name);
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
  P.leftCols<3>() = camera.cameraMatrix();
  writeAtomically(path, rosText(camera, camera_name, Eigen::Matrix3d::Identity(), P),
                  "camera_info file");
}

void writeRosStereo(const std::string& left_path, const std::string& right_path,
                    const StereoCalibration& calibration, const std::string& left_name,
                    const std::string& right_name, const RectifyOptions& options) {
  checkName(left_name);
  checkName(right_name);
  const StereoRectification rect = computeRectification(calibration.rig, options);
  const std::string left = rosText(calibration.rig.left, left_name, rect.R1, rect.P1);
  const std::string right = rosText(calibration.rig.right, right_name, rect.R2, rect.P2);
  writeAtomically(left_path, left, "camera_info file");
  try {
    writeAtomically(right_path, right, "camera_info file");
  } catch (...) {
    std::remove(left_path.c_str());
    throw;
  }
}

RosCameraInfo readRosCameraInfo(const std::string& path) {
  const RosReader file(path);
  const int width = file.positiveInt("image_width");
  const int height = file.positiveInt("image_height");
  const Eigen::Matrix3d K = file.matrix("camera_matrix", 3, 3);
  if (K(0, 1) != 0 || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    file.failKey("camera_matrix",
                 "camera_matrix must have the form [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  }
  const models::Distortion d = file.distortion();
  std::optional<models::PinholeCamera> camera;
  try {
    camera.emplace(width, height, K(0, 0), K(1, 1), K(0, 2), K(1, 2), d);
  } catch (const std::invalid_argument& e) {
    file.failKey("camera_matrix",
                 std::string("camera_matrix / distortion_coefficients: ") + e.what());
  }
  RosCameraInfo info(*camera);
  info.camera_name = file.text("camera_name", "");
  info.rectification = file.matrix("rectification_matrix", 3, 3);
  if (!models::isRotation(info.rectification, 1e-6)) {
    file.failKey("rectification_matrix", "rectification_matrix is not a rotation (within 1e-6)");
  }
  info.rectification = models::nearestRotation(info.rectification);
  info.projection = file.matrix("projection_matrix", 3, 4);
  return info;
}

StereoCalibration rosStereoCalibration(const RosCameraInfo& left, const RosCameraInfo& right) {
  auto size = [](const models::PinholeCamera& c) {
    return std::to_string(c.width()) + "x" + std::to_string(c.height());
  };
  if (size(left.camera) != size(right.camera)) {
    throw std::invalid_argument("the right camera's image size " + size(right.camera) +
                                " differs from the left camera's (" + size(left.camera) + ")");
  }
  auto offset = [](const Eigen::Matrix<double, 3, 4>& P, const char* which) {
    if (!(P(0, 0) > 0) || !(P(1, 1) > 0)) {
      throw std::invalid_argument(std::string("the ") + which +
                                  " camera's projection_matrix has no positive focal length");
    }
    return Eigen::Vector3d(P(0, 3) / P(0, 0), P(1, 3) / P(1, 1), 0.0);
  };
  const Eigen::Vector3d t = offset(left.projection, "left") - offset(right.projection, "right");
  if (!(t.norm() > 0)) {
    throw std::invalid_argument(
        "no stereo baseline (P(0,3) and P(1,3) are the same in both cameras; the CameraInfo of "
        "a rectified stereo pair is needed for the extrinsics)");
  }
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  T_left_right.linear() =
      models::nearestRotation(left.rectification.transpose() * right.rectification);
  T_left_right.translation() = left.rectification.transpose() * t;
  StereoCalibration calib(models::StereoRig{left.camera, right.camera, T_left_right});
  calib.E = essentialMatrix(calib.rig);
  calib.F = fundamentalMatrix(calib.rig);
  calib.rectification.R1 = left.rectification;
  calib.rectification.R2 = right.rectification;
  calib.rectification.P1 = left.projection;
  calib.rectification.P2 = right.projection;
  calib.rectification.Q = qFromProjections(left.projection, right.projection);
  return calib;
}

StereoCalibration readRosStereo(const std::string& left_path, const std::string& right_path) {
  const RosCameraInfo left = readRosCameraInfo(left_path);
  const RosCameraInfo right = readRosCameraInfo(right_path);
  if (left.camera.width() != right.camera.width() ||
      left.camera.height() != right.camera.height()) {
    throw ParseError({right_path}, "image size " + std::to_string(right.camera.width()) + "x" +
                                       std::to_string(right.camera.height()) +
                                       " differs from the left camera's (" + left_path + ": " +
                                       std::to_string(left.camera.width()) + "x" +
                                       std::to_string(left.camera.height()) + ")");
  }
  const Eigen::Matrix<double, 3, 4>& P2 = right.projection;
  if (!(P2(0, 0) > 0) || !(P2(1, 1) > 0)) {
    throw ParseError({right_path}, "projection_matrix has no positive focal length");
  }
  if (P2(0, 3) == 0 && P2(1, 3) == 0) {
    throw ParseError({right_path},
                     "projection_matrix has P(0,3) = P(1,3) = 0: no baseline (is this the right "
                     "camera of a stereo pair?)");
  }
  try {
    return rosStereoCalibration(left, right);
  } catch (const std::invalid_argument& e) {
    throw ParseError({right_path}, e.what());
  }
}

}  // namespace linework::calibration
