// report.html of `linework calibrate stereo|mono` (report/html_page.hpp): the figures of
// report.json (calibration/calibration_report.hpp) for people, with the plots --plots drew
// embedded.
#pragma once

#include <filesystem>
#include <vector>

#include <linework/calibration/calibration_report.hpp>
#include <linework/calibration/stereo_calibration.hpp>

namespace linework::apps {

/// The page of one calibration, written to `path` atomically, in this order: the summary
/// (solver, rms, sigma, OpenCV's initial rms, cross-validation, epipolar rms, views used
/// of the total, baseline with its standard deviation), the warnings (coverage, ...), a
/// table of each camera's intrinsics with their standard deviations (fx fy cx cy in px
/// with 3 decimals, k1 k2 p1 p2 k3 with 6, as "value ± sd"), `plots` (PNG files, e.g.
/// residuals.png and coverage.png; none without --plots) embedded, the per-view RMS table,
/// the views skipped (no target) and rejected (outliers) with why, the rejected corners
/// and the relabelled views. Sections with nothing to show say so ("none"). Throws what
/// report::HtmlPage::image (a plot that cannot be read) and ::write throw.
void writeCalibrationPage(const std::filesystem::path& path,
                          const calibration::CalibrationResult& result,
                          const calibration::ReportContext& context,
                          const std::vector<std::filesystem::path>& plots);

}  // namespace linework::apps
