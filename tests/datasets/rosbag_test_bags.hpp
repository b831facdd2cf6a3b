// Bags for tests/datasets/rosbag_test.cpp, written with rosbag_storage directly (not
// through Linework's bridge), so the importer is tested against the library's own output.
// rosbag_test_bags.cpp is compiled as C++17 (the ROS 1 message headers are not C++20), so
// this header holds plain types only.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace linework::testing {

class TestBag {
 public:
  explicit TestBag(const std::string& path);
  ~TestBag();
  TestBag(const TestBag&) = delete;
  TestBag& operator=(const TestBag&) = delete;

  /// sensor_msgs/Image; bag time = stamp + bag_delay_ns.
  void image(const std::string& topic, std::int64_t stamp_ns, const std::string& encoding,
             int width, int height, int step, const std::vector<std::uint8_t>& data,
             std::int64_t bag_delay_ns = 0);
  /// sensor_msgs/CompressedImage with `format` ("png") and the encoded bytes.
  void compressed(const std::string& topic, std::int64_t stamp_ns, const std::string& format,
                  const std::vector<std::uint8_t>& data);
  /// sensor_msgs/CameraInfo (row-major K, R, P).
  void cameraInfo(const std::string& topic, std::int64_t stamp_ns, int width, int height,
                  const std::string& distortion_model, const std::vector<double>& D,
                  const std::array<double, 9>& K, const std::array<double, 9>& R,
                  const std::array<double, 12>& P);
  /// geometry_msgs/PoseStamped (transform false) or TransformStamped; q is x, y, z, w.
  void pose(const std::string& topic, std::int64_t stamp_ns, const std::array<double, 3>& t,
            const std::array<double, 4>& q, bool transform = false);
  /// sensor_msgs/Imu (a topic that is neither image nor pose).
  void imu(const std::string& topic, std::int64_t stamp_ns);
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::testing
