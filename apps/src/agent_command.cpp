// `linework agent|send|mmi`: the agents as processes, and the Man-machine interface.
//
//   linework agent NAME[,NAME...] [--config system.yaml] [--out DIR] [--seed S]
//       Hosts the named agents (threads of this process) until SIGINT/SIGTERM. The process
//       that hosts the TaskPlanner also binds the broker. The simulated hardware lives in
//       the process of the ArmController: VisionSystem, VehicleController and CGDisplay
//       must be in that process too (system/include/linework/system/system.hpp).
//   linework send 'Man-machineInterface/TaskInstruction/InsertBolt' [--config F] [--to A]
//       Sends one message (default to the TaskPlanner) and prints the result; a
//       TaskInstruction prints the task report. Exit 0 succeeded, 1 failed, 2 bad input.
//   linework send 'Man-machineInterface/Pause'    (also Resume, Step, Abort, Status)
//       Controls the task the TaskPlanner runs (system.hpp, "Task control") and prints
//       its reply, e.g. TaskPlanner/Status/status/Paused/task=InsertBolt/index=2/...
//       Sent as Man-machineInterface-<pid>: the running TaskInstruction's sender holds
//       the name Man-machineInterface on the bus.
//   linework mmi [--config F] [--db tasks/sheets]
//       Lists the executable tasks of the Task knowledge DB (TaskOrder_<Name>.txt), reads
//       the choice (number or name) from stdin and sends its TaskInstruction. While the
//       task runs, further lines of stdin control it: p (Pause), s (Step), r (Resume),
//       a (Abort), ? (Status); the TaskPlanner's replies are printed as they come, then
//       the task report. Exit 0 succeeded, 1 failed, 2 bad input.
//
// Without --config the bus is tcp on loopback, ports 47810-47812 (system/config/system.yaml).
#include <poll.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include <linework/agents/agent.hpp>
#include <linework/agents/bus_dispatcher.hpp>
#include <linework/agents/message.hpp>
#include <linework/sim_system/sim_hardware.hpp>
#include <linework/system/replay_hardware.hpp>
#include <linework/system/system.hpp>
#include <linework/tasks/sheet.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"

namespace linework::apps {

namespace {

using namespace std::chrono_literals;

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

struct BusArgs {
  std::string config_file;
  double timeout_s = 1800;
};

system::SystemConfig loadConfig(const std::string& file) {
  if (!file.empty()) return system::SystemConfig::load(file);
  system::SystemConfig c;
  c.robot_file = dataFile(c.robot_file);
  c.scene_file = dataFile(c.scene_file);
  c.task_db = dataFile(c.task_db);
  c.perturbation_file = dataFile(c.perturbation_file);
  c.endpoints = agents::BusEndpoints::loopback(47810);
  return c;
}

std::vector<std::string> splitNames(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ','))
    if (!item.empty()) out.push_back(item);
  if (out.empty()) throw std::invalid_argument("agent: name at least one agent");
  return out;
}

bool isTaskControl(const std::string& command) {
  return command == "Pause" || command == "Resume" || command == "Step" || command == "Abort" ||
         command == "Status";
}

int runAgents(const std::string& names_text, const BusArgs& bus, const std::string& out,
              const std::optional<std::uint64_t>& seed) {
  system::SystemConfig c = loadConfig(bus.config_file);
  if (!out.empty()) c.out_dir = out;
  if (seed) c.seed = *seed;
  const std::vector<std::string> names = splitNames(names_text);
  const bool broker = std::find(names.begin(), names.end(), "TaskPlanner") != names.end();
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  system::AgentHost host(c, names, broker, nullptr,
                         system::hardwareFactory(c.hardware, sim_system::simHardwareFactory()));
  std::cout << "agents " << names_text << " running" << (broker ? " (with the broker)" : "")
            << " on " << host.endpoints().commands << "; SIGINT or SIGTERM stops them" << std::endl;
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  host.stop();
  std::cout << "agents " << names_text << " stopped" << std::endl;
  return 0;
}

