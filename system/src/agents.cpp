// The eight agents' handler tables and the AgentHost that runs them (system.hpp).
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <linework/agents/agent.hpp>
#include <linework/agents/bus_dispatcher.hpp>
#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/recorder.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/log.hpp>
#include <linework/servo/arm_controller.hpp>
#include <linework/servo/ik.hpp>
#include <linework/servo/move_fc.hpp>
#include <linework/servo/move_p.hpp>
#include <linework/servo/move_vf.hpp>
#include <linework/servo/pose_streamer.hpp>
#include <linework/servo/vehicle_controller.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/servo_features.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/system/system.hpp>
#include <linework/vision/find.hpp>
#include <linework/vision/overlay.hpp>
#include <linework/vision/pose_refinement.hpp>
#include <linework/vision/tracker_model.hpp>

#include "backend.hpp"
#include "pictures.hpp"
#include "util.hpp"

namespace linework::system {

using agents::Envelope;
using agents::Message;
using detail::exact;
using detail::fixed;
using detail::oneLine;
using tasks::CommandResult;

const std::vector<std::string>& agentNames() {
  static const std::vector<std::string> names = {
      "Man-machineInterface", "TaskPlanner",       "TaskTeachingEditor", "MotionPlanner",
      "ArmController",        "VehicleController", "VisionSystem",       "CGDisplay"};
  return names;
}

const std::vector<std::string>& hardwareAgentNames() {
  static const std::vector<std::string> names = {"ArmController", "VehicleController",
                                                 "VisionSystem", "CGDisplay"};
  return names;
}

tasks::CommandRegistry makeRegistry(const std::vector<std::string>& plugins) {
  tasks::CommandRegistry registry = tasks::CommandRegistry::withBuiltins();
  for (const auto& p : plugins) registry.loadPlugin(p);
  return registry;
}

tasks::SheetContext checkedContext(const std::string& robot_file, const std::string& scene_file) {
  tasks::SheetContext c = tasks::SheetContext::load(robot_file, scene_file);
  const auto kin = std::make_shared<const models::Kinematics>(*c.robot);
  const auto ik = std::make_shared<const servo::ArmIk>(*kin);
  const Eigen::VectorXd q_seed = kin->armPositions(c.robot->state);
  const Eigen::Isometry3d T_world_base = kin->worldBase(kin->platformPositions(c.robot->state));
  const auto robot = c.robot;
  const auto env = c.environment;
  c.reachable = [kin, ik, q_seed, T_world_base, robot, env](
                    const std::string&, const Eigen::Isometry3d& T_frame_tcp,
                    const std::string& frame) -> std::optional<std::string> {
    Eigen::Isometry3d T_world_frame = Eigen::Isometry3d::Identity();
    if (frame == "world") {
    } else if (env && env->hasFrame(frame)) {
      T_world_frame = env->worldPose(frame);
    } else if (kin->hasFrame(frame)) {
      T_world_frame = kin->fkWorld(robot->state, frame);
    } else {
      return "unknown frame '" + frame + "'";
    }
    Eigen::VectorXd q;
    const servo::IkSummary s =
        ik->solve(T_world_base.inverse() * T_world_frame * T_frame_tcp, q_seed, q);
    if (s.solved()) return std::nullopt;
    std::string why(servo::toString(s.status));
    if (*s.detail) why += std::string(" (") + s.detail + ")";
    return why;
  };
  return c;
}

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// ---------------------------------------------------------------------------------------
// Devices: the World's devices under the backend's mutex, and the model-only arm the
// MotionPlanner plans against (its "measured" position is the Robot DB's present state).

class LockedArm final : public models::Arm {
 public:
  LockedArm(SimBackend& b, models::Arm& arm) : b_(b), arm_(arm), names_(arm.jointNames()) {}
  int dof() const override { return int(names_.size()); }
  const std::vector<std::string>& jointNames() const override { return names_; }
  models::DeviceStatus read(models::ArmState& s) override {
    std::lock_guard<std::mutex> lock(b_.mutex);
    return arm_.read(s);
  }
  models::DeviceStatus commandPosition(const Eigen::VectorXd& q) override {
    std::lock_guard<std::mutex> lock(b_.mutex);
    return arm_.commandPosition(q);
  }
  std::string lastError() const override {
    std::lock_guard<std::mutex> lock(b_.mutex);
    return arm_.lastError();
  }

 private:
  SimBackend& b_;
  models::Arm& arm_;
  std::vector<std::string> names_;
};

class LockedFt final : public models::ForceTorqueSensor {
 public:
  LockedFt(SimBackend& b) : b_(b) {}
  models::DeviceStatus read(models::Wrench& w) override {
    std::lock_guard<std::mutex> lock(b_.mutex);
    return b_.world.forceTorque().read(w);
  }
  std::string lastError() const override {
    std::lock_guard<std::mutex> lock(b_.mutex);
    return b_.world.forceTorque().lastError();
  }

 private:
  SimBackend& b_;
};

class LockedFeatures final : public vision::ServoFeatureSource {
 public:
  /// Called after each measurement with the backend's mutex held (it may read the World,
  /// and must not lock the mutex again).
  using Observer = std::function<void(models::DeviceStatus, const vision::BoltImagePoints&)>;
  LockedFeatures(SimBackend& b, vision::ServoFeatureSource& f, Observer observer = {})
      : b_(b), f_(f), observer_(std::move(observer)) {}
  double tailOffset_m() const override { return f_.tailOffset_m(); }
  models::DeviceStatus measure(vision::BoltImagePoints& p) override {
    std::lock_guard<std::mutex> lock(b_.mutex);
    const models::DeviceStatus st = f_.measure(p);
    if (observer_) observer_(st, p);
    return st;
  }
  std::string lastError() const override { return f_.lastError(); }

 private:
  SimBackend& b_;
  vision::ServoFeatureSource& f_;
  Observer observer_;
};

class ModelArm final : public models::Arm {
 public:
  explicit ModelArm(const models::RobotModel& robot)
      : names_(robot.armJointNames()), kin_(robot), q_(kin_.armPositions(robot.state)) {}
  int dof() const override { return int(names_.size()); }
  const std::vector<std::string>& jointNames() const override { return names_; }
  models::DeviceStatus read(models::ArmState& s) override {
    s.position = q_;
    s.velocity = Eigen::VectorXd::Zero(q_.size());
    s.effort = Eigen::VectorXd::Zero(q_.size());
    return models::DeviceStatus::kOk;
  }
  models::DeviceStatus commandPosition(const Eigen::VectorXd&) override {
    return models::DeviceStatus::kInvalidInput;
  }
  std::string lastError() const override { return "the planner's model arm does not move"; }

 private:
  std::vector<std::string> names_;
  models::Kinematics kin_;
  Eigen::VectorXd q_;
};

// ---------------------------------------------------------------------------------------

void addValue(CommandResult& r, const std::string& key, const std::string& value) {
  r.values.emplace_back(key, value);
}
void addValue(CommandResult& r, const std::string& key, double value, int digits = 3) {
  r.values.emplace_back(key, fixed(value, digits));
}

CommandResult failure(const std::string& text) { return CommandResult::failure(oneLine(text)); }

}  // namespace

struct AgentHost::Impl {
  SystemConfig config;
  std::shared_ptr<agents::BusContext> context;
  std::unique_ptr<agents::Broker> broker;
  agents::BusEndpoints endpoints;
  tasks::CommandRegistry registry;
  models::RobotModel robot;
  models::Environment environment;
  std::unique_ptr<SimBackend> backend;
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  std::deque<std::promise<void>> ready;
  std::mutex counts_mutex;
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> counts;

  // Recording (system.hpp, "Recording"): used by the VisionSystem (Find frames) and the
  // ArmController (MoveVF points) threads, under record_mutex.
  mutable std::mutex record_mutex;
  std::unique_ptr<datasets::Recorder> recorder;
  RecordingInfo recording;
  double last_stamp_s = -1.0;
  std::ofstream movevf_log;
  int movevf_moves = 0;

  void openRecording();
  void closeRecording();
  /// One Find frame into the dataset; `be` locked inside.
  void recordFindFrame(const models::StereoFrame& frame, const std::string& hole,
                       const vision::FindResult& result, const Eigen::Isometry3d& T_world_left_true,
                       const models::RobotModel& believed);
  /// A MoveVF measurement (the backend's mutex is held by the caller).
  void recordMoveVF(models::DeviceStatus status, const vision::BoltImagePoints& p,
                    const std::string& tip, const std::string& hole);

