// `linework track`: model-based frame overlay tracking of an image sequence
// (vision::ModelTracker), mono or stereo.
//
//   linework track --images PATTERN [--right-images PATTERN --calib stereo.yaml]
//                  [--intrinsics fx,fy,cx,cy | --camera FILE] --model FILE.cao
//                  [--config FILE.xml] [--features edge,klt,depth]
//                  (--init-pose FILE | --init-points FILE.init --init-pixels "u,v u,v ...")
//                  --first N --last M --out poses.csv [--overlay DIR] [--init-cloud]
//   linework track --cameras CONFIG [--frames N] --model FILE.cao [--config FILE.xml]
//                  [--features ...] (--init-pose FILE | --init-points ...) --out poses.csv
//                  [--overlay DIR] [--init-cloud]
//
// --cameras: the live frames of a camera config (cameras/camera_config.hpp, e.g.
// cameras/config/fake_stereo.yaml) instead of an image sequence, for N frames (--frames)
// or until Ctrl-C / SIGTERM (poses.csv is still written). Stereo with the pair's rig
// (LiveStereoCamera::rig(), from the config's calibration) when that rig has a baseline,
// else mono on the left camera. The first frame grabbed starts from the init pose; the
// frame column is the pair's index (counted from 0 when the camera opened). A camera fault
// ends the run: "linework track: left camera 'ID': ..." on stderr, poses.csv holds the
// frames tracked before, exit 1. --cameras excludes --images, --right-images, --calib,
// --camera, --intrinsics, --first and --last.
//
// PATTERN is printf-style with one integer conversion (Images/Image_%04d.pgm). The
// init-pose file holds T_cam_obj: a 4x4 row-major matrix in metres, or ViSP's .0.pos pose
// vector tx ty tz tux tuy tuz (models::readPoseFile). Or the pose comes from a ViSP .init
// file's model points and the pixels where they are in the first image (ViSP's clicked
// initialisation without its window; vision/clicked_pose.hpp).
// poses.csv: header `frame,tx,ty,tz,qx,qy,qz,qw,status`, one line per frame, T_cam_obj
// of the (left) camera in metres and a unit quaternion, status as vision::toString.
// On a loss the tracker re-initialises from the last good pose (else the init pose).
// --init-cloud (stereo): the first frame's pose, and every re-initialisation, is first
// registered to the pair's stereo point cloud from that pose (vision/cloud_registration.hpp:
// SGBM, point-to-plane ICP keeping the pose along directions the cloud does not fix); when
// the registration refuses, the reason is printed and the pose itself is used.
// Every image is checked to exist before tracking starts, so a missing one is reported
// (exit 2) before anything is written. Exit 0 when every frame is tracked, 1 otherwise (or
// when no frame came). The last line: "tracked OK of N frames (stereo|mono, FEATURES)[ from
// cameras CONFIG] -> OUT[; not tracked: N1 STATUS1, ...][; stopped by a signal]".
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/cameras/camera_config.hpp>
#include <linework/cameras/live_stereo_camera.hpp>
#include <linework/datasets/import.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>
#include <linework/models/pose.hpp>
#include <linework/vision/clicked_pose.hpp>
#include <linework/vision/cloud_registration.hpp>
#include <linework/vision/overlay.hpp>
#include <linework/vision/tracker.hpp>

#include "cli_inputs.hpp"
#include "command_set.hpp"
#include "frame_source.hpp"
#include "output_folders.hpp"
#include "stop_signal.hpp"