int sendText(const std::string& text, const std::string& to, const BusArgs& bus) {
  const agents::ParsedMessage parsed = agents::parseMessage(text);
  if (!parsed.ok) {
    throw std::invalid_argument("send: not a message Sender/Command/Contents at byte " +
                                std::to_string(parsed.offset) + ": " + parsed.error);
  }
  system::SystemConfig c = loadConfig(bus.config_file);
  auto context = std::make_shared<agents::BusContext>();
  agents::AgentLink::Options lo;
  lo.heartbeat_period_s = c.heartbeat_period_s;
  lo.security = c.security;
  agents::Message message = parsed.message;
  // Task control comes from a second console of the same operator while the first one
  // (the TaskInstruction's sender) still holds its name on the bus, which the broker
  // would refuse twice: it is sent as <Sender>-<pid>.
  if (to == "TaskPlanner" && isTaskControl(message.command))
    message.sender += "-" + std::to_string(::getpid());
  agents::AgentLink link(context, message.sender, c.endpoints, lo);
  agents::HeartbeatMonitor monitor(context, c.endpoints, c.heartbeat_period_s, c.heartbeat_misses,
                                   c.security);
  // Give the connection and the first heartbeats a moment.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!monitor.alive(to) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (parsed.message.command == "TaskInstruction" && to == "TaskPlanner") {
    if (parsed.message.fields.size() != 1)
      throw std::invalid_argument("send: TaskInstruction takes one field, the task name");
    const tasks::TaskReport r = system::sendTaskInstruction(
        link, parsed.message.fields[0], std::chrono::duration<double>(bus.timeout_s), &monitor);
    std::cout << r.summary();
    if (!r.message.empty()) std::cout << r.message << "\n";
    return r.status == tasks::TaskStatus::Succeeded ? 0 : 1;
  }
  const agents::RequestResult r =
      link.request(to, message, std::chrono::duration<double>(bus.timeout_s), &monitor);
  if (r.status != agents::RequestStatus::kOk) {
    std::cout << to << ": " << agents::toString(r.status) << ": " << r.reason << "\n";
    return 1;
  }
  std::cout << agents::formatMessage(r.result) << "\n";
  return 0;
}

// Lines of stdin read with read(2), so that nothing is buffered out of sight of poll(2).
class StdinLines {
 public:
  /// The next line (without '\n'); nullopt at the end of input or after `timeout_ms`
  /// without a whole line (-1: wait for one).
  std::optional<std::string> next(int timeout_ms) {
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      if (eof_) {
        if (buffer_.empty()) return std::nullopt;
        std::string line;
        line.swap(buffer_);
        return line;
      }
      pollfd p{0, POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
      char chunk[256];
      const ssize_t n = ::read(0, chunk, sizeof chunk);
      if (n <= 0)
        eof_ = true;
      else
        buffer_.append(chunk, std::size_t(n));
    }
  }
  bool eof() const { return eof_ && buffer_.empty(); }

 private:
  std::string buffer_;
  bool eof_ = false;
};

