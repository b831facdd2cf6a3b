// Stereo calibration files: OpenCV FileStorage YAML with the key names of OpenCV's
// stereo_calib sample (samples/cpp/stereo_calib.cpp), intrinsics and extrinsics in one
// file (DESIGN.md section 5).
//
// File layout (every matrix is an `!!opencv-matrix` of doubles; "1" is the left camera,
// "2" the right one):
//
//   key            shape     meaning
//   image_width    int       image size of both cameras, pixels
//   image_height   int
//   M1, M2         3x3       camera matrices [fx 0 cx; 0 fy cy; 0 0 1], pixels (no skew)
//   D1, D2         1x5       distortion [k1 k2 p1 p2 k3] (OpenCV order). Read also as 5x1,
//                            as 4 values (k3 = 0), or as 8/12/14 values whose entries after
//                            k3 are all zero; non-zero rational/thin-prism/tilt terms are
//                            rejected (models::PinholeCamera does not model them)
//   R              3x3       rotation, and
//   T              3x1       translation (metres) of the left-to-right transform, OpenCV's
//                            convention: p_right = R p_left + T. So [R|T] = T_right_left and
//                            StereoRig::T_left_right is its inverse.
//   E              3x3       essential matrix [T]x R: x2^T E x1 = 0 for undistorted
//                            normalized points x1 (left), x2 (right), homogeneous
//   F              3x3       fundamental matrix M2^-T E M1^-1: m2^T F m1 = 0 for
//                            undistorted pixels (homogeneous). Written without rescaling
//                            (stereoCalibrate divides by F(2,2), which is ~0 for a
//                            side-by-side rig, so Linework does not)
//   R1, R2         3x3       rectifying rotations (cv::stereoRectify): p_rect1 = R1 p_left,
//                            p_rect2 = R2 p_right; both rectified frames are parallel
//   P1, P2         3x4       projections in the rectified frames; both project points given
//                            in the rectified LEFT frame: m1 ~ P1 [p_rect1; 1],
//                            m2 ~ P2 [p_rect1; 1]; P2(0,3) = fx' * (baseline along x')
//   Q              4x4       disparity-to-depth: [X Y Z W]^T = Q [u v (u1 - u2) 1]^T gives
//                            p_rect1 = (X, Y, Z) / W
//   rms_px         real      optional: RMS reprojection error of the calibration, pixels
//   std_dev_intrinsics1 1x9  optional: 1-sigma standard deviations of camera 1's
//   std_dev_intrinsics2 1x9    [fx fy cx cy k1 k2 p1 p2 k3] (pixels; unitless), same order
//                              as models::PinholeCamera::intrinsics()
//   std_dev_extrinsics  1x6  optional: 1-sigma of [rx ry rz tx ty tz]: the rotation vector
//                            of R (radians) and T (metres)
//
// On read, E F and R1 R2 P1 P2 Q may be left out (R1..Q all together): they are then
// computed from M1 D1 M2 D2 R T, so a minimal file from another tool is valid input.
// Other keys are ignored (files from other tools often carry extra metadata).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>

#include <linework/models/camera.hpp>

namespace linework::calibration {

/// 1-sigma standard deviations of calibrated parameters; each block is optional.
struct StereoStdDevs {
  /// Camera 1 (left), [fx fy cx cy k1 k2 p1 p2 k3]. Key std_dev_intrinsics1.
  std::optional<Eigen::Matrix<double, 9, 1>> intrinsics_left;
  /// Camera 2 (right), same order. Key std_dev_intrinsics2.
  std::optional<Eigen::Matrix<double, 9, 1>> intrinsics_right;
  /// [rx ry rz tx ty tz] of (R, T): rotation vector in rad, translation in m. Key
  /// std_dev_extrinsics.
  std::optional<Eigen::Matrix<double, 6, 1>> extrinsics;
};

/// Products of cv::stereoRectify (see the file comment for frames and units).
struct StereoRectification {
  Eigen::Matrix3d R1 = Eigen::Matrix3d::Identity();  ///< R_rect1_left: p_rect1 = R1 p_left.
  Eigen::Matrix3d R2 = Eigen::Matrix3d::Identity();  ///< R_rect2_right: p_rect2 = R2 p_right.
  Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Zero();
  Eigen::Matrix<double, 3, 4> P2 = Eigen::Matrix<double, 3, 4>::Zero();
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
};

/// How writeStereoCalibration() rectifies (the arguments of cv::stereoRectify).
struct RectifyOptions {
  /// Free scaling: 0 crops to valid pixels only, 1 keeps every source pixel (black
  /// borders), -1 is OpenCV's default scaling. Must be -1 or in [0, 1].
  double alpha = 0.0;
  /// CALIB_ZERO_DISPARITY: same principal point in both rectified images, so points at
  /// infinity have zero disparity.
  bool zero_disparity = true;
};

/// A stereo calibration as stored in a file.
struct StereoCalibration {
  /// A calibration of `rig` with nothing else known yet (E, F, rectification zero; use
  /// makeStereoCalibration to compute them).
  explicit StereoCalibration(models::StereoRig rig) : rig(std::move(rig)) {}

