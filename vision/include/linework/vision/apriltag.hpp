// AprilTag poses with covariance: tags detected by calibration::detectAprilTags
// (libapriltag, tag36h11), each tag's pose from its four corners, and an object pose
// from tags of known placement (a tracker prior, tracker.hpp's PosePrior).
//
// Tag frame (calibration/targets.hpp): the black square in the plane z = 0, centred on
// the origin, x right and y up seen from the printed side, z towards the viewer; corners
// in libapriltag's order bottom-left, bottom-right, top-right, top-left at
// (-s/2,-s/2), (s/2,-s/2), (s/2,s/2), (-s/2,s/2) for a tag edge s (black square, edge to
// edge).
//
// Method: OpenCV's IPPE for squares (Collins & Bartoli, "Infinitesimal Plane-based Pose
// Estimation", IJCV 109, 2014; cv::solvePnPGeneric SOLVEPNP_IPPE_SQUARE) gives the two
// candidate poses of a planar square, then Levenberg-Marquardt on the reprojection error
// with the full lens model (cv::solvePnPRefineLM) refines the better one. The
// covariance is first order: with J the 8x6 Jacobian of the corner pixels with respect
// to the pose perturbation of tracked.hpp ([dt; dr], left rotation perturbation in the
// camera frame), C = sigma^2 (J^T J)^-1, sigma the corner noise (corner_sigma_px).
//
// Ambiguity: a small or far tag seen nearly face-on has two poses that reproject almost
// equally well (the tag's tilt sign flips). `ambiguity` is the ratio of the better to
// the worse candidate's RMS reprojection error (in [0, 1]; near 1 = ambiguous); when it is
// above max_ambiguity the pose is returned with status kDegenerate, not kOk, and its
// covariance (which only describes the chosen branch) must not be trusted.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <linework/calibration/targets.hpp>
#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>
#include <linework/vision/tracked.hpp>

namespace linework::vision {

struct AprilTagPoseOptions {
  double tag_size_m = 0.05;      ///< Black square edge to edge.
  double corner_sigma_px = 0.3;  ///< Corner noise for the covariance (libapriltag ~0.1-0.3).
  double max_ambiguity = 0.8;    ///< See the file comment.
  calibration::AprilTagDetectOptions detect;
  /// True when usable; `why` says which field is wrong.
  bool isValid(std::string* why = nullptr) const;
};

struct AprilTagPose {
  int id = 0;
  TrackedPose pose;  ///< T_cam_tag in frame "camera", 6x6 covariance, residual_px.
  std::array<Eigen::Vector2d, 4> corners_px;
  double ambiguity = 0.0;  ///< Better / worse candidate RMS error, see the file comment.
};

/// The pose of one tag from its four corners (libapriltag order, raw pixels). Status
/// kOk, kDegenerate (ambiguous) or kInvalidInput (non-finite corners, bad options).
AprilTagPose aprilTagPoseFromCorners(int id, const std::array<Eigen::Vector2d, 4>& corners_px,
                                     const models::PinholeCamera& camera,
                                     const AprilTagPoseOptions& options = {});

/// Detects tags (calibration::detectAprilTags) and estimates each one's pose; sorted by
/// id. Throws std::invalid_argument for a bad image or options.
std::vector<AprilTagPose> detectAprilTagPoses(const models::Image& image,
                                              const models::PinholeCamera& camera,
                                              const AprilTagPoseOptions& options = {});

/// The object's pose from the tags of known placement T_obj_tag seen in the image:
/// every unambiguous tag gives T_cam_obj = T_cam_tag * inverse(T_obj_tag); they are
/// fused by weighting with their covariances (information-weighted mean of the
/// translation and of the rotation vectors about the first estimate). nullopt when no
/// placed tag is seen.
std::optional<TrackedPose> objectPoseFromTags(const std::vector<AprilTagPose>& tags,
                                              const std::map<int, Eigen::Isometry3d>& T_obj_tag);

}  // namespace linework::vision
