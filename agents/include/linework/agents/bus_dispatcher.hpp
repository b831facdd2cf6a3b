// The task planner's commands over the bus: BusDispatcher implements
// tasks::CommandDispatcher by sending each command line to the agent that runs it
// (CommandLine::agent) and waiting for its result; serveCommands() is the other end,
// binding an agent's handler table to a tasks::CommandRegistry.
//
// Messages (agents/message.hpp):
//   command  TaskPlanner/<Command>/<the line's fields as written>
//            e.g. TaskPlanner/MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/...
//   result   <Agent>/<Command>/<status>/<message>[/<key>=<value>...]
//            status: succeeded | failed | aborted (tasks::CommandStatus)
// The receiving agent re-types the line with its own registry and DBs (the same
// TpMakeCommandTable as the planner's), so a line that the planner accepted but the
// agent's DBs do not is refused there with the file:line:column text of the check.
//
// Bus outcomes map onto a failed command with the reason: no acknowledgement ("is
// '<agent>' running?"), rejection, timeout, a lost agent (heartbeats), or a
// cancellation (TaskPlanner::abort -> an Abort message to the agent, command aborted).
#pragma once

#include <chrono>
#include <map>
#include <string>

#include <linework/agents/agent.hpp>
#include <linework/agents/bus.hpp>
#include <linework/tasks/planner.hpp>
#include <linework/tasks/registry.hpp>

namespace linework::agents {

/// The result message of a command (see the file comment).
Message formatResult(const std::string& agent, const std::string& command,
                     const tasks::CommandResult& result);
/// Reads a result message; a malformed one becomes a failure saying so.
tasks::CommandResult parseResult(const Message& message);
/// A request's outcome as the command's result (the file comment's mapping): the result
/// message parsed, or a failure or abort with the reason, naming `agent`.
tasks::CommandResult commandResult(const RequestResult& result, const std::string& agent);

class BusDispatcher : public tasks::CommandDispatcher {
 public:
  struct Options {
    /// How long a command may run, by command name; default_timeout otherwise.
    std::map<std::string, std::chrono::duration<double>> timeouts;
    std::chrono::duration<double> default_timeout = std::chrono::seconds(120);
    /// Commands whose agent is this link's own agent (e.g. Wait, run by the
    /// TaskPlanner) run here through this registry instead of over the bus.
    const tasks::CommandRegistry* local_registry = nullptr;
  };
  /// `link` is the planner's link (used only from the thread that runs execute()).
  BusDispatcher(AgentLink& link, const HeartbeatMonitor* monitor, Options options);
  BusDispatcher(AgentLink& link, const HeartbeatMonitor* monitor = nullptr);

  tasks::CommandResult dispatch(const tasks::CommandLine& line,
                                const tasks::CancelToken& cancel) override;

 private:
  AgentLink& link_;
  const HeartbeatMonitor* monitor_;
  Options options_;
};

/// Registers, in `agent`'s handler table, every command of `registry` whose schema names
/// this agent: the handler re-types the line (tasks::buildCommandTable on
/// "<Command>/<fields>") against `context`, runs registry.run(), and replies with
/// formatResult(). An `Abort` command cancels the command in flight only when the agent
/// runs commands on another thread; with the plain main loop it arrives after the
/// command ended and is answered "nothing to abort".
void serveCommands(Agent& agent, const tasks::CommandRegistry& registry,
                   const tasks::SheetContext& context);

}  // namespace linework::agents
