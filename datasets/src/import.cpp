#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/import.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

#include "csv.hpp"
#include "import_util.hpp"
#include "yaml_io.hpp"

namespace linework::datasets {

namespace fs = std::filesystem;
using models::ParseError;

void checkFramePattern(const std::string& pattern, const std::string& what) {
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < pattern.size() &&
           std::string("0123456789-+ #").find(pattern[j]) != std::string::npos)
      ++j;
    if (j >= pattern.size() || std::string("diu").find(pattern[j]) == std::string::npos) {
      throw std::invalid_argument(what + ": pattern '" + pattern +
                                  "' must use an integer conversion such as %04d");
    }
    ++conversions;
    i = j;
  }
  if (conversions != 1) {
    throw std::invalid_argument(what + ": pattern '" + pattern +
                                "' must have exactly one integer conversion (e.g. Image_%04d.pgm)");
  }
}

std::string formatFramePattern(const std::string& pattern, int frame) {
  char buf[4096];
  const int n = std::snprintf(buf, sizeof buf, pattern.c_str(), frame);
  if (n < 0 || n >= static_cast<int>(sizeof buf)) {
    throw std::invalid_argument("cannot format the pattern '" + pattern + "'");
  }
  return buf;
}

namespace {

using import_util::checkSameSize;
using import_util::folderName;
using import_util::TempFile;

// An image file as a models::Image (8-bit gray or RGB). `at` names the frame.
models::Image readImage(const std::string& path, const std::string& at, bool gray) {
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw ParseError({path, 0, 0}, at + "unreadable image");
  if (m.depth() == CV_16U) {
    throw ParseError({path, 0, 0}, at + "16-bit image (only 8-bit gray or colour images)");
  }
  if (m.depth() != CV_8U) throw ParseError({path, 0, 0}, at + "not an 8-bit image");
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  if (m.channels() == 3) {
    if (gray)
      cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
    else
      cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
  }
  if (m.channels() != 1 && m.channels() != 3) {
    throw ParseError({path, 0, 0}, at + "image has " + std::to_string(m.channels()) + " channels");
  }
  return import_util::toImage(m);
}

std::string readWhole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

// ---------------------------------------------------------------------------
// Image sequence

ImportSummary importSequence(const SequenceImportOptions& o, const std::string& out_dir) {
  if (o.left_pattern.empty()) throw std::invalid_argument("--left: the image pattern is required");
  checkFramePattern(o.left_pattern, "--left");
  const bool stereo = !o.right_pattern.empty();
  if (stereo) checkFramePattern(o.right_pattern, "--right");
  if (!o.pose_pattern.empty()) checkFramePattern(o.pose_pattern, "--poses");
  if (stereo && o.calibration_file.empty()) {
    throw std::invalid_argument("a stereo sequence needs a stereo calibration file (--calib)");
  }
  if (!o.calibration_file.empty() && o.intrinsics_px) {
    throw std::invalid_argument("give --calib or --intrinsics, not both");
  }
  if (o.calibration_file.empty() && !o.intrinsics_px) {
    throw std::invalid_argument("give the camera: --calib FILE or --intrinsics fx,fy,cx,cy");
  }
  if (o.first < 0 || (o.last >= 0 && o.last < o.first)) {
    throw std::invalid_argument("--first and --last must satisfy 0 <= first <= last (got " +
                                std::to_string(o.first) + ", " + std::to_string(o.last) + ")");
  }
  if (o.stamps_file.empty() && !(o.rate_hz > 0 && std::isfinite(o.rate_hz))) {
    throw std::invalid_argument("--rate must be > 0 Hz");
  }
  std::optional<calibration::StereoCalibration> calib;
  if (!o.calibration_file.empty()) calib = calibration::readStereoCalibration(o.calibration_file);

  // The frame range: every image must exist before anything is written.
  int last = o.last;
  if (last < 0) {
    last = o.first - 1;
    while (fs::is_regular_file(formatFramePattern(o.left_pattern, last + 1))) ++last;
    if (last < o.first) {
      throw std::invalid_argument("frame " + std::to_string(o.first) + ": image '" +
                                  formatFramePattern(o.left_pattern, o.first) +
                                  "' is missing (--left " + o.left_pattern + ")");
    }
  }
  for (int k = o.first; k <= last; ++k) {
    const std::string at = "frame " + std::to_string(k) + ": ";
    const std::pair<const std::string*, const char*> checks[] = {{&o.left_pattern, "image"},
                                                                 {&o.right_pattern, "right image"},
                                                                 {&o.pose_pattern, "pose file"}};
    for (const auto& [pattern, what] : checks) {
      if (pattern->empty()) continue;
      const std::string path = formatFramePattern(*pattern, k);
      if (!fs::is_regular_file(path)) {
        const char* option = pattern == &o.left_pattern    ? "--left"
                             : pattern == &o.right_pattern ? "--right"
                                                           : "--poses";
        throw std::invalid_argument(at + what + " '" + path + "' is missing (" + option + " " +
                                    *pattern + ")");
      }
    }
  }
  std::vector<double> stamps;
  if (!o.stamps_file.empty()) {
    std::ifstream in(o.stamps_file);
    if (!in) throw ParseError({o.stamps_file, 0, 0}, "cannot open the stamps file");
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      char* end = nullptr;
      const double v = std::strtod(line.c_str(), &end);
      if (end == line.c_str() || *end != '\0' || !std::isfinite(v)) {
        throw ParseError({o.stamps_file, n, 0}, "stamp '" + line + "' is not a number");
      }
      stamps.push_back(v);
    }
    if (static_cast<int>(stamps.size()) < last - o.first + 1) {
      throw ParseError({o.stamps_file, n, 0}, "has " + std::to_string(stamps.size()) +
                                                  " stamps for " +
                                                  std::to_string(last - o.first + 1) + " frames");
    }
  }

