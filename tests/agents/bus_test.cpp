// The message bus (agents/bus.hpp) and the agent main loop (agents/agent.hpp):
// request -> acknowledgement -> result, in process and over loopback TCP; what the broker
// and the agents refuse (each with its reason, and everyone keeps running); state
// publication; heartbeat loss; CURVE.
//
// Timing: nothing here asserts how fast anything is (the machine is shared). Waits are
// generous upper bounds that only end a test that would otherwise hang; what is asserted
// is the outcome and its text.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include <linework/agents/agent.hpp>
#include <linework/agents/bus.hpp>

namespace la = linework::agents;
using namespace std::chrono_literals;
using ::testing::HasSubstr;

namespace {

la::Message msg(std::string sender, std::string command, std::vector<std::string> fields = {}) {
  return la::Message{std::move(sender), std::move(command), std::move(fields)};
}

// An agent running its main loop on a thread of its own, as it would in its process.
class RunningAgent {
 public:
  RunningAgent(std::shared_ptr<la::BusContext> context, std::string name,
               const la::BusEndpoints& endpoints, std::function<void(la::Agent&)> setup,
               const la::AgentLink::Options& options = {}) {
    std::atomic<bool> ready = false;
    thread_ = std::thread([&, context, name, endpoints, options] {
      la::Agent agent(context, name, endpoints, options);
      setup(agent);
      ready = true;
      agent.run(stop_, 5ms);
    });
    while (!ready) std::this_thread::sleep_for(1ms);
  }
  ~RunningAgent() {
    stop_ = true;
    thread_.join();
  }

 private:
  std::atomic<bool> stop_ = false;
  std::thread thread_;
};

void addArmController(la::Agent& agent) {
  agent.on("ControlMoveP", [](const la::Envelope& e) {
    if (e.message.fields.empty()) throw std::invalid_argument("no target frame given");
    return msg("", "ControlMoveP", {"Done", e.message.fields[0]});
  });
}

}  // namespace

TEST(Bus, RequestGetsAcknowledgedAndAnsweredInProcess) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  RunningAgent arm(context, "ArmController", {}, addArmController);
  la::AgentLink planner(context, "TaskPlanner");
  const auto r = planner.request(
      "ArmController", msg("TaskPlanner", "ControlMoveP", {"Hole_RoadSide_CrossArm"}), 5s);
  ASSERT_EQ(r.status, la::RequestStatus::kOk) << r.reason;
  EXPECT_EQ(r.result, msg("ArmController", "ControlMoveP", {"Done", "Hole_RoadSide_CrossArm"}));
  EXPECT_EQ(broker.stats().rejected, 0u);
  // Command, ack and result each went through the broker.
  EXPECT_GE(broker.stats().routed, 3u);
}

TEST(Bus, BrokerRefusesBadMessagesAndKeepsRouting) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  RunningAgent arm(context, "ArmController", {}, addArmController);
  la::AgentLink planner(context, "TaskPlanner");

  struct Case {
    std::string to;
    std::string text;
    std::string reason;
  };
  const std::vector<Case> cases = {
      {"ArmController", "no slashes here", "malformed message from 'TaskPlanner' at byte"},
      {"ArmController", "TaskPlanner/Bad\nLine", "malformed message"},
      {"ArmController", "TaskPlanner/Big/" + std::string(9000, 'x'),
       "is 9016 bytes, more than the limit of 8192"},
      {"ArmController", "Man-machineInterface/TaskInstruction/InsertBolt",
       "message sender 'Man-machineInterface' does not match the connection 'TaskPlanner'"},
      {"Nobody", "TaskPlanner/ControlMoveP/x", "no agent named 'Nobody' is connected"},
  };
  for (const auto& c : cases) {
    const std::uint64_t id = planner.sendRaw(c.to, c.text);
    la::Envelope e;
    ASSERT_EQ(planner.receive(e, 5s), la::ReceiveStatus::kOk) << c.reason;
    EXPECT_EQ(e.kind, la::Kind::kReject);
    EXPECT_EQ(e.id, id);
    EXPECT_EQ(e.peer, "Bus");
    ASSERT_EQ(e.message.command, "Rejected");
    EXPECT_THAT(e.message.fields.at(0), HasSubstr(c.reason));
  }
  const auto stats = broker.stats();
  EXPECT_EQ(stats.rejected, cases.size());
  ASSERT_EQ(stats.last_rejections.size(), cases.size());
  EXPECT_THAT(stats.last_rejections.back(), HasSubstr("Nobody"));

  // The bus and the agent still work.
  const auto r =
      planner.request("ArmController", msg("TaskPlanner", "ControlMoveP", {"Frame"}), 5s);
  EXPECT_EQ(r.status, la::RequestStatus::kOk) << r.reason;
}

