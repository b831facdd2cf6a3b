#include <dlfcn.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <variant>

#include <linework/models/pose.hpp>
#include <linework/tasks/registry.hpp>

namespace linework::tasks {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string formatNumber(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string withUnit(const std::string& value, const std::string& unit) {
  return unit.empty() ? value : value + " " + unit;
}

bool isWord(std::string_view s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

std::string join(const std::vector<std::string>& names, const char* sep = ", ") {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : sep) + n;
  return s;
}

std::optional<double> parseReal(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

bool isInteger(std::string_view text) {
  if (!text.empty() && (text.front() == '+' || text.front() == '-')) text.remove_prefix(1);
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isdigit(static_cast<unsigned char>(c));
  });
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

models::SourceLocation at(const RawLine& raw, const RawField& f) {
  return {raw.where.file, raw.where.line, f.column};
}

// "MoveP field 4 (velocity)": fields counted from 1 at the command name, as Table II;
// "field 'velocity'" in a key=value message.
std::string label(const CommandSchema& schema, FieldNaming naming, int field_number,
                  const FieldSpec& spec) {
  if (naming == FieldNaming::KeyValue) return "field '" + spec.name + "'";
  return schema.name + " field " + std::to_string(field_number) + " (" + spec.name + ")";
}

// Number `index` (0-based) of the pose starting at field `field_number`:
// "MoveP field 15 (target value 8 of 16)", or "field 'target' value 8 of 16".
std::string poseValueLabel(const CommandSchema& schema, FieldNaming naming, int field_number,
                           const FieldSpec& spec, int index) {
  const std::string of = "value " + std::to_string(index + 1) + " of 16";
  if (naming == FieldNaming::KeyValue) return "field '" + spec.name + "' " + of;
  return schema.name + " field " + std::to_string(field_number + index) + " (" + spec.name + " " +
         of + ")";
}

// The pose as a whole: "MoveP fields 8-23 (target, a 4x4 matrix with the translation in
// cm)", or "field 'target' (a 4x4 matrix with the translation in cm)".
std::string poseLabel(const CommandSchema& schema, FieldNaming naming, int field_number,
                      const FieldSpec& spec) {
  const std::string matrix = "a 4x4 matrix with the translation in cm";
  if (naming == FieldNaming::KeyValue) return "field '" + spec.name + "' (" + matrix + ")";
  return schema.name + " fields " + std::to_string(field_number) + "-" +
         std::to_string(field_number + 15) + " (" + spec.name + ", " + matrix + ")";
}

// `text` split at every ',', blanks around each item trimmed: "1, 2," gives "1", "2", "";
// "" gives one empty item.
std::vector<std::string_view> splitAtCommas(std::string_view text) {
  std::vector<std::string_view> items;
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    std::string_view item = text.substr(start, comma == text.npos ? text.npos : comma - start);
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) item.remove_prefix(1);
    while (!item.empty() && (item.back() == ' ' || item.back() == '\t')) item.remove_suffix(1);
    items.push_back(item);
    if (comma == text.npos) return items;
    start = comma + 1;
  }
}

// The numbers of a Vector field in sheet units, or what is wrong with them (the text that
// follows "<field label>: ").
std::variant<std::vector<double>, std::string> parseVector(std::string_view text,
                                                           const FieldSpec& spec) {
  const std::vector<std::string_view> items = splitAtCommas(text);
  const std::string size = std::to_string(spec.size);
  if (items.size() != static_cast<std::size_t>(spec.size))
    return "expected " + size + " comma-separated numbers, found " + std::to_string(items.size());
  std::vector<double> values;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string item(items[i]);
    const std::string which = "number " + std::to_string(i + 1) + " of " + size;
    if (item.empty()) return which + " is empty";
    const auto x = parseReal(item);
    if (!x) return "'" + item + "' (" + which + ") is not a number";
    if (spec.range && !spec.range->contains(*x))
      return withUnit(item, spec.unit) + " (" + which + ") is out of range " +
             withUnit(spec.range->str(), spec.unit);
    values.push_back(*x);
  }
  return values;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Range, FieldSpec, CommandSchema