  DatasetInfo info;
  info.name = o.name.empty() ? folderName(out_dir) : o.name;
  info.description =
      "Imported image sequence " + o.left_pattern +
      (stereo ? " + " + o.right_pattern : std::string()) +
      (o.pose_pattern.empty()
           ? std::string()
           : ", poses " + o.pose_pattern +
                 (o.pose_kind == PoseFileKind::kCamObj ? " (T_cam_obj)" : " (T_world_cam)"));
  info.created_by = o.created_by;
  info.has_right = stereo;
  if (o.intrinsics_px) info.left_intrinsics_px = o.intrinsics_px;
  DatasetWriter writer(out_dir, info, o.calibration_file, {.overwrite = o.overwrite});
  models::Image first_image;
  ImportSummary summary;
  double prev_stamp = 0;
  for (int k = o.first; k <= last; ++k) {
    const std::string at = "frame " + std::to_string(k) + ": ";
    models::StereoFrame f;
    const std::string left = formatFramePattern(o.left_pattern, k);
    f.left = readImage(left, at, o.gray);
    if (k == o.first) {
      first_image = f.left;
      const int w = calib ? calib->rig.left.width() : 0, h = calib ? calib->rig.left.height() : 0;
      if (calib && (w != f.left.width || h != f.left.height)) {
        throw ParseError({left, 0, 0}, at + "image is " + std::to_string(f.left.width) + "x" +
                                           std::to_string(f.left.height) +
                                           ", the calibration is for " + std::to_string(w) + "x" +
                                           std::to_string(h));
      }
    }
    checkSameSize(f.left, first_image, left, at);
    if (stereo) {
      const std::string right = formatFramePattern(o.right_pattern, k);
      f.right = readImage(right, at, o.gray);
      checkSameSize(f.right, first_image, right, at);
    }
    const double stamp = stamps.empty() ? (k - o.first) / o.rate_hz : stamps[k - o.first];
    const std::int64_t index = writer.frameCount();
    if (index > 0 && !(stamp > prev_stamp)) {
      throw ParseError(
          {o.stamps_file, k - o.first + 1, 0},
          at + "stamp " + csv::format(stamp) + " s is not after " + csv::format(prev_stamp) + " s");
    }
    prev_stamp = stamp;
    writer.addFrame(stamp, f);
    if (!o.pose_pattern.empty()) {
      const std::string path = formatFramePattern(o.pose_pattern, k);
      Eigen::Isometry3d T;
      try {
        T = models::parseMatrixText(readWhole(path), path);
      } catch (const ParseError& e) {
        throw ParseError(e.where(), at + "pose file: " + e.message());
      }
      if (o.pose_kind == PoseFileKind::kCamObj) {
        writer.addGroundTruthPose(index, o.camera_name, Eigen::Isometry3d::Identity());
        writer.addGroundTruthPose(index, o.object_name, T);
      } else {
        writer.addGroundTruthPose(index, o.camera_name, T);
      }
      ++summary.truth_frames;
    }
  }
  writer.close();
  summary.frames = writer.frameCount();
  summary.message = "imported " + std::to_string(summary.frames) + (stereo ? " stereo" : " mono") +
                    " frames (" + std::to_string(o.first) + ".." + std::to_string(last) + ")" +
                    (summary.truth_frames ? " with ground-truth poses" : "") + " to " + out_dir;
  return summary;
}

