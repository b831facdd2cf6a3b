// The command registry: built-in schemas, registering commands in code, handlers, and
// plugins loaded at run time, with the error texts.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include <linework/tasks/registry.hpp>
#include <linework/tasks/sheet.hpp>

namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using namespace linework::tasks;

// Every one of these must throw std::invalid_argument with this text.
std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

CommandLine lineOf(const CommandRegistry& r, const std::string& text) {
  const CommandTable t = buildCommandTable(text, "t.txt", r, SheetContext{});
  EXPECT_TRUE(t.ok()) << t.diagnosticsText();
  return t.commands.at(0);
}

TEST(Registry, BuiltinsAreTheTaskCommandsWithTheirAgents) {
  const CommandRegistry r = CommandRegistry::withBuiltins();
  EXPECT_THAT(r.names(),
              ElementsAre("Find", "Gripper", "MoveFC", "MoveP", "MoveVF", "MoveVehicle", "Wait"));
  EXPECT_EQ(r.find("Find")->agent, "VisionSystem");
  EXPECT_EQ(r.find("MoveP")->agent, "MotionPlanner");
  EXPECT_EQ(r.find("MoveVehicle")->agent, "VehicleController");
  EXPECT_EQ(r.find("MoveP")->rawFieldCount(), 23);  // Table II: 24 with the name
  EXPECT_EQ(r.find("MoveVF")->rawFieldCount(), 13);
  EXPECT_EQ(r.find("MoveFC")->rawFieldCount(), 14);
  EXPECT_EQ(r.find("MoveVehicle")->rawFieldCount(), -1);
  EXPECT_EQ(r.find("Wait")->usage(), "Wait/duration[ms]");
  EXPECT_EQ(r.find("Find")->usage(), "Find/Hole|Bolt|Object|Point|Edge/target/Manual|Auto");
  EXPECT_EQ(r.origin("MoveP"), "built-in");
  EXPECT_EQ(r.find("Nope"), nullptr);
  EXPECT_TRUE(r.hasHandler("Wait"));
  EXPECT_FALSE(r.hasHandler("MoveP"));
}

TEST(Registry, ACommandWithoutAHandlerFailsNamingItsAgent) {
  const CommandRegistry r = CommandRegistry::withBuiltins();
  CommandLine line;
  line.command = "MoveVF";
  const CommandResult res = r.run(line, CancelToken{});
  EXPECT_EQ(res.status, CommandStatus::Failed);
  EXPECT_EQ(res.message,
            "no handler for 'MoveVF' in this process (the ArmController agent runs it)");
}

TEST(Registry, WaitSleepsAndAnAbortCutsItShort) {
  const CommandRegistry r = CommandRegistry::withBuiltins();
  const CommandResult ok = r.run(lineOf(r, "Wait/1"), CancelToken{});
  EXPECT_EQ(ok.status, CommandStatus::Succeeded);
  ASSERT_EQ(ok.values.size(), 1u);
  EXPECT_EQ(ok.values[0].first, "waited_ms");
  EXPECT_EQ(ok.values[0].second, "1");
  // An hour's wait, cancelled from another thread: the result says aborted. (Had the
  // cancel been lost, this would hang, not fail: ctest's timeout catches that.)
  CancelToken token;
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    token.cancel();
  });
  const CommandResult cut = r.run(lineOf(r, "Wait/3600000"), token);
  canceller.join();
  EXPECT_EQ(cut.status, CommandStatus::Aborted);
  EXPECT_EQ(cut.message, "wait aborted");
}

// The paper's promise: a designer defines a new command by writing its function.
TEST(Registry, ACommandRegisteredInCodeIsParsedCheckedAndRun) {
  CommandRegistry r = CommandRegistry::withBuiltins();
  CommandSchema s;
  s.name = "Tighten";
  s.agent = "ArmController";
  s.fields = {FieldSpec::number("torque", "N*m", 1.0, Range::leftOpen(0, 80), "Torque"),
              FieldSpec::choice("direction", {"CW", "CCW"}, "Sense")};
  s.check = [](const CommandLine& line, const SheetContext&, Diagnostics& out) {
    if (line.word("direction") == "CCW" && line.number("torque") > 40)
      out.error(line.field("torque").where, "loosening above 40 N*m strips the thread");
  };
  double seen_torque = 0;
  r.add(std::move(s), [&](const CommandLine& line, const CancelToken&) {
    seen_torque = line.number("torque");
    return CommandResult::success("tight");
  });
  EXPECT_EQ(r.run(lineOf(r, "Tighten/35/CW"), CancelToken{}).message, "tight");
  EXPECT_DOUBLE_EQ(seen_torque, 35.0);
  const CommandTable bad = buildCommandTable("Tighten/50/CCW", "t.txt", r, SheetContext{});
  EXPECT_EQ(bad.diagnosticsText(), "t.txt:1:9: loosening above 40 N*m strips the thread\n");
  // bind() replaces a handler, e.g. an agent binding MoveP.
  r.bind("Tighten", [](const CommandLine&, const CancelToken&) {
    return CommandResult::failure("no torque wrench");
  });
  EXPECT_EQ(r.run(lineOf(r, "Tighten/35/CW"), CancelToken{}).message, "no torque wrench");
}

