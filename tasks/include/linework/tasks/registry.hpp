// The command registry: each robot-language command is a schema (its fields, their
// types, units, ranges and checks) and a C++ handler function registered by name. The
// paper (section VI): "System designers can define any robot language by writing the
// corresponding program functions"; here a designer registers a CommandSchema and a
// CommandHandler, in code or from a shared-library plugin loaded at run time.
//
// ## Built-in commands (tasks/COMMANDS.md documents every field)
//
//   Find        VisionSystem       Find/Hole/Hole_RoadSide_CrossArm/Manual
//   MoveP       MotionPlanner      the paper's Table II (24 fields)
//   MoveVF      ArmController      stereo visual-feedback alignment (issue 7)
//   MoveFC      ArmController      force-controlled insertion (issue 7)
//   Gripper     ArmController      Gripper/RobotArm/Open|Close
//   Wait        TaskPlanner        Wait/<ms>
//   MoveVehicle VehicleController  MoveVehicle/Vehicle/<joint>/<value>[/<joint>/<value>...]
//
// addBuiltinCommands() registers their schemas; only Wait has a handler here (it
// sleeps, and an abort cuts it short). The others are run by agents that live in
// other modules (vision, servo through agents/): those bind their handlers with
// bind(), or the bus dispatches the line to the agent (planner.hpp).
//
// ## Checks against the DBs (SheetContext)
//
// An Arm field must name the Robot DB's arm: "RobotArm" (the paper's name for the one
// arm) or the Robot DB's name. A Frame must be "world", an object or feature of the
// Environment DB, or a link or named frame of the Robot DB. A Feature must be a feature
// of the Environment DB, of the schema's type when it gives one. "Is the MoveP target
// reachable" goes through SheetContext::reachable, an injected function, so tasks/ does
// not call the IK itself (`linework tasks` wires servo::ArmIk, apps/src/tasks_command.cpp);
// when it is empty the check is not made and the sheet gets a warning saying so. Without a robot or
// environment, the checks that need it are errors ("no Robot DB to check the arm against").
//
// ## Plugins
//
// loadPlugin(path) dlopen()s a shared library and calls its
//
//   extern "C" void linework_register_commands(linework::tasks::CommandRegistry&);
//
// on a fresh, empty registry; the commands it adds are then merged into this one. A
// file that does not load, a missing function, a name already registered (by the
// built-ins or another plugin) and an exception thrown by the function are errors
// (std::invalid_argument naming the file) and leave this registry unchanged. The
// library stays loaded while any registry copy that holds its commands lives. A plugin
// must be built against the same Linework headers (C++ ABI).
#pragma once

#include <Eigen/Geometry>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <linework/models/environment.hpp>
#include <linework/models/robot.hpp>
#include <linework/tasks/sheet.hpp>

namespace linework::tasks {

/// An interval of values in sheet units; open or closed at each end.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
  bool lo_open = false;
  bool hi_open = false;

  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  /// (lo, hi]: e.g. a speed that must be positive.
  static Range leftOpen(double lo, double hi) { return {lo, hi, true, false}; }
  bool contains(double v) const;
  /// "[0, 10]", "(0, 100]".
  std::string str() const;
};

/// One field of a command's schema.
struct FieldSpec {
  std::string name;  ///< Short name used in messages and by CommandLine::field().
  FieldKind kind = FieldKind::Number;
  std::string unit;                  ///< Sheet unit ("cm/s"); "" for none.
  double to_si = 1.0;                ///< SI value = sheet value * to_si (Number, Integer, Vector).
  std::optional<Range> range;        ///< In sheet units (Number, Integer, Vector).
  std::vector<std::string> choices;  ///< Choice.
  std::optional<models::FeatureType> feature_type;  ///< Feature: required type.
  std::string description;
  int size = 0;  ///< Vector: how many numbers (at least 1).
  /// A key=value message may leave it out (key_values.hpp); positional sheets ignore it.
  bool optional = false;

  static FieldSpec number(std::string name, std::string unit, double to_si, Range range,
                          std::string description);
  static FieldSpec integer(std::string name, std::string unit, double to_si, Range range,
                           std::string description);
  static FieldSpec choice(std::string name, std::vector<std::string> choices,
                          std::string description);
  static FieldSpec of(std::string name, FieldKind kind, std::string description);
  static FieldSpec feature(std::string name, std::optional<models::FeatureType> type,
                           std::string description);
  /// `size` numbers in one field, comma-separated; SI value = sheet value * to_si. A
  /// `range`, when set afterwards, applies to every number (in sheet units).
  static FieldSpec vector(std::string name, int size, std::string unit, double to_si,
                          std::string description);
  /// How many raw '/'-fields it takes: 16 for a Pose, 1 otherwise (JointTargets: the rest).
  int width() const;
};

/// "Is the arm able to put its TCP at T_frame_tcp (SI) given in `frame`?" nullopt when
/// yes, else the reason (e.g. "no inverse-kinematics solution within the joint limits").
using ReachabilityCheck = std::function<std::optional<std::string>(
    const std::string& arm, const Eigen::Isometry3d& T_frame_tcp, const std::string& frame)>;

/// What a sheet is checked against: the Robot DB, the Environment DB, the IK.
struct SheetContext {
  std::shared_ptr<const models::RobotModel> robot;
  std::shared_ptr<const models::Environment> environment;
  ReachabilityCheck reachable;  ///< Empty: reachability is not checked (a warning).

