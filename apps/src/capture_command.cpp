// `linework capture`: records a live stereo pair (cameras/live_stereo_camera.hpp) into a
// dataset through the crash-safe recorder (datasets/recorder.hpp).
//
//   linework capture --cameras CONFIG --out DATASET [--frames N | --duration S] [--overwrite]
//                    [--target SPEC]
//
// CONFIG is a camera config file (cameras/camera_config.hpp), e.g.
// cameras/config/fake_stereo.yaml. The dataset gets the config's stereo calibration, the
// left and right images (Mono8) with their stamps, no joints and no tool pose. Without
// --frames or --duration it records until Ctrl-C.
//
// Prints one progress line about every second ("captured N pairs, T s, unpaired L/R,
// dropped L/R") and a summary at the end. Stops cleanly, closing the dataset (a finished
// dataset of the frames captured, which `linework dataset show` accepts), on the frame or
// time limit (exit 0), on SIGINT or SIGTERM (exit 0), and on a camera fault or a failed
// write (exit 1, the reason printed: "linework capture: left camera 'ID': lost ..."). Bad
// input (config, calibration, unknown camera, target spec): exit 2.
//
// --target SPEC (calibration::parseTargetSpec, e.g. chessboard:9x6:0.03): calibration views.
// The target is detected in both images of every pair (calibration::detectTarget, default
// options) and only the pairs the rule of view_selection.hpp keeps are recorded: both
// images show the target and the pair adds corners to a sparse 3x3 region of either camera
// or a new board pose (centre, apparent size, tilt). --frames then counts kept pairs. The
// progress line becomes "kept K of S pairs (target in both images of B), T s, unpaired
// L/R, dropped L/R" (pairs missed while detecting are counted as dropped by the camera);
// at the end "target DESCRIPTION: kept K of S pairs (seen left L, right R, both B)" and
// the coverage of the kept corners per camera and 3x3 region with the calibration's
// sparse-region warning (view_selection.hpp coverageSummary). When the target was never
// in both images of a pair: "linework capture: the target (DESCRIPTION) was not seen in
// both images of any of the S pairs (left L, right R): no views kept", exit 1 (the empty
// dataset is still finished).
#include <CLI/CLI.hpp>
#include <chrono>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <linework/calibration/targets.hpp>
#include <linework/cameras/camera_config.hpp>
#include <linework/cameras/live_stereo_camera.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/recorder.hpp>
#include <linework/models/number_text.hpp>

#include "command_set.hpp"
#include "stop_signal.hpp"
#include "view_selection.hpp"

