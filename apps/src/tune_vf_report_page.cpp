#include "tune_vf_report_page.hpp"

#include <map>

#include <linework/report/html_page.hpp>

namespace linework::apps {

namespace {

namespace fs = std::filesystem;

std::string caption(const std::string& png) {
  static const std::map<std::string, std::string> c = {
      {"error_vs_time.png",
       "Image error against time, every trial of every gain; the recommended gain thick and "
       "black, its mean settle phase shaded, the tolerance in red"},
      {"summary.png",
       "Time to converge (approach + settle) per gain, final error and success rate, with "
       "their 95 % intervals; the recommended gain in orange"}};
  const auto it = c.find(png);
  return (it == c.end() ? png : it->second) + " (" + png + ")";
}

}  // namespace

void writeTuneVfPage(const fs::path& dir, const TuneVfPage& content) {
  report::HtmlPage page("linework tune-vf: " + dir.string());
  page.keyValues(content.setup);
  page.heading("Recommendation");
  page.paragraph(content.recommendation);
  for (const std::string& w : content.warnings) page.warning("warning: " + w);
  page.heading("Ranking");
  page.keyValues({{"rule", content.ranking_rule}, {"95 % intervals", content.intervals}});
  std::vector<std::vector<std::string>> rows = content.rows;
  if (content.recommended_row >= 0 && content.recommended_row < static_cast<int>(rows.size()) &&
      !rows[std::size_t(content.recommended_row)].empty())
    rows[std::size_t(content.recommended_row)][0] += " (recommended)";
  page.table(content.header, rows);
  if (!content.plots.empty()) {
    page.heading("Plots");
    for (const std::string& p : content.plots) page.image((dir / p).string(), caption(p));
  }
  page.write((dir / "report.html").string());
}

}  // namespace linework::apps
