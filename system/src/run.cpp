// The main job: runTask, checkSheet, reportJson (run.hpp).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include <linework/agents/agent.hpp>
#include <linework/models/log.hpp>
#include <linework/models/number_text.hpp>
#include <linework/system/run.hpp>

#include "pictures.hpp"
#include "run_report_page.hpp"
#include "util.hpp"

namespace linework::system {

namespace fs = std::filesystem;

namespace {

std::string taskName(const std::string& sheet) {
  const std::string file = fs::path(sheet).filename().string();
  const std::string prefix(tasks::TaskDb::kPrefix), suffix(tasks::TaskDb::kSuffix);
  if (file.size() <= prefix.size() + suffix.size() || file.rfind(prefix, 0) != 0 ||
      file.substr(file.size() - suffix.size()) != suffix)
    return "";
  return file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
}

std::vector<std::string> hostedAgents() {
  std::vector<std::string> names;
  for (const auto& n : agentNames())
    if (n != "Man-machineInterface") names.push_back(n);
  return names;
}

nlohmann::json valueJson(const std::string& v) {
  if (const double d = models::numberOrNaN(v); std::isfinite(d)) return d;
  if (v == "true") return true;
  if (v == "false") return false;
  if (v == "nan") return nullptr;
  return v;
}

nlohmann::json commandsJson(const tasks::TaskReport& r) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& c : r.records) {
    nlohmann::json j;
    j["index"] = c.index + 1;
    j["command"] = c.command;
    j["agent"] = c.agent;
    j["where"] = c.where.str();
    j["line"] = c.where.line;
    j["status"] = tasks::toString(c.status);
    j["duration_s"] = c.duration_s;
    j["message"] = c.message;
    nlohmann::json res = nlohmann::json::object();
    for (const auto& [k, v] : c.values) res[k] = valueJson(v);
    j["results"] = res;
    a.push_back(j);
  }
  return a;
}

nlohmann::json stats(std::vector<double> v) {
  nlohmann::json j;
  j["n"] = v.size();
  if (v.empty()) return j;
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  const auto q = [&](double p) {
    const double pos = p * (v.size() - 1);
    const std::size_t lo = std::size_t(std::floor(pos));
    const std::size_t hi = std::min(v.size() - 1, lo + 1);
    return v[lo] + (pos - lo) * (v[hi] - v[lo]);
  };
  j["mean"] = sum / v.size();
  j["median"] = q(0.5);
  j["p95"] = q(0.95);
  j["max"] = v.back();
  j["min"] = v.front();
  return j;
}

// The figures of one run, "Command.key" -> value (numbers only, last command of a name).
std::map<std::string, double> figures(const tasks::TaskReport& r) {
  std::map<std::string, double> f;
  for (const auto& c : r.records) {
    if (c.status != tasks::CommandStatus::Succeeded && c.status != tasks::CommandStatus::Failed)
      continue;
    f[c.command + ".duration_s"] = c.duration_s;
    for (const auto& [k, v] : c.values)
      if (const double d = models::numberOrNaN(v); std::isfinite(d)) f[c.command + "." + k] = d;
  }
  return f;
}

}  // namespace

void checkRecordDir(const std::string& dir, int trials) {
  if (dir.empty()) return;
  const std::string where = "--record " + dir + ": ";
  if (trials > 0) {
    throw std::invalid_argument(
        "--record cannot be combined with --trials (a recording is one run: record a trial "
        "with --seed)");
  }
  const fs::path p(dir);
  std::error_code ec;
  if (fs::exists(p, ec) && !fs::is_directory(p, ec))
    throw std::invalid_argument(where + "is a file, not a folder");
  if (fs::exists(p / "dataset.yaml", ec)) {
    throw std::invalid_argument(where + "already holds a dataset (" +
                                (p / "dataset.yaml").string() + "); record into a new folder");
  }
  if (fs::exists(p / "frames.csv", ec)) {
    throw std::invalid_argument(where + "holds an unfinished recording (" +
                                (p / "frames.csv").string() +
                                " without dataset.yaml); record into a new folder");
  }
  fs::create_directories(p, ec);
  if (ec) throw std::invalid_argument(where + "cannot create the folder: " + ec.message());
  const fs::path probe = p / ".linework-write-test";
  {
    std::ofstream out(probe);
    out << "x";
    out.flush();
    if (!out) throw std::invalid_argument(where + "cannot write into the folder");
  }
  fs::remove(probe, ec);
}

