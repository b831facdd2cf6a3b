// Importers: other layouts into a Linework dataset (datasets/FORMAT.md, "Importing").
//
// Image sequence (importSequence): images named by a printf pattern with one integer
// conversion (Images/Image_%04d.pgm; any format OpenCV reads: PGM, PNG, JPEG, ...),
// optionally a right-image pattern (stereo, with a stereo calibration), optionally one
// pose file per frame (a pattern too): 16 numbers, the 4x4 row-major pose in metres
// (models::parseMatrixText: whitespace/newlines free), either
//   kCamObj   T_cam_obj, the object in the (left) camera frame. Ground truth is then
//             written with the world = the camera frame of each frame: pose
//             `camera_name` = identity and pose `object_name` = T_cam_obj, so that
//             inverse(T_world_cam) T_world_obj gives back T_cam_obj; or
//   kWorldCam T_world_cam, the camera in a fixed world. Ground truth: pose
//             `camera_name` = T_world_cam (evaluate a tracked static scene as object
//             "world").
// The camera is a calibration file (OpenCV FileStorage, calibration_file.hpp: copied
// in; required for stereo) or pinhole intrinsics fx,fy,cx,cy (mono only; written into
// dataset.yaml's `camera`). Frames are first..last; last = -1 takes frames until the
// first missing left image. Stamps are (k - first) / rate_hz, or those of stamps_file
// (one number in seconds per line, line i for frame first + i).
//
// EuRoC MAV (importEuroc): DIR/mav0/cam0/data.csv (`#timestamp [ns],filename`, images in
// cam0/data/) and cam0/sensor.yaml (T_BS, resolution, camera_model pinhole, intrinsics
// [fu, fv, cu, cv], distortion_model radial-tangential, distortion_coefficients
// [k1, k2, p1, p2]); cam1 likewise. The stereo calibration is
//   left = cam0, right = cam1, T_left_right = inverse(T_B_cam0) T_B_cam1
// (T_BS maps sensor points into the body frame). Frames are the stamps present in both
// cameras (others are skipped and counted); stamps in seconds (ns * 1e-9, as given).
// When mav0/state_groundtruth_estimate0/data.csv exists, the body pose (p_RS_R, q_RS,
// T_R_body) is interpolated (linear / slerp) at each stamp within its time span and
// written as ground truth "body" and `camera_name` = T_R_body T_B_cam0.
//
// Errors: bad input throws models::ParseError naming the file (and line) and the frame
// ("frame 3: image 'Images/Image_0003.pgm' is missing"), or std::invalid_argument for
// bad options; see tests/datasets/import_test.cpp for the exact texts.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace linework::datasets {

enum class PoseFileKind { kCamObj, kWorldCam };

struct SequenceImportOptions {
  std::string left_pattern;   ///< Required.
  std::string right_pattern;  ///< "" = mono.
  int first = 0;
  int last = -1;  ///< -1 = until the first missing left image.
  double rate_hz = 10.0;
  std::string stamps_file;
  std::string pose_pattern;  ///< "" = no ground truth.
  PoseFileKind pose_kind = PoseFileKind::kCamObj;
  std::string object_name = "object";
  std::string camera_name = "stereo_left";
  std::string calibration_file;
  std::optional<std::array<double, 4>> intrinsics_px;  ///< fx, fy, cx, cy.
  bool gray = false;                                   ///< Convert colour images to gray.
  std::string name;                                    ///< "" = the output folder's name.
  std::string created_by;
  bool overwrite = false;
};

struct EurocImportOptions {
  std::string camera_name = "stereo_left";
  std::int64_t max_frames = -1;  ///< -1 = all.
  int step = 1;                  ///< Take every step-th stereo pair.
  std::string name;
  std::string created_by;
  bool overwrite = false;
};

struct ConvertOptions {
  bool gray = false;
  std::int64_t first = 0;
  std::int64_t last = -1;  ///< -1 = the last frame.
  std::string name;
  std::string created_by;
  bool overwrite = false;
};

struct ImportSummary {
  std::int64_t frames = 0;
  std::int64_t skipped = 0;  ///< EuRoC: stamps without a partner image.
  std::int64_t truth_frames = 0;
  std::string message;  ///< One line for people.
};

ImportSummary importSequence(const SequenceImportOptions& options, const std::string& out_dir);
ImportSummary importEuroc(const std::string& euroc_dir, const std::string& out_dir,
                          const EurocImportOptions& options = {});
/// Copies a Linework dataset (a frame range, optionally to gray), ground truth of the
/// copied frames renumbered from 0.
ImportSummary convertDataset(const std::string& in_dir, const std::string& out_dir,
                             const ConvertOptions& options);

/// Checks a printf pattern: exactly one integer conversion (%d, %04d, %i, %u).
/// Throws std::invalid_argument "<what>: pattern '<p>' must ...".
void checkFramePattern(const std::string& pattern, const std::string& what);
/// The pattern formatted with `frame`.
std::string formatFramePattern(const std::string& pattern, int frame);

/// Checks a printf frame pattern: exactly one integer conversion (%d, %04d, %i, %u; %%
/// for a literal %). Throws std::invalid_argument "<what>: pattern '<p>' must ...".
void checkFramePattern(const std::string& pattern, const std::string& what);
/// The pattern with `frame` substituted. Throws std::invalid_argument when it does not fit.
std::string formatFramePattern(const std::string& pattern, int frame);

}  // namespace linework::datasets
