// Compiled as C++17 (see rosbag_bridge.hpp).
#include "rosbag_bridge.hpp"

#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <map>

#include <linework/models/errors.hpp>

namespace linework::datasets::rosbag_bridge {

namespace {

using models::ParseError;

std::int64_t toNs(const ros::Time& t) { return static_cast<std::int64_t>(t.toNSec()); }

ros::Time fromNs(std::int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(ns));
  return t;
}

// Runs f, turning rosbag's exceptions into ParseError at the bag ("what (rosbag: ...)").
template <class F>
auto guarded(const std::string& path, const std::string& what, F f) -> decltype(f()) {
  try {
    return f();
  } catch (const rosbag::BagException& e) {
    throw ParseError({path, 0, 0}, what + " (rosbag: " + e.what() + ")");
  } catch (const ros::Exception& e) {
    throw ParseError({path, 0, 0}, what + " (rosbag: " + e.what() + ")");
  }
}

template <class Array, class Source>
void copyArray(Array& to, const Source& from) {
  std::copy(from.begin(), from.end(), to.begin());
}

}  // namespace

// ---------------------------------------------------------------------------
// Reader

struct Reader::Impl {
  std::string path;
  rosbag::Bag bag;
  std::vector<Topic> topics;
};

Reader::Reader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  guarded(path, "not a ROS 1 bag", [&] {
    impl_->bag.open(path, rosbag::bagmode::Read);
    rosbag::View all(impl_->bag);
    std::map<std::string, Topic> by_name;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      Topic& t = by_name[c->topic];
      t.name = c->topic;
      t.type = c->datatype;
    }
    for (auto& [name, topic] : by_name) {
      topic.messages = rosbag::View(impl_->bag, rosbag::TopicQuery(name)).size();
      impl_->topics.push_back(topic);
    }
  });
}

Reader::~Reader() = default;

const std::vector<Topic>& Reader::topics() const { return impl_->topics; }

const Topic* Reader::topic(const std::string& name) const {
  for (const Topic& t : impl_->topics) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

std::vector<ImageRef> Reader::imageRefs(const std::string& topic) const {
  return guarded(impl_->path, "cannot read topic '" + topic + "'", [&] {
    std::vector<ImageRef> out;
    for (const rosbag::MessageInstance& m : rosbag::View(impl_->bag, rosbag::TopicQuery(topic))) {
      ImageRef r;
      r.bag_time_ns = toNs(m.getTime());
      if (const auto im = m.instantiate<sensor_msgs::Image>()) {
        r.stamp_ns = toNs(im->header.stamp);
      } else if (const auto c = m.instantiate<sensor_msgs::CompressedImage>()) {
        r.stamp_ns = toNs(c->header.stamp);
      } else {
        continue;
      }
      out.push_back(r);
    }
    return out;
  });
}

Image Reader::image(const std::string& topic, const ImageRef& ref) const {
  return guarded(impl_->path, "cannot read topic '" + topic + "'", [&] {
    const ros::Time t = fromNs(ref.bag_time_ns);
    for (const rosbag::MessageInstance& m :
         rosbag::View(impl_->bag, rosbag::TopicQuery(topic), t, t)) {
      Image out;
      if (const auto im = m.instantiate<sensor_msgs::Image>()) {
        out.stamp_ns = toNs(im->header.stamp);
        out.frame_id = im->header.frame_id;
        out.encoding = im->encoding;
        out.width = im->width;
        out.height = im->height;
        out.step = im->step;
        out.data = im->data;
      } else if (const auto c = m.instantiate<sensor_msgs::CompressedImage>()) {
        out.stamp_ns = toNs(c->header.stamp);
        out.frame_id = c->header.frame_id;
        out.compressed = true;
        out.encoding = c->format;
        out.data = c->data;
      } else {
        continue;
      }
      if (out.stamp_ns == ref.stamp_ns) return out;
    }
    throw ParseError({impl_->path, 0, 0}, "topic '" + topic + "': the image at stamp " +
                                              std::to_string(ref.stamp_ns) +
                                              " ns is no longer in the bag");
  });
}

std::optional<CameraInfo> Reader::firstCameraInfo(const std::string& topic) const {
  return guarded(impl_->path, "cannot read topic '" + topic + "'", [&] {
    std::optional<CameraInfo> out;
    for (const rosbag::MessageInstance& m : rosbag::View(impl_->bag, rosbag::TopicQuery(topic))) {
      const auto ci = m.instantiate<sensor_msgs::CameraInfo>();
      if (!ci) continue;
      CameraInfo c;
      c.stamp_ns = toNs(ci->header.stamp);
      c.frame_id = ci->header.frame_id;
      c.width = ci->width;
      c.height = ci->height;
      c.distortion_model = ci->distortion_model;
      c.D = ci->D;
      copyArray(c.K, ci->K);
      copyArray(c.R, ci->R);
      copyArray(c.P, ci->P);
      c.binning_x = ci->binning_x;
      c.binning_y = ci->binning_y;
      c.roi_x_offset = ci->roi.x_offset;
      c.roi_y_offset = ci->roi.y_offset;
      c.roi_width = ci->roi.width;
      c.roi_height = ci->roi.height;
      out = c;
      break;
    }
    return out;
  });
}

std::vector<Pose> Reader::poses(const std::string& topic) const {
  return guarded(impl_->path, "cannot read topic '" + topic + "'", [&] {
    std::vector<Pose> out;
    for (const rosbag::MessageInstance& m : rosbag::View(impl_->bag, rosbag::TopicQuery(topic))) {
      Pose p;
      if (const auto ps = m.instantiate<geometry_msgs::PoseStamped>()) {
        p.stamp_ns = toNs(ps->header.stamp);
        p.frame_id = ps->header.frame_id;
        const auto& a = ps->pose.position;
        const auto& q = ps->pose.orientation;
        p.t_m = {a.x, a.y, a.z};
        p.q_xyzw = {q.x, q.y, q.z, q.w};
      } else if (const auto ts = m.instantiate<geometry_msgs::TransformStamped>()) {
        p.stamp_ns = toNs(ts->header.stamp);
        p.frame_id = ts->header.frame_id;
        p.child_frame_id = ts->child_frame_id;
        const auto& a = ts->transform.translation;
        const auto& q = ts->transform.rotation;
        p.t_m = {a.x, a.y, a.z};
        p.q_xyzw = {q.x, q.y, q.z, q.w};
      } else {
        continue;
      }
      out.push_back(p);
    }
    return out;
  });
}

// ---------------------------------------------------------------------------
// Writer

struct Writer::Impl {
  std::string path;
  rosbag::Bag bag;
  bool closed = false;

  ros::Time bagTime(std::int64_t stamp_ns) const {
    return fromNs(std::max<std::int64_t>(stamp_ns, 1));
  }
  template <class Message>
  void write(const std::string& topic, std::int64_t stamp_ns, const Message& m) {
    if (closed) throw std::logic_error("rosbag_bridge::Writer: write after close()");
    guarded(path, "cannot write topic '" + topic + "'",
            [&] { bag.write(topic, bagTime(stamp_ns), m); });
  }
};

Writer::Writer(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  guarded(path, "cannot write the bag", [&] { impl_->bag.open(path, rosbag::bagmode::Write); });
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
  }
}