tasks::CommandTable checkSheet(const SystemConfig& config, const std::string& sheet) {
  const tasks::CommandRegistry registry = makeRegistry(config.plugins);
  const tasks::SheetContext context = checkedContext(config.robot_file, config.scene_file);
  tasks::CommandTable table = tasks::readCommandTable(sheet, registry, context);
  if (taskName(sheet).empty()) {
    tasks::Diagnostic d;
    d.where = {sheet, 0, 0};
    d.message = "a task sheet is named TaskOrder_<Task>.txt (the Task knowledge DB's naming)";
    table.diagnostics.insert(table.diagnostics.begin(), d);
  }
  return table;
}

RunOutcome runTask(const RunOptions& options, std::ostream* progress) {
  if (options.config.out_dir.empty())
    throw std::invalid_argument("--out: an output folder is needed");
  if (options.trials < 0) throw std::invalid_argument("--trials must be >= 0");
  const tasks::CommandTable table = checkSheet(options.config, options.sheet);
  if (!table.ok()) {
    for (const auto& d : table.diagnostics)
      if (d.severity == tasks::Severity::Error) throw models::ParseError(d.where, d.message);
  }
  if (!options.hardware) throw std::invalid_argument("no hardware to run on");
  checkRecordDir(options.record_dir, options.trials);
  const std::string task = taskName(options.sheet);
  std::string first_find;
  for (const auto& c : table.commands)
    if (c.command == "Find" && first_find.empty()) first_find = c.word("target");
  const std::string dir = options.config.out_dir;
  fs::create_directories(dir);
  for (const char* stale : {"movevf.dat", "movefc.dat", "plot_movevf.png", "plot_movefc.png",
                            "fig9_strip.png", "fig9a_find.png", "find_left.png"})
    fs::remove(fs::path(dir) / stale);

  RunOutcome outcome;
  const int n = std::max(1, options.trials);
  int successes = 0;
  for (int i = 0; i < n; ++i) {
    SystemConfig cfg = options.config;
    cfg.seed = options.config.seed + std::uint64_t(i);
    cfg.task_db = fs::path(options.sheet).parent_path().string();
    if (cfg.task_db.empty()) cfg.task_db = ".";
    cfg.endpoints = agents::BusEndpoints{};  // one process: inproc
    cfg.out_dir = i == 0 ? dir : "";
    if (!options.record_dir.empty()) {
      cfg.record.dir = options.record_dir;
      cfg.record.object = first_find;
      cfg.record.description = "linework run " + options.sheet + " (seed " +
                               std::to_string(cfg.seed) + ", perturbation " +
                               (cfg.perturbation_file.empty() ? "none" : cfg.perturbation_file) +
                               ")";
    }
    TrialOutcome t;
    t.seed = cfg.seed;
    {
      AgentHost host(cfg, hostedAgents(), true, nullptr, options.hardware);
      agents::AgentLink::Options lo;
      lo.heartbeat_period_s = cfg.heartbeat_period_s;
      agents::Agent mmi(host.context(), "Man-machineInterface", host.endpoints(), lo);
      agents::HeartbeatMonitor monitor(host.context(), host.endpoints(), cfg.heartbeat_period_s,
                                       cfg.heartbeat_misses);
      t.report = sendTaskInstruction(
          mmi.link(), task, std::chrono::duration<double>(options.task_timeout_s), &monitor);
      // The hardware's own observer (the simulation's truth), outside the controller.
      t.truth_failure = host.hardware()->observe(table, t.report);
      const RunTruth truth = host.truth();
      t.perturbation_file = options.trials == 0
                                ? dir + "/perturbation.yaml"
                                : dir + "/perturbations/trial_" + std::to_string(i) + ".yaml";
      if (!truth.perturbation_yaml.empty()) {
        fs::create_directories(fs::path(t.perturbation_file).parent_path());
        std::ofstream(t.perturbation_file) << truth.perturbation_yaml;
      } else {
        t.perturbation_file.clear();
      }
      host.stop();
      if (i == 0) outcome.recording = host.recording();
    }
    const bool ok = t.succeeded();
    successes += ok;
    if (progress) {
      *progress << (options.trials
                        ? "trial " + std::to_string(i) + " seed " + std::to_string(t.seed) + ": "
                        : "")
                << (ok ? "succeeded"
                       : "FAILED: " + (t.truth_failure.empty() ? t.report.message
                                                               : "truth: " + t.truth_failure))
                << " (" << detail::fixed(t.report.duration_s, 1) << " s)\n";
      if (options.trials == 0) *progress << t.report.summary();
      progress->flush();
    }
    outcome.trials.push_back(std::move(t));
  }
  outcome.success_rate = double(successes) / n;
  outcome.success = successes == n;

  // Pictures of the first trial: Fig. 9 a-d.
  if (options.config.pictures) {
    const tasks::TaskReport& r = outcome.trials.front().report;
    std::map<std::string, std::string> view;
    for (const auto& c : r.records) {
      if (c.status != tasks::CommandStatus::Succeeded) continue;
      char name[64];
      std::snprintf(name, sizeof name, "%s/view_%02zu_%s.png", dir.c_str(), c.index + 1,
                    c.command.c_str());
      view[c.command] = name;
    }
    const std::vector<std::string> panels = {dir + "/fig9a_find.png", view["MoveP"], view["MoveVF"],
                                             view["MoveFC"]};
    const std::vector<std::string> captions = {
        "(a) Find: hole found (left image, 6x)", "(b) after MoveP: before the hole",
        "(c) after MoveVF: aligned on the axis", "(d) after MoveFC: bolt inserted"};
    if (writeStrip(dir + "/fig9_strip.png", panels, captions))
      outcome.strip_file = dir + "/fig9_strip.png";
    outcome.plots = writeServoPlots(dir);
  }
  outcome.report_file = dir + "/report.json";
  std::ofstream(outcome.report_file) << reportJson(options, outcome);
  outcome.page_file = writeRunPage(options, outcome);
  return outcome;
}

