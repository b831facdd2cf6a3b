#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include <linework/datasets/dataset.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

#include "csv.hpp"
#include "yaml_io.hpp"

namespace linework::datasets {

namespace fs = std::filesystem;
using models::ParseError;

namespace {

constexpr const char* kFormat = "linework-dataset";
const std::vector<std::string> kPoseHeader = {"frame", "name", "tx", "ty", "tz",
                                              "qx",    "qy",   "qz", "qw"};
const std::vector<std::string> kPointHeader = {"frame", "name", "x", "y", "z"};
const std::vector<std::string> kToolColumns = {"tool_tx", "tool_ty", "tool_tz", "tool_qx",
                                               "tool_qy", "tool_qz", "tool_qw"};

std::vector<std::string> frameHeader(const DatasetInfo& info) {
  std::vector<std::string> h = {"frame", "stamp_s", "left"};
  if (info.has_right) h.push_back("right");
  if (info.has_depth) h.push_back("depth");
  for (const auto& j : info.joint_names) h.push_back("q:" + j);
  if (info.has_tool_pose) h.insert(h.end(), kToolColumns.begin(), kToolColumns.end());
  return h;
}

std::string frameFile(const char* folder, std::int64_t index) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s/%06lld.png", folder, static_cast<long long>(index));
  return buf;
}

std::string poseFields(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d t = T.translation();
  std::string s;
  for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) s += "," + csv::format(v);
  return s;
}

// Seven fields from `first` as T_world_x; the quaternion must be unit within 1e-6
// (what 7 significant digits give) and is normalised.
Eigen::Isometry3d parsePose(const csv::Table& t, const csv::Row& row, std::size_t first,
                            const std::string& what) {
  double v[7];
  for (int k = 0; k < 7; ++k) v[k] = csv::number(t, row, first + k, t.header[first + k]);
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    throw ParseError(t.at(row), what + ": quaternion norm " + csv::format(q.norm()) + " is not 1");
  }
  return models::fromQuaternion({v[0], v[1], v[2]}, q);
}

cv::Mat toMat(const models::Image& image) {
  const int type = image.channels == 1 ? CV_8UC1 : CV_8UC3;
  cv::Mat m(image.height, image.width, type, const_cast<std::uint8_t*>(image.data.data()));
  if (image.channels == 3) {
    cv::Mat bgr;
    cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    return bgr;
  }
  return m;
}

void checkImage(const models::Image& image, const char* which) {
  if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<std::size_t>(image.width) * image.height * image.channels) {
    throw std::invalid_argument(std::string(which) + " image is empty or malformed (" +
                                std::to_string(image.width) + "x" + std::to_string(image.height) +
                                "x" + std::to_string(image.channels) + ", " +
                                std::to_string(image.data.size()) + " bytes)");
  }
}

void writeFileAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, path);
}