TEST(Registry, BadRegistrationsAreRefusedWithTheReason) {
  CommandRegistry r = CommandRegistry::withBuiltins();
  CommandSchema dup;
  dup.name = "MoveP";
  dup.agent = "X";
  EXPECT_EQ(errorOf([&] { r.add(dup); }), "command 'MoveP' is already registered (built-in)");
  CommandSchema bad;
  bad.name = "Move P";
  bad.agent = "X";
  EXPECT_EQ(errorOf([&] { r.add(bad); }),
            "command name 'Move P' is not a word (letters, digits, '_')");
  bad.name = "Orphan";
  bad.agent = "";
  EXPECT_EQ(errorOf([&] { r.add(bad); }), "command 'Orphan' names no agent to run it");
  bad.agent = "X";
  bad.fields = {FieldSpec::of("joints", FieldKind::JointTargets, ""),
                FieldSpec::of("x", FieldKind::Name, "")};
  EXPECT_EQ(errorOf([&] { r.add(bad); }),
            "command 'Orphan' field 'joints': joint targets must be the last field");
  bad.fields = {FieldSpec::number("v", "m", 1, Range::closed(2, 1), "")};
  EXPECT_EQ(errorOf([&] { r.add(bad); }), "command 'Orphan' field 'v': range [2, 1] is empty");
  EXPECT_EQ(errorOf([&] { r.bind("Nope", {}); }), "cannot bind a handler: unknown command 'Nope'");
}

class Plugin : public ::testing::Test {
 protected:
  void TearDown() override { unsetenv("LINEWORK_TEST_PLUGIN_MODE"); }
};

TEST_F(Plugin, AddsItsCommandsAtRunTime) {
  CommandRegistry r = CommandRegistry::withBuiltins();
  r.loadPlugin(LINEWORK_TEST_PLUGIN);
  ASSERT_NE(r.find("Beep"), nullptr);
  EXPECT_EQ(r.origin("Beep"), LINEWORK_TEST_PLUGIN);
  const CommandResult res = r.run(lineOf(r, "Beep/440/100"), CancelToken{});
  EXPECT_EQ(res.status, CommandStatus::Succeeded);
  EXPECT_EQ(res.message, "beeped");
  // Its schema is checked like a built-in's.
  const CommandTable bad = buildCommandTable("Beep/5/100", "t.txt", r, SheetContext{});
  EXPECT_EQ(bad.diagnosticsText(),
            "t.txt:1:6: Beep field 2 (frequency): 5 Hz is out of range [20, 20000] Hz\n");
  // A copy of the registry keeps the library loaded after the original is gone.
  CommandRegistry copy = r;
  r = CommandRegistry{};
  EXPECT_EQ(copy.run(lineOf(copy, "Beep/880/10"), CancelToken{}).message, "beeped");
  // Loading it twice is a duplicate.
  EXPECT_EQ(errorOf([&] { copy.loadPlugin(LINEWORK_TEST_PLUGIN); }),
            std::string("plugin '") + LINEWORK_TEST_PLUGIN +
                "': command 'Beep' is already registered (" + LINEWORK_TEST_PLUGIN + ")");
}

TEST_F(Plugin, LoadErrorsNameTheFileAndLeaveTheRegistryUnchanged) {
  CommandRegistry r = CommandRegistry::withBuiltins();
  const auto before = r.names();
  EXPECT_EQ(errorOf([&] { r.loadPlugin("/nonexistent/libfoo.so"); }),
            "cannot load plugin '/nonexistent/libfoo.so': no such file");
  // A file that is not a shared library: dlopen's reason follows.
  EXPECT_THAT(errorOf([&] { r.loadPlugin("tasks/COMMANDS.md"); }),
              HasSubstr("cannot load plugin 'tasks/COMMANDS.md': "));
  // A real library without the entry point.
  EXPECT_EQ(errorOf([&] { r.loadPlugin("libm.so.6"); }),
            "plugin 'libm.so.6' has no function linework_register_commands (extern \"C\" void "
            "linework_register_commands(linework::tasks::CommandRegistry&))");
  setenv("LINEWORK_TEST_PLUGIN_MODE", "duplicate", 1);
  EXPECT_EQ(errorOf([&] { r.loadPlugin(LINEWORK_TEST_PLUGIN); }),
            std::string("plugin '") + LINEWORK_TEST_PLUGIN +
                "': command 'Wait' is already registered (built-in)");
  setenv("LINEWORK_TEST_PLUGIN_MODE", "throw", 1);
  EXPECT_EQ(errorOf([&] { r.loadPlugin(LINEWORK_TEST_PLUGIN); }),
            std::string("plugin '") + LINEWORK_TEST_PLUGIN +
                "' failed to register its commands: the beeper is not connected");
  EXPECT_EQ(r.names(), before);  // in particular no Beep from the failed loads
}

TEST(Range, ContainsAndPrintsItsEnds) {
  EXPECT_TRUE(Range::leftOpen(0, 1).contains(1));
  EXPECT_FALSE(Range::leftOpen(0, 1).contains(0));
  EXPECT_TRUE(Range::closed(0, 1).contains(0));
  EXPECT_EQ(Range::leftOpen(0, 2.5).str(), "(0, 2.5]");
  EXPECT_EQ((Range{0, 1, false, true}).str(), "[0, 1)");
}

}  // namespace
