// `linework calibrate mono` and `linework calibrate stereo`: glob the images, check that
// the first views show the target (else stop at once, saying what they show), detect the
// target (cached), calibrate (calibration/stereo_calibration.hpp), write the calibration
// file, report.json, PNG plots and report.html beside report.json (their folders made when
// missing). Bad input (no file, unreadable image, board never found, unequal counts, image
// size changing, a --report ending in .html) throws std::invalid_argument before anything
// is written; main() turns it into exit status 2.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/calibration/calibration_report.hpp>
#include <linework/calibration/stereo_calibration.hpp>
#include <linework/calibration/target_probe.hpp>
#include <linework/calibration/targets.hpp>

#include "calibration_report_page.hpp"
#include "calibration_target_command.hpp"
#include "cli_inputs.hpp"
#include "command_set.hpp"
#include "output_folders.hpp"

namespace linework::apps {

namespace {

namespace fs = std::filesystem;
namespace lc = linework::calibration;

/// `calibrate mono|stereo` stop before detecting the whole set when none of the first
/// this many views shows the board (calibration/target_probe.hpp).
constexpr int kEarlyCheckViews = 5;

struct CalibrateArgs {
  std::string left_glob, right_glob, images_glob;
  std::string board;
  std::string out, report, plots, cache;
  bool sector = false;
  bool fix_k3 = false;
  bool zero_tangent = false;
  bool single_views = false;
  int folds = 5;
  bool quiet = false;
};

/// A progress bar on stderr when it is a terminal; silent otherwise.
class Progress {
 public:
  Progress(std::string what, int total, bool quiet)
      : what_(std::move(what)), total_(total), on_(!quiet && ::isatty(2)) {}
  void step(int done) {
    if (!on_) return;
    constexpr int kWidth = 30;
    const int fill = total_ > 0 ? done * kWidth / total_ : kWidth;
    std::fprintf(stderr, "\r%s [%s%s] %d/%d", what_.c_str(), std::string(fill, '#').c_str(),
                 std::string(kWidth - fill, '.').c_str(), done, total_);
    if (done >= total_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  std::string what_;
  int total_;
  bool on_;
};

void checkSize(const lc::TargetDetection& d, const std::string& file, int& width, int& height,
               std::string& first) {
  if (width == 0) {
    width = d.image_width;
    height = d.image_height;
    first = file;
    return;
  }
  if (d.image_width != width || d.image_height != height)
    throw std::invalid_argument("image size changes within the set: '" + file + "' is " +
                                std::to_string(d.image_width) + "x" +
                                std::to_string(d.image_height) + " px but '" + first + "' is " +
                                std::to_string(width) + "x" + std::to_string(height) +
                                " px; calibrate each camera resolution separately");
}

lc::CalibrationOptions options(const CalibrateArgs& a) {
  lc::CalibrationOptions o;
  o.fix_k3 = a.fix_k3;
  o.fix_tangential = a.zero_tangent;
  o.cross_validation_folds = a.folds;
  o.single_camera_views = a.single_views;
  std::string why;
  if (!o.isValid(&why)) throw std::invalid_argument("calibrate: " + why);
  return o;
}

void printSummary(const lc::CalibrationResult& r, const lc::ReportContext& ctx) {
  std::printf("%s\n", r.summary.report().c_str());
  std::printf("rms %.4f px (root mean square of the residual vector norms over all corners%s)\n",
              r.rms_px, r.stereo() ? " of both cameras" : "");
  const char* names[2] = {"left ", "right"};
  for (size_t c = 0; c < r.cameras.size(); ++c) {
    const auto k = r.cameras[c].intrinsics();
    const auto& s = r.camera_results[c].std_dev;
    std::printf(
        "%s fx %.3f +- %.3f  fy %.3f +- %.3f  cx %.3f +- %.3f  cy %.3f +- %.3f  "
        "k1 %.5f k2 %.5f p1 %.6f p2 %.6f k3 %.5f  rms %.4f px\n",
        r.stereo() ? names[c] : "camera", k[0], s[0], k[1], s[1], k[2], s[2], k[3], s[3], k[4],
        k[5], k[6], k[7], k[8], r.camera_results[c].rms_px);
  }
  if (r.stereo()) {
    std::printf("baseline %.6f +- %.6f m, epipolar rms %.4f px\n", r.baseline_m, r.baseline_std_m,
                r.epipolar_rms_px);
  }
  if (r.cross_validation_px >= 0) std::printf("cross-validation %.4f px\n", r.cross_validation_px);
  std::printf("views used %zu of %d\n", r.per_view.size(), ctx.pairs_total);
  for (const auto& [name, reason] : ctx.skipped)
    std::printf("skipped %s: %s\n", name.c_str(), reason.c_str());
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
}

/// The page beside --report: its name with ".html" for ".json" (R/report.json:
/// R/report.html); empty without --report.
std::string pagePath(const CalibrateArgs& a) {
  return a.report.empty() ? std::string() : fs::path(a.report).replace_extension(".html").string();
}

/// A --report named *.html would be overwritten by its own page.
void checkReportName(const CalibrateArgs& a) {
  if (fs::path(a.report).extension() == ".html")
    throw std::invalid_argument("--report '" + a.report +
                                "' ends in .html: that is the page written beside "
                                "report.json; give the report a .json name");
}

/// report.json, the plots, then report.html (pagePath) embedding them.
void writeOutputs(const CalibrateArgs& a, const lc::CalibrationResult& r,
                  const lc::ReportContext& ctx) {
  createOutputFolders(a.report);
  if (!a.report.empty()) lc::writeCalibrationReport(a.report, r, ctx);
  std::vector<fs::path> plots;
  if (!a.plots.empty()) {
    std::error_code ec;
    fs::create_directories(a.plots, ec);
    plots = {fs::path(a.plots) / "residuals.png", fs::path(a.plots) / "coverage.png"};
    lc::writeResidualPlot(plots[0].string(), r);
    lc::writeCoveragePlot(plots[1].string(), r);
  }
  if (!a.report.empty()) writeCalibrationPage(pagePath(a), r, ctx, plots);
}

int runStereo(const CalibrateArgs& a) {
  const lc::TargetSpec target = lc::parseTargetSpec(a.board);
  const lc::CalibrationOptions opt = options(a);
  checkCreatableOutputPath(a.out, "--out");
  checkCreatableOutputPath(a.report, "--report");
  checkReportName(a);
  const auto left = expandGlob(a.left_glob, "--left");
  const auto right = expandGlob(a.right_glob, "--right");
  if (left.size() != right.size())
    throw std::invalid_argument("--left matches " + std::to_string(left.size()) +
                                " files but --right matches " + std::to_string(right.size()) +
                                ": pairs are matched by sorted file name, so both patterns must "
                                "match the same number of images");
  lc::DetectionCache cache(a.cache);
  lc::DetectOptions det;
  det.sector_based = a.sector;
  lc::requireTargetInFirstViews(left, target, cache, det, kEarlyCheckViews);
  std::vector<lc::CalibrationView> views;
  lc::ReportContext ctx;
  ctx.target = target.toString();
  ctx.pairs_total = static_cast<int>(left.size());
  int width = 0, height = 0;
  std::string first;
  Progress progress("detecting " + target.describe(), static_cast<int>(left.size()), a.quiet);
  for (size_t i = 0; i < left.size(); ++i) {
    lc::CalibrationView v;
    v.name = fs::path(left[i]).filename().string() + " + " + fs::path(right[i]).filename().string();
    v.left = cache.detect(left[i], target, det);
    checkSize(v.left, left[i], width, height, first);
    v.right = cache.detect(right[i], target, det);
    checkSize(v.right, right[i], width, height, first);
    if (!v.left.found || !v.right.found) {
      std::string why;
      if (!v.left.found) why = "left image: " + v.left.message;
      if (!v.right.found)
        why += std::string(why.empty() ? "" : "; ") + "right image: " + v.right.message;
      ctx.skipped.emplace_back("pair " + std::to_string(i) + " (" + v.name + ")", why);
    }
    ctx.view_names.push_back(v.name);
    views.push_back(std::move(v));
    progress.step(static_cast<int>(i + 1));
  }
  int both = 0;
  for (const auto& v : views) both += v.left.found && v.right.found ? 1 : 0;
  if (both == 0)
    throw std::invalid_argument("the " + target.describe() +
                                " was never found in both images of any of the " +
                                std::to_string(views.size()) +
                                " pairs: check --board (COLSxROWS counts inner corners for a "
                                "chessboard, tags for an AprilGrid) and the images");
  const lc::CalibrationResult r = lc::calibrateStereo(views, target, opt);
  if (!r.summary.ok()) {
    std::cerr << "linework: calibration failed: " << r.summary.report() << "\n";
    return 1;
  }
  lc::WriteOptions wo;
  wo.comment = "Stereo calibration by linework calibrate stereo, target " + target.toString() +
               ", " + std::to_string(r.per_view.size()) + " pairs, rms " +
               std::to_string(r.rms_px) + " px";
  createOutputFolders(a.out);
  lc::writeStereoCalibration(a.out, r.toStereoCalibration(), wo);
  writeOutputs(a, r, ctx);
  printSummary(r, ctx);
  std::printf("wrote %s%s%s\n", a.out.c_str(),
              a.report.empty() ? "" : (", " + a.report + ", " + pagePath(a)).c_str(),
              a.plots.empty() ? "" : (", " + a.plots + "/{residuals,coverage}.png").c_str());
  return 0;
}

void writeMonoFile(const std::string& path, const lc::CalibrationResult& r,
                   const std::string& comment) {
  const auto k = r.cameras[0].intrinsics();
  cv::FileStorage fs_out(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs_out.writeComment(comment);
  fs_out << "image_width" << r.image_width << "image_height" << r.image_height;
  cv::Mat M = (cv::Mat_<double>(3, 3) << k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
  cv::Mat D = (cv::Mat_<double>(1, 5) << k[4], k[5], k[6], k[7], k[8]);
  cv::Mat S(1, 9, CV_64F);
  for (int i = 0; i < 9; ++i) S.at<double>(i) = r.camera_results[0].std_dev[i];
  fs_out << "M1" << M << "D1" << D << "rms_px" << r.rms_px << "std_dev_intrinsics1" << S;
  const std::string text = fs_out.releaseAndGetString();
  writeFileAtomically(path, text);
}

int runMono(const CalibrateArgs& a) {
  const lc::TargetSpec target = lc::parseTargetSpec(a.board);
  const lc::CalibrationOptions opt = options(a);
  checkCreatableOutputPath(a.out, "--out");
  checkCreatableOutputPath(a.report, "--report");
  checkReportName(a);
  const auto files = expandGlob(a.images_glob, "--images");
  lc::DetectionCache cache(a.cache);
  lc::DetectOptions det;
  det.sector_based = a.sector;
  lc::requireTargetInFirstViews(files, target, cache, det, kEarlyCheckViews);
  std::vector<lc::CalibrationView> views;
  lc::ReportContext ctx;
  ctx.target = target.toString();
  ctx.pairs_total = static_cast<int>(files.size());
  int width = 0, height = 0;
  std::string first;
  Progress progress("detecting " + target.describe(), static_cast<int>(files.size()), a.quiet);
  int found = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    lc::CalibrationView v;
    v.name = fs::path(files[i]).filename().string();
    v.left = cache.detect(files[i], target, det);
    checkSize(v.left, files[i], width, height, first);
    if (!v.left.found)
      ctx.skipped.emplace_back("image " + std::to_string(i) + " (" + v.name + ")", v.left.message);
    found += v.left.found ? 1 : 0;
    ctx.view_names.push_back(v.name);
    views.push_back(std::move(v));
    progress.step(static_cast<int>(i + 1));
  }
  if (found == 0)
    throw std::invalid_argument("the " + target.describe() + " was never found in any of the " +
                                std::to_string(files.size()) +
                                " images: check --board (COLSxROWS counts inner corners for a "
                                "chessboard, tags for an AprilGrid) and the images");
  const lc::CalibrationResult r = lc::calibrateMono(views, target, opt);
  if (!r.summary.ok()) {
    std::cerr << "linework: calibration failed: " << r.summary.report() << "\n";
    return 1;
  }
  createOutputFolders(a.out);
  writeMonoFile(a.out, r,
                "Camera calibration by linework calibrate mono, target " + target.toString() +
                    "; M1 = [fx 0 cx; 0 fy cy; 0 0 1] px, D1 = [k1 k2 p1 p2 k3]");
  writeOutputs(a, r, ctx);
  printSummary(r, ctx);
  std::printf("wrote %s%s\n", a.out.c_str(),
              a.report.empty() ? "" : (", " + a.report + ", " + pagePath(a)).c_str());
  return 0;
}

void addCommon(CLI::App* cmd, CalibrateArgs& a) {
  cmd->add_option("--board", a.board,
                  "Target: chessboard:COLSxROWS:SQUARE_M (inner corners, metres), "
                  "aprilgrid:COLSxROWS:TAG_M:SPACING (tags; spacing = gap / tag), "
                  "charuco:COLSxROWS:SQUARE_M:MARKER_M[:DICT], "
                  "circles:COLSxROWS:SPACING_M:DIAMETER_M[:asymmetric] (OpenCV circle grids)")
      ->required();
  cmd->add_option("--out", a.out, "Calibration file to write (OpenCV FileStorage YAML)")
      ->required();
  cmd->add_option("--report", a.report, "report.json to write; report.html is written beside it");
  cmd->add_option("--plots", a.plots, "Folder for residuals.png and coverage.png");
  cmd->add_option("--cache", a.cache, "Folder caching the detections per image");
  cmd->add_flag("--sector", a.sector, "Chessboard: OpenCV's sector-based detector");
  cmd->add_flag("--fix-k3", a.fix_k3, "Hold k3 at 0");
  cmd->add_flag("--zero-tangent", a.zero_tangent, "Hold p1 = p2 = 0");
  cmd->add_option("--folds", a.folds, "Cross-validation folds over views (0: off)")
      ->capture_default_str();
  cmd->add_flag("--quiet", a.quiet, "No progress bar");
}

}  // namespace

void addCalibrateCommands(CLI::App& calibrate, CommandSet& commands) {
  static CalibrateArgs stereo_args, mono_args;
  CLI::App* stereo = calibrate.add_subcommand(
      "stereo", "Calibrate a stereo pair from image pairs of a target (matched by sorted name)");
  stereo->add_option("--left", stereo_args.left_glob, "Left images, a quoted glob ('left/*.png')")
      ->required();
  stereo->add_option("--right", stereo_args.right_glob, "Right images, a quoted glob")->required();
  addCommon(stereo, stereo_args);
  stereo->add_flag("--single-views", stereo_args.single_views,
                   "Also use images where only one camera sees the target");
  commands.add(stereo, [] { return runStereo(stereo_args); });

  CLI::App* mono = calibrate.add_subcommand("mono", "Calibrate one camera from images of a target");
  mono->add_option("--images", mono_args.images_glob, "Images, a quoted glob ('cam/*.png')")
      ->required();
  addCommon(mono, mono_args);
  commands.add(mono, [] { return runMono(mono_args); });

  addCalibrationTargetCommand(calibrate, commands);
}

}  // namespace linework::apps