bool Range::contains(double v) const {
  return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string Range::str() const {
  return std::string(lo_open ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) +
         (hi_open ? ")" : "]");
}

FieldSpec FieldSpec::number(std::string name, std::string unit, double to_si, Range range,
                            std::string description) {
  FieldSpec f;
  f.name = std::move(name);
  f.kind = FieldKind::Number;
  f.unit = std::move(unit);
  f.to_si = to_si;
  f.range = range;
  f.description = std::move(description);
  return f;
}

FieldSpec FieldSpec::integer(std::string name, std::string unit, double to_si, Range range,
                             std::string description) {
  FieldSpec f = number(std::move(name), std::move(unit), to_si, range, std::move(description));
  f.kind = FieldKind::Integer;
  return f;
}

FieldSpec FieldSpec::choice(std::string name, std::vector<std::string> choices,
                            std::string description) {
  FieldSpec f;
  f.name = std::move(name);
  f.kind = FieldKind::Choice;
  f.choices = std::move(choices);
  f.description = std::move(description);
  return f;
}

FieldSpec FieldSpec::of(std::string name, FieldKind kind, std::string description) {
  FieldSpec f;
  f.name = std::move(name);
  f.kind = kind;
  f.description = std::move(description);
  return f;
}

FieldSpec FieldSpec::feature(std::string name, std::optional<models::FeatureType> type,
                             std::string description) {
  FieldSpec f = of(std::move(name), FieldKind::Feature, std::move(description));
  f.feature_type = type;
  return f;
}

FieldSpec FieldSpec::vector(std::string name, int size, std::string unit, double to_si,
                            std::string description) {
  FieldSpec f = of(std::move(name), FieldKind::Vector, std::move(description));
  f.size = size;
  f.unit = std::move(unit);
  f.to_si = to_si;
  return f;
}

int FieldSpec::width() const { return kind == FieldKind::Pose ? 16 : 1; }

std::string CommandSchema::usage() const {
  std::string s = name;
  for (const auto& f : fields) {
    s += "/";
    if (f.kind == FieldKind::Pose)
      s += f.name + "[16 numbers, cm]";
    else if (f.kind == FieldKind::JointTargets)
      s += "<joint>/<value>...";
    else if (f.kind == FieldKind::Choice)
      s += join(f.choices, "|");
    else if (f.kind == FieldKind::Vector)
      s += f.name + "[" + std::to_string(f.size) + " numbers" +
           (f.unit.empty() ? "" : ", " + f.unit) + "]";
    else
      s += f.unit.empty() ? f.name : f.name + "[" + f.unit + "]";
  }
  return s;
}

int CommandSchema::rawFieldCount() const {
  int n = 0;
  for (const auto& f : fields) {
    if (f.kind == FieldKind::JointTargets) return -1;
    n += f.width();
  }
  return n;
}

// ---------------------------------------------------------------------------------------
// SheetContext

std::vector<std::string> SheetContext::armNames() const {
  if (!robot) return {};
  return {"RobotArm", robot->name};
}

bool SheetContext::hasFrame(const std::string& frame) const {
  if (frame == "world") return true;
  if (environment && environment->hasFrame(frame)) return true;
  if (robot) {
    if (robot->findLink(frame) || robot->findFrame(frame)) return true;
    if (robot->stereo && robot->stereo->frame == frame) return true;
    if (robot->ft && robot->ft->frame == frame) return true;
  }
  return false;
}

SheetContext SheetContext::load(const std::string& robot_file, const std::string& scene_file) {
  SheetContext c;
  c.robot = std::make_shared<const models::RobotModel>(models::loadRobot(robot_file));
  c.environment =
      std::make_shared<const models::Environment>(models::Environment::load(scene_file));
  return c;
}

// ---------------------------------------------------------------------------------------
// Typing a line

std::optional<CommandLine> typeLine(const RawLine& raw, const CommandSchema& schema,
                                    const SheetContext& context, Diagnostics& out,
                                    FieldNaming naming) {
  const std::size_t before = out.errorCount();
  const int found = static_cast<int>(raw.fields.size()) - 1;
  const int expected = schema.rawFieldCount();
  const bool variadic = expected < 0;
  int fixed = 0;  // raw fields before a JointTargets field
  for (const auto& f : schema.fields)
    if (f.kind != FieldKind::JointTargets) fixed += f.width();
  const int needed = variadic ? fixed + 2 : expected;
  if (found < needed || (!variadic && found > expected)) {
    const std::string counts =
        variadic ? "at least " + std::to_string(needed) : std::to_string(expected);
    std::string msg = schema.name + " takes " + counts + " field" + (needed == 1 ? "" : "s") +
                      " after the command name, found " + std::to_string(found) +
                      " (usage: " + schema.usage() + ")";
    models::SourceLocation where = raw.where;
    if (found > expected && !variadic) {
      where.column = raw.fields[static_cast<std::size_t>(expected) + 1].column;
    } else {
      const RawField& last = raw.fields.back();
      where.column = last.column + static_cast<int>(last.text.size());
    }
    out.error(where, msg);
    return std::nullopt;
  }

  CommandLine line;
  line.command = schema.name;
  line.agent = schema.agent;
  line.where = raw.where;
  line.text = raw.text;
  std::size_t k = 1;  // raw index
  for (const FieldSpec& spec : schema.fields) {
    const int number = static_cast<int>(k) + 1;
    const RawField& rf = raw.fields[k];
    FieldValue v;
    v.name = spec.name;
    v.kind = spec.kind;
    v.text = rf.text;
    v.where = at(raw, rf);
    const std::string what = label(schema, naming, number, spec);
    switch (spec.kind) {
      case FieldKind::Name:
        if (!isWord(rf.text))
          out.error(v.where,
                    what + ": '" + rf.text + "' is not a name (letters, digits, '_', '-', '.')");
        v.word = rf.text;
        break;
      case FieldKind::Choice:
        if (std::find(spec.choices.begin(), spec.choices.end(), rf.text) == spec.choices.end()) {
          std::string msg = what + ": '" + rf.text + "' is not one of " + join(spec.choices);
          for (const auto& c : spec.choices)
            if (upper(c) == upper(rf.text))
              msg += " (spelling is case-sensitive: write '" + c + "')";
          out.error(v.where, msg);
        }
        v.word = rf.text;
        break;
      case FieldKind::Number:
      case FieldKind::Integer: {
        const auto x = parseReal(rf.text);
        if (!x) {
          out.error(v.where, what + ": '" + rf.text + "' is not a number");
        } else if (spec.kind == FieldKind::Integer && !isInteger(rf.text)) {
          out.error(v.where, what + ": '" + rf.text + "' is not a whole number");
        } else if (spec.range && !spec.range->contains(*x)) {
          out.error(v.where, what + ": " + withUnit(rf.text, spec.unit) + " is out of range " +
                                 withUnit(spec.range->str(), spec.unit));
        }
        v.value = x.value_or(0.0) * spec.to_si;
        break;
      }
      case FieldKind::Boolean: {
        const std::string u = upper(rf.text);
        if (u == "TRUE") {
          v.flag = true;
        } else if (u == "FALSE") {
          v.flag = false;
        } else if (u == "FALSH") {
          v.flag = false;
          out.warning(v.where, what + ": '" + rf.text +
                                   "' read as FALSE (the paper's spelling); write FALSE");
        } else {
          out.error(v.where, what + ": '" + rf.text + "' is not TRUE or FALSE");
        }
        break;
      }
      case FieldKind::Arm: {
        v.word = rf.text;
        const auto arms = context.armNames();
        if (!context.robot)
          out.error(v.where, what + ": no Robot DB to check the arm '" + rf.text + "' against");
        else if (std::find(arms.begin(), arms.end(), rf.text) == arms.end())
          out.error(v.where, what + ": unknown arm '" + rf.text + "'; the Robot DB '" +
                                 context.robot->name + "' has one arm: RobotArm (or " +
                                 context.robot->name + ")");
        break;
      }
      case FieldKind::Frame:
        v.word = rf.text;
        if (!context.robot && !context.environment)
          out.error(v.where, what + ": no Robot DB or Environment DB to check the frame '" +
                                 rf.text + "' against");
        else if (!context.hasFrame(rf.text))
          out.error(v.where,
                    what + ": unknown frame '" + rf.text +
                        "': not 'world', an object or feature of the Environment DB" +
                        (context.environment ? " '" + context.environment->name() + "'" : "") +
                        ", nor a link or frame of the Robot DB" +
                        (context.robot ? " '" + context.robot->name + "'" : ""));
        break;
      case FieldKind::Feature: {
        v.word = rf.text;
        if (!context.environment) {
          out.error(v.where,
                    what + ": no Environment DB to check the feature '" + rf.text + "' against");
          break;
        }
        const models::Feature* feature = context.environment->findFeature(rf.text);
        if (!feature) {
          std::vector<std::string> candidates;
          for (const auto& obj : context.environment->objects())
            for (const auto& f : obj.features)
              if (!spec.feature_type || f.type == *spec.feature_type) candidates.push_back(f.name);
          out.error(v.where,
                    what + ": unknown feature '" + rf.text + "' in the Environment DB '" +
                        context.environment->name() + "'" +
                        (candidates.empty()
                             ? std::string()
                             : " (" +
                                   std::string(spec.feature_type
                                                   ? models::toString(*spec.feature_type) + "s"
                                                   : "features") +
                                   ": " + join(candidates) + ")"));
        } else if (spec.feature_type && feature->type != *spec.feature_type) {
          out.error(v.where, what + ": '" + rf.text + "' is a " + models::toString(feature->type) +
                                 ", not a " + models::toString(*spec.feature_type));
        }
        break;
      }
      case FieldKind::Pose: {
        std::array<double, 16> m{};
        bool good = true;
        std::string text;
        for (int i = 0; i < 16; ++i) {
          const RawField& f = raw.fields[k + static_cast<std::size_t>(i)];
          text += (i ? "/" : "") + f.text;
          const auto x = parseReal(f.text);
          if (!x) {
            out.error(at(raw, f), poseValueLabel(schema, naming, number, spec, i) + ": '" + f.text +
                                      "' is not a number");
            good = false;
          } else {
            m[static_cast<std::size_t>(i)] = *x;
          }
        }
        v.text = text;
        if (good) {
          try {
            v.pose = models::fromPaper16(m);
          } catch (const std::invalid_argument& e) {
            // "4x4 value K: ..." names the number; point at it.
            std::string msg = e.what();
            models::SourceLocation where = v.where;
            int idx = 0;
            if (std::sscanf(msg.c_str(), "4x4 value %d", &idx) == 1 && idx >= 1 && idx <= 16)
              where = at(raw, raw.fields[k + static_cast<std::size_t>(idx) - 1]);
            out.error(where, poseLabel(schema, naming, number, spec) + ": " + msg);
          }
        }
        break;
      }
      case FieldKind::JointTargets: {
        const std::size_t rest = raw.fields.size() - k;
        if (rest % 2 != 0) {
          out.error(at(raw, raw.fields.back()),
                    what + ": joint targets come in pairs <joint>/<value>; '" +
                        raw.fields.back().text + "' has no value");
        }
        if (!context.robot) {
          out.error(v.where, what + ": no Robot DB to check the joints against");
          k = raw.fields.size();
          break;
        }
        const auto names = context.robot->platformJointNames();
        std::set<std::string> seen;
        std::string text;
        for (std::size_t i = k; i + 1 < raw.fields.size(); i += 2) {
          const RawField& jf = raw.fields[i];
          const RawField& xf = raw.fields[i + 1];
          text += (text.empty() ? "" : "/") + jf.text + "/" + xf.text;
          if (std::find(names.begin(), names.end(), jf.text) == names.end()) {
            out.error(at(raw, jf), what + ": '" + jf.text +
                                       "' is not a movable platform joint of the Robot DB '" +
                                       context.robot->name + "' (" + join(names) + ")");
            continue;
          }
          if (!seen.insert(jf.text).second) {
            out.error(at(raw, jf), what + ": joint '" + jf.text + "' is given twice");
            continue;
          }
          const models::JointSpec* joint = context.robot->findJoint(jf.text);
          const bool revolute = joint->type == models::JointType::revolute;
          const std::string unit = revolute ? "deg" : "cm";
          const double to_si = revolute ? kDeg : 0.01;
          const auto x = parseReal(xf.text);
          if (!x) {
            out.error(at(raw, xf),
                      what + ": '" + xf.text + "' (" + jf.text + ", " + unit + ") is not a number");
            continue;
          }
          const Range limits =
              Range::closed(joint->position_lower / to_si, joint->position_upper / to_si);
          // The limits come back from SI through a division: allow its rounding.
          const double slack = 1e-9 * std::max(1.0, std::abs(*x));
          if (*x < limits.lo - slack || *x > limits.hi + slack) {
            out.error(at(raw, xf), what + ": " + jf.text + " = " + xf.text + " " + unit +
                                       " is outside its limits " + limits.str() + " " + unit);
            continue;
          }
          v.joints.emplace_back(jf.text, *x * to_si);
        }
        v.text = text;
        k = raw.fields.size();
        break;
      }
      case FieldKind::Vector: {
        auto parsed = parseVector(rf.text, spec);
        if (const auto* why = std::get_if<std::string>(&parsed)) {
          out.error(v.where, what + ": " + *why);
          break;
        }
        v.numbers = std::get<std::vector<double>>(std::move(parsed));
        for (double& x : v.numbers) x *= spec.to_si;
        break;
      }
    }
    line.fields.push_back(std::move(v));
    if (spec.kind != FieldKind::JointTargets) k += static_cast<std::size_t>(spec.width());
  }
  if (out.errorCount() != before) return std::nullopt;
  if (schema.check) schema.check(line, context, out);
  if (out.errorCount() != before) return std::nullopt;
  return line;
}

// ---------------------------------------------------------------------------------------
// Results and cancellation

const char* toString(CommandStatus status) {
  switch (status) {
    case CommandStatus::Succeeded:
      return "succeeded";
    case CommandStatus::Failed:
      return "failed";
    case CommandStatus::Aborted:
      return "aborted";
    case CommandStatus::Skipped:
      return "skipped";
  }
  return "?";
}

CommandResult CommandResult::success(std::string message) {
  return {CommandStatus::Succeeded, std::move(message), {}};
}
CommandResult CommandResult::failure(std::string message) {
  return {CommandStatus::Failed, std::move(message), {}};
}
CommandResult CommandResult::aborted(std::string message) {
  return {CommandStatus::Aborted, std::move(message), {}};
}

struct CancelToken::State {
  mutable std::mutex mutex;
  mutable std::condition_variable cv;
  bool cancelled = false;
};

CancelToken::CancelToken() : state_(std::make_shared<State>()) {}

void CancelToken::cancel() const {
  {
    std::lock_guard lock(state_->mutex);
    state_->cancelled = true;
  }
  state_->cv.notify_all();
}

bool CancelToken::cancelled() const {
  std::lock_guard lock(state_->mutex);
  return state_->cancelled;
}

bool CancelToken::waitFor(std::chrono::nanoseconds duration) const {
  std::unique_lock lock(state_->mutex);
  return !state_->cv.wait_for(lock, duration, [&] { return state_->cancelled; });
}

// ---------------------------------------------------------------------------------------
// Registry

CommandRegistry::CommandRegistry() = default;
CommandRegistry::~CommandRegistry() {
  entries_.clear();  // handlers first: their code may be in a plugin
  plugins_.clear();
}
CommandRegistry::CommandRegistry(const CommandRegistry&) = default;
CommandRegistry& CommandRegistry::operator=(const CommandRegistry&) = default;
CommandRegistry::CommandRegistry(CommandRegistry&&) noexcept = default;
CommandRegistry& CommandRegistry::operator=(CommandRegistry&&) noexcept = default;

CommandRegistry CommandRegistry::withBuiltins() {
  CommandRegistry r;
  addBuiltinCommands(r);
  return r;
}

void CommandRegistry::add(CommandSchema schema, CommandHandler handler, std::string origin) {
  const bool name_ok =
      !schema.name.empty() && std::all_of(schema.name.begin(), schema.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
      });
  if (!name_ok)
    throw std::invalid_argument("command name '" + schema.name +
                                "' is not a word (letters, digits, '_')");
  if (const auto it = entries_.find(schema.name); it != entries_.end())
    throw std::invalid_argument("command '" + schema.name + "' is already registered (" +
                                it->second.origin + ")");
  if (schema.agent.empty())
    throw std::invalid_argument("command '" + schema.name + "' names no agent to run it");
  for (std::size_t i = 0; i < schema.fields.size(); ++i) {
    const FieldSpec& f = schema.fields[i];
    const std::string where = "command '" + schema.name + "' field '" + f.name + "'";
    if (f.name.empty())
      throw std::invalid_argument("command '" + schema.name + "' has a field without a name");
    if (f.kind == FieldKind::JointTargets && i + 1 != schema.fields.size())
      throw std::invalid_argument(where + ": joint targets must be the last field");
    if (f.kind == FieldKind::Choice && f.choices.empty())
      throw std::invalid_argument(where + ": a choice needs choices");
    if (f.kind == FieldKind::Vector && f.size < 1)
      throw std::invalid_argument(where + ": a vector needs a size of at least 1, not " +
                                  std::to_string(f.size));
    if (f.range && !(f.range->lo <= f.range->hi))
      throw std::invalid_argument(where + ": range " + f.range->str() + " is empty");
    for (std::size_t j = 0; j < i; ++j)
      if (schema.fields[j].name == f.name)
        throw std::invalid_argument(where + " is declared twice");
  }
  const std::string name = schema.name;
  entries_.emplace(name, Entry{std::move(schema), std::move(handler), std::move(origin)});
}

