#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <linework/tasks/registry.hpp>
#include <linework/tasks/sheet.hpp>

namespace linework::tasks {

namespace {

bool isBlank(char c) { return c == ' ' || c == '\t'; }

// Edit distance, for "did you mean" on unknown command names.
std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string joinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

std::string Diagnostic::str() const {
  return where.str() + (severity == Severity::Warning ? ": warning: " : ": ") + message;
}

void Diagnostics::error(const models::SourceLocation& where, std::string message) {
  items_.push_back({Severity::Error, where, std::move(message)});
}
void Diagnostics::warning(const models::SourceLocation& where, std::string message) {
  items_.push_back({Severity::Warning, where, std::move(message)});
}
std::size_t Diagnostics::errorCount() const {
  return static_cast<std::size_t>(
      std::count_if(items_.begin(), items_.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::Error; }));
}
std::size_t Diagnostics::warningCount() const { return items_.size() - errorCount(); }

LexedSheet lexSheet(std::string_view text, const std::string& file) {
  LexedSheet sheet;
  sheet.file = file;
  Diagnostics diags;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (const auto hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    // Control characters (tabs are blanks).
    bool bad = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const auto c = static_cast<unsigned char>(line[i]);
      if ((c < 0x20 && c != '\t') || c == 0x7F) {
        diags.error({file, line_no, static_cast<int>(i) + 1},
                    "control character 0x" + std::string(1, "0123456789ABCDEF"[c >> 4]) +
                        std::string(1, "0123456789ABCDEF"[c & 15]) + " in a command line");
        bad = true;
        break;
      }
    }
    if (bad) continue;
    std::size_t first = 0;
    while (first < line.size() && isBlank(line[first])) ++first;
    std::size_t last = line.size();
    while (last > first && isBlank(line[last - 1])) --last;
    if (first == last) continue;  // blank or comment only

    RawLine raw;
    raw.text = std::string(line.substr(first, last - first));
    std::size_t start = 0;
    int index = 0;
    while (true) {
      const std::size_t slash = line.find('/', start);
      const std::size_t stop = slash == std::string_view::npos ? line.size() : slash;
      std::size_t a = start, b = stop;
      while (a < b && isBlank(line[a])) ++a;
      while (b > a && isBlank(line[b - 1])) --b;
      ++index;
      if (a == b) {
        diags.error({file, line_no, static_cast<int>(a) + 1},
                    index == 1 ? std::string("empty command name before '/'")
                               : "empty field " + std::to_string(index) +
                                     (slash == std::string_view::npos ? " (a '/' ends the line)"
                                                                      : " (two '/' in a row)"));
        bad = true;
        break;
      }
      raw.fields.push_back({std::string(line.substr(a, b - a)), static_cast<int>(a) + 1});
      if (slash == std::string_view::npos) break;
      start = slash + 1;
    }
    if (bad) continue;
    raw.where = {file, line_no, raw.fields.front().column};
    sheet.lines.push_back(std::move(raw));
  }
  sheet.diagnostics = diags.all();
  return sheet;
}

const FieldValue& CommandLine::field(std::string_view name) const {
  for (const auto& f : fields)
    if (f.name == name) return f;
  throw std::out_of_range(command + " has no field '" + std::string(name) + "'");
}

bool CommandLine::has(std::string_view name) const {
  return std::any_of(fields.begin(), fields.end(),
                     [&](const FieldValue& f) { return f.name == name; });
}

bool CommandTable::ok() const { return errorCount() == 0; }
std::size_t CommandTable::errorCount() const {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::Error; }));
}
std::size_t CommandTable::warningCount() const { return diagnostics.size() - errorCount(); }
std::string CommandTable::diagnosticsText() const {
  std::string s;
  for (const auto& d : diagnostics) s += d.str() + "\n";
  return s;
}