namespace linework::apps {

namespace {

struct CaptureArgs {
  std::string cameras;
  std::string out;
  std::int64_t frames = 0;  ///< 0: no limit.
  double duration_s = 0;    ///< 0: no limit.
  bool overwrite = false;
  std::string target;  ///< "": record every pair.
};

std::string countsText(const cameras::CaptureCounts& c) {
  return "unpaired " + std::to_string(c.unpaired[0]) + "/" + std::to_string(c.unpaired[1]) +
         ", dropped " + std::to_string(c.dropped[0]) + "/" + std::to_string(c.dropped[1]);
}

int runCapture(const CaptureArgs& args) {
  std::optional<calibration::TargetSpec> target;
  std::optional<ViewSelector> selector;
  if (!args.target.empty()) {
    target = calibration::parseTargetSpec(args.target);
    selector.emplace(*target);
  }
  const cameras::CameraConfig config = cameras::readCameraConfig(args.cameras);
  std::unique_ptr<cameras::LiveStereoCamera> camera = cameras::openStereoCamera(config);

  datasets::RecorderOptions options;
  options.created_by = "linework capture --cameras " + args.cameras +
                       (target ? " --target " + target->toString() : "");
  options.description = camera->description();
  options.calibration_file = config.calibration_file;
  options.has_right = true;
  options.has_tool_pose = false;
  options.overwrite = args.overwrite;
  datasets::Recorder recorder(args.out, options);
  // Ctrl-C stops the capture cleanly from here on; the first line says it has begun.
  std::optional<StopOnSignal> stop;
  stop.emplace();
  std::cout << "linework capture: " << camera->description() << " -> " << args.out << "\n"
            << std::flush;

  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  Clock::time_point last_progress = start;
  const auto elapsed_s = [&] {
    return std::chrono::duration<double>(Clock::now() - start).count();
  };
  models::StereoFrame frame;
  datasets::RecordedFrame record;
  std::string failure;
  double first_stamp_s = 0, last_stamp_s = 0;
  const auto progress = [&] {
    if (Clock::now() - last_progress < std::chrono::seconds(1)) return;
    last_progress = Clock::now();
    if (selector)
      std::cout << "kept " << selector->kept() << " of " << selector->seen()
                << " pairs (target in both images of " << selector->seenBoth() << "), ";
    else
      std::cout << "captured " << recorder.framesRecorded() << " pairs, ";
    std::cout << models::fixedText(elapsed_s(), 1) << " s, " << countsText(camera->counts()) << "\n"
              << std::flush;
  };
  while (!stop->requested()) {
    if (args.frames > 0 && recorder.framesRecorded() >= args.frames) break;
    if (args.duration_s > 0 && elapsed_s() >= args.duration_s) break;
    const models::DeviceStatus status = camera->grab(frame);
    if (status == models::DeviceStatus::kNoData) continue;
    if (status != models::DeviceStatus::kOk) {
      failure = camera->lastError();
      break;
    }
    if (selector) {
      const ViewVerdict verdict =
          selector->consider(calibration::detectTarget(frame.left, *target),
                             calibration::detectTarget(frame.right, *target));
      if (!isKept(verdict)) {
        progress();
        continue;
      }
    }
    record.stamp_s = frame.stamp_s;
    const datasets::RecordStatus recorded = recorder.record(frame, record);
    if (recorded == datasets::RecordStatus::kFailed) {
      failure = "writing " + args.out + ": " + recorder.lastError();
      break;
    }
    if (recorded == datasets::RecordStatus::kRejected) {
      std::cerr << "linework capture: frame skipped: " << recorder.lastError() << "\n";
      continue;
    }
    if (recorder.framesRecorded() == 1) first_stamp_s = frame.stamp_s;
    last_stamp_s = frame.stamp_s;
    progress();
  }
  const bool stopped_by_signal = stop->requested();
  stop.reset();

  const bool closed = recorder.close();
  const std::int64_t n = recorder.framesRecorded();
  const double span_s = n > 1 ? last_stamp_s - first_stamp_s : 0.0;
  std::cout << "linework capture: " << n << " pairs in " << models::fixedText(elapsed_s(), 2)
            << " s (stamps span " << models::fixedText(span_s, 3) << " s"
            << (n > 1 ? ", " + models::fixedText((n - 1) / span_s, 2) + " pairs/s" : "")
            << "), paired " << camera->counts().paired << ", " << countsText(camera->counts())
            << (stopped_by_signal ? "; stopped by a signal" : "") << "\n";
  if (selector) {
    std::cout << "target " << target->describe() << ": kept " << selector->kept() << " of "
              << selector->seen() << " pairs (seen left " << selector->seenLeft() << ", right "
              << selector->seenRight() << ", both " << selector->seenBoth() << ")\n"
              << coverageSummary(*selector) << std::flush;
  }
  if (!closed) {
    std::cerr << "linework capture: closing " << args.out << ": " << recorder.lastError() << "\n";
    return 1;
  }
  if (!failure.empty()) {
    std::cerr << "linework capture: " << failure << " (the " << n << " pairs captured are in "
              << args.out << ")\n";
    return 1;
  }
  if (selector && selector->seenBoth() == 0) {
    std::cerr << "linework capture: the target (" << target->describe()
              << ") was not seen in both images of any of the " << selector->seen()
              << " pairs (left " << selector->seenLeft() << ", right " << selector->seenRight()
              << "): no views kept\n";
    return 1;
  }
  return 0;
}

}  // namespace

void addCaptureCommand(CLI::App& app, CommandSet& commands) {
  auto a = std::make_shared<CaptureArgs>();
  CLI::App* capture = app.add_subcommand(
      "capture", "Record a live stereo pair (Aravis or V4L2 cameras) into a dataset");
  capture
      ->add_option("--cameras", a->cameras, "Camera config (e.g. cameras/config/fake_stereo.yaml)")
      ->required();
  capture->add_option("--out", a->out, "Dataset folder to write")->required();
  CLI::Option* frames =
      capture->add_option("--frames", a->frames, "Stop after N pairs")->check(CLI::PositiveNumber);
  capture->add_option("--duration", a->duration_s, "Stop after S seconds")
      ->check(CLI::PositiveNumber)
      ->excludes(frames);
  capture->add_flag("--overwrite", a->overwrite, "Replace a dataset in --out");
  capture->add_option("--target", a->target,
                      "Calibration target (e.g. chessboard:9x6:0.03): record only pairs where "
                      "both images show it and that add coverage or a new board pose");
  commands.add(capture, [a] { return runCapture(*a); });
}

}  // namespace linework::apps
