// Typed key=value message fields, checked by the schemas the task sheets use.
//
// Agents exchange messages `Sender/Command/field/field/...` (agents/message.hpp). An
// internal command such as ControlMoveP carries its parameters as `name=value` fields
// instead of the sheet's positional ones, e.g.
//
//   MotionPlanner/ControlMoveP/frame=world/velocity=5/target=1,0,0,41.2,...,0,0,0,1
//
// in any order. The names and kinds are those of a CommandSchema (registry.hpp), and a
// value is typed exactly as typeLine() types the sheet field: the same sheet units
// (velocity in cm/s, a Pose's translation in cm), ranges and checks against the Robot and
// Environment DBs (SheetContext), and the schema's cross-field check. So a command has one
// schema whether it comes from a sheet or from another agent.
//
// Value forms: a Pose is its 16 numbers comma-separated (the paper's 4x4 matrix, row
// major); a Vector is its FieldSpec::size numbers comma-separated; every other kind is
// written as in a sheet. Blanks around a name, a value and each comma-separated number
// are trimmed. A field the schema marks `optional` may be left out; JointTargets fields
// have no key=value form.
//
// KeyValueWriter is the sending side: it converts SI values to the schema's units and
// prints numbers with 17 significant digits, so the receiver gets back the SI values to
// within the rounding of the unit conversion.
#pragma once

#include <Eigen/Geometry>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include <linework/models/errors.hpp>
#include <linework/tasks/registry.hpp>
#include <linework/tasks/sheet.hpp>

namespace linework::tasks {

/// Types the key=value fields of a message against `schema`: each field is `name=value`
/// (split at the first '='), in any order; every non-optional field of the schema exactly
/// once. Values are typed as typeLine() types a sheet field, with messages that name the
/// field ("field 'velocity': 500 cm/s is out of range (0, 100] cm/s").
///
/// Errors go to `out`, located at `where` (file = where.file, line = where.line), column =
/// the 1-based index of the offending field in `fields`, or where.column for errors of the
/// whole message. The message errors, each one line:
///   "expected name=value, got 'abc'"
///   "Cmd: unknown field 'x' (fields: a, b, c)"
///   "Cmd: field 'a' given twice"
///   "Cmd: missing field 'target' (usage: <schema.usage()>)"
///   "Cmd: field 'joints' is joint targets, which have no key=value form"
///   "field 'target': a pose needs 16 comma-separated numbers, found 3"
/// Every such error is reported; the values are typed only when there is none.
///
/// Returns nullopt when there was an error. The CommandLine has the fields in schema
/// order; a missing optional field is absent (CommandLine::has() is false), and the
/// schema's check sees the line without it (it must test has() before field(), which
/// throws std::out_of_range through this function). where = `where`; text =
/// "Cmd/" + the fields joined by '/'. Empty `fields` are valid when every field of the
/// schema is optional: a line without fields.
std::optional<CommandLine> typeKeyValues(const std::vector<std::string>& fields,
                                         const CommandSchema& schema, const SheetContext& context,
                                         const models::SourceLocation& where, Diagnostics& out);

/// The writer's side: builds `name=value` fields in the schema's units, in the order
/// written, so that typeKeyValues() gives back the SI values: a Number or Vector value
/// within one rounding each way of the unit conversion (numbers are printed with 17
/// significant digits, which parse back exactly), a Pose's translation the same (m -> cm
/// -> m) and its rotation re-orthonormalised by the reader (models::fromPaper16).
///
/// Throws std::invalid_argument naming the command and the field when the name is not in
/// the schema ("Cmd: unknown field 'x' (fields: a, b, c)"), the field's kind does not match
/// the method ("Cmd: field 'a' is a number, not a pose"), it was written already ("Cmd:
/// field 'a' given twice"), a value is not finite or overflows in the schema's unit, a
/// Vector has the wrong size, or an Integer is not a whole number of its unit (within
/// 1e-9 relative; it is then written rounded). Ranges and names are not checked here: the
/// reader checks them. A throwing call leaves fields() unchanged.
class KeyValueWriter {
 public:
  /// Keeps a copy of `schema`'s name and fields.
  explicit KeyValueWriter(const CommandSchema& schema);

  /// Number, Integer. (The parameter is not `si_value`: <signal.h> defines that as a macro.)
  KeyValueWriter& number(const std::string& name, double si);
  /// Name, Choice, Arm, Frame, Feature; written as given.
  KeyValueWriter& word(const std::string& name, const std::string& word);
  KeyValueWriter& flag(const std::string& name, bool value);  ///< Boolean: TRUE or FALSE.
  /// Pose: the 16 numbers of models::toPaper16 (translation m -> cm), comma-separated.
  KeyValueWriter& pose(const std::string& name, const Eigen::Isometry3d& T_si);
  /// Vector: exactly the schema's size of numbers.
  KeyValueWriter& vector(const std::string& name, const std::vector<double>& si_values);

  /// The `name=value` fields, in the order written.
  const std::vector<std::string>& fields() const { return fields_; }

 private:
  /// The field `name` when its kind is one of `kinds`; throws otherwise (`method` says
  /// what the caller writes, e.g. "a pose").
  const FieldSpec& spec(const std::string& name, std::initializer_list<FieldKind> kinds,
                        const char* method) const;
  KeyValueWriter& add(const FieldSpec& spec, const std::string& value);

  std::string command_;
  std::vector<FieldSpec> specs_;
  std::vector<std::string> fields_;
  std::vector<std::string> written_;  ///< Names in fields_, in order.
};

}  // namespace linework::tasks
