// Task sheets: the robot language of the Task knowledge DB (He & Tatsuno, sections
// III-A and IV-B-2; DESIGN.md section 5) and the typed command table built from them.
//
// ## The sheet
//
// A task sheet is a text file, one command per line (the paper: "a statement of one
// command is written within a line ... command name and parameter data are divided by
// the character /"):
//
//   # Insert the bolt into the road-side hole.       <- '#' starts a comment to the end
//   Find/Hole/Hole_RoadSide_CrossArm/Manual              of the line
//   MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/<16 numbers>/FALSE
//
// Lexing rules: lines end at "\n" ("\r\n" is accepted); everything from the first '#'
// on is a comment; blank lines and comment lines are skipped; a line is split at every
// '/', and spaces and tabs around a field are trimmed (the column of a field is that
// of its first non-blank character). An empty field ("a//b", a trailing '/') and a
// control character are errors. The first field is the command name. A Vector field
// (FieldKind::Vector) is one field of comma-separated numbers, e.g. `0.5,0,1e-6`; blanks
// around each number are trimmed.
//
// The Task knowledge DB is a folder of sheets named `TaskOrder_<Task>.txt` (the
// paper's "TaskOlder_InsertBolt.txt", spelt right); a TaskInstruction names <Task>.
//
// ## The command table (the paper's TpMakeCommandTable, Table I)
//
// buildCommandTable() lexes the sheet and types every line against the command's
// schema in a CommandRegistry (registry.hpp): field count, numbers, ranges, names of
// arms, frames and features in the Robot and Environment DBs (SheetContext), and the
// command's own cross-field checks (e.g. "is the MoveP target reachable"). Values are
// converted from the sheet's units (the paper's cm, cm/s, deg/s, ms; N, mm for force
// control) to SI at this boundary, so a CommandLine holds metres, radians, seconds.
//
// Every problem becomes a Diagnostic "file:line:column: message" and the whole sheet is
// checked, so a user sees all of them at once. A table with an error is not run
// (TaskPlanner::execute refuses it); loadCommandTable() throws the first error as a
// models::ParseError, whose what() has the same text.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <linework/models/errors.hpp>

namespace linework::tasks {

class CommandRegistry;
struct SheetContext;

enum class Severity { Warning, Error };

/// One problem in a sheet (or a warning about a line that was accepted).
struct Diagnostic {
  Severity severity = Severity::Error;
  models::SourceLocation where;
  std::string message;

  /// Errors: "file:line:column: message" (the text of models::ParseError);
  /// warnings: "file:line:column: warning: message".
  std::string str() const;
};

/// Collects diagnostics while a sheet is checked.
class Diagnostics {
 public:
  void error(const models::SourceLocation& where, std::string message);
  void warning(const models::SourceLocation& where, std::string message);
  const std::vector<Diagnostic>& all() const { return items_; }
  std::size_t errorCount() const;
  std::size_t warningCount() const;

