// `linework find`: the paper's Find/Hole/<feature>/<Mode> on a stereo pair of images
// (vision/include/linework/vision/find.hpp).
//
//   linework find --calib stereo.yaml --left L.png --right R.png [--robot R] [--scene S]
//                 [--feature Hole_RoadSide_CrossArm] [--manual uL,vL:uR,vR | --manual-file F]
//                 [--camera-pose T.txt] [--sigma PX] [--plane-prior-sigma M]
//                 [--out result.json|result.yaml] [--update-scene OUT.yaml]
//
// Camera pose: T_world_left comes from --camera-pose (a file of 16 numbers, the 4x4
// row-major T_world_left in metres; separators: spaces, commas, new lines; '#' comments),
// or else from the Robot DB: its stereo mount at its present state (as `linework inspect`).
// Manual mode: --manual "uL,vL:uR,vR" (raw pixels) or --manual-file with that text on its
// first non-comment line; the images are then optional (only checked when given).
// Outputs: a printed summary; --out writes JSON (or YAML for a .yaml/.yml name) with the
// keys listed in writeResult below; --update-scene writes the Environment DB updated with
// the found hole (vision::updateEnvironment). Files are written to a temporary name and
// renamed. Exit status: 0 found, 1 not found (the reason is printed), 2 bad input.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/vision/find.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"

namespace linework::apps {

namespace {

struct FindArgs {
  std::string calib_file, left_file, right_file, robot_file, scene_file;
  std::string feature = "Hole_RoadSide_CrossArm";
  std::string manual, manual_file, camera_pose_file, out_file, update_scene;
  double sigma_px = -1;
  double plane_prior_sigma_m = 0;
};

models::Image readImage(const std::string& path, const std::string& option) {
  cv::Mat bgr;
  try {
    bgr = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
  }
  if (bgr.empty()) {
    throw std::invalid_argument(option + ": cannot read the image '" + path +
                                "' (missing, unreadable or not an image)");
  }
  models::Image image;
  image.width = bgr.cols;
  image.height = bgr.rows;
  image.channels = 3;
  image.data.resize(static_cast<size_t>(bgr.cols) * bgr.rows * 3);
  for (int v = 0; v < bgr.rows; ++v) {
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(v);
    std::uint8_t* dst = image.data.data() + static_cast<size_t>(v) * bgr.cols * 3;
    for (int u = 0; u < bgr.cols; ++u) {
      dst[3 * u] = src[3 * u + 2];
      dst[3 * u + 1] = src[3 * u + 1];
      dst[3 * u + 2] = src[3 * u];
    }
  }
  return image;
}

void checkSize(const models::Image& image, const models::PinholeCamera& camera,
               const std::string& option, const std::string& path, const std::string& calib) {
  if (image.width != camera.width() || image.height != camera.height()) {
    throw std::invalid_argument(
        option + ": the image '" + path + "' is " + std::to_string(image.width) + "x" +
        std::to_string(image.height) + " px but the calibration " + calib + " is for " +
        std::to_string(camera.width()) + "x" + std::to_string(camera.height()) + " px");
  }
}

double parseNumber(const std::string& text, bool& ok) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    ok = false;
    return 0;
  }
  if (text.find_first_not_of(" \t\r", used) != std::string::npos || !std::isfinite(v)) ok = false;
  return v;
}

/// "uL,vL:uR,vR" -> the two pixels; `where` names the source for messages.
std::pair<Eigen::Vector2d, Eigen::Vector2d> parseManual(const std::string& text,
                                                        const std::string& where) {
  const auto bad = [&]() {
    return std::invalid_argument(where + ": expected 'uL,vL:uR,vR' (raw pixels of the hole " +
                                 "centre in the left and right images), got '" + text + "'");
  };
  const size_t colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos) throw bad();
  Eigen::Vector2d px[2];
  for (int i = 0; i < 2; ++i) {
    const std::string part = i == 0 ? text.substr(0, colon) : text.substr(colon + 1);
    const size_t comma = part.find(',');
    if (comma == std::string::npos || part.find(',', comma + 1) != std::string::npos) throw bad();
    bool ok = true;
    px[i] = {parseNumber(part.substr(0, comma), ok), parseNumber(part.substr(comma + 1), ok)};
    if (!ok) throw bad();
  }
  return {px[0], px[1]};
}

std::string firstDataLine(const std::string& path, const std::string& option, int* line_no) {
  std::ifstream in(path);
  if (!in) throw models::ParseError({path, 0, 0}, "cannot open file (" + option + ")");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    *line_no = n;
    return line;
  }
  throw models::ParseError({path, n, 0}, "no data in the file (" + option + ")");
}