namespace linework::apps {

namespace {

struct TrackArgs {
  std::string images;
  std::string right_images;
  std::string calib;
  std::string intrinsics;
  std::string camera;
  std::string model;
  std::string config;
  std::string features = "edge,klt";
  std::string init_pose;
  std::string init_points;  ///< ViSP .init file (with init_pixels)
  std::string init_pixels;  ///< "u,v u,v ..." where the .init points were seen in frame `first`
  int first = 0;
  int last = -1;
  std::string out;
  std::string overlay;
  bool init_cloud = false;
  std::string cameras;      ///< Camera config: live frames instead of --images.
  std::int64_t frames = 0;  ///< --cameras: stop after N frames (0: until Ctrl-C).
  bool first_given = false, last_given = false;
};

/// "u,v u,v ..." (or separated by ';') -> pixels.
std::vector<Eigen::Vector2d> parsePixelList(const std::string& text) {
  std::vector<Eigen::Vector2d> out;
  std::string item;
  std::istringstream in(text);
  while (in >> item) {
    std::istringstream parts(item);
    for (std::string one; std::getline(parts, one, ';');) {
      if (one.empty()) continue;
      double u = 0, v = 0;
      char comma = 0, extra = 0;
      if (std::sscanf(one.c_str(), "%lf%c%lf%c", &u, &comma, &v, &extra) != 3 || comma != ',' ||
          !std::isfinite(u) || !std::isfinite(v)) {
        throw std::invalid_argument("--init-pixels: '" + one +
                                    "' is not a pixel u,v (give \"u1,v1 u2,v2 ...\")");
      }
      out.emplace_back(u, v);
    }
  }
  return out;
}

/// The first frame's T_cam_obj: from --init-pose, or from the .init points and the
/// pixels where they were seen (clicked initialisation).
Eigen::Isometry3d initialPose(const TrackArgs& args, const models::PinholeCamera& camera) {
  if (!args.init_pose.empty()) return models::readPoseFile(args.init_pose);
  const auto points = vision::readInitPoints(args.init_points);
  const vision::ClickedPose p =
      vision::poseFromClickedPoints(camera, points, parsePixelList(args.init_pixels));
  if (p.pose.status != vision::TrackStatus::kOk) {
    throw std::invalid_argument("--init-points " + args.init_points +
                                " with --init-pixels: " + p.message);
  }
  std::cout << "initial pose from " << points.size() << " clicked points, RMS "
            << p.pose.residual_px << " px\n";
  return p.pose.T_frame_obj;
}

std::string framePath(const std::string& pattern, int frame) {
  // Exactly one integer conversion, checked by the caller through the two samples.
  char buf[4096];
  const int n = std::snprintf(buf, sizeof buf, pattern.c_str(), frame);
  if (n < 0 || n >= static_cast<int>(sizeof buf)) {
    throw std::invalid_argument("--images: cannot format the pattern '" + pattern + "'");
  }
  return buf;
}

/// The image sequence of --images (and --right-images): frames first..last, every image
/// checked to exist before anything runs.
FrameSource imageSource(const TrackArgs& args, bool stereo, const models::Image& first_image) {
  auto k = std::make_shared<int>(args.first);
  FrameSource source;
  source.next = [&args, stereo, first_image, k](models::StereoFrame& frame) {
    if (*k > args.last) return models::DeviceStatus::kNoData;
    frame = models::StereoFrame{};
    frame.index = *k;
    frame.left = *k == args.first ? first_image : vision::readImageFile(framePath(args.images, *k));
    if (stereo) frame.right = vision::readImageFile(framePath(args.right_images, *k));
    ++*k;
    return models::DeviceStatus::kOk;
  };
  return source;
}

void checkImageArgs(const TrackArgs& args, bool stereo) {
  datasets::checkFramePattern(args.images, "--images");
  if (stereo) {
    datasets::checkFramePattern(args.right_images, "--right-images");
    if (args.calib.empty()) throw std::invalid_argument("--right-images needs --calib stereo.yaml");
  }
  if (!args.intrinsics.empty() && !args.camera.empty()) {
    throw std::invalid_argument("give --intrinsics or --camera, not both");
  }
  if (args.init_cloud && !stereo) {
    throw std::invalid_argument("--init-cloud needs a stereo pair (--right-images, --calib)");
  }
  if (args.first < 0 || args.last < args.first) {
    throw std::invalid_argument("--first and --last must satisfy 0 <= first <= last (got " +
                                std::to_string(args.first) + ", " + std::to_string(args.last) +
                                ")");
  }
  // Every image must exist before anything runs.
  for (int k = args.first; k <= args.last; ++k) {
    for (const std::string* pattern : {&args.images, &args.right_images}) {
      if (pattern->empty()) continue;
      const std::string path = framePath(*pattern, k);
      if (!std::filesystem::is_regular_file(path)) {
        throw std::invalid_argument(
            "frame " + std::to_string(k) + ": image '" + path + "' is missing (" +
            (pattern == &args.images ? "--images" : "--right-images") + " " + *pattern + ")");
      }
    }
  }
}

/// "; not tracked: 29 lost, 1 not_initialised" (statuses other than ok, by count); "" when
/// every frame was tracked.
std::string notTrackedText(const std::map<std::string, int>& counts) {
  std::string out;
  for (const auto& [status, n] : counts) {
    if (status == vision::toString(vision::TrackStatus::kOk)) continue;
    out += (out.empty() ? "; not tracked: " : ", ") + std::to_string(n) + " " + status;
  }
  return out;
}

int runTrack(const TrackArgs& args) {
  const bool live = !args.cameras.empty();
  checkCreatableOutputPath(args.out, "--out");
  if (!live && args.images.empty()) {
    throw std::invalid_argument(
        "give the frames: --images PATTERN with --first and --last, or --cameras CONFIG");
  }
  if (!live && (args.first_given != args.last_given || !args.first_given)) {
    throw std::invalid_argument("--images needs --first and --last");
  }
  if (args.init_pose.empty() == args.init_points.empty()) {
    throw std::invalid_argument(
        "give the first frame's pose: --init-pose FILE, or --init-points "
        "FILE.init with --init-pixels");
  }
  if (args.init_points.empty() != args.init_pixels.empty()) {
    throw std::invalid_argument("--init-points and --init-pixels go together");
  }

  vision::TrackerOptions options;
  options.features = vision::parseTrackerFeatures(args.features);
  options.config_xml = args.config;
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);

