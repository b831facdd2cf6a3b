// The TaskPlanner (system.hpp): TaskInstruction/<Task> runs the Task knowledge DB's sheet
// on a worker thread through the bus (agents/relay.hpp), while this agent's thread keeps
// answering the task-control commands Status, Pause, Step, Resume and Abort.
#include <future>
#include <set>
#include <thread>

#include <linework/agents/bus_dispatcher.hpp>
#include <linework/agents/relay.hpp>
#include <linework/models/log.hpp>

#include "../util.hpp"
#include "hosted_agent.hpp"

namespace linework::system {
namespace {

using agents::Envelope;
using agents::Message;

class TaskPlannerAgent final : public HostedAgent {
 public:
  explicit TaskPlannerAgent(const AgentEnv& env)
      : HostedAgent(env),
        registry_(env.registry),
        monitor_(env.context, env.endpoints, env.config.heartbeat_period_s,
                 env.config.heartbeat_misses, env.config.security),
        relay_(kName, registry_),
        context_(checkedContext(env.config.robot_file, env.config.scene_file)) {
    options_.task_db = env.config.task_db;
  }

  void serve(agents::Agent& agent) override {
    pump_ = std::make_unique<agents::RelayPump>(agent.link(), monitor_, relay_,
                                                agents::AgentLink::Options{}.ack_timeout_s);
    reader_ = std::make_unique<tasks::TaskPlanner>(registry_, context_, relay_, options_);
    agent.unsolicited = [this](const Envelope& e) { pump_->onReply(e); };
    agent.on("Status", [this](const Envelope&) { return reply("Status", "status"); });
    agent.on("Pause", [this](const Envelope&) { return pause(); });
    agent.on("Step", [this](const Envelope&) { return step(); });
    agent.on("Resume", [this](const Envelope&) { return resume(); });
    agent.on("Abort", [this](const Envelope&) { return abort(); });
    agent.on("TaskInstruction", [this, &agent](const Envelope& e) { return instruct(agent, e); });
  }

  void loop(agents::Agent& agent) override {
    while (!env_.stop.load()) turn(agent, std::chrono::milliseconds(20));
  }

 private:
  static constexpr const char* kName = "TaskPlanner";

  void turn(agents::Agent& agent, std::chrono::milliseconds timeout) {
    agent.runOnce(timeout);
    pump_->poll();
    env_.count(agent);
  }

  /// `TaskPlanner/<command>/<what>/<state>[/task=.../where=F:L:C]` (system.hpp).
  Message reply(const std::string& command, const std::string& what) const {
    std::vector<std::string> f = {what};
    if (!running_ || running_->state() == tasks::PlannerState::Idle) {
      f.push_back("Idle");
      return Message{kName, command, f};
    }
    const bool paused = running_->state() == tasks::PlannerState::Paused;
    f.push_back(paused ? "Paused" : pause_requested_ ? "Pausing" : "Running");
    const std::size_t i = running_->currentIndex();
    f.push_back("task=" + table_.task);
    f.push_back("index=" + std::to_string(i + 1));
    f.push_back("commands=" + std::to_string(table_.commands.size()));
    if (i < table_.commands.size()) {
      const tasks::CommandLine& c = table_.commands[i];
      f.push_back("name=" + c.command);
      f.push_back("line=" + std::to_string(c.where.line));
      f.push_back("where=" + c.where.str());
    }
    return Message{kName, command, f};
  }

  Message pause() {
    if (!running_) {
      start_paused_ = true;
      return reply("Pause", "armed: the next task starts paused");
    }
    const bool already = running_->state() == tasks::PlannerState::Paused;
    running_->pause();
    pause_requested_ = true;
    return reply("Pause", already ? "paused" : "pausing");
  }

  Message step() {
    if (!running_) {
      start_paused_ = true;
      return reply("Step", "armed: the next task starts paused");
    }
    const bool paused = running_->state() == tasks::PlannerState::Paused;
    running_->step();
    pause_requested_ = true;
    // Reply once the step has begun, so that Status right after says so.
    if (paused)
      running_->waitForState(tasks::PlannerState::Running, std::chrono::milliseconds(500));
    return reply("Step", paused ? "stepping" : "pausing");
  }

  Message resume() {
    start_paused_ = false;
    if (!running_) return reply("Resume", "not running");
    running_->resume();
    pause_requested_ = false;
    return reply("Resume", "resuming");
  }

  Message abort() {
    start_paused_ = false;
    if (!running_) return reply("Abort", "not running");
    // The state as the Abort found it (the task may be over by the time of the reply).
    Message m = reply("Abort", "aborting");
    running_->abort();
    return m;
  }