Eigen::Isometry3d readPose(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw models::ParseError({path, 0, 0}, "cannot open file (--camera-pose)");
  std::vector<double> values;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    for (char& ch : line)
      if (ch == ',' || ch == ';' || ch == '\t') ch = ' ';
    std::istringstream s(line);
    std::string token;
    while (s >> token) {
      bool ok = true;
      const double v = parseNumber(token, ok);
      if (!ok) throw models::ParseError({path, n, 0}, "not a number: '" + token + "'");
      values.push_back(v);
    }
  }
  if (values.size() != 16) {
    throw models::ParseError({path, n, 0},
                             "expected 16 numbers (4x4 row-major T_world_left, m), "
                             "got " +
                                 std::to_string(values.size()));
  }
  Eigen::Matrix4d M;
  for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = values[i];
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
      (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    throw models::ParseError({path, 1, 0},
                             "T_world_left is not a rigid transform (rotation not orthonormal "
                             "within 1e-6, or last row not 0 0 0 1)");
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = M;
  return T;
}

void writeAtomically(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.parent_path() / (target.filename().string() + ".tmp");
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out) throw std::runtime_error(path + ": cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write (rename failed)");
  }
}

std::string list(const Eigen::MatrixXd& m) {
  std::ostringstream s;
  s.precision(12);
  s << "[";
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j) {
      if (i || j) s << ", ";
      const double v = m(i, j);
      if (std::isfinite(v))
        s << v;
      else
        s << "null";
    }
  s << "]";
  return s.str();
}

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

/// JSON (YAML is a superset of this flow style, so the same text serves both).
/// Keys: feature, mode, status, message, centre_world_m, centre_world_covariance_m2
/// (3x3 row-major), centre_left_m, centre_left_covariance_m2, T_world_hole (4x4
/// row-major), residual_px, left/right {measured_px, bias_px, predicted_px, detection,
/// reason}.
std::string resultText(const std::string& feature, const vision::FindResult& r) {
  const auto view = [&](const vision::FindView& v) {
    std::ostringstream s;
    s << "{\"measured_px\": " << list(v.measured_px) << ", \"bias_px\": " << list(v.bias_px)
      << ", \"predicted_px\": " << list(v.predicted.centre_px)
      << ", \"detection\": " << quoted(std::string(vision::toString(v.detection.status)))
      << ", \"reason\": " << quoted(v.detection.reason) << "}";
    return s.str();
  };
  std::ostringstream s;
  s << "{\n  \"feature\": " << quoted(feature)
    << ",\n  \"mode\": " << quoted(r.summary.manual ? "manual" : "auto")
    << ",\n  \"status\": " << quoted(std::string(vision::toString(r.summary.status)))
    << ",\n  \"message\": " << quoted(r.summary.message)
    << ",\n  \"centre_world_m\": " << list(r.centre_world.p_m)
    << ",\n  \"centre_world_covariance_m2\": " << list(r.centre_world.covariance_m2)
    << ",\n  \"centre_left_m\": " << list(r.centre_left.p_m)
    << ",\n  \"centre_left_covariance_m2\": " << list(r.centre_left.covariance_m2)
    << ",\n  \"T_world_hole\": " << list(r.hole_world.T_frame_obj.matrix())
    << ",\n  \"residual_px\": " << list(Eigen::Matrix<double, 1, 1>(r.centre_left.residual_px))
    << ",\n  \"left\": " << view(r.summary.left) << ",\n  \"right\": " << view(r.summary.right)
    << "\n}\n";
  return s.str();
}

