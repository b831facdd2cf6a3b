// `linework calibrate handeye` and `linework calibrate convert`.
//
// handeye: robot poses T_base_flange per station (--poses CSV) plus, per station, either
// an image of the target (--images GLOB, matched to the poses by sorted file name, with
// --board SPEC and --camera CALIB) or the target pose T_cam_target (--target-poses CSV).
// Pose CSV: one station a line, either 16 numbers (the 4x4 matrix, row-major) or 7
// numbers x,y,z,qx,qy,qz,qw (metres; unit quaternion); a first line that is not numbers
// is a header; blank lines and lines starting with '#' are skipped. Stations whose image
// does not show the board are skipped and listed. Output (--out, YAML, written
// atomically): X and Y as 4x4 row-major, their standard deviations, per-station residuals.
//
// convert: between Linework's OpenCV stereo file, ROS camera_info (two files) and ViSP
// camera XML (+ extrinsics file). See calibration/camera_export.hpp.
#include <glob.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <linework/calibration/calibration_file.hpp>
#include <linework/calibration/camera_export.hpp>
#include <linework/calibration/hand_eye.hpp>
#include <linework/calibration/targets.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

#include "cli_inputs.hpp"
#include "command_set.hpp"
#include "output_folders.hpp"

namespace linework::apps {

namespace {

namespace lc = linework::calibration;

struct HandEyeArgs {
  std::string poses_file;
  std::string images_glob;
  std::string board;
  std::string camera_file;
  std::string camera_side = "left";
  std::string target_poses_file;
  std::string mode = "eye-in-hand";
  std::string init = "park";
  std::string cost = "pose";
  double sigma_rotation_deg = 0.1;
  double sigma_translation_mm = 1.0;
  std::string out_file;
};

struct ConvertArgs {
  std::vector<std::string> calib_files;
  std::string from = "opencv";
  std::string to;
  std::string extrinsics;
  std::string out;
  std::string out_right;
  std::string out_extrinsics;
};

std::vector<double> parseNumbers(const std::string& line) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= line.size()) {
    std::size_t end = line.find_first_of(", \t;", start);
    if (end == std::string::npos) end = line.size();
    std::string field = line.substr(start, end - start);
    while (!field.empty() && (field.back() == '\r')) field.pop_back();
    if (!field.empty()) {
      double v = 0;
      const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
      if (ec != std::errc() || ptr != field.data() + field.size()) return {};
      out.push_back(v);
    }
    start = end + 1;
  }
  return out;
}

/// Poses of a CSV (see the file comment); ParseError at the line for a bad one.
std::vector<Eigen::Isometry3d> readPoses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw models::ParseError({path}, "cannot open pose file");
  std::vector<Eigen::Isometry3d> poses;
  std::string line;
  int n = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    const std::vector<double> v = parseNumbers(line);
    if (v.empty() && first) {  // header
      first = false;
      continue;
    }
    first = false;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (v.size() == 16) {
      Eigen::Matrix4d M;
      for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = v[i];
      if (!M.allFinite() || !(M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).isZero(1e-9) ||
          !models::isRotation(M.topLeftCorner<3, 3>(), 1e-6)) {
        throw models::ParseError({path, n, 0},
                                 "not a rigid transform (rotation within 1e-6, last row 0 0 0 1)");
      }
      T.linear() = models::nearestRotation(M.topLeftCorner<3, 3>());
      T.translation() = M.topRightCorner<3, 1>();
    } else if (v.size() == 7) {
      try {
        T = models::fromQuaternion(Eigen::Vector3d(v[0], v[1], v[2]),
                                   Eigen::Quaterniond(v[6], v[3], v[4], v[5]));
      } catch (const std::invalid_argument& e) {
        throw models::ParseError({path, n, 0}, e.what());
      }
    } else {
      throw models::ParseError(
          {path, n, 0},
          "expected 16 numbers (4x4 row-major) or 7 (x,y,z,qx,qy,qz,qw), got " +
              (v.empty() ? std::string("'") + line + "'" : std::to_string(v.size()) + " numbers"));
    }
    poses.push_back(T);
  }
  if (poses.empty()) throw models::ParseError({path}, "no poses in the file");
  return poses;
}

