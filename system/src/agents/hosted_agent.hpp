// What every agent of an AgentHost shares, and the one shape of an agent: a class that
// registers its handler table on an agents::Agent (serve) and runs its main loop (loop).
// One agent per file in this folder; AgentHost (../agent_host.cpp) makes them by name.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include <linework/agents/agent.hpp>
#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/hardware/hardware_set.hpp>
#include <linework/models/robot.hpp>
#include <linework/system/system.hpp>
#include <linework/tasks/registry.hpp>

namespace linework::system {

class RunRecorder;

struct AgentEnv {
  const SystemConfig& config;
  std::shared_ptr<agents::BusContext> context;
  const agents::BusEndpoints& endpoints;
  const tasks::CommandRegistry& registry;
  const models::RobotModel& robot;  ///< Nominal, as loaded: each agent copies it.
  const models::Environment& environment;
  const models::StereoRig* rig = nullptr;   ///< The believed calibration (hardware agents).
  models::HardwareSet* hardware = nullptr;  ///< The seam (hardware agents only).
  RunRecorder* recorder = nullptr;          ///< nullptr: not recording.
  const std::atomic<bool>& stop;
  /// Publishes the agent's handled/rejected counts (AgentHost::agentCounts).
  std::function<void(const agents::Agent&)> count;
};

class HostedAgent {
 public:
  virtual ~HostedAgent() = default;
  /// Registers the handlers; runs before the host reports the agent started.
  virtual void serve(agents::Agent& agent) = 0;
  /// The main loop until env.stop: runOnce every 20 ms, counts published.
  virtual void loop(agents::Agent& agent);

 protected:
  explicit HostedAgent(const AgentEnv& env) : env_(env) {}
  const AgentEnv& env_;
};

std::unique_ptr<HostedAgent> makeTaskPlanner(const AgentEnv& env);
std::unique_ptr<HostedAgent> makeTaskTeachingEditor(const AgentEnv& env);
std::unique_ptr<HostedAgent> makeMotionPlanner(const AgentEnv& env);
std::unique_ptr<HostedAgent> makeArmController(const AgentEnv& env);
std::unique_ptr<HostedAgent> makeVehicleController(const AgentEnv& env);
std::unique_ptr<HostedAgent> makeVisionSystem(const AgentEnv& env);
std::unique_ptr<HostedAgent> makeCGDisplay(const AgentEnv& env);

}  // namespace linework::system
