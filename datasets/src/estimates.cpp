#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <linework/datasets/estimates.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

#include "csv.hpp"
#include "yaml_io.hpp"

namespace linework::datasets {

namespace fs = std::filesystem;
using models::ParseError;

namespace {

const std::vector<std::string> kPoseColumns = {"frame", "tx", "ty", "tz",    "qx",
                                               "qy",    "qz", "qw", "status"};
const std::vector<std::string> kPoseExtra = {"object", "ref", "residual_px"};
const std::vector<std::string> kPointColumns = {"frame",  "name",   "ref",    "x",      "y",
                                                "z",      "cov_xx", "cov_xy", "cov_xz", "cov_yy",
                                                "cov_yz", "cov_zz", "status"};

void checkName(const std::string& name, const char* what) {
  if (name.find_first_of(",\"\n\r") != std::string::npos) {
    throw std::invalid_argument(std::string(what) + " '" + name + "' has , \" or a newline");
  }
}

// NaN is written as "nan" (unknown covariance / residual).
std::string num(double v) { return std::isfinite(v) ? csv::format(v) : std::string("nan"); }

double numOrNan(const csv::Table& t, const csv::Row& row, std::size_t col,
                const std::string& what) {
  const std::string& f = row.fields[col];
  if (f == "nan" || f == "NaN" || f.empty()) return std::numeric_limits<double>::quiet_NaN();
  return csv::number(t, row, col, what);
}

void writeAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, path);
}

}  // namespace

struct EstimatesWriter::Impl {
  fs::path dir;
  EstimatesWriterOptions options;
  std::ofstream poses, points;
  std::int64_t last_pose_frame = -1, last_point_frame = -1;
  bool closed = false;
  RunInfo info;

  void open(std::ofstream& s, const char* name, const std::vector<std::string>& header) {
    s.open(dir / name, std::ios::binary | std::ios::trunc);
    if (!s) throw std::runtime_error((dir / name).string() + ": cannot write");
    for (std::size_t i = 0; i < header.size(); ++i) s << (i ? "," : "") << header[i];
    s << '\n';
    s.flush();
  }
  void checkOpen() const {
    if (closed) throw std::logic_error("EstimatesWriter: already closed");
  }
};

EstimatesWriter::EstimatesWriter(const std::string& dir, const EstimatesWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.dir = dir;
  w.options = options;
  fs::create_directories(w.dir);
  if (!options.overwrite && (fs::exists(w.dir / "run.yaml") || fs::exists(w.dir / "poses.csv"))) {
    throw std::runtime_error(dir + ": already holds estimates (overwrite them explicitly)");
  }
  fs::remove(w.dir / "run.yaml");
  std::vector<std::string> header = kPoseColumns;
  if (options.extended_pose_columns)
    header.insert(header.end(), kPoseExtra.begin(), kPoseExtra.end());
  w.open(w.poses, "poses.csv", header);
  w.open(w.points, "points.csv", kPointColumns);
}

EstimatesWriter::~EstimatesWriter() {
  if (impl_ && !impl_->closed) {
    try {
      close(impl_->info);
    } catch (...) {
    }
  }
}

bool EstimatesWriter::closed() const { return impl_->closed; }

void EstimatesWriter::addPose(const PoseEstimate& p) {
  Impl& w = *impl_;
  w.checkOpen();
  const std::string at = "frame " + std::to_string(p.frame) + ": ";
  if (p.frame < w.last_pose_frame) {
    throw std::invalid_argument(at + "pose estimate after frame " +
                                std::to_string(w.last_pose_frame));
  }
  if (!p.T_ref_obj.matrix().allFinite()) throw std::invalid_argument(at + "pose is not finite");
  checkName(p.object, "object");
  checkName(p.ref, "ref");
  checkName(p.status, "status");
  if (!w.options.extended_pose_columns && p.ref != "left_camera") {
    throw std::invalid_argument(at + "ref '" + p.ref +
                                "' needs the extended pose columns (only left_camera otherwise)");
  }
  const Eigen::Quaterniond q(p.T_ref_obj.linear());
  const Eigen::Vector3d t = p.T_ref_obj.translation();
  std::string line = std::to_string(p.frame);
  for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) {
    line += ',';
    line += csv::format(v);
  }
  line += "," + p.status;
  if (w.options.extended_pose_columns) {
    line += "," + p.object + "," + p.ref + "," + num(p.residual_px);
  }
  w.poses << line << '\n';
  w.poses.flush();
  if (!w.poses) throw std::runtime_error((w.dir / "poses.csv").string() + ": cannot write");
  w.last_pose_frame = p.frame;
}