std::vector<std::string> globFiles(const std::string& pattern) {
  glob_t g{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> out;
  if (rc == 0) {
    for (std::size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  }
  ::globfree(&g);
  std::sort(out.begin(), out.end());
  if (out.empty()) throw std::invalid_argument("--images '" + pattern + "' matches no file");
  return out;
}

models::PinholeCamera readCamera(const std::string& path, const std::string& side) {
  std::ifstream in(path);
  if (!in) throw models::ParseError({path}, "cannot open camera calibration file");
  std::stringstream text;
  text << in.rdbuf();
  if (text.str().find("camera_matrix") != std::string::npos) {
    return lc::readRosCameraInfo(path).camera;
  }
  const lc::StereoCalibration calib = lc::readStereoCalibration(path);
  return side == "right" ? calib.rig.right : calib.rig.left;
}

std::string row(const Eigen::MatrixXd& m) {
  std::string s = "[";
  char buffer[40];
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) {
      std::snprintf(buffer, sizeof buffer, "%.17g", m(r, c));
      s += (r || c ? ", " : "") + std::string(buffer);
    }
  }
  return s + "]";
}

int handEye(const HandEyeArgs& a) {
  checkCreatableOutputPath(a.out_file, "--out");
  lc::HandEyeOptions options;
  if (a.mode == "eye-in-hand") {
    options.mode = lc::HandEyeMode::kEyeInHand;
  } else if (a.mode == "eye-to-hand") {
    options.mode = lc::HandEyeMode::kEyeToHand;
  } else {
    throw std::invalid_argument("--mode must be eye-in-hand or eye-to-hand, got '" + a.mode + "'");
  }
  static const std::pair<const char*, lc::HandEyeInit> kInits[] = {
      {"tsai", lc::HandEyeInit::kTsai},
      {"park", lc::HandEyeInit::kPark},
      {"horaud", lc::HandEyeInit::kHoraud},
      {"andreff", lc::HandEyeInit::kAndreff},
      {"daniilidis", lc::HandEyeInit::kDaniilidis},
      {"visp", lc::HandEyeInit::kVisp}};
  const auto init = std::find_if(std::begin(kInits), std::end(kInits),
                                 [&](const auto& p) { return a.init == p.first; });
  if (init == std::end(kInits)) {
    throw std::invalid_argument(
        "--init must be tsai, park, horaud, andreff, daniilidis or visp, got '" + a.init + "'");
  }
  options.init = init->second;
  if (a.cost == "pose") {
    options.cost = lc::HandEyeCost::kPose;
  } else if (a.cost == "reprojection") {
    options.cost = lc::HandEyeCost::kReprojection;
  } else if (a.cost == "none") {
    options.cost = lc::HandEyeCost::kNone;
  } else {
    throw std::invalid_argument("--cost must be pose, reprojection or none, got '" + a.cost + "'");
  }
  options.sigma_rotation_rad = a.sigma_rotation_deg * M_PI / 180.0;
  options.sigma_translation_m = a.sigma_translation_mm * 1e-3;
  if (std::string why; !options.isValid(&why)) throw std::invalid_argument(why);
  if (a.images_glob.empty() == a.target_poses_file.empty()) {
    throw std::invalid_argument(
        "give either --images (with --board and --camera) or --target-poses");
  }

  const std::vector<Eigen::Isometry3d> robot = readPoses(a.poses_file);
  std::vector<lc::HandEyeStation> stations;
  std::vector<std::string> names;
  std::optional<models::PinholeCamera> camera;
  if (!a.camera_file.empty()) camera = readCamera(a.camera_file, a.camera_side);
  if (!a.target_poses_file.empty()) {
    const std::vector<Eigen::Isometry3d> targets = readPoses(a.target_poses_file);
    if (targets.size() != robot.size()) {
      throw std::invalid_argument(a.poses_file + " has " + std::to_string(robot.size()) +
                                  " poses but " + a.target_poses_file + " has " +
                                  std::to_string(targets.size()));
    }
    for (std::size_t i = 0; i < robot.size(); ++i) {
      stations.push_back({robot[i], targets[i], {}, {}});
      names.push_back("station " + std::to_string(i + 1));
    }
    if (options.cost == lc::HandEyeCost::kReprojection) {
      throw std::invalid_argument("--cost reprojection needs --images (corner detections)");
    }
  } else {
    if (a.board.empty() || !camera) {
      throw std::invalid_argument("--images needs --board and --camera");
    }
    const lc::TargetSpec spec = lc::parseTargetSpec(a.board);
    const std::vector<Eigen::Vector3d> points = lc::targetPoints(spec);
    const std::vector<std::string> images = globFiles(a.images_glob);
    if (images.size() != robot.size()) {
      throw std::invalid_argument("--images matches " + std::to_string(images.size()) +
                                  " files but " + a.poses_file + " has " +
                                  std::to_string(robot.size()) + " poses (one image per pose)");
    }
    std::vector<std::string> skipped;
    for (std::size_t i = 0; i < images.size(); ++i) {
      const models::Image image = lc::readGrayImage(images[i]);
      if (image.width != camera->width() || image.height != camera->height()) {
        throw std::invalid_argument(images[i] + " is " + std::to_string(image.width) + "x" +
                                    std::to_string(image.height) + ", the camera is " +
                                    std::to_string(camera->width()) + "x" +
                                    std::to_string(camera->height()));
      }
      const lc::TargetDetection d = lc::detectTarget(image, spec);
      lc::HandEyeStation st{robot[i], Eigen::Isometry3d::Identity(), {}, d.pixels};
      for (int id : d.ids) st.points_target_m.push_back(points[std::size_t(id)]);
      const lc::TargetPoseEstimate pose =
          d.found ? lc::estimateTargetPose(*camera, st.points_target_m, st.pixels)
                  : lc::TargetPoseEstimate{};
      if (!d.found || !pose.ok) {
        skipped.push_back(images[i] + " (" + (d.found ? pose.message : d.message) + ")");
        continue;
      }
      st.T_cam_target = pose.T_cam_target;
      stations.push_back(st);
      names.push_back(images[i]);
    }
    for (const std::string& s : skipped) std::cerr << "skipped " << s << "\n";
  }

  const lc::HandEyeSummary r = lc::calibrateHandEye(stations, options, camera ? &*camera : nullptr);
  if (r.termination == lc::HandEyeTermination::kDegenerate ||
      r.termination == lc::HandEyeTermination::kInvalidInput) {
    throw std::invalid_argument("hand-eye: " + r.message);
  }
  if (!r.ok()) {
    std::cerr << "linework: " << r.report() << "\n";
    return 1;
  }
  const bool in_hand = options.mode == lc::HandEyeMode::kEyeInHand;
  std::ostringstream o;
  o << "# linework calibrate handeye: " << r.report() << "\n"
    << "mode: " << lc::toString(options.mode) << "\n"
    << "init: " << lc::toString(options.init) << "\n"
    << "cost: " << lc::toString(options.cost) << "\n"
    << "# X and Y as 4x4 matrices, row-major; T_a_b maps points from b to a (metres)\n"
    << "X_frame: " << (in_hand ? "T_flange_cam" : "T_base_cam") << "\n"
    << "X: " << row(r.X.matrix()) << "\n"
    << "Y_frame: " << (in_hand ? "T_base_target" : "T_flange_target") << "\n"
    << "Y: " << row(r.Y.matrix()) << "\n";
  if (r.std_dev_X) {
    o << "# 1-sigma of a small left perturbation [wx wy wz (rad) tx ty tz (m)]\n"
      << "std_dev_X: " << row(r.std_dev_X->transpose()) << "\n"
      << "std_dev_Y: " << row(r.std_dev_Y->transpose()) << "\n";
  }
  o << "rms_rotation_deg: " << r.rms_rotation_deg << "\n"
    << "rms_translation_mm: " << r.rms_translation_mm << "\n";
  if (r.rms_reprojection_px) o << "rms_reprojection_px: " << *r.rms_reprojection_px << "\n";
  o << "stations:\n";
  for (std::size_t i = 0; i < r.residuals.size(); ++i) {
    o << "  - {source: \"" << names[i] << "\", rotation_deg: " << r.residuals[i].rotation_deg
      << ", translation_mm: " << r.residuals[i].translation_mm;
    if (r.residuals[i].reprojection_rms_px) {
      o << ", reprojection_px: " << *r.residuals[i].reprojection_rms_px;
    }
    o << "}\n";
  }
  createOutputFolders(a.out_file);
  writeFileAtomically(a.out_file, o.str());
  std::cout << r.report() << " -> " << a.out_file << "\n";
  return 0;
}