  /// Cameras and T_left_right (= inverse of the file's [R|T]).
  models::StereoRig rig;
  /// RMS reprojection error of the calibration, pixels (key rms_px), if known.
  std::optional<double> rms_px;
  StereoStdDevs std_devs;
  /// Essential and fundamental matrices (see the file comment). As read from the file;
  /// the writer recomputes them from `rig`.
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  /// As read from the file; the writer recomputes it from `rig`.
  StereoRectification rectification;
};

/// E = [T]x R with [R|T] = T_right_left (p_right = R p_left + T), T in metres.
Eigen::Matrix3d essentialMatrix(const models::StereoRig& rig);

/// F = M2^-T E M1^-1 (no rescaling), for undistorted pixel coordinates.
Eigen::Matrix3d fundamentalMatrix(const models::StereoRig& rig);

/// cv::stereoRectify on the rig (new image size = the cameras' image size). Throws
/// std::invalid_argument when the rig cannot be rectified: cameras of different image
/// sizes, T_left_right not rigid (rotation within 1e-9), zero baseline, or invalid options.
StereoRectification computeRectification(const models::StereoRig& rig,
                                         const RectifyOptions& options = {});

/// A calibration with E, F and the rectification computed from `rig`
/// (same checks as computeRectification).
StereoCalibration makeStereoCalibration(const models::StereoRig& rig,
                                        std::optional<double> rms_px = std::nullopt,
                                        const StereoStdDevs& std_devs = {},
                                        const RectifyOptions& options = {});

/// Reads a stereo calibration file (layout above). Throws models::ParseError whose
/// location is the file (and the line of the key when it is known) and whose message
/// names the key, when:
///  - the file cannot be opened, or is not OpenCV FileStorage YAML (the "%YAML:1.0"
///    header is required by OpenCV) or has a YAML syntax error;
///  - a required key is missing. Required: image_width, image_height, M1, D1, M2, D2, R,
///    T. E and F are optional (computed from R, T, M1, M2 when absent; checked when
///    present); R1 R2 P1 P2 Q are all given or all absent (then computed by
///    computeRectification with default RectifyOptions), so a file from another tool with
///    only M1 D1 M2 D2 R T and the image size is valid input;
///  - a value has the wrong type or a matrix the wrong shape or a non-finite entry;
///  - M1/M2 is not of the form [fx 0 cx; 0 fy cy; 0 0 1], or a camera fails
///    models::PinholeCamera validation (the message includes the camera's own message);
///  - R, R1 or R2 is not a rotation within 1e-6 (R is then re-orthonormalised);
///  - T is zero (no baseline), or E or F is not proportional to the matrix computed
///    from R, T, M1, M2 (relative difference > 1e-6 after normalising scale and sign);
///  - rms_px or a standard deviation is negative or not finite.
StereoCalibration readStereoCalibration(const std::string& path);

/// What writeStereoCalibration() adds besides the calibration.
struct WriteOptions {
  /// Written as YAML comment lines ("# ...") right after the "%YAML:1.0" header; one
  /// comment line per line of text. Empty: no comment.
  std::string comment;
  RectifyOptions rectify;
};

/// Writes `calibration` to `path` in the layout above. E, F and R1 R2 P1 P2 Q are
/// recomputed from calibration.rig (essentialMatrix, fundamentalMatrix,
/// computeRectification with options.rectify), so the file is always self-consistent;
/// the values held in calibration.E/F/rectification are not used. rms_px and the standard
/// deviations are written when present. The write is atomic: the text goes to a
/// temporary file beside `path` (mode 0644) which is then renamed over it, so readers see
/// either the old or the new file. Throws std::invalid_argument for a rig that cannot be
/// rectified or a negative / non-finite rms or standard deviation, and std::runtime_error
/// naming the path when the file cannot be written.
void writeStereoCalibration(const std::string& path, const StereoCalibration& calibration,
                            const WriteOptions& options = {});

}  // namespace linework::calibration