void CommandRegistry::bind(const std::string& name, CommandHandler handler) {
  const auto it = entries_.find(name);
  if (it == entries_.end())
    throw std::invalid_argument("cannot bind a handler: unknown command '" + name + "'");
  it->second.handler = std::move(handler);
}

const CommandSchema* CommandRegistry::find(const std::string& name) const {
  const auto it = entries_.find(name);
  return it == entries_.end() ? nullptr : &it->second.schema;
}

bool CommandRegistry::hasHandler(const std::string& name) const {
  const auto it = entries_.find(name);
  return it != entries_.end() && static_cast<bool>(it->second.handler);
}

std::string CommandRegistry::origin(const std::string& name) const {
  const auto it = entries_.find(name);
  return it == entries_.end() ? std::string() : it->second.origin;
}

std::vector<std::string> CommandRegistry::names() const {
  std::vector<std::string> n;
  for (const auto& [name, e] : entries_) n.push_back(name);
  return n;
}

CommandResult CommandRegistry::run(const CommandLine& line, const CancelToken& cancel) const {
  const auto it = entries_.find(line.command);
  if (it == entries_.end()) return CommandResult::failure("unknown command '" + line.command + "'");
  if (!it->second.handler)
    return CommandResult::failure("no handler for '" + line.command + "' in this process (the " +
                                  it->second.schema.agent + " agent runs it)");
  return it->second.handler(line, cancel);
}