// ---------------------------------------------------------------------------
// EuRoC

namespace {

struct EurocCamera {
  std::string name;  // cam0 / cam1
  models::PinholeCamera camera{1, 1, 1, 1, 0, 0};
  Eigen::Isometry3d T_B_cam = Eigen::Isometry3d::Identity();
  std::map<std::int64_t, std::string> files;  // stamp ns -> image path
};

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(trim(f));
  return out;
}

std::int64_t parseNs(const std::string& text, const std::string& file, int line) {
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v < 0) {
    throw ParseError({file, line, 0},
                     "timestamp '" + text + "' is not a non-negative integer (ns)");
  }
  return v;
}

EurocCamera readEurocCamera(const fs::path& mav0, const std::string& name) {
  EurocCamera c;
  c.name = name;
  const fs::path dir = mav0 / name;
  const std::string yaml = (dir / "sensor.yaml").string();
  if (!fs::exists(yaml)) throw ParseError({yaml, 0, 0}, "missing (EuRoC camera sensor.yaml)");
  namespace y = models::yaml;
  const y::Document doc = y::load(yaml);
  const YAML::Node T_BS = y::require(doc, doc.root, "T_BS", "sensor.yaml");
  const YAML::Node data = y::require(doc, T_BS, "data", "T_BS");
  const std::vector<double> d = y::asDoubles(doc, data, 16, "T_BS.data");
  Eigen::Matrix4d M;
  for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = d[static_cast<std::size_t>(i)];
  if (!models::isRotation(M.topLeftCorner<3, 3>(), 1e-4) ||
      (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    y::fail(doc, data, "T_BS is not a rigid transform");
  }
  c.T_B_cam.linear() = models::nearestRotation(M.topLeftCorner<3, 3>());
  c.T_B_cam.translation() = M.topRightCorner<3, 1>();
  if (const YAML::Node model = doc.root["camera_model"]) {
    if (y::asString(doc, model, "camera_model") != "pinhole") {
      y::fail(doc, model,
              "camera_model '" + model.as<std::string>() + "' is not supported (pinhole)");
    }
  }
  const std::vector<double> res =
      y::asDoubles(doc, y::require(doc, doc.root, "resolution", "sensor.yaml"), 2, "resolution");
  const std::vector<double> k =
      y::asDoubles(doc, y::require(doc, doc.root, "intrinsics", "sensor.yaml"), 4, "intrinsics");
  models::Distortion dist;
  if (const YAML::Node dm = doc.root["distortion_model"]) {
    const std::string model = y::asString(doc, dm, "distortion_model");
    if (model != "radial-tangential") {
      y::fail(doc, dm, "distortion_model '" + model + "' is not supported (radial-tangential)");
    }
  }
  if (const YAML::Node dc = doc.root["distortion_coefficients"]) {
    if (!dc.IsSequence() || (dc.size() != 4 && dc.size() != 5)) {
      y::fail(doc, dc, "distortion_coefficients must be [k1, k2, p1, p2] (or with k3)");
    }
    const std::vector<double> v = y::asDoubles(doc, dc, dc.size(), "distortion_coefficients");
    dist = {v[0], v[1], v[2], v[3], v.size() == 5 ? v[4] : 0.0};
  }
  try {
    c.camera = models::PinholeCamera(static_cast<int>(res[0]), static_cast<int>(res[1]), k[0], k[1],
                                     k[2], k[3], dist);
  } catch (const std::exception& e) {
    throw ParseError({yaml, 0, 0}, std::string("camera: ") + e.what());
  }

  const std::string csv_path = (dir / "data.csv").string();
  std::ifstream in(csv_path);
  if (!in) throw ParseError({csv_path, 0, 0}, "missing (EuRoC camera data.csv)");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto f = split(line);
    if (f.size() != 2) {
      throw ParseError({csv_path, n, 0}, "expected 'timestamp [ns],filename', got '" + line + "'");
    }
    const std::int64_t ns = parseNs(f[0], csv_path, n);
    const fs::path image = dir / "data" / f[1];
    if (!fs::exists(image)) {
      throw ParseError({csv_path, n, 0},
                       "image '" + (fs::path(name) / "data" / f[1]).string() + "' does not exist");
    }
    if (!c.files.emplace(ns, image.string()).second) {
      throw ParseError({csv_path, n, 0}, "timestamp " + f[0] + " twice");
    }
  }
  if (c.files.empty()) throw ParseError({csv_path, n, 0}, "no images listed");
  return c;
}

