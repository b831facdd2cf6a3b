// Message format (agents/message.hpp): the paper's messages parse as printed,
// format -> parse is the identity on any fields, and malformed text is rejected
// with a reason and the offset of the fault.
#include <gtest/gtest.h>

#include <support/property.hpp>

#include <linework/agents/message.hpp>

namespace la = linework::agents;

TEST(Message, PaperMessagesParseAsPrinted) {
  const auto r = la::parseMessage("Man-machineInterface/TaskInstruction/InsertBolt");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.message.sender, "Man-machineInterface");
  EXPECT_EQ(r.message.command, "TaskInstruction");
  EXPECT_EQ(r.message.fields, std::vector<std::string>{"InsertBolt"});

  // The MoveP parameters of the paper's Table II, sent by the Task planner.
  const std::string movep =
      "TaskPlanner/TrajectoryMoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/0.000000/"
      "-0.000001/0.999999/41.198987/0.000003/-1.000000/-0.000001/-0.001019/1.000000/0.000003/"
      "0.000000/63.992144/0/0/0/1/FALSH";
  const auto m = la::parseMessage(movep);
  ASSERT_TRUE(m.ok) << m.error;
  ASSERT_EQ(m.message.fields.size(), 23u);  // arm, frame, v, w, dt, type, 16 numbers, avoidance
  EXPECT_EQ(m.message.fields[0], "RobotArm");
  EXPECT_EQ(m.message.fields[9], "41.198987");
  EXPECT_EQ(m.message.fields[22], "FALSH");
  // With no escapes needed, formatting gives back the paper's text byte for byte.
  EXPECT_EQ(la::formatMessage(m.message), movep);
}

TEST(Message, NoContentsAndEmptyFields) {
  auto r = la::parseMessage("VisionSystem/Heartbeat");
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.message.fields.empty());
  r = la::parseMessage("A/B//x/");
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.message.fields, (std::vector<std::string>{"", "x", ""}));
  EXPECT_EQ(la::formatMessage(r.message), "A/B//x/");
}

TEST(Message, SlashesAndBackslashesInValuesRoundTrip) {
  const la::Message m{
      "VisionSystem", "UpdateEnvironmentDB", {"models/scenes/a.yaml", "C:\\x", "/"}};
  const std::string text = la::formatMessage(m);
  EXPECT_EQ(text, "VisionSystem/UpdateEnvironmentDB/models\\/scenes\\/a.yaml/C:\\\\x/\\/");
  const auto r = la::parseMessage(text);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.message, m);
}

TEST(Message, RandomRoundTrip) {
  auto rng = linework::testing::rng();
  // Alphabet weighted towards the characters that need escaping, plus UTF-8 bytes.
  const std::string alphabet = "//\\\\ab.-_ 0123456789\xC3\xA9";
  std::uniform_int_distribution<int> nfields(0, 12), len(0, 10),
      pick(0, static_cast<int>(alphabet.size()) - 1);
  for (int i = 0, n = linework::testing::trials(10000); i < n; ++i) {
    la::Message m{"Sender_" + std::to_string(i % 7), "Cmd-" + std::to_string(i % 5), {}};
    for (int f = nfields(rng); f > 0; --f) {
      std::string v;
      for (int c = len(rng); c > 0; --c) v += alphabet[pick(rng)];
      m.fields.push_back(v);
    }
    if (m.fields.empty()) m.fields.clear();
    const std::string text = la::formatMessage(m);
    const auto r = la::parseMessage(text);
    ASSERT_TRUE(r.ok) << "trial " << i << ": " << r.error << " in " << text;
    ASSERT_EQ(r.message, m) << "trial " << i << ": " << text;
  }
}

namespace {
void expectRejected(const std::string& text, const std::string& error, std::size_t offset,
                    const la::MessageLimits& limits = {}) {
  const auto r = la::parseMessage(text, limits);
  EXPECT_FALSE(r.ok) << text;
  EXPECT_EQ(r.error, error) << text;
  EXPECT_EQ(r.offset, offset) << text;
  EXPECT_TRUE(r.message.fields.empty());
}
}  // namespace

TEST(Message, MalformedMessagesAreRejectedWithAReason) {
  expectRejected("", "empty sender", 0);
  expectRejected("/Find/Hole", "empty sender", 0);
  expectRejected("TaskPlanner", "no command (expected Sender/Command/Contents)", 11);
  expectRejected("TaskPlanner//Hole", "empty command (expected Sender/Command/Contents)", 12);
  expectRejected("Task Planner/Find",
                 "sender has the character ' '; names use letters, digits, "
                 "'-', '_' and '.'",
                 4);
  expectRejected("TaskPlanner/Fi\nnd/x",
                 "command has the character 0x0A; names use letters, "
                 "digits, '-', '_' and '.'",
                 14);
  expectRejected("A/B/line\nbreak", "control character 0x0A in contents", 8);
  expectRejected(std::string("A/B/nul") + '\0', "control character 0x00 in contents", 7);
  expectRejected("A/B/x\\", "'\\' at the end of the message escapes nothing", 5);
  expectRejected("A/B/x\\n", "unknown escape '\\n' (only \\/ and \\\\ exist)", 5);
  la::MessageLimits small;
  small.max_bytes = 10;
  expectRejected("A/B/0123456", "message is 11 bytes, more than the limit of 10", 10, small);
  small = {};
  small.max_fields = 2;
  expectRejected("A/B/1/2/3", "more than 2 fields", 8, small);
}

TEST(Message, FormatRefusesWhatCannotBeParsed) {
  try {
    la::formatMessage({"Task Planner", "Find", {}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "invalid sender name 'Task Planner': use letters, digits, '-', '_' and '.'");
  }
  try {
    la::formatMessage({"A", "B", {"ok", "bad\n"}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "field 2 holds control character 0x0A");
  }
  la::MessageLimits small;
  small.max_bytes = 8;
  EXPECT_THROW(la::formatMessage({"A", "B", {"123456"}}, small), std::invalid_argument);
}
