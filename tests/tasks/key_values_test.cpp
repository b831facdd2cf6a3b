// Key=value message fields typed by the sheet schemas: the writer/reader round trip (a
// seeded property: LINEWORK_TRIALS, default 200; LINEWORK_SEED), the error texts, optional
// fields, and Vector fields in messages and in task sheets.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <linework/models/pose.hpp>
#include <linework/tasks/key_values.hpp>
#include <linework/tasks/registry.hpp>
#include <linework/tasks/sheet.hpp>

#include "support/property.hpp"

namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using namespace linework;
using namespace linework::tasks;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kEps = std::numeric_limits<double>::epsilon();
const models::SourceLocation kWhere{"m", 3, 0};  // column 0: whole-message errors show "m:3:"
constexpr const char* kIdentity = "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1";

const SheetContext& context() {
  static const SheetContext c = SheetContext::load("models/robots/lw6_boom/robot.yaml",
                                                   "models/scenes/pole_crossarm/environment.yaml");
  return c;
}

// Every kind a message carries, with unit conversions of several kinds.
CommandSchema probeSchema() {
  CommandSchema s;
  s.name = "Probe";
  s.agent = "ArmController";
  FieldSpec gain = FieldSpec::number("gain", "deg", kDeg, Range::closed(0, 0), "No range");
  gain.range.reset();
  FieldSpec note = FieldSpec::of("note", FieldKind::Name, "A remark");
  note.optional = true;
  s.fields = {FieldSpec::of("frame", FieldKind::Frame, "Frame of the target"),
              FieldSpec::of("target", FieldKind::Pose, "T_frame_tcp"),
              FieldSpec::number("speed", "cm/s", 0.01, Range::leftOpen(0, 100), "TCP speed"),
              gain,
              FieldSpec::integer("period", "ms", 1e-3, Range::closed(0, 1e6), "Period"),
              FieldSpec::vector("covariance", 36, "mm", 1e-3, "6x6, row major"),
              FieldSpec::of("fast", FieldKind::Boolean, "Hurry"),
              FieldSpec::choice("mode", {"Track", "Hold"}, "What to do"),
              note};
  return s;
}

// A small schema for the message error texts.
CommandSchema cmdSchema() {
  CommandSchema s;
  s.name = "Cmd";
  s.agent = "X";
  s.fields = {FieldSpec::number("a", "cm/s", 0.01, Range::leftOpen(0, 100), "Speed"),
              FieldSpec::of("b", FieldKind::Name, "Name"),
              FieldSpec::of("c", FieldKind::Boolean, "Flag"),
              FieldSpec::of("target", FieldKind::Pose, "Pose")};
  return s;
}

std::vector<std::string> validCmd() {
  return {"a=5", "b=probe", "c=TRUE", std::string("target=") + kIdentity};
}

// Every diagnostic's str() of typing `fields`.
std::vector<std::string> diagnosticsOf(const std::vector<std::string>& fields,
                                       const CommandSchema& schema,
                                       const SheetContext& c = context()) {
  Diagnostics out;
  const auto line = typeKeyValues(fields, schema, c, kWhere, out);
  EXPECT_EQ(line.has_value(), out.errorCount() == 0);
  std::vector<std::string> s;
  for (const auto& d : out.all()) s.push_back(d.str());
  return s;
}

