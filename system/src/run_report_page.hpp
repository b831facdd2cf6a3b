// report.html of `linework run` (report/html_page.hpp), beside report.json.
#pragma once

#include <string>

#include <linework/system/run.hpp>

namespace linework::system {

/// DIR/report.html (DIR = options.config.out_dir), written atomically: the task and its
/// outcome, the run's settings, a table with one row per command of the first trial
/// (line, agent, status, time, message, its key results), with trials a row per trial,
/// the recording, the warnings (the truth's disagreement, the failure, failed trials,
/// refused recording frames or a failed recording) and the pictures and plots of
/// `outcome` (strip_file, DIR/find_left.png when it exists, plots) embedded. Returns the
/// path; throws what report::HtmlPage::write and ::image throw.
std::string writeRunPage(const RunOptions& options, const RunOutcome& outcome);

}  // namespace linework::system
