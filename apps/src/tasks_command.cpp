// `linework tasks list|show|check`: the Task knowledge DB from the command line (the
// paper's Task teaching editor; `teach` is tasks_teach_command.cpp).
//
// Sheets are checked against the Robot DB and Environment DB (--robot, --scene). "Is the
// MoveP target reachable" is answered by servo/'s inverse kinematics (servo::ArmIk:
// closed form for the lw6 arm, numerical otherwise) at the Robot DB's present platform
// state, the IK seeded with the present arm state.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>

#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/system/system.hpp>
#include <linework/tasks/registry.hpp>
#include <linework/tasks/sheet.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"

namespace linework::apps {

namespace {

struct TasksArgs {
  std::string robot_file;
  std::string scene_file;
  std::string db;
  std::vector<std::string> plugins;
  std::string target;  // show: NAME or FILE; check: FILE
};

tasks::CommandRegistry makeRegistry(const TasksArgs& args) {
  tasks::CommandRegistry registry = tasks::CommandRegistry::withBuiltins();
  for (const auto& p : args.plugins) registry.loadPlugin(p);
  return registry;
}

// The SI unit a sheet unit converts to (COMMANDS.md); "" when it is already SI.
std::string siUnit(const std::string& unit) {
  static const std::map<std::string, std::string> si = {
      {"cm", "m"},        {"mm", "m"}, {"cm/s", "m/s"}, {"mm/s", "m/s"},       {"deg", "rad"},
      {"deg/s", "rad/s"}, {"ms", "s"}, {"N/mm", "N/m"}, {"N*m/deg", "N*m/rad"}};
  const auto it = si.find(unit);
  return it == si.end() ? std::string() : it->second;
}

std::string number(double v) {
  if (v == 0.0) v = 0.0;  // no "-0"
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

void printTable(const tasks::CommandTable& table, const tasks::CommandRegistry& registry) {
  std::cout << (table.task.empty() ? std::string("(sheet)") : table.task) << " ("
            << table.source_file << "): " << table.commands.size() << " commands\n";
  std::size_t i = 0;
  for (const auto& line : table.commands) {
    std::cout << "  " << ++i << "  line " << line.where.line << "  " << line.command << " -> "
              << line.agent << "\n";
    const tasks::CommandSchema* schema = registry.find(line.command);
    for (std::size_t k = 0; k < line.fields.size(); ++k) {
      const tasks::FieldValue& f = line.fields[k];
      const tasks::FieldSpec* spec =
          schema && k < schema->fields.size() ? &schema->fields[k] : nullptr;
      char name[32];
      std::snprintf(name, sizeof name, "%-22s", f.name.c_str());
      std::cout << "       " << name;
      switch (f.kind) {
        case tasks::FieldKind::Number:
        case tasks::FieldKind::Integer: {
          const std::string unit = spec ? spec->unit : "";
          std::cout << f.text << (unit.empty() ? "" : " " + unit);
          if (const std::string si = siUnit(unit); !si.empty())
            std::cout << "  (" << number(f.value) << " " << si << ")";
          break;
        }
        case tasks::FieldKind::Boolean:
          std::cout << (f.flag ? "TRUE" : "FALSE");
          break;
        case tasks::FieldKind::Pose: {
          const Eigen::Vector3d t = f.pose.translation();
          const Eigen::Vector3d rpy = models::toRpy(f.pose.linear()) * 180.0 / std::numbers::pi;
          std::cout << "xyz [m] (" << number(t.x()) << ", " << number(t.y()) << ", "
                    << number(t.z()) << "), rpy [deg] (" << number(rpy.x()) << ", "
                    << number(rpy.y()) << ", " << number(rpy.z()) << ")";
          break;
        }
        case tasks::FieldKind::JointTargets:
          std::cout << f.text;
          break;
        default:
          std::cout << f.word;
      }
      std::cout << "\n";
    }
  }
}

void printDiagnostics(const tasks::CommandTable& table) {
  std::cout.flush();
  std::cerr << table.diagnosticsText();
  std::cerr.flush();
}

// The TaskPlanner's own sheet check: IK reachability at the present state (file comment).
tasks::SheetContext context(const TasksArgs& args) {
  return system::checkedContext(args.robot_file, args.scene_file);
}

int list(const TasksArgs& args) {
  const tasks::TaskDb db(args.db);
  const tasks::CommandRegistry registry = makeRegistry(args);
  const tasks::SheetContext ctx = context(args);
  const auto entries = db.list();
  std::cout << "Task knowledge DB " << db.folder() << ": " << entries.size() << " task"
            << (entries.size() == 1 ? "" : "s") << "\n";
  for (const auto& e : entries) {
    const tasks::CommandTable t = tasks::readCommandTable(e.path, registry, ctx);
    std::string commands;
    for (const auto& c : t.commands) commands += (commands.empty() ? "" : " -> ") + c.command;
    std::cout << "  " << e.name << "  (" << t.commands.size() << " commands"
              << (t.ok() ? ""
                         : ", " + std::to_string(t.errorCount()) +
                               " errors: run `linework "
                               "tasks check " +
                               e.path + "`")
              << ")  " << commands << "\n";
  }
  return 0;
}

int show(const TasksArgs& args) {
  const tasks::CommandRegistry registry = makeRegistry(args);
  const tasks::SheetContext ctx = context(args);
  std::string path = args.target;
  if (path.find('/') == std::string::npos && path.find(".txt") == std::string::npos)
    path = tasks::TaskDb(args.db).sheetPath(args.target);
  const tasks::CommandTable t = tasks::readCommandTable(path, registry, ctx);
  if (!t.ok()) {
    printDiagnostics(t);
    return 2;
  }
  printTable(t, registry);
  printDiagnostics(t);
  return 0;
}

int check(const TasksArgs& args) {
  const tasks::CommandRegistry registry = makeRegistry(args);
  const tasks::SheetContext ctx = context(args);
  const tasks::CommandTable t = tasks::readCommandTable(args.target, registry, ctx);
  printDiagnostics(t);
  if (!t.ok()) {
    std::cerr << args.target << ": " << t.errorCount() << " error"
              << (t.errorCount() == 1 ? "" : "s") << "; nothing would run\n";
    return 2;
  }
  std::cout << args.target << ": ok, " << t.commands.size() << " commands, " << t.warningCount()
            << " warning" << (t.warningCount() == 1 ? "" : "s") << "\n";
  return 0;
}

}  // namespace

void addTasksCommands(CLI::App& app, CommandSet& commands) {
  auto args = std::make_shared<TasksArgs>();
  CLI::App* tasks_cmd =
      app.add_subcommand("tasks", "Task knowledge DB: list, show, check and teach task sheets");
  tasks_cmd->require_subcommand(1);
  const auto common = [&](CLI::App* sub) {
    addRobotAndScene(sub, args->robot_file, args->scene_file);
    sub->add_option("--plugin", args->plugins,
                    "Shared library adding commands (linework_register_commands); repeatable");
  };
  const auto dbOption = [&](CLI::App* sub) {
    args->db = dataFile("tasks/sheets");
    sub->add_option("--db", args->db, "Task knowledge DB folder (TaskOrder_<Task>.txt)")
        ->capture_default_str();
  };

  CLI::App* list_cmd = tasks_cmd->add_subcommand("list", "List the tasks of the Task knowledge DB");
  dbOption(list_cmd);
  common(list_cmd);
  commands.add(list_cmd, [args] { return list(*args); });

  CLI::App* show_cmd =
      tasks_cmd->add_subcommand("show", "Print a task's command table, every field typed (SI)");
  show_cmd->add_option("NAME", args->target, "Task name (InsertBolt) or sheet file")->required();
  dbOption(show_cmd);
  common(show_cmd);
  commands.add(show_cmd, [args] { return show(*args); });

  CLI::App* check_cmd = tasks_cmd->add_subcommand(
      "check", "Check a task sheet against the DBs; exit 2 with file:line:column errors");
  check_cmd->add_option("FILE", args->target, "Task sheet")->required();
  common(check_cmd);
  commands.add(check_cmd, [args] { return check(*args); });

  addTasksTeachCommand(*tasks_cmd, commands);
}

}  // namespace linework::apps