std::string invalidArgument(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

// Sign * 10^[lo, hi): numbers of every magnitude.
double anyMagnitude(std::mt19937_64& rng, double lo, double hi) {
  const double sign = linework::testing::uniform(rng, 0, 1) < 0.5 ? -1.0 : 1.0;
  return sign * std::pow(10.0, linework::testing::uniform(rng, lo, hi));
}

// Error bound of a round trip through a unit: the writer divides by to_si (one rounding),
// prints 17 significant digits (parsed back exactly: 17 digits identify a double), the
// reader multiplies by to_si (one rounding): x(1 + d1)(1 + d2), |d| <= u = eps/2, so
// |error| <= (2u + u^2)|x| = eps(1 + eps/4)|x|. 1.01 eps covers the u^2 term and the
// rounding of this bound. The same holds for a pose's translation (* 100, then / 100).
double roundTripTolerance(double x) { return 1.01 * kEps * std::abs(x); }

// A pose's rotation: printed exactly, then replaced by its nearest rotation (JacobiSVD) by
// fromPaper16. A rotation from a unit quaternion is orthonormal to a few eps (measured over
// 10^5 draws: |R^T R - I| and |det R - 1| <= 2.1e-15, 10 eps), far within fromPaper16's 1e-5,
// and the SVD moves it by at most 1.3e-15 (6 eps) per entry; 1e-14 (45 eps) bounds that
// with margin.
constexpr double kRotationTolerance = 1e-14;

TEST(KeyValues, WrittenFieldsInAnyOrderTypeBackToTheSIValues) {
  const CommandSchema schema = probeSchema();
  auto rng = linework::testing::rng();
  const int n = linework::testing::trials(200);
  std::normal_distribution<double> normal;
  std::uniform_int_distribution<int> period_ms(0, 1000000);
  for (int trial = 0; trial < n; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial) + linework::testing::replay());
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng))
                     .normalized()
                     .toRotationMatrix();
    for (int i = 0; i < 3; ++i) T.translation()[i] = linework::testing::uniform(rng, -5, 5);
    const double speed = linework::testing::uniform(rng, 1e-4, 0.9);  // m/s, inside (0, 1]
    const double gain = anyMagnitude(rng, -6, 6);
    const double period = period_ms(rng) * 1e-3;
    std::vector<double> covariance(36);
    for (double& x : covariance) x = anyMagnitude(rng, -9, 3);
    const bool fast = linework::testing::uniform(rng, 0, 1) < 0.5;
    const bool with_note = linework::testing::uniform(rng, 0, 1) < 0.5;

    KeyValueWriter w(schema);
    w.word("frame", "Hole_RoadSide_CrossArm")
        .pose("target", T)
        .number("speed", speed)
        .number("gain", gain)
        .number("period", period)
        .vector("covariance", covariance)
        .flag("fast", fast)
        .word("mode", "Hold");
    if (with_note) w.word("note", "first_try");
    std::vector<std::string> fields = w.fields();
    std::shuffle(fields.begin(), fields.end(), rng);

    Diagnostics out;
    const auto line = typeKeyValues(fields, schema, context(), kWhere, out);
    ASSERT_TRUE(line) << (out.all().empty() ? "" : out.all().front().str());
    EXPECT_TRUE(out.all().empty());
    EXPECT_EQ(line->command, "Probe");
    EXPECT_EQ(line->word("frame"), "Hole_RoadSide_CrossArm");
    EXPECT_EQ(line->word("mode"), "Hold");
    EXPECT_EQ(line->flag("fast"), fast);
    EXPECT_EQ(line->has("note"), with_note);
    if (with_note) {
      EXPECT_EQ(line->word("note"), "first_try");
    }
    EXPECT_NEAR(line->number("speed"), speed, roundTripTolerance(speed));
    EXPECT_NEAR(line->number("gain"), gain, roundTripTolerance(gain));
    // A whole number of ms: printed as that integer and multiplied back by the same to_si.
    EXPECT_EQ(line->number("period"), period);
    const auto& back = line->field("covariance").numbers;
    ASSERT_EQ(back.size(), 36u);
    for (std::size_t i = 0; i < 36; ++i)
      EXPECT_NEAR(back[i], covariance[i], roundTripTolerance(covariance[i])) << i;

    // The printed rotation is orthonormal far within fromPaper16's 1e-5.
    const FieldValue& target = line->field("target");
    std::vector<double> printed;
    for (std::size_t start = 0; start <= target.text.size();) {
      const std::size_t slash = std::min(target.text.find('/', start), target.text.size());
      printed.push_back(std::stod(target.text.substr(start, slash - start)));
      start = slash + 1;
    }
    ASSERT_EQ(printed.size(), 16u);
    Eigen::Matrix3d R_printed;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_printed(r, c) = printed[static_cast<std::size_t>(4 * r + c)];
    EXPECT_TRUE(models::isRotation(R_printed, 1e-13));
    EXPECT_EQ(R_printed, T.linear());
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(target.pose.translation()[i], T.translation()[i],
                  roundTripTolerance(T.translation()[i]));
    EXPECT_LE((target.pose.linear() - T.linear()).cwiseAbs().maxCoeff(), kRotationTolerance);
    EXPECT_TRUE(models::isRotation(target.pose.linear(), 1e-13));
  }
}