void EstimatesWriter::addPoint(const PointEstimate& p) {
  Impl& w = *impl_;
  w.checkOpen();
  const std::string at = "frame " + std::to_string(p.frame) + ": ";
  if (p.frame < w.last_point_frame) {
    throw std::invalid_argument(at + "point estimate after frame " +
                                std::to_string(w.last_point_frame));
  }
  if (p.name.empty()) throw std::invalid_argument(at + "point without a name");
  checkName(p.name, "point name");
  checkName(p.ref, "ref");
  checkName(p.status, "status");
  const Eigen::Matrix3d& c = p.covariance_m2;
  std::string line = std::to_string(p.frame) + "," + p.name + "," + p.ref;
  for (double v :
       {p.p_m.x(), p.p_m.y(), p.p_m.z(), c(0, 0), c(0, 1), c(0, 2), c(1, 1), c(1, 2), c(2, 2)}) {
    line += ',';
    line += num(v);
  }
  line += "," + p.status;
  w.points << line << '\n';
  w.points.flush();
  if (!w.points) throw std::runtime_error((w.dir / "points.csv").string() + ": cannot write");
  w.last_point_frame = p.frame;
}

void EstimatesWriter::close(const RunInfo& info) {
  Impl& w = *impl_;
  w.checkOpen();
  w.closed = true;
  w.poses.close();
  w.points.close();
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << "linework-estimates";
  out << YAML::Key << "version" << YAML::Value << 1;
  out << YAML::Key << "dataset" << YAML::Value << info.dataset;
  out << YAML::Key << "object" << YAML::Value << info.object;
  out << YAML::Key << "camera" << YAML::Value << info.camera;
  out << YAML::Key << "mode" << YAML::Value << info.mode;
  out << YAML::Key << "model" << YAML::Value << info.model;
  out << YAML::Key << "created_by" << YAML::Value << info.created_by;
  out << YAML::Key << "first_frame" << YAML::Value << info.first_frame;
  out << YAML::Key << "last_frame" << YAML::Value << info.last_frame;
  out << YAML::Key << "frames" << YAML::Value << info.frames;
  out << YAML::Key << "wall_time_s" << YAML::Value << csv::format(info.wall_time_s);
  out << YAML::Key << "cpu_time_s" << YAML::Value << csv::format(info.cpu_time_s);
  out << YAML::Key << "dataset_duration_s" << YAML::Value << csv::format(info.dataset_duration_s);
  out << YAML::Key << "frames_per_s" << YAML::Value << csv::format(info.frames_per_s);
  out << YAML::Key << "realtime_factor" << YAML::Value << csv::format(info.realtime_factor);
  out << YAML::EndMap;
  writeAtomically(w.dir / "run.yaml", "# Linework estimates: see datasets/FORMAT.md\n" +
                                          std::string(out.c_str()) + "\n");
}

std::vector<PoseEstimate> readPoseEstimates(const std::string& path) {
  const csv::Table t = csv::read(path);
  std::vector<std::string> extended = kPoseColumns;
  extended.insert(extended.end(), kPoseExtra.begin(), kPoseExtra.end());
  const bool ext = t.header == extended;
  if (!ext) csv::expectHeader(t, kPoseColumns);
  std::vector<PoseEstimate> out;
  std::int64_t last = -1;
  for (const csv::Row& row : t.rows) {
    PoseEstimate p;
    p.frame = csv::integer(t, row, 0, "frame");
    const std::string at = "frame " + std::to_string(p.frame) + ": ";
    if (p.frame < last) {
      throw ParseError(t.at(row), at + "out of order (after frame " + std::to_string(last) + ")");
    }
    last = p.frame;
    double v[7];
    for (int k = 0; k < 7; ++k) v[k] = csv::number(t, row, 1 + k, at + kPoseColumns[1 + k]);
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1.0) > 1e-6) {
      throw ParseError(t.at(row), at + "quaternion norm " + csv::format(q.norm()) + " is not 1");
    }
    p.T_ref_obj = models::fromQuaternion({v[0], v[1], v[2]}, q);
    p.status = row.fields[8];
    if (p.status.empty()) throw ParseError(t.at(row), at + "empty status");
    if (ext) {
      p.object = row.fields[9];
      p.ref = row.fields[10];
      if (p.ref != "left_camera" && p.ref != "world") {
        throw ParseError(t.at(row), at + "ref '" + p.ref + "' must be left_camera or world");
      }
      p.residual_px = numOrNan(t, row, 11, at + "residual_px");
    }
    out.push_back(std::move(p));
  }
  return out;
}

