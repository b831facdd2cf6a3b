// The task planner (He & Tatsuno, section IV-B-2, Fig. 8): receive a task instruction
// (TpReceiveMessage), expand it into the command table of its sheet
// (TpMakeCommandTable), and run the table in order (TpExecuteCommandTable), sending
// each command to the agent that runs it and waiting for its result.
//
// ## Input
//
// receive(command, contents) takes the two parts of the paper's message after the
// sender: ("TaskInstruction", "InsertBolt") reads TaskOrder_InsertBolt.txt from the
// Task knowledge DB folder; any other command is one command line,
// ("MoveP", "RobotArm/...") -> a table of one command (the paper's "IF the command is
// not a task instruction: save the command to the Command table"). The planner does
// not parse bus messages itself: the bus agent (agents/) splits the message and calls
// receive(), so tasks/ does not depend on agents/.
//
// ## Execution
//
// execute(table) refuses a table with errors (throws the first one as
// models::ParseError: nothing runs). Otherwise it runs the commands in order through a
// CommandDispatcher: LocalDispatcher calls the registry's handler in this process; the
// bus (agents/) implements the same interface by sending the line to
// CommandLine::agent and waiting for the reply. It stops at the first command that does
// not succeed; the report names it by file:line ("TaskOrder_InsertBolt.txt:12: MoveVF
// failed: lost features"), the remaining commands are Skipped.
//
// ## Control (thread-safe; call from any thread while execute() runs on another)
//
//   pause()   the command in flight finishes; the next one waits.     Running -> Paused
//   resume()  continue.                                               Paused -> Running
//   step()    when paused, run exactly one command and pause again; when running, the
//             same as pause().
//   abort()   cancel the command in flight (its CancelToken; the handler decides how
//             to stop safely), run nothing more; the report is Aborted.
//
// Pause acts between commands: a motion in flight is not frozen halfway (that is the
// arm controller's stop, not the planner's). Options::start_paused gives single-step
// mode from the first command.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <linework/tasks/registry.hpp>
#include <linework/tasks/sheet.hpp>

namespace linework::tasks {

/// Sends a command to the agent that runs it (line.agent) and waits for its result.
/// May throw; the planner records an exception as a failure with its what().
class CommandDispatcher {
 public:
  virtual ~CommandDispatcher() = default;
  virtual CommandResult dispatch(const CommandLine& line, const CancelToken& cancel) = 0;
};

/// In-process dispatch: calls the handler registered for the command.
class LocalDispatcher : public CommandDispatcher {
 public:
  explicit LocalDispatcher(const CommandRegistry& registry) : registry_(registry) {}
  CommandResult dispatch(const CommandLine& line, const CancelToken& cancel) override {
    return registry_.run(line, cancel);
  }

 private:
  const CommandRegistry& registry_;
};

enum class PlannerState { Idle, Running, Paused };
const char* toString(PlannerState state);

enum class TaskStatus { Succeeded, Failed, Aborted };
const char* toString(TaskStatus status);

/// The result record of one command.
struct CommandRecord {
  std::size_t index = 0;  ///< 0-based position in the table.
  std::string command;
  std::string agent;
  models::SourceLocation where;
  CommandStatus status = CommandStatus::Skipped;
  double duration_s = 0.0;  ///< Wall time of dispatch() (0 when skipped).
  std::string message;
  std::vector<std::pair<std::string, std::string>> values;  ///< Key results.
};

struct TaskReport {
  std::string task;
  std::string source_file;
  TaskStatus status = TaskStatus::Succeeded;
  /// "" on success; else "file:line: <Command> failed: <why>" or "... aborted ...".
  std::string message;
  std::optional<std::size_t> stopped_at;  ///< Index of the failed/aborted command.
  std::vector<CommandRecord> records;     ///< One per command of the table.
  double duration_s = 0.0;

  /// One line per command ("1 Find  succeeded 0.12 s ..."), then the outcome.
  std::string summary() const;
};

class TaskPlanner {
 public:
  struct Options {
    std::string task_db = "tasks/sheets";  ///< The Task knowledge DB folder.
    bool start_paused = false;             ///< Single-step from the first command.
  };
  /// Called when a command starts (record.status Skipped, duration 0) and when it ends.
  using Observer = std::function<void(const CommandRecord& record, bool finished)>;

  /// The registry, dispatcher and context must outlive the planner.
  TaskPlanner(const CommandRegistry& registry, SheetContext context, CommandDispatcher& dispatcher,
              Options options);
  TaskPlanner(const CommandRegistry& registry, SheetContext context, CommandDispatcher& dispatcher);

  /// TpReceiveMessage + TpMakeCommandTable (file comment). Throws models::ParseError for
  /// the first error of the sheet or line, std::invalid_argument for an unknown task.
  CommandTable receive(std::string_view command, std::string_view contents) const;
  /// The command table of a task of the Task knowledge DB; diagnostics not thrown.
  CommandTable makeCommandTable(const std::string& task) const;

  /// TpExecuteCommandTable: blocks until the table ends, fails or is aborted. Throws
  /// models::ParseError when the table has errors, std::logic_error when called while
  /// another execute() runs.
  TaskReport execute(const CommandTable& table);
  /// receive() then execute().
  TaskReport run(std::string_view command, std::string_view contents);

  void pause();
  void resume();
  void step();
  void abort();

  PlannerState state() const;
  /// Index of the command in flight or the next to run (0 when idle).
  std::size_t currentIndex() const;
  /// Blocks until state() == wanted or the timeout passes; true when reached.
  bool waitForState(PlannerState wanted, std::chrono::milliseconds timeout) const;

  /// Takes effect at the next execute(); the observer runs on the execute() thread.
  void setObserver(Observer observer);
  const SheetContext& context() const { return context_; }

 private:
  const CommandRegistry& registry_;
  SheetContext context_;
  CommandDispatcher& dispatcher_;
  Options options_;
  Observer observer_;

  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  bool executing_ = false;
  bool paused_ = false;
  bool aborted_ = false;
  std::size_t step_credits_ = 0;
  std::size_t current_ = 0;
  PlannerState state_ = PlannerState::Idle;
  std::optional<CancelToken> cancel_;
};

}  // namespace linework::tasks