int convert(const ConvertArgs& a) {
  const auto need = [&](std::size_t n, const char* what) {
    if (a.calib_files.size() != n) {
      throw std::invalid_argument(std::string("--from ") + a.from + " needs " + what + ", got " +
                                  std::to_string(a.calib_files.size()) + " --calib file(s)");
    }
  };
  std::optional<lc::StereoCalibration> calib;
  if (a.from == "opencv") {
    need(1, "one --calib file");
    calib = lc::readStereoCalibration(a.calib_files[0]);
  } else if (a.from == "ros") {
    need(2, "two --calib files (left, then right camera_info)");
    calib = lc::readRosStereo(a.calib_files[0], a.calib_files[1]);
  } else if (a.from == "visp") {
    need(1, "one --calib file (the camera XML)");
    if (a.extrinsics.empty()) {
      throw std::invalid_argument("--from visp needs --extrinsics (T_right_left, 4x4 text)");
    }
    calib = lc::readVispStereo(a.calib_files[0], a.extrinsics);
  } else {
    throw std::invalid_argument("--from must be opencv, ros or visp, got '" + a.from + "'");
  }
  checkCreatableOutputPath(a.out, "--out");
  checkCreatableOutputPath(a.out_right, "--out-right");
  checkCreatableOutputPath(a.out_extrinsics, "--out-extrinsics");
  createOutputFolders(a.out);
  createOutputFolders(a.out_right);
  createOutputFolders(a.out_extrinsics);
  if (a.to == "opencv") {
    lc::WriteOptions w;
    w.comment = "Converted by linework calibrate convert from " + a.from + ": " + a.calib_files[0];
    lc::writeStereoCalibration(a.out, *calib, w);
    std::cout << "wrote " << a.out << "\n";
  } else if (a.to == "ros") {
    if (a.out_right.empty()) {
      throw std::invalid_argument("--to ros needs --out (left camera_info) and --out-right");
    }
    lc::writeRosStereo(a.out, a.out_right, *calib);
    std::cout << "wrote " << a.out << " and " << a.out_right << "\n";
  } else if (a.to == "visp") {
    std::string extrinsics = a.out_extrinsics;
    if (extrinsics.empty()) {
      extrinsics =
          std::filesystem::path(a.out).replace_extension("").string() + "_T_right_left.txt";
    }
    const lc::VispExport e = lc::writeVispStereo(a.out, *calib, extrinsics);
    std::cout << "wrote " << a.out << " and " << extrinsics << "\n"
              << "left: " << e.left.report() << "\nright: " << e.right.report() << "\n";
  } else {
    throw std::invalid_argument("--to must be opencv, ros or visp, got '" + a.to + "'");
  }
  return 0;
}

}  // namespace

