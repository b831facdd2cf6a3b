#include "eval_report_page.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <map>

#include <linework/models/number_text.hpp>
#include <linework/report/html_page.hpp>

namespace linework::apps {

namespace {

namespace fs = std::filesystem;
using datasets::AlignmentMethod;
using datasets::NeesBand;

// 4 significant digits, as datasets::comparisonTable.
std::string num(double v) { return models::significantText(v, 4); }

std::string stats(const datasets::ErrorStats& s, const char* unit) {
  return "mean " + num(s.mean) + ", median " + num(s.median) + ", RMSE " + num(s.rmse) + ", max " +
         num(s.max) + " " + unit;
}

const std::map<std::string, std::string>& captions() {
  static const std::map<std::string, std::string> c = {
      {"pose_errors.png", "Translation and rotation error over the frames"},
      {"pose_histogram.png", "Histograms of the translation and rotation errors"},
      {"point_errors.png", "Measured points against the ground truth"},
      {"translation_errors.png", "Translation error of every run over the frames"}};
  return c;
}

void addImages(report::HtmlPage& page, const fs::path& dir, const std::vector<std::string>& plots) {
  for (const std::string& p : plots) {
    const auto it = captions().find(p);
    page.image((dir / p).string(), (it == captions().end() ? p : it->second) + " (" + p + ")");
  }
}

void addPoses(report::HtmlPage& page, const datasets::PoseEvaluation& p) {
  page.heading("Poses of " + p.object + " (in " + p.ref + ")");
  std::vector<std::pair<std::string, std::string>> kv = {
      {"frames ok", std::to_string(p.ok) + " of " + std::to_string(p.frames)}};
  if (p.ok > 0) {
    kv.insert(kv.end(), {{"translation error", stats(p.translation_mm, "mm")},
                         {"rotation error", stats(p.rotation_deg, "deg")},
                         {"drift (slope)", num(p.drift_translation_mm_per_frame) + " mm/frame, " +
                                               num(p.drift_rotation_deg_per_frame) + " deg/frame"},
                         {"drift (last minus first quarter)",
                          num(p.drift_translation_end_minus_start_mm) + " mm, " +
                              num(p.drift_rotation_end_minus_start_deg) + " deg"}});
  }
  page.keyValues(kv);
  const datasets::TrajectoryAlignment& a = p.alignment;
  if (a.method != AlignmentMethod::kNone) {
    page.heading("Alignment (" + datasets::toString(a.method) + ")");
    const Eigen::Vector3d t_mm = a.t_m * 1e3;
    std::vector<std::pair<std::string, std::string>> akv = {
        {"method",
         datasets::toString(a.method) + ", Umeyama on " + std::to_string(a.frames) + " frames"},
        {"rotation", num(Eigen::AngleAxisd(a.R).angle() * 180.0 / M_PI) + " deg"},
        {"translation",
         std::string("(") + num(t_mm.x()) + ", " + num(t_mm.y()) + ", " + num(t_mm.z()) + ") mm"},
        {"fit residual", num(a.residual_rms_m * 1e3) + " mm RMS"},
        {"spread of the true positions",
         num(a.spread_m(0) * 1e3) + ", " + num(a.spread_m(1) * 1e3) + ", " +
             num(a.spread_m(2) * 1e3) + " mm RMS along the principal axes"}};
    if (a.method == AlignmentMethod::kSim3) {
      char scale[32];
      std::snprintf(scale, sizeof scale, "%.7g", a.scale);
      akv.insert(akv.begin() + 3, {"scale", scale});
    }
    page.keyValues(akv);
    if (a.poorlyConditioned()) {
      page.warning(
          "warning: the true positions barely spread across their main axis: the rotation of "
          "the alignment is fitted to noise (trajectory_alignment.hpp)");
    }
  }
  if (p.ok > 0) {
    const datasets::RelativePoseError& r = p.rpe;
    page.heading("Relative pose error at " + r.options.describe() +
                 (r.options.all_pairs ? " (all pairs)" : ""));
    if (r.pairs.empty()) {
      page.paragraph("no pair of ok frames at that delta");
    } else {
      page.keyValues({{"pairs", std::to_string(r.pairs.size())},
                      {"translation", stats(r.translation_mm, "mm")},
                      {"rotation", stats(r.rotation_deg, "deg")}});
    }
  }
}

void addPoints(report::HtmlPage& page, const datasets::PointEvaluation& q) {
  page.heading("Points");
  std::vector<std::pair<std::string, std::string>> kv = {
      {"points ok", std::to_string(q.ok) + " of " + std::to_string(q.estimates)}};
  if (q.ok > 0) kv.emplace_back("error", stats(q.error_mm, "mm"));
  if (q.nees_band) {
    const NeesBand& b = *q.nees_band;
    kv.emplace_back("mean NEES", num(q.mean_nees) + " over " + std::to_string(b.samples) +
                                     (b.samples == 1 ? " point" : " points") + " (consistent: 3)");
    kv.emplace_back(
        num(b.confidence * 100) + "% chi-square band",
        std::string("[") + num(b.lower) + ", " + num(b.upper) + "]: " + b.verdictName());
  } else {
    kv.emplace_back("mean NEES", "- (no point with a covariance)");
  }
  page.keyValues(kv);
  if (q.nees_band && q.nees_band->verdict != NeesBand::Verdict::kInside)
    page.warning("warning: " + q.nees_band->text());
}

void addEvaluation(report::HtmlPage& page, const datasets::Evaluation& ev, const fs::path& dir,
                   const std::vector<std::string>& plots) {
  if (ev.poses.frames > 0) addPoses(page, ev.poses);
  if (ev.points.estimates > 0) addPoints(page, ev.points);
  if (!plots.empty()) {
    page.heading("Plots");
    addImages(page, dir, plots);
  }
}

}  // namespace

void writeEvalPage(const fs::path& dir, const std::string& dataset_dir,
                   const datasets::EvaluatedRun& run, const std::vector<std::string>& plots) {
  report::HtmlPage page("linework eval: " + run.label);
  page.keyValues({{"dataset", dataset_dir}, {"estimates", run.label}});
  addEvaluation(page, run.evaluation, dir, plots);
  page.write((dir / "report.html").string());
}

void writeComparisonPage(const fs::path& dir, const std::string& dataset_dir,
                         const std::vector<datasets::EvaluatedRun>& runs,
                         const std::vector<fs::path>& run_dirs,
                         const std::vector<std::vector<std::string>>& run_plots,
                         const std::vector<std::string>& plots) {
  report::HtmlPage page("linework eval: " + std::to_string(runs.size()) + " runs");
  page.keyValues({{"dataset", dataset_dir}});
  page.heading("Runs side by side");
  datasets::ComparisonCells cells = datasets::comparisonCells(runs);
  // Numbered as the sections below are.
  for (std::size_t k = 0; k < cells.rows.size(); ++k) {
    cells.rows[k][0] = std::to_string(k + 1) + ": " + cells.rows[k][0];
  }
  page.table(cells.header, cells.rows);
  addImages(page, dir, plots);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    page.heading("Run " + std::to_string(k + 1) + ": " + runs[k].label + " (" +
                 run_dirs[k].filename().string() + ")");
    addEvaluation(page, runs[k].evaluation, run_dirs[k], run_plots[k]);
  }
  page.write((dir / "report.html").string());
}

}  // namespace linework::apps