  agents::AgentLink::Options linkOptions() const {
    agents::AgentLink::Options o;
    o.heartbeat_period_s = config.heartbeat_period_s;
    o.security = config.security;
    return o;
  }

  void runAgent(const std::string& name, std::promise<void>& ready);
  void loop(agents::Agent& agent);
};

namespace {

// The DBs of one agent and the handlers that keep them current.
struct AgentDbs {
  models::RobotModel robot;
  models::Environment env;
  tasks::SheetContext context;

  AgentDbs(const models::RobotModel& r, const models::Environment& e) : robot(r), env(e) {
    refresh();
  }
  void refresh() {
    context.robot = std::make_shared<const models::RobotModel>(robot);
    context.environment = std::make_shared<const models::Environment>(env);
  }
  Eigen::VectorXd platform() const {
    return models::Kinematics(robot).platformPositions(robot.state);
  }

  void serve(agents::Agent& agent) {
    agent.on("UpdateRobotDB", [this, &agent](const Envelope& e) {
      int n = 0;
      for (const auto& kv : e.message.fields) {
        const auto eq = kv.find('=');
        if (eq == std::string::npos)
          throw std::invalid_argument("expected joint=value, got '" + kv + "'");
        const std::string joint = kv.substr(0, eq);
        if (!robot.findJoint(joint))
          throw std::invalid_argument("no joint '" + joint + "' in the Robot DB");
        robot.state.positions[joint] = detail::toNumber(kv.substr(eq + 1), joint);
        ++n;
      }
      refresh();
      return Message{agent.name(), "UpdateRobotDB", {"updated", std::to_string(n)}};
    });
    agent.on("UpdateEnvironmentDB", [this, &agent](const Envelope& e) {
      if (e.message.fields.size() != 17)
        throw std::invalid_argument(
            "UpdateEnvironmentDB needs <feature>/<16 numbers T_world_feature>");
      const std::string& feature = e.message.fields[0];
      vision::FindResult r;
      r.summary.status = vision::TrackStatus::kOk;
      r.hole_world.T_frame_obj = detail::readPose(e.message.fields, 1, "UpdateEnvironmentDB");
      r.centre_world.p_m = r.hole_world.T_frame_obj.translation();
      const std::string what = vision::updateEnvironment(env, feature, r);
      refresh();
      return Message{agent.name(), "UpdateEnvironmentDB", {"updated", oneLine(what)}};
    });
  }
};

std::vector<std::string> robotStateFields(const models::RobotModel& robot,
                                          const std::vector<std::string>& joints) {
  std::vector<std::string> f;
  for (const auto& j : joints) {
    const auto it = robot.state.positions.find(j);
    f.push_back(j + "=" + exact(it == robot.state.positions.end() ? 0.0 : it->second));
  }
  return f;
}

// Fire-and-forget notifications (their acknowledgements come back as unsolicited
// messages, which the agent ignores).
void notify(agents::Agent& agent, const std::vector<std::string>& to, const std::string& command,
            const std::vector<std::string>& fields) {
  for (const auto& t : to) {
    if (t == agent.name()) continue;
    try {
      agent.link().send(t, Message{agent.name(), command, fields});
    } catch (const std::exception& e) {
      log::warn("system", agent.name() + ": cannot send " + command + " to " + t + ": " + e.what());
    }
  }
}

// The TaskPlanner's bus requests, made on the worker thread that runs
// tasks::TaskPlanner::execute(), carried out by the TaskPlanner's own thread, which owns
// the link (system.hpp, "Task control"). One request at a time (the planner is sequential).
class RelayDispatcher final : public tasks::CommandDispatcher {
 public:
  struct Job {
    std::string to;
    Message message;
    std::chrono::duration<double> timeout{0};
    const tasks::CancelToken* cancel = nullptr;
    bool only_if_alive = false;
    std::promise<agents::RequestResult> done;
  };

  RelayDispatcher(std::string self, const tasks::CommandRegistry& local)
      : self_(std::move(self)), local_(local) {}

  CommandResult dispatch(const tasks::CommandLine& line,
                         const tasks::CancelToken& cancel) override {
    if (line.agent == self_) return local_.run(line, cancel);  // Wait runs here
    // The line's fields as written (the receiver types them again).
    const agents::ParsedMessage parsed = agents::parseMessage(self_ + "/" + line.text);
    const Message command{self_, line.command,
                          parsed.ok ? parsed.message.fields : std::vector<std::string>{}};
    const agents::RequestResult r =
        request(line.agent, command, std::chrono::seconds(900), &cancel, false);
    switch (r.status) {
      case agents::RequestStatus::kOk:
        return agents::parseResult(r.result);
      case agents::RequestStatus::kCancelled:
        return CommandResult::aborted(r.reason);
      case agents::RequestStatus::kNoAck:
        return CommandResult::failure(r.reason + " (is the " + line.agent + " agent running?)");
      case agents::RequestStatus::kAgentLost:
        return CommandResult::failure("lost agent " + line.agent + ": " + r.reason);
      default:
        return CommandResult::failure(r.reason);
    }
  }

  /// From the worker thread: blocks until the TaskPlanner's thread has the result.
  agents::RequestResult request(const std::string& to, const Message& message,
                                std::chrono::duration<double> timeout,
                                const tasks::CancelToken* cancel, bool only_if_alive) {
    auto job = std::make_shared<Job>();
    job->to = to;
    job->message = message;
    job->timeout = timeout;
    job->cancel = cancel;
    job->only_if_alive = only_if_alive;
    std::future<agents::RequestResult> result = job->done.get_future();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(job);
    }
    return result.get();
  }

  /// From the TaskPlanner's thread: the next request to make, if any.
  std::shared_ptr<Job> next() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.empty()) return nullptr;
    auto job = queue_.front();
    queue_.pop_front();
    return job;
  }

 private:
  std::string self_;
  const tasks::CommandRegistry& local_;
  std::mutex mutex_;
  std::deque<std::shared_ptr<Job>> queue_;
};

// The request in flight of a RelayDispatcher, carried out on the link's thread: the same
// outcomes and texts as agents::AgentLink::request().
class RelayPump {
 public:
  RelayPump(agents::AgentLink& link, const agents::HeartbeatMonitor& monitor,
            RelayDispatcher& relay, double ack_timeout_s)
      : link_(link), monitor_(monitor), relay_(relay), ack_timeout_s_(ack_timeout_s) {}

  /// Starts the next request, checks deadlines, cancellation and heartbeats.
  void poll() {
    if (!job_) start();
    if (!job_) return;
    const auto now = Clock::now();
    agents::RequestResult r;
    if (!acked_ && now >= start_ + seconds(ack_timeout_s_)) {
      r.status = agents::RequestStatus::kNoAck;
      r.reason = "no acknowledgement from '" + job_->to + "' within " +
                 std::to_string(ack_timeout_s_) + " s";
    } else if (now >= start_ + seconds(job_->timeout.count())) {
      r.status = agents::RequestStatus::kTimeout;
      r.reason = "'" + job_->to + "' acknowledged " + job_->message.command +
                 " but sent no result within " + std::to_string(job_->timeout.count()) + " s";
    } else if (job_->cancel && job_->cancel->cancelled()) {
      try {
        link_.send(job_->to, Message{link_.name(), "Abort", {job_->message.command}});
      } catch (const std::exception&) {
        // Best effort, as AgentLink::request.
      }
      r.status = agents::RequestStatus::kCancelled;
      r.reason = job_->message.command + " on '" + job_->to + "' cancelled by " + link_.name();
    } else if (acked_ && monitor_.lost(job_->to)) {
      r.status = agents::RequestStatus::kAgentLost;
      r.reason = "agent '" + job_->to + "' stopped sending heartbeats (silent for more than " +
                 std::to_string(monitor_.lossThreshold_s()) + " s) while running " +
                 job_->message.command;
    } else {
      return;
    }
    finish(std::move(r));
  }

  /// A result, rejection or acknowledgement that came in outside a request().
  void onReply(const Envelope& e) {
    if (!job_ || e.id != id_) return;
    if (e.kind == agents::Kind::kAck && e.peer == job_->to) {
      acked_ = true;
    } else if (e.kind == agents::Kind::kReject) {
      agents::RequestResult r;
      r.status = agents::RequestStatus::kRejected;
      const agents::ParsedMessage p = agents::parseMessage(e.text);
      r.reason = p.ok && !p.message.fields.empty() ? p.message.fields.back() : e.text;
      finish(std::move(r));
    } else if (e.kind == agents::Kind::kResult && e.peer == job_->to) {
      agents::RequestResult r;
      r.status = agents::RequestStatus::kOk;
      r.result = e.message;
      finish(std::move(r));
    }
  }

