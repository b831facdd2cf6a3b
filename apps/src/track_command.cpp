// `linework track`: model-based frame overlay tracking of an image sequence
// (vision::ModelTracker), mono or stereo.
//
//   linework track --images PATTERN [--right-images PATTERN --calib stereo.yaml]
//                  [--intrinsics fx,fy,cx,cy | --camera FILE] --model FILE.cao
//                  [--config FILE.xml] [--features edge,klt,depth] --init-pose FILE
//                  --first N --last M --out poses.csv [--overlay DIR] [--init-cloud]
//
// PATTERN is printf-style with one integer conversion (Images/Image_%04d.pgm). The
// init-pose file holds a 4x4 row-major T_cam_obj in metres (models::parseMatrixText).
// poses.csv: header `frame,tx,ty,tz,qx,qy,qz,qw,status`, one line per frame, T_cam_obj
// of the (left) camera in metres and a unit quaternion, status as vision::toString.
// On a loss the tracker re-initialises from the last good pose (else the init pose).
// --init-cloud (stereo): the first frame's pose, and every re-initialisation, is first
// registered to the pair's stereo point cloud from that pose (vision/cloud_registration.hpp:
// SGBM, point-to-plane ICP keeping the pose along directions the cloud does not fix); when
// the registration refuses, the reason is printed and the pose itself is used.
// Every image is checked to exist before tracking starts, so a missing one is reported
// (exit 2) before anything is written. Exit 0 when every frame is tracked, 1 otherwise.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/import.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>
#include <linework/models/pose.hpp>
#include <linework/vision/cloud_registration.hpp>
#include <linework/vision/overlay.hpp>
#include <linework/vision/tracker.hpp>

#include "command_set.hpp"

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
  int first = 0;
  int last = -1;
  std::string out;
  std::string overlay;
  bool init_cloud = false;
};

std::string framePath(const std::string& pattern, int frame) {
  // Exactly one integer conversion, checked by the caller through the two samples.
  char buf[4096];
  const int n = std::snprintf(buf, sizeof buf, pattern.c_str(), frame);
  if (n < 0 || n >= static_cast<int>(sizeof buf)) {
    throw std::invalid_argument("--images: cannot format the pattern '" + pattern + "'");
  }
  return buf;
}

int runTrack(const TrackArgs& args) {
  datasets::checkFramePattern(args.images, "--images");
  const bool stereo = !args.right_images.empty();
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

  // The initial pose.
  std::ifstream pose_in(args.init_pose);
  if (!pose_in) throw models::ParseError({args.init_pose, 0, 0}, "cannot open the init-pose file");
  std::stringstream pose_text;
  pose_text << pose_in.rdbuf();
  const Eigen::Isometry3d T_cam_obj_init = models::parseMatrixText(pose_text.str(), args.init_pose);

  vision::TrackerOptions options;
  options.features = vision::parseTrackerFeatures(args.features);
  options.config_xml = args.config;
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);

  const models::Image first_image = vision::readImageFile(framePath(args.images, args.first));
  std::optional<models::StereoRig> rig;
  std::optional<models::PinholeCamera> camera;
  if (!args.calib.empty()) {
    rig = calibration::readStereoCalibration(args.calib).rig;
    camera = rig->left;
  } else if (!args.camera.empty()) {
    camera = calibration::readStereoCalibration(args.camera).rig.left;
  } else if (!args.intrinsics.empty()) {
    double v[4];
    char tail = 0;
    if (std::sscanf(args.intrinsics.c_str(), "%lf,%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &v[3],
                    &tail) != 4) {
      throw std::invalid_argument("--intrinsics must be fx,fy,cx,cy (pixels), got '" +
                                  args.intrinsics + "'");
    }
    camera = models::PinholeCamera(first_image.width, first_image.height, v[0], v[1], v[2], v[3]);
  } else {
    throw std::invalid_argument("give the camera: --calib, --camera or --intrinsics");
  }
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
  const bool tty = isatty(fileno(stderr));
  for (int k = args.first; k <= args.last; ++k) {
    models::StereoFrame frame;
    frame.index = k;
    frame.left = k == args.first ? first_image : vision::readImageFile(framePath(args.images, k));
    if (stereo) frame.right = vision::readImageFile(framePath(args.right_images, k));
    vision::TrackedPose pose;
    if (k == args.first) {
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
    if (!args.overlay.empty()) {
      models::Image image = frame.left;
      vision::OverlayOptions overlay;
      if (pose.status != vision::TrackStatus::kOk) overlay.colour_rgb = {255, 0, 0};
      vision::drawWireframe(image, *camera, cao, pose.T_frame_obj, overlay);
      char name[64];
      std::snprintf(name, sizeof name, "overlay_%06d.png", k);
      vision::writePng((std::filesystem::path(args.overlay) / name).string(), image);
    }
    if (tty) {
      std::fprintf(stderr, "\rtracking frame %d of %d-%d (%d ok)", k, args.first, args.last, ok);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  const std::string temp = args.out + ".tmp";
  {
    std::ofstream file(temp);
    file << csv.str();
    if (!file) throw std::runtime_error(args.out + ": cannot write");
  }
  std::filesystem::rename(temp, args.out);
  std::cout << "tracked " << ok << " of " << total << " frames (" << (stereo ? "stereo" : "mono")
            << ", " << vision::trackerFeaturesName(options.features) << ") -> " << args.out << "\n";
  return ok == total ? 0 : 1;
}

}  // namespace

void addTrackCommand(CLI::App& app, CommandSet& commands) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* track = app.add_subcommand(
      "track", "Model-based frame overlay tracking (ViSP) of an image sequence, mono or stereo");
  track->add_option("--images", args->images, "Left/mono images, printf pattern (Image_%04d.pgm)")
      ->required();
  track->add_option("--right-images", args->right_images, "Right images pattern (stereo)");
  track->add_option("--calib", args->calib, "Stereo calibration (OpenCV FileStorage)");
  track->add_option("--intrinsics", args->intrinsics, "Mono pinhole fx,fy,cx,cy (px)");
  track->add_option("--camera", args->camera,
                    "Mono camera from a calibration file (its left camera)");
  track->add_option("--model", args->model, "Tracker model (ViSP .cao)")->required();
  track->add_option("--config", args->config, "ViSP tracker XML settings");
  track->add_option("--features", args->features, "edge, klt, depth (comma separated)")
      ->capture_default_str();
  track
      ->add_option("--init-pose", args->init_pose, "4x4 row-major T_cam_obj (m) of the first frame")
      ->required();
  track->add_option("--first", args->first, "First frame number")->required();
  track->add_option("--last", args->last, "Last frame number")->required();
  track->add_option("--out", args->out, "poses.csv to write")->required();
  track->add_option("--overlay", args->overlay, "Folder for overlay PNGs (wireframe on image)");
  track->add_flag("--init-cloud", args->init_cloud,
                  "Stereo: register the model to the stereo point cloud (SGBM + ICP) from the "
                  "init pose, and on each re-initialisation");
  commands.add(track, [args] { return runTrack(*args); });
}

}  // namespace linework::apps
