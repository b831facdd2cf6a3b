// report.json (nlohmann-json) and PNG plots (OpenCV drawing) of a calibration. Keys:
// calibration_report.hpp.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include <linework/calibration/calibration_report.hpp>
#include <linework/models/atomic_file.hpp>

namespace linework::calibration {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

json intrinsicsJson(const Eigen::Matrix<double, 9, 1>& k) {
  static const char* names[9] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  json j = json::object();
  for (int i = 0; i < 9; ++i) j[names[i]] = k[i];
  return j;
}

void writePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> buf;
  if (!cv::imencode(".png", image, buf)) throw std::runtime_error("cannot encode PNG for " + path);
  models::writeFileAtomically(
      path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}

const char* terminationName(CalibrationTermination t) {
  switch (t) {
    case CalibrationTermination::kConverged:
      return "converged";
    case CalibrationTermination::kMaxIterations:
      return "max_iterations";
    case CalibrationTermination::kFailed:
      return "failed";
  }
  return "failed";
}

}  // namespace

std::string calibrationReportJson(const CalibrationResult& r, const ReportContext& ctx) {
  json j;
  const bool stereo = r.stereo();
  j["kind"] = stereo ? "stereo" : "mono";
  j["target"] = ctx.target;
  j["rms_px"] = r.rms_px;
  const char* cam_keys[2] = {"left", "right"};
  json std_dev = json::object();
  for (size_t c = 0; c < r.cameras.size(); ++c) {
    const CameraResult& cr = r.camera_results[c];
    json cam;
    cam["rms_px"] = cr.rms_px;
    cam["mono_rms_px"] = cr.mono_rms_px;
    cam["corners"] = cr.corners;
    cam["image_width"] = r.image_width;
    cam["image_height"] = r.image_height;
    cam["intrinsics"] = intrinsicsJson(r.cameras[c].intrinsics());
    cam["std_dev"] = intrinsicsJson(cr.std_dev);
    cam["region_counts"] = std::vector<int>(cr.region_counts.begin(), cr.region_counts.end());
    j[cam_keys[c]] = cam;
    std_dev[cam_keys[c]] = intrinsicsJson(cr.std_dev);
  }
  j["pairs_used"] = static_cast<int>(r.per_view.size());
  j["pairs_total"] = ctx.pairs_total;
  json skipped = json::array();
  for (const auto& [name, reason] : ctx.skipped)
    skipped.push_back({{"name", name}, {"reason", reason}});
  j["pairs_skipped"] = skipped;
  if (stereo) {
    j["baseline_m"] = r.baseline_m;
    j["baseline_std_m"] = r.baseline_std_m;
    json T = json::array();
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 4; ++k) T.push_back(r.T_left_right.matrix()(i, k));
    j["T_left_right"] = T;
    const Eigen::Isometry3d T_rl = r.T_left_right.inverse();
    const Eigen::AngleAxisd aa(T_rl.linear());
    const Eigen::Vector3d rv = aa.axis() * aa.angle();
    j["T_right_left_rvec_tvec"] = {rv.x(),
                                   rv.y(),
                                   rv.z(),
                                   T_rl.translation().x(),
                                   T_rl.translation().y(),
                                   T_rl.translation().z()};
    static const char* ext_names[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
    json ext = json::object();
    for (int i = 0; i < 6; ++i) ext[ext_names[i]] = r.extrinsics_std_dev[i];
    std_dev["extrinsics"] = ext;
    std_dev["baseline_m"] = r.baseline_std_m;
  } else {
    j["baseline_m"] = nullptr;
  }
  j["std_dev"] = std_dev;
  json per_view = json::array();
  for (const ViewResult& v : r.per_view) {
    per_view.push_back({{"index", v.view},
                        {"name", v.name},
                        {"rms_px", v.rms_px},
                        {"left_rms_px", v.left_rms_px},
                        {"right_rms_px", stereo ? json(v.right_rms_px) : json(nullptr)},
                        {"corners", v.corners}});
  }
  j["per_view"] = per_view;
  j["sigma_px"] = r.sigma_px;
  j["opencv_rms_px"] = r.opencv_rms_px;
  j["cross_validation_px"] = r.cross_validation_px;
  j["cross_validation_transfer_px"] = r.cross_validation_transfer_px;
  j["epipolar_rms_px"] = r.epipolar_rms_px;
  json rejected = json::array();
  for (const RejectedCorner& x : r.rejected) {
    const std::string name = x.view >= 0 && x.view < static_cast<int>(ctx.view_names.size())
                                 ? ctx.view_names[x.view]
                                 : "";
    rejected.push_back({{"view", x.view},
                        {"name", name},
                        {"camera", x.camera == 0 ? "left" : "right"},
                        {"id", x.id},
                        {"u", x.pixel.x()},
                        {"v", x.pixel.y()},
                        {"residual_px", x.residual_px}});
  }
  j["rejected"] = rejected;
  json views_rejected = json::array();
  for (size_t i = 0; i < r.views_rejected.size(); ++i)
    views_rejected.push_back(
        {{"view", r.views_rejected[i]},
         {"reason", i < r.views_rejected_why.size() ? r.views_rejected_why[i] : ""}});
  j["views_rejected"] = views_rejected;
  j["views_relabelled"] = r.views_relabelled;
  j["circle_centre_offset_max_px"] = r.circle_centre_offset_max_px;
  j["warnings"] = r.warnings;
  j["summary"] = {{"termination", terminationName(r.summary.termination)},
                  {"iterations", r.summary.iterations},
                  {"initial_cost", r.summary.initial_cost},
                  {"final_cost", r.summary.final_cost},
                  {"seconds", r.summary.seconds},
                  {"message", r.summary.message}};
  j["definitions"] = {
      {"rms_px",
       "root mean square of the residual vector norms (measured - predicted corner, px) over "
       "all inlier corners of both cameras: sqrt(sum |r|^2 / N)"},
      {"sigma_px", "noise per coordinate: sqrt(sum |r|^2 / (2 N - free parameters))"},
      {"std_dev",
       "1-sigma standard deviations: sqrt(diag(sigma_px^2 (J^T J)^-1)) from the Ceres "
       "covariance at the solution (white noise assumed; detector bias not included)"},
      {"cross_validation_px",
       "k-fold over views: re-calibrate without the fold, fit only each held-out view's "
       "board pose, RMS of the held-out residual norms"},
      {"cross_validation_transfer_px",
       "held-out pairs: board pose from the left corners only, RMS of the predicted right "
       "corners"},
      {"epipolar_rms_px",
       "RMS vertical disparity of corners seen by both cameras after undistortion and "
       "rectification (stereoRectify of the result); ~sqrt(2) sigma for white noise"}};
  return j.dump(2) + "\n";
}

