#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string_view>

#include <linework/models/pose.hpp>
#include <linework/tasks/key_values.hpp>

namespace linework::tasks {

namespace {

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// `text` split at every ',', each item trimmed: "1, 2," gives "1", "2", ""; "" gives one
// empty item.
std::vector<std::string> splitAtCommas(std::string_view text) {
  std::vector<std::string> items;
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    items.emplace_back(trimmed(text.substr(start, comma == text.npos ? text.npos : comma - start)));
    if (comma == text.npos) return items;
    start = comma + 1;
  }
}

std::string join(const std::vector<std::string>& items, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? sep : "") + items[i];
  return s;
}

std::vector<std::string> fieldNames(const std::vector<FieldSpec>& specs) {
  std::vector<std::string> names;
  for (const auto& f : specs) names.push_back(f.name);
  return names;
}

std::string unknownField(const std::string& command, const std::string& name,
                         const std::vector<FieldSpec>& specs) {
  return command + ": unknown field '" + name + "' (fields: " + join(fieldNames(specs), ", ") + ")";
}

// 17 significant digits: parses back to the same double. Locale-independent.
std::string exact(double v) {
  std::array<char, 32> buf{};
  const auto r =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, 17);
  return std::string(buf.data(), r.ptr);
}

// A whole number without exponent or decimals ("100", "-3").
std::string whole(double v) {
  std::array<char, 400> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v == 0 ? 0.0 : v,
                               std::chars_format::fixed, 0);
  return std::string(buf.data(), r.ptr);
}

// "a number", "a pose": for "field 'a' is a number, not a pose".
const char* kindName(FieldKind kind) {
  switch (kind) {
    case FieldKind::Name:
      return "a name";
    case FieldKind::Choice:
      return "a choice";
    case FieldKind::Number:
      return "a number";
    case FieldKind::Integer:
      return "a whole number";
    case FieldKind::Boolean:
      return "a boolean";
    case FieldKind::Arm:
      return "an arm";
    case FieldKind::Frame:
      return "a frame";
    case FieldKind::Feature:
      return "a feature";
    case FieldKind::Pose:
      return "a pose";
    case FieldKind::JointTargets:
      return "joint targets";
    case FieldKind::Vector:
      return "a vector";
  }
  return "?";
}

// `si` in the sheet unit of `spec` (SI / to_si); throws when it is not finite there.
// `what` names the value ("Cmd: field 'a'").
double toSheet(const FieldSpec& spec, double si, const std::string& what) {
  if (!std::isfinite(si)) throw std::invalid_argument(what + ": " + exact(si) + " is not finite");
  const double v = si / spec.to_si;
  if (!std::isfinite(v))
    throw std::invalid_argument(what + ": " + exact(si) + " is not finite in " +
                                (spec.unit.empty() ? "the sheet's unit" : spec.unit));
  return v;
}

}  // namespace

std::optional<CommandLine> typeKeyValues(const std::vector<std::string>& fields,
                                         const CommandSchema& schema, const SheetContext& context,
                                         const models::SourceLocation& where, Diagnostics& out) {
  const std::size_t before = out.errorCount();
  const auto at = [&](std::size_t index) {
    return models::SourceLocation{where.file, where.line, static_cast<int>(index) + 1};
  };
  for (const FieldSpec& spec : schema.fields)
    if (spec.kind == FieldKind::JointTargets)
      out.error(where, schema.name + ": field '" + spec.name +
                           "' is joint targets, which have no key=value form");

  // given[j]: the index in `fields` of schema field j; raw_values[j]: its raw fields (a
  // Pose's 16 numbers, else the one value), trimmed.
  std::vector<std::optional<std::size_t>> given(schema.fields.size());
  std::vector<std::vector<std::string>> raw_values(schema.fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::size_t eq = fields[i].find('=');
    if (eq == std::string::npos) {
      out.error(at(i), "expected name=value, got '" + fields[i] + "'");
      continue;
    }
    const std::string name(trimmed(std::string_view(fields[i]).substr(0, eq)));
    const std::string_view value = trimmed(std::string_view(fields[i]).substr(eq + 1));
    const auto spec = std::find_if(schema.fields.begin(), schema.fields.end(),
                                   [&](const FieldSpec& f) { return f.name == name; });
    if (spec == schema.fields.end()) {
      out.error(at(i), unknownField(schema.name, name, schema.fields));
      continue;
    }
    const auto j = static_cast<std::size_t>(spec - schema.fields.begin());
    if (given[j]) {
      out.error(at(i), schema.name + ": field '" + name + "' given twice");
      continue;
    }
    given[j] = i;
    if (spec->kind != FieldKind::Pose) {
      raw_values[j] = {std::string(value)};
      continue;
    }
    raw_values[j] = splitAtCommas(value);
    if (raw_values[j].size() != 16)
      out.error(at(i), "field '" + name + "': a pose needs 16 comma-separated numbers, found " +
                           std::to_string(raw_values[j].size()));
  }
  for (std::size_t j = 0; j < schema.fields.size(); ++j) {
    const FieldSpec& spec = schema.fields[j];
    if (!given[j] && !spec.optional && spec.kind != FieldKind::JointTargets)
      out.error(where, schema.name + ": missing field '" + spec.name +
                           "' (usage: " + schema.usage() + ")");
  }
  if (out.errorCount() != before) return std::nullopt;

  // The positional line of the fields given, in schema order; each raw field's column is
  // the index of its key=value field, so typeLine() locates its errors there.
  RawLine raw;
  raw.where = where;
  raw.text = schema.name + (fields.empty() ? "" : "/" + join(fields, "/"));
  raw.fields.push_back({schema.name, where.column});
  CommandSchema present = schema;
  present.fields.clear();
  for (std::size_t j = 0; j < schema.fields.size(); ++j) {
    if (!given[j]) continue;
    present.fields.push_back(schema.fields[j]);
    for (const auto& text : raw_values[j]) raw.fields.push_back({text, at(*given[j]).column});
  }
  return typeLine(raw, present, context, out, FieldNaming::KeyValue);
}