  // The camera(s) and the frame source.
  bool stereo = !args.right_images.empty();
  std::optional<models::StereoRig> rig;
  std::optional<models::PinholeCamera> camera;
  std::unique_ptr<cameras::LiveStereoCamera> live_camera;
  std::optional<StopOnSignal> stop;
  FrameSource source;
  if (live) {
    live_camera = cameras::openStereoCamera(cameras::readCameraConfig(args.cameras));
    rig = live_camera->rig();
    camera = rig->left;
    stereo = rig->baselineMetres() > 0;
    if (args.init_cloud && !stereo) {
      throw std::invalid_argument("--init-cloud needs a stereo pair: the calibration of " +
                                  args.cameras + " has no baseline");
    }
    stop.emplace();
    source = liveFrameSource(*live_camera, *stop, args.frames, args.cameras);
    std::cout << "linework track: " << live_camera->description() << " ("
              << (stereo ? "stereo" : "mono, left camera") << ")\n"
              << std::flush;
  } else {
    checkImageArgs(args, stereo);
    const models::Image first_image = vision::readImageFile(framePath(args.images, args.first));
    if (!args.calib.empty()) {
      rig = calibration::readStereoCalibration(args.calib).rig;
      camera = rig->left;
    } else if (!args.camera.empty()) {
      camera = calibration::readStereoCalibration(args.camera).rig.left;
    } else if (!args.intrinsics.empty()) {
      const auto v = parseIntrinsics(args.intrinsics, "--intrinsics");
      camera = models::PinholeCamera(first_image.width, first_image.height, v[0], v[1], v[2], v[3]);
    } else {
      throw std::invalid_argument("give the camera: --calib, --camera or --intrinsics");
    }
    source = imageSource(args, stereo, first_image);
  }
  const Eigen::Isometry3d T_cam_obj_init = initialPose(args, *camera);
  const models::CaoModel cao = models::readCao(args.model);

