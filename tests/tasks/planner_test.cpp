// The task planner: expanding a TaskInstruction into its sheet's command table, running
// it in order through a dispatcher, stopping on failure with the line, and pause /
// resume / step / abort from another thread while commands block.
//
// No test depends on wall time: the blocking commands wait on a gate the test opens,
// and every wait for the planner has a generous cap that only a deadlock would hit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <linework/tasks/planner.hpp>

#include "support/files.hpp"

namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using namespace linework;
using namespace linework::tasks;
using namespace std::chrono_literals;

constexpr auto kDeadlock = 10s;  // only reached when something hangs

// Commands Block/<n> wait until the test releases them (or an abort cancels them).
class Gate {
 public:
  CommandResult enter(int n, const CancelToken& cancel) {
    std::unique_lock lock(mutex_);
    started_.push_back(n);
    cv_.notify_all();
    while (released_ < static_cast<int>(started_.size()) && !cancel.cancelled())
      cv_.wait_for(lock, 1ms);
    if (released_ < static_cast<int>(started_.size()))
      return CommandResult::aborted("released by abort");
    CommandResult r = CommandResult::success("block " + std::to_string(n));
    r.values.emplace_back("n", std::to_string(n));
    return r;
  }
  void release() {
    std::lock_guard lock(mutex_);
    ++released_;
    cv_.notify_all();
  }
  // Waits until `count` blocks have started.
  bool waitStarted(std::size_t count) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, kDeadlock, [&] { return started_.size() >= count; });
  }
  std::size_t started() {
    std::lock_guard lock(mutex_);
    return started_.size();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<int> started_;
  int released_ = 0;
};

struct Fixture {
  Gate gate;
  CommandRegistry registry = CommandRegistry::withBuiltins();
  LocalDispatcher dispatcher{registry};
  Fixture() {
    CommandSchema block;
    block.name = "Block";
    block.agent = "TaskPlanner";
    block.fields = {FieldSpec::integer("n", "", 1, Range::closed(0, 100), "id")};
    registry.add(std::move(block), [this](const CommandLine& line, const CancelToken& cancel) {
      return gate.enter(static_cast<int>(line.number("n")), cancel);
    });
    CommandSchema fail;
    fail.name = "Fail";
    fail.agent = "ArmController";
    registry.add(std::move(fail), [](const CommandLine&, const CancelToken&) {
      return CommandResult::failure("gripper jammed");
    });
    CommandSchema unbound;
    unbound.name = "Unbound";
    unbound.agent = "VisionSystem";
    registry.add(std::move(unbound));
    CommandSchema thrower;
    thrower.name = "Throw";
    thrower.agent = "ArmController";
    registry.add(std::move(thrower), [](const CommandLine&, const CancelToken&) -> CommandResult {
      throw std::runtime_error("driver crashed");
    });
  }
  CommandTable table(const std::string& text, const std::string& file = "job.txt") {
    CommandTable t = buildCommandTable(text, file, registry, SheetContext{});
    EXPECT_TRUE(t.ok()) << t.diagnosticsText();
    return t;
  }
};

TEST(Planner, RunsTheTableInOrderAndRecordsEachResult) {
  Fixture f;
  TaskPlanner planner(f.registry, SheetContext{}, f.dispatcher);
  std::vector<std::string> events;
  planner.setObserver([&](const CommandRecord& r, bool finished) {
    events.push_back(r.command + (finished ? " done" : " start"));
  });
  const TaskReport report = planner.execute(f.table("Wait/0\nWait/1\n"));
  EXPECT_EQ(report.status, TaskStatus::Succeeded);
  EXPECT_EQ(report.message, "");
  ASSERT_EQ(report.records.size(), 2u);
  EXPECT_EQ(report.records[1].status, CommandStatus::Succeeded);
  EXPECT_EQ(report.records[1].where.line, 2);
  EXPECT_THAT(report.records[1].values,
              ElementsAre(std::pair<std::string, std::string>("waited_ms", "1")));
  EXPECT_GE(report.records[1].duration_s, 0.0);
  EXPECT_THAT(events, ElementsAre("Wait start", "Wait done", "Wait start", "Wait done"));
  EXPECT_THAT(report.summary(), HasSubstr("command: succeeded (2 commands"));
  EXPECT_EQ(planner.state(), PlannerState::Idle);
}