void Writer::write(const std::string& topic, const Image& image) {
  if (image.compressed) {
    sensor_msgs::CompressedImage m;
    m.header.stamp = fromNs(image.stamp_ns);
    m.header.frame_id = image.frame_id;
    m.format = image.encoding;
    m.data = image.data;
    impl_->write(topic, image.stamp_ns, m);
    return;
  }
  sensor_msgs::Image m;
  m.header.stamp = fromNs(image.stamp_ns);
  m.header.frame_id = image.frame_id;
  m.encoding = image.encoding;
  m.width = image.width;
  m.height = image.height;
  m.step = image.step;
  m.is_bigendian = 0;
  m.data = image.data;
  impl_->write(topic, image.stamp_ns, m);
}

void Writer::write(const std::string& topic, const CameraInfo& info) {
  sensor_msgs::CameraInfo m;
  m.header.stamp = fromNs(info.stamp_ns);
  m.header.frame_id = info.frame_id;
  m.width = info.width;
  m.height = info.height;
  m.distortion_model = info.distortion_model;
  m.D = info.D;
  copyArray(m.K, info.K);
  copyArray(m.R, info.R);
  copyArray(m.P, info.P);
  m.binning_x = info.binning_x;
  m.binning_y = info.binning_y;
  m.roi.x_offset = info.roi_x_offset;
  m.roi.y_offset = info.roi_y_offset;
  m.roi.width = info.roi_width;
  m.roi.height = info.roi_height;
  impl_->write(topic, info.stamp_ns, m);
}

void Writer::write(const std::string& topic, const Pose& pose, bool transform) {
  if (transform) {
    geometry_msgs::TransformStamped m;
    m.header.stamp = fromNs(pose.stamp_ns);
    m.header.frame_id = pose.frame_id;
    m.child_frame_id = pose.child_frame_id;
    m.transform.translation.x = pose.t_m[0];
    m.transform.translation.y = pose.t_m[1];
    m.transform.translation.z = pose.t_m[2];
    m.transform.rotation.x = pose.q_xyzw[0];
    m.transform.rotation.y = pose.q_xyzw[1];
    m.transform.rotation.z = pose.q_xyzw[2];
    m.transform.rotation.w = pose.q_xyzw[3];
    impl_->write(topic, pose.stamp_ns, m);
    return;
  }
  geometry_msgs::PoseStamped m;
  m.header.stamp = fromNs(pose.stamp_ns);
  m.header.frame_id = pose.frame_id;
  m.pose.position.x = pose.t_m[0];
  m.pose.position.y = pose.t_m[1];
  m.pose.position.z = pose.t_m[2];
  m.pose.orientation.x = pose.q_xyzw[0];
  m.pose.orientation.y = pose.q_xyzw[1];
  m.pose.orientation.z = pose.q_xyzw[2];
  m.pose.orientation.w = pose.q_xyzw[3];
  impl_->write(topic, pose.stamp_ns, m);
}

void Writer::write(const std::string& topic, const Point& point) {
  geometry_msgs::PointStamped m;
  m.header.stamp = fromNs(point.stamp_ns);
  m.header.frame_id = point.frame_id;
  m.point.x = point.p_m[0];
  m.point.y = point.p_m[1];
  m.point.z = point.p_m[2];
  impl_->write(topic, point.stamp_ns, m);
}

void Writer::close() {
  if (impl_->closed) return;
  impl_->closed = true;
  guarded(impl_->path, "cannot write the bag", [&] { impl_->bag.close(); });
}

}  // namespace linework::datasets::rosbag_bridge