 private:
  using Clock = std::chrono::steady_clock;
  static Clock::duration seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  void start() {
    job_ = relay_.next();
    if (!job_) return;
    acked_ = false;
    start_ = Clock::now();
    if (job_->only_if_alive && !monitor_.alive(job_->to)) {
      agents::RequestResult r;
      r.status = agents::RequestStatus::kNoAck;
      r.reason = "'" + job_->to + "' is not running";
      finish(std::move(r));
      return;
    }
    try {
      id_ = link_.send(job_->to, job_->message);
    } catch (const std::invalid_argument& ex) {
      agents::RequestResult r;
      r.status = agents::RequestStatus::kInvalid;
      r.reason = ex.what();
      finish(std::move(r));
    }
  }
  void finish(agents::RequestResult r) {
    job_->done.set_value(std::move(r));
    job_.reset();
  }

  agents::AgentLink& link_;
  const agents::HeartbeatMonitor& monitor_;
  RelayDispatcher& relay_;
  double ack_timeout_s_;
  std::shared_ptr<RelayDispatcher::Job> job_;
  std::uint64_t id_ = 0;
  bool acked_ = false;
  Clock::time_point start_;
};

void writeCsv(const std::string& path, const std::string& header,
              const std::vector<std::vector<double>>& rows) {
  std::ofstream out(path);
  out << "# " << header << "\n";
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) out << (i ? " " : "") << exact(r[i]);
    out << "\n";
  }
}

}  // namespace

namespace {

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

void AgentHost::Impl::openRecording() {
  const SystemConfig::Record& rc = config.record;
  datasets::RecorderOptions ro;
  ro.description = rc.description;
  ro.created_by = "linework run --record";
  ro.calibration_file = robot.stereo ? robot.stereo->calibration_path : "";
  ro.joint_names = recordedJoints(robot);
  ro.has_right = true;
  ro.has_tool_pose = true;
  ro.tracked_object = rc.object;
  ro.camera = "stereo_left";
  recorder = std::make_unique<datasets::Recorder>(rc.dir, ro);  // throws runtime_error
  recording.dir = rc.dir;
  std::filesystem::create_directories(std::filesystem::path(rc.dir) / "movevf");
  movevf_log.open(std::filesystem::path(rc.dir) / "movevf" / "points.csv");
  if (!movevf_log) throw std::runtime_error(rc.dir + "/movevf/points.csv: cannot write");
  movevf_log << "move,t_s,frame,stamp_s,status,tip_left_u,tip_left_v,tail_left_u,tail_left_v,"
                "tip_right_u,tip_right_v,tail_right_u,tail_right_v,true_tip_x,true_tip_y,"
                "true_tip_z,true_hole_x,true_hole_y,true_hole_z\n";
  movevf_log.flush();
}

void AgentHost::Impl::closeRecording() {
  std::lock_guard<std::mutex> lock(record_mutex);
  if (!recorder) return;
  if (!recorder->close()) {
    recording.ok = false;
    recording.error = recorder->lastError();
    log::error("system", "recording " + recording.dir + ": " + recording.error);
  }
  recording.frames = recorder->framesRecorded();
  movevf_log.close();
  recorder.reset();
}

void AgentHost::Impl::recordFindFrame(const models::StereoFrame& frame, const std::string& hole,
                                      const vision::FindResult& result,
                                      const Eigen::Isometry3d& T_world_left_true,
                                      const models::RobotModel& believed) {
  if (!recorder) return;
  datasets::RecordedFrame f;
  const std::vector<std::string> joints = recordedJoints(believed);
  f.joint_positions.resize(Eigen::Index(joints.size()));
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const auto it = believed.state.positions.find(joints[i]);
    f.joint_positions[Eigen::Index(i)] = it == believed.state.positions.end() ? 0.0 : it->second;
  }
  const models::Kinematics kin(believed);
  f.T_world_tool = kin.fkWorld(believed.state, believed.tool.tcp_frame);
  // Truth, as simulated now (nothing moves during Find, so also when the frame was rendered).
  {
    std::lock_guard<std::mutex> world_lock(backend->mutex);
    const auto truth = [&](const std::string& name) {
      try {
        f.truth_poses.push_back({0, name, backend->world.trueWorldPose(name)});
      } catch (const std::out_of_range&) {
        // A feature that is not a frame of the World (none in the bundled scenes).
      }
    };
    f.truth_poses.push_back({0, "stereo_left", T_world_left_true});
    for (const auto& o : backend->nominal_env.objects()) {
      truth(o.name);
      for (const auto& ft : o.features) truth(ft.name);
    }
    truth(believed.tool.tcp_frame);
    if (believed.tool.held_object) truth(believed.tool.held_object->tip_frame);
    f.truth_points.push_back({0, hole, backend->world.trueWorldPose(hole).translation()});
  }
  // The World's mutex is released first: recordMoveVF takes the two the other way round.
  std::lock_guard<std::mutex> lock(record_mutex);
  if (!recorder) return;
  f.stamp_s = frame.stamp_s > last_stamp_s ? frame.stamp_s : last_stamp_s + 1e-6;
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
  const datasets::RecordStatus st = recorder->record(frame, f);
  if (st == datasets::RecordStatus::kRecorded) {
    last_stamp_s = f.stamp_s;
  } else {
    recording.error = recorder->lastError();
    if (st == datasets::RecordStatus::kRejected) ++recording.rejected;
    if (st == datasets::RecordStatus::kFailed) recording.ok = false;
    log::warn("system",
              "recording: frame " + std::string(datasets::toString(st)) + ": " + recording.error);
  }
  recording.frames = recorder->framesRecorded();
}

void AgentHost::Impl::recordMoveVF(models::DeviceStatus status, const vision::BoltImagePoints& p,
                                   const std::string& tip, const std::string& hole) {
  std::lock_guard<std::mutex> lock(record_mutex);
  if (!recorder || !movevf_log) return;
  const bool ok = status == models::DeviceStatus::kOk;
  const Eigen::Vector3d t = backend->world.trueWorldPose(tip).translation();
  const Eigen::Vector3d h = backend->world.trueWorldPose(hole).translation();
  std::ostringstream row;
  row << movevf_moves << ',' << exact(backend->world.time_s()) << ',' << p.frame << ','
      << exact(p.stamp_s) << ',' << (ok ? std::string("ok") : token(models::toString(status)));
  for (const Eigen::Vector2d* px : {&p.tip_px[0], &p.tail_px[0], &p.tip_px[1], &p.tail_px[1]})
    row << ',' << (ok ? exact(px->x()) : "nan") << ',' << (ok ? exact(px->y()) : "nan");
  for (int i = 0; i < 3; ++i) row << ',' << exact(t[i]);
  for (int i = 0; i < 3; ++i) row << ',' << exact(h[i]);
  movevf_log << row.str() << '\n';
  movevf_log.flush();
  if (!movevf_log) {
    recording.ok = false;
    recording.error = recording.dir + "/movevf/points.csv: write failed";
  } else {
    ++recording.movevf_samples;
  }
}

void AgentHost::Impl::loop(agents::Agent& agent) {
  agent.unsolicited = [](const Envelope&) {};
  while (!stop.load()) {
    agent.runOnce(std::chrono::milliseconds(20));
    std::lock_guard<std::mutex> lock(counts_mutex);
    counts[agent.name()] = {agent.handled(), agent.rejected()};
  }
}