  Message result(const tasks::CommandResult& r) const {
    return agents::formatResult(kName, "TaskInstruction", r);
  }

  /// "" when every agent of the table is heard within startup_wait_s, else the failure.
  std::string waitForAgents(const tasks::CommandTable& table, const std::string& task) const {
    std::set<std::string> needed;
    for (const auto& c : table.commands)
      if (c.agent != kName) needed.insert(c.agent);
    const double wait_s = env_.config.startup_wait_s;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
    for (const auto& a : needed) {
      while (!monitor_.alive(a) && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (!monitor_.alive(a))
        return "agent " + a + " is not running (no heartbeat within " + detail::fixed(wait_s, 1) +
               " s); task " + task + " not started";
    }
    return "";
  }

  Message instruct(agents::Agent& agent, const Envelope& e) {
    if (e.message.fields.empty() || e.message.fields[0].empty())
      throw std::invalid_argument("TaskInstruction needs a task name");
    const std::string task = e.message.fields[0];
    if (running_)
      throw std::invalid_argument("task " + table_.task +
                                  " is running; Abort it or wait for its end");
    tasks::CommandTable table;
    try {
      table = reader_->receive("TaskInstruction", task);
    } catch (const models::ParseError& ex) {
      return result(tasks::CommandResult::failure(
          detail::oneLine(std::string("bad task sheet: ") + ex.what())));
    } catch (const std::invalid_argument& ex) {
      return result(tasks::CommandResult::failure(detail::oneLine(ex.what())));
    }
    if (const std::string why = waitForAgents(table, task); !why.empty())
      return result(tasks::CommandResult::failure(why));
    const tasks::TaskReport report = execute(agent, table);
    log::info("system", "task " + task + ": " + tasks::toString(report.status) +
                            (report.message.empty() ? "" : " (" + report.message + ")"));
    return result(encodeTaskReport(report));
  }

  /// Runs the table on a worker while this thread keeps serving the bus: control commands
  /// (nested turns of the main loop; a second TaskInstruction is rejected) and the relayed
  /// requests of the worker.
  tasks::TaskReport execute(agents::Agent& agent, const tasks::CommandTable& table) {
    tasks::TaskPlanner::Options o = options_;
    o.start_paused = start_paused_;
    start_paused_ = false;
    pause_requested_ = o.start_paused;
    running_ = std::make_unique<tasks::TaskPlanner>(registry_, context_, relay_, o);
    running_->setObserver(
        [this](const tasks::CommandRecord& rec, bool finished) { snapshot(rec, finished); });
    table_ = table;
    std::future<tasks::TaskReport> done = std::async(
        std::launch::async, [&planner = *running_, &t = table_] { return planner.execute(t); });
    bool stopping = false;
    while (done.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      turn(agent, std::chrono::milliseconds(5));
      if (env_.stop.load() && !stopping) {
        running_->abort();
        stopping = true;
      }
    }
    tasks::TaskReport report;
    try {
      report = done.get();
    } catch (...) {
      running_.reset();
      throw;
    }
    running_.reset();
    pause_requested_ = false;
    return report;
  }

  /// After each succeeded command (on the worker thread): a picture from the CGDisplay.
  void snapshot(const tasks::CommandRecord& rec, bool finished) {
    if (!finished || !env_.config.pictures || env_.config.out_dir.empty() ||
        rec.status != tasks::CommandStatus::Succeeded)
      return;
    char label[64];
    std::snprintf(label, sizeof label, "view_%02zu_%s", rec.index + 1, rec.command.c_str());
    const auto r = relay_.request("CGDisplay", Message{kName, "Snapshot", {label}},
                                  std::chrono::seconds(60), nullptr, true);
    if (r.status != agents::RequestStatus::kOk)
      log::warn("system", "TaskPlanner: no picture from CGDisplay: " + r.reason);
  }

  tasks::CommandRegistry registry_;
  agents::HeartbeatMonitor monitor_;
  agents::RelayDispatcher relay_;
  std::unique_ptr<agents::RelayPump> pump_;
  tasks::SheetContext context_;
  tasks::TaskPlanner::Options options_;
  std::unique_ptr<tasks::TaskPlanner> reader_;  ///< Reads the instructions.
  std::unique_ptr<tasks::TaskPlanner> running_;
  tasks::CommandTable table_;
  bool start_paused_ = false;     ///< Pause/Step while idle.
  bool pause_requested_ = false;  ///< Pause/Step while running, until Resume.
};

}  // namespace

std::unique_ptr<HostedAgent> makeTaskPlanner(const AgentEnv& env) {
  return std::make_unique<TaskPlannerAgent>(env);
}

}  // namespace linework::system