  std::optional<vision::ModelTracker> tracker;
  if (stereo) {
    tracker.emplace(*rig, args.model, options);
  } else {
    tracker.emplace(*camera, args.model, options);
  }
  tracker->setPosePrior([&](const models::Image&, const std::optional<Eigen::Isometry3d>& last) {
    return std::optional<Eigen::Isometry3d>(last ? *last : T_cam_obj_init);
  });
  // --init-cloud: the pose registered to the stereo cloud, else the pose itself.
  const vision::SurfaceSamples surface =
      args.init_cloud ? vision::sampleSurface(cao, 0.005) : vision::SurfaceSamples{};
  const auto registered = [&](const models::StereoFrame& frame, const Eigen::Isometry3d& start) {
    const auto r = vision::registerModelToStereo(*rig, frame, surface, start);
    std::cerr << "frame " << frame.index << ": " << r.cloud.report() << "; " << r.summary.report()
              << (r.ok() ? "" : " (using the pose itself)") << "\n";
    return r.ok() ? r.summary.T_cam_obj : start;
  };
  if (args.init_cloud) {
    tracker->setStereoPosePrior(
        [&](const models::StereoFrame& frame, const std::optional<Eigen::Isometry3d>& last) {
          return std::optional<Eigen::Isometry3d>(registered(frame, last ? *last : T_cam_obj_init));
        });
  }
  if (!args.overlay.empty()) std::filesystem::create_directories(args.overlay);