CommandTable buildCommandTable(std::string_view text, const std::string& file,
                               const CommandRegistry& registry, const SheetContext& context) {
  CommandTable table;
  table.source_file = file;
  LexedSheet lexed = lexSheet(text, file);
  Diagnostics diags;
  for (const auto& d : lexed.diagnostics) {
    if (d.severity == Severity::Error)
      diags.error(d.where, d.message);
    else
      diags.warning(d.where, d.message);
  }
  bool reach_warned = false;
  for (const RawLine& raw : lexed.lines) {
    const std::string& name = raw.fields.front().text;
    const CommandSchema* schema = registry.find(name);
    if (!schema) {
      std::string msg = "unknown command '" + name + "'";
      std::string best;
      std::size_t best_d = 3;
      for (const auto& known : registry.names()) {
        const std::size_t d = editDistance(name, known);
        if (d < best_d) best_d = d, best = known;
      }
      if (!best.empty()) msg += "; did you mean '" + best + "'?";
      msg += " (known: " + joinNames(registry.names()) + ")";
      diags.error(raw.where, msg);
      continue;
    }
    if (auto line = typeLine(raw, *schema, context, diags)) {
      if (name == "MoveP" && !context.reachable && !reach_warned) {
        diags.warning(raw.where,
                      "MoveP target reachability not checked: no inverse kinematics in this "
                      "context");
        reach_warned = true;
      }
      table.commands.push_back(std::move(*line));
    }
  }
  table.diagnostics = diags.all();
  std::stable_sort(table.diagnostics.begin(), table.diagnostics.end(),
                   [](const Diagnostic& a, const Diagnostic& b) {
                     return a.where.line != b.where.line ? a.where.line < b.where.line
                                                         : a.where.column < b.where.column;
                   });
  // The task name from a TaskOrder_<Task>.txt file name.
  const std::string stem = std::filesystem::path(file).filename().string();
  if (stem.rfind(TaskDb::kPrefix, 0) == 0 &&
      stem.size() > TaskDb::kPrefix.size() + TaskDb::kSuffix.size() &&
      stem.compare(stem.size() - TaskDb::kSuffix.size(), TaskDb::kSuffix.size(), TaskDb::kSuffix) ==
          0) {
    table.task = stem.substr(TaskDb::kPrefix.size(),
                             stem.size() - TaskDb::kPrefix.size() - TaskDb::kSuffix.size());
  }
  return table;
}

CommandTable readCommandTable(const std::string& path, const CommandRegistry& registry,
                              const SheetContext& context) {
  std::error_code ec;
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path, ec)) {
    CommandTable table;
    table.source_file = path;
    Diagnostic d;
    d.where.file = path;
    d.message = "cannot read the task sheet";
    table.diagnostics.push_back(std::move(d));
    return table;
  }
  std::ostringstream s;
  s << in.rdbuf();
  return buildCommandTable(s.str(), path, registry, context);
}

CommandTable loadCommandTable(const std::string& path, const CommandRegistry& registry,
                              const SheetContext& context) {
  CommandTable table = readCommandTable(path, registry, context);
  for (const auto& d : table.diagnostics)
    if (d.severity == Severity::Error) throw models::ParseError(d.where, d.message);
  return table;
}

TaskDb::TaskDb(std::string folder) : folder_(std::move(folder)) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder_, ec))
    throw std::invalid_argument("task knowledge DB '" + folder_ + "' is not a folder");
}

std::vector<TaskEntry> TaskDb::list() const {
  std::vector<TaskEntry> tasks;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder_, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string name = entry.path().filename().string();
    if (name.size() <= kPrefix.size() + kSuffix.size() || name.rfind(kPrefix, 0) != 0 ||
        name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0)
      continue;
    tasks.push_back({name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size()),
                     entry.path().string()});
  }
  std::sort(tasks.begin(), tasks.end(),
            [](const TaskEntry& a, const TaskEntry& b) { return a.name < b.name; });
  return tasks;
}

std::string TaskDb::sheetPath(const std::string& task) const {
  for (const auto& t : list())
    if (t.name == task) return t.path;
  std::vector<std::string> names;
  for (const auto& t : list()) names.push_back(t.name);
  throw std::invalid_argument("no task '" + task + "' in " + folder_ + " (no " +
                              std::string(kPrefix) + task + std::string(kSuffix) + "); tasks: " +
                              (names.empty() ? std::string("none") : joinNames(names)));
}

}  // namespace linework::tasks