void AgentHost::Impl::runAgent(const std::string& name, std::promise<void>& ready) {
  try {
    agents::Agent agent(context, name, endpoints, linkOptions());
    tasks::CommandRegistry reg = registry;
    AgentDbs dbs(robot, environment);
    const std::string out = config.out_dir;
    const models::Kinematics nominal_kin(robot);
    const std::string tcp = robot.tool.tcp_frame;
    const std::string tip = robot.tool.held_object ? robot.tool.held_object->tip_frame : "";

    if (name == "TaskPlanner") {
      agents::HeartbeatMonitor monitor(context, endpoints, config.heartbeat_period_s,
                                       config.heartbeat_misses, config.security);
      RelayDispatcher relay(name, reg);
      RelayPump pump(agent.link(), monitor, relay, agents::AgentLink::Options{}.ack_timeout_s);
      agent.unsolicited = [&pump](const Envelope& e) { pump.onReply(e); };
      tasks::SheetContext ctx = checkedContext(config.robot_file, config.scene_file);
      tasks::TaskPlanner::Options popt;
      popt.task_db = config.task_db;
      // Reads the instructions; each task runs on a planner of its own (start_paused).
      const tasks::TaskPlanner reader(reg, ctx, relay, popt);
      const bool pictures = config.pictures && !out.empty();
      // Runs on the worker thread (the observer runs on execute()'s thread).
      const auto observer = [&](const tasks::CommandRecord& rec, bool finished) {
        if (!finished || !pictures || rec.status != tasks::CommandStatus::Succeeded) return;
        char label[64];
        std::snprintf(label, sizeof label, "view_%02zu_%s", rec.index + 1, rec.command.c_str());
        const auto r = relay.request("CGDisplay", Message{name, "Snapshot", {label}},
                                     std::chrono::seconds(60), nullptr, true);
        if (r.status != agents::RequestStatus::kOk)
          log::warn("system", "TaskPlanner: no picture from CGDisplay: " + r.reason);
      };
      // Task control (system.hpp). Everything below runs on this agent's thread.
      std::unique_ptr<tasks::TaskPlanner> running;
      tasks::CommandTable running_table;
      bool start_paused = false;     // Pause/Step while idle
      bool pause_requested = false;  // Pause/Step while running, until Resume
      const auto status = [&](const std::string& what) {
        std::vector<std::string> f = {what};
        if (!running || running->state() == tasks::PlannerState::Idle) {
          f.push_back("Idle");
          return f;
        }
        const bool paused = running->state() == tasks::PlannerState::Paused;
        f.push_back(paused ? "Paused" : pause_requested ? "Pausing" : "Running");
        const std::size_t i = running->currentIndex();
        f.push_back("task=" + running_table.task);
        f.push_back("index=" + std::to_string(i + 1));
        f.push_back("commands=" + std::to_string(running_table.commands.size()));
        if (i < running_table.commands.size()) {
          const tasks::CommandLine& c = running_table.commands[i];
          f.push_back("name=" + c.command);
          f.push_back("line=" + std::to_string(c.where.line));
          f.push_back("where=" + c.where.str());
        }
        return f;
      };
      agent.on("Status", [&](const Envelope&) {
        return Message{name, "Status", status("status")};
      });
      agent.on("Pause", [&](const Envelope&) {
        if (!running) {
          start_paused = true;
          return Message{name, "Pause", status("armed: the next task starts paused")};
        }
        const bool already = running->state() == tasks::PlannerState::Paused;
        running->pause();
        pause_requested = true;
        return Message{name, "Pause", status(already ? "paused" : "pausing")};
      });
      agent.on("Step", [&](const Envelope&) {
        if (!running) {
          start_paused = true;
          return Message{name, "Step", status("armed: the next task starts paused")};
        }
        const bool paused = running->state() == tasks::PlannerState::Paused;
        running->step();
        pause_requested = true;
        if (paused) {
          // Reply once the step has begun, so that Status right after says so.
          running->waitForState(tasks::PlannerState::Running, std::chrono::milliseconds(500));
        }
        return Message{name, "Step", status(paused ? "stepping" : "pausing")};
      });
      agent.on("Resume", [&](const Envelope&) {
        start_paused = false;
        if (!running) return Message{name, "Resume", status("not running")};
        running->resume();
        pause_requested = false;
        return Message{name, "Resume", status("resuming")};
      });
      agent.on("Abort", [&](const Envelope&) {
        start_paused = false;
        if (!running) return Message{name, "Abort", status("not running")};
        // The state as the Abort found it (the task may be over by the time of the reply).
        Message reply{name, "Abort", status("aborting")};
        running->abort();
        return reply;
      });
      agent.on("TaskInstruction", [&](const Envelope& e) {
        if (e.message.fields.empty() || e.message.fields[0].empty())
          throw std::invalid_argument("TaskInstruction needs a task name");
        const std::string task = e.message.fields[0];
        if (running)
          throw std::invalid_argument("task " + running_table.task +
                                      " is running; Abort it or wait for its end");
        tasks::CommandTable table;
        try {
          table = reader.receive("TaskInstruction", task);
        } catch (const models::ParseError& ex) {
          return agents::formatResult(name, "TaskInstruction",
                                      failure(std::string("bad task sheet: ") + ex.what()));
        } catch (const std::invalid_argument& ex) {
          return agents::formatResult(name, "TaskInstruction", failure(ex.what()));
        }
        // The table's agents must be up (their heartbeats heard).
        std::set<std::string> needed;
        for (const auto& c : table.commands)
          if (c.agent != name) needed.insert(c.agent);
        const auto deadline =
            std::chrono::steady_clock::now() + std::chrono::duration<double>(config.startup_wait_s);
        for (const auto& a : needed) {
          while (!monitor.alive(a) && std::chrono::steady_clock::now() < deadline)
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
          if (!monitor.alive(a)) {
            return agents::formatResult(
                name, "TaskInstruction",
                failure("agent " + a + " is not running (no heartbeat within " +
                        fixed(config.startup_wait_s, 1) + " s); task " + task + " not started"));
          }
        }
        tasks::TaskPlanner::Options o = popt;
        o.start_paused = start_paused;
        start_paused = false;
        pause_requested = o.start_paused;
        running = std::make_unique<tasks::TaskPlanner>(reg, ctx, relay, o);
        running->setObserver(observer);
        running_table = table;
        std::future<tasks::TaskReport> done = std::async(
            std::launch::async, [&planner = *running, &table] { return planner.execute(table); });
        // This thread keeps serving the bus: control commands (handled by nested turns of
        // the main loop; a second TaskInstruction is rejected above) and the relayed
        // requests of the worker.
        bool stopping = false;
        while (done.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
          agent.runOnce(std::chrono::milliseconds(5));
          pump.poll();
          {
            std::lock_guard<std::mutex> lock(counts_mutex);
            counts[agent.name()] = {agent.handled(), agent.rejected()};
          }
          if (stop.load() && !stopping) {
            running->abort();
            stopping = true;
          }
        }
        tasks::TaskReport report;
        try {
          report = done.get();
        } catch (...) {
          running.reset();
          throw;
        }
        running.reset();
        pause_requested = false;
        log::info("system", "task " + task + ": " + tasks::toString(report.status) +
                                (report.message.empty() ? "" : " (" + report.message + ")"));
        return agents::formatResult(name, "TaskInstruction", encodeTaskReport(report));
      });
      ready.set_value();
      while (!stop.load()) {
        agent.runOnce(std::chrono::milliseconds(20));
        pump.poll();
        std::lock_guard<std::mutex> lock(counts_mutex);
        counts[agent.name()] = {agent.handled(), agent.rejected()};
      }
      return;
    }

    if (name == "TaskTeachingEditor") {
      tasks::SheetContext ctx = checkedContext(config.robot_file, config.scene_file);
      agent.on("ListTasks", [&](const Envelope&) {
        Message m{name, "ListTasks", {}};
        for (const auto& t : tasks::TaskDb(config.task_db).list()) m.fields.push_back(t.name);
        return m;
      });
      agent.on("CheckTask", [&](const Envelope& e) {
        if (e.message.fields.empty()) throw std::invalid_argument("CheckTask needs a task name");
        const auto path = tasks::TaskDb(config.task_db).sheetPath(e.message.fields[0]);
        const auto table = tasks::readCommandTable(path, reg, ctx);
        return Message{name,
                       "CheckTask",
                       {table.ok() ? "ok" : "errors", std::to_string(table.commands.size()),
                        oneLine(table.diagnosticsText())}};
      });
      ready.set_value();
      loop(agent);
      return;
    }

    if (name == "MotionPlanner") {
      agents::HeartbeatMonitor monitor(context, endpoints, config.heartbeat_period_s,
                                       config.heartbeat_misses, config.security);
      dbs.serve(agent);
      const auto moveP = [&](const tasks::CommandLine& line, const tasks::CancelToken&) {
        servo::MovePRequest req;
        req.instruction_frame = line.word("frame");
        req.T_frame_target = line.pose("target");
        req.motion.velocity_cmps = line.number("velocity") * 100.0;
        req.motion.angular_velocity_degps = line.number("angular_velocity") / kDeg;
        req.motion.sampling_ms = line.number("sampling_time") * 1e3;
        req.q_platform = dbs.platform();
        const servo::MoveP planner(dbs.robot, dbs.env);
        ModelArm model_arm(dbs.robot);
        servo::ArmController model_ctl(dbs.robot, model_arm);
        const servo::MovePPlan plan = planner.plan(req, model_ctl);
        if (!plan.ok()) return failure("MotionPlanner: " + plan.message);
        std::vector<std::string> f = {req.instruction_frame, tcp};
        detail::appendPose(f, req.T_frame_target);
        f.push_back(exact(req.motion.velocity_cmps));
        f.push_back(exact(req.motion.angular_velocity_degps));
        f.push_back(exact(req.motion.sampling_ms));
        detail::appendPose(f, plan.T_base_goal);
        const auto r = agent.link().request("ArmController", Message{name, "ControlMoveP", f},
                                            std::chrono::seconds(600), &monitor);
        if (r.status == agents::RequestStatus::kAgentLost)
          return failure("lost agent ArmController during ControlMoveP: " + r.reason);
        if (r.status != agents::RequestStatus::kOk)
          return failure("ControlMoveP to ArmController: " + r.reason);
        CommandResult res = agents::parseResult(r.result);
        res.values.insert(res.values.begin(),
                          {"planned_duration_s", fixed(plan.trajectory.duration(), 3)});
        return res;
      };
      reg.bind("MoveP", moveP);
      agents::serveCommands(agent, reg, dbs.context);
      agent.on("TrajectoryMoveP", [&](const Envelope& e) {
        const auto table =
            tasks::buildCommandTable("MoveP/" + agents::joinFields(e.message.fields),
                                     "<message from " + e.peer + ">", reg, dbs.context);
        if (!table.ok() || table.commands.size() != 1)
          return agents::formatResult(name, "TrajectoryMoveP", failure(table.diagnosticsText()));
        return agents::formatResult(name, "TrajectoryMoveP",
                                    moveP(table.commands.front(), tasks::CancelToken()));
      });
      ready.set_value();
      loop(agent);
      return;
    }

    // Hardware agents.
    SimBackend& be = *backend;
    dbs.serve(agent);
    const std::vector<std::string> others = {"MotionPlanner", "ArmController", "VisionSystem",
                                             "CGDisplay", "VehicleController"};

    if (name == "ArmController") {
      LockedArm arm(be, be.world.arm());
      LockedFt ft(be);
      servo::ArmController ctl(dbs.robot, arm);
      const auto arm_joints = dbs.robot.armJointNames();
      int period_count = 0;
      const auto publishState = [&] {
        if (++period_count % 10 != 0) return;
        std::vector<std::string> f;
        {
          std::lock_guard<std::mutex> lock(be.mutex);
          f.push_back(exact(be.world.time_s()));
        }
        for (int i = 0; i < ctl.measured().position.size(); ++i)
          f.push_back(exact(ctl.measured().position[i]));
        agent.link().publish("robot_state", Message{name, "RobotState", f});
      };
      const auto afterMotion = [&] {
        ctl.readNow();
        ctl.storeState(dbs.robot);
        dbs.refresh();
        notify(agent, others, "UpdateRobotDB", robotStateFields(dbs.robot, arm_joints));
      };
      const auto T_base_world = [&] {
        return dbs.context.robot ? models::Kinematics(dbs.robot).worldBase(dbs.platform()).inverse()
                                 : Eigen::Isometry3d::Identity();
      };
      // Truth: the true tip against where the tip should be, on the TRUE frame.
      const auto trueFrame = [&](const std::string& frame) {
        return frame == "world" ? Eigen::Isometry3d::Identity() : be.truePose(frame);
      };

      // Holes as the last successful MoveVF left them (T_world_hole), for MoveFC.
      std::map<std::string, Eigen::Isometry3d> aligned_holes;
      agent.on("ControlMoveP", [&](const Envelope& e) {
        aligned_holes.clear();  // the arm moves away from where MoveVF left it
        const auto& f = e.message.fields;
        if (f.size() != 37)
          throw std::invalid_argument("ControlMoveP needs 37 fields, got " +
                                      std::to_string(f.size()));
        servo::MovePRequest req;
        req.instruction_frame = f[0];
        req.robot_frame = f[1];
        req.T_frame_target = detail::readPose(f, 2, "ControlMoveP target");
        req.motion.velocity_cmps = detail::toNumber(f[18], "velocity");
        req.motion.angular_velocity_degps = detail::toNumber(f[19], "angular velocity");
        req.motion.sampling_ms = detail::toNumber(f[20], "sampling");
        const Eigen::Isometry3d T_goal_planner = detail::readPose(f, 21, "ControlMoveP goal");
        req.q_platform = dbs.platform();
        const servo::MoveP movep(dbs.robot, dbs.env);
        const servo::MovePPlan plan = movep.plan(req, ctl);
        if (!plan.ok()) return agents::formatResult(name, "ControlMoveP", failure(plan.message));
        const double dp = (plan.T_base_goal.translation() - T_goal_planner.translation()).norm();
        const double dr =
            Eigen::AngleAxisd(plan.T_base_goal.linear().transpose() * T_goal_planner.linear())
                .angle();
        if (dp > 1e-6 || dr > 1e-6) {
          return agents::formatResult(
              name, "ControlMoveP",
              failure("the MotionPlanner's goal and the ArmController's differ by " +
                      fixed(dp * 1e3, 4) + " mm, " + fixed(dr / kDeg, 4) +
                      " deg: their Environment DBs are out of step"));
        }
        log::info("system", name + ": ControlMoveP: executing a " +
                                fixed(plan.trajectory.duration(), 3) + " s move");
        const servo::MovePSummary s = movep.execute(plan, ctl, [&] {
          be.step(10);
          publishState();
          return !stop.load();
        });
        afterMotion();
        CommandResult r;
        // Not settled is a failure: the arm did not reach the goal (e.g. the bolt touched).
        r.status = s.status == servo::MovePStatus::kDone ? tasks::CommandStatus::Succeeded
                                                         : tasks::CommandStatus::Failed;
        r.message = oneLine(s.report());
        // True error: the true TCP and tip against the commanded pose on the TRUE frame.
        const Eigen::Isometry3d T_world_target =
            trueFrame(req.instruction_frame) * req.T_frame_target;
        const Eigen::Isometry3d T_tcp_tip =
            nominal_kin.fk(nominal_kin.armPositions(dbs.robot.state), tcp).inverse() *
            nominal_kin.fk(nominal_kin.armPositions(dbs.robot.state), tip);
        const Eigen::Isometry3d T_world_tip_goal = T_world_target * T_tcp_tip;
        const Eigen::Isometry3d T_world_tip = be.truePose(tip);
        const Eigen::Isometry3d T_world_tcp = be.truePose(tcp);
        addValue(r, "path_length_mm", 1e3 * s.path_length_m, 2);
        addValue(r, "model_final_error_mm", 1e3 * s.tracking.final_position_error_m, 4);
        addValue(r, "true_tcp_error_mm",
                 1e3 * (T_world_tcp.translation() - T_world_target.translation()).norm(), 3);
        addValue(r, "true_tip_error_mm",
                 1e3 * (T_world_tip.translation() - T_world_tip_goal.translation()).norm(), 3);
        addValue(
            r, "true_tip_error_deg",
            detail::angleBetween(T_world_tip.linear().col(2), T_world_tip_goal.linear().col(2)) /
                kDeg,
            3);
        return agents::formatResult(name, "ControlMoveP", r);
      });

      reg.bind("MoveVF", [&](const tasks::CommandLine& line, const tasks::CancelToken& cancel) {
        const std::string hole = line.word("target");
        servo::PoseStreamerOptions so;
        so.period_s = 0.02;  // one camera frame
        so.max_linear_mps = line.number("max_velocity");
        so.max_angular_radps = line.number("max_angular_velocity");
        servo::PoseStreamer streamer(dbs.robot, arm, tip, so);
        if (streamer.start() != servo::StreamStatus::kOk)
          return failure("MoveVF: cannot start the arm stream: " + streamer.lastError());
        sim::SimBoltFeaturesOptions fo;
        fo.tip_frame = tip;
        fo.seed = be.perturbation.seed;
        fo.latency_frames = be.perturbation.sensors.latency_frames;
        sim::SimBoltFeatures sim_features(
            be.world, sim::simCameraSetup(be.nominal_rig, be.perturbation, dbs.robot.stereo->frame),
            fo);
        LockedFeatures::Observer record_points;
        if (recorder) {
          {
            std::lock_guard<std::mutex> lock(record_mutex);
            ++movevf_moves;
          }
          record_points = [this, tip, hole](models::DeviceStatus st,
                                            const vision::BoltImagePoints& p) {
            recordMoveVF(st, p, tip, hole);
          };
        }
        LockedFeatures features(be, sim_features, record_points);
        const models::Kinematics kin(dbs.robot);
        const Eigen::Isometry3d T_bw = T_base_world();
        servo::MoveVFRequest req;
        req.T_base_left = T_bw * kin.fkWorld(dbs.robot.state, dbs.robot.stereo->frame);
        req.T_left_hole = req.T_base_left.inverse() * T_bw * dbs.env.worldPose(hole);
        req.gain.law =
            line.word("gain") == "Adaptive" ? servo::GainLaw::kAdaptive : servo::GainLaw::kConstant;
        req.gain.lambda_0 = line.number("lambda_0");
        req.gain.lambda_inf = line.number("lambda_inf");
        req.gain.lambda_slope_0 = line.number("lambda_slope_0");
        req.filter_time_constant_s = line.number("filter");
        req.tolerance_px = line.number("tolerance");
        req.hold_frames = int(std::lround(line.number("hold_frames")));
        req.approach_m = line.number("approach");
        req.timeout_s = line.number("timeout");
        req.max_velocity_mps = line.number("max_velocity");
        req.max_angular_velocity_radps = line.number("max_angular_velocity");
        sim::HoleMeasurement ideal_input;  // for the true_input_* figures below
        {
          sim::HoleMeasurementOptions ideal;
          ideal.position_sigma_px = 0.0;
          ideal.rotation_sigma_rad = 0.0;
          std::lock_guard<std::mutex> lock(be.mutex);
          ideal_input = sim::measureHoleForServo(be.world, sim_features.setup(), hole, ideal);
        }
        const servo::MoveVF vf(be.nominal_rig);
        const servo::MoveVFSummary s = vf.run(req, streamer, features, [&] {
          be.step(20);
          publishState();
          return !stop.load() && !cancel.cancelled();
        });
        afterMotion();
        CommandResult r;
        r.status = s.ok() ? tasks::CommandStatus::Succeeded : tasks::CommandStatus::Failed;
        r.message = oneLine("MoveVF " + std::string(servo::toString(s.status)) + ": " + s.report());
        if (s.ok()) {
          // Aligned: the images say the tip is on the hole axis, approach_m before the entry.
          // That relative measurement does not carry the mount error of Find's world pose
          // (it keeps Find's own image error, true_input_* below), so the hole is re-placed
          // there (axis = the tip's z) for MoveFC, and the Environment DBs are updated with
          // it (UpdateEnvironmentDB).
          const models::Kinematics k(dbs.robot);
          const Eigen::Isometry3d T_world_tip_model = k.fkWorld(dbs.robot.state, tip);
          Eigen::Isometry3d T_world_hole_vf = T_world_tip_model;
          T_world_hole_vf.translation() = T_world_tip_model * Eigen::Vector3d(0, 0, req.approach_m);
          const Eigen::Isometry3d T_world_hole_db = dbs.env.worldPose(hole);
          addValue(r, "hole_update_mm",
                   1e3 * (T_world_hole_vf.translation() - T_world_hole_db.translation()).norm(), 2);
          aligned_holes[hole] = T_world_hole_vf;
          std::vector<std::string> f = {hole};
          detail::appendPose(f, T_world_hole_vf);
          notify(agent, {"MotionPlanner", "VisionSystem", "CGDisplay"}, "UpdateEnvironmentDB", f);
        }
        const Eigen::Isometry3d T_world_hole = be.truePose(hole);
        const Eigen::Isometry3d T_hole_tip = T_world_hole.inverse() * be.truePose(tip);
        const Eigen::Vector3d p = T_hole_tip.translation();
        addValue(r, "iterations", double(s.iterations), 0);
        addValue(r, "final_error_px", s.final_error_px, 3);
        addValue(r, "true_axis_distance_mm", 1e3 * std::hypot(p.x(), p.y()), 3);
        addValue(r, "true_axis_angle_deg",
                 detail::angleBetween(T_hole_tip.linear().col(2), Eigen::Vector3d::UnitZ()) / kDeg,
                 3);
        addValue(r, "true_standoff_mm", -1e3 * p.z(), 3);
        // MoveVF's input against the truth: T_left_hole (Find's, through the Environment
        // DB) against the hole as a perfect Find would measure it in the BELIEVED left
        // camera (the true entry centre and axis projected into the true cameras and
        // triangulated with the believed rig, no noise: sim::measureHoleForServo). The
        // servo puts the tip on its input's axis in that believed space, so these are the
        // part of the true_* errors above that no servoing can remove: depth is signed
        // along the line of sight (+: farther), where 0.1 px of disparity is 1.5 mm.
        {
          const sim::HoleMeasurement& m = ideal_input;
          if (m.ok) {
            const Eigen::Vector3d d = req.T_left_hole.translation() - m.T_left_hole.translation();
            const Eigen::Vector3d los = m.T_left_hole.translation().normalized();
            addValue(r, "true_input_error_mm", 1e3 * d.norm(), 3);
            addValue(r, "true_input_depth_error_mm", 1e3 * d.dot(los), 3);
            addValue(r, "true_input_axis_error_deg",
                     detail::angleBetween(req.T_left_hole.linear().col(2),
                                          m.T_left_hole.linear().col(2)) /
                         kDeg,
                     3);
          }
        }
        if (!out.empty()) {
          std::vector<std::vector<double>> rows;
          for (const auto& h : s.history) rows.push_back({h.t_s, h.error_px});
          writeCsv(out + "/movevf.dat", "t_s error_px (MoveVF image error, RMS of 8 coordinates)",
                   rows);
        }
        return r;
      });

      reg.bind("MoveFC", [&](const tasks::CommandLine& line, const tasks::CancelToken& cancel) {
        const std::string hole = line.word("target");
        servo::PoseStreamerOptions so;
        so.period_s = 0.002;
        servo::PoseStreamer streamer(dbs.robot, arm, tip, so);
        if (streamer.start() != servo::StreamStatus::kOk)
          return failure("MoveFC: cannot start the arm stream: " + streamer.lastError());
        servo::MoveFCRequest req;
        const auto aligned = aligned_holes.find(hole);
        req.T_base_hole =
            T_base_world() *
            (aligned != aligned_holes.end() ? aligned->second : dbs.env.worldPose(hole));
        req.force_N = line.number("force");
        req.depth_m = line.number("depth");
        req.force_limit_N = line.number("force_limit");
        req.spiral_pitch_m = line.number("spiral_pitch");
        req.spiral_radius_m = line.number("spiral_radius");
        req.spiral_speed_mps = line.number("spiral_speed");
        req.timeout_s = line.number("timeout");
        req.mass_kg = line.number("mass");
        req.damping_ratio = line.number("damping_ratio");
        req.lateral_stiffness_Npm = line.number("lateral_stiffness");
        req.tilt_stiffness_Nmprad = line.number("tilt_stiffness");
        req.force_filter_hz = line.number("force_filter");
        const servo::MoveFC fc(dbs.robot);
        double true_peak_N = 0.0;
        const servo::MoveFCSummary s = fc.run(req, streamer, ft, [&] {
          be.step(2);
          {
            std::lock_guard<std::mutex> lock(be.mutex);
            true_peak_N = std::max(true_peak_N, be.world.trueBoltContactWrench().force_N.norm());
          }
          publishState();
          return !stop.load() && !cancel.cancelled();
        });
        afterMotion();
        CommandResult r;
        r.status = s.ok() ? tasks::CommandStatus::Succeeded : tasks::CommandStatus::Failed;
        r.message = oneLine("MoveFC " + std::string(servo::toString(s.status)) + ": " + s.report());
        const Eigen::Isometry3d T_hole_tip = be.truePose(hole).inverse() * be.truePose(tip);
        addValue(r, "true_depth_mm", 1e3 * T_hole_tip.translation().z(), 3);
        addValue(r, "model_depth_mm", 1e3 * s.depth_m, 3);
        addValue(r, "peak_force_N", s.peak_force_N, 3);
        addValue(r, "true_peak_contact_force_N", true_peak_N, 3);
        addValue(r, "searched", s.searched ? "true" : "false");
        if (!out.empty()) {
          std::vector<std::vector<double>> rows;
          for (const auto& h : s.history)
            rows.push_back({h.t_s, 1e3 * h.depth_m, h.axial_force_N, h.lateral_force_N});
          writeCsv(out + "/movefc.dat", "t_s depth_mm axial_force_N lateral_force_N (MoveFC)",
                   rows);
        }
        return r;
      });

      reg.bind("Gripper", [&](const tasks::CommandLine& line, const tasks::CancelToken&) {
        CommandResult r = CommandResult::success(
            "simulated gripper: " + line.word("action") +
            " acknowledged (the simulation holds the bolt fixed in the gripper)");
        addValue(r, "action", line.word("action"));
        return r;
      });
      agents::serveCommands(agent, reg, dbs.context);
      ready.set_value();
      loop(agent);
      return;
    }

    if (name == "VehicleController") {
      LockedArm platform(be, be.world.platform());
      servo::VehicleController vc(dbs.robot, platform);
      reg.bind("MoveVehicle", [&](const tasks::CommandLine& line,
                                  const tasks::CancelToken& cancel) {
        const models::Kinematics kin(dbs.robot);
        Eigen::VectorXd q = kin.platformPositions(dbs.robot.state);
        const auto& names = kin.platformJointNames();
        for (const auto& [joint, value] : line.field("joints").joints) {
          const auto it = std::find(names.begin(), names.end(), joint);
          if (it == names.end()) return failure("no platform joint '" + joint + "'");
          q[it - names.begin()] = value;
        }
        std::string why;
        if (!vc.moveTo(q, 0.01, &why)) return failure("MoveVehicle refused: " + why);
        const servo::ControlStatus st = vc.run([&] {
          be.step(10);
          return !stop.load() && !cancel.cancelled();
        });
        vc.readNow();
        vc.storeState(dbs.robot);
        dbs.refresh();
        notify(agent, others, "UpdateRobotDB", robotStateFields(dbs.robot, names));
        if (st != servo::ControlStatus::kDone)
          return failure("MoveVehicle: " + std::string(servo::toString(st)) + " " + vc.lastError());
        CommandResult r = CommandResult::success(oneLine(vc.tracking().report(vc.jointNames())));
        addValue(r, "duration_s", vc.tracking().duration_s, 3);
        return r;
      });
      agents::serveCommands(agent, reg, dbs.context);
      ready.set_value();
      loop(agent);
      return;
    }

    if (name == "VisionSystem") {
      std::unique_ptr<sim::Renderer> renderer;
      std::unique_ptr<sim::SimStereoCamera> camera;
      {
        std::lock_guard<std::mutex> lock(be.mutex);
        sim::RendererOptions ro;
        ro.max_width_px = 2048;  // a supersampled (x2) ideal render with the lens's margin
        ro.max_height_px = 2048;
        renderer = std::make_unique<sim::Renderer>(be.world, ro);
        sim::SimStereoCameraOptions base;
        base.seed = be.perturbation.seed;
        camera = std::make_unique<sim::SimStereoCamera>(
            be.world, *renderer,
            sim::simCameraSetup(be.nominal_rig, be.perturbation, dbs.robot.stereo->frame),
            sim::simCameraOptions(be.perturbation, base));
      }
      // The tracker models of the objects that own holes, written once per agent (the
      // tracker reads .cao files): Find takes a hole's axis from its object's refined pose.
      std::map<std::string, std::string> tracker_models;
      const std::filesystem::path model_dir =
          std::filesystem::temp_directory_path() /
          ("linework-vision-" + std::to_string(::getpid()) + "-" +
           std::to_string(reinterpret_cast<std::uintptr_t>(&tracker_models)));
      const auto trackerModel = [&](const std::string& object) -> const std::string& {
        auto it = tracker_models.find(object);
        if (it != tracker_models.end()) return it->second;
        std::filesystem::create_directories(model_dir);
        const std::string path = (model_dir / (object + ".cao")).string();
        models::writeCao(path, vision::assemblyTrackerModel(dbs.env, object));
        return tracker_models.emplace(object, path).first->second;
      };
      struct RemoveModels {
        std::filesystem::path dir;
        ~RemoveModels() {
          std::error_code ec;
          std::filesystem::remove_all(dir, ec);
        }
      } remove_models{model_dir};
      // --record: one dataset frame per stereo frame Find grabbed (system.hpp, "Recording").
      const auto recordFrame = [&](const models::StereoFrame& frame, const std::string& hole,
                                   const vision::FindResult& result) {
        if (!recorder) return;
        Eigen::Isometry3d T_world_left_true;
        {
          std::lock_guard<std::mutex> lock(be.mutex);
          T_world_left_true = camera->trueWorldPoseLeft();
        }
        recordFindFrame(frame, hole, result, T_world_left_true, dbs.robot);
      };
      reg.bind("Find", [&](const tasks::CommandLine& line, const tasks::CancelToken&) {
        if (line.word("kind") != "Hole")
          return failure("Find/" + line.word("kind") +
                         ": the simulated vision system finds holes only");
        const std::string hole = line.word("target");
        models::StereoFrame frame;
        models::DeviceStatus st = models::DeviceStatus::kNoData;
        Eigen::Isometry3d T_world_left_true;
        for (int attempt = 0; attempt < 8 && st != models::DeviceStatus::kOk; ++attempt) {
          std::lock_guard<std::mutex> lock(be.mutex);
          st = camera->grab(frame);
          T_world_left_true = camera->trueWorldPoseLeft();
        }
        if (st != models::DeviceStatus::kOk)
          return failure("Find: no stereo frame: " + camera->lastError());
        const models::Kinematics kin(dbs.robot);
        const Eigen::Isometry3d T_world_left =
            kin.fkWorld(dbs.robot.state, dbs.robot.stereo->frame);
        const Eigen::Isometry3d T_world_hole_true = be.truePose(hole);
        vision::FindResult result;
        std::string object_report;
        if (line.word("mode") == "Auto") {
          // The object that owns the hole (the crossarm) is measured first on the same
          // frame (pose_refinement.hpp), from its Environment DB pose; Find then takes the
          // hole's axis from it. Refused, Find keeps the Environment DB's axis.
          const models::Object* owner = nullptr;
          std::optional<vision::WorldPoseRefinementResult> object;
          if (dbs.env.findFeature(hole, &owner) && owner) {
            static const vision::PoseRefinementOptions refinement;
            object = vision::refineObjectPoseInWorld(be.nominal_rig, frame,
                                                     trackerModel(owner->name), T_world_left,
                                                     dbs.env.worldPose(owner->name), refinement);
            object_report = owner->name + " " + object->summary.report();
          }
          result =
              vision::findHole(be.nominal_rig, frame.left, frame.right, dbs.env, hole, T_world_left,
                               {}, object && object->ok() ? &object->pose : nullptr);
        } else {
          // The simulated operator clicks the hole centre he sees, to the nearest pixel.
          const Eigen::Vector3d c_left =
              T_world_left_true.inverse() * T_world_hole_true.translation();
          const auto pl = be.true_rig.left.project(c_left);
          const auto pr = be.true_rig.right.project(be.true_rig.T_right_left() * c_left);
          if (!pl || !pr) return failure("Find: the hole is not in view of both cameras");
          result =
              vision::findHoleManual(be.nominal_rig, pl->array().round().matrix(),
                                     pr->array().round().matrix(), dbs.env, hole, T_world_left);
        }
        recordFrame(frame, hole, result);
        if (!result.ok())
          return failure("Find " + hole + ": " + result.summary.message +
                         (object_report.empty() ? "" : "; " + object_report));
        const double error_mm =
            1e3 * (result.centre_world.p_m - T_world_hole_true.translation()).norm();
        const Eigen::Vector3d db_before = dbs.env.worldPose(hole).translation();
        const std::string what = vision::updateEnvironment(dbs.env, hole, result);
        dbs.refresh();
        std::vector<std::string> f = {hole};
        detail::appendPose(f, dbs.env.worldPose(hole));
        notify(agent, {"MotionPlanner", "ArmController", "CGDisplay"}, "UpdateEnvironmentDB", f);
        agent.link().publish("tracked_pose", Message{name, "TrackedPose", f});
        if (!out.empty() && config.pictures) {
          const models::Feature* feat = dbs.env.findFeature(hole);
          writeFindPictures(out, frame.left, be.nominal_rig.left, result,
                            feat ? feat->diameter_m : 0.018);
        }
        CommandResult r = CommandResult::success(
            oneLine(result.summary.report() + "; " +
                    (object_report.empty() ? "" : object_report + "; ") + what));
        const Eigen::Vector3d sd = result.centre_world.covariance_m2.diagonal().cwiseSqrt();
        addValue(r, "mode", line.word("mode"));
        addValue(r, "true_axis_error_deg",
                 detail::angleBetween(result.hole_world.T_frame_obj.linear().col(2),
                                      T_world_hole_true.linear().col(2)) /
                     kDeg,
                 3);
        addValue(r, "error_mm", error_mm, 3);
        addValue(r, "sigma_mm", 1e3 * sd.norm(), 3);
        addValue(r, "db_correction_mm", 1e3 * (result.centre_world.p_m - db_before).norm(), 2);
        addValue(r, "residual_px", result.centre_world.residual_px, 3);
        addValue(r, "left_px",
                 fixed(result.summary.left.measured_px.x(), 2) + "," +
                     fixed(result.summary.left.measured_px.y(), 2));
        return r;
      });
      agents::serveCommands(agent, reg, dbs.context);
      ready.set_value();
      loop(agent);
      std::lock_guard<std::mutex> lock(be.mutex);
      camera.reset();
      renderer.reset();
      return;
    }

    if (name == "CGDisplay") {
      std::unique_ptr<sim::Renderer> renderer;
      {
        std::lock_guard<std::mutex> lock(be.mutex);
        sim::RendererOptions ro;
        ro.max_width_px = 800;
        ro.max_height_px = 600;
        renderer = std::make_unique<sim::Renderer>(be.world, ro);
      }
      std::vector<double> last_state;
      agent.link().subscribe("robot_state");
      agent.on("Snapshot", [&](const Envelope& e) {
        if (e.message.fields.empty() || !agents::isValidName(e.message.fields[0]))
          throw std::invalid_argument("Snapshot needs a picture name (letters, digits, - _ .)");
        if (out.empty()) return Message{name, "Snapshot", {"skipped", "no output folder"}};
        models::Image rgb;
        sim::RenderStatus st;
        {
          std::lock_guard<std::mutex> lock(be.mutex);
          const auto hole = be.nominal_env.findFeature("Hole_RoadSide_CrossArm")
                                ? std::string("Hole_RoadSide_CrossArm")
                                : std::string();
          const Eigen::Vector3d p_tip = be.world.trueWorldPose(tip).translation();
          const Eigen::Vector3d p_hole =
              hole.empty() ? p_tip : be.world.trueWorldPose(hole).translation();
          const Eigen::Vector3d look = 0.5 * (p_tip + p_hole);
          const Eigen::Vector3d eye = look + Eigen::Vector3d(-0.16, -0.30, 0.12);
          st = renderer->renderView(be.world, eye, look, 800, 600, 35.0, rgb);
        }
        if (st != sim::RenderStatus::kOk)
          throw std::runtime_error("render failed: " + renderer->lastError());
        const std::string path = out + "/" + e.message.fields[0] + ".png";
        vision::writePng(path, rgb);
        return Message{name, "Snapshot", {"written", path}};
      });
      ready.set_value();
      agent.unsolicited = [](const Envelope&) {};
      while (!stop.load()) {
        agent.runOnce(std::chrono::milliseconds(20));
        while (auto s = agent.link().receiveState(std::chrono::seconds(0))) {
          last_state.clear();
          for (const auto& v : s->second.fields) last_state.push_back(std::atof(v.c_str()));
        }
        std::lock_guard<std::mutex> lock(counts_mutex);
        counts[name] = {agent.handled(), agent.rejected()};
      }
      std::lock_guard<std::mutex> lock(be.mutex);
      renderer.reset();
      return;
    }
    throw std::invalid_argument("no agent named '" + name + "'");
  } catch (...) {
    const std::exception_ptr error = std::current_exception();
    try {
      ready.set_exception(error);
    } catch (const std::future_error&) {
      // Already started: the failure happened in the loop; log it.
      try {
        std::rethrow_exception(error);
      } catch (const std::exception& e) {
        log::error("system", name + " stopped: " + e.what());
      } catch (...) {
        log::error("system", name + " stopped");
      }
    }
  }
}

