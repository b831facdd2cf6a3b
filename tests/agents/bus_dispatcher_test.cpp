// The task planner over the bus (agents/bus_dispatcher.hpp): a command table runs through
// BusDispatcher to agents that serve the registry's commands, results come back with
// their key values, and bus failures (an agent that is not there, an agent that dies
// mid-command) stop the task with a report naming the line and the agent.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include <linework/agents/bus_dispatcher.hpp>

namespace la = linework::agents;
namespace lt = linework::tasks;
using namespace std::chrono_literals;
using ::testing::HasSubstr;

namespace {

// A registry with two test commands: Ping (run by the ArmController agent, echoes its
// count) and Look (run by the VisionSystem agent, which no test starts).
lt::CommandRegistry testRegistry(std::atomic<int>* pings) {
  lt::CommandRegistry registry;
  lt::CommandSchema ping;
  ping.name = "Ping";
  ping.agent = "ArmController";
  ping.summary = "echo a count";
  ping.fields = {lt::FieldSpec::integer("count", "", 1.0, lt::Range::closed(0, 100), "a count")};
  registry.add(ping, [pings](const lt::CommandLine& line, const lt::CancelToken&) {
    if (pings) ++*pings;
    auto r = lt::CommandResult::success("pong");
    r.values.emplace_back("count", std::to_string(static_cast<int>(line.number("count"))));
    return r;
  });
  lt::CommandSchema look = ping;
  look.name = "Look";
  look.agent = "VisionSystem";
  registry.add(look, {});
  return registry;
}

class ServingAgent {
 public:
  ServingAgent(std::shared_ptr<la::BusContext> context, const lt::CommandRegistry& registry,
               const lt::SheetContext& sheet_context) {
    std::atomic<bool> ready = false;
    thread_ = std::thread([&, context] {
      la::Agent agent(context, "ArmController");
      la::serveCommands(agent, registry, sheet_context);
      ready = true;
      agent.run(stop_, 5ms);
    });
    while (!ready) std::this_thread::sleep_for(1ms);
  }
  ~ServingAgent() {
    stop_ = true;
    thread_.join();
  }

 private:
  std::atomic<bool> stop_ = false;
  std::thread thread_;
};

}  // namespace

TEST(BusDispatcher, ResultMessagesRoundTrip) {
  lt::CommandResult r = lt::CommandResult::failure("lost features: 2 of 4 points / 3 frames");
  r.values = {{"error_px", "0.41"}, {"frames", "12"}};
  const la::Message m = la::formatResult("ArmController", "MoveVF", r);
  const auto parsed = la::parseMessage(la::formatMessage(m));
  ASSERT_TRUE(parsed.ok) << parsed.error;
  const lt::CommandResult back = la::parseResult(parsed.message);
  EXPECT_EQ(back.status, lt::CommandStatus::Failed);
  EXPECT_EQ(back.message, r.message);  // the "/" inside survives the escaping
  EXPECT_EQ(back.values, r.values);

  const auto bad = la::parseResult(la::Message{"ArmController", "MoveVF", {"maybe", "x"}});
  EXPECT_EQ(bad.status, lt::CommandStatus::Failed);
  EXPECT_THAT(bad.message, HasSubstr("status 'maybe' is not succeeded, failed or aborted"));
}

TEST(BusDispatcher, TableRunsThroughTheAgents) {
  std::atomic<int> pings = 0;
  const lt::CommandRegistry registry = testRegistry(&pings);
  const lt::SheetContext sheet_context;
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  ServingAgent arm(context, registry, sheet_context);
  la::AgentLink link(context, "TaskPlanner");
  la::BusDispatcher dispatcher(link);
  lt::TaskPlanner planner(registry, sheet_context, dispatcher);
  const lt::CommandTable table =
      lt::buildCommandTable("Ping/3\nPing/4  # second\n", "two_pings.txt", registry, sheet_context);
  ASSERT_TRUE(table.ok()) << table.diagnosticsText();
  const lt::TaskReport report = planner.execute(table);
  EXPECT_EQ(report.status, lt::TaskStatus::Succeeded) << report.summary();
  ASSERT_EQ(report.records.size(), 2u);
  EXPECT_EQ(report.records[1].message, "pong");
  EXPECT_EQ(report.records[1].values,
            (std::vector<std::pair<std::string, std::string>>{{"count", "4"}}));
  EXPECT_EQ(pings.load(), 2);
}

TEST(BusDispatcher, MissingAgentStopsTheTaskNamingTheLine) {
  const lt::CommandRegistry registry = testRegistry(nullptr);
  const lt::SheetContext sheet_context;
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  ServingAgent arm(context, registry, sheet_context);
  la::AgentLink link(context, "TaskPlanner");
  la::BusDispatcher dispatcher(link);
  lt::TaskPlanner planner(registry, sheet_context, dispatcher);
  const auto table =
      lt::buildCommandTable("Ping/1\nLook/2\nPing/3\n", "look.txt", registry, sheet_context);
  ASSERT_TRUE(table.ok()) << table.diagnosticsText();
  const lt::TaskReport report = planner.execute(table);
  EXPECT_EQ(report.status, lt::TaskStatus::Failed);
  EXPECT_THAT(report.message, HasSubstr("look.txt:2"));
  EXPECT_THAT(report.message, HasSubstr("no agent named 'VisionSystem' is connected"));
  EXPECT_EQ(report.records[2].status, lt::CommandStatus::Skipped);
}

TEST(BusDispatcher, AgentDyingMidCommandStopsTheTaskNamingTheAgent) {
  const lt::CommandRegistry registry = testRegistry(nullptr);
  const lt::SheetContext sheet_context;
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  la::AgentLink::Options fast;
  fast.heartbeat_period_s = 0.05;
  la::HeartbeatMonitor monitor(context, {}, fast.heartbeat_period_s, 3);
  // An ArmController that acknowledges the command, then its process dies.
  std::thread arm_thread([&] {
    la::AgentLink arm(context, "ArmController", la::BusEndpoints{}, fast);
    la::Envelope command;
    if (arm.receive(command, 30s) != la::ReceiveStatus::kOk) return;
    std::this_thread::sleep_for(0.2s);  // heard by the monitor, then gone
  });
  la::AgentLink link(context, "TaskPlanner", la::BusEndpoints{}, fast);
  la::BusDispatcher dispatcher(link, &monitor);
  lt::TaskPlanner planner(registry, sheet_context, dispatcher);
  const auto table = lt::buildCommandTable("Ping/1\n", "die.txt", registry, sheet_context);
  // The agent's link connects asynchronously; wait until it is heard.
  for (int i = 0; i < 2000 && !monitor.alive("ArmController"); ++i)
    std::this_thread::sleep_for(5ms);
  const lt::TaskReport report = planner.execute(table);
  arm_thread.join();
  EXPECT_EQ(report.status, lt::TaskStatus::Failed);
  EXPECT_THAT(report.message, HasSubstr("die.txt:1"));
  EXPECT_THAT(report.message, HasSubstr("lost agent ArmController"));
}
