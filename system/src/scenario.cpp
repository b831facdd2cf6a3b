// The one InsertBolt scenario's helpers (scenario.hpp).
#include <cmath>
#include <fstream>
#include <sstream>

#include <linework/models/number_text.hpp>
#include <linework/system/scenario.hpp>
#include <linework/tasks/sheet.hpp>

namespace linework::system {

std::string sheetUpTo(const std::string& sheet_path, const std::string& command,
                      const std::vector<std::pair<std::string, std::string>>& fields,
                      const tasks::CommandRegistry& registry) {
  std::ifstream in(sheet_path, std::ios::binary);
  if (!in) throw std::invalid_argument(sheet_path + ": cannot read the sheet");
  std::stringstream text;
  text << in.rdbuf();
  const tasks::LexedSheet lexed = tasks::lexSheet(text.str(), sheet_path);
  if (!lexed.diagnostics.empty()) throw std::invalid_argument(lexed.diagnostics.front().str());
  const tasks::CommandSchema* schema = registry.find(command);
  if (!schema) throw std::invalid_argument("no command '" + command + "' in the registry");
  for (const tasks::RawLine& line : lexed.lines) {
    if (line.fields.empty() || line.fields[0].text != command) continue;
    std::vector<std::string> raw;
    for (const auto& f : line.fields) raw.push_back(f.text);
    for (const auto& [name, value] : fields) {
      std::size_t at = 1;
      bool found = false;
      for (const tasks::FieldSpec& spec : schema->fields) {
        if (spec.name == name) {
          found = true;
          break;
        }
        at += std::size_t(spec.width());
      }
      if (!found || at >= raw.size())
        throw std::invalid_argument(line.where.str() + ": " + command + " has no field '" + name +
                                    "' (usage: " + schema->usage() + ")");
      raw[at] = value;
    }
    // Every line before this one as written, then this one rebuilt.
    std::string out;
    std::istringstream lines(text.str());
    std::string l;
    for (int n = 1; n < line.where.line && std::getline(lines, l); ++n) out += l + "\n";
    for (std::size_t i = 0; i < raw.size(); ++i) out += (i ? "/" : "") + raw[i];
    return out + "\n";
  }
  throw std::invalid_argument(sheet_path + ": no " + command + " line");
}

const tasks::CommandRecord* findRecord(const tasks::TaskReport& report,
                                       const std::string& command) {
  for (const auto& r : report.records)
    if (r.command == command) return &r;
  return nullptr;
}

double resultNumber(const tasks::CommandRecord& record, const std::string& key) {
  for (const auto& [k, v] : record.values)
    if (k == key) return models::numberOrNaN(v);
  return std::nan("");
}

}  // namespace linework::system
