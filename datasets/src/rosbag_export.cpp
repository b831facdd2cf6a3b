// A Linework dataset (and a run's estimates) to a ROS 1 bag (rosbag.hpp), through
// rosbag_bridge (C++17, the only file that sees ROS headers).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>
#include <linework/datasets/rosbag.hpp>
#include <linework/models/errors.hpp>

#include "csv.hpp"
#include "rosbag_bridge.hpp"

namespace linework::datasets {

namespace {

namespace fs = std::filesystem;
namespace rb = rosbag_bridge;

bool nameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// A valid ROS name segment: other characters become '_', "n" before a leading non-letter.
std::string rosName(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    if (!nameChar(c)) c = '_';
  }
  if (out.empty() || !std::isalpha(static_cast<unsigned char>(out[0]))) out = "n" + out;
  return out;
}

void checkPrefix(const std::string& prefix) {
  bool ok = prefix.size() >= 2 && prefix.front() == '/' && prefix.back() != '/' &&
            prefix.find("//") == std::string::npos;
  for (char c : prefix) ok = ok && (nameChar(c) || c == '/');
  if (!ok) {
    throw std::invalid_argument(
        "--topic-prefix must be '/' and name segments (letters, digits, _)"
        " without a trailing '/', got '" +
        prefix + "'");
  }
}

std::int64_t stampNs(double stamp_s, std::int64_t frame) {
  if (!(stamp_s >= 0)) {
    throw std::invalid_argument("frame " + std::to_string(frame) + ": stamp " +
                                csv::format(stamp_s) + " s is negative (ROS 1 times start at 0)");
  }
  return std::llround(stamp_s * 1e9);
}

rb::Image imageMessage(const models::Image& im, std::int64_t ns, const std::string& frame_id) {
  rb::Image m;
  m.stamp_ns = ns;
  m.frame_id = frame_id;
  m.encoding = im.channels == 1 ? "mono8" : "rgb8";
  m.width = static_cast<std::uint32_t>(im.width);
  m.height = static_cast<std::uint32_t>(im.height);
  m.step = static_cast<std::uint32_t>(im.width * im.channels);
  m.data = im.data;
  return m;
}

rb::CameraInfo infoMessage(const models::PinholeCamera& camera, const Eigen::Matrix3d& R,
                           const Eigen::Matrix<double, 3, 4>& P) {
  rb::CameraInfo c;
  c.width = static_cast<std::uint32_t>(camera.width());
  c.height = static_cast<std::uint32_t>(camera.height());
  c.distortion_model = "plumb_bob";
  const models::Distortion& d = camera.distortion();
  c.D = {d.k1, d.k2, d.p1, d.p2, d.k3};
  const Eigen::Matrix3d K = camera.cameraMatrix();
  for (int i = 0; i < 9; ++i) {
    c.K[static_cast<std::size_t>(i)] = K(i / 3, i % 3);
    c.R[static_cast<std::size_t>(i)] = R(i / 3, i % 3);
  }
  for (int i = 0; i < 12; ++i) c.P[static_cast<std::size_t>(i)] = P(i / 4, i % 4);
  return c;
}

rb::Pose poseMessage(const Eigen::Isometry3d& T, std::int64_t ns, const std::string& frame_id) {
  rb::Pose p;
  p.stamp_ns = ns;
  p.frame_id = frame_id;
  const Eigen::Quaterniond q(T.linear());
  p.t_m = {T.translation().x(), T.translation().y(), T.translation().z()};
  p.q_xyzw = {q.x(), q.y(), q.z(), q.w()};
  return p;
}

rb::Point pointMessage(const Eigen::Vector3d& p_m, std::int64_t ns, const std::string& frame_id) {
  return {ns, frame_id, {p_m.x(), p_m.y(), p_m.z()}};
}

// The camera info of both cameras, if the dataset has a camera.
struct CameraInfos {
  std::optional<rb::CameraInfo> left, right;
};

CameraInfos cameraInfos(const Dataset& ds) {
  CameraInfos out;
  if (!ds.calibrationPath().empty()) {
    const calibration::StereoCalibration c =
        calibration::readStereoCalibration(ds.calibrationPath());
    out.left = infoMessage(c.rig.left, c.rectification.R1, c.rectification.P1);
    if (ds.info().has_right)
      out.right = infoMessage(c.rig.right, c.rectification.R2, c.rectification.P2);
  } else if (const auto& k = ds.info().left_intrinsics_px) {
    const models::PinholeCamera camera(ds.info().width_px, ds.info().height_px, (*k)[0], (*k)[1],
                                       (*k)[2], (*k)[3]);
    Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
    P.leftCols<3>() = camera.cameraMatrix();
    out.left = infoMessage(camera, Eigen::Matrix3d::Identity(), P);
  }
  return out;
}

struct TempBag {
  fs::path path;
  bool keep = false;
  ~TempBag() {
    std::error_code ec;
    if (!keep) fs::remove(path, ec);
  }
};

}  // namespace

