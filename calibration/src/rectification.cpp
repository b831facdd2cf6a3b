#include <cmath>
#include <cstdio>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include <linework/calibration/rectification.hpp>
#include <linework/models/pose.hpp>

#include "cv_convert.hpp"

namespace linework::calibration {

namespace {

using detail::distortionToCv;
using detail::toCv;
using detail::toEigen;

std::string text(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

/// P = [f 0 cx tx; 0 f cy ty; 0 0 1 0] as cv::stereoRectify makes it.
void checkProjection(const Eigen::Matrix<double, 3, 4>& P, const char* name) {
  const bool ok = P.allFinite() && P(0, 0) > 0 && P(1, 1) > 0 && P(0, 1) == 0 && P(1, 0) == 0 &&
                  P(2, 0) == 0 && P(2, 1) == 0 && P(2, 2) == 1 && P(2, 3) == 0;
  if (!ok) {
    throw std::invalid_argument(std::string("StereoRectifier: ") + name +
                                " must have the form [f 0 cx tx; 0 f cy ty; 0 0 1 0] with f > 0");
  }
}

}  // namespace

std::string RectifiedPairCheck::report() const {
  return "epipolar error after rectification: " + text(epipolar_rms_px) + " px rms, " +
         text(max_px) + " px max over " + std::to_string(points) + " points" +
         (rejected > 0 ? " (" + std::to_string(rejected) + " pairs not undistortable)" : "");
}

struct StereoRectifier::Impl {
  Impl(const models::StereoRig& r, const StereoRectification& rect)
      : rig(r), rectification(rect), rectified(makeRectified(r, rect)) {}

  static models::StereoRig makeRectified(const models::StereoRig& rig,
                                         const StereoRectification& rect) {
    if (!models::isRotation(rect.R1, 1e-6) || !models::isRotation(rect.R2, 1e-6)) {
      throw std::invalid_argument("StereoRectifier: R1 and R2 must be rotations");
    }
    checkProjection(rect.P1, "P1");
    checkProjection(rect.P2, "P2");
    const int w = rig.left.width(), h = rig.left.height();
    const models::PinholeCamera left(w, h, rect.P1(0, 0), rect.P1(1, 1), rect.P1(0, 2),
                                     rect.P1(1, 2));
    const models::PinholeCamera right(w, h, rect.P2(0, 0), rect.P2(1, 1), rect.P2(0, 2),
                                      rect.P2(1, 2));
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    // P2 = K' [I | t'] with t' = (-b, 0, 0) the translation of T_rect2_rect1 scaled by f.
    T.translation() =
        Eigen::Vector3d(-rect.P2(0, 3) / rect.P2(0, 0), -rect.P2(1, 3) / rect.P2(1, 1), 0);
    return models::StereoRig{left, right, T};
  }

  void buildMaps() const {
    std::call_once(maps_once, [this] {
      const cv::Size size(rig.left.width(), rig.left.height());
      cv::initUndistortRectifyMap(toCv(rig.left.cameraMatrix()),
                                  distortionToCv(rig.left.distortion()), toCv(rectification.R1),
                                  toCv(rectification.P1), size, CV_32FC1, map1x, map1y);
      cv::initUndistortRectifyMap(toCv(rig.right.cameraMatrix()),
                                  distortionToCv(rig.right.distortion()), toCv(rectification.R2),
                                  toCv(rectification.P2), size, CV_32FC1, map2x, map2y);
    });
  }

  static std::optional<Eigen::Vector2d> mapPixel(const models::PinholeCamera& camera,
                                                 const Eigen::Matrix3d& R,
                                                 const Eigen::Matrix<double, 3, 4>& P,
                                                 const Eigen::Vector2d& raw) {
    const models::Undistorted u = camera.undistort(raw);
    if (!u.summary.converged()) return std::nullopt;
    const Eigen::Vector3d ray = R * Eigen::Vector3d(u.normalized.x(), u.normalized.y(), 1.0);
    if (!(ray.z() > 0)) return std::nullopt;
    const Eigen::Vector3d m = P.leftCols<3>() * ray;
    return Eigen::Vector2d(m.x() / m.z(), m.y() / m.z());
  }

