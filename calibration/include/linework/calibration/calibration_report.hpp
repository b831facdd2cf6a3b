// The calibration report: report.json for machines (stable keys, documented below) and
// PNG plots for people (residual scatter, image coverage).
//
// ## report.json (all lengths m, angles rad, pixels px)
//
//   kind                 "stereo" or "mono"
//   target               the target spec text ("chessboard:9x6:0.03")
//   rms_px               sqrt(mean over all inlier corners of both cameras of |r|^2); the
//                        definition is repeated in "definitions.rms_px"
//   left, right          {rms_px, mono_rms_px, corners, image_width, image_height,
//                         intrinsics {fx fy cx cy k1 k2 p1 p2 k3},
//                         std_dev {same keys}, region_counts [9, row-major from top-left]}
//                        (mono: only "left", called the camera)
//   pairs_used           views used (stereo: pairs), pairs_total, pairs_skipped [{name, reason}]
//   baseline_m, baseline_std_m, T_left_right (4x4 row-major), T_right_left_rvec_tvec
//   per_view             [{index, name, rms_px, left_rms_px, right_rms_px, corners}]
//   std_dev              {left {...}, right {...}, extrinsics {rx ry rz tx ty tz} of the file's
//                         [R|T] = T_right_left, baseline_m}
//   sigma_px             noise estimate per coordinate
//   opencv_rms_px        RMS at the OpenCV initialisation
//   cross_validation_px, cross_validation_transfer_px (-1: not computed)
//   epipolar_rms_px      (-1: not computed / mono)
//   rejected             [{view, name, camera, id, u, v, residual_px}]
//   views_rejected       [{view, reason}]
//   warnings             [text]
//   summary              {termination, iterations, initial_cost, final_cost, seconds, message}
//   definitions          {key: text} for rms_px, std_dev, cross_validation_px,
//                        cross_validation_transfer_px, epipolar_rms_px, sigma_px
//
// See stereo_calibration.hpp for how each figure is computed.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <linework/calibration/stereo_calibration.hpp>

namespace linework::calibration {

struct ReportContext {
  std::string target;  ///< TargetSpec::toString().
  int pairs_total = 0;
  /// Pairs / images not used and why ("left image: chessboard not found").
  std::vector<std::pair<std::string, std::string>> skipped;
  /// Names of the input views, by index (CalibrationView::name).
  std::vector<std::string> view_names;
};

/// The report as JSON text (2-space indented).
std::string calibrationReportJson(const CalibrationResult& result, const ReportContext& context);

/// Writes calibrationReportJson to `path` atomically (temporary file + rename). Throws
/// std::runtime_error naming the path when it cannot be written.
void writeCalibrationReport(const std::string& path, const CalibrationResult& result,
                            const ReportContext& context);

/// Scatter of every inlier corner's residual (x right, y down, px; left camera blue, right
/// red), with circles at rms_px and 3 sigma_px, as a PNG. Atomic; throws
/// std::runtime_error when it cannot be written.
void writeResidualPlot(const std::string& path, const CalibrationResult& result);

/// Image coverage of each camera side by side: corner density heat map on a 16 x 12 grid,
/// every inlier corner as a dot, the 3 x 3 regions of the coverage warning with their
/// counts. Atomic; throws std::runtime_error when it cannot be written.
void writeCoveragePlot(const std::string& path, const CalibrationResult& result);

}  // namespace linework::calibration