 private:
  std::vector<Diagnostic> items_;
};

/// One '/'-separated field as written.
struct RawField {
  std::string text;  ///< Trimmed of surrounding blanks; never empty in a lexed line.
  int column = 0;    ///< 1-based column of its first character.
};

/// One command line as written.
struct RawLine {
  models::SourceLocation where;  ///< Line, and the column of the command name.
  std::string text;              ///< The line without its comment, trimmed.
  std::vector<RawField> fields;  ///< fields[0] is the command name.
};

/// The lines of a sheet, split into fields. Lines with lexical errors are left out and
/// the errors are in `diagnostics`.
struct LexedSheet {
  std::string file;
  std::vector<RawLine> lines;
  std::vector<Diagnostic> diagnostics;
};

/// Splits `text` into command lines (rules in the file comment). `file` names the
/// sheet in locations. Never throws.
LexedSheet lexSheet(std::string_view text, const std::string& file);

/// How a field is typed and checked (see FieldSpec in registry.hpp).
enum class FieldKind {
  Name,          ///< A word: letters, digits, '_', '-', '.'.
  Choice,        ///< One of a fixed list of words (exact spelling).
  Number,        ///< A finite real number, converted to SI.
  Integer,       ///< A whole number, converted to SI.
  Boolean,       ///< TRUE or FALSE (any case); the paper's FALSH reads as FALSE, with a warning.
  Arm,           ///< An arm of the Robot DB.
  Frame,         ///< A frame of the Environment DB ("world", objects, features) or the robot.
  Feature,       ///< A feature of the Environment DB (optionally of one type).
  Pose,          ///< 16 fields: the paper's 4x4 matrix, row major, translation in cm.
  JointTargets,  ///< The rest of the line as pairs joint/value of platform joints.
  Vector,        ///< One field of FieldSpec::size comma-separated finite numbers, to SI.
};

/// A field of a typed command line. Only the members of its kind are meaningful.
struct FieldValue {
  std::string name;  ///< The schema's field name, e.g. "velocity".
  FieldKind kind = FieldKind::Name;
  std::string text;  ///< As written (a Pose: its 16 fields joined by '/'; a Vector: with commas).
  models::SourceLocation where;
  double value = 0.0;  ///< Number, Integer: in SI (the schema's conversion applied).
  bool flag = false;   ///< Boolean.
  std::string word;    ///< Name, Choice, Arm, Frame, Feature.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< Pose, translation in m.
  /// JointTargets: (joint name, position in rad or m), in the order written.
  std::vector<std::pair<std::string, double>> joints;
  std::vector<double> numbers;  ///< Vector: in SI, in the order written.
};

/// One typed, checked command of the command table.
struct CommandLine {
  std::string command;             ///< e.g. "MoveP".
  std::string agent;               ///< The agent that runs it (from the schema).
  models::SourceLocation where;    ///< The line (column of the command name).
  std::string text;                ///< The line as written, without its comment.
  std::vector<FieldValue> fields;  ///< In schema order, the command name not included.

  /// The field of that schema name; throws std::out_of_range naming it.
  const FieldValue& field(std::string_view name) const;
  bool has(std::string_view name) const;
  double number(std::string_view name) const { return field(name).value; }
  bool flag(std::string_view name) const { return field(name).flag; }
  const std::string& word(std::string_view name) const { return field(name).word; }
  const Eigen::Isometry3d& pose(std::string_view name) const { return field(name).pose; }
};

/// The paper's command table: the commands of one sheet (or one message) in order.
struct CommandTable {
  std::string task;                   ///< The task name ("InsertBolt"), or "" for a single command.
  std::string source_file;            ///< The sheet, or "<message>".
  std::vector<CommandLine> commands;  ///< Only lines without errors.
  std::vector<Diagnostic> diagnostics;

  bool ok() const;  ///< No error diagnostics.
  std::size_t errorCount() const;
  std::size_t warningCount() const;
  /// Every diagnostic's str(), one a line, in line order.
  std::string diagnosticsText() const;
};

/// TpMakeCommandTable on sheet text: lexes, types and checks every line (file comment).
/// Never throws for bad input; see the table's diagnostics.
CommandTable buildCommandTable(std::string_view text, const std::string& file,
                               const CommandRegistry& registry, const SheetContext& context);

/// The same on a file. A file that cannot be read is one error located at the file.
CommandTable readCommandTable(const std::string& path, const CommandRegistry& registry,
                              const SheetContext& context);

/// readCommandTable(), throwing the first error as models::ParseError.
CommandTable loadCommandTable(const std::string& path, const CommandRegistry& registry,
                              const SheetContext& context);

/// One executable task of a Task knowledge DB.
struct TaskEntry {
  std::string name;  ///< "InsertBolt".
  std::string path;  ///< ".../TaskOrder_InsertBolt.txt".
};

/// The Task knowledge DB: a folder of `TaskOrder_<Task>.txt` sheets.
class TaskDb {
 public:
  static constexpr std::string_view kPrefix = "TaskOrder_";
  static constexpr std::string_view kSuffix = ".txt";

  /// Throws std::invalid_argument when `folder` is not a readable folder.
  explicit TaskDb(std::string folder);

  const std::string& folder() const { return folder_; }
  /// The tasks, sorted by name.
  std::vector<TaskEntry> list() const;
  /// The sheet of `task` (TpSearchTaskKnowledgeDataBase). Throws std::invalid_argument
  /// "no task 'X' in DIR (no TaskOrder_X.txt); tasks: A, B" when absent.
  std::string sheetPath(const std::string& task) const;

 private:
  std::string folder_;
};

}  // namespace linework::tasks
