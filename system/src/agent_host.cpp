// The AgentHost (system.hpp): the agents of one process, each on a thread of its own, and
// the hardware behind the seam that the hardware agents share.
#include <algorithm>
#include <deque>
#include <filesystem>
#include <future>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/log.hpp>
#include <linework/servo/ik.hpp>
#include <linework/system/system.hpp>

#include "agents/hosted_agent.hpp"
#include "run_recorder.hpp"

namespace linework::system {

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

void HostedAgent::loop(agents::Agent& agent) {
  agent.unsolicited = [](const agents::Envelope&) {};
  while (!env_.stop.load()) {
    agent.runOnce(std::chrono::milliseconds(20));
    env_.count(agent);
  }
}

namespace {

std::unique_ptr<HostedAgent> makeAgent(const std::string& name, const AgentEnv& env) {
  if (name == "TaskPlanner") return makeTaskPlanner(env);
  if (name == "TaskTeachingEditor") return makeTaskTeachingEditor(env);
  if (name == "MotionPlanner") return makeMotionPlanner(env);
  if (name == "ArmController") return makeArmController(env);
  if (name == "VehicleController") return makeVehicleController(env);
  if (name == "VisionSystem") return makeVisionSystem(env);
  if (name == "CGDisplay") return makeCGDisplay(env);
  throw std::invalid_argument("no agent named '" + name + "'");
}

/// The names checked: known, not the operator's, not twice; the hardware agents all or none.
bool checkNames(const std::vector<std::string>& names) {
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
        "the hardware lives in one process: ArmController, VehicleController, VisionSystem and "
        "CGDisplay must be started together");
  return any_hw;
}

}  // namespace

struct AgentHost::Impl {
  SystemConfig config;
  std::shared_ptr<agents::BusContext> context;
  std::unique_ptr<agents::Broker> broker;
  agents::BusEndpoints endpoints;
  tasks::CommandRegistry registry;
  models::RobotModel robot;
  models::Environment environment;
  std::optional<models::StereoRig> rig;
  std::unique_ptr<HardwareInstance> hardware;
  std::unique_ptr<RunRecorder> recorder;
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  std::deque<std::promise<void>> ready;
  std::mutex counts_mutex;
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> counts;

  AgentEnv env() {
    AgentEnv e{config,
               context,
               endpoints,
               registry,
               robot,
               environment,
               rig ? &*rig : nullptr,
               hardware ? &hardware->devices() : nullptr,
               recorder.get(),
               stop,
               {}};
    e.count = [this](const agents::Agent& a) {
      std::lock_guard<std::mutex> lock(counts_mutex);
      counts[a.name()] = {a.handled(), a.rejected()};
    };
    return e;
  }

  agents::AgentLink::Options linkOptions() const {
    agents::AgentLink::Options o;
    o.heartbeat_period_s = config.heartbeat_period_s;
    o.security = config.security;
    return o;
  }

  void run(const std::string& name, std::promise<void>& started) {
    try {
      const AgentEnv e = env();
      agents::Agent agent(context, name, endpoints, linkOptions());
      const std::unique_ptr<HostedAgent> hosted = makeAgent(name, e);
      hosted->serve(agent);
      started.set_value();
      hosted->loop(agent);
    } catch (...) {
      const std::exception_ptr error = std::current_exception();
      try {
        started.set_exception(error);
      } catch (const std::future_error&) {
        // Already started: the failure happened in the loop; log it.
        try {
          std::rethrow_exception(error);
        } catch (const std::exception& ex) {
          log::error("system", name + " stopped: " + ex.what());
        } catch (...) {
          log::error("system", name + " stopped");
        }
      }
    }
  }
};

AgentHost::AgentHost(const SystemConfig& config, const std::vector<std::string>& names,
                     bool host_broker, std::shared_ptr<agents::BusContext> context,
                     const HardwareFactory& hardware)
    : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.config = config;
  im.context = context ? context : std::make_shared<agents::BusContext>();
  const bool any_hw = checkNames(names);
  im.registry = makeRegistry(config.plugins);
  im.robot = models::loadRobot(config.robot_file);
  im.environment = models::Environment::load(config.scene_file);
  if (any_hw) {
    if (!hardware)
      throw std::invalid_argument("the hardware agents need hardware: none was given (" +
                                  config.hardware + ")");
    if (!im.robot.stereo) throw std::invalid_argument("the robot has no stereo camera mount");
    im.rig = calibration::readStereoCalibration(im.robot.stereo->calibration_path).rig;
    im.hardware = hardware(config, im.robot, im.environment, *im.rig);
    if (const std::string why = im.hardware->devices().validate(); !why.empty())
      throw std::invalid_argument(why);
    if (!config.out_dir.empty()) std::filesystem::create_directories(config.out_dir);
    if (!config.record.dir.empty())
      im.recorder =
          std::make_unique<RunRecorder>(config.record, im.robot, im.hardware->recordingTruth());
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
    im.threads.emplace_back([&im, n, p = &im.ready.back()] { im.run(n, *p); });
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
  if (impl_->recorder) impl_->recorder->close();
}

RecordingInfo AgentHost::recording() const {
  return impl_->recorder ? impl_->recorder->info() : RecordingInfo{};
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
  return impl_->hardware ? impl_->hardware->truth() : RunTruth{};
}

HardwareInstance* AgentHost::hardware() const { return impl_->hardware.get(); }

}  // namespace linework::system