std::vector<RosbagTruthTopic> rosbagTruthTopics(const std::string& dataset_dir,
                                                const std::string& topic_prefix) {
  checkPrefix(topic_prefix);
  const Dataset ds = Dataset::open(dataset_dir);
  std::vector<RosbagTruthTopic> out;
  for (const PoseSample& s : ds.groundTruthPoses()) {
    const bool seen = std::any_of(out.begin(), out.end(),
                                  [&](const RosbagTruthTopic& t) { return t.name == s.name; });
    if (!seen) out.push_back({topic_prefix + "/groundtruth/" + rosName(s.name), s.name});
  }
  return out;
}

RosbagExportSummary exportRosbag(const std::string& dataset_dir, const std::string& bag,
                                 const RosbagExportOptions& o) {
  checkPrefix(o.topic_prefix);
  if (fs::exists(bag) && !o.overwrite) {
    throw std::invalid_argument(bag + ": exists (give --overwrite)");
  }
  const Dataset ds = Dataset::open(dataset_dir);
  std::optional<Estimates> estimates;
  if (!o.estimates_dir.empty()) estimates = readEstimates(o.estimates_dir);
  const std::string& P = o.topic_prefix;
  std::vector<std::int64_t> stamps;
  for (std::int64_t k = 0; k < ds.size(); ++k) stamps.push_back(stampNs(ds.frame(k).stamp_s, k));
  auto stampOf = [&](std::int64_t frame, const std::string& file) {
    if (frame < 0 || frame >= ds.size()) {
      throw models::ParseError({file, 0, 0}, "frame " + std::to_string(frame) +
                                                 " is not in the dataset " + dataset_dir + " (" +
                                                 std::to_string(ds.size()) + " frames)");
    }
    return stamps[static_cast<std::size_t>(frame)];
  };

  TempBag tmp{fs::path(bag + ".tmp")};
  RosbagExportSummary summary;
  {
    rb::Writer writer(tmp.path.string());
    const CameraInfos infos = cameraInfos(ds);
    for (std::int64_t k = 0; k < ds.size(); ++k) {
      const models::StereoFrame f = ds.loadFrame(k);
      const std::int64_t ns = stamps[static_cast<std::size_t>(k)];
      // One camera's image and (if any) camera info, stamped ns, in frame <side>_camera.
      auto camera = [&](const std::string& side, const models::Image& im,
                        const std::optional<rb::CameraInfo>& info) {
        writer.write(P + "/" + side + "/image_raw", imageMessage(im, ns, side + "_camera"));
        if (!info) return;
        rb::CameraInfo c = *info;
        c.stamp_ns = ns;
        c.frame_id = side + "_camera";
        writer.write(P + "/" + side + "/camera_info", c);
      };
      camera("left", f.left, infos.left);
      if (ds.info().has_right) camera("right", f.right, infos.right);
      ++summary.frames;
    }
    for (const PoseSample& s : ds.groundTruthPoses()) {
      writer.write(P + "/groundtruth/" + rosName(s.name),
                   poseMessage(s.T_world_x, stamps[static_cast<std::size_t>(s.frame)], "world"));
      ++summary.truth_poses;
    }
    for (const PointSample& s : ds.groundTruthPoints()) {
      writer.write(P + "/groundtruth_points/" + rosName(s.name),
                   pointMessage(s.p_world_m, stamps[static_cast<std::size_t>(s.frame)], "world"));
      ++summary.truth_points;
    }
    if (estimates) {
      const std::string poses_file = (fs::path(o.estimates_dir) / "poses.csv").string();
      const std::string points_file = (fs::path(o.estimates_dir) / "points.csv").string();
      const std::string default_object =
          estimates->info.object.empty() ? "object" : estimates->info.object;
      for (const PoseEstimate& e : estimates->poses) {
        const std::int64_t ns = stampOf(e.frame, poses_file);
        if (e.status != "ok") {
          ++summary.estimates_skipped;
          continue;
        }
        writer.write(P + "/estimates/" + rosName(e.object.empty() ? default_object : e.object),
                     poseMessage(e.T_ref_obj, ns, e.ref));
        ++summary.estimate_poses;
      }
      for (const PointEstimate& e : estimates->points) {
        const std::int64_t ns = stampOf(e.frame, points_file);
        if (e.status != "ok") {
          ++summary.estimates_skipped;
          continue;
        }
        writer.write(P + "/estimates_points/" + rosName(e.name), pointMessage(e.p_m, ns, e.ref));
        ++summary.estimate_points;
      }
    }
    writer.close();
  }
  std::error_code ec;
  fs::rename(tmp.path, bag, ec);
  if (ec) throw std::runtime_error(bag + ": cannot write the bag (" + ec.message() + ")");
  tmp.keep = true;
  summary.message =
      "wrote " + std::to_string(summary.frames) + " frames of " + dataset_dir + " to " + bag +
      " (" + std::to_string(summary.truth_poses) + " ground-truth poses, " +
      std::to_string(summary.truth_points) + " points" +
      (estimates ? ", " + std::to_string(summary.estimate_poses) + " estimated poses and " +
                       std::to_string(summary.estimate_points) + " points, " +
                       std::to_string(summary.estimates_skipped) + " not ok skipped"
                 : std::string()) +
      "; topics under " + P + ")";
  return summary;
}

}  // namespace linework::datasets
