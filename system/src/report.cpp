// The task report over the bus (encodeTaskReport / decodeTaskReport) and the MMI's request.
#include <cstdlib>

#include <linework/agents/bus_dispatcher.hpp>
#include <linework/system/system.hpp>

#include "util.hpp"

namespace linework::system {

namespace {

std::optional<tasks::CommandStatus> commandStatus(const std::string& s) {
  for (auto st : {tasks::CommandStatus::Succeeded, tasks::CommandStatus::Failed,
                  tasks::CommandStatus::Aborted, tasks::CommandStatus::Skipped})
    if (s == tasks::toString(st)) return st;
  return std::nullopt;
}

}  // namespace

// Fields: task, source, task_status, duration_s, stopped_at, then per command i (1-based):
// c<i>=<Command>, c<i>.agent, c<i>.where (file:line:column), c<i>.status, c<i>.duration_s,
// c<i>.message, c<i>.<key> for its values.
tasks::CommandResult encodeTaskReport(const tasks::TaskReport& report) {
  tasks::CommandResult r;
  r.status = report.status == tasks::TaskStatus::Succeeded ? tasks::CommandStatus::Succeeded
             : report.status == tasks::TaskStatus::Aborted ? tasks::CommandStatus::Aborted
                                                           : tasks::CommandStatus::Failed;
  r.message = detail::oneLine(report.message.empty() ? "task " + report.task + " succeeded"
                                                     : report.message);
  r.values.emplace_back("task", report.task);
  r.values.emplace_back("source", report.source_file);
  r.values.emplace_back("task_status", tasks::toString(report.status));
  r.values.emplace_back("duration_s", detail::fixed(report.duration_s, 3));
  r.values.emplace_back("stopped_at",
                        report.stopped_at ? std::to_string(*report.stopped_at + 1) : "");
  for (const auto& c : report.records) {
    const std::string p = "c" + std::to_string(c.index + 1);
    r.values.emplace_back(p, c.command);
    r.values.emplace_back(p + ".agent", c.agent);
    r.values.emplace_back(p + ".where", c.where.str());
    r.values.emplace_back(p + ".line", std::to_string(c.where.line));
    r.values.emplace_back(p + ".status", tasks::toString(c.status));
    r.values.emplace_back(p + ".duration_s", detail::fixed(c.duration_s, 3));
    r.values.emplace_back(p + ".message", detail::oneLine(c.message));
    for (const auto& [k, v] : c.values) r.values.emplace_back(p + "." + k, detail::oneLine(v));
  }
  return r;
}

tasks::TaskReport decodeTaskReport(const tasks::CommandResult& result) {
  tasks::TaskReport rep;
  rep.status = result.status == tasks::CommandStatus::Succeeded ? tasks::TaskStatus::Succeeded
               : result.status == tasks::CommandStatus::Aborted ? tasks::TaskStatus::Aborted
                                                                : tasks::TaskStatus::Failed;
  rep.message = rep.status == tasks::TaskStatus::Succeeded ? "" : result.message;
  const auto recordAt = [&](std::size_t i) -> tasks::CommandRecord& {
    while (rep.records.size() < i) {
      rep.records.emplace_back();
      rep.records.back().index = rep.records.size() - 1;
    }
    return rep.records[i - 1];
  };
  for (const auto& [key, value] : result.values) {
    if (key == "task") {
      rep.task = value;
    } else if (key == "source") {
      rep.source_file = value;
    } else if (key == "duration_s") {
      rep.duration_s = std::atof(value.c_str());
    } else if (key == "stopped_at") {
      if (!value.empty()) rep.stopped_at = std::size_t(std::atoi(value.c_str()) - 1);
    } else if (key.size() > 1 && key[0] == 'c' &&
               std::isdigit(static_cast<unsigned char>(key[1]))) {
      const auto dot = key.find('.');
      const std::size_t i = std::size_t(std::atoi(key.substr(1, dot).c_str()));
      if (i == 0 || i > 10000) continue;
      tasks::CommandRecord& c = recordAt(i);
      if (dot == std::string::npos) {
        c.command = value;
        continue;
      }
      const std::string sub = key.substr(dot + 1);
      if (sub == "agent") {
        c.agent = value;
      } else if (sub == "where") {
        // file:line:column, the file may hold ':'.
        const auto c2 = value.rfind(':');
        const auto c1 = c2 == std::string::npos ? std::string::npos : value.rfind(':', c2 - 1);
        if (c1 != std::string::npos) {
          c.where.file = value.substr(0, c1);
          c.where.line = std::atoi(value.substr(c1 + 1, c2 - c1 - 1).c_str());
          c.where.column = std::atoi(value.substr(c2 + 1).c_str());
        } else {
          c.where.file = value;
        }
      } else if (sub == "line") {
        c.where.line = std::atoi(value.c_str());
      } else if (sub == "status") {
        c.status = commandStatus(value).value_or(tasks::CommandStatus::Failed);
      } else if (sub == "duration_s") {
        c.duration_s = std::atof(value.c_str());
      } else if (sub == "message") {
        c.message = value;
      } else {
        c.values.emplace_back(sub, value);
      }
    }
  }
  return rep;
}

tasks::TaskReport sendTaskInstruction(agents::AgentLink& link, const std::string& task,
                                      std::chrono::duration<double> timeout,
                                      const agents::HeartbeatMonitor* monitor) {
  const agents::Message m{link.name(), "TaskInstruction", {task}};
  const agents::RequestResult r = link.request("TaskPlanner", m, timeout, monitor);
  if (r.status != agents::RequestStatus::kOk) {
    tasks::TaskReport rep;
    rep.task = task;
    rep.status = tasks::TaskStatus::Failed;
    rep.message =
        "TaskInstruction/" + task +
        " to the TaskPlanner: " + std::string(agents::toString(r.status)) + ": " + r.reason +
        (r.status == agents::RequestStatus::kNoAck ? " (is the TaskPlanner running?)" : "");
    return rep;
  }
  tasks::TaskReport rep = decodeTaskReport(agents::parseResult(r.result));
  if (rep.task.empty()) rep.task = task;
  return rep;
}

}  // namespace linework::system