  /// "RobotArm" and the robot's name; empty without a robot.
  std::vector<std::string> armNames() const;
  /// "world", Environment objects and features, Robot links and named frames.
  bool hasFrame(const std::string& frame) const;
  /// Loads both DBs (ParseError on a bad file); `reachable` left empty.
  static SheetContext load(const std::string& robot_file, const std::string& scene_file);
};

/// Cross-field checks of a command, after every field was typed without error.
using CommandCheck =
    std::function<void(const CommandLine& line, const SheetContext& context, Diagnostics& out)>;

struct CommandSchema {
  std::string name;               ///< The command word, e.g. "MoveP": letters, digits, '_'.
  std::string agent;              ///< The agent that runs it, e.g. "MotionPlanner".
  std::string summary;            ///< One line for `linework tasks` listings.
  std::vector<FieldSpec> fields;  ///< After the command name; a JointTargets field last.
  CommandCheck check;             ///< Optional.

  /// "MoveP/arm/frame/velocity[cm/s]/..." for messages and listings; a Vector reads
  /// "covariance[36 numbers]" or, with a unit, "covariance[36 numbers, cm]".
  std::string usage() const;
  /// Number of raw fields after the name (-1 when a JointTargets field takes the rest).
  int rawFieldCount() const;
};

/// Status of one command's execution.
enum class CommandStatus { Succeeded, Failed, Aborted, Skipped };
/// "succeeded", "failed", "aborted", "skipped".
const char* toString(CommandStatus status);

/// What a handler (or an agent) reports back.
struct CommandResult {
  CommandStatus status = CommandStatus::Failed;
  std::string message;  ///< Why it failed, or a one-line outcome.
  /// Key results, e.g. {"error_mm", "0.21"}; in the order the handler adds them.
  std::vector<std::pair<std::string, std::string>> values;

  static CommandResult success(std::string message = {});
  static CommandResult failure(std::string message);
  static CommandResult aborted(std::string message = "aborted");
};

/// Shared flag that asks a running command to stop (TaskPlanner::abort). Copies share
/// the flag; thread-safe.
class CancelToken {
 public:
  CancelToken();
  void cancel() const;
  bool cancelled() const;
  /// Sleeps up to `duration`; returns false early when cancelled.
  bool waitFor(std::chrono::nanoseconds duration) const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

/// The C++ function that runs a command. It blocks until the command ends, polls or
/// waits on `cancel`, and reports failure by its result (exceptions are caught by the
/// planner and recorded as failures).
using CommandHandler = std::function<CommandResult(const CommandLine&, const CancelToken&)>;

class CommandRegistry {
 public:
  /// The plugin entry point's name and signature.
  static constexpr const char* kPluginEntry = "linework_register_commands";
  using PluginEntry = void (*)(CommandRegistry&);

  CommandRegistry();
  ~CommandRegistry();
  CommandRegistry(const CommandRegistry&);
  CommandRegistry& operator=(const CommandRegistry&);
  CommandRegistry(CommandRegistry&&) noexcept;
  CommandRegistry& operator=(CommandRegistry&&) noexcept;

  /// A registry holding the built-in commands.
  static CommandRegistry withBuiltins();

  /// Registers `schema` with `handler` (may be empty: bind() later). Throws
  /// std::invalid_argument for a duplicate name ("command 'MoveP' is already registered
  /// (built-in)") or a bad schema (empty or non-word name, no agent, a JointTargets
  /// field not last, a Choice without choices, a Vector of size < 1, a range with lo > hi).
  void add(CommandSchema schema, CommandHandler handler = {}, std::string origin = "built-in");
  /// Sets the handler of a registered command. Throws std::invalid_argument if unknown.
  void bind(const std::string& name, CommandHandler handler);

  const CommandSchema* find(const std::string& name) const;  ///< nullptr if unknown.
  bool hasHandler(const std::string& name) const;
  /// "built-in" or the plugin file that added it; "" if unknown.
  std::string origin(const std::string& name) const;
  std::vector<std::string> names() const;  ///< Sorted.

  /// Runs the command's handler in this thread. A command without a handler fails with
  /// "no handler for 'MoveP' in this process (the MotionPlanner agent runs it)".
  CommandResult run(const CommandLine& line, const CancelToken& cancel) const;

  /// Loads a plugin (see the file comment). Throws std::invalid_argument:
  ///   "cannot load plugin 'F': <dlerror>"
  ///   "plugin 'F' has no function linework_register_commands"
  ///   "plugin 'F': command 'X' is already registered (built-in)"
  ///   "plugin 'F' failed to register its commands: <what>"
  void loadPlugin(const std::string& path);

 private:
  struct Entry {
    CommandSchema schema;
    CommandHandler handler;
    std::string origin;
  };
  // Declared first so that it is destroyed last: handlers may live in a plugin.
  std::vector<std::shared_ptr<void>> plugins_;
  std::map<std::string, Entry> entries_;
};

/// Registers Find, MoveP, MoveVF, MoveFC, Gripper, Wait and MoveVehicle (COMMANDS.md).
void addBuiltinCommands(CommandRegistry& registry);

/// How typeLine() names a field in its messages.
enum class FieldNaming {
  Positional,  ///< "MoveP field 4 (velocity)": counted from 1 at the command name (sheets).
  KeyValue,    ///< "field 'velocity'": for key=value messages (key_values.hpp).
};

/// Typed fields of a raw line against `schema` (used by buildCommandTable). Errors go to
/// `out`; returns nullopt when there was any. Every field of the schema is typed,
/// `optional` or not.
std::optional<CommandLine> typeLine(const RawLine& raw, const CommandSchema& schema,
                                    const SheetContext& context, Diagnostics& out,
                                    FieldNaming naming = FieldNaming::Positional);

}  // namespace linework::tasks
