// Private: the rosbag_storage calls of rosbag_import.cpp and rosbag_export.cpp, behind an
// interface of plain structs. rosbag_bridge.cpp is compiled as C++17
// (datasets/CMakeLists.txt): the ROS 1 message headers use std::allocator<void>::rebind,
// which C++20 removed. So nothing here may need C++20, and no ROS header may be included
// from a C++20 file.
//
// Stamps are integer nanoseconds (ros::Time sec * 1e9 + nsec), so nothing is rounded here.
// Errors: models::ParseError located at the bag file ("BAG: message"); rosbag's own text
// is quoted in it.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace linework::datasets::rosbag_bridge {

inline constexpr const char* kImageType = "sensor_msgs/Image";
inline constexpr const char* kCompressedImageType = "sensor_msgs/CompressedImage";
inline constexpr const char* kCameraInfoType = "sensor_msgs/CameraInfo";
inline constexpr const char* kPoseStampedType = "geometry_msgs/PoseStamped";
inline constexpr const char* kTransformStampedType = "geometry_msgs/TransformStamped";
inline constexpr const char* kPointStampedType = "geometry_msgs/PointStamped";

/// One topic of a bag (all its connections together).
struct Topic {
  std::string name;
  std::string type;  ///< e.g. "sensor_msgs/Image".
  std::uint64_t messages = 0;
};

/// Where an image message is: its header stamp and its bag (receive) time.
struct ImageRef {
  std::int64_t stamp_ns = 0;     ///< header.stamp.
  std::int64_t bag_time_ns = 0;  ///< The time rosbag indexes the message by.
};

/// A sensor_msgs/Image or sensor_msgs/CompressedImage.
struct Image {
  std::int64_t stamp_ns = 0;
  std::string frame_id;
  bool compressed = false;
  std::string encoding;  ///< Image: "mono8", "rgb8", ...; CompressedImage: its `format`.
  std::uint32_t width = 0, height = 0, step = 0;  ///< Image only (0 for CompressedImage).
  std::vector<std::uint8_t> data;
};

/// A sensor_msgs/CameraInfo (row-major K, R, P as in the message).
struct CameraInfo {
  std::int64_t stamp_ns = 0;
  std::string frame_id;
  std::uint32_t width = 0, height = 0;
  std::string distortion_model;
  std::vector<double> D;
  std::array<double, 9> K{};
  std::array<double, 9> R{};
  std::array<double, 12> P{};
  std::uint32_t binning_x = 0, binning_y = 0;
  std::uint32_t roi_x_offset = 0, roi_y_offset = 0, roi_width = 0, roi_height = 0;
};

/// A geometry_msgs/PoseStamped (child_frame_id "") or TransformStamped.
struct Pose {
  std::int64_t stamp_ns = 0;
  std::string frame_id;
  std::string child_frame_id;
  std::array<double, 3> t_m{};
  std::array<double, 4> q_xyzw{0, 0, 0, 1};
};

/// A geometry_msgs/PointStamped.
struct Point {
  std::int64_t stamp_ns = 0;
  std::string frame_id;
  std::array<double, 3> p_m{};
};

/// A bag opened for reading.
class Reader {
 public:
  /// Throws ParseError "BAG: not a ROS 1 bag (rosbag: <rosbag's message>)" when rosbag
  /// cannot open or index it (also for a missing file).
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Every topic, sorted by name.
  const std::vector<Topic>& topics() const;
  /// The topic, or nullptr when the bag has none of that name.
  const Topic* topic(const std::string& name) const;

  /// Header stamps and bag times of the images on `topic` (Image or CompressedImage), in
  /// bag order.
  std::vector<ImageRef> imageRefs(const std::string& topic) const;
  /// The image at `ref` (found by its bag time, then its stamp). Throws ParseError when
  /// it is no longer there.
  Image image(const std::string& topic, const ImageRef& ref) const;
  /// The first CameraInfo on `topic` in bag order; nullopt when there is none.
  std::optional<CameraInfo> firstCameraInfo(const std::string& topic) const;
  /// Every PoseStamped or TransformStamped on `topic`, in bag order.
  std::vector<Pose> poses(const std::string& topic) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A bag opened for writing (uncompressed chunks). Bag times are clamped to at least
/// 1 ns (rosbag refuses time 0); header stamps are written as given.
class Writer {
 public:
  /// Throws ParseError "BAG: cannot write the bag (rosbag: ...)".
  explicit Writer(const std::string& path);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// As sensor_msgs/Image (image.compressed false) or sensor_msgs/CompressedImage.
  void write(const std::string& topic, const Image& image);
  void write(const std::string& topic, const CameraInfo& info);
  /// As geometry_msgs/PoseStamped (transform false) or TransformStamped.
  void write(const std::string& topic, const Pose& pose, bool transform = false);
  void write(const std::string& topic, const Point& point);
  /// Writes the index and closes the file. Further writes throw.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::datasets::rosbag_bridge