AgentHost::AgentHost(const SystemConfig& config, const std::vector<std::string>& names,
                     bool host_broker, std::shared_ptr<agents::BusContext> context)
    : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.config = config;
  im.context = context ? context : std::make_shared<agents::BusContext>();
  const auto& all = agentNames();
  std::set<std::string> unique;
  for (const auto& n : names) {
    if (std::find(all.begin(), all.end(), n) == all.end()) {
      std::string list;
      for (const auto& a : all) list += (list.empty() ? "" : ", ") + a;
      throw std::invalid_argument("no agent named '" + n + "' (agents: " + list + ")");
    }
    if (n == "Man-machineInterface")
      throw std::invalid_argument(
          "Man-machineInterface is the operator's side: use `linework send` or `linework mmi`");
    if (!unique.insert(n).second) throw std::invalid_argument("agent '" + n + "' named twice");
  }
  bool any_hw = false, all_hw = true;
  for (const auto& h : hardwareAgentNames()) {
    const bool has = unique.count(h) > 0;
    any_hw = any_hw || has;
    all_hw = all_hw && has;
  }
  if (any_hw && !all_hw)
    throw std::invalid_argument(
        "the simulated hardware lives in one process: ArmController, VehicleController, "
        "VisionSystem and CGDisplay must be started together");
  im.registry = makeRegistry(config.plugins);
  im.robot = models::loadRobot(config.robot_file);
  im.environment = models::Environment::load(config.scene_file);
  if (any_hw) {
    if (!im.robot.stereo) throw std::invalid_argument("the robot has no stereo camera mount");
    if (!im.robot.tool.held_object) throw std::invalid_argument("the robot holds no bolt");
    const auto calib = calibration::readStereoCalibration(im.robot.stereo->calibration_path);
    sim::Perturbation p;
    if (!config.perturbation_file.empty()) {
      p = sim::loadPerturbation(config.perturbation_file, config.seed, im.robot, im.environment);
    }
    p.seed = config.seed;
    im.backend =
        std::make_unique<SimBackend>(im.robot, im.environment, calib.rig, p, config.realtime);
    if (!config.out_dir.empty()) {
      std::filesystem::create_directories(config.out_dir);
    }
    if (!config.record.dir.empty()) im.openRecording();
  }
  if (host_broker) {
    agents::Broker::Options bo;
    bo.security = config.security;
    im.broker = std::make_unique<agents::Broker>(im.context, config.endpoints, bo);
    im.endpoints = im.broker->endpoints();
  } else {
    im.endpoints = config.endpoints;
  }
  std::vector<std::future<void>> started;
  for (const auto& n : names) {
    im.ready.emplace_back();
    started.push_back(im.ready.back().get_future());
    im.threads.emplace_back([&im, n, p = &im.ready.back()] { im.runAgent(n, *p); });
  }
  try {
    for (auto& f : started) f.get();
  } catch (...) {
    stop();
    throw;
  }
}