  std::ostringstream csv;
  csv << "frame,tx,ty,tz,qx,qy,qz,qw,status\n";
  csv.precision(12);
  int ok = 0, total = 0;
  std::map<std::string, int> status_counts;
  const bool tty = isatty(fileno(stderr));
  models::StereoFrame frame;
  models::DeviceStatus grabbed = models::DeviceStatus::kOk;
  while ((grabbed = source.next(frame)) == models::DeviceStatus::kOk) {
    const std::int64_t k = frame.index;
    vision::TrackedPose pose;
    if (total == 0) {
      pose = stereo
                 ? tracker->initFromPose(
                       frame, args.init_cloud ? registered(frame, T_cam_obj_init) : T_cam_obj_init)
                 : tracker->initFromPose(frame.left, T_cam_obj_init);
    } else {
      pose = stereo ? tracker->track(frame) : tracker->track(frame.left);
    }
    if (pose.status == vision::TrackStatus::kInvalidInput) {
      throw std::invalid_argument("frame " + std::to_string(k) + ": " +
                                  tracker->diagnostics().message);
    }
    const Eigen::Vector3d t = pose.T_frame_obj.translation();
    const Eigen::Quaterniond q(pose.T_frame_obj.linear());
    csv << k << ',' << t.x() << ',' << t.y() << ',' << t.z() << ',' << q.x() << ',' << q.y() << ','
        << q.z() << ',' << q.w() << ',' << vision::toString(pose.status) << '\n';
    ++total;
    ok += pose.status == vision::TrackStatus::kOk;
    ++status_counts[std::string(vision::toString(pose.status))];
    if (!args.overlay.empty()) {
      models::Image image = frame.left;
      vision::OverlayOptions overlay;
      if (pose.status != vision::TrackStatus::kOk) overlay.colour_rgb = {255, 0, 0};
      vision::drawWireframe(image, *camera, cao, pose.T_frame_obj, overlay);
      char name[64];
      std::snprintf(name, sizeof name, "overlay_%06lld.png", static_cast<long long>(k));
      vision::writePng((std::filesystem::path(args.overlay) / name).string(), image);
    }
    if (tty && live) {
      std::fprintf(stderr, "\rtracking frame %lld (%d ok)", static_cast<long long>(k), ok);
    } else if (tty) {
      std::fprintf(stderr, "\rtracking frame %lld of %d-%d (%d ok)", static_cast<long long>(k),
                   args.first, args.last, ok);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  const bool stopped_by_signal = stop && stop->requested();
  stop.reset();
  createOutputFolders(args.out);
  writeFileAtomically(args.out, csv.str());
  if (grabbed == models::DeviceStatus::kFault) {
    std::cerr << "linework track: " << live_camera->lastError() << " (the " << total
              << " frames tracked before are in " << args.out << ")\n";
  }
  std::cout << "tracked " << ok << " of " << total << " frames (" << (stereo ? "stereo" : "mono")
            << ", " << vision::trackerFeaturesName(options.features) << ")" << source.name << " -> "
            << args.out << notTrackedText(status_counts)
            << (stopped_by_signal ? "; stopped by a signal" : "") << "\n";
  return ok == total && total > 0 && grabbed != models::DeviceStatus::kFault ? 0 : 1;
}

}  // namespace

void addTrackCommand(CLI::App& app, CommandSet& commands) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* track = app.add_subcommand(
      "track", "Model-based frame overlay tracking (ViSP) of an image sequence, mono or stereo");
  CLI::Option* images = track->add_option("--images", args->images,
                                          "Left/mono images, printf pattern (Image_%04d.pgm)");
  track->add_option("--right-images", args->right_images, "Right images pattern (stereo)");
  track->add_option("--calib", args->calib, "Stereo calibration (OpenCV FileStorage)");
  track->add_option("--intrinsics", args->intrinsics, "Mono pinhole fx,fy,cx,cy (px)");
  track->add_option("--camera", args->camera,
                    "Mono camera from a calibration file (its left camera)");
  track->add_option("--model", args->model, "Tracker model (ViSP .cao)")->required();
  track->add_option("--config", args->config, "ViSP tracker XML settings");
  track->add_option("--features", args->features, "edge, klt, depth (comma separated)")
      ->capture_default_str();
  track->add_option("--init-pose", args->init_pose,
                    "T_cam_obj of the first frame: 4x4 row-major (m) or a ViSP .0.pos pose vector");
  track->add_option("--init-points", args->init_points,
                    "Instead of --init-pose: a ViSP .init file of model points (m) ...");
  track->add_option("--init-pixels", args->init_pixels,
                    "... and the pixels where they are in the first image, \"u1,v1 u2,v2 ...\"");
  CLI::Option* first = track->add_option("--first", args->first, "First frame number (--images)");
  CLI::Option* last = track->add_option("--last", args->last, "Last frame number (--images)");
  track->add_option("--out", args->out, "poses.csv to write")->required();
  track->add_option("--overlay", args->overlay, "Folder for overlay PNGs (wireframe on image)");
  track->add_flag("--init-cloud", args->init_cloud,
                  "Stereo: register the model to the stereo point cloud (SGBM + ICP) from the "
                  "init pose, and on each re-initialisation");
  CLI::Option* cameras =
      track->add_option("--cameras", args->cameras,
                        "Instead of --images: track the live frames of a camera config (e.g. "
                        "cameras/config/fake_stereo.yaml), stereo when its rig has a baseline");
  cameras->excludes(images)->excludes(first)->excludes(last);
  for (const char* name : {"--right-images", "--calib", "--intrinsics", "--camera"})
    cameras->excludes(track->get_option(name));
  track->add_option("--frames", args->frames, "--cameras: stop after N frames (default: Ctrl-C)")
      ->check(CLI::PositiveNumber)
      ->needs(cameras);
  commands.add(track, [args, first, last] {
    args->first_given = first->count() > 0;
    args->last_given = last->count() > 0;
    return runTrack(*args);
  });
}

}  // namespace linework::apps
