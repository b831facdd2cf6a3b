// Compiled as C++17 (see rosbag_test_bags.hpp).
#include "rosbag_test_bags.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include <algorithm>

namespace linework::testing {

namespace {

ros::Time fromNs(std::int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(ns));
  return t;
}

}  // namespace

struct TestBag::Impl {
  rosbag::Bag bag;
};

TestBag::TestBag(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->bag.open(path, rosbag::bagmode::Write);
}

TestBag::~TestBag() { close(); }

void TestBag::close() {
  if (impl_->bag.isOpen()) impl_->bag.close();
}

void TestBag::image(const std::string& topic, std::int64_t stamp_ns, const std::string& encoding,
                    int width, int height, int step, const std::vector<std::uint8_t>& data,
                    std::int64_t bag_delay_ns) {
  sensor_msgs::Image m;
  m.header.stamp = fromNs(stamp_ns);
  m.header.frame_id = "camera";
  m.encoding = encoding;
  m.width = static_cast<std::uint32_t>(width);
  m.height = static_cast<std::uint32_t>(height);
  m.step = static_cast<std::uint32_t>(step);
  m.data = data;
  impl_->bag.write(topic, fromNs(stamp_ns + bag_delay_ns), m);
}

void TestBag::compressed(const std::string& topic, std::int64_t stamp_ns, const std::string& format,
                         const std::vector<std::uint8_t>& data) {
  sensor_msgs::CompressedImage m;
  m.header.stamp = fromNs(stamp_ns);
  m.format = format;
  m.data = data;
  impl_->bag.write(topic, fromNs(stamp_ns), m);
}

void TestBag::cameraInfo(const std::string& topic, std::int64_t stamp_ns, int width, int height,
                         const std::string& distortion_model, const std::vector<double>& D,
                         const std::array<double, 9>& K, const std::array<double, 9>& R,
                         const std::array<double, 12>& P) {
  sensor_msgs::CameraInfo m;
  m.header.stamp = fromNs(stamp_ns);
  m.width = static_cast<std::uint32_t>(width);
  m.height = static_cast<std::uint32_t>(height);
  m.distortion_model = distortion_model;
  m.D = D;
  std::copy(K.begin(), K.end(), m.K.begin());
  std::copy(R.begin(), R.end(), m.R.begin());
  std::copy(P.begin(), P.end(), m.P.begin());
  impl_->bag.write(topic, fromNs(stamp_ns), m);
}

void TestBag::pose(const std::string& topic, std::int64_t stamp_ns, const std::array<double, 3>& t,
                   const std::array<double, 4>& q, bool transform) {
  if (transform) {
    geometry_msgs::TransformStamped m;
    m.header.stamp = fromNs(stamp_ns);
    m.header.frame_id = "world";
    m.child_frame_id = "camera";
    m.transform.translation.x = t[0];
    m.transform.translation.y = t[1];
    m.transform.translation.z = t[2];
    m.transform.rotation.x = q[0];
    m.transform.rotation.y = q[1];
    m.transform.rotation.z = q[2];
    m.transform.rotation.w = q[3];
    impl_->bag.write(topic, fromNs(stamp_ns), m);
    return;
  }
  geometry_msgs::PoseStamped m;
  m.header.stamp = fromNs(stamp_ns);
  m.header.frame_id = "world";
  m.pose.position.x = t[0];
  m.pose.position.y = t[1];
  m.pose.position.z = t[2];
  m.pose.orientation.x = q[0];
  m.pose.orientation.y = q[1];
  m.pose.orientation.z = q[2];
  m.pose.orientation.w = q[3];
  impl_->bag.write(topic, fromNs(stamp_ns), m);
}

void TestBag::imu(const std::string& topic, std::int64_t stamp_ns) {
  sensor_msgs::Imu m;
  m.header.stamp = fromNs(stamp_ns);
  m.orientation.w = 1;
  impl_->bag.write(topic, fromNs(stamp_ns), m);
}

}  // namespace linework::testing