TEST(Planner, StopsAtTheFirstFailureNamingItsLine) {
  Fixture f;
  TaskPlanner planner(f.registry, SheetContext{}, f.dispatcher);
  const TaskReport report = planner.execute(f.table("Wait/0\n# comment\nFail\nWait/0\n"));
  EXPECT_EQ(report.status, TaskStatus::Failed);
  EXPECT_EQ(report.message, "job.txt:3: Fail failed: gripper jammed");
  ASSERT_TRUE(report.stopped_at.has_value());
  EXPECT_EQ(*report.stopped_at, 1u);
  EXPECT_EQ(report.records[0].status, CommandStatus::Succeeded);
  EXPECT_EQ(report.records[1].status, CommandStatus::Failed);
  EXPECT_EQ(report.records[2].status, CommandStatus::Skipped);
  // An exception from the dispatcher is a failure with its text.
  const TaskReport thrown = planner.execute(f.table("Throw\n"));
  EXPECT_EQ(thrown.message, "job.txt:1: Throw failed: driver crashed");
  // A command no one runs in this process fails naming its agent.
  const TaskReport unbound = planner.execute(f.table("Unbound\n"));
  EXPECT_EQ(unbound.status, TaskStatus::Failed);
  EXPECT_EQ(unbound.message,
            "job.txt:1: Unbound failed: no handler for 'Unbound' in this process (the "
            "VisionSystem agent runs it)");
}

TEST(Planner, ATableWithErrorsDoesNotRunAtAll) {
  Fixture f;
  struct Counting : CommandDispatcher {
    int calls = 0;
    CommandResult dispatch(const CommandLine&, const CancelToken&) override {
      ++calls;
      return CommandResult::success();
    }
  } counting;
  TaskPlanner planner(f.registry, SheetContext{}, counting);
  const CommandTable bad =
      buildCommandTable("Wait/0\nWait/oops\n", "job.txt", f.registry, SheetContext{});
  try {
    planner.execute(bad);
    FAIL() << "no throw";
  } catch (const models::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              "job.txt:2:6: Wait field 2 (duration): 'oops' is not a number");
  }
  EXPECT_EQ(counting.calls, 0);
}

TEST(Planner, PauseResumeStepAndAbortFromAnotherThread) {
  Fixture f;
  TaskPlanner planner(f.registry, SheetContext{}, f.dispatcher);
  TaskReport report;
  std::thread runner(
      [&] { report = planner.execute(f.table("Block/1\nBlock/2\nBlock/3\nBlock/4\n")); });

  ASSERT_TRUE(f.gate.waitStarted(1));
  EXPECT_EQ(planner.state(), PlannerState::Running);
  EXPECT_THROW(planner.execute(f.table("Wait/0")), std::logic_error);  // one table at a time
  planner.pause();   // takes effect when Block/1 ends
  f.gate.release();  // Block/1 ends
  ASSERT_TRUE(planner.waitForState(PlannerState::Paused, kDeadlock));
  EXPECT_EQ(planner.currentIndex(), 1u);
  EXPECT_EQ(f.gate.started(), 1u);  // Block/2 has not started

  planner.step();  // exactly one command: Block/2
  ASSERT_TRUE(f.gate.waitStarted(2));
  f.gate.release();
  ASSERT_TRUE(planner.waitForState(PlannerState::Paused, kDeadlock));
  EXPECT_EQ(planner.currentIndex(), 2u);
  EXPECT_EQ(f.gate.started(), 2u);

  planner.resume();  // Block/3 starts; abort it in flight
  ASSERT_TRUE(f.gate.waitStarted(3));
  planner.abort();
  runner.join();
  EXPECT_EQ(report.status, TaskStatus::Aborted);
  EXPECT_EQ(report.message, "job.txt:3: Block aborted: released by abort");
  EXPECT_EQ(report.records[0].status, CommandStatus::Succeeded);
  EXPECT_EQ(report.records[1].status, CommandStatus::Succeeded);
  EXPECT_EQ(report.records[2].status, CommandStatus::Aborted);
  EXPECT_EQ(report.records[3].status, CommandStatus::Skipped);
  EXPECT_EQ(f.gate.started(), 3u);
  EXPECT_EQ(planner.state(), PlannerState::Idle);
}

