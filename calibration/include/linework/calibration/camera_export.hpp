// Export of calibrations to ViSP's camera XML and ROS camera_info YAML, and loading them
// back. (Linework's own stereo file, OpenCV FileStorage YAML, is calibration_file.hpp.)
//
// ## ViSP camera XML (vpXmlParserCamera, ViSP 3.x)
//
//   <?xml version="1.0"?>
//   <root>
//     <camera>
//       <name>left</name> <image_width>640</image_width> <image_height>480</image_height>
//       <model> <type>perspectiveProjWithoutDistortion</type> <px/> <py/> <u0/> <v0/> </model>
//       <model> <type>perspectiveProjWithDistortion</type> <px/> <py/> <u0/> <v0/>
//               <kud/> <kdu/> </model>
//     </camera>
//     <camera> <name>right</name> ... </camera>
//   </root>
//
// px = fx, py = fy, u0 = cx, v0 = cy (ViSP and Linework both put pixel (0, 0) at the
// centre of the top-left pixel). ViSP's distortion model is radial only, with one
// coefficient per direction (vpCameraParameters):
//   undistorted -> distorted:  u_d = u0 + px x (1 + kud r^2),        r^2 = x^2 + y^2
//   distorted -> undistorted:  u = u0 + (u_d - u0)(1 + kdu r_d^2),   r_d^2 = x_d^2 + y_d^2
// (same for v with py, v0). It cannot carry OpenCV's k2, p1, p2, k3. Linework writes BOTH
// models in each <camera>:
//  - perspectiveProjWithoutDistortion with the exact K: exact for undistorted (or
//    rectified) images, i.e. images passed through the lens model first;
//  - perspectiveProjWithDistortion with kud and kdu FITTED by linear least squares to
//    Linework's model on a 21 x 21 grid of pixels spanning the image (the grid points
//    where the lens model is invertible): kud minimises the pixel error of the forward
//    map, kdu that of the inverse map. The fit error (RMS and max over the grid, px) is
//    returned in VispExport, so the caller can say how good the ViSP model is. With
//    k1 only (k2 = p1 = p2 = k3 = 0) kud = k1 exactly and the forward error is 0.
// ViSP's XML carries no extrinsics; writeVispStereo also writes T_right_left (OpenCV's
// [R|T], p_right = R p_left + T) as a vpHomogeneousMatrix text file (4 lines of 4
// numbers, vpHomogeneousMatrix::load/save) when an extrinsics path is given.
// Reading back: readVispCamera() with kWithDistortion gives a PinholeCamera with
// k1 = kud and the other coefficients 0 (the forward ViSP model exactly); with
// kWithoutDistortion, no distortion. The file is parsed by vpXmlParserCamera itself.
//
// ## ROS camera_info YAML (camera_calibration_parsers, one file per camera)
//
//   image_width: 640
//   image_height: 480
//   camera_name: left
//   camera_matrix: {rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
//   distortion_model: plumb_bob
//   distortion_coefficients: {rows: 1, cols: 5, data: [k1, k2, p1, p2, k3]}
//   rectification_matrix: {rows: 3, cols: 3, data: [...]}   R1 (left) or R2 (right)
//   projection_matrix: {rows: 3, cols: 4, data: [...]}      P1 (left) or P2 (right)
//
// plumb_bob is exactly OpenCV's k1 k2 p1 p2 k3, so this export loses nothing. For a
// stereo pair the right file's P has P(0,3) = -fx' B (B the baseline, m), ROS's
// convention and OpenCV's; the pair of files therefore determines the rig:
// T_right_left = [R2^T R1, R2^T t] with t = (P2(0,3)/P2(0,0), P2(1,3)/P2(1,1), 0).
// A mono camera is written with R = I and P = [K | 0].
//
// Every writer is atomic (temporary file beside the target, then rename); a failed
// export leaves no file. Readers throw models::ParseError ("file:line: message", the
// line where known) naming the key or element that is missing or wrong.
#pragma once

#include <Eigen/Core>
#include <string>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/camera.hpp>

