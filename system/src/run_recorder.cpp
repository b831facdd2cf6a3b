// The recording of a run (run_recorder.hpp).
#include "run_recorder.hpp"

#include <algorithm>
#include <filesystem>
#include <limits>
#include <sstream>

#include <linework/datasets/recorder.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/log.hpp>

#include "util.hpp"

namespace linework::system {
namespace {

using detail::exact;

// "no data yet" -> "no_data_yet" (one CSV token).
std::string token(std::string_view text) {
  std::string t(text);
  std::replace(t.begin(), t.end(), ' ', '_');
  return t;
}

std::vector<std::string> recordedJoints(const models::RobotModel& robot) {
  std::vector<std::string> names = robot.platformJointNames();
  for (const auto& n : robot.armJointNames()) names.push_back(n);
  return names;
}

}  // namespace

RunRecorder::RunRecorder(const SystemConfig::Record& rc, const models::RobotModel& robot,
                         RecordingTruth* truth)
    : truth_(truth),
      camera_("stereo_left"),
      tcp_(robot.tool.tcp_frame),
      tip_(robot.tool.held_object ? robot.tool.held_object->tip_frame : "") {
  datasets::RecorderOptions ro;
  ro.description = rc.description;
  ro.created_by = "linework run --record";
  ro.calibration_file = robot.stereo ? robot.stereo->calibration_path : "";
  ro.joint_names = recordedJoints(robot);
  ro.has_right = true;
  ro.has_tool_pose = true;
  ro.tracked_object = rc.object;
  ro.camera = camera_;
  recorder_ = std::make_unique<datasets::Recorder>(rc.dir, ro);  // throws runtime_error
  info_.dir = rc.dir;
  std::filesystem::create_directories(std::filesystem::path(rc.dir) / "movevf");
  movevf_log_.open(std::filesystem::path(rc.dir) / "movevf" / "points.csv");
  if (!movevf_log_) throw std::runtime_error(rc.dir + "/movevf/points.csv: cannot write");
  movevf_log_ << "move,t_s,frame,stamp_s,status,tip_left_u,tip_left_v,tail_left_u,tail_left_v,"
                 "tip_right_u,tip_right_v,tail_right_u,tail_right_v";
  if (truth_) movevf_log_ << ',' << truth_->movevfColumns();
  movevf_log_ << '\n';
  movevf_log_.flush();
}

RunRecorder::~RunRecorder() { close(); }

void RunRecorder::recordFind(const models::StereoFrame& frame, const std::string& hole,
                             const vision::FindResult& result, const models::RobotModel& believed) {
  datasets::RecordedFrame f;
  const std::vector<std::string> joints = recordedJoints(believed);
  f.joint_positions.resize(Eigen::Index(joints.size()));
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const auto it = believed.state.positions.find(joints[i]);
    f.joint_positions[Eigen::Index(i)] = it == believed.state.positions.end() ? 0.0 : it->second;
  }
  const models::Kinematics kin(believed);
  f.T_world_tool = kin.fkWorld(believed.state, believed.tool.tcp_frame);
  // The truth of now (nothing moves during Find, so also when the frame was taken).
  if (truth_) truth_->annotateFrame(camera_, tcp_, tip_, hole, f);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!recorder_) return;
  f.stamp_s = frame.stamp_s > last_stamp_s_ ? frame.stamp_s : last_stamp_s_ + 1e-6;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  datasets::PointEstimate pt;
  pt.name = hole;
  pt.ref = "world";
  pt.status = std::string(vision::toString(result.summary.status));
  pt.p_m = result.ok() ? result.centre_world.p_m : Eigen::Vector3d::Constant(nan);
  if (result.ok()) pt.covariance_m2 = result.centre_world.covariance_m2;
  f.points.push_back(pt);
  datasets::PoseEstimate pose;
  pose.object = hole;
  pose.ref = "world";
  pose.status = pt.status;
  if (result.ok() && result.hole_world.T_frame_obj.matrix().allFinite())
    pose.T_ref_obj = result.hole_world.T_frame_obj;
  pose.residual_px = result.centre_world.residual_px;
  f.poses.push_back(pose);
  const datasets::RecordStatus st = recorder_->record(frame, f);
  if (st == datasets::RecordStatus::kRecorded) {
    last_stamp_s_ = f.stamp_s;
  } else {
    info_.error = recorder_->lastError();
    if (st == datasets::RecordStatus::kRejected) ++info_.rejected;
    if (st == datasets::RecordStatus::kFailed) info_.ok = false;
    log::warn("system",
              "recording: frame " + std::string(datasets::toString(st)) + ": " + info_.error);
  }
  info_.frames = recorder_->framesRecorded();
}

void RunRecorder::beginMoveVF() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++movevf_moves_;
}

void RunRecorder::recordMoveVF(double t_s, models::DeviceStatus status,
                               const models::BoltImagePoints& p, const std::string& tip,
                               const std::string& hole) {
  const std::string truth = truth_ ? truth_->movevfValues(tip, hole) : "";
  std::lock_guard<std::mutex> lock(mutex_);
  if (!recorder_ || !movevf_log_) return;
  const bool ok = status == models::DeviceStatus::kOk;
  std::ostringstream row;
  row << movevf_moves_ << ',' << exact(t_s) << ',' << p.frame << ',' << exact(p.stamp_s) << ','
      << (ok ? std::string("ok") : token(models::toString(status)));
  for (const Eigen::Vector2d* px : {&p.tip_px[0], &p.tail_px[0], &p.tip_px[1], &p.tail_px[1]})
    row << ',' << (ok ? exact(px->x()) : "nan") << ',' << (ok ? exact(px->y()) : "nan");
  if (truth_) row << ',' << truth;
  movevf_log_ << row.str() << '\n';
  movevf_log_.flush();
  if (!movevf_log_) {
    info_.ok = false;
    info_.error = info_.dir + "/movevf/points.csv: write failed";
  } else {
    ++info_.movevf_samples;
  }
}

void RunRecorder::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!recorder_) return;
  if (!recorder_->close()) {
    info_.ok = false;
    info_.error = recorder_->lastError();
    log::error("system", "recording " + info_.dir + ": " + info_.error);
  }
  info_.frames = recorder_->framesRecorded();
  movevf_log_.close();
  recorder_.reset();
}

RecordingInfo RunRecorder::info() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return info_;
}

RecordedFeatures::RecordedFeatures(models::ServoFeatureSource& source, models::Clock& clock,
                                   RunRecorder& recorder, std::string tip, std::string hole)
    : source_(source),
      clock_(clock),
      recorder_(recorder),
      tip_(std::move(tip)),
      hole_(std::move(hole)) {}

models::DeviceStatus RecordedFeatures::measure(models::BoltImagePoints& points) {
  const models::DeviceStatus st = source_.measure(points);
  recorder_.recordMoveVF(clock_.now_s(), st, points, tip_, hole_);
  return st;
}

}  // namespace linework::system
