// report.html of `linework eval` (report/html_page.hpp): the figures of report.json for
// people, with the plots eval drew embedded.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <linework/datasets/evaluation.hpp>

namespace linework::apps {

/// One run's page: its poses (ok count, translation and rotation statistics, drift), the
/// alignment when one was made, the RPE, its points (error statistics, mean NEES against
/// its chi-square band), the warnings of evaluation.hpp (NEES outside its band, poorly
/// conditioned alignment) and `plots` (file names in `dir`, as eval drew them; none with
/// --no-plots) embedded. Written to dir/report.html atomically; throws what
/// report::HtmlPage::write and ::image throw (a plot that cannot be read).
void writeEvalPage(const std::filesystem::path& dir, const std::string& dataset_dir,
                   const datasets::EvaluatedRun& run, const std::vector<std::string>& plots);

/// Several runs' page in `dir`: a table with one row per run (the columns of
/// datasets::comparisonTable), `plots` (in `dir`: the translation errors of every run),
/// then every run's section as in writeEvalPage, with its plots in run_dirs[k]
/// (run_plots[k]). The three vectors are parallel.
void writeComparisonPage(const std::filesystem::path& dir, const std::string& dataset_dir,
                         const std::vector<datasets::EvaluatedRun>& runs,
                         const std::vector<std::filesystem::path>& run_dirs,
                         const std::vector<std::vector<std::string>>& run_plots,
                         const std::vector<std::string>& plots);

}  // namespace linework::apps
