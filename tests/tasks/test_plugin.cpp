// A command plugin for the tests: adds Beep/<frequency Hz>/<duration ms>, run by the
// TaskPlanner itself. LINEWORK_TEST_PLUGIN_MODE selects misbehaviour for the error tests:
// "duplicate" also registers Wait (a built-in), "throw" throws from the entry point.
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <linework/tasks/registry.hpp>

extern "C" void linework_register_commands(linework::tasks::CommandRegistry& registry) {
  using namespace linework::tasks;
  const char* mode_env = std::getenv("LINEWORK_TEST_PLUGIN_MODE");
  const std::string mode = mode_env ? mode_env : "";
  if (mode == "throw") throw std::runtime_error("the beeper is not connected");
  CommandSchema s;
  s.name = "Beep";
  s.agent = "TaskPlanner";
  s.summary = "Beep (test plugin)";
  s.fields = {FieldSpec::number("frequency", "Hz", 1.0, Range::closed(20, 20000), "Pitch"),
              FieldSpec::integer("duration", "ms", 1e-3, Range::closed(1, 1000), "Length")};
  registry.add(std::move(s), [](const CommandLine& line, const CancelToken&) {
    CommandResult r = CommandResult::success("beeped");
    r.values.emplace_back("frequency_hz", line.field("frequency").text);
    return r;
  });
  if (mode == "duplicate") {
    CommandSchema w;
    w.name = "Wait";
    w.agent = "TaskPlanner";
    registry.add(std::move(w));
  }
}