// Reads one optional ground-truth CSV (frame,name,<values>): frames must exist, names
// be non-empty, and a (frame, name) pair appear once. `values` parses the columns
// after the name into the sample.
template <typename Sample, typename ParseValues>
void readGroundTruth(const fs::path& path, const std::vector<std::string>& header,
                     std::int64_t frames, std::vector<Sample>& samples,
                     std::map<std::pair<std::int64_t, std::string>, std::size_t>& index,
                     ParseValues values) {
  if (!fs::exists(path)) return;
  const csv::Table t = csv::read(path.string());
  csv::expectHeader(t, header);
  for (const csv::Row& row : t.rows) {
    Sample s;
    s.frame = csv::integer(t, row, 0, "frame");
    if (s.frame >= frames) {
      throw ParseError(t.at(row), "frame " + std::to_string(s.frame) + " is not in the dataset (" +
                                      std::to_string(frames) + " frames)");
    }
    s.name = row.fields[1];
    if (s.name.empty()) throw ParseError(t.at(row), "empty name");
    values(t, row, s);
    if (!index.emplace(std::make_pair(s.frame, s.name), samples.size()).second) {
      throw ParseError(t.at(row),
                       "frame " + std::to_string(s.frame) + " has '" + s.name + "' twice");
    }
    samples.push_back(std::move(s));
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// Writer

struct DatasetWriter::Impl {
  fs::path dir;
  DatasetInfo info;
  std::ofstream frames, poses, points;
  std::int64_t count = 0;
  double last_stamp_s = 0;
  bool closed = false;

  void open(std::ofstream& s, const char* name, const std::vector<std::string>& header) {
    s.open(dir / name, std::ios::binary | std::ios::trunc);
    if (!s) throw std::runtime_error((dir / name).string() + ": cannot write");
    for (std::size_t i = 0; i < header.size(); ++i) s << (i ? "," : "") << header[i];
    s << '\n';
  }
  void checkOpen() const {
    if (closed) throw std::logic_error("DatasetWriter: already closed");
  }
  void writeImage(const std::string& rel, const cv::Mat& m) {
    if (!cv::imwrite((dir / rel).string(), m)) {
      throw std::runtime_error((dir / rel).string() + ": cannot write image");
    }
  }
};

DatasetWriter::DatasetWriter(const std::string& dir, DatasetInfo info,
                             const std::string& calibration_source, const WriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.dir = dir;
  w.info = std::move(info);
  const bool exists = fs::exists(w.dir / "dataset.yaml") || fs::exists(w.dir / "frames.csv");
  if (exists && !options.overwrite) {
    throw std::runtime_error(dir + ": already holds a dataset (overwrite it explicitly)");
  }
  // Remove only what a dataset consists of; other files in the folder stay.
  for (const char* part :
       {"dataset.yaml", "frames.csv", "left", "right", "depth", "groundtruth", "calibration"}) {
    fs::remove_all(w.dir / part);
  }
  fs::create_directories(w.dir / "left");
  if (w.info.has_right) fs::create_directories(w.dir / "right");
  if (w.info.has_depth) fs::create_directories(w.dir / "depth");
  fs::create_directories(w.dir / "groundtruth");
  if (!calibration_source.empty()) {
    fs::create_directories(w.dir / "calibration");
    fs::copy_file(calibration_source, w.dir / "calibration" / "stereo.yaml");
    w.info.calibration_file = "calibration/stereo.yaml";
  } else {
    w.info.calibration_file.clear();
  }
  if (!(w.info.depth_scale_m > 0) || !std::isfinite(w.info.depth_scale_m)) {
    throw std::invalid_argument("depth_scale_m must be finite and > 0");
  }
  w.open(w.frames, "frames.csv", frameHeader(w.info));
  w.open(w.poses, "groundtruth/poses.csv", kPoseHeader);
  w.open(w.points, "groundtruth/points.csv", kPointHeader);
}

DatasetWriter::~DatasetWriter() {
  if (impl_ && !impl_->closed) {
    try {
      close();
    } catch (...) {
    }
  }
}

std::int64_t DatasetWriter::frameCount() const { return impl_->count; }

void DatasetWriter::addFrame(double stamp_s, const models::StereoFrame& images,
                             const Eigen::VectorXd& joint_positions,
                             const std::optional<Eigen::Isometry3d>& T_world_tool) {
  Impl& w = *impl_;
  w.checkOpen();
  const std::string at = "frame " + std::to_string(w.count) + ": ";
  if (!std::isfinite(stamp_s) || (w.count > 0 && !(stamp_s > w.last_stamp_s))) {
    throw std::invalid_argument(at + "stamp " + csv::format(stamp_s) + " s is not after " +
                                csv::format(w.last_stamp_s) + " s");
  }
  checkImage(images.left, "left");
  if (w.info.has_right) checkImage(images.right, "right");
  DatasetInfo& info = w.info;
  if (w.count == 0) {
    info.width_px = images.left.width;
    info.height_px = images.left.height;
    info.channels = images.left.channels;
  }
  for (const models::Image* im : {&images.left, info.has_right ? &images.right : nullptr}) {
    if (im && (im->width != info.width_px || im->height != info.height_px ||
               im->channels != info.channels)) {
      throw std::invalid_argument(at + "image size or channels differ from frame 0");
    }
  }
  if (w.info.has_depth &&
      (images.depth_left.width != info.width_px || images.depth_left.height != info.height_px ||
       images.depth_left.depth_m.size() !=
           static_cast<std::size_t>(info.width_px) * info.height_px)) {
    throw std::invalid_argument(at + "depth image missing or of another size than the left image");
  }
  if (joint_positions.size() != static_cast<Eigen::Index>(w.info.joint_names.size())) {
    throw std::invalid_argument(at + std::to_string(joint_positions.size()) +
                                " joint positions, the dataset has " +
                                std::to_string(w.info.joint_names.size()) + " joints");
  }
  if (!joint_positions.allFinite()) throw std::invalid_argument(at + "joint position not finite");
  if (T_world_tool.has_value() != w.info.has_tool_pose) {
    throw std::invalid_argument(at + (w.info.has_tool_pose ? "tool pose missing"
                                                           : "tool pose given but has_tool_pose "
                                                             "is false"));
  }

  // Images first, then the CSV line that refers to them: a crash never leaves a
  // line pointing at an image that was not written.
  std::string line = std::to_string(w.count) + "," + csv::format(stamp_s);
  const std::string left = frameFile("left", w.count);
  w.writeImage(left, toMat(images.left));
  line += "," + left;
  if (w.info.has_right) {
    const std::string right = frameFile("right", w.count);
    w.writeImage(right, toMat(images.right));
    line += "," + right;
  }
  if (w.info.has_depth) {
    cv::Mat depth(info.height_px, info.width_px, CV_16UC1);
    for (int i = 0; i < info.width_px * info.height_px; ++i) {
      const double units = std::round(images.depth_left.depth_m[i] / info.depth_scale_m);
      depth.at<std::uint16_t>(i / info.width_px, i % info.width_px) =
          static_cast<std::uint16_t>(std::clamp(units, 0.0, 65535.0));
    }
    const std::string file = frameFile("depth", w.count);
    w.writeImage(file, depth);
    line += "," + file;
  }
  for (Eigen::Index j = 0; j < joint_positions.size(); ++j) {
    line += "," + csv::format(joint_positions[j]);
  }
  if (T_world_tool) line += poseFields(*T_world_tool);
  w.frames << line << '\n';
  w.frames.flush();
  if (!w.frames) throw std::runtime_error((w.dir / "frames.csv").string() + ": cannot write");
  w.last_stamp_s = stamp_s;
  ++w.count;
}

void DatasetWriter::addGroundTruthPose(std::int64_t frame, const std::string& name,
                                       const Eigen::Isometry3d& T_world_x) {
  impl_->checkOpen();
  if (name.empty() || name.find_first_of(",\"\n") != std::string::npos) {
    throw std::invalid_argument("ground-truth name '" + name +
                                "' is empty or has , \" or a newline");
  }
  impl_->poses << frame << "," << name << poseFields(T_world_x) << '\n';
}

void DatasetWriter::addGroundTruthPoint(std::int64_t frame, const std::string& name,
                                        const Eigen::Vector3d& p_world_m) {
  impl_->checkOpen();
  if (name.empty() || name.find_first_of(",\"\n") != std::string::npos) {
    throw std::invalid_argument("ground-truth name '" + name +
                                "' is empty or has , \" or a newline");
  }
  impl_->points << frame << "," << name << "," << csv::format(p_world_m.x()) << ","
                << csv::format(p_world_m.y()) << "," << csv::format(p_world_m.z()) << '\n';
}

void DatasetWriter::close() {
  Impl& w = *impl_;
  w.checkOpen();
  w.closed = true;
  for (std::ofstream* s : {&w.frames, &w.poses, &w.points}) {
    s->flush();
    s->close();
  }
  w.info.frame_count = w.count;
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kFormat;
  out << YAML::Key << "version" << YAML::Value << 1;
  out << YAML::Key << "name" << YAML::Value << w.info.name;
  if (!w.info.description.empty())
    out << YAML::Key << "description" << YAML::Value << w.info.description;
  if (!w.info.created_by.empty())
    out << YAML::Key << "created_by" << YAML::Value << w.info.created_by;
  out << YAML::Key << "frame_count" << YAML::Value << w.count;
  if (!w.info.calibration_file.empty())
    out << YAML::Key << "calibration" << YAML::Value << w.info.calibration_file;
  out << YAML::Key << "images" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "width" << YAML::Value << w.info.width_px;
  out << YAML::Key << "height" << YAML::Value << w.info.height_px;
  out << YAML::Key << "channels" << YAML::Value << w.info.channels;
  out << YAML::Key << "right" << YAML::Value << w.info.has_right;
  out << YAML::Key << "depth" << YAML::Value << w.info.has_depth;
  out << YAML::Key << "depth_scale_m" << YAML::Value << csv::format(w.info.depth_scale_m);
  out << YAML::EndMap;
  if (w.info.left_intrinsics_px) {
    const auto& k = *w.info.left_intrinsics_px;
    out << YAML::Key << "camera" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "fx" << YAML::Value << csv::format(k[0]);
    out << YAML::Key << "fy" << YAML::Value << csv::format(k[1]);
    out << YAML::Key << "cx" << YAML::Value << csv::format(k[2]);
    out << YAML::Key << "cy" << YAML::Value << csv::format(k[3]);
    out << YAML::EndMap;
  }
  out << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "joints" << YAML::Value << YAML::Flow << w.info.joint_names;
  out << YAML::Key << "tool_pose" << YAML::Value << w.info.has_tool_pose;
  out << YAML::EndMap;
  out << YAML::EndMap;
  writeFileAtomically(w.dir / "dataset.yaml", "# Linework dataset: see datasets/FORMAT.md\n" +
                                                  std::string(out.c_str()) + "\n");
}

// ---------------------------------------------------------------------------
// Reader

Dataset Dataset::open(const std::string& dir, const OpenOptions& options) {
  Dataset ds;
  ds.dir_ = dir;
  const fs::path root(dir);
  const std::string yaml_path = (root / "dataset.yaml").string();
  if (!fs::exists(yaml_path)) {
    std::string why = "no dataset.yaml: not a Linework dataset";
    if (fs::exists(root / "frames.csv"))
      why += ", or its writer did not finish (frames.csv exists)";
    throw ParseError({yaml_path, 0, 0}, why);
  }
  namespace y = models::yaml;
  const y::Document doc = y::load(yaml_path);
  y::rejectUnknownKeys(doc, doc.root,
                       {"format", "version", "name", "description", "created_by", "frame_count",
                        "calibration", "images", "camera", "robot"},
                       "dataset.yaml");
  const YAML::Node format = y::require(doc, doc.root, "format", "dataset.yaml");
  if (y::asString(doc, format, "format") != kFormat) {
    y::fail(doc, format, std::string("format must be '") + kFormat + "'");
  }
  const YAML::Node version = y::require(doc, doc.root, "version", "dataset.yaml");
  if (y::asInt(doc, version, "version") != 1) y::fail(doc, version, "only version 1 is known");
  DatasetInfo& info = ds.info_;
  info.name = y::asString(doc, y::require(doc, doc.root, "name", "dataset.yaml"), "name");
  if (doc.root["description"])
    info.description = y::asString(doc, doc.root["description"], "description");
  if (doc.root["created_by"])
    info.created_by = y::asString(doc, doc.root["created_by"], "created_by");
  const YAML::Node count_node = y::require(doc, doc.root, "frame_count", "dataset.yaml");
  info.frame_count = y::asInt(doc, count_node, "frame_count");
  if (doc.root["calibration"]) {
    info.calibration_file = y::asString(doc, doc.root["calibration"], "calibration");
    if (!fs::exists(root / info.calibration_file)) {
      y::fail(doc, doc.root["calibration"],
              "calibration file '" + info.calibration_file + "' does not exist");
    }
  }
  const YAML::Node images = y::require(doc, doc.root, "images", "dataset.yaml");
  y::rejectUnknownKeys(
      doc, images, {"width", "height", "channels", "right", "depth", "depth_scale_m"}, "images");
  const YAML::Node channels = y::require(doc, images, "channels", "images");
  info.width_px = y::asInt(doc, y::require(doc, images, "width", "images"), "images.width");
  info.height_px = y::asInt(doc, y::require(doc, images, "height", "images"), "images.height");
  info.channels = y::asInt(doc, channels, "images.channels");
  if (info.frame_count > 0 && (info.width_px <= 0 || info.height_px <= 0)) {
    y::fail(doc, images, "image width and height must be > 0");
  }
  if (info.frame_count > 0 && info.channels != 1 && info.channels != 3) {
    y::fail(doc, channels, "channels must be 1 (gray) or 3 (RGB)");
  }
  info.has_right = y::asBool(doc, y::require(doc, images, "right", "images"), "images.right");
  info.has_depth = y::asBool(doc, y::require(doc, images, "depth", "images"), "images.depth");
  if (images["depth_scale_m"]) {
    info.depth_scale_m = y::asDouble(doc, images["depth_scale_m"], "images.depth_scale_m");
    if (!(info.depth_scale_m > 0))
      y::fail(doc, images["depth_scale_m"], "depth_scale_m must be > 0");
  }
  if (const YAML::Node camera = doc.root["camera"]) {
    y::rejectUnknownKeys(doc, camera, {"fx", "fy", "cx", "cy"}, "camera");
    std::array<double, 4> k{};
    const char* keys[4] = {"fx", "fy", "cx", "cy"};
    for (int i = 0; i < 4; ++i) {
      const YAML::Node v = y::require(doc, camera, keys[i], "camera");
      k[i] = y::asDouble(doc, v, std::string("camera.") + keys[i]);
      if (!std::isfinite(k[i]) || (i < 2 && !(k[i] > 0))) {
        y::fail(doc, v,
                std::string("camera.") + keys[i] + " must be finite" + (i < 2 ? " and > 0" : ""));
      }
    }
    info.left_intrinsics_px = k;
  }
  if (const YAML::Node robot = doc.root["robot"]) {
    y::rejectUnknownKeys(doc, robot, {"joints", "tool_pose"}, "robot");
    if (const YAML::Node joints = robot["joints"]) {
      if (!joints.IsSequence()) y::fail(doc, joints, "robot.joints must be a list of joint names");
      for (const auto& j : joints) info.joint_names.push_back(y::asString(doc, j, "joint name"));
    }
    if (robot["tool_pose"])
      info.has_tool_pose = y::asBool(doc, robot["tool_pose"], "robot.tool_pose");
  }

  // frames.csv
  const csv::Table frames = csv::read((root / "frames.csv").string());
  csv::expectHeader(frames, frameHeader(info));
  double last_stamp = 0;
  for (const csv::Row& row : frames.rows) {
    FrameRecord f;
    const std::int64_t expected = static_cast<std::int64_t>(ds.frames_.size());
    f.index = csv::integer(frames, row, 0, "frame");
    const std::string at = "frame " + std::to_string(f.index) + ": ";
    if (f.index != expected) {
      throw ParseError(
          frames.at(row),
          f.index > expected
              ? "frame " + std::to_string(expected) + " is missing (this line is frame " +
                    std::to_string(f.index) + ")"
              : at + "out of order or repeated (expected frame " + std::to_string(expected) + ")");
    }
    f.stamp_s = csv::number(frames, row, 1, at + "stamp_s");
    if (f.index > 0 && !(f.stamp_s > last_stamp)) {
      throw ParseError(frames.at(row), at + "stamp " + csv::format(f.stamp_s) + " s is not after " +
                                           csv::format(last_stamp) + " s");
    }
    last_stamp = f.stamp_s;
    std::size_t col = 2;
    auto file = [&](std::string& out, const char* what) {
      out = row.fields[col++];
      const fs::path p(out);
      if (out.empty() || p.is_absolute() || p.lexically_normal().string().rfind("..", 0) == 0) {
        throw ParseError(frames.at(row), at + what + " image '" + out +
                                             "' must be a path inside the dataset folder");
      }
      if (!fs::exists(root / p)) {
        throw ParseError(frames.at(row), at + what + " image '" + out + "' does not exist");
      }
    };
    file(f.left_file, "left");
    if (info.has_right) file(f.right_file, "right");
    if (info.has_depth) file(f.depth_file, "depth");
    f.joint_positions.resize(static_cast<Eigen::Index>(info.joint_names.size()));
    for (std::size_t j = 0; j < info.joint_names.size(); ++j) {
      f.joint_positions[static_cast<Eigen::Index>(j)] =
          csv::number(frames, row, col++, at + "q:" + info.joint_names[j]);
    }
    if (info.has_tool_pose) f.T_world_tool = parsePose(frames, row, col, at + "tool pose");
    ds.frames_.push_back(std::move(f));
  }
  if (static_cast<std::int64_t>(ds.frames_.size()) != info.frame_count) {
    y::fail(doc, count_node,
            "frame_count is " + std::to_string(info.frame_count) + " but frames.csv has " +
                std::to_string(ds.frames_.size()) + " frames");
  }

  // Ground truth (optional files).
  readGroundTruth(root / "groundtruth" / "poses.csv", kPoseHeader, ds.size(), ds.poses_,
                  ds.pose_index_, [](const csv::Table& t, const csv::Row& row, PoseSample& s) {
                    s.T_world_x =
                        parsePose(t, row, 2, "frame " + std::to_string(s.frame) + " " + s.name);
                  });
  readGroundTruth(root / "groundtruth" / "points.csv", kPointHeader, ds.size(), ds.points_,
                  ds.point_index_, [](const csv::Table& t, const csv::Row& row, PointSample& s) {
                    for (int k = 0; k < 3; ++k) {
                      s.p_world_m[k] = csv::number(t, row, 2 + k, t.header[2 + k]);
                    }
                  });

  if (options.decode_images) {
    for (std::int64_t i = 0; i < ds.size(); ++i) ds.loadFrame(i);
  }
  return ds;
}

const FrameRecord& Dataset::frame(std::int64_t index) const {
  if (index < 0 || index >= size()) {
    throw std::out_of_range("frame " + std::to_string(index) + " is not in the dataset (" +
                            std::to_string(size()) + " frames)");
  }
  return frames_[static_cast<std::size_t>(index)];
}

models::StereoFrame Dataset::loadFrame(std::int64_t index) const {
  const FrameRecord& f = frame(index);
  models::StereoFrame out;
  out.index = f.index;
  out.stamp_s = f.stamp_s;
  const std::string at = "frame " + std::to_string(f.index) + ": ";
  auto load = [&](const std::string& rel, models::Image& image) {
    const std::string path = (fs::path(dir_) / rel).string();
    cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (m.empty()) throw ParseError({path, 0, 0}, at + "unreadable image");
    if (m.depth() != CV_8U || (m.channels() != 1 && m.channels() != 3)) {
      throw ParseError({path, 0, 0}, at + "not an 8-bit gray or RGB image");
    }
    if (m.cols != info_.width_px || m.rows != info_.height_px || m.channels() != info_.channels) {
      throw ParseError({path, 0, 0},
                       at + "image is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                           "x" + std::to_string(m.channels()) + ", dataset.yaml says " +
                           std::to_string(info_.width_px) + "x" + std::to_string(info_.height_px) +
                           "x" + std::to_string(info_.channels));
    }
    if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
    image.width = m.cols;
    image.height = m.rows;
    image.channels = m.channels();
    image.stamp_s = f.stamp_s;
    image.data.assign(m.data, m.data + m.total() * m.elemSize());
  };
  load(f.left_file, out.left);
  if (!f.right_file.empty()) load(f.right_file, out.right);
  if (!f.depth_file.empty()) {
    const std::string path = (fs::path(dir_) / f.depth_file).string();
    const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (m.empty() || m.type() != CV_16UC1 || m.cols != info_.width_px ||
        m.rows != info_.height_px) {
      throw ParseError({path, 0, 0}, at + "unreadable depth image (expected 16-bit, " +
                                         std::to_string(info_.width_px) + "x" +
                                         std::to_string(info_.height_px) + ")");
    }
    out.depth_left.width = m.cols;
    out.depth_left.height = m.rows;
    out.depth_left.stamp_s = f.stamp_s;
    out.depth_left.depth_m.resize(m.total());
    for (int r = 0; r < m.rows; ++r)
      for (int c = 0; c < m.cols; ++c)
        out.depth_left.depth_m[static_cast<std::size_t>(r) * m.cols + c] =
            static_cast<float>(m.at<std::uint16_t>(r, c) * info_.depth_scale_m);
  }
  return out;
}

std::string Dataset::calibrationPath() const {
  if (info_.calibration_file.empty()) return "";
  return fs::absolute(fs::path(dir_) / info_.calibration_file).lexically_normal().string();
}

std::optional<Eigen::Isometry3d> Dataset::groundTruthPose(std::int64_t frame,
                                                          const std::string& name) const {
  const auto it = pose_index_.find({frame, name});
  if (it == pose_index_.end()) return std::nullopt;
  return poses_[it->second].T_world_x;
}

std::optional<Eigen::Vector3d> Dataset::groundTruthPoint(std::int64_t frame,
                                                         const std::string& name) const {
  const auto it = point_index_.find({frame, name});
  if (it == point_index_.end()) return std::nullopt;
  return points_[it->second].p_world_m;
}

}  // namespace linework::datasets