struct BodySample {
  std::int64_t ns;
  Eigen::Isometry3d T_R_B;
};

std::vector<BodySample> readEurocTruth(const fs::path& mav0) {
  std::vector<BodySample> out;
  const fs::path p = mav0 / "state_groundtruth_estimate0" / "data.csv";
  if (!fs::exists(p)) return out;
  std::ifstream in(p);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto f = split(line);
    if (f.size() < 8) {
      throw ParseError({p.string(), n, 0},
                       "expected timestamp, p_RS_R x y z, q_RS w x y z (8 or more fields)");
    }
    BodySample s;
    s.ns = parseNs(f[0], p.string(), n);
    double v[7];
    for (int k = 0; k < 7; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(f[1 + k].c_str(), &end);
      if (f[1 + k].empty() || *end != '\0' || !std::isfinite(v[k])) {
        throw ParseError({p.string(), n, 0},
                         "field " + std::to_string(k + 2) + " '" + f[1 + k] + "' is not a number");
      }
    }
    const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw ParseError({p.string(), n, 0},
                       "quaternion norm " + csv::format(q.norm()) + " is not 1");
    }
    s.T_R_B = models::fromQuaternion({v[0], v[1], v[2]}, q.normalized());
    if (!out.empty() && s.ns <= out.back().ns) {
      throw ParseError({p.string(), n, 0}, "timestamp " + f[0] + " is not after the previous one");
    }
    out.push_back(s);
  }
  return out;
}

std::optional<Eigen::Isometry3d> interpolateTruth(const std::vector<BodySample>& truth,
                                                  std::int64_t ns) {
  if (truth.empty() || ns < truth.front().ns || ns > truth.back().ns) return std::nullopt;
  auto it = std::lower_bound(truth.begin(), truth.end(), ns,
                             [](const BodySample& s, std::int64_t t) { return s.ns < t; });
  if (it->ns == ns) return it->T_R_B;
  const BodySample& b = *it;
  const BodySample& a = *(it - 1);
  const double s = static_cast<double>(ns - a.ns) / static_cast<double>(b.ns - a.ns);
  return models::interpolate(a.T_R_B, b.T_R_B, s);
}

}  // namespace

ImportSummary importEuroc(const std::string& euroc_dir, const std::string& out_dir,
                          const EurocImportOptions& o) {
  if (o.step < 1) throw std::invalid_argument("--step must be >= 1");
  fs::path mav0 = fs::path(euroc_dir) / "mav0";
  if (!fs::is_directory(mav0)) {
    if (fs::path(euroc_dir).filename() == "mav0" && fs::is_directory(euroc_dir))
      mav0 = euroc_dir;
    else
      throw ParseError({mav0.string(), 0, 0}, "not a EuRoC folder (no mav0/)");
  }
  const EurocCamera cam0 = readEurocCamera(mav0, "cam0");
  const EurocCamera cam1 = readEurocCamera(mav0, "cam1");
  if (cam0.camera.width() != cam1.camera.width() || cam0.camera.height() != cam1.camera.height()) {
    throw ParseError({(mav0 / "cam1" / "sensor.yaml").string(), 0, 0},
                     "resolution differs from cam0");
  }
  models::StereoRig rig{cam0.camera, cam1.camera, cam0.T_B_cam.inverse() * cam1.T_B_cam};
  TempFile calib_file("linework_euroc_calib");
  calibration::WriteOptions write_options;
  write_options.comment =
      "Imported from EuRoC " + euroc_dir + ": T_left_right = inverse(T_B_cam0) T_B_cam1";
  calibration::writeStereoCalibration(calib_file.path.string(),
                                      calibration::makeStereoCalibration(rig), write_options);
  const std::vector<BodySample> truth = readEurocTruth(mav0);

  DatasetInfo info;
  info.name = o.name.empty() ? folderName(out_dir) : o.name;
  info.description = "Imported EuRoC MAV sequence " + euroc_dir;
  info.created_by = o.created_by;
  DatasetWriter writer(out_dir, info, calib_file.path.string(), {.overwrite = o.overwrite});
  ImportSummary summary;
  std::int64_t pair = 0;
  for (const auto& [ns, left_path] : cam0.files) {
    const auto right = cam1.files.find(ns);
    if (right == cam1.files.end()) {
      ++summary.skipped;
      continue;
    }
    if (pair++ % o.step != 0) continue;
    if (o.max_frames >= 0 && writer.frameCount() >= o.max_frames) break;
    const std::int64_t k = writer.frameCount();
    const std::string at =
        "frame " + std::to_string(k) + " (stamp " + std::to_string(ns) + " ns): ";
    models::StereoFrame f;
    f.left = readImage(left_path, at, true);
    f.right = readImage(right->second, at, true);
    for (const auto* im : {&f.left, &f.right}) {
      if (im->width != rig.left.width() || im->height != rig.left.height()) {
        throw ParseError({im == &f.left ? left_path : right->second, 0, 0},
                         at + "image is " + std::to_string(im->width) + "x" +
                             std::to_string(im->height) + ", sensor.yaml says " +
                             std::to_string(rig.left.width()) + "x" +
                             std::to_string(rig.left.height()));
      }
    }
    writer.addFrame(static_cast<double>(ns) * 1e-9, f);
    if (const auto T_R_B = interpolateTruth(truth, ns)) {
      writer.addGroundTruthPose(k, "body", *T_R_B);
      writer.addGroundTruthPose(k, o.camera_name, *T_R_B * cam0.T_B_cam);
      ++summary.truth_frames;
    }
  }
  for (const auto& [ns, path] : cam1.files) summary.skipped += cam0.files.count(ns) ? 0 : 1;
  writer.close();
  summary.frames = writer.frameCount();
  summary.message = "imported " + std::to_string(summary.frames) + " EuRoC stereo frames (" +
                    std::to_string(summary.skipped) + " unpaired images skipped, " +
                    std::to_string(summary.truth_frames) + " with ground truth) to " + out_dir;
  return summary;
}