void writeCalibrationReport(const std::string& path, const CalibrationResult& result,
                            const ReportContext& context) {
  models::writeFileAtomically(path, calibrationReportJson(result, context));
}

void writeResidualPlot(const std::string& path, const CalibrationResult& r) {
  const int size = 640, half = size / 2;
  cv::Mat img(size + 60, size, CV_8UC3, cv::Scalar(255, 255, 255));
  double extent = 4.0 * std::max(r.sigma_px, 1e-3);
  for (const CornerResidual& c : r.residuals)
    extent = std::max(extent, 1.05 * c.residual.cwiseAbs().maxCoeff());
  extent = std::min(extent, 12.0 * std::max(r.sigma_px, 1e-3));
  const double scale = (half - 20) / extent;
  const cv::Point o(half, half);
  cv::line(img, {20, half}, {size - 20, half}, cv::Scalar(160, 160, 160));
  cv::line(img, {half, 20}, {half, size - 20}, cv::Scalar(160, 160, 160));
  const cv::Scalar colour[2] = {cv::Scalar(200, 80, 0), cv::Scalar(0, 0, 200)};  // BGR
  for (const CornerResidual& c : r.residuals) {
    const cv::Point p(static_cast<int>(std::lround(half + c.residual.x() * scale)),
                      static_cast<int>(std::lround(half + c.residual.y() * scale)));
    cv::circle(img, p, 1, colour[c.camera], cv::FILLED, cv::LINE_AA);
  }
  cv::circle(img, o, static_cast<int>(r.rms_px * scale), cv::Scalar(0, 150, 0), 1, cv::LINE_AA);
  cv::circle(img, o, static_cast<int>(3 * r.sigma_px * scale), cv::Scalar(0, 150, 0), 1,
             cv::LINE_AA);
  const auto text = [&](const std::string& s, int y, const cv::Scalar& col) {
    cv::putText(img, s, {10, y}, cv::FONT_HERSHEY_SIMPLEX, 0.45, col, 1, cv::LINE_AA);
  };
  text("residuals (measured - predicted), px; axes +-" + fmt(extent, 2) + " px", 15,
       cv::Scalar(0, 0, 0));
  text(r.stereo() ? "left camera (blue), right camera (red)" : "camera", size + 15,
       r.stereo() ? cv::Scalar(0, 0, 0) : colour[0]);
  text("circles: rms " + fmt(r.rms_px) + " px, 3 sigma " + fmt(3 * r.sigma_px) + " px; " +
           std::to_string(r.residuals.size()) + " corners",
       size + 35, cv::Scalar(0, 120, 0));
  writePng(path, img);
}

