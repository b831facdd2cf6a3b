#include <filesystem>
#include <stdexcept>

#include <linework/datasets/recorder.hpp>

namespace linework::datasets {

namespace fs = std::filesystem;

const char* toString(RecordStatus status) {
  switch (status) {
    case RecordStatus::kRecorded:
      return "recorded";
    case RecordStatus::kRejected:
      return "rejected";
    case RecordStatus::kFailed:
      return "failed";
    case RecordStatus::kClosed:
      return "closed";
  }
  return "unknown";
}

struct Recorder::Impl {
  std::string dir;
  RecorderOptions options;
  std::unique_ptr<DatasetWriter> writer;
  std::unique_ptr<EstimatesWriter> estimates;
  std::string error;
  bool failed = false, closed = false;
  double first_stamp = 0, last_stamp = 0;
};

Recorder::Recorder(const std::string& dir, const RecorderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& r = *impl_;
  r.dir = dir;
  r.options = options;
  DatasetInfo info;
  info.name = options.name;
  if (info.name.empty()) {
    info.name = fs::path(dir).lexically_normal().filename().string();
    if (info.name.empty())
      info.name = fs::path(dir).lexically_normal().parent_path().filename().string();
    if (info.name.empty()) info.name = "recording";
  }
  info.description = options.description;
  info.created_by = options.created_by;
  info.joint_names = options.joint_names;
  info.has_right = options.has_right;
  info.has_depth = options.has_depth;
  info.has_tool_pose = options.has_tool_pose;
  if (options.overwrite) fs::remove_all(fs::path(dir) / "estimates");
  r.writer = std::make_unique<DatasetWriter>(dir, info, options.calibration_file,
                                             WriterOptions{.overwrite = options.overwrite});
  r.estimates = std::make_unique<EstimatesWriter>(
      (fs::path(dir) / "estimates").string(),
      EstimatesWriterOptions{.extended_pose_columns = true, .overwrite = options.overwrite});
}

Recorder::~Recorder() { close(); }

RecordStatus Recorder::record(const models::StereoFrame& images,
                              const RecordedFrame& frame) noexcept {
  Impl& r = *impl_;
  if (r.closed) return RecordStatus::kClosed;
  if (r.failed) return RecordStatus::kFailed;
  const std::int64_t k = r.writer->frameCount();
  try {
    // Everything that can be refused is checked before anything is written.
    for (const PoseEstimate& p : frame.poses) {
      if (!p.T_ref_obj.matrix().allFinite()) {
        throw std::invalid_argument("frame " + std::to_string(k) + ": pose of '" + p.object +
                                    "' is not finite");
      }
      if (p.ref != "left_camera" && p.ref != "world") {
        throw std::invalid_argument("frame " + std::to_string(k) + ": pose ref '" + p.ref +
                                    "' must be left_camera or world");
      }
    }
    for (const PointEstimate& p : frame.points) {
      if (p.name.empty()) {
        throw std::invalid_argument("frame " + std::to_string(k) + ": point without a name");
      }
    }
    r.writer->addFrame(frame.stamp_s, images, frame.joint_positions, frame.T_world_tool);
  } catch (const std::invalid_argument& e) {
    r.error = e.what();
    return RecordStatus::kRejected;
  } catch (const std::exception& e) {
    r.error = e.what();
    r.failed = true;
    return RecordStatus::kFailed;
  }
  try {
    if (k == 0) r.first_stamp = frame.stamp_s;
    r.last_stamp = frame.stamp_s;
    for (PoseEstimate p : frame.poses) {
      p.frame = k;
      if (p.object.empty()) p.object = r.options.tracked_object;
      r.estimates->addPose(p);
    }
    for (PointEstimate p : frame.points) {
      p.frame = k;
      r.estimates->addPoint(p);
    }
    for (const PoseSample& s : frame.truth_poses)
      r.writer->addGroundTruthPose(k, s.name, s.T_world_x);
    for (const PointSample& s : frame.truth_points)
      r.writer->addGroundTruthPoint(k, s.name, s.p_world_m);
  } catch (const std::exception& e) {
    // The frame line is written: a name that the format refuses is not recoverable
    // without losing consistency, so stop here.
    r.error = e.what();
    r.failed = true;
    return RecordStatus::kFailed;
  }
  return RecordStatus::kRecorded;
}

bool Recorder::close() noexcept {
  Impl& r = *impl_;
  if (r.closed) return !r.failed;
  r.closed = true;
  try {
    const std::int64_t n = r.writer->frameCount();
    r.writer->close();
    RunInfo info;
    info.dataset = r.dir;
    info.object = r.options.tracked_object;
    info.camera = r.options.camera;
    info.mode = "recorded";
    info.created_by = r.options.created_by;
    info.first_frame = 0;
    info.last_frame = n - 1;
    info.frames = n;
    info.dataset_duration_s = r.last_stamp - r.first_stamp;
    info.realtime_factor = 1.0;  // recorded live
    r.estimates->close(info);
  } catch (const std::exception& e) {
    r.error = e.what();
    r.failed = true;
    return false;
  }
  return !r.failed;
}

std::int64_t Recorder::framesRecorded() const { return impl_->writer->frameCount(); }
const std::string& Recorder::lastError() const { return impl_->error; }
const std::string& Recorder::dir() const { return impl_->dir; }

}  // namespace linework::datasets
