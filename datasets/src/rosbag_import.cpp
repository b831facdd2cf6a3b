// ROS 1 bag into a Linework dataset (rosbag.hpp). The bag is read through
// rosbag_bridge (C++17, the only file that sees ROS headers).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/calibration/camera_export.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/rosbag.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

#include "csv.hpp"
#include "import_util.hpp"
#include "rosbag_bridge.hpp"

namespace linework::datasets {

namespace {

namespace fs = std::filesystem;
namespace rb = rosbag_bridge;
using models::ParseError;

std::string stampText(std::int64_t ns) {
  return csv::format(static_cast<double>(ns) * 1e-9) + " s";
}

// "/a (sensor_msgs/Image, 3 messages), /b (...)" or "none".
std::string topicList(const rb::Reader& bag) {
  std::string out;
  for (const rb::Topic& t : bag.topics()) {
    out += (out.empty() ? "" : ", ") + t.name + " (" + t.type + ", " + std::to_string(t.messages) +
           (t.messages == 1 ? " message)" : " messages)");
  }
  return out.empty() ? "none" : out;
}

bool isImageType(const std::string& type) {
  return type == rb::kImageType || type == rb::kCompressedImageType;
}

// The topic named by `option`, of one of `types` (or a ParseError naming the bag's topics).
void requireTopic(const rb::Reader& bag, const std::string& path, const std::string& option,
                  const std::string& name, const std::vector<std::string>& types) {
  const rb::Topic* t = bag.topic(name);
  if (!t) {
    throw ParseError({path, 0, 0},
                     option + " '" + name + "' is not in the bag; its topics: " + topicList(bag));
  }
  if (std::find(types.begin(), types.end(), t->type) == types.end()) {
    std::string expected;
    for (std::size_t i = 0; i < types.size(); ++i) {
      expected += (i == 0 ? "" : i + 1 == types.size() ? " or " : ", ") + types[i];
    }
    throw ParseError({path, 0, 0},
                     option + " '" + name + "' is a " + t->type + " topic, expected " + expected);
  }
}

// Sorted by stamp; images with a stamp already seen are dropped and counted.
std::vector<rb::ImageRef> sortedUnique(std::vector<rb::ImageRef> refs, std::int64_t& dropped) {
  std::stable_sort(refs.begin(), refs.end(), [](const rb::ImageRef& a, const rb::ImageRef& b) {
    return a.stamp_ns < b.stamp_ns;
  });
  const auto end = std::unique(refs.begin(), refs.end(), [](const auto& a, const auto& b) {
    return a.stamp_ns == b.stamp_ns;
  });
  dropped += std::distance(end, refs.end());
  refs.erase(end, refs.end());
  return refs;
}

struct StereoRef {
  rb::ImageRef left, right;
};

// Pairs by stamp (see rosbag.hpp): both sorted, walked together, nearest partner only.
std::vector<StereoRef> pairByStamp(const std::vector<rb::ImageRef>& left,
                                   const std::vector<rb::ImageRef>& right, std::int64_t max_skew_ns,
                                   std::int64_t& unpaired_left, std::int64_t& unpaired_right) {
  std::vector<StereoRef> pairs;
  std::size_t i = 0, j = 0;
  auto skew = [&](std::size_t a, std::size_t b) {
    return std::llabs(left[a].stamp_ns - right[b].stamp_ns);
  };
  while (i < left.size() && j < right.size()) {
    const std::int64_t d = left[i].stamp_ns - right[j].stamp_ns;
    if (std::llabs(d) <= max_skew_ns) {
      if (j + 1 < right.size() && skew(i, j + 1) < std::llabs(d)) {
        ++unpaired_right;
        ++j;
      } else if (i + 1 < left.size() && skew(i + 1, j) < std::llabs(d)) {
        ++unpaired_left;
        ++i;
      } else {
        pairs.push_back({left[i++], right[j++]});
      }
    } else if (d < 0) {
      ++unpaired_left;
      ++i;
    } else {
      ++unpaired_right;
      ++j;
    }
  }
  unpaired_left += static_cast<std::int64_t>(left.size() - i);
  unpaired_right += static_cast<std::int64_t>(right.size() - j);
  return pairs;
}

// An image message as an 8-bit gray or RGB models::Image. `at` names topic and frame.
models::Image decodeImage(const rb::Image& m, const std::string& path, const std::string& at,
                          bool gray) {
  cv::Mat rgb;
  if (m.compressed) {
    const cv::Mat buffer(1, static_cast<int>(m.data.size()), CV_8UC1,
                         const_cast<std::uint8_t*>(m.data.data()));
    const cv::Mat decoded = m.data.empty() ? cv::Mat() : cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
    if (decoded.empty()) {
      throw ParseError({path, 0, 0},
                       at + "cannot decode the compressed image (format '" + m.encoding + "')");
    }
    if (decoded.depth() != CV_8U) {
      throw ParseError({path, 0, 0}, at + "the compressed image (format '" + m.encoding +
                                         "') is not 8-bit (only 8-bit gray or colour images)");
    }
    if (decoded.channels() == 1) {
      rgb = decoded;
    } else if (decoded.channels() == 3) {
      cv::cvtColor(decoded, rgb, cv::COLOR_BGR2RGB);
    } else {
      cv::cvtColor(decoded, rgb, cv::COLOR_BGRA2RGB);
    }
  } else {
    const std::string& e = m.encoding;
    const int channels = (e == "mono8" || e == "8UC1")    ? 1
                         : (e == "rgb8" || e == "bgr8")   ? 3
                         : (e == "rgba8" || e == "bgra8") ? 4
                                                          : 0;
    if (channels == 0) {
      throw ParseError({path, 0, 0}, at + "encoding '" + e +
                                         "' is not supported (mono8, rgb8, bgr8, rgba8, bgra8, "
                                         "8UC1)");
    }
    const std::size_t row = static_cast<std::size_t>(m.width) * channels;
    if (m.width == 0 || m.height == 0 || m.step < row ||
        m.data.size() < static_cast<std::size_t>(m.step) * m.height) {
      throw ParseError({path, 0, 0},
                       at + "image " + std::to_string(m.width) + "x" + std::to_string(m.height) +
                           " " + e + " with step " + std::to_string(m.step) + " needs " +
                           std::to_string(static_cast<std::size_t>(m.step) * m.height) +
                           " bytes, the message has " + std::to_string(m.data.size()));
    }
    const cv::Mat view(static_cast<int>(m.height), static_cast<int>(m.width), CV_8UC(channels),
                       const_cast<std::uint8_t*>(m.data.data()), m.step);
    if (e == "bgr8") {
      cv::cvtColor(view, rgb, cv::COLOR_BGR2RGB);
    } else if (e == "rgba8") {
      cv::cvtColor(view, rgb, cv::COLOR_RGBA2RGB);
    } else if (e == "bgra8") {
      cv::cvtColor(view, rgb, cv::COLOR_BGRA2RGB);
    } else {
      rgb = view.clone();
    }
  }
  if (gray && rgb.channels() == 3) cv::cvtColor(rgb, rgb, cv::COLOR_RGB2GRAY);
  return import_util::toImage(rgb);
}

// K, D, R, P of a CameraInfo, checked against the images (`width` x `height`).
calibration::RosCameraInfo cameraFromInfo(const rb::CameraInfo& c, const std::string& path,
                                          const std::string& topic, int width, int height) {
  const std::string at = "topic '" + topic + "': ";
  auto fail = [&](const std::string& message) { throw ParseError({path, 0, 0}, at + message); };
  if (static_cast<int>(c.width) != width || static_cast<int>(c.height) != height) {
    fail("camera info is for " + std::to_string(c.width) + "x" + std::to_string(c.height) +
         ", the images are " + std::to_string(width) + "x" + std::to_string(height));
  }
  const bool full_roi =
      (c.roi_x_offset == 0 && c.roi_y_offset == 0) &&
      ((c.roi_width == 0 && c.roi_height == 0) ||
       (static_cast<int>(c.roi_width) == width && static_cast<int>(c.roi_height) == height));
  if (c.binning_x > 1 || c.binning_y > 1 || !full_roi) {
    fail("camera info with binning or a region of interest is not supported (binning " +
         std::to_string(c.binning_x) + "x" + std::to_string(c.binning_y) + ", roi " +
         std::to_string(c.roi_width) + "x" + std::to_string(c.roi_height) + " at " +
         std::to_string(c.roi_x_offset) + "," + std::to_string(c.roi_y_offset) + ")");
  }
  const auto& K = c.K;
  if (K[1] != 0 || K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1) {
    fail("K must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  }
  models::Distortion d;
  const bool all_zero = std::all_of(c.D.begin(), c.D.end(), [](double v) { return v == 0; });
  if (!all_zero) {
    const bool plumb_bob =
        c.distortion_model == "plumb_bob" && (c.D.size() == 4 || c.D.size() == 5);
    const bool rational = c.distortion_model == "rational_polynomial" && c.D.size() == 8 &&
                          c.D[5] == 0 && c.D[6] == 0 && c.D[7] == 0;
    if (!plumb_bob && !rational) {
      fail("distortion model '" + c.distortion_model + "' with " + std::to_string(c.D.size()) +
           " coefficients is not supported (plumb_bob: k1 k2 p1 p2 k3)");
    }
    d = {c.D[0], c.D[1], c.D[2], c.D[3], c.D.size() >= 5 ? c.D[4] : 0.0};
  }
  std::optional<models::PinholeCamera> camera;
  try {
    camera.emplace(width, height, K[0], K[4], K[2], K[5], d);
  } catch (const std::invalid_argument& e) {
    fail(std::string("camera: ") + e.what());
  }
  calibration::RosCameraInfo info(*camera);
  info.camera_name = c.frame_id;
  for (int i = 0; i < 9; ++i) info.rectification(i / 3, i % 3) = c.R[static_cast<std::size_t>(i)];
  if (!models::isRotation(info.rectification, 1e-6)) fail("R is not a rotation (within 1e-6)");
  info.rectification = models::nearestRotation(info.rectification);
  for (int i = 0; i < 12; ++i) info.projection(i / 4, i % 4) = c.P[static_cast<std::size_t>(i)];
  const auto& P = info.projection;
  if (!(P(0, 0) > 0) || !(P(1, 1) > 0) || P(2, 3) != 0) {
    fail("P must be [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0] with fx', fy' > 0");
  }
  return info;
}

// Stamped ground-truth poses, interpolated at image stamps.
class TruthTrack {
 public:
  TruthTrack(const std::vector<rb::Pose>& poses, const std::string& path,
             const std::string& topic) {
    for (const rb::Pose& p : poses) {
      const Eigen::Quaterniond q(p.q_xyzw[3], p.q_xyzw[0], p.q_xyzw[1], p.q_xyzw[2]);
      const std::string at = "topic '" + topic + "', pose at " + stampText(p.stamp_ns) + ": ";
      const bool finite = std::isfinite(p.t_m[0]) && std::isfinite(p.t_m[1]) &&
                          std::isfinite(p.t_m[2]) && std::isfinite(q.norm());
      if (!finite || std::abs(q.norm() - 1.0) > 1e-3) {
        throw ParseError({path, 0, 0}, at + "quaternion norm " + csv::format(q.norm()) +
                                           " is not 1 (within 1e-3), or a value is not finite");
      }
      samples_.emplace_back(p.stamp_ns,
                            models::fromQuaternion({p.t_m[0], p.t_m[1], p.t_m[2]}, q.normalized()));
    }
    std::stable_sort(samples_.begin(), samples_.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t i = 1; i < samples_.size(); ++i) {
      if (samples_[i].first == samples_[i - 1].first) {
        throw ParseError({path, 0, 0}, "topic '" + topic + "': two poses at stamp " +
                                           stampText(samples_[i].first));
      }
    }
  }

  /// Linear / slerp at `ns` within the span; nullopt outside.
  std::optional<Eigen::Isometry3d> at(std::int64_t ns) const {
    if (samples_.empty() || ns < samples_.front().first || ns > samples_.back().first) {
      return std::nullopt;
    }
    const auto b = std::lower_bound(samples_.begin(), samples_.end(), ns,
                                    [](const auto& s, std::int64_t t) { return s.first < t; });
    if (b->first == ns) return b->second;
    const auto a = b - 1;
    const double s = static_cast<double>(ns - a->first) / static_cast<double>(b->first - a->first);
    return models::interpolate(a->second, b->second, s);
  }

 private:
  std::vector<std::pair<std::int64_t, Eigen::Isometry3d>> samples_;
};

}  // namespace

RosbagImportSummary importRosbag(const std::string& bag_path, const std::string& out_dir,
                                 const RosbagImportOptions& o) {
  if (o.left_topic.empty() || o.right_topic.empty()) {
    throw std::invalid_argument("--left-topic and --right-topic are required");
  }
  if (o.left_info_topic.empty() != o.right_info_topic.empty()) {
    throw std::invalid_argument("--camera-info-topics needs two topics, LEFT,RIGHT (got '" +
                                o.left_info_topic + "," + o.right_info_topic + "')");
  }
  if (!(o.max_skew_s >= 0) || !std::isfinite(o.max_skew_s)) {
    throw std::invalid_argument("--max-skew must be >= 0 s");
  }
  for (std::size_t i = 0; i < o.ground_truth.size(); ++i) {
    const RosbagTruthTopic& g = o.ground_truth[i];
    if (g.name.empty() || g.name.find(',') != std::string::npos) {
      throw std::invalid_argument("--gt-frame must be a name without commas, got '" + g.name + "'");
    }
    if (g.topic.empty()) {
      throw std::invalid_argument("--gt-topic of ground-truth name '" + g.name + "' is empty");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (o.ground_truth[j].name == g.name) {
        throw std::invalid_argument("ground-truth name '" + g.name +
                                    "' is given twice (--gt-frame): one name per --gt-topic");
      }
    }
  }
  const rb::Reader bag(bag_path);
  const bool has_images = std::any_of(bag.topics().begin(), bag.topics().end(),
                                      [](const rb::Topic& t) { return isImageType(t.type); });
  if (!has_images) {
    throw ParseError({bag_path, 0, 0},
                     "the bag has no images (no sensor_msgs/Image or sensor_msgs/CompressedImage "
                     "topic); its topics: " +
                         topicList(bag));
  }
  const std::vector<std::string> image_types{rb::kImageType, rb::kCompressedImageType};
  requireTopic(bag, bag_path, "--left-topic", o.left_topic, image_types);
  requireTopic(bag, bag_path, "--right-topic", o.right_topic, image_types);
  const bool with_info = !o.left_info_topic.empty();
  if (with_info) {
    requireTopic(bag, bag_path, "--camera-info-topics", o.left_info_topic, {rb::kCameraInfoType});
    requireTopic(bag, bag_path, "--camera-info-topics", o.right_info_topic, {rb::kCameraInfoType});
  }
  for (const RosbagTruthTopic& g : o.ground_truth) {
    requireTopic(bag, bag_path, "--gt-topic", g.topic,
                 {rb::kPoseStampedType, rb::kTransformStampedType});
  }

  RosbagImportSummary summary;
  std::int64_t dropped_left = 0, dropped_right = 0;
  const auto left_refs = sortedUnique(bag.imageRefs(o.left_topic), dropped_left);
  const auto right_refs = sortedUnique(bag.imageRefs(o.right_topic), dropped_right);
  const std::int64_t max_skew_ns = std::llround(o.max_skew_s * 1e9);
  const std::vector<StereoRef> pairs = pairByStamp(left_refs, right_refs, max_skew_ns,
                                                   summary.unpaired_left, summary.unpaired_right);
  summary.unpaired_left += dropped_left;
  summary.unpaired_right += dropped_right;
  summary.skipped = summary.unpaired_left + summary.unpaired_right;
  if (pairs.empty()) {
    throw ParseError({bag_path, 0, 0},
                     "no left/right pairs within --max-skew " + csv::format(o.max_skew_s) + " s (" +
                         std::to_string(left_refs.size()) + " images on " + o.left_topic + ", " +
                         std::to_string(right_refs.size()) + " on " + o.right_topic + ")");
  }

  auto loadPair = [&](std::size_t k) {
    models::StereoFrame f;
    const std::string when =
        "frame " + std::to_string(k) + " (stamp " + stampText(pairs[k].left.stamp_ns) + "): ";
    f.left = decodeImage(bag.image(o.left_topic, pairs[k].left), bag_path,
                         "topic '" + o.left_topic + "', " + when, o.gray);
    f.right = decodeImage(bag.image(o.right_topic, pairs[k].right), bag_path,
                          "topic '" + o.right_topic + "', " + when, o.gray);
    return f;
  };
  const models::StereoFrame first = loadPair(0);
  import_util::checkSameSize(first.right, first.left, bag_path,
                             "topic '" + o.right_topic + "', frame 0: ", "the left image");

  import_util::TempFile calib_file("linework_rosbag_calib");
  if (with_info) {
    const auto left_info = bag.firstCameraInfo(o.left_info_topic);
    const auto right_info = bag.firstCameraInfo(o.right_info_topic);
    for (const auto& [msg, topic] :
         {std::pair{&left_info, &o.left_info_topic}, std::pair{&right_info, &o.right_info_topic}}) {
      if (!*msg) {
        throw ParseError({bag_path, 0, 0},
                         "topic '" + *topic + "': no readable sensor_msgs/CameraInfo message");
      }
    }
    const calibration::RosCameraInfo left = cameraFromInfo(*left_info, bag_path, o.left_info_topic,
                                                           first.left.width, first.left.height);
    const calibration::RosCameraInfo right = cameraFromInfo(
        *right_info, bag_path, o.right_info_topic, first.left.width, first.left.height);
    calibration::WriteOptions write_options;
    write_options.comment =
        "Imported from the ROS bag " + bag_path + ": the first sensor_msgs/CameraInfo of " +
        o.left_info_topic + " (left) and " + o.right_info_topic +
        " (right).\n"
        "M, D: their K and D (plumb_bob = OpenCV k1 k2 p1 p2 k3).\n"
        "R, T: from their rectification R_i and projection P_i (ROS/OpenCV stereo convention,\n"
        "right P(0,3) = Tx = -fx' B): t_i = (P_i(0,3)/P_i(0,0), P_i(1,3)/P_i(1,1), 0),\n"
        "T_left_right = R_l^T [I | t_l - t_r] R_r. Exact only for the CameraInfo of a rectified\n"
        "stereo pair, to the digits of P. R1 R2 P1 P2 Q below are recomputed from M D R T.";
    try {
      calibration::writeStereoCalibration(
          calib_file.path.string(), calibration::rosStereoCalibration(left, right), write_options);
    } catch (const std::invalid_argument& e) {
      throw ParseError({bag_path, 0, 0}, "camera info '" + o.left_info_topic + "', '" +
                                             o.right_info_topic + "': " + e.what());
    }
  }
  std::vector<TruthTrack> truths;
  for (const RosbagTruthTopic& g : o.ground_truth)
    truths.emplace_back(bag.poses(g.topic), bag_path, g.topic);

  std::string truth_text;
  for (const RosbagTruthTopic& g : o.ground_truth) {
    truth_text += (truth_text.empty() ? ", ground truth " : ", ") + g.topic + " as " + g.name;
  }
  DatasetInfo info;
  info.name = o.name.empty() ? import_util::folderName(out_dir) : o.name;
  info.description =
      "Imported ROS bag " + bag_path + ": " + o.left_topic + " + " + o.right_topic + truth_text;
  info.created_by = o.created_by;
  info.has_right = true;
  DatasetWriter writer(out_dir, info, with_info ? calib_file.path.string() : std::string(),
                       {.overwrite = o.overwrite});
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const models::StereoFrame f = k == 0 ? first : loadPair(k);
    const std::string at =
        "frame " + std::to_string(k) + " (stamp " + stampText(pairs[k].left.stamp_ns) + "): ";
    import_util::checkSameSize(f.left, first.left, bag_path, "topic '" + o.left_topic + "', " + at);
    import_util::checkSameSize(f.right, first.left, bag_path,
                               "topic '" + o.right_topic + "', " + at);
    const std::int64_t ns = pairs[k].left.stamp_ns;
    writer.addFrame(static_cast<double>(ns) * 1e-9, f);
    bool every_truth = true;
    for (std::size_t g = 0; g < truths.size(); ++g) {
      if (const auto T_world_x = truths[g].at(ns)) {
        writer.addGroundTruthPose(static_cast<std::int64_t>(k), o.ground_truth[g].name, *T_world_x);
        ++summary.truth_poses;
      } else {
        every_truth = false;
      }
    }
    if (truths.empty()) continue;
    ++(every_truth ? summary.truth_frames : summary.truth_outside);
  }
  writer.close();
  summary.frames = writer.frameCount();
  summary.message =
      "imported " + std::to_string(summary.frames) + " stereo frames from " + bag_path + " (" +
      std::to_string(summary.unpaired_left) + " left and " +
      std::to_string(summary.unpaired_right) + " right images unpaired within " +
      csv::format(o.max_skew_s) + " s" +
      (with_info ? std::string(", calibration from camera info") : std::string()) +
      (truths.empty() ? std::string()
                      : ", " + std::to_string(summary.truth_poses) + " ground-truth poses of " +
                            std::to_string(truths.size()) + " topics, " +
                            std::to_string(summary.truth_frames) + " frames with all, " +
                            std::to_string(summary.truth_outside) + " outside a span") +
      ") to " + out_dir;
  return summary;
}

}  // namespace linework::datasets
