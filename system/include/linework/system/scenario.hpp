// The InsertBolt scenario, one wiring: the main job (`linework run`), `linework tune-vf` and
// the MoveVF and MoveFC benches all run the eight agents (runTask, run.hpp) on the task
// sheet, on the hardware the run is given, with the rates, noise and tolerances of the
// system configuration, the perturbation spec and the sheet. So a bench's figure predicts
// the main job's. These helpers derive the sheet a tool runs and read its results.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <linework/tasks/planner.hpp>
#include <linework/tasks/registry.hpp>

namespace linework::system {

/// The text of the sheet at `sheet_path` up to and including its first `command` line, with
/// the named fields of that line replaced (values as a sheet writes them, in its units,
/// e.g. {"lambda_0", "0.8"}); the comments and the lines before are kept as written.
/// Throws std::invalid_argument naming the sheet: it cannot be read or does not lex, it has
/// no `command` line, or a field is not one of the command's schema (the registry's).
std::string sheetUpTo(const std::string& sheet_path, const std::string& command,
                      const std::vector<std::pair<std::string, std::string>>& fields,
                      const tasks::CommandRegistry& registry);

/// The first record of `command` in the report; nullptr when there is none.
const tasks::CommandRecord* findRecord(const tasks::TaskReport& report, const std::string& command);

/// A key result as a number; NaN when the record has no such key or it is not a number.
double resultNumber(const tasks::CommandRecord& record, const std::string& key);

}  // namespace linework::system
