// Estimates on disk: what the vision system said about a dataset's frames (tracked
// poses, found points), as written by `linework replay` into a run folder and by the
// Recorder into DIR/estimates/ of a recorded dataset, and read back by `linework eval`.
// The layout is specified in datasets/FORMAT.md ("Estimates"); in short:
//
//   RUN/run.yaml     what produced the estimates (dataset, object, camera, timing)
//   RUN/poses.csv    frame,tx,ty,tz,qx,qy,qz,qw,status[,object,ref,residual_px]
//   RUN/points.csv   frame,name,ref,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,status
//
// The first nine columns of poses.csv are those of `linework track` (T_ref_obj of the
// tracked object, ref "left_camera" unless a `ref` column says otherwise; metres and a
// unit quaternion). The optional columns let one file hold several objects (`object`),
// poses in the world (`ref` = "world") and the tracker's residual.
//
// Writing is crash-safe like DatasetWriter: lines are flushed as they come and run.yaml
// is written last, by close(), through a temporary file and a rename. Reading
// validates; errors are models::ParseError naming file, line and frame.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace linework::datasets {

/// One tracked pose: T_ref_obj at a frame.
struct PoseEstimate {
  std::int64_t frame = 0;
  std::string object;               ///< "" when the file has no object column (run.yaml says).
  std::string ref = "left_camera";  ///< "left_camera" or "world".
  Eigen::Isometry3d T_ref_obj = Eigen::Isometry3d::Identity();
  std::string status = "ok";  ///< vision::toString(TrackStatus): ok, lost, ...
  double residual_px = std::numeric_limits<double>::quiet_NaN();
};

/// One measured point (e.g. a Find hole centre) in `ref`, with its covariance (m^2,
/// NaN when unknown).
struct PointEstimate {
  std::int64_t frame = 0;
  std::string name;
  std::string ref = "left_camera";
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 =
      Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::string status = "ok";
};

/// run.yaml: what produced the estimates.
struct RunInfo {
  std::string dataset;                 ///< Dataset folder (as given).
  std::string object;                  ///< Default object of poses.csv lines without one.
  std::string camera = "stereo_left";  ///< Ground-truth name of the camera "left_camera" is.
  std::string mode;                    ///< e.g. "stereo edge+klt", "recorded".
  std::string model;                   ///< Tracker model file, if any.
  std::string created_by;
  std::int64_t first_frame = 0;
  std::int64_t last_frame = -1;
  std::int64_t frames = 0;        ///< Frames processed.
  double wall_time_s = 0;         ///< Processing time (0 when unknown).
  double cpu_time_s = 0;          ///< CPU time of the processing (all threads; 0 = unknown).
  double dataset_duration_s = 0;  ///< Stamp span of the processed frames.
  double frames_per_s = 0;        ///< frames / wall_time_s.
  double realtime_factor = 0;     ///< (frames / wall) / (frames / span); > 1 is faster.
};

struct Estimates {
  RunInfo info;
  std::vector<PoseEstimate> poses;
  std::vector<PointEstimate> points;
};

struct EstimatesWriterOptions {
  /// Write the optional object,ref,residual_px columns of poses.csv. Off: the file has
  /// exactly the columns of `linework track` (one object, ref left_camera).
  bool extended_pose_columns = false;
  bool overwrite = false;  ///< Replace run.yaml/poses.csv/points.csv in the folder.
};

/// Writes a run folder. Throws std::runtime_error when a file cannot be written and
/// std::invalid_argument for bad values (names with commas, non-finite poses, a
/// non-default object/ref without extended columns, frames going backwards).
class EstimatesWriter {
 public:
  EstimatesWriter(const std::string& dir, const EstimatesWriterOptions& options = {});
  ~EstimatesWriter();  ///< Closes with the last RunInfo if close() was not called.
  EstimatesWriter(const EstimatesWriter&) = delete;
  EstimatesWriter& operator=(const EstimatesWriter&) = delete;

  void addPose(const PoseEstimate& pose);
  void addPoint(const PointEstimate& point);
  /// Flushes and writes run.yaml. Further adds throw std::logic_error.
  void close(const RunInfo& info);
  bool closed() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reads a run folder (run.yaml, poses.csv, and points.csv when present). A folder
/// without run.yaml but with poses.csv is read too when `require_run_yaml` is false
/// (e.g. the output of `linework track`); its RunInfo is then default.
Estimates readEstimates(const std::string& dir, bool require_run_yaml = false);

/// Reads a poses.csv alone (track's columns, optionally the extended ones).
std::vector<PoseEstimate> readPoseEstimates(const std::string& path);

}  // namespace linework::datasets