// One code path: a key=value MoveP types to the same values as the paper's sheet line.
TEST(KeyValues, AMovePMessageTypesAsTheSheetLine) {
  const CommandRegistry registry = CommandRegistry::withBuiltins();
  const CommandTable sheet = buildCommandTable(
      "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/0.000000/-0.000001/0.999999/"
      "41.198987/0.000003/-1.000000/-0.000001/-0.001019/1.000000/0.000003/0.000000/63.992144/0/"
      "0/0/1/FALSE",
      "s.txt", registry, context());
  ASSERT_TRUE(sheet.ok()) << sheet.diagnosticsText();
  const CommandLine& s = sheet.commands.at(0);
  Diagnostics out;
  const auto m = typeKeyValues(
      {"obstacle_avoidance=FALSE",
       "target=0.000000,-0.000001,0.999999,41.198987,0.000003,-1.000000,-0.000001,-0.001019,"
       "1.000000,0.000003,0.000000,63.992144,0,0,0,1",
       "control=Position", "sampling_time=100", "angular_velocity=10", "velocity=5",
       "frame=Hole_RoadSide_CrossArm", "arm=RobotArm"},
      *registry.find("MoveP"), context(), kWhere, out);
  ASSERT_TRUE(m);
  EXPECT_TRUE(out.all().empty());
  EXPECT_EQ(m->agent, "MotionPlanner");
  ASSERT_EQ(m->fields.size(), s.fields.size());
  for (std::size_t i = 0; i < s.fields.size(); ++i) {
    EXPECT_EQ(m->fields[i].name, s.fields[i].name);
    EXPECT_EQ(m->fields[i].value, s.fields[i].value) << s.fields[i].name;
    EXPECT_EQ(m->fields[i].word, s.fields[i].word) << s.fields[i].name;
  }
  EXPECT_EQ(m->pose("target").matrix(), s.pose("target").matrix());
  EXPECT_EQ(m->field("velocity").where.str(), "m:3:6");  // the 6th key=value field
}

TEST(KeyValues, MessageErrorsNameTheCommandAndTheField) {
  const CommandSchema cmd = cmdSchema();
  auto with = [](std::string extra) {
    auto f = validCmd();
    f.push_back(std::move(extra));
    return f;
  };
  EXPECT_THAT(diagnosticsOf(validCmd(), cmd), ElementsAre());
  EXPECT_THAT(diagnosticsOf(with("abc"), cmd),
              ElementsAre("m:3:5: expected name=value, got 'abc'"));
  EXPECT_THAT(diagnosticsOf(with("x=1"), cmd),
              ElementsAre("m:3:5: Cmd: unknown field 'x' (fields: a, b, c, target)"));
  EXPECT_THAT(diagnosticsOf(with("a=6"), cmd), ElementsAre("m:3:5: Cmd: field 'a' given twice"));
  EXPECT_THAT(diagnosticsOf({"a=5", "b=probe", "c=TRUE"}, cmd),
              ElementsAre("m:3: Cmd: missing field 'target' (usage: "
                          "Cmd/a[cm/s]/b/c/target[16 numbers, cm])"));
  EXPECT_THAT(diagnosticsOf({"a=5", "b=probe", "c=TRUE", "target=1,0,0"}, cmd),
              ElementsAre("m:3:4: field 'target': a pose needs 16 comma-separated numbers, "
                          "found 3"));
  // Every message error at once, in field order, then the missing fields.
  EXPECT_THAT(
      diagnosticsOf({"a=5", "abc", "a=6", "target=1"}, cmd),
      ElementsAre("m:3:2: expected name=value, got 'abc'", "m:3:3: Cmd: field 'a' given twice",
                  "m:3:4: field 'target': a pose needs 16 comma-separated numbers, found 1",
                  "m:3: Cmd: missing field 'b' (usage: Cmd/a[cm/s]/b/c/target[16 "
                  "numbers, cm])",
                  "m:3: Cmd: missing field 'c' (usage: Cmd/a[cm/s]/b/c/target[16 "
                  "numbers, cm])"));
  // Joint targets have no key=value form.
  const CommandRegistry builtins = CommandRegistry::withBuiltins();
  EXPECT_THAT(diagnosticsOf({"vehicle=Vehicle"}, *builtins.find("MoveVehicle")),
              ElementsAre("m:3: MoveVehicle: field 'joints' is joint targets, which have no "
                          "key=value form"));
}

