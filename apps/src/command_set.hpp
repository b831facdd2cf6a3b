// How the subcommands of later modules plug into main(): each add*Command(s)() function
// declares its CLI options on a parent CLI::App and registers the action that runs
// when its subcommand is the one parsed. main() runs that action.
#pragma once

#include <functional>
#include <optional>
#include <utility>
#include <vector>

namespace CLI {
class App;
}

namespace linework::apps {

class CommandSet {
 public:
  /// `action` runs when `command` was parsed; it returns the exit status and reports
  /// bad user input by throwing models::ParseError or std::invalid_argument.
  void add(CLI::App* command, std::function<int()> action);
  /// The exit status of the parsed subcommand's action, or nullopt if none was parsed.
  std::optional<int> runParsed() const;

 private:
  std::vector<std::pair<CLI::App*, std::function<int()>>> actions_;
};

/// `linework calibrate mono|stereo` (calibrate_command.cpp).
void addCalibrateCommands(CLI::App& calibrate, CommandSet& commands);
/// `linework calibrate handeye|convert` (calibrate_handeye_command.cpp).
void addHandEyeCommands(CLI::App& calibrate, CommandSet& commands);
/// `linework find` (find_command.cpp).
void addFindCommand(CLI::App& app, CommandSet& commands);
/// `linework track` (track_command.cpp).
void addTrackCommand(CLI::App& app, CommandSet& commands);
/// `linework tasks list|show|check` (tasks_command.cpp).
void addTasksCommands(CLI::App& app, CommandSet& commands);
/// `linework tasks teach` (tasks_teach_command.cpp), under `tasks`.
void addTasksTeachCommand(CLI::App& tasks, CommandSet& commands);
/// `linework run` (run_command.cpp).
void addRunCommand(CLI::App& app, CommandSet& commands);
/// `linework agent|send|mmi` (agent_command.cpp).
void addAgentCommands(CLI::App& app, CommandSet& commands);
/// `linework replay` (replay_command.cpp).
void addReplayCommand(CLI::App& app, CommandSet& commands);
/// `linework eval` (eval_command.cpp).
void addEvalCommand(CLI::App& app, CommandSet& commands);
/// `linework dataset import` (dataset_commands.cpp).
void addDatasetImportCommand(CLI::App& dataset, CommandSet& commands);
/// `linework tune-vf` (tune_vf_command.cpp).
void addTuneVfCommand(CLI::App& app, CommandSet& commands);
/// `linework apriltag` (apriltag_command.cpp).
void addAprilTagCommand(CLI::App& app, CommandSet& commands);
/// `linework capture` (capture_command.cpp).
void addCaptureCommand(CLI::App& app, CommandSet& commands);

}  // namespace linework::apps