TEST(Planner, StartPausedIsSingleStepModeAndAbortWhilePausedRunsNothingMore) {
  Fixture f;
  TaskPlanner::Options options;
  options.start_paused = true;
  TaskPlanner planner(f.registry, SheetContext{}, f.dispatcher, options);
  TaskReport report;
  std::thread runner([&] { report = planner.execute(f.table("Block/1\nBlock/2\n")); });
  ASSERT_TRUE(planner.waitForState(PlannerState::Paused, kDeadlock));
  EXPECT_EQ(f.gate.started(), 0u);
  planner.step();
  ASSERT_TRUE(f.gate.waitStarted(1));
  f.gate.release();
  ASSERT_TRUE(planner.waitForState(PlannerState::Paused, kDeadlock));
  EXPECT_EQ(planner.currentIndex(), 1u);
  planner.abort();
  runner.join();
  EXPECT_EQ(report.status, TaskStatus::Aborted);
  EXPECT_EQ(report.message, "job.txt:2: aborted before Block");
  EXPECT_EQ(report.records[0].status, CommandStatus::Succeeded);
  EXPECT_EQ(report.records[1].status, CommandStatus::Skipped);
  EXPECT_EQ(f.gate.started(), 1u);
}

// The paper's flow: Man-machineInterface/TaskInstruction/InsertBolt -> the sheet's
// command table -> each command sent to its agent. A recording dispatcher stands in
// for the bus.
TEST(Planner, ATaskInstructionExpandsIntoItsSheetAndEachCommandGoesToItsAgent) {
  CommandRegistry registry = CommandRegistry::withBuiltins();
  struct Bus : CommandDispatcher {
    std::vector<std::string> sent;
    CommandResult dispatch(const CommandLine& line, const CancelToken&) override {
      sent.push_back(line.agent + "/" + line.command);
      return CommandResult::success();
    }
  } bus;
  const SheetContext context = SheetContext::load("models/robots/lw6_boom/robot.yaml",
                                                  "models/scenes/pole_crossarm/environment.yaml");
  TaskPlanner planner(registry, context, bus);
  const CommandTable table = planner.receive("TaskInstruction", "InsertBolt");
  EXPECT_EQ(table.task, "InsertBolt");
  ASSERT_EQ(table.commands.size(), 4u);
  const TaskReport report = planner.execute(table);
  EXPECT_EQ(report.status, TaskStatus::Succeeded) << report.summary();
  EXPECT_THAT(bus.sent, ElementsAre("VisionSystem/Find", "MotionPlanner/MoveP",
                                    "ArmController/MoveVF", "ArmController/MoveFC"));
  EXPECT_THAT(report.summary(), HasSubstr("InsertBolt: succeeded (4 commands"));

  // Not a task instruction: the command itself is the table.
  const CommandTable one = planner.receive("Gripper", "RobotArm/Close");
  ASSERT_EQ(one.commands.size(), 1u);
  EXPECT_EQ(one.source_file, "<message>");
  EXPECT_EQ(one.commands[0].word("action"), "Close");
  try {
    planner.receive("Gripper", "RobotArm/Squeeze");
    FAIL();
  } catch (const models::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              "<message>:1:18: Gripper field 3 (action): 'Squeeze' is not one of Open, Close");
  }
  try {
    planner.receive("TaskInstruction", "InsertNut");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(
        std::string(e.what()),
        HasSubstr("no task 'InsertNut' in tasks/sheets (no TaskOrder_InsertNut.txt); tasks: "
                  "InsertBolt"));
  }
  EXPECT_THROW(planner.receive("TaskInstruction", ""), std::invalid_argument);
  EXPECT_THROW(planner.receive("Wait", "1\nFail"), std::invalid_argument);
}

TEST(Planner, ASheetFromAnotherTaskDbFolderRunsWithLocalHandlers) {
  Fixture f;
  const auto dir = linework::testing::testTempDir();
  linework::testing::writeText(dir / "TaskOrder_Short.txt", "Wait/0\nWait/0\n");
  TaskPlanner::Options options;
  options.task_db = dir.string();
  TaskPlanner planner(f.registry, SheetContext{}, f.dispatcher, options);
  const TaskReport report = planner.run("TaskInstruction", "Short");
  EXPECT_EQ(report.status, TaskStatus::Succeeded);
  EXPECT_EQ(report.task, "Short");
  EXPECT_EQ(report.records.size(), 2u);
}

}  // namespace