TEST(KeyValues, ValuesAreCheckedAsInASheetAtTheirFieldIndex) {
  const CommandSchema cmd = cmdSchema();
  auto replaced = [](std::size_t i, std::string field) {
    auto f = validCmd();
    f[i] = std::move(field);
    return f;
  };
  EXPECT_THAT(diagnosticsOf(replaced(0, "a=500"), cmd),
              ElementsAre("m:3:1: field 'a': 500 cm/s is out of range (0, 100] cm/s"));
  EXPECT_THAT(diagnosticsOf(replaced(0, "a="), cmd),
              ElementsAre("m:3:1: field 'a': '' is not a number"));
  EXPECT_THAT(diagnosticsOf(replaced(1, "b=no good"), cmd),
              ElementsAre("m:3:2: field 'b': 'no good' is not a name (letters, digits, '_', '-', "
                          "'.')"));
  EXPECT_THAT(diagnosticsOf(replaced(2, "c=MAYBE"), cmd),
              ElementsAre("m:3:3: field 'c': 'MAYBE' is not TRUE or FALSE"));
  EXPECT_THAT(diagnosticsOf(replaced(2, "c=FALSH"), cmd),
              ElementsAre("m:3:3: warning: field 'c': 'FALSH' read as FALSE (the paper's "
                          "spelling); write FALSE"));
  EXPECT_THAT(diagnosticsOf(replaced(3, "target=1,0,0,0,0,1,0,x,0,0,1,0,0,0,0,1"), cmd),
              ElementsAre("m:3:4: field 'target' value 8 of 16: 'x' is not a number"));
  const auto skew = diagnosticsOf(replaced(3, "target=1,0,0,0,0,1,0,0,0.5,0,1,0,0,0,0,1"), cmd);
  ASSERT_EQ(skew.size(), 1u);
  EXPECT_THAT(skew[0], HasSubstr("m:3:4: field 'target' (a 4x4 matrix with the translation in "
                                 "cm): 4x4 value 1: the upper-left 3x3 is not a rotation"));
  // Blanks around names, values and numbers are trimmed, as in a sheet.
  const std::string blanks = "target = 1, 0,0,0,0,1,0,0,0,0,1,0,0,0,0, 1";
  EXPECT_THAT(diagnosticsOf({" a = 5", "b=probe ", "c=true", blanks}, cmd), ElementsAre());

  // Checks against the DBs, and the schema's own check, located at the field.
  CommandSchema framed = cmd;
  framed.fields.push_back(FieldSpec::of("frame", FieldKind::Frame, "Frame"));
  framed.check = [](const CommandLine& line, const SheetContext&, Diagnostics& out) {
    if (line.flag("c") && line.number("a") > 0.5)
      out.error(line.field("a").where, "field 'a': too fast to hurry");
  };
  auto f = validCmd();
  f.insert(f.begin(), "frame=Nowhere");
  const auto nowhere = diagnosticsOf(f, framed);
  ASSERT_EQ(nowhere.size(), 1u);
  EXPECT_THAT(nowhere[0], HasSubstr("m:3:1: field 'frame': unknown frame 'Nowhere': not 'world'"));
  f[0] = "frame=world";
  f[1] = "a=60";
  EXPECT_THAT(diagnosticsOf(f, framed), ElementsAre("m:3:2: field 'a': too fast to hurry"));
  EXPECT_THAT(diagnosticsOf(f, framed, SheetContext{}),
              ElementsAre("m:3:1: field 'frame': no Robot DB or Environment DB to check the frame "
                          "'world' against"));
}

TEST(KeyValues, AVectorValueHasItsSizeOfNumbers) {
  CommandSchema s;
  s.name = "Estimate";
  s.agent = "VisionSystem";
  s.fields = {FieldSpec::vector("covariance", 36, "", 1.0, "6x6 covariance, row major")};
  EXPECT_EQ(s.usage(), "Estimate/covariance[36 numbers]");
  std::string numbers = "1e-6";
  for (int i = 1; i < 35; ++i) numbers += ",0";
  EXPECT_THAT(diagnosticsOf({"covariance=" + numbers}, s),
              ElementsAre("m:3:1: field 'covariance': expected 36 comma-separated numbers, "
                          "found 35"));
  EXPECT_THAT(diagnosticsOf({"covariance=" + numbers + ",1,2"}, s),
              ElementsAre("m:3:1: field 'covariance': expected 36 comma-separated numbers, "
                          "found 37"));
  std::string bad = numbers;
  bad.replace(bad.find(",0,0,0,"), 7, ",0,0,x,");
  EXPECT_THAT(diagnosticsOf({"covariance=" + bad + ",0"}, s),
              ElementsAre("m:3:1: field 'covariance': 'x' (number 4 of 36) is not a number"));
  EXPECT_THAT(diagnosticsOf({"covariance=" + numbers + ",inf"}, s),
              ElementsAre("m:3:1: field 'covariance': 'inf' (number 36 of 36) is not a number"));
  Diagnostics out;
  const auto line = typeKeyValues({"covariance=" + numbers + ",4"}, s, SheetContext{}, kWhere, out);
  ASSERT_TRUE(line);
  EXPECT_EQ(line->field("covariance").numbers.front(), 1e-6);
  EXPECT_EQ(line->field("covariance").numbers.back(), 4.0);
}