  models::StereoRig rig;
  StereoRectification rectification;
  models::StereoRig rectified;
  mutable std::once_flag maps_once;
  mutable cv::Mat map1x, map1y, map2x, map2y;
};

StereoRectifier::StereoRectifier(const models::StereoRig& rig, const RectifyOptions& options)
    : StereoRectifier(rig, computeRectification(rig, options)) {}

StereoRectifier::StereoRectifier(const models::StereoRig& rig,
                                 const StereoRectification& rectification)
    : impl_(std::make_unique<Impl>(rig, rectification)) {}

StereoRectifier::~StereoRectifier() = default;
StereoRectifier::StereoRectifier(StereoRectifier&&) noexcept = default;
StereoRectifier& StereoRectifier::operator=(StereoRectifier&&) noexcept = default;

const models::StereoRig& StereoRectifier::rig() const { return impl_->rig; }
const StereoRectification& StereoRectifier::rectification() const { return impl_->rectification; }
const models::StereoRig& StereoRectifier::rectifiedRig() const { return impl_->rectified; }

bool StereoRectifier::rectify(const models::Image& left, const models::Image& right,
                              models::Image& left_rect, models::Image& right_rect,
                              std::string* why) const {
  const int w = impl_->rig.left.width(), h = impl_->rig.left.height();
  const auto bad = [&](const models::Image& image, const char* name) -> bool {
    std::string reason;
    if (image.width != w || image.height != h) {
      reason = std::string(name) + " image is " + std::to_string(image.width) + "x" +
               std::to_string(image.height) + ", the rig's cameras are " + std::to_string(w) + "x" +
               std::to_string(h);
    } else if (image.channels != 1 && image.channels != 3) {
      reason = std::string(name) + " image has " + std::to_string(image.channels) +
               " channels (1 or 3 supported)";
    } else if (image.data.size() != std::size_t(w) * h * image.channels) {
      reason = std::string(name) + " image data size does not match width x height x channels";
    }
    if (!reason.empty() && why) *why = "rectify: " + reason;
    return !reason.empty();
  };
  if (bad(left, "left") || bad(right, "right")) return false;
  try {
    impl_->buildMaps();
    const auto one = [&](const models::Image& in, models::Image& out, const cv::Mat& mx,
                         const cv::Mat& my) {
      out.width = w;
      out.height = h;
      out.channels = in.channels;
      out.stamp_s = in.stamp_s;
      out.data.resize(in.data.size());
      const int type = in.channels == 1 ? CV_8UC1 : CV_8UC3;
      const cv::Mat src(h, w, type, const_cast<std::uint8_t*>(in.data.data()));
      cv::Mat dst(h, w, type, out.data.data());
      cv::remap(src, dst, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    };
    one(left, left_rect, impl_->map1x, impl_->map1y);
    one(right, right_rect, impl_->map2x, impl_->map2y);
  } catch (const std::exception& e) {
    if (why) *why = std::string("rectify: ") + e.what();
    return false;
  }
  return true;
}

std::optional<Eigen::Vector2d> StereoRectifier::rectifyLeftPixel(
    const Eigen::Vector2d& raw_px) const {
  return Impl::mapPixel(impl_->rig.left, impl_->rectification.R1, impl_->rectification.P1, raw_px);
}

std::optional<Eigen::Vector2d> StereoRectifier::rectifyRightPixel(
    const Eigen::Vector2d& raw_px) const {
  return Impl::mapPixel(impl_->rig.right, impl_->rectification.R2, impl_->rectification.P2, raw_px);
}

RectifiedPairCheck StereoRectifier::check(const std::vector<Eigen::Vector2d>& left_px,
                                          const std::vector<Eigen::Vector2d>& right_px) const {
  if (left_px.size() != right_px.size()) {
    throw std::invalid_argument("rectified-pair check: " + std::to_string(left_px.size()) +
                                " left pixels but " + std::to_string(right_px.size()) +
                                " right pixels (they must correspond one to one)");
  }
  RectifiedPairCheck out;
  double sum2 = 0.0;
  for (std::size_t i = 0; i < left_px.size(); ++i) {
    const auto l = rectifyLeftPixel(left_px[i]);
    const auto r = rectifyRightPixel(right_px[i]);
    if (!l || !r) {
      ++out.rejected;
      continue;
    }
    const double dv = l->y() - r->y();
    sum2 += dv * dv;
    out.max_px = std::max(out.max_px, std::abs(dv));
    ++out.points;
  }
  if (out.points > 0) out.epipolar_rms_px = std::sqrt(sum2 / out.points);
  return out;
}

RectifiedPairCheck checkRectifiedPairs(const models::StereoRig& rig,
                                       const std::vector<Eigen::Vector2d>& left_px,
                                       const std::vector<Eigen::Vector2d>& right_px,
                                       const RectifyOptions& options) {
  // The maps are built lazily (first rectify()), so this does not pay for them.
  return StereoRectifier(rig, options).check(left_px, right_px);
}

}  // namespace linework::calibration