void CommandRegistry::loadPlugin(const std::string& path) {
  const std::string who = "plugin '" + path + "'";
  std::error_code ec;
  if (path.find('/') != std::string::npos && !std::filesystem::exists(path, ec))
    throw std::invalid_argument("cannot load " + who + ": no such file");
  dlerror();
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* err = dlerror();
    throw std::invalid_argument("cannot load " + who + ": " + (err ? err : "unknown error"));
  }
  std::shared_ptr<void> library(handle, [](void* h) { dlclose(h); });
  dlerror();
  void* symbol = dlsym(handle, kPluginEntry);
  if (!symbol)
    throw std::invalid_argument(who + " has no function " + std::string(kPluginEntry) +
                                " (extern \"C\" void " + kPluginEntry +
                                "(linework::tasks::CommandRegistry&))");
  const auto entry = reinterpret_cast<PluginEntry>(symbol);
  CommandRegistry staged;
  try {
    entry(staged);
  } catch (const std::exception& e) {
    staged.entries_.clear();
    throw std::invalid_argument(who + " failed to register its commands: " + e.what());
  }
  for (const auto& [name, e] : staged.entries_) {
    if (const auto it = entries_.find(name); it != entries_.end()) {
      // The message first: `name` lives in staged.entries_, which clear() frees.
      std::invalid_argument error(who + ": command '" + name + "' is already registered (" +
                                  it->second.origin + ")");
      staged.entries_.clear();
      throw error;
    }
  }
  for (auto& [name, e] : staged.entries_) {
    e.origin = path;
    entries_.emplace(name, std::move(e));
  }
  staged.entries_.clear();
  plugins_.push_back(std::move(library));
}

