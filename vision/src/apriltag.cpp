// AprilTag poses with covariance (see apriltag.hpp).
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include <linework/models/pose.hpp>
#include <linework/vision/apriltag.hpp>

#include "cv_pose.hpp"

namespace linework::vision {

bool AprilTagPoseOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& t) {
    if (why) *why = "AprilTagPoseOptions: " + t;
    return false;
  };
  if (!(tag_size_m > 0) || !std::isfinite(tag_size_m)) return fail("tag_size_m must be > 0");
  if (!(corner_sigma_px > 0) || !std::isfinite(corner_sigma_px))
    return fail("corner_sigma_px must be > 0");
  if (!(max_ambiguity > 0 && max_ambiguity <= 1)) return fail("max_ambiguity must be in (0, 1]");
  return true;
}

namespace {

std::array<Eigen::Vector3d, 4> tagCorners(double s) {
  return {Eigen::Vector3d(-s / 2, -s / 2, 0), Eigen::Vector3d(s / 2, -s / 2, 0),
          Eigen::Vector3d(s / 2, s / 2, 0), Eigen::Vector3d(-s / 2, s / 2, 0)};
}

}  // namespace

AprilTagPose aprilTagPoseFromCorners(int id, const std::array<Eigen::Vector2d, 4>& corners_px,
                                     const models::PinholeCamera& camera,
                                     const AprilTagPoseOptions& options) {
  AprilTagPose out;
  out.id = id;
  out.corners_px = corners_px;
  out.pose.object = "tag" + std::to_string(id);
  out.pose.frame = "camera";
  std::string why;
  bool finite = true;
  for (const auto& c : corners_px) finite = finite && c.allFinite();
  if (!options.isValid(&why) || !finite) {
    out.pose.status = TrackStatus::kInvalidInput;
    return out;
  }
  const double s = options.tag_size_m;
  // IPPE_SQUARE's object point order: (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2)
  // = top-left, top-right, bottom-right, bottom-left = libapriltag corners 3, 2, 1, 0.
  const int order[4] = {3, 2, 1, 0};
  const auto obj = tagCorners(s);
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (int k : order) {
    object.emplace_back(obj[k].x(), obj[k].y(), 0.0);
    image.emplace_back(corners_px[k].x(), corners_px[k].y());
  }
  const cv::Mat K = detail::cvCameraMatrix(camera);
  const cv::Mat D = detail::cvDistortion(camera);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat errors;
  const int n = cv::solvePnPGeneric(object, image, K, D, rvecs, tvecs, false,
                                    cv::SOLVEPNP_IPPE_SQUARE, cv::noArray(), cv::noArray(), errors);
  if (n < 1) {
    out.pose.status = TrackStatus::kNotFound;
    return out;
  }
  cv::Mat rvec = rvecs[0].clone(), tvec = tvecs[0].clone();
  cv::solvePnPRefineLM(object, image, K, D, rvec, tvec);
  const Eigen::Isometry3d T = detail::isometryFromCv(rvec, tvec);
  out.ambiguity = n >= 2 && errors.total() >= 2 && errors.at<double>(1) > 0
                      ? errors.at<double>(0) / errors.at<double>(1)
                      : 0.0;
  // Residual and Jacobian with respect to [dt; dr] (left perturbation), by the camera
  // model's analytic point Jacobian: p = T * X, dp/d(dt) = I, dp/d(dr) = -[p - t]x.
  Eigen::Matrix<double, 8, 6> J;
  double sse = 0;
  bool ok = true;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d p = T * obj[k];
    const auto proj = camera.projectWithJacobians(p);
    if (!proj) {
      ok = false;
      break;
    }
    sse += (proj->pixel - corners_px[k]).squaredNorm();
    const Eigen::Vector3d q = p - T.translation();
    Eigen::Matrix3d qx;
    qx << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
    J.block<2, 3>(2 * k, 0) = proj->d_pixel_d_point;
    J.block<2, 3>(2 * k, 3) = -proj->d_pixel_d_point * qx;
  }
  out.pose.T_frame_obj = T;
  if (!ok) {
    out.pose.status = TrackStatus::kDegenerate;
    return out;
  }
  out.pose.residual_px = std::sqrt(sse / 4.0);
  const Eigen::Matrix<double, 6, 6> H = J.transpose() * J;
  out.pose.covariance = options.corner_sigma_px * options.corner_sigma_px *
                        H.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
  out.pose.status =
      out.ambiguity > options.max_ambiguity ? TrackStatus::kDegenerate : TrackStatus::kOk;
  return out;
}

std::vector<AprilTagPose> detectAprilTagPoses(const models::Image& image,
                                              const models::PinholeCamera& camera,
                                              const AprilTagPoseOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);
  std::vector<AprilTagPose> poses;
  for (const auto& det : calibration::detectAprilTags(image, options.detect)) {
    AprilTagPose p = aprilTagPoseFromCorners(det.id, det.corners_px, camera, options);
    p.pose.stamp_s = image.stamp_s;
    poses.push_back(p);
  }
  return poses;
}

std::optional<TrackedPose> objectPoseFromTags(const std::vector<AprilTagPose>& tags,
                                              const std::map<int, Eigen::Isometry3d>& T_obj_tag) {
  std::optional<Eigen::Isometry3d> first;
  Eigen::Matrix<double, 6, 6> info_sum = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> weighted = Eigen::Matrix<double, 6, 1>::Zero();
  int used = 0;
  double residual = 0;
  for (const auto& tag : tags) {
    const auto placed = T_obj_tag.find(tag.id);
    if (placed == T_obj_tag.end() || tag.pose.status != TrackStatus::kOk) continue;
    const Eigen::Isometry3d T_cam_obj = tag.pose.T_frame_obj * placed->second.inverse();
    if (!first) first = T_cam_obj;
    // The tag's covariance maps to the object's: the rotation perturbation is the same
    // (left, camera frame); the translation t_obj = t_tag + R_tag (-R_ot^T t_ot) moves
    // with dr by -[t_obj - t_tag]x dr.
    const Eigen::Vector3d lever = T_cam_obj.translation() - tag.pose.T_frame_obj.translation();
    Eigen::Matrix3d lx;
    lx << 0, -lever.z(), lever.y(), lever.z(), 0, -lever.x(), -lever.y(), lever.x(), 0;
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Identity();
    A.topRightCorner<3, 3>() = -lx;
    const Eigen::Matrix<double, 6, 6> C = A * tag.pose.covariance * A.transpose();
    const Eigen::Matrix<double, 6, 6> info =
        C.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    Eigen::Matrix<double, 6, 1> x;
    x.head<3>() = T_cam_obj.translation() - first->translation();
    x.tail<3>() = models::toRotationVector(T_cam_obj.linear() * first->linear().transpose());
    info_sum += info;
    weighted += info * x;
    residual += tag.pose.residual_px;
    ++used;
  }
  if (!first) return std::nullopt;
  const Eigen::Matrix<double, 6, 6> C =
      info_sum.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
  const Eigen::Matrix<double, 6, 1> mean = C * weighted;
  TrackedPose pose;
  pose.object = "object";
  pose.frame = "camera";
  pose.T_frame_obj =
      models::fromRotationVector(first->translation() + mean.head<3>(), Eigen::Vector3d::Zero());
  pose.T_frame_obj.linear() =
      models::fromRotationVector(Eigen::Vector3d::Zero(), mean.tail<3>()).linear() *
      first->linear();
  pose.covariance = C;
  pose.residual_px = residual / used;
  pose.status = TrackStatus::kOk;
  return pose;
}

}  // namespace linework::vision
