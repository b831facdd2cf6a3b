// Recording a live run (`linework run --record DIR`): per camera frame, the stereo
// images, the robot's joint state, the believed tool pose, what the vision system
// estimated (tracked poses, found points) and, in simulation, the ground truth. The
// result is a dataset (datasets/FORMAT.md) with its estimates in DIR/estimates/ (the
// run-folder layout of estimates.hpp, extended pose columns), so that
//
//   linework eval DIR --estimates DIR/estimates --out REPORT
//
// evaluates the run and `linework replay DIR` re-runs the vision system on it.
//
// Crash safety: frames and estimates are appended and flushed as they come (images
// before the CSV line naming them); dataset.yaml and estimates/run.yaml are written
// last, by close(), through a temporary file and a rename. A recording whose process
// died has frames.csv but no dataset.yaml: Dataset::open says so.
//
// Real time: record() never throws. It returns a status; after kFailed (a file could
// not be written, e.g. disk full) the recorder stops recording and every later call
// returns kFailed; a frame that breaks the format (image size changes, wrong number of
// joints, stamp not after the previous one) is kRejected and not written, and the
// recording goes on. lastError() says why.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>
#include <linework/models/hardware.hpp>

namespace linework::datasets {

/// What the recording holds (written into dataset.yaml and estimates/run.yaml).
struct RecorderOptions {
  std::string name;  ///< Dataset name ("" = the folder's name).
  std::string description;
  std::string created_by = "linework run --record";
  std::string calibration_file;  ///< Copied into the dataset ("" = none).
  std::vector<std::string> joint_names;
  bool has_right = true;
  bool has_depth = false;
  bool has_tool_pose = true;
  std::string tracked_object;          ///< Default object of the estimates (run.yaml).
  std::string camera = "stereo_left";  ///< Ground-truth name of the left camera.
  bool overwrite = false;
};

/// One camera frame of a run.
struct RecordedFrame {
  double stamp_s = 0.0;                           ///< Exposure time, strictly increasing.
  Eigen::VectorXd joint_positions;                ///< In RecorderOptions::joint_names order (SI).
  std::optional<Eigen::Isometry3d> T_world_tool;  ///< Believed (FK of measured joints).
  std::vector<PoseEstimate> poses;                ///< Their `frame` field is overwritten.
  std::vector<PointEstimate> points;              ///< Likewise.
  std::vector<PoseSample> truth_poses;  ///< Ground truth (simulation); `frame` overwritten.
  std::vector<PointSample> truth_points;
};

enum class RecordStatus {
  kRecorded,  ///< Written and flushed.
  kRejected,  ///< Not written (bad frame); the recording goes on. See lastError().
  kFailed,    ///< Writing failed; the recorder has stopped. See lastError().
  kClosed,    ///< close() was called before.
};
const char* toString(RecordStatus status);

class Recorder {
 public:
  /// Creates DIR (and DIR/estimates). Throws std::runtime_error when the folder cannot
  /// be written or already holds a dataset (unless options.overwrite).
  Recorder(const std::string& dir, const RecorderOptions& options);
  ~Recorder();  ///< close() if not called (errors swallowed).
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Records one camera frame; never throws (see the file comment).
  RecordStatus record(const models::StereoFrame& images, const RecordedFrame& frame) noexcept;
  /// Writes dataset.yaml and estimates/run.yaml. Returns false (lastError() says why)
  /// when that failed. Idempotent.
  bool close() noexcept;

  std::int64_t framesRecorded() const;
  const std::string& lastError() const;
  const std::string& dir() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::datasets