namespace linework::calibration {

/// Which of ViSP's two perspective models to read.
enum class VispModel {
  kWithoutDistortion,  ///< perspectiveProjWithoutDistortion.
  kWithDistortion,     ///< perspectiveProjWithDistortion (kud, kdu).
};

/// How well ViSP's one-coefficient radial model fits a camera (see the file comment).
struct VispDistortionFit {
  double kud = 0.0;
  double kdu = 0.0;
  double forward_rms_px = 0.0;  ///< Undistorted -> distorted, over the grid.
  double forward_max_px = 0.0;
  double inverse_rms_px = 0.0;  ///< Distorted -> undistorted.
  double inverse_max_px = 0.0;
  int grid_points = 0;  ///< Grid points used (invertible part of the lens).
  /// One line, e.g. "ViSP kud = -0.05 fits to 0.0 px rms (0.0 max) ...".
  std::string report() const;
};

/// kud and kdu fitted to `camera` (see the file comment).
VispDistortionFit fitVispDistortion(const models::PinholeCamera& camera);

/// What a ViSP export wrote.
struct VispExport {
  VispDistortionFit left;
  VispDistortionFit right;  ///< Unused (zero) for a mono export.
};

/// Writes one camera named `name` (non-empty, no '<' or '&'). Throws std::invalid_argument
/// for a bad name and std::runtime_error naming the path when it cannot be written.
VispDistortionFit writeVispCamera(const std::string& path, const models::PinholeCamera& camera,
                                  const std::string& name = "camera");

/// Writes the stereo cameras as <camera> elements `left_name` and `right_name`; when
/// `extrinsics_path` is not empty, also T_right_left there (vpHomogeneousMatrix text).
VispExport writeVispStereo(const std::string& xml_path, const StereoCalibration& calibration,
                           const std::string& extrinsics_path = "",
                           const std::string& left_name = "left",
                           const std::string& right_name = "right");

/// Reads camera `name` (and `model`) with vpXmlParserCamera. Throws models::ParseError
/// when the file cannot be read, has no such camera or model, or the parameters fail
/// models::PinholeCamera validation (also when the image size is missing or 0).
models::PinholeCamera readVispCamera(const std::string& path, const std::string& name = "camera",
                                     VispModel model = VispModel::kWithDistortion);

/// Reads a ViSP stereo export (the two cameras and the extrinsics file) back into a
/// calibration (E, F, rectification computed). Throws models::ParseError as
/// readVispCamera, and for an extrinsics file that is not 4 x 4 numbers with a rigid
/// last row "0 0 0 1" and a rotation block (within 1e-6).
StereoCalibration readVispStereo(const std::string& xml_path, const std::string& extrinsics_path,
                                 VispModel model = VispModel::kWithDistortion,
                                 const std::string& left_name = "left",
                                 const std::string& right_name = "right");

/// A ROS camera_info as read from a file.
struct RosCameraInfo {
  explicit RosCameraInfo(models::PinholeCamera camera) : camera(std::move(camera)) {}
  models::PinholeCamera camera;
  std::string camera_name;
  Eigen::Matrix3d rectification = Eigen::Matrix3d::Identity();                   ///< R
  Eigen::Matrix<double, 3, 4> projection = Eigen::Matrix<double, 3, 4>::Zero();  ///< P
};

/// Writes a mono camera_info (R = I, P = [K | 0]).
void writeRosCameraInfo(const std::string& path, const models::PinholeCamera& camera,
                        const std::string& camera_name = "camera");

/// Writes the left and right camera_info files of a stereo calibration (R1/P1, R2/P2
/// computed from the rig with `options`).
void writeRosStereo(const std::string& left_path, const std::string& right_path,
                    const StereoCalibration& calibration, const std::string& left_name = "left",
                    const std::string& right_name = "right", const RectifyOptions& options = {});

/// Reads a camera_info YAML. Throws models::ParseError (file:line) for YAML syntax
/// errors, a missing key, a matrix whose rows x cols does not match the expected shape
/// or its data, a distortion_model other than plumb_bob (or "rational_polynomial" with
/// zero extra terms), and camera validation failures.
RosCameraInfo readRosCameraInfo(const std::string& path);

/// The calibration of a stereo pair from its two camera_infos, the R and P of a
/// rectified pair (ROS's and OpenCV's convention). With
/// t_i = (P_i(0,3) / P_i(0,0), P_i(1,3) / P_i(1,1), 0) (the right camera's
/// P(0,3) = Tx = -fx' B; t_l is 0 in what OpenCV and ROS write),
///   T_left_right = R_l^T [I | t_l - t_r] R_r    (rotation: the nearest to R_l^T R_r),
/// i.e. the file comment's T_right_left when t_l = 0. E and F from that rig; the
/// rectification is the infos' R and P, Q from P. Exact only for the camera_info of a
/// rectified pair (the two rectified frames parallel), to the digits of P. Used by
/// readRosStereo and by the ROS bag importer (datasets/rosbag.hpp). Throws
/// std::invalid_argument:
///   "the right camera's image size 640x512 differs from the left camera's (640x480)"
///   "the left camera's projection_matrix has no positive focal length" (or "right")
///   "no stereo baseline (P(0,3) and P(1,3) are the same in both cameras; the CameraInfo
///    of a rectified stereo pair is needed for the extrinsics)"
StereoCalibration rosStereoCalibration(const RosCameraInfo& left, const RosCameraInfo& right);

/// Reads a left/right pair written by writeRosStereo (or by ROS's stereo calibrator)
/// back into a calibration with rosStereoCalibration. Throws models::ParseError as
/// readRosCameraInfo, and, at the right file: "image size WxH differs from the left
/// camera's (LEFT_FILE: WxH)", "projection_matrix has no positive focal length",
/// "projection_matrix has P(0,3) = P(1,3) = 0: no baseline (is this the right camera of
/// a stereo pair?)", or rosStereoCalibration's text (a left P without a positive focal
/// length, or the same offsets in both P).
StereoCalibration readRosStereo(const std::string& left_path, const std::string& right_path);

}  // namespace linework::calibration
