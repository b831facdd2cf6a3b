#include <linework/agents/bus_dispatcher.hpp>
#include <linework/models/log.hpp>

namespace linework::agents {

namespace {

std::optional<tasks::CommandStatus> parseStatus(const std::string& text) {
  if (text == "succeeded") return tasks::CommandStatus::Succeeded;
  if (text == "failed") return tasks::CommandStatus::Failed;
  if (text == "aborted") return tasks::CommandStatus::Aborted;
  return std::nullopt;
}

// The line's fields after the command name, as written: the message carries exactly the
// sheet's text (its "/"-separated parameters), so the receiver types it again.
std::vector<std::string> lineFields(const tasks::CommandLine& line) {
  std::vector<std::string> fields;
  const ParsedMessage parsed = parseMessage("TaskPlanner/" + line.text);
  if (parsed.ok) return parsed.message.fields;
  return fields;
}

}  // namespace

Message formatResult(const std::string& agent, const std::string& command,
                     const tasks::CommandResult& result) {
  Message m{agent, command, {tasks::toString(result.status), result.message}};
  for (const auto& [key, value] : result.values) m.fields.push_back(key + "=" + value);
  return m;
}

tasks::CommandResult parseResult(const Message& message) {
  if (message.fields.size() < 2) {
    return tasks::CommandResult::failure("malformed result from '" + message.sender +
                                         "': expected <status>/<message>, got " +
                                         std::to_string(message.fields.size()) + " fields");
  }
  const auto status = parseStatus(message.fields[0]);
  if (!status) {
    return tasks::CommandResult::failure("malformed result from '" + message.sender +
                                         "': status '" + message.fields[0] +
                                         "' is not succeeded, failed or aborted");
  }
  tasks::CommandResult r;
  r.status = *status;
  r.message = message.fields[1];
  for (std::size_t i = 2; i < message.fields.size(); ++i) {
    const std::string& kv = message.fields[i];
    const auto eq = kv.find('=');
    if (eq == std::string::npos) {
      r.values.emplace_back(kv, "");
    } else {
      r.values.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    }
  }
  return r;
}

tasks::CommandResult commandResult(const RequestResult& r, const std::string& agent) {
  switch (r.status) {
    case RequestStatus::kOk:
      return parseResult(r.result);
    case RequestStatus::kCancelled:
      return tasks::CommandResult::aborted(r.reason);
    case RequestStatus::kNoAck:
      return tasks::CommandResult::failure(r.reason + " (is the " + agent + " agent running?)");
    case RequestStatus::kAgentLost:
      return tasks::CommandResult::failure("lost agent " + agent + ": " + r.reason);
    case RequestStatus::kRejected:
    case RequestStatus::kTimeout:
    case RequestStatus::kInvalid:
      return tasks::CommandResult::failure(r.reason);
  }
  return tasks::CommandResult::failure(r.reason);
}

BusDispatcher::BusDispatcher(AgentLink& link, const HeartbeatMonitor* monitor)
    : BusDispatcher(link, monitor, Options{}) {}

BusDispatcher::BusDispatcher(AgentLink& link, const HeartbeatMonitor* monitor, Options options)
    : link_(link), monitor_(monitor), options_(std::move(options)) {}

tasks::CommandResult BusDispatcher::dispatch(const tasks::CommandLine& line,
                                             const tasks::CancelToken& cancel) {
  if (options_.local_registry && line.agent == link_.name()) {
    return options_.local_registry->run(line, cancel);
  }
  const auto it = options_.timeouts.find(line.command);
  const auto timeout = it != options_.timeouts.end() ? it->second : options_.default_timeout;
  const Message command{link_.name(), line.command, lineFields(line)};
  const RequestResult r = link_.request(line.agent, command, timeout, monitor_,
                                        [&cancel] { return cancel.cancelled(); });
  return commandResult(r, line.agent);
}

void serveCommands(Agent& agent, const tasks::CommandRegistry& registry,
                   const tasks::SheetContext& context) {
  for (const std::string& name : registry.names()) {
    const tasks::CommandSchema* schema = registry.find(name);
    if (!schema || schema->agent != agent.name()) continue;
    agent.on(name, [&registry, &context, name, &agent](const Envelope& e) {
      const std::string text =
          name + (e.message.fields.empty() ? "" : "/") + joinFields(e.message.fields);
      const tasks::CommandTable table =
          tasks::buildCommandTable(text, "<message from " + e.peer + ">", registry, context);
      if (!table.ok() || table.commands.size() != 1) {
        return formatResult(agent.name(), name,
                            tasks::CommandResult::failure(table.diagnosticsText()));
      }
      const tasks::CancelToken cancel;
      return formatResult(agent.name(), name, registry.run(table.commands.front(), cancel));
    });
  }
  agent.on("Abort", [&agent](const Envelope& e) {
    const std::string what = e.message.fields.empty() ? "" : e.message.fields.front();
    return Message{agent.name(), "Abort", {"nothing to abort", what}};
  });
}

}  // namespace linework::agents