Estimates readEstimates(const std::string& dir, bool require_run_yaml) {
  Estimates e;
  const fs::path root(dir);
  const fs::path run = root / "run.yaml";
  if (fs::exists(run)) {
    namespace y = models::yaml;
    const y::Document doc = y::load(run.string());
    y::rejectUnknownKeys(doc, doc.root,
                         {"format", "version", "dataset", "object", "camera", "mode", "model",
                          "created_by", "first_frame", "last_frame", "frames", "wall_time_s",
                          "cpu_time_s", "dataset_duration_s", "frames_per_s", "realtime_factor"},
                         "run.yaml");
    const YAML::Node format = y::require(doc, doc.root, "format", "run.yaml");
    if (y::asString(doc, format, "format") != "linework-estimates") {
      y::fail(doc, format, "format must be 'linework-estimates'");
    }
    auto str = [&](const char* key, std::string& out) {
      if (doc.root[key]) out = y::asString(doc, doc.root[key], key);
    };
    auto dbl = [&](const char* key, double& out) {
      if (doc.root[key]) out = y::asDouble(doc, doc.root[key], key);
    };
    auto i64 = [&](const char* key, std::int64_t& out) {
      if (doc.root[key]) out = y::asInt(doc, doc.root[key], key);
    };
    str("dataset", e.info.dataset);
    str("object", e.info.object);
    str("camera", e.info.camera);
    str("mode", e.info.mode);
    str("model", e.info.model);
    str("created_by", e.info.created_by);
    i64("first_frame", e.info.first_frame);
    i64("last_frame", e.info.last_frame);
    i64("frames", e.info.frames);
    dbl("wall_time_s", e.info.wall_time_s);
    dbl("cpu_time_s", e.info.cpu_time_s);
    dbl("dataset_duration_s", e.info.dataset_duration_s);
    dbl("frames_per_s", e.info.frames_per_s);
    dbl("realtime_factor", e.info.realtime_factor);
  } else if (require_run_yaml || !fs::exists(root / "poses.csv")) {
    std::string why = "no run.yaml: not a Linework run folder";
    if (fs::exists(root / "poses.csv")) why += ", or its writer did not finish (poses.csv exists)";
    throw ParseError({run.string(), 0, 0}, why);
  }
  if (fs::exists(root / "poses.csv")) e.poses = readPoseEstimates((root / "poses.csv").string());
  const fs::path points = root / "points.csv";
  if (fs::exists(points)) {
    const csv::Table t = csv::read(points.string());
    csv::expectHeader(t, kPointColumns);
    for (const csv::Row& row : t.rows) {
      PointEstimate p;
      p.frame = csv::integer(t, row, 0, "frame");
      const std::string at = "frame " + std::to_string(p.frame) + ": ";
      p.name = row.fields[1];
      if (p.name.empty()) throw ParseError(t.at(row), at + "empty name");
      p.ref = row.fields[2];
      if (p.ref != "left_camera" && p.ref != "world") {
        throw ParseError(t.at(row), at + "ref '" + p.ref + "' must be left_camera or world");
      }
      p.status = row.fields[12];
      for (int k = 0; k < 3; ++k) {
        p.p_m[k] = p.status == "ok" ? csv::number(t, row, 3 + k, at + kPointColumns[3 + k])
                                    : numOrNan(t, row, 3 + k, at + kPointColumns[3 + k]);
      }
      const int idx[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
      for (int k = 0; k < 6; ++k) {
        const double v = numOrNan(t, row, 6 + k, at + kPointColumns[6 + k]);
        p.covariance_m2(idx[k][0], idx[k][1]) = v;
        p.covariance_m2(idx[k][1], idx[k][0]) = v;
      }
      e.points.push_back(std::move(p));
    }
  }
  return e;
}

}  // namespace linework::datasets