void addHandEyeCommands(CLI::App& calibrate, CommandSet& commands) {
  auto he = std::make_shared<HandEyeArgs>();
  CLI::App* cmd = calibrate.add_subcommand(
      "handeye", "Hand-eye calibration: camera on the flange or fixed to the arm base");
  cmd->add_option("--poses", he->poses_file,
                  "CSV of robot T_base_flange per station: 16 numbers (4x4 row-major) or "
                  "x,y,z,qx,qy,qz,qw")
      ->required();
  cmd->add_option("--images", he->images_glob, "Target images, one per pose ('GLOB', sorted)");
  cmd->add_option("--board", he->board, "Target, e.g. chessboard:9x6:0.030");
  cmd->add_option("--camera", he->camera_file,
                  "Camera calibration: stereo file (OpenCV FileStorage) or ROS camera_info");
  cmd->add_option("--camera-side", he->camera_side, "left or right camera of a stereo file")
      ->check(CLI::IsMember({"left", "right"}))
      ->capture_default_str();
  cmd->add_option("--target-poses", he->target_poses_file,
                  "Instead of --images: CSV of T_cam_target per station (same formats)");
  cmd->add_option("--mode", he->mode, "eye-in-hand or eye-to-hand")->capture_default_str();
  cmd->add_option("--init", he->init, "tsai, park, horaud, andreff, daniilidis or visp")
      ->capture_default_str();
  cmd->add_option("--cost", he->cost, "Refinement: pose, reprojection or none")
      ->capture_default_str();
  cmd->add_option("--sigma-rotation-deg", he->sigma_rotation_deg,
                  "Pose cost weight: expected rotation misfit per station")
      ->capture_default_str();
  cmd->add_option("--sigma-translation-mm", he->sigma_translation_mm,
                  "Pose cost weight: expected translation misfit per station")
      ->capture_default_str();
  cmd->add_option("--out", he->out_file, "Result YAML")->required();
  commands.add(cmd, [he] { return handEye(*he); });

  auto cv = std::make_shared<ConvertArgs>();
  CLI::App* conv = calibrate.add_subcommand(
      "convert", "Convert a stereo calibration between OpenCV YAML, ROS camera_info and ViSP XML");
  conv->add_option("--calib", cv->calib_files,
                   "Input: OpenCV stereo file; ROS: left then right camera_info; ViSP: XML")
      ->required()
      ->expected(1, 2);
  conv->add_option("--from", cv->from, "opencv, ros or visp")->capture_default_str();
  conv->add_option("--extrinsics", cv->extrinsics, "--from visp: T_right_left (4x4 text)");
  conv->add_option("--to", cv->to, "opencv, ros or visp")->required();
  conv->add_option("--out", cv->out, "Output file (ROS: the left camera_info)")->required();
  conv->add_option("--out-right", cv->out_right, "--to ros: the right camera_info");
  conv->add_option("--out-extrinsics", cv->out_extrinsics,
                   "--to visp: T_right_left file (default: OUT stem + _T_right_left.txt)");
  commands.add(conv, [cv] { return convert(*cv); });
}

}  // namespace linework::apps