void writeCoveragePlot(const std::string& path, const CalibrationResult& r) {
  const int ncam = static_cast<int>(r.cameras.size());
  const double s = 480.0 / std::max(r.image_width, 1);
  const int w = static_cast<int>(std::lround(r.image_width * s));
  const int h = static_cast<int>(std::lround(r.image_height * s));
  cv::Mat canvas(h + 50, ncam * w + (ncam - 1) * 10, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int c = 0; c < ncam; ++c) {
    constexpr int kCols = 16, kRows = 12;
    cv::Mat density(kRows, kCols, CV_32F, cv::Scalar(0));
    for (const CornerResidual& x : r.residuals) {
      if (x.camera != c) continue;
      const int col =
          std::clamp(static_cast<int>((x.pixel.x() + 0.5) * kCols / r.image_width), 0, kCols - 1);
      const int row =
          std::clamp(static_cast<int>((x.pixel.y() + 0.5) * kRows / r.image_height), 0, kRows - 1);
      density.at<float>(row, col) += 1.0f;
    }
    double max_v = 0;
    cv::minMaxLoc(density, nullptr, &max_v);
    cv::Mat d8;
    density.convertTo(d8, CV_8U, max_v > 0 ? 255.0 / max_v : 0.0);
    cv::Mat heat, big;
    cv::applyColorMap(d8, heat, cv::COLORMAP_VIRIDIS);
    cv::resize(heat, big, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
    const int x0 = c * (w + 10);
    big.copyTo(canvas(cv::Rect(x0, 0, w, h)));
    for (const CornerResidual& x : r.residuals) {
      if (x.camera != c) continue;
      cv::circle(
          canvas,
          cv::Point(x0 + static_cast<int>(x.pixel.x() * s), static_cast<int>(x.pixel.y() * s)), 1,
          cv::Scalar(255, 255, 255), cv::FILLED);
    }
    for (int k = 1; k < 3; ++k) {
      cv::line(canvas, {x0 + k * w / 3, 0}, {x0 + k * w / 3, h}, cv::Scalar(0, 0, 255), 1);
      cv::line(canvas, {x0, k * h / 3}, {x0 + w, k * h / 3}, cv::Scalar(0, 0, 255), 1);
    }
    const auto& counts = r.camera_results[c].region_counts;
    for (int k = 0; k < 9; ++k) {
      cv::putText(canvas, std::to_string(counts[k]),
                  {x0 + (k % 3) * w / 3 + 6, (k / 3) * h / 3 + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
    }
    cv::putText(canvas,
                std::string(ncam == 2 ? (c == 0 ? "left" : "right") : "camera") + ": " +
                    std::to_string(r.camera_results[c].corners) + " corners",
                {x0 + 4, h + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  cv::putText(canvas, "corner density (16x12 cells) and counts per 3x3 region", {4, h + 42},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(80, 80, 80), 1, cv::LINE_AA);
  writePng(path, canvas);
}

}  // namespace linework::calibration