AgentHost::~AgentHost() { stop(); }

void AgentHost::stop() {
  impl_->stop = true;
  for (auto& t : impl_->threads)
    if (t.joinable()) t.join();
  impl_->threads.clear();
  impl_->closeRecording();
}

RecordingInfo AgentHost::recording() const {
  std::lock_guard<std::mutex> lock(impl_->record_mutex);
  return impl_->recording;
}

std::shared_ptr<agents::BusContext> AgentHost::context() const { return impl_->context; }
const agents::BusEndpoints& AgentHost::endpoints() const { return impl_->endpoints; }

BrokerInfo AgentHost::brokerInfo() const {
  BrokerInfo info;
  if (!impl_->broker) return info;
  const auto s = impl_->broker->stats();
  info.routed = s.routed;
  info.rejected = s.rejected;
  info.last_rejections = s.last_rejections;
  return info;
}

std::pair<std::uint64_t, std::uint64_t> AgentHost::agentCounts(const std::string& name) const {
  std::lock_guard<std::mutex> lock(impl_->counts_mutex);
  const auto it = impl_->counts.find(name);
  return it == impl_->counts.end() ? std::pair<std::uint64_t, std::uint64_t>{0, 0} : it->second;
}

RunTruth AgentHost::truth() const {
  RunTruth t;
  if (!impl_->backend) return t;
  t.perturbation_yaml = sim::toYaml(impl_->backend->perturbation);
  t.description = sim::describe(impl_->backend->perturbation);
  return t;
}

}  // namespace linework::system