// The MMI's TaskInstruction, with the task control read from stdin while it runs.
int runTaskWithControl(const std::string& task, const BusArgs& bus, StdinLines& in) {
  system::SystemConfig c = loadConfig(bus.config_file);
  auto context = std::make_shared<agents::BusContext>();
  agents::AgentLink::Options lo;
  lo.heartbeat_period_s = c.heartbeat_period_s;
  lo.security = c.security;
  const std::string me = "Man-machineInterface";
  agents::AgentLink link(context, me, c.endpoints, lo);
  agents::HeartbeatMonitor monitor(context, c.endpoints, c.heartbeat_period_s, c.heartbeat_misses,
                                   c.security);
  const auto start = std::chrono::steady_clock::now();
  while (!monitor.alive("TaskPlanner") && std::chrono::steady_clock::now() < start + 5s)
    std::this_thread::sleep_for(20ms);
  const std::uint64_t id = link.send("TaskPlanner", agents::Message{me, "TaskInstruction", {task}});
  std::cout << "while it runs: p pause, s step, r resume, a abort, ? status (then Enter)\n"
            << std::flush;
  const std::map<std::string, std::string> keys = {
      {"p", "Pause"},  {"pause", "Pause"},   {"s", "Step"},  {"step", "Step"},
      {"r", "Resume"}, {"resume", "Resume"}, {"a", "Abort"}, {"abort", "Abort"},
      {"?", "Status"}, {"status", "Status"}};
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(bus.timeout_s));
  bool acked = false;
  const auto sent = std::chrono::steady_clock::now();
  for (;;) {
    if (!in.eof()) {
      if (auto line = in.next(20)) {
        while (!line->empty() && std::isspace(static_cast<unsigned char>(line->back())))
          line->pop_back();
        const auto k = keys.find(*line);
        if (k != keys.end())
          link.send("TaskPlanner", agents::Message{me, k->second, {}});
        else if (!line->empty())
          std::cout << "'" << *line << "': p pause, s step, r resume, a abort, ? status\n"
                    << std::flush;
      }
    } else {
      std::this_thread::sleep_for(20ms);
    }
    agents::Envelope e;
    while (link.receive(e, 0s) == agents::ReceiveStatus::kOk) {
      if (e.id == id && e.kind == agents::Kind::kAck) {
        acked = true;
      } else if (e.id == id && e.kind == agents::Kind::kResult) {
        tasks::TaskReport r = system::decodeTaskReport(agents::parseResult(e.message));
        if (r.task.empty()) r.task = task;
        std::cout << r.summary();
        if (!r.message.empty()) std::cout << r.message << "\n";
        return r.status == tasks::TaskStatus::Succeeded ? 0 : 1;
      } else if (e.id == id && e.kind == agents::Kind::kReject) {
        std::cout << "TaskInstruction/" << task << " rejected: " << e.text << "\n";
        return 1;
      } else if (e.kind == agents::Kind::kResult || e.kind == agents::Kind::kReject) {
        std::cout << e.text << "\n" << std::flush;  // a control command's reply
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (!acked && now > sent + 5s) {
      std::cout << "TaskInstruction/" << task
                << " to the TaskPlanner: no acknowledgement (is the TaskPlanner running?)\n";
      return 1;
    }
    if (acked && monitor.lost("TaskPlanner")) {
      std::cout << "TaskInstruction/" << task << ": lost the TaskPlanner (no heartbeats)\n";
      return 1;
    }
    if (now > deadline) {
      std::cout << "TaskInstruction/" << task << ": no result within " << bus.timeout_s << " s\n";
      return 1;
    }
  }
}

int runMmi(const BusArgs& bus, const std::string& db_folder) {
  system::SystemConfig c = loadConfig(bus.config_file);
  const tasks::TaskDb db(db_folder.empty() ? c.task_db : db_folder);
  const auto entries = db.list();
  std::cout << "Executable tasks (" << db.folder() << "):\n";
  for (std::size_t i = 0; i < entries.size(); ++i)
    std::cout << "  " << i + 1 << "  " << entries[i].name << "\n";
  if (entries.empty())
    throw std::invalid_argument("mmi: no TaskOrder_<Name>.txt in " + db.folder());
  std::cout << "Task to run (number or name): " << std::flush;
  StdinLines in;
  const std::optional<std::string> line = in.next(-1);
  if (!line) throw std::invalid_argument("mmi: no choice on stdin");
  std::string choice = *line;
  while (!choice.empty() && std::isspace(static_cast<unsigned char>(choice.back())))
    choice.pop_back();
  std::string task;
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (choice == std::to_string(i + 1) || choice == entries[i].name) task = entries[i].name;
  if (task.empty())
    throw std::invalid_argument("mmi: '" + choice + "' is not one of the tasks listed");
  std::cout << "\nsending Man-machineInterface/TaskInstruction/" << task << "\n";
  return runTaskWithControl(task, bus, in);
}

}  // namespace

void addAgentCommands(CLI::App& app, CommandSet& commands) {
  {
    auto bus = std::make_shared<BusArgs>();
    auto names = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto seed = std::make_shared<std::uint64_t>(0);
    CLI::App* agent =
        app.add_subcommand("agent", "Host agents in this process (several processes)");
    agent->add_option("names", *names, "Agents, comma separated (e.g. TaskPlanner,MotionPlanner)")
        ->required();
    agent->add_option("--config", bus->config_file, "System configuration (system.yaml)");
    agent->add_option("--out", *out, "Folder for pictures and servo data (overrides the config)");
    auto* seed_opt = agent->add_option("--seed", *seed, "Seed of the perturbation draw");
    commands.add(agent, [=]() {
      std::optional<std::uint64_t> s;
      if (seed_opt->count()) s = *seed;
      return runAgents(*names, *bus, *out, s);
    });
  }
  {
    auto bus = std::make_shared<BusArgs>();
    auto text = std::make_shared<std::string>();
    auto to = std::make_shared<std::string>("TaskPlanner");
    CLI::App* send =
        app.add_subcommand("send", "Send a message to a running system, print the result");
    send->add_option("message", *text, "Sender/Command/Contents")->required();
    send->add_option("--config", bus->config_file, "System configuration (system.yaml)");
    send->add_option("--to", *to, "Receiving agent")->capture_default_str();
    send->add_option("--timeout", bus->timeout_s, "Seconds to wait for the result")
        ->capture_default_str();
    commands.add(send, [=]() { return sendText(*text, *to, *bus); });
  }
  {
    auto bus = std::make_shared<BusArgs>();
    auto db = std::make_shared<std::string>();
    CLI::App* mmi = app.add_subcommand("mmi", "Man-machine interface: choose a task and run it");
    mmi->add_option("--config", bus->config_file, "System configuration (system.yaml)");
    mmi->add_option("--db", *db, "Task knowledge DB folder (default: the config's)");
    commands.add(mmi, [=]() { return runMmi(*bus, *db); });
  }
}

}  // namespace linework::apps
