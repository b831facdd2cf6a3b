// report.html of `linework tune-vf` (report/html_page.hpp): the ranking summary.json holds,
// for people, with the two plots embedded.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace linework::apps {

/// What the page shows, as tune-vf printed it (apps/src/tune_vf_command.cpp).
struct TuneVfPage {
  /// The run: gains x trials, seeds, sheet, perturbation, tolerance, what success means.
  std::vector<std::pair<std::string, std::string>> setup;
  std::string ranking_rule;  ///< gain_ranking.hpp kRankingRule.
  std::string intervals;     ///< How the 95 % intervals are computed.
  /// The ranked table, best first (the same cells tune-vf prints).
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int recommended_row = -1;           ///< Row of the recommended gain (0), -1: none.
  std::vector<std::string> warnings;  ///< Ranking::warnings (edge, noise).
  std::string recommendation;         ///< One line: the gain and its figures, or why there is none.
  std::vector<std::string> plots;     ///< PNG file names in the folder; none with --no-plots.
};

/// DIR/report.html, atomically: the setup, the recommendation, the warnings, the rule,
/// the ranked table (the recommended row's rank cell marked "(recommended)") and the plots
/// (error_vs_time.png, summary.png) embedded. Throws what report::HtmlPage::table (rows
/// unlike the header), ::image (a plot that cannot be read) and ::write throw.
void writeTuneVfPage(const std::filesystem::path& dir, const TuneVfPage& content);

}  // namespace linework::apps