// ---------------------------------------------------------------------------------------
// Built-in commands (tasks/COMMANDS.md)

namespace {

using models::FeatureType;

const models::Feature* featureOf(const SheetContext& c, const CommandLine& line) {
  return c.environment ? c.environment->findFeature(line.word("target")) : nullptr;
}

void checkFind(const CommandLine& line, const SheetContext& c, Diagnostics& out) {
  const std::string& kind = line.word("kind");
  const FieldValue& target = line.field("target");
  const std::string& name = target.word;
  const std::string what = "Find field 3 (target)";
  if (kind == "Bolt") {
    if (!c.robot) {
      out.error(target.where, what + ": no Robot DB to check the bolt '" + name + "' against");
      return;
    }
    const auto& held = c.robot->tool.held_object;
    if (!held || (name != held->link && name != held->tip_frame && name != "Bolt"))
      out.error(
          target.where,
          what + ": '" + name + "' is not the bolt the Robot DB '" + c.robot->name + "' holds" +
              (held ? " (its link '" + held->link + "' or tip frame '" + held->tip_frame + "')"
                    : " (it holds none)"));
    return;
  }
  if (!c.environment) {
    out.error(target.where, what + ": no Environment DB to check '" + name + "' against");
    return;
  }
  if (kind == "Object") {
    if (!c.environment->findObject(name))
      out.error(target.where, what + ": no object '" + name + "' in the Environment DB '" +
                                  c.environment->name() + "'");
    return;
  }
  const FeatureType want = kind == "Hole"    ? FeatureType::Hole
                           : kind == "Point" ? FeatureType::Point
                                             : FeatureType::Edge;
  const models::Feature* f = c.environment->findFeature(name);
  if (!f)
    out.error(target.where, what + ": no feature '" + name + "' in the Environment DB '" +
                                c.environment->name() + "'");
  else if (f->type != want)
    out.error(target.where, what + ": '" + name + "' is a " + models::toString(f->type) +
                                ", not a " + models::toString(want));
}

void checkMoveP(const CommandLine& line, const SheetContext& c, Diagnostics& out) {
  if (!c.reachable) return;  // buildCommandTable warns once
  const FieldValue& target = line.field("target");
  if (auto why = c.reachable(line.word("arm"), target.pose, line.word("frame")))
    out.error(target.where, "MoveP target (fields 8-23) is not reachable in frame '" +
                                line.word("frame") + "': " + *why);
}

void checkMoveVF(const CommandLine& line, const SheetContext&, Diagnostics& out) {
  const double l0 = line.number("lambda_0"), linf = line.number("lambda_inf"),
               slope = line.number("lambda_slope_0");
  if (line.word("gain") == "Adaptive") {
    if (!(linf < l0))
      out.error(line.field("lambda_inf").where,
                "MoveVF field 6 (lambda_inf): an adaptive gain needs lambda_inf < lambda_0 (" +
                    line.field("lambda_inf").text + " >= " + line.field("lambda_0").text + ")");
    if (!(slope > 0))
      out.error(line.field("lambda_slope_0").where,
                "MoveVF field 7 (lambda_slope_0): an adaptive gain needs a slope > 0");
  } else if (linf != 0 || slope != 0) {
    out.warning(line.field("lambda_inf").where,
                "MoveVF fields 6-7 (lambda_inf, lambda_slope_0) are not used by a Constant gain; "
                "write 0");
  }
}

void checkMoveFC(const CommandLine& line, const SheetContext& c, Diagnostics& out) {
  const FieldValue& force = line.field("force");
  const FieldValue& limit = line.field("force_limit");
  if (!(limit.value > force.value))
    out.error(limit.where, "MoveFC field 6 (force_limit): " + limit.text +
                               " N must exceed the insertion force " + force.text + " N");
  if (c.robot && c.robot->ft && c.robot->ft->force_range_N.z() > 0 &&
      limit.value > c.robot->ft->force_range_N.z())
    out.error(limit.where, "MoveFC field 6 (force_limit): " + limit.text +
                               " N exceeds the F/T sensor's axial range " +
                               formatNumber(c.robot->ft->force_range_N.z()) + " N");
  const FieldValue& depth = line.field("depth");
  if (c.robot && c.robot->tool.held_object && c.robot->tool.held_object->length_m > 0 &&
      depth.value > c.robot->tool.held_object->length_m + 1e-12)
    out.error(depth.where, "MoveFC field 5 (depth): " + depth.text +
                               " mm is longer than the held bolt (" +
                               formatNumber(c.robot->tool.held_object->length_m * 1000) + " mm)");
  if (const models::Feature* hole = featureOf(c, line);
      hole && hole->depth_m > 0 && depth.value > hole->depth_m + 1e-12)
    out.error(depth.where, "MoveFC field 5 (depth): " + depth.text +
                               " mm is deeper than the hole '" + hole->name + "' (" +
                               formatNumber(hole->depth_m * 1000) + " mm)");
  const FieldValue& radius = line.field("spiral_radius");
  const FieldValue& pitch = line.field("spiral_pitch");
  if (radius.value > 0 && !(pitch.value > 0))
    out.error(pitch.where, "MoveFC field 7 (spiral_pitch): a spiral search of radius " +
                               radius.text + " mm needs a pitch > 0");
}

void checkMoveVehicle(const CommandLine& line, const SheetContext& c, Diagnostics& out) {
  const FieldValue& v = line.field("vehicle");
  if (v.word != "Vehicle" && !(c.robot && v.word == c.robot->name))
    out.error(v.where, "MoveVehicle field 2 (vehicle): unknown vehicle '" + v.word +
                           "'; the Robot DB has one: Vehicle" +
                           (c.robot ? " (or " + c.robot->name + ")" : std::string()));
}

}  // namespace

