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
//   linework mmi [--config F] [--db tasks/sheets]
//       Lists the executable tasks of the Task knowledge DB (TaskOrder_<Name>.txt), reads
//       the choice (number or name) from stdin and sends its TaskInstruction.
//
// Without --config the bus is tcp on loopback, ports 47810-47812 (system/config/system.yaml).
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <iostream>
#include <sstream>
#include <thread>

#include <linework/agents/agent.hpp>
#include <linework/agents/bus_dispatcher.hpp>
#include <linework/agents/message.hpp>
#include <linework/system/system.hpp>
#include <linework/tasks/sheet.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"

namespace linework::apps {

namespace {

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

int runAgents(const std::string& names_text, const BusArgs& bus, const std::string& out,
              const std::optional<std::uint64_t>& seed) {
  system::SystemConfig c = loadConfig(bus.config_file);
  if (!out.empty()) c.out_dir = out;
  if (seed) c.seed = *seed;
  const std::vector<std::string> names = splitNames(names_text);
  const bool broker = std::find(names.begin(), names.end(), "TaskPlanner") != names.end();
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  system::AgentHost host(c, names, broker);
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
  agents::AgentLink link(context, parsed.message.sender, c.endpoints, lo);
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
      link.request(to, parsed.message, std::chrono::duration<double>(bus.timeout_s), &monitor);
  if (r.status != agents::RequestStatus::kOk) {
    std::cout << to << ": " << agents::toString(r.status) << ": " << r.reason << "\n";
    return 1;
  }
  std::cout << agents::formatMessage(r.result) << "\n";
  return 0;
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
  std::string choice;
  if (!std::getline(std::cin, choice)) throw std::invalid_argument("mmi: no choice on stdin");
  while (!choice.empty() && std::isspace(static_cast<unsigned char>(choice.back())))
    choice.pop_back();
  std::string task;
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (choice == std::to_string(i + 1) || choice == entries[i].name) task = entries[i].name;
  if (task.empty())
    throw std::invalid_argument("mmi: '" + choice + "' is not one of the tasks listed");
  std::cout << "\nsending Man-machineInterface/TaskInstruction/" << task << "\n";
  return sendText("Man-machineInterface/TaskInstruction/" + task, "TaskPlanner", bus);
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