// ---------------------------------------------------------------------------
// Convert

ImportSummary convertDataset(const std::string& in_dir, const std::string& out_dir,
                             const ConvertOptions& o) {
  if (fs::exists(in_dir) && fs::exists(out_dir) && fs::equivalent(in_dir, out_dir)) {
    throw std::invalid_argument("the output folder is the input folder");
  }
  const Dataset in = Dataset::open(in_dir);
  const std::int64_t last = o.last < 0 ? in.size() - 1 : o.last;
  if (o.first < 0 || last < o.first || last >= in.size()) {
    throw std::invalid_argument("--from and --to must satisfy 0 <= from <= to < " +
                                std::to_string(in.size()) + " (got " + std::to_string(o.first) +
                                ", " + std::to_string(last) + ")");
  }
  DatasetInfo info = in.info();
  info.name = o.name.empty() ? folderName(out_dir) : o.name;
  info.description =
      in.info().description + (o.gray ? "; gray" : "") +
      (o.first > 0 || last < in.size() - 1 ? "; frames " + std::to_string(o.first) + ".." +
                                                 std::to_string(last) + " of " + in.info().name
                                           : "");
  if (!o.created_by.empty()) {
    info.created_by =
        in.info().created_by.empty() ? o.created_by : in.info().created_by + "; " + o.created_by;
  }
  DatasetWriter writer(out_dir, info, in.calibrationPath(), {.overwrite = o.overwrite});
  auto toGray = [](models::Image& im) {
    if (im.channels != 3) return;
    cv::Mat rgb(im.height, im.width, CV_8UC3, im.data.data());
    cv::Mat g;
    cv::cvtColor(rgb, g, cv::COLOR_RGB2GRAY);
    im.channels = 1;
    im.data.assign(g.data, g.data + g.total());
  };
  ImportSummary summary;
  for (std::int64_t k = o.first; k <= last; ++k) {
    models::StereoFrame f = in.loadFrame(k);
    if (o.gray) {
      toGray(f.left);
      if (info.has_right) toGray(f.right);
    }
    const FrameRecord& r = in.frame(k);
    writer.addFrame(r.stamp_s, f, r.joint_positions, r.T_world_tool);
  }
  for (const PoseSample& s : in.groundTruthPoses()) {
    if (s.frame >= o.first && s.frame <= last)
      writer.addGroundTruthPose(s.frame - o.first, s.name, s.T_world_x);
  }
  for (const PointSample& s : in.groundTruthPoints()) {
    if (s.frame >= o.first && s.frame <= last)
      writer.addGroundTruthPoint(s.frame - o.first, s.name, s.p_world_m);
  }
  writer.close();
  summary.frames = writer.frameCount();
  summary.message = "wrote " + std::to_string(summary.frames) + " frames" +
                    (o.gray ? " (gray)" : "") + " of " + in_dir + " to " + out_dir;
  return summary;
}

}  // namespace linework::datasets