TEST(Bus, AgentRejectsUnknownCommandsAndFailedHandlers) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  RunningAgent arm(context, "ArmController", {}, addArmController);
  la::AgentLink planner(context, "TaskPlanner");

  auto r = planner.request("ArmController", msg("TaskPlanner", "Dance"), 5s);
  EXPECT_EQ(r.status, la::RequestStatus::kRejected);
  EXPECT_EQ(r.reason, "ArmController has no command 'Dance' (it has: ControlMoveP)");

  r = planner.request("ArmController", msg("TaskPlanner", "ControlMoveP"), 5s);
  EXPECT_EQ(r.status, la::RequestStatus::kRejected);
  EXPECT_EQ(r.reason, "ArmController failed ControlMoveP: no target frame given");

  r = planner.request("ArmController", msg("TaskPlanner", "ControlMoveP", {"F"}), 5s);
  EXPECT_EQ(r.status, la::RequestStatus::kOk) << r.reason;
}

TEST(Bus, InvalidNamesAndMessagesAreRefusedBeforeSending) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  try {
    la::AgentLink bad(context, "Task Planner");
    FAIL() << "a name with a space was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("agent name 'Task Planner' is not a valid message name"));
  }
  la::AgentLink planner(context, "TaskPlanner");
  const auto r = planner.request("ArmController", msg("TaskPlanner", "Bad Command"), 1s);
  EXPECT_EQ(r.status, la::RequestStatus::kInvalid);
  EXPECT_THAT(r.reason, HasSubstr("Bad Command"));
}

TEST(Bus, StateIsPublishedToSubscribers) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  la::AgentLink arm(context, "ArmController");
  la::AgentLink display(context, "CGDisplay");
  display.subscribe("robot_state");
  const auto state = msg("ArmController", "UpdateRobotDB", {"0.1", "0.2", "-0.3"});
  // PUB/SUB joins asynchronously: publish until the first copy arrives.
  std::optional<std::pair<std::string, la::Message>> got;
  for (int i = 0; i < 500 && !got; ++i) {
    arm.publish("robot_state", state);
    got = display.receiveState(10ms);
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->first, "robot_state");
  EXPECT_EQ(got->second, state);
  EXPECT_GT(broker.stats().state, 0u);
}

TEST(Bus, SilentAgentIsDeclaredLost) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  const double period_s = 0.05;
  la::HeartbeatMonitor monitor(context, {}, period_s, 3);
  EXPECT_DOUBLE_EQ(monitor.lossThreshold_s(), 3 * period_s);
  la::AgentLink::Options options;
  options.heartbeat_period_s = period_s;
  auto vision =
      std::make_unique<la::AgentLink>(context, "VisionSystem", la::BusEndpoints{}, options);
  bool heard = false;
  for (int i = 0; i < 1000 && !heard; ++i) {
    heard = monitor.alive("VisionSystem");
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(heard) << "no heartbeat from VisionSystem in 5 s";
  EXPECT_FALSE(monitor.lost("Nobody"));  // never heard of: not "lost"
  vision.reset();                        // the agent dies
  bool lost = false;
  for (int i = 0; i < 1000 && !lost; ++i) {
    lost = monitor.lost("VisionSystem");
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(lost);
  EXPECT_GT(monitor.silence().at("VisionSystem"), monitor.lossThreshold_s());
}

TEST(Bus, RequestEndsWhenTheReceiverDiesMidCommand) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  la::AgentLink::Options options;
  options.heartbeat_period_s = 0.05;
  la::HeartbeatMonitor monitor(context, {}, options.heartbeat_period_s, 3);
  auto arm = std::make_unique<la::AgentLink>(context, "ArmController", la::BusEndpoints{}, options);

  la::RequestResult result;
  std::thread planner_thread([&] {
    la::AgentLink planner(context, "TaskPlanner", la::BusEndpoints{}, options);
    result =
        planner.request("ArmController", msg("TaskPlanner", "ControlMoveP", {"F"}), 60s, &monitor);
  });
  la::Envelope command;
  ASSERT_EQ(arm->receive(command, 10s), la::ReceiveStatus::kOk);  // acknowledged
  EXPECT_EQ(command.message.command, "ControlMoveP");
  // Let the monitor hear the arm before it dies, then kill it without a reply.
  std::this_thread::sleep_for(0.2s);
  arm.reset();
  planner_thread.join();
  EXPECT_EQ(result.status, la::RequestStatus::kAgentLost);
  EXPECT_THAT(result.reason, HasSubstr("agent 'ArmController' stopped sending heartbeats"));
  EXPECT_THAT(result.reason, HasSubstr("while running ControlMoveP"));
}

TEST(Bus, LongCommandKeepsItsAgentAlive) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  la::AgentLink::Options options;
  options.heartbeat_period_s = 0.05;
  la::HeartbeatMonitor monitor(context, {}, options.heartbeat_period_s, 3);
  RunningAgent arm(
      context, "ArmController", {},
      [](la::Agent& agent) {
        agent.on("ControlMoveP", [](const la::Envelope&) {
          std::this_thread::sleep_for(0.6s);  // 12 heartbeat periods of work
          return msg("", "ControlMoveP", {"Done"});
        });
      },
      options);
  la::AgentLink planner(context, "TaskPlanner", la::BusEndpoints{}, options);
  // Wait until the monitor has heard the arm, so "lost" would be detectable.
  for (int i = 0; i < 1000 && !monitor.alive("ArmController"); ++i)
    std::this_thread::sleep_for(5ms);
  const auto r =
      planner.request("ArmController", msg("TaskPlanner", "ControlMoveP"), 30s, &monitor);
  EXPECT_EQ(r.status, la::RequestStatus::kOk) << r.reason;
}

