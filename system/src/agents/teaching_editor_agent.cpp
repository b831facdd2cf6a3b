// The TaskTeachingEditor (system.hpp): ListTasks and CheckTask/<Task> on the Task
// knowledge DB.
#include "../util.hpp"
#include "hosted_agent.hpp"

namespace linework::system {
namespace {

using agents::Envelope;
using agents::Message;

class TaskTeachingEditorAgent final : public HostedAgent {
 public:
  explicit TaskTeachingEditorAgent(const AgentEnv& env)
      : HostedAgent(env),
        registry_(env.registry),
        context_(checkedContext(env.config.robot_file, env.config.scene_file)) {}

  void serve(agents::Agent& agent) override {
    agent.on("ListTasks", [this](const Envelope&) {
      Message m{kName, "ListTasks", {}};
      for (const auto& t : tasks::TaskDb(env_.config.task_db).list()) m.fields.push_back(t.name);
      return m;
    });
    agent.on("CheckTask", [this](const Envelope& e) {
      if (e.message.fields.empty()) throw std::invalid_argument("CheckTask needs a task name");
      const auto path = tasks::TaskDb(env_.config.task_db).sheetPath(e.message.fields[0]);
      const auto table = tasks::readCommandTable(path, registry_, context_);
      return Message{kName,
                     "CheckTask",
                     {table.ok() ? "ok" : "errors", std::to_string(table.commands.size()),
                      detail::oneLine(table.diagnosticsText())}};
    });
  }

 private:
  static constexpr const char* kName = "TaskTeachingEditor";
  tasks::CommandRegistry registry_;
  tasks::SheetContext context_;
};

}  // namespace

std::unique_ptr<HostedAgent> makeTaskTeachingEditor(const AgentEnv& env) {
  return std::make_unique<TaskTeachingEditorAgent>(env);
}

}  // namespace linework::system
