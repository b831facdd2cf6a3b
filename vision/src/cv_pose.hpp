// OpenCV <-> Linework camera and pose conversions shared by the vision sources (private).
#pragma once

#include <opencv2/core.hpp>

#include <linework/models/camera.hpp>
#include <linework/models/pose.hpp>

namespace linework::vision::detail {

/// The 3x3 CV_64F camera matrix [fx 0 cx; 0 fy cy; 0 0 1].
inline cv::Mat cvCameraMatrix(const models::PinholeCamera& camera) {
  return (cv::Mat_<double>(3, 3) << camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0,
          1);
}

/// OpenCV's 1x5 [k1 k2 p1 p2 k3].
inline cv::Mat cvDistortion(const models::PinholeCamera& camera) {
  const auto& d = camera.distortion();
  return (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
}

/// The pose of an OpenCV rotation vector and translation (CV_64F, 3 x 1).
inline Eigen::Isometry3d isometryFromCv(const cv::Mat& rvec, const cv::Mat& tvec) {
  const Eigen::Vector3d r(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return models::fromRotationVector(t, r);
}

}  // namespace linework::vision::detail
