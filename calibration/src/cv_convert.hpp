// Eigen <-> OpenCV conversions shared by the calibration sources (private).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <linework/models/camera.hpp>

namespace linework::calibration::detail {

/// A CV_64F copy of an Eigen matrix.
template <typename Derived>
cv::Mat toCv(const Eigen::MatrixBase<Derived>& m) {
  cv::Mat out(int(m.rows()), int(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

/// An Eigen copy of a CV_64F matrix.
inline Eigen::MatrixXd toEigen(const cv::Mat& m) {
  Eigen::MatrixXd out(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) out(r, c) = m.at<double>(r, c);
  }
  return out;
}

/// OpenCV's 1x5 [k1 k2 p1 p2 k3].
inline cv::Mat distortionToCv(const models::Distortion& d) {
  return (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
}

}  // namespace linework::calibration::detail