int runFind(const FindArgs& args) {
  // Cheap argument checks first.
  if (!args.manual.empty() && !args.manual_file.empty()) {
    throw std::invalid_argument("give either --manual or --manual-file, not both");
  }
  std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> manual;
  if (!args.manual.empty()) manual = parseManual(args.manual, "--manual");
  if (!args.manual_file.empty()) {
    int line = 0;
    const std::string text = firstDataLine(args.manual_file, "--manual-file", &line);
    manual = parseManual(text, args.manual_file + ":" + std::to_string(line));
  }
  if (!manual && (args.left_file.empty() || args.right_file.empty())) {
    throw std::invalid_argument("--left and --right images are needed (or --manual pixels)");
  }
  const calibration::StereoCalibration calib = calibration::readStereoCalibration(args.calib_file);
  models::Image left, right;
  if (!args.left_file.empty()) {
    left = readImage(args.left_file, "--left");
    checkSize(left, calib.rig.left, "--left", args.left_file, args.calib_file);
  }
  if (!args.right_file.empty()) {
    right = readImage(args.right_file, "--right");
    checkSize(right, calib.rig.right, "--right", args.right_file, args.calib_file);
  }
  const models::Environment scene = models::Environment::load(args.scene_file);
  {
    const models::Feature* f = scene.findFeature(args.feature);
    if (!f || f->type != models::FeatureType::Hole) {
      throw std::invalid_argument("--feature: " +
                                  std::string(f ? "'" + args.feature + "' is not a hole"
                                                : "no feature '" + args.feature + "'") +
                                  " in " + args.scene_file +
                                  "; its holes are: " + vision::holeNames(scene));
    }
  }
  Eigen::Isometry3d T_world_left;
  std::string pose_from;
  if (!args.camera_pose_file.empty()) {
    T_world_left = readPose(args.camera_pose_file);
    pose_from = args.camera_pose_file;
  } else {
    const models::RobotModel robot = models::loadRobot(args.robot_file);
    if (!robot.stereo) {
      throw std::invalid_argument("the robot " + args.robot_file +
                                  " has no stereo mount; give --camera-pose");
    }
    const models::Kinematics kinematics(robot);
    T_world_left = kinematics.fkWorld(robot.state, robot.stereo->frame);
    pose_from = "the Robot DB's stereo mount at its present state (" + args.robot_file + ")";
  }

  vision::FindOptions options;
  if (args.sigma_px >= 0) {
    options.extra_sigma_px = args.sigma_px;
    options.manual_sigma_px = std::max(args.sigma_px, 1e-6);
  }
  options.plane_prior_sigma_m = args.plane_prior_sigma_m;
  const vision::FindResult result =
      manual ? vision::findHoleManual(calib.rig, manual->first, manual->second, scene, args.feature,
                                      T_world_left, options)
             : vision::findHole(calib.rig, left, right, scene, args.feature, T_world_left, options);

  std::ostringstream out;
  out << args.feature << ": " << result.summary.report() << "\n";
  if (result.ok()) {
    const Eigen::Vector3d p = result.centre_world.p_m;
    const Eigen::Vector3d sd = result.centre_world.covariance_m2.diagonal().cwiseSqrt();
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "  centre in world (%.2f, %.2f, %.2f) mm, 1-sigma (%.2f, %.2f, %.2f) mm; "
                  "%.2f mm from the DB; residual %.3f px\n",
                  1e3 * p.x(), 1e3 * p.y(), 1e3 * p.z(), 1e3 * sd.x(), 1e3 * sd.y(), 1e3 * sd.z(),
                  1e3 * result.summary.prior_offset_m, result.centre_world.residual_px);
    out << buf << "  camera pose from " << pose_from << "\n";
  }
  if (!args.out_file.empty()) {
    writeAtomically(args.out_file, resultText(args.feature, result));
    out << "  wrote " << args.out_file << "\n";
  }
  if (!args.update_scene.empty()) {
    if (!result.ok()) {
      out << "  --update-scene: not written, the hole was not found\n";
    } else {
      models::Environment updated = scene;
      const std::string what = vision::updateEnvironment(updated, args.feature, result);
      writeAtomically(args.update_scene, updated.toYaml(args.update_scene));
      out << "  " << what << "; wrote " << args.update_scene << "\n";
    }
  }
  std::cout << out.str();
  return result.ok() ? 0 : 1;
}

}  // namespace

void addFindCommand(CLI::App& app, CommandSet& commands) {
  auto args = std::make_shared<FindArgs>();
  args->robot_file = dataFile("models/robots/lw6_boom/robot.yaml");
  args->scene_file = dataFile("models/scenes/pole_crossarm/environment.yaml");
  CLI::App* find = app.add_subcommand(
      "find", "Find a hole of the Environment DB in a stereo pair (auto, or manual pixels)");
  find->add_option("--calib", args->calib_file, "Stereo calibration (OpenCV FileStorage)")
      ->required();
  find->add_option("--left", args->left_file, "Left image");
  find->add_option("--right", args->right_file, "Right image");
  find->add_option("--robot", args->robot_file, "Robot DB (for the stereo mount)")
      ->capture_default_str();
  find->add_option("--scene", args->scene_file, "Environment DB")->capture_default_str();
  find->add_option("--feature", args->feature, "Hole to find")->capture_default_str();
  find->add_option("--manual", args->manual,
                   "Manual mode: the hole centre's raw pixels 'uL,vL:uR,vR'");
  find->add_option("--manual-file", args->manual_file,
                   "Manual mode: a file whose first line is 'uL,vL:uR,vR'");
  find->add_option("--camera-pose", args->camera_pose_file,
                   "File of the 4x4 row-major T_world_left (m); default: the Robot DB's mount");
  find->add_option("--sigma", args->sigma_px,
                   "Pixel noise added to each centre (auto) / click error (manual, default 1), px")
      ->check(CLI::NonNegativeNumber);
  find->add_option("--plane-prior-sigma", args->plane_prior_sigma_m,
                   "Use the DB's entry plane as a measurement of this 1-sigma, m (0: off)")
      ->check(CLI::NonNegativeNumber);
  find->add_option("--out", args->out_file, "Write the result (JSON; YAML for .yaml/.yml)");
  find->add_option("--update-scene", args->update_scene,
                   "Write the Environment DB updated with the found hole");
  commands.add(find, [args]() { return runFind(*args); });
}

}  // namespace linework::apps
