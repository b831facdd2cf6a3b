// Datasets on disk: stereo image sequences with robot state and ground truth.
// The layout is specified in datasets/FORMAT.md; in short:
//
//   DIR/dataset.yaml            what the dataset holds (format: linework-dataset)
//   DIR/frames.csv              one line per frame: index, stamp, image files, joints, tool
//   DIR/left/000000.png ...     images (8-bit gray or RGB PNG)
//   DIR/right/, DIR/depth/      optional; depth is 16-bit PNG in units of depth_scale_m
//   DIR/calibration/stereo.yaml the stereo calibration (OpenCV FileStorage)
//   DIR/groundtruth/poses.csv   frame,name,tx,ty,tz,qx,qy,qz,qw   (T_world_name, m)
//   DIR/groundtruth/points.csv  frame,name,x,y,z                  (world, m)
//
// Reading validates: every error is a models::ParseError naming the file, the line
// and the frame ("DIR/frames.csv:14: frame 12: stamp 0.4 s is not after 0.45 s").
// Writing is crash-safe: frames are appended and flushed as they come, and
// dataset.yaml, which says how many frames there are, is written last by close()
// through a temporary file and a rename, so a dataset whose writer died is
// recognisable (no dataset.yaml) and never half-described.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <linework/models/hardware.hpp>

namespace linework::datasets {

/// What dataset.yaml says.
struct DatasetInfo {
  std::string name;
  std::string description;
  std::string created_by;                ///< e.g. "linework dataset synth --sweep default".
  std::string calibration_file;          ///< Relative to the dataset folder; "" when none.
  std::vector<std::string> joint_names;  ///< Columns q:<name> of frames.csv.
  bool has_right = true;
  bool has_depth = false;
  bool has_tool_pose = false;   ///< Columns tool_* of frames.csv (T_world_tool).
  double depth_scale_m = 1e-4;  ///< Metres per unit of the 16-bit depth PNGs.
  int width_px = 0;             ///< Image size and channels (1 gray, 3 RGB), the same for
  int height_px = 0;            ///< every image; set by the writer from frame 0.
  int channels = 0;
  std::int64_t frame_count = 0;  ///< Filled by the writer; checked by the reader.
  /// Pinhole intrinsics fx, fy, cx, cy (px) of the left camera, for datasets without a
  /// calibration file (e.g. imported mono sequences); dataset.yaml key `camera`.
  std::optional<std::array<double, 4>> left_intrinsics_px;
};

/// One line of frames.csv.
struct FrameRecord {
  std::int64_t index = 0;           ///< 0, 1, 2, ... without gaps.
  double stamp_s = 0.0;             ///< Strictly increasing.
  std::string left_file;            ///< Relative to the dataset folder.
  std::string right_file;           ///< "" when the dataset has no right images.
  std::string depth_file;           ///< "" when the dataset has no depth.
  Eigen::VectorXd joint_positions;  ///< In DatasetInfo::joint_names order (SI).
  std::optional<Eigen::Isometry3d> T_world_tool;
};

/// Ground truth of a named frame (object, feature, camera) at one frame.
struct PoseSample {
  std::int64_t frame = 0;
  std::string name;
  Eigen::Isometry3d T_world_x = Eigen::Isometry3d::Identity();
};

/// Ground truth of a named point at one frame.
struct PointSample {
  std::int64_t frame = 0;
  std::string name;
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
};

struct WriterOptions {
  bool overwrite = false;  ///< Replace an existing dataset in the folder.
};

/// Writes a dataset. Throws std::runtime_error when a file cannot be written and
/// std::invalid_argument for frames that break the format (index gap, stamp not
/// increasing, image size or kind that changes, joint vector of the wrong size).
class DatasetWriter {
 public:
  /// Creates the folder layout. `calibration_source` (if not empty) is copied to
  /// calibration/stereo.yaml. Refuses a folder that already holds a dataset unless
  /// options.overwrite.
  DatasetWriter(const std::string& dir, DatasetInfo info,
                const std::string& calibration_source = "", const WriterOptions& options = {});
  ~DatasetWriter();  ///< Closes if close() was not called (errors are then swallowed).
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  /// Appends a frame with its images. The index is the number of frames written so
  /// far; image file names are made here.
  void addFrame(double stamp_s, const models::StereoFrame& images,
                const Eigen::VectorXd& joint_positions = {},
                const std::optional<Eigen::Isometry3d>& T_world_tool = std::nullopt);
  void addGroundTruthPose(std::int64_t frame, const std::string& name,
                          const Eigen::Isometry3d& T_world_x);
  void addGroundTruthPoint(std::int64_t frame, const std::string& name,
                           const Eigen::Vector3d& p_world_m);
  /// Flushes everything and writes dataset.yaml. Further adds throw.
  void close();

  std::int64_t frameCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct OpenOptions {
  /// Decode every image at open (slow for long sequences); otherwise only check
  /// that each file exists, and decode errors surface in loadFrame().
  bool decode_images = false;
};

/// A dataset opened for reading (immutable).
class Dataset {
 public:
  /// Reads and validates dataset.yaml, frames.csv and the ground-truth CSVs.
  static Dataset open(const std::string& dir, const OpenOptions& options = {});

  const std::string& dir() const { return dir_; }
  const DatasetInfo& info() const { return info_; }
  std::int64_t size() const { return static_cast<std::int64_t>(frames_.size()); }
  const FrameRecord& frame(std::int64_t index) const;
  /// Decodes the frame's images. Throws models::ParseError naming the image file
  /// and the frame when an image cannot be read or does not match the others.
  models::StereoFrame loadFrame(std::int64_t index) const;
  /// Absolute path of the calibration file ("" when the dataset has none).
  std::string calibrationPath() const;

  const std::vector<PoseSample>& groundTruthPoses() const { return poses_; }
  const std::vector<PointSample>& groundTruthPoints() const { return points_; }
  /// T_world_name at `frame`, if the ground truth has it.
  std::optional<Eigen::Isometry3d> groundTruthPose(std::int64_t frame,
                                                   const std::string& name) const;
  std::optional<Eigen::Vector3d> groundTruthPoint(std::int64_t frame,
                                                  const std::string& name) const;

 private:
  std::string dir_;
  DatasetInfo info_;
  std::vector<FrameRecord> frames_;
  std::vector<PoseSample> poses_;
  std::vector<PointSample> points_;
  std::map<std::pair<std::int64_t, std::string>, std::size_t> pose_index_;
  std::map<std::pair<std::int64_t, std::string>, std::size_t> point_index_;
};

}  // namespace linework::datasets
