// The VehicleController (system.hpp): MoveVehicle drives the platform (boom) joints of the
// hardware seam, paced by its clock; then UpdateRobotDB to the others.
#include <algorithm>

#include <linework/agents/bus_dispatcher.hpp>
#include <linework/agents/relay.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/servo/vehicle_controller.hpp>

#include "../util.hpp"
#include "agent_dbs.hpp"
#include "hosted_agent.hpp"

namespace linework::system {
namespace {

using tasks::CommandResult;

class VehicleControllerAgent final : public HostedAgent {
 public:
  explicit VehicleControllerAgent(const AgentEnv& env)
      : HostedAgent(env),
        registry_(env.registry),
        dbs_(env.robot, env.environment),
        hw_(*env.hardware),
        vc_(dbs_.robot, *hw_.platform) {}

  void serve(agents::Agent& agent) override {
    dbs_.serve(agent);
    registry_.bind("MoveVehicle", [this, &agent](const tasks::CommandLine& line,
                                                 const tasks::CancelToken& cancel) {
      return moveVehicle(agent, line, cancel);
    });
    agents::serveCommands(agent, registry_, dbs_.context);
  }

 private:
  CommandResult moveVehicle(agents::Agent& agent, const tasks::CommandLine& line,
                            const tasks::CancelToken& cancel) {
    if (!hw_.can_move) return CommandResult::failure("MoveVehicle refused: " + hw_.why_not_moving);
    const models::Kinematics kin(dbs_.robot);
    Eigen::VectorXd q = kin.platformPositions(dbs_.robot.state);
    const auto& names = kin.platformJointNames();
    for (const auto& [joint, value] : line.field("joints").joints) {
      const auto it = std::find(names.begin(), names.end(), joint);
      if (it == names.end()) return CommandResult::failure("no platform joint '" + joint + "'");
      q[it - names.begin()] = value;
    }
    std::string why;
    if (!vc_.moveTo(q, 0.01, &why)) return CommandResult::failure("MoveVehicle refused: " + why);
    const servo::ControlStatus st = vc_.run([&] {
      return hw_.clock->waitFor(0.01) == models::DeviceStatus::kOk && !env_.stop.load() &&
             !cancel.cancelled();
    });
    vc_.readNow();
    vc_.storeState(dbs_.robot);
    dbs_.refresh();
    agents::notify(agent, dbAgents(), "UpdateRobotDB",
                   robotStateFields(dbs_.robot, names, hw_.clock->now_s()));
    if (st != servo::ControlStatus::kDone)
      return CommandResult::failure("MoveVehicle: " + std::string(servo::toString(st)) + " " +
                                    vc_.lastError());
    CommandResult r =
        CommandResult::success(detail::oneLine(vc_.tracking().report(vc_.jointNames())));
    r.values.emplace_back("duration_s", detail::fixed(vc_.tracking().duration_s, 3));
    return r;
  }

  tasks::CommandRegistry registry_;
  AgentDbs dbs_;
  models::HardwareSet& hw_;
  servo::VehicleController vc_;
};

}  // namespace

std::unique_ptr<HostedAgent> makeVehicleController(const AgentEnv& env) {
  return std::make_unique<VehicleControllerAgent>(env);
}

}  // namespace linework::system