TEST(KeyValues, AnOptionalFieldMayBeLeftOut) {
  CommandSchema s = cmdSchema();
  s.fields[1].optional = true;  // b
  s.check = [](const CommandLine& line, const SheetContext&, Diagnostics& out) {
    if (line.has("b") && line.word("b") == "forbidden") out.error(line.field("b").where, "no");
  };
  Diagnostics out;
  const auto absent =
      typeKeyValues({"c=FALSE", "a=5", std::string("target=") + kIdentity}, s, {}, kWhere, out);
  ASSERT_TRUE(absent);
  EXPECT_FALSE(absent->has("b"));
  EXPECT_TRUE(absent->has("a"));
  ASSERT_EQ(absent->fields.size(), 3u);
  EXPECT_EQ(absent->fields[0].name, "a");  // schema order
  EXPECT_DOUBLE_EQ(absent->number("a"), 0.05);
  EXPECT_EQ(absent->text, std::string("Cmd/c=FALSE/a=5/target=") + kIdentity);
  const auto present = typeKeyValues(validCmd(), s, {}, kWhere, out);
  ASSERT_TRUE(present);
  EXPECT_EQ(present->word("b"), "probe");
  EXPECT_TRUE(out.all().empty());
  auto forbidden = validCmd();
  forbidden[1] = "b=forbidden";
  EXPECT_THAT(diagnosticsOf(forbidden, s, {}), ElementsAre("m:3:2: no"));
  // A field that is not optional still must be given.
  EXPECT_THAT(diagnosticsOf({"a=5", "c=TRUE"}, s, {}),
              ElementsAre("m:3: Cmd: missing field 'target' (usage: Cmd/a[cm/s]/b/c/target[16 "
                          "numbers, cm])"));
}

TEST(KeyValueWriter, WritesTheSchemasUnitsAndRefusesWhatItCannotWrite) {
  CommandSchema s = cmdSchema();
  s.fields.push_back(FieldSpec::vector("covariance", 3, "mm", 1e-3, "Covariance"));
  s.fields.push_back(FieldSpec::integer("hold", "frames", 1.0, Range::closed(1, 100), "Hold"));
  KeyValueWriter w(s);
  w.number("a", 0.05).flag("c", true).word("b", "probe").vector("covariance", {1e-3, 0, -2.5e-3});
  w.number("hold", 3.0).pose("target", Eigen::Isometry3d(Eigen::Translation3d(0.25, 0, -1)));
  EXPECT_THAT(w.fields(), ElementsAre("a=5", "c=TRUE", "b=probe", "covariance=1,0,-2.5", "hold=3",
                                      "target=1,0,0,25,0,1,0,0,0,0,1,-100,0,0,0,1"));
  EXPECT_EQ(invalidArgument([&] { w.number("x", 1); }),
            "Cmd: unknown field 'x' (fields: a, b, c, target, covariance, hold)");
  EXPECT_EQ(invalidArgument([&] { w.number("a", 1); }), "Cmd: field 'a' given twice");
  KeyValueWriter v(s);
  EXPECT_EQ(invalidArgument([&] { v.number("target", 1); }),
            "Cmd: field 'target' is a pose, not a number");
  EXPECT_EQ(invalidArgument([&] { v.pose("a", Eigen::Isometry3d::Identity()); }),
            "Cmd: field 'a' is a number, not a pose");
  EXPECT_EQ(invalidArgument([&] { v.word("c", "TRUE"); }),
            "Cmd: field 'c' is a boolean, not a word");
  EXPECT_EQ(invalidArgument([&] { v.flag("b", true); }), "Cmd: field 'b' is a name, not a boolean");
  EXPECT_EQ(invalidArgument([&] { v.vector("hold", {1}); }),
            "Cmd: field 'hold' is a whole number, not a vector");
  EXPECT_EQ(invalidArgument([&] { v.number("a", std::nan("")); }),
            "Cmd: field 'a': nan is not finite");
  EXPECT_THAT(invalidArgument([&] { v.number("a", 1e307); }), HasSubstr(" is not finite in cm/s"));
  EXPECT_EQ(invalidArgument([&] { v.number("hold", 2.5); }),
            "Cmd: field 'hold': 2.5 frames is not a whole number");
  const std::vector<double> two{1, 2}, infinite{1, 2, INFINITY};
  EXPECT_EQ(invalidArgument([&] { v.vector("covariance", two); }),
            "Cmd: field 'covariance': expected 3 numbers, got 2");
  EXPECT_EQ(invalidArgument([&] { v.vector("covariance", infinite); }),
            "Cmd: field 'covariance' number 3 of 3: inf is not finite");
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation().x() = INFINITY;
  EXPECT_EQ(invalidArgument([&] { v.pose("target", far); }),
            "Cmd: field 'target' value 4 of 16: inf is not finite");
  EXPECT_TRUE(v.fields().empty());  // a throwing call writes nothing
  // A whole number within rounding of its unit is written rounded.
  v.number("hold", 7.000000000001);
  EXPECT_THAT(v.fields(), ElementsAre("hold=7"));
}

