#include "run_report_page.hpp"

#include <filesystem>

#include <linework/report/html_page.hpp>

#include "util.hpp"

namespace linework::system {

namespace {

namespace fs = std::filesystem;

std::string outcomeText(const TrialOutcome& t) {
  if (t.succeeded()) return "succeeded";
  return "FAILED: " + (t.truth_failure.empty() ? t.report.message : "truth: " + t.truth_failure);
}

// The command's key results, "key = value", one a line; a vector's numbers ("x,y,z")
// with a space after each comma, so that the cell can wrap them (report.json keeps them
// as they are).
std::string figuresText(const tasks::CommandRecord& c) {
  std::string text;
  for (const auto& [k, v] : c.values) {
    std::string shown;
    for (char ch : v) shown += ch == ',' ? std::string(", ") : std::string(1, ch);
    text += (text.empty() ? "" : "\n") + k + " = " + shown;
  }
  return text;
}

void addWarnings(report::HtmlPage& page, const RunOutcome& outcome) {
  const TrialOutcome& first = outcome.trials.front();
  if (!first.truth_failure.empty())
    page.warning("the task reported " + std::string(tasks::toString(first.report.status)) +
                 " but the truth disagrees: " + first.truth_failure);
  if (first.report.status != tasks::TaskStatus::Succeeded)
    page.warning(first.report.message.empty() ? "the task did not succeed" : first.report.message);
  std::size_t failed = 0;
  for (const auto& t : outcome.trials) failed += !t.succeeded();
  if (outcome.trials.size() > 1 && failed > 0)
    page.warning(std::to_string(failed) + " of " + std::to_string(outcome.trials.size()) +
                 " trials failed");
  const RecordingInfo& rec = outcome.recording;
  if (!rec.dir.empty() && !rec.ok) page.warning("the recording failed: " + rec.error);
  if (!rec.dir.empty() && rec.rejected > 0)
    page.warning("the recording refused " + std::to_string(rec.rejected) + " frames");
}

void addCommands(report::HtmlPage& page, const tasks::TaskReport& r) {
  page.heading("Commands");
  report::HtmlPage::Rows rows;
  for (const auto& c : r.records) {
    rows.push_back({std::to_string(c.index + 1), c.command, c.agent, c.where.str(),
                    tasks::toString(c.status), detail::fixed(c.duration_s, 3), c.message,
                    figuresText(c)});
  }
  page.table({"#", "command", "agent", "line", "status", "time s", "message", "key results"}, rows);
}

void addTrials(report::HtmlPage& page, const RunOutcome& outcome) {
  page.heading("Trials");
  report::HtmlPage::Rows rows;
  for (std::size_t i = 0; i < outcome.trials.size(); ++i) {
    const TrialOutcome& t = outcome.trials[i];
    rows.push_back({std::to_string(i), std::to_string(t.seed), outcomeText(t),
                    detail::fixed(t.report.duration_s, 1), t.perturbation_file});
  }
  page.table({"trial", "seed", "outcome", "time s", "perturbation"}, rows);
}

void addPictures(report::HtmlPage& page, const std::string& dir, const RunOutcome& outcome) {
  const std::string find_left = dir + "/find_left.png";
  const bool have_find_left = !outcome.strip_file.empty() && fs::exists(find_left);
  if (outcome.strip_file.empty() && outcome.plots.empty()) return;
  page.heading("Pictures and plots");
  if (!outcome.strip_file.empty())
    page.image(outcome.strip_file, "The run's views, first trial (fig9_strip.png)");
  if (have_find_left)
    page.image(find_left, "Find: the left image with the found hole (find_left.png)");
  for (const std::string& p : outcome.plots)
    page.image(p, "Servo plot (" + fs::path(p).filename().string() + ")");
}

}  // namespace

std::string writeRunPage(const RunOptions& options, const RunOutcome& outcome) {
  const std::string dir = options.config.out_dir;
  const TrialOutcome& first = outcome.trials.front();
  report::HtmlPage page("linework run: " + first.report.task);
  std::vector<std::pair<std::string, std::string>> kv = {
      {"outcome", outcome.trials.size() > 1
                      ? detail::fixed(outcome.success_rate * 100.0, 1) + "% of " +
                            std::to_string(outcome.trials.size()) + " trials succeeded"
                      : outcomeText(first)},
      {"task", first.report.task},
      {"sheet", options.sheet},
      {"duration", detail::fixed(first.report.duration_s, 3) + " s"},
      {"hardware", options.config.hardware},
      {"perturbation",
       options.config.perturbation_file.empty() ? "none" : options.config.perturbation_file},
      {"seed", std::to_string(options.config.seed)},
      {"drawn truth", first.perturbation_file.empty() ? "-" : first.perturbation_file},
      {"robot", options.config.robot_file.empty() ? "(default)" : options.config.robot_file},
      {"scene", options.config.scene_file.empty() ? "(default)" : options.config.scene_file}};
  page.keyValues(kv);
  addWarnings(page, outcome);
  addCommands(page, first.report);
  if (options.trials > 0) addTrials(page, outcome);
  if (!outcome.recording.dir.empty()) {
    const RecordingInfo& rec = outcome.recording;
    page.heading("Recording");
    page.keyValues({{"folder", rec.dir},
                    {"frames", std::to_string(rec.frames)},
                    {"refused frames", std::to_string(rec.rejected)},
                    {"MoveVF samples", std::to_string(rec.movevf_samples)},
                    {"evaluate", "linework eval " + rec.dir + " --estimates " + rec.dir +
                                     "/estimates --out " + rec.dir + "/eval"}});
  }
  addPictures(page, dir, outcome);
  const std::string path = dir + "/report.html";
  page.write(path);
  return path;
}

}  // namespace linework::system
