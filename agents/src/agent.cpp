#include <stdexcept>

#include <linework/agents/agent.hpp>
#include <linework/models/log.hpp>

namespace linework::agents {

Agent::Agent(std::shared_ptr<BusContext> context, std::string name, const BusEndpoints& endpoints,
             const AgentLink::Options& options)
    : link_(std::move(context), std::move(name), endpoints, options) {}

void Agent::on(const std::string& command, Handler handler) {
  if (!isValidName(command)) {
    throw std::invalid_argument("agent " + name() + ": command name '" + command +
                                "' is not a valid message name");
  }
  handlers_[command] = std::move(handler);
}

std::vector<std::string> Agent::commands() const {
  std::vector<std::string> out;
  for (const auto& [command, handler] : handlers_) out.push_back(command);
  return out;
}

bool Agent::runOnce(std::chrono::duration<double> timeout) {
  Envelope e;
  if (link_.receive(e, timeout) != ReceiveStatus::kOk) return false;
  if (e.kind != Kind::kCommand) {
    if (unsolicited) unsolicited(e);
    return true;
  }
  const auto it = handlers_.find(e.message.command);
  if (it == handlers_.end()) {
    std::string known;
    for (const auto& [command, handler] : handlers_) known += (known.empty() ? "" : ", ") + command;
    const std::string reason = name() + " has no command '" + e.message.command +
                               "' (it has: " + (known.empty() ? "none" : known) + ")";
    log::warn("agent", reason);
    link_.reject(e, reason);
    ++rejected_;
    return true;
  }
  try {
    Message result = it->second(e);
    result.sender = name();
    link_.reply(e, result);
    ++handled_;
  } catch (const std::exception& ex) {
    const std::string reason = name() + " failed " + e.message.command + ": " + ex.what();
    log::warn("agent", reason);
    link_.reject(e, reason);
    ++rejected_;
  }
  return true;
}

void Agent::run(const std::atomic<bool>& stop, std::chrono::duration<double> poll_period) {
  while (!stop.load()) runOnce(poll_period);
}

}  // namespace linework::agents
