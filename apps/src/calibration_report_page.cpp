#include "calibration_report_page.hpp"

#include <map>
#include <string>
#include <utility>

#include <linework/models/number_text.hpp>
#include <linework/report/html_page.hpp>

namespace linework::apps {

namespace {

namespace fs = std::filesystem;
namespace lc = linework::calibration;
using models::fixedText;
using KeyValues = std::vector<std::pair<std::string, std::string>>;

std::string px(double v) { return fixedText(v, 4) + " px"; }

/// -1 is "not computed" in CalibrationResult.
std::string pxOrNotComputed(double v) { return v < 0 ? "not computed" : px(v); }

std::string cameraName(const lc::CalibrationResult& r, std::size_t c) {
  if (!r.stereo()) return "camera";
  return c == 0 ? "left" : "right";
}

std::string viewName(const lc::ReportContext& ctx, int view) {
  return view >= 0 && view < static_cast<int>(ctx.view_names.size())
             ? ctx.view_names[std::size_t(view)]
             : "";
}

void addSummary(report::HtmlPage& page, const lc::CalibrationResult& r,
                const lc::ReportContext& ctx) {
  page.heading("Summary");
  KeyValues kv = {{"target", ctx.target},
                  {"solver", r.summary.report()},
                  {"rms", px(r.rms_px) +
                              " (root mean square of the residual vector norms over all inlier "
                              "corners" +
                              (r.stereo() ? " of both cameras)" : ")")},
                  {"sigma", px(r.sigma_px) + " (noise estimate per coordinate)"},
                  {"OpenCV initialisation rms", px(r.opencv_rms_px)},
                  {"cross-validation", pxOrNotComputed(r.cross_validation_px)}};
  if (r.stereo()) {
    kv.emplace_back("cross-validation transfer", pxOrNotComputed(r.cross_validation_transfer_px));
    kv.emplace_back("epipolar rms", pxOrNotComputed(r.epipolar_rms_px));
  }
  kv.emplace_back(r.stereo() ? "pairs used" : "views used",
                  std::to_string(r.per_view.size()) + " of " + std::to_string(ctx.pairs_total));
  if (r.stereo()) {
    kv.emplace_back("baseline",
                    fixedText(r.baseline_m, 6) + " ± " + fixedText(r.baseline_std_m, 6) + " m");
    const Eigen::Vector3d t_mm = r.T_left_right.translation() * 1e3;
    std::string t = "(";
    t += fixedText(t_mm.x(), 3) + ", " + fixedText(t_mm.y(), 3) + ", " + fixedText(t_mm.z(), 3);
    kv.emplace_back("T_left_right translation", t + ") mm");
  }
  kv.emplace_back("image size",
                  std::to_string(r.image_width) + " x " + std::to_string(r.image_height) + " px");
  page.keyValues(kv);
}

void addIntrinsics(report::HtmlPage& page, const lc::CalibrationResult& r) {
  page.heading("Intrinsics (value ± standard deviation)");
  report::HtmlPage::Rows rows;
  for (std::size_t c = 0; c < r.cameras.size(); ++c) {
    const auto k = r.cameras[c].intrinsics();
    const lc::CameraResult& cr = r.camera_results[c];
    std::vector<std::string> row = {cameraName(r, c)};
    for (int i = 0; i < 9; ++i) {
      const int digits = i < 4 ? 3 : 6;  // px; distortion coefficients
      row.push_back(fixedText(k[i], digits) + " ± " + fixedText(cr.std_dev[i], digits));
    }
    row.push_back(fixedText(cr.rms_px, 4));
    row.push_back(fixedText(cr.mono_rms_px, 4));
    row.push_back(std::to_string(cr.corners));
    rows.push_back(std::move(row));
  }
  page.table({"camera", "fx px", "fy px", "cx px", "cy px", "k1", "k2", "p1", "p2", "k3", "rms px",
              "mono rms px", "corners"},
             rows);
}

void addPerView(report::HtmlPage& page, const lc::CalibrationResult& r) {
  page.heading("Per-view RMS");
  report::HtmlPage::Rows rows;
  for (const lc::ViewResult& v : r.per_view) {
    std::vector<std::string> row = {std::to_string(v.view), v.name, fixedText(v.rms_px, 4)};
    if (r.stereo()) {
      row.push_back(fixedText(v.left_rms_px, 4));
      row.push_back(fixedText(v.right_rms_px, 4));
    }
    row.push_back(std::to_string(v.corners));
    rows.push_back(std::move(row));
  }
  if (r.stereo())
    page.table({"view", "name", "rms px", "left rms px", "right rms px", "corners"}, rows);
  else
    page.table({"view", "name", "rms px", "corners"}, rows);
}

void addLeftOut(report::HtmlPage& page, const lc::CalibrationResult& r,
                const lc::ReportContext& ctx) {
  page.heading("Views not used");
  if (ctx.skipped.empty() && r.views_rejected.empty()) {
    page.paragraph("none: every view was used");
  } else {
    report::HtmlPage::Rows rows;
    for (const auto& [name, reason] : ctx.skipped) rows.push_back({name, "skipped: " + reason});
    for (std::size_t i = 0; i < r.views_rejected.size(); ++i) {
      const int v = r.views_rejected[i];
      rows.push_back(
          {"view " + std::to_string(v) + " (" + viewName(ctx, v) + ")",
           "rejected as an outlier" +
               (i < r.views_rejected_why.size() ? ": " + r.views_rejected_why[i] : std::string())});
    }
    page.table({"view", "why"}, rows);
  }
  page.heading("Rejected corners");
  if (r.rejected.empty()) {
    page.paragraph("none");
  } else {
    report::HtmlPage::Rows rows;
    for (const lc::RejectedCorner& x : r.rejected)
      rows.push_back({std::to_string(x.view), viewName(ctx, x.view),
                      x.camera == 0 ? "left" : "right", std::to_string(x.id),
                      fixedText(x.pixel.x(), 2), fixedText(x.pixel.y(), 2),
                      fixedText(x.residual_px, 3)});
    page.table({"view", "name", "camera", "corner id", "u px", "v px", "residual px"}, rows);
  }
  page.heading("Relabelled views");
  if (r.views_relabelled.empty()) {
    page.paragraph("none");
  } else {
    std::string text;
    for (const std::string& v : r.views_relabelled) text += (text.empty() ? "" : "\n") + v;
    page.paragraph(text);
  }
}

std::string caption(const fs::path& png) {
  static const std::map<std::string, std::string> c = {
      {"residuals.png",
       "Residual of every inlier corner (left camera blue, right red), circles at the rms and "
       "3 sigma"},
      {"coverage.png", "Image coverage: corner density, every inlier corner, the 3 x 3 regions"}};
  const auto it = c.find(png.filename().string());
  return (it == c.end() ? png.filename().string() : it->second) + " (" + png.filename().string() +
         ")";
}

}  // namespace

void writeCalibrationPage(const fs::path& path, const lc::CalibrationResult& result,
                          const lc::ReportContext& context, const std::vector<fs::path>& plots) {
  report::HtmlPage page(std::string("linework calibrate ") + (result.stereo() ? "stereo" : "mono") +
                        ": " + context.target);
  addSummary(page, result, context);
  page.heading("Warnings");
  if (result.warnings.empty()) page.paragraph("none");
  for (const std::string& w : result.warnings) page.warning("warning: " + w);
  addIntrinsics(page, result);
  if (!plots.empty()) {
    page.heading("Plots");
    for (const fs::path& p : plots) page.image(p.string(), caption(p));
  }
  addPerView(page, result);
  addLeftOut(page, result, context);
  page.write(path.string());
}

}  // namespace linework::apps