std::string reportJson(const RunOptions& options, const RunOutcome& outcome) {
  nlohmann::json j;
  const tasks::TaskReport& first = outcome.trials.front().report;
  j["task"] = first.task;
  j["sheet"] = options.sheet;
  j["robot"] = options.config.robot_file;
  j["scene"] = options.config.scene_file;
  j["perturbation_spec"] = options.config.perturbation_file;
  j["seed"] = options.config.seed;
  j["success"] = outcome.success;
  j["status"] = tasks::toString(first.status);
  j["message"] = first.message;
  if (!outcome.trials.front().truth_failure.empty())
    j["truth_failure"] = outcome.trials.front().truth_failure;
  j["duration_s"] = first.duration_s;
  j["perturbation"] = outcome.trials.front().perturbation_file;
  j["commands"] = commandsJson(first);
  if (options.trials > 0) {
    nlohmann::json t;
    t["n"] = outcome.trials.size();
    t["success_rate"] = outcome.success_rate;
    std::map<std::string, std::vector<double>> all;
    nlohmann::json runs = nlohmann::json::array();
    for (const auto& tr : outcome.trials) {
      nlohmann::json r;
      r["seed"] = tr.seed;
      r["success"] = tr.succeeded();
      r["message"] = tr.report.message;
      if (!tr.truth_failure.empty()) r["truth_failure"] = tr.truth_failure;
      r["perturbation"] = tr.perturbation_file;
      const auto f = figures(tr.report);
      r["figures"] = f;
      for (const auto& [k, v] : f) all[k].push_back(v);
      runs.push_back(r);
    }
    nlohmann::json dist = nlohmann::json::object();
    for (const auto& [k, v] : all) dist[k] = stats(v);
    t["distributions"] = dist;
    t["runs"] = runs;
    j["success_rate"] = outcome.success_rate;
    j["trials"] = t;
  }
  nlohmann::json pics = nlohmann::json::array();
  if (!outcome.strip_file.empty()) pics.push_back(outcome.strip_file);
  if (!outcome.recording.dir.empty()) {
    const RecordingInfo& rec = outcome.recording;
    j["record"] = {{"dir", rec.dir},
                   {"frames", rec.frames},
                   {"rejected", rec.rejected},
                   {"movevf_samples", rec.movevf_samples},
                   {"ok", rec.ok},
                   {"error", rec.error}};
  }
  j["strip"] = outcome.strip_file;
  j["plots"] = outcome.plots;
  return j.dump(2) + "\n";
}

}  // namespace linework::system
