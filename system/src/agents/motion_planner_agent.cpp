// The MotionPlanner (system.hpp): MoveP (and the paper's TrajectoryMoveP) is planned here,
// once, with servo::MoveP against this agent's Robot and Environment DBs (every check
// before anything moves); the ArmController executes the plan (ControlMoveP, messages.hpp).
#include <numbers>

#include <linework/agents/bus_dispatcher.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/servo/arm_controller.hpp>
#include <linework/servo/move_p.hpp>

#include "../util.hpp"
#include "agent_dbs.hpp"
#include "hosted_agent.hpp"

namespace linework::system {
namespace {

using agents::Envelope;
using agents::Message;
using tasks::CommandResult;

constexpr double kDeg = std::numbers::pi / 180.0;

/// The arm as the planner sees it: the Robot DB's present state; it never moves.
class ModelArm final : public models::Arm {
 public:
  explicit ModelArm(const models::RobotModel& robot)
      : names_(robot.armJointNames()), q_(models::Kinematics(robot).armPositions(robot.state)) {}
  int dof() const override { return int(names_.size()); }
  const std::vector<std::string>& jointNames() const override { return names_; }
  models::DeviceStatus read(models::ArmState& s) override {
    s.position = q_;
    s.velocity = Eigen::VectorXd::Zero(q_.size());
    s.effort = Eigen::VectorXd::Zero(q_.size());
    return models::DeviceStatus::kOk;
  }
  models::DeviceStatus commandPosition(const Eigen::VectorXd&) override {
    return models::DeviceStatus::kUnsupported;
  }
  std::string lastError() const override { return "the planner's model arm does not move"; }

 private:
  std::vector<std::string> names_;
  Eigen::VectorXd q_;
};

class MotionPlannerAgent final : public HostedAgent {
 public:
  explicit MotionPlannerAgent(const AgentEnv& env)
      : HostedAgent(env),
        registry_(env.registry),
        dbs_(env.robot, env.environment),
        monitor_(env.context, env.endpoints, env.config.heartbeat_period_s,
                 env.config.heartbeat_misses, env.config.security) {}

  void serve(agents::Agent& agent) override {
    dbs_.serve(agent);
    registry_.bind("MoveP",
                   [this, &agent](const tasks::CommandLine& line, const tasks::CancelToken&) {
                     return moveP(agent, line);
                   });
    agents::serveCommands(agent, registry_, dbs_.context);
    agent.on("TrajectoryMoveP", [this, &agent](const Envelope& e) {
      const auto table =
          tasks::buildCommandTable("MoveP/" + agents::joinFields(e.message.fields),
                                   "<message from " + e.peer + ">", registry_, dbs_.context);
      if (!table.ok() || table.commands.size() != 1)
        return agents::formatResult(
            kName, "TrajectoryMoveP",
            CommandResult::failure(detail::oneLine(table.diagnosticsText())));
      return agents::formatResult(kName, "TrajectoryMoveP", moveP(agent, table.commands.front()));
    });
  }

 private:
  static constexpr const char* kName = "MotionPlanner";

  CommandResult moveP(agents::Agent& agent, const tasks::CommandLine& line) {
    servo::MovePRequest req;
    req.instruction_frame = line.word("frame");
    req.T_frame_target = line.pose("target");
    req.motion.velocity_cmps = line.number("velocity") * 100.0;
    req.motion.angular_velocity_degps = line.number("angular_velocity") / kDeg;
    req.motion.sampling_ms = line.number("sampling_time") * 1e3;
    req.q_platform = dbs_.platformPositions();
    const servo::MoveP planner(dbs_.robot, dbs_.env);
    ModelArm model_arm(dbs_.robot);
    servo::ArmController model_ctl(dbs_.robot, model_arm);
    const servo::MovePPlan plan = planner.plan(req, model_ctl);
    if (!plan.ok())
      return CommandResult::failure(detail::oneLine("MotionPlanner: " + plan.message));
    ControlMoveP m;
    m.frame = req.instruction_frame;
    m.robot_frame = dbs_.robot.tool.tcp_frame;
    m.T_base_start = plan.T_base_start;
    m.T_base_goal = plan.T_base_goal;
    m.velocity_cmps = req.motion.velocity_cmps;
    m.angular_velocity_degps = req.motion.angular_velocity_degps;
    m.sampling_ms = req.motion.sampling_ms;
    m.control_period_s = req.control_period_s;
    const auto r = agent.link().request("ArmController", Message{kName, "ControlMoveP", encode(m)},
                                        std::chrono::seconds(600), &monitor_);
    if (r.status == agents::RequestStatus::kAgentLost)
      return CommandResult::failure("lost agent ArmController during ControlMoveP: " + r.reason);
    if (r.status != agents::RequestStatus::kOk)
      return CommandResult::failure("ControlMoveP to ArmController: " + r.reason);
    CommandResult res = agents::parseResult(r.result);
    res.values.insert(res.values.begin(),
                      {"planned_duration_s", detail::fixed(plan.trajectory.duration(), 3)});
    return res;
  }

  tasks::CommandRegistry registry_;
  AgentDbs dbs_;
  agents::HeartbeatMonitor monitor_;
};

}  // namespace

std::unique_ptr<HostedAgent> makeMotionPlanner(const AgentEnv& env) {
  return std::make_unique<MotionPlannerAgent>(env);
}

}  // namespace linework::system