void addBuiltinCommands(CommandRegistry& registry) {
  using K = FieldKind;
  const Range positive100 = Range::leftOpen(0, 100);
  {
    CommandSchema s;
    s.name = "Find";
    s.agent = "VisionSystem";
    s.summary = "Measure an object or feature by stereo vision and update the Environment DB";
    s.fields = {
        FieldSpec::choice("kind", {"Hole", "Bolt", "Object", "Point", "Edge"},
                          "What to find: a hole/point/edge feature, an object, the held bolt"),
        FieldSpec::of("target", K::Name, "Its name in the Environment DB (Bolt: the Robot DB)"),
        FieldSpec::choice("mode", {"Manual", "Auto"},
                          "Manual: the operator clicks it in the images; Auto: detection"),
    };
    s.check = checkFind;
    registry.add(std::move(s));
  }
  {
    CommandSchema s;
    s.name = "MoveP";
    s.agent = "MotionPlanner";
    s.summary = "Move the arm's TCP to a pose under position control (Table II)";
    s.fields = {
        FieldSpec::of("arm", K::Arm, "Arm to move"),
        FieldSpec::of("frame", K::Frame, "Instruction frame the target is given in"),
        FieldSpec::number("velocity", "cm/s", 0.01, positive100, "Average TCP speed"),
        FieldSpec::number("angular_velocity", "deg/s", kDeg, Range::leftOpen(0, 180),
                          "Average angular speed"),
        FieldSpec::integer("sampling_time", "ms", 1e-3, Range::closed(1, 1000),
                           "Sampling time of the trajectory"),
        FieldSpec::choice("control", {"Position"}, "Control type"),
        FieldSpec::of("target", K::Pose,
                      "T_frame_tcp: 4x4 row major, translation in cm (TCP = the Robot DB's "
                      "tool.tcp_frame)"),
        FieldSpec::of("obstacle_avoidance", K::Boolean, "Generate an obstacle-avoiding path"),
    };
    s.check = checkMoveP;
    registry.add(std::move(s));
  }
  {
    CommandSchema s;
    s.name = "MoveVF";
    s.agent = "ArmController";
    s.summary = "Align the bolt tip to a hole axis under stereo visual feedback";
    s.fields = {
        FieldSpec::of("arm", K::Arm, "Arm that holds the bolt"),
        FieldSpec::feature("target", FeatureType::Hole, "Hole to align with"),
        FieldSpec::choice("gain", {"Constant", "Adaptive"}, "Gain law"),
        FieldSpec::number("lambda_0", "1/s", 1.0, Range::leftOpen(0, 10), "Gain at zero error"),
        FieldSpec::number("lambda_inf", "1/s", 1.0, Range::closed(0, 10),
                          "Adaptive: gain at very large error"),
        FieldSpec::number("lambda_slope_0", "1/s", 1.0, Range::closed(0, 1000),
                          "Adaptive: slope of the gain at zero error (per normalised image unit)"),
        FieldSpec::number("filter", "ms", 1e-3, Range::closed(0, 1000),
                          "Feature low-pass time constant; 0: none"),
        FieldSpec::number("tolerance", "px", 1.0, Range::leftOpen(0, 20),
                          "Image error under which it is aligned"),
        FieldSpec::integer("hold_frames", "frames", 1.0, Range::closed(1, 1000),
                           "Consecutive frames under the tolerance to stop"),
        FieldSpec::number("approach", "cm", 0.01, Range::closed(0, 10),
                          "Bolt tip stops this far before the hole entry, on its axis"),
        FieldSpec::integer("timeout", "ms", 1e-3, Range::closed(100, 600000), "Give up after"),
        FieldSpec::number("max_velocity", "cm/s", 0.01, Range::leftOpen(0, 25), "TCP speed limit"),
        FieldSpec::number("max_angular_velocity", "deg/s", kDeg, Range::leftOpen(0, 90),
                          "TCP angular speed limit"),
    };
    s.check = checkMoveVF;
    registry.add(std::move(s));
  }
  {
    CommandSchema s;
    s.name = "MoveFC";
    s.agent = "ArmController";
    s.summary = "Insert the bolt into a hole under admittance force control";
    s.fields = {
        FieldSpec::of("arm", K::Arm, "Arm that holds the bolt"),
        FieldSpec::feature("target", FeatureType::Hole, "Hole to insert into"),
        FieldSpec::number("force", "N", 1.0, positive100, "Push along the hole axis"),
        FieldSpec::number("depth", "mm", 1e-3, Range::leftOpen(0, 200),
                          "Insertion depth of the tip past the hole entry"),
        FieldSpec::number("force_limit", "N", 1.0, Range::leftOpen(0, 500),
                          "Abort above this force magnitude"),
        FieldSpec::number("spiral_pitch", "mm", 1e-3, Range::closed(0, 5),
                          "Spiral search: radial growth per turn"),
        FieldSpec::number("spiral_radius", "mm", 1e-3, Range::closed(0, 10),
                          "Spiral search: largest radius; 0: no search"),
        FieldSpec::number("spiral_speed", "mm/s", 1e-3, Range::leftOpen(0, 20),
                          "Spiral search: tangential speed"),
        FieldSpec::integer("timeout", "ms", 1e-3, Range::closed(100, 600000), "Give up after"),
        FieldSpec::number("mass", "kg", 1.0, positive100, "Admittance virtual mass per axis"),
        FieldSpec::number("damping_ratio", "", 1.0, Range::leftOpen(0, 5),
                          "Admittance damping ratio"),
        FieldSpec::number("lateral_stiffness", "N/mm", 1e3, Range::closed(0, 100),
                          "Admittance spring across the hole axis"),
        FieldSpec::number("tilt_stiffness", "N*m/deg", 1.0 / kDeg, Range::closed(0, 10),
                          "Admittance spring in tilt about the tip"),
        FieldSpec::number("force_filter", "Hz", 1.0, Range::leftOpen(0, 1000),
                          "F/T low-pass cut-off"),
    };
    s.check = checkMoveFC;
    registry.add(std::move(s));
  }
  {
    CommandSchema s;
    s.name = "Gripper";
    s.agent = "ArmController";
    s.summary = "Open or close the gripper";
    s.fields = {FieldSpec::of("arm", K::Arm, "Arm whose gripper"),
                FieldSpec::choice("action", {"Open", "Close"}, "What to do")};
    registry.add(std::move(s));
  }
  {
    CommandSchema s;
    s.name = "Wait";
    s.agent = "TaskPlanner";
    s.summary = "Wait a while (an abort cuts it short)";
    s.fields = {FieldSpec::integer("duration", "ms", 1e-3, Range::closed(0, 3600000), "How long")};
    registry.add(std::move(s), [](const CommandLine& line, const CancelToken& cancel) {
      const auto d = std::chrono::duration<double>(line.number("duration"));
      if (!cancel.waitFor(std::chrono::duration_cast<std::chrono::nanoseconds>(d)))
        return CommandResult::aborted("wait aborted");
      CommandResult r = CommandResult::success();
      r.values.emplace_back("waited_ms", line.field("duration").text);
      return r;
    });
  }
  {
    CommandSchema s;
    s.name = "MoveVehicle";
    s.agent = "VehicleController";
    s.summary = "Move the platform joints (boom) to positions";
    s.fields = {
        FieldSpec::of("vehicle", K::Name, "Vehicle"),
        FieldSpec::of("joints", K::JointTargets, "Pairs <platform joint>/<position: deg or cm>")};
    s.check = checkMoveVehicle;
    registry.add(std::move(s));
  }
}

}  // namespace linework::tasks