KeyValueWriter::KeyValueWriter(const CommandSchema& schema)
    : command_(schema.name), specs_(schema.fields) {}

const FieldSpec& KeyValueWriter::spec(const std::string& name,
                                      std::initializer_list<FieldKind> kinds,
                                      const char* method) const {
  const auto it = std::find_if(specs_.begin(), specs_.end(),
                               [&](const FieldSpec& f) { return f.name == name; });
  if (it == specs_.end()) throw std::invalid_argument(unknownField(command_, name, specs_));
  if (std::find(kinds.begin(), kinds.end(), it->kind) == kinds.end())
    throw std::invalid_argument(command_ + ": field '" + name + "' is " + kindName(it->kind) +
                                ", not " + method);
  if (std::find(written_.begin(), written_.end(), name) != written_.end())
    throw std::invalid_argument(command_ + ": field '" + name + "' given twice");
  return *it;
}

KeyValueWriter& KeyValueWriter::add(const FieldSpec& spec, const std::string& value) {
  fields_.push_back(spec.name + "=" + value);
  written_.push_back(spec.name);
  return *this;
}

KeyValueWriter& KeyValueWriter::number(const std::string& name, double si) {
  const FieldSpec& f = spec(name, {FieldKind::Number, FieldKind::Integer}, "a number");
  const std::string what = command_ + ": field '" + name + "'";
  const double v = toSheet(f, si, what);
  if (f.kind == FieldKind::Number) return add(f, exact(v));
  const double rounded = std::nearbyint(v);
  if (std::abs(v - rounded) > 1e-9 * std::max(1.0, std::abs(v)))
    throw std::invalid_argument(what + ": " + exact(v) + (f.unit.empty() ? "" : " " + f.unit) +
                                " is not a whole number");
  return add(f, whole(rounded));
}

KeyValueWriter& KeyValueWriter::word(const std::string& name, const std::string& word) {
  using K = FieldKind;
  return add(spec(name, {K::Name, K::Choice, K::Arm, K::Frame, K::Feature}, "a word"), word);
}

KeyValueWriter& KeyValueWriter::flag(const std::string& name, bool value) {
  return add(spec(name, {FieldKind::Boolean}, "a boolean"), value ? "TRUE" : "FALSE");
}

KeyValueWriter& KeyValueWriter::pose(const std::string& name, const Eigen::Isometry3d& T_si) {
  const FieldSpec& f = spec(name, {FieldKind::Pose}, "a pose");
  const std::array<double, 16> m = models::toPaper16(T_si);
  std::vector<std::string> numbers;
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (!std::isfinite(m[i]))
      throw std::invalid_argument(command_ + ": field '" + name + "' value " +
                                  std::to_string(i + 1) + " of 16: " + exact(m[i]) +
                                  " is not finite");
    numbers.push_back(exact(m[i]));
  }
  return add(f, join(numbers, ","));
}

KeyValueWriter& KeyValueWriter::vector(const std::string& name,
                                       const std::vector<double>& si_values) {
  const FieldSpec& f = spec(name, {FieldKind::Vector}, "a vector");
  const std::string what = command_ + ": field '" + name + "'";
  if (si_values.size() != static_cast<std::size_t>(f.size))
    throw std::invalid_argument(what + ": expected " + std::to_string(f.size) + " numbers, got " +
                                std::to_string(si_values.size()));
  std::vector<std::string> numbers;
  for (std::size_t i = 0; i < si_values.size(); ++i)
    numbers.push_back(exact(
        toSheet(f, si_values[i],
                what + " number " + std::to_string(i + 1) + " of " + std::to_string(f.size))));
  return add(f, join(numbers, ","));
}

}  // namespace linework::tasks