// The same Vector kind in a task sheet: one '/'-field with commas.
TEST(SheetVector, IsOneFieldOfCommaSeparatedNumbersInSIUnits) {
  CommandRegistry r;
  CommandSchema s;
  s.name = "Cov";
  s.agent = "Estimator";
  FieldSpec cov = FieldSpec::vector("cov", 3, "mm", 1e-3, "Diagonal");
  cov.range = Range::closed(-1000, 1000);
  s.fields = {FieldSpec::of("who", FieldKind::Name, "Whose"), cov,
              FieldSpec::number("w", "", 1.0, Range::closed(0, 10), "Weight")};
  r.add(s);
  EXPECT_EQ(r.find("Cov")->usage(), "Cov/who/cov[3 numbers, mm]/w");
  EXPECT_EQ(r.find("Cov")->rawFieldCount(), 3);
  const CommandTable t = buildCommandTable("Cov/probe/ 1, 2.5 ,-3e2 /7\n", "s.txt", r, {});
  ASSERT_TRUE(t.ok()) << t.diagnosticsText();
  const FieldValue& v = t.commands.at(0).field("cov");
  EXPECT_EQ(v.kind, FieldKind::Vector);
  EXPECT_EQ(v.text, "1, 2.5 ,-3e2");
  EXPECT_EQ(v.where.column, 12);  // the first non-blank character
  EXPECT_THAT(v.numbers, ElementsAre(1 * 1e-3, 2.5 * 1e-3, -3e2 * 1e-3));
  EXPECT_EQ(t.commands[0].number("w"), 7.0);

  const auto error = [&](const std::string& text) {
    return buildCommandTable(text, "s.txt", r, {}).diagnosticsText();
  };
  EXPECT_EQ(error("Cov/probe/1,2/7"),
            "s.txt:1:11: Cov field 3 (cov): expected 3 comma-separated numbers, found 2\n");
  EXPECT_EQ(error("Cov/probe/1,x,3/7"),
            "s.txt:1:11: Cov field 3 (cov): 'x' (number 2 of 3) is not a number\n");
  EXPECT_EQ(error("Cov/probe/1,,3/7"), "s.txt:1:11: Cov field 3 (cov): number 2 of 3 is empty\n");
  EXPECT_EQ(error("Cov/probe/1,2,5000/7"),
            "s.txt:1:11: Cov field 3 (cov): 5000 mm (number 3 of 3) is out of range [-1000, 1000] "
            "mm\n");
  // A positional sheet ignores `optional`: every field is written.
  CommandRegistry r2;
  s.fields[2].optional = true;
  r2.add(s);
  EXPECT_THAT(buildCommandTable("Cov/probe/1,2,3", "s.txt", r2, {}).diagnosticsText(),
              HasSubstr("Cov takes 3 fields after the command name, found 2"));

  CommandSchema empty = s;
  empty.name = "Bad";
  empty.fields[1].size = 0;
  EXPECT_EQ(invalidArgument([&] { r.add(empty); }),
            "command 'Bad' field 'cov': a vector needs a size of at least 1, not 0");
}

}  // namespace