TEST(Bus, NoAcknowledgementFromAnAgentThatDoesNotRead) {
  auto context = std::make_shared<la::BusContext>();
  la::Broker broker(context);
  la::AgentLink arm(context, "ArmController");  // connected, never calls receive()
  la::AgentLink::Options options;
  options.ack_timeout_s = 0.2;
  la::AgentLink planner(context, "TaskPlanner", la::BusEndpoints{}, options);
  const auto r = planner.request("ArmController", msg("TaskPlanner", "ControlMoveP"), 5s);
  EXPECT_EQ(r.status, la::RequestStatus::kNoAck);
  EXPECT_THAT(r.reason, HasSubstr("no acknowledgement from 'ArmController' within 0.2"));
}

TEST(Bus, SameProtocolOverLoopbackTcp) {
  auto context = std::make_shared<la::BusContext>();
  la::BusEndpoints wildcard{"tcp://127.0.0.1:*", "tcp://127.0.0.1:*", "tcp://127.0.0.1:*"};
  la::Broker broker(context, wildcard);
  const la::BusEndpoints endpoints = broker.endpoints();
  EXPECT_THAT(endpoints.commands, HasSubstr("tcp://127.0.0.1:"));
  EXPECT_NE(endpoints.commands, wildcard.commands);
  // Links in their own context, as in another process.
  auto remote = std::make_shared<la::BusContext>();
  RunningAgent arm(remote, "ArmController", endpoints, addArmController);
  la::AgentLink planner(remote, "TaskPlanner", endpoints);
  la::RequestResult r;
  // The DEALER connects asynchronously; the first request can race the connection.
  for (int i = 0; i < 50; ++i) {
    r = planner.request("ArmController", msg("TaskPlanner", "ControlMoveP", {"F"}), 5s);
    if (r.status == la::RequestStatus::kOk) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(r.status, la::RequestStatus::kOk) << r.reason;
  EXPECT_EQ(r.result.fields.at(0), "Done");
}

TEST(Bus, CurveKeysKeepStrangersOut) {
  const auto [server_public, server_secret] = la::makeCurveKeyPair();
  const auto [client_public, client_secret] = la::makeCurveKeyPair();
  EXPECT_EQ(server_public.size(), 40u);
  auto context = std::make_shared<la::BusContext>();
  la::Broker::Options broker_options;
  broker_options.security.server_public_key = server_public;
  broker_options.security.server_secret_key = server_secret;
  la::BusEndpoints wildcard{"tcp://127.0.0.1:*", "tcp://127.0.0.1:*", "tcp://127.0.0.1:*"};
  la::Broker broker(context, wildcard, broker_options);
  const auto endpoints = broker.endpoints();

  la::AgentLink::Options keyed;
  keyed.security.server_public_key = server_public;
  keyed.security.client_public_key = client_public;
  keyed.security.client_secret_key = client_secret;
  keyed.ack_timeout_s = 0.5;
  RunningAgent arm(context, "ArmController", endpoints, addArmController, keyed);
  la::AgentLink planner(context, "TaskPlanner", endpoints, keyed);
  la::RequestResult r;
  for (int i = 0; i < 20; ++i) {
    r = planner.request("ArmController", msg("TaskPlanner", "ControlMoveP", {"F"}), 5s);
    if (r.status == la::RequestStatus::kOk) break;
  }
  ASSERT_EQ(r.status, la::RequestStatus::kOk) << r.reason;

  la::AgentLink::Options stranger_options;
  stranger_options.ack_timeout_s = 0.5;
  la::AgentLink stranger(context, "Stranger", endpoints, stranger_options);
  const auto s = stranger.request("ArmController", msg("Stranger", "ControlMoveP", {"F"}), 1s);
  EXPECT_EQ(s.status, la::RequestStatus::kNoAck);

  la::AgentLink::Options bad_key = keyed;
  bad_key.security.client_secret_key = "short";
  try {
    la::AgentLink bad(context, "Bad", endpoints, bad_key);
    FAIL() << "a 5-character key was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("client_secret_key must be 40 characters of Z85 text, got 5"));
  }
}

TEST(Bus, BindingAPortInUseNamesTheEndpoint) {
  auto context = std::make_shared<la::BusContext>();
  la::BusEndpoints wildcard{"tcp://127.0.0.1:*", "tcp://127.0.0.1:*", "tcp://127.0.0.1:*"};
  la::Broker first(context, wildcard);
  la::BusEndpoints clash = wildcard;
  clash.commands = first.endpoints().commands;
  try {
    la::Broker second(context, clash);
    FAIL() << "bound a port that is in use";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot bind the commands endpoint '" + clash.commands));
  }
}
