// `linework replay`: feeds a recorded or synthetic dataset through the vision system as
// if live, and writes its estimates into a run folder (datasets/estimates.hpp).
//
//   linework replay DIR --out RUN_DIR [--rate 1|max|X] [--from N] [--to M]
//                   [--object NAME [--scene ENV] | --model FILE.cao [--object NAME]]
//                   [--init-pose FILE] [--mono] [--features edge,klt] [--config XML]
//                   [--find FEATURE [--find-once]] [--overlay] [--overwrite]
//
// This uses the vision module's public API directly (vision::ModelTracker as `linework
// track` does, vision::findHole as `linework find` does), in one thread, frame after
// frame; it does not go through the Vision system agent on the bus.
//
// Tracking (with --object or --model): the model is FILE.cao, or the Environment DB's
// assembly model of the object (vision::assemblyTrackerModel: the object with what is
// mounted on it), written to RUN_DIR/model.cao. Stereo when the dataset has right
// images and a calibration (unless --mono); mono uses the calibration's left camera or
// the dataset's `camera` intrinsics. The first frame is initialised from --init-pose (a
// 4x4 row-major T_cam_obj in m, or a ViSP .0.pos pose vector) or else from the ground
// truth of frame --from:
// T_cam_obj = inverse(T_world_<camera>) T_world_<object> (the "prior" a live run gets
// from the Environment DB and the kinematics, here exact). On a loss the tracker
// re-initialises from its last good pose, never from the ground truth.
//
// Find (with --find FEATURE, stereo only): every frame (or the first only with
// --find-once) the hole is measured with vision::findHole. When the tracked object owns
// the feature, the tracked pose predicts where the hole is (findHole's object_pose);
// otherwise the prediction comes from the Environment DB and T_world_left, taken from
// the dataset's ground-truth camera pose (which only steers the search window).
//
// Pacing: --rate 1 waits so that frame k is processed no earlier than its stamp after
// the first (real time); --rate X runs X times faster; --rate max does not wait.
//
// Outputs (RUN_DIR): poses.csv (the columns of `linework track`: frame,tx,ty,tz,qx,qy,
// qz,qw,status, T_cam_obj of the left camera; frame = the dataset's frame index),
// points.csv (Find centres in left_camera with covariance), run.yaml (what ran, wall
// and CPU time of the frame loop, frames/s and the real-time factor), RUN_DIR/overlay/ with
// --overlay. Exit 0 when every frame was tracked / found, 1 otherwise, 2 for bad input.
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>
#include <linework/models/pose.hpp>
#include <linework/vision/find.hpp>
#include <linework/vision/overlay.hpp>
#include <linework/vision/tracker.hpp>
#include <linework/vision/tracker_model.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"

namespace linework::apps {

namespace {

namespace fs = std::filesystem;

double processCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct ReplayArgs {
  std::string dataset;
  std::string out;
  std::string rate = "max";
  std::int64_t from = 0;
  std::int64_t to = -1;
  std::string object;
  std::string scene;
  std::string model;
  std::string init_pose;
  std::string camera_name = "stereo_left";
  bool mono = false;
  std::string features = "edge,klt";
  std::string config;
  std::string find;
  bool find_once = false;
  bool overlay = false;
  bool overwrite = false;
};

double parseRate(const std::string& text) {
  if (text == "max") return 0.0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(v > 0) || !std::isfinite(v)) {
    throw std::invalid_argument("--rate must be max or a speed factor > 0 (1 = real time), got '" +
                                text + "'");
  }
  return v;
}

int runReplay(const ReplayArgs& args) {
  const double speed = parseRate(args.rate);
  const datasets::Dataset ds = datasets::Dataset::open(args.dataset);
  if (ds.size() == 0) throw std::invalid_argument(args.dataset + ": the dataset has no frames");
  const std::int64_t last = args.to < 0 ? ds.size() - 1 : args.to;
  if (args.from < 0 || last < args.from || last >= ds.size()) {
    throw std::invalid_argument("--from and --to must satisfy 0 <= from <= to < " +
                                std::to_string(ds.size()) + " (got " + std::to_string(args.from) +
                                ", " + std::to_string(last) + ")");
  }
  const bool track = !args.object.empty() || !args.model.empty();
  if (!track && args.find.empty()) {
    throw std::invalid_argument(
        "nothing to replay: give --object NAME or --model FILE.cao (tracking) and/or --find "
        "FEATURE");
  }
  if (!args.init_pose.empty() && !track) {
    throw std::invalid_argument("--init-pose needs tracking (--object or --model)");
  }

  // Cameras.
  std::optional<models::StereoRig> rig;
  std::optional<models::PinholeCamera> camera;
  if (!ds.info().calibration_file.empty()) {
    rig = calibration::readStereoCalibration(ds.calibrationPath()).rig;
    camera = rig->left;
  } else if (ds.info().left_intrinsics_px) {
    const auto& k = *ds.info().left_intrinsics_px;
    camera = models::PinholeCamera(ds.info().width_px, ds.info().height_px, k[0], k[1], k[2], k[3]);
  } else {
    throw models::ParseError({args.dataset + "/dataset.yaml", 0, 0},
                             "the dataset has neither a calibration nor camera intrinsics");
  }
  const bool stereo = !args.mono && ds.info().has_right && rig.has_value();
  if (!args.find.empty() && !(ds.info().has_right && rig)) {
    throw std::invalid_argument("--find needs a stereo dataset with a calibration");
  }

  std::optional<models::Environment> scene;
  const std::string scene_file =
      args.scene.empty() ? dataFile("models/scenes/pole_crossarm/environment.yaml") : args.scene;
  if ((track && args.model.empty()) || !args.find.empty()) {
    scene = models::Environment::load(scene_file);
  }

  if (!args.overwrite && (fs::exists(fs::path(args.out) / "run.yaml") ||
                          fs::exists(fs::path(args.out) / "poses.csv"))) {
    throw std::invalid_argument(args.out + ": already holds estimates (give --overwrite)");
  }

  // Tracker.
  std::string object = args.object;
  std::string model_file = args.model;
  std::optional<models::CaoModel> cao;
  std::optional<vision::ModelTracker> tracker;
  vision::TrackerOptions options;
  if (track) {
    if (model_file.empty()) {
      if (!scene->findObject(object)) {
        throw std::invalid_argument("--object: '" + object + "' is not an object of " + scene_file);
      }
      fs::create_directories(args.out);
      model_file = (fs::path(args.out) / "model.cao").string();
      models::writeCao(model_file, vision::assemblyTrackerModel(*scene, object));
    } else if (object.empty()) {
      object = fs::path(model_file).stem().string();
    }
    cao = models::readCao(model_file);
    options.features = vision::parseTrackerFeatures(args.features);
    options.config_xml = args.config;
    std::string why;
    if (!options.isValid(&why)) throw std::invalid_argument(why);
    if (stereo)
      tracker.emplace(*rig, model_file, options);
    else
      tracker.emplace(*camera, model_file, options);
  }
  Eigen::Isometry3d T_cam_obj_init = Eigen::Isometry3d::Identity();
  if (track) {
    if (!args.init_pose.empty()) {
      T_cam_obj_init = models::readPoseFile(args.init_pose);
    } else {
      const auto T_world_cam = ds.groundTruthPose(args.from, args.camera_name);
      const auto T_world_obj = object == "world" ? std::optional(Eigen::Isometry3d::Identity())
                                                 : ds.groundTruthPose(args.from, object);
      if (!T_world_cam || !T_world_obj) {
        throw std::invalid_argument(
            "frame " + std::to_string(args.from) + ": no ground truth of '" +
            (!T_world_cam ? args.camera_name : object) +
            "' for the initial pose: give --init-pose FILE (T_cam_obj: 4x4 row-major in m, or a "
            "ViSP .0.pos)");
      }
      T_cam_obj_init = T_world_cam->inverse() * *T_world_obj;
    }
    tracker->setPosePrior([&](const models::Image&, const std::optional<Eigen::Isometry3d>& good) {
      return std::optional<Eigen::Isometry3d>(good ? *good : T_cam_obj_init);
    });
  }
  const models::Object* feature_owner = nullptr;
  if (!args.find.empty()) {
    if (!scene->findFeature(args.find, &feature_owner)) {
      throw std::invalid_argument("--find: '" + args.find + "' is not a feature of " + scene_file +
                                  " (holes: " + vision::holeNames(*scene) + ")");
    }
  }
  const bool find_uses_track = track && feature_owner && feature_owner->name == object;

  // Everything is checked: the run folder is written from here on.
  fs::create_directories(args.out);
  datasets::EstimatesWriter writer(args.out,
                                   {.extended_pose_columns = false, .overwrite = args.overwrite});
  const fs::path overlay_dir = fs::path(args.out) / "overlay";
  if (args.overlay) fs::create_directories(overlay_dir);

  const bool tty = isatty(fileno(stderr));
  int tracked_ok = 0, found_ok = 0, finds = 0, total = 0;
  const double stamp0 = ds.frame(args.from).stamp_s;
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = processCpuSeconds();
  for (std::int64_t k = args.from; k <= last; ++k) {
    if (speed > 0) {
      const auto due =
          wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                      std::chrono::duration<double>((ds.frame(k).stamp_s - stamp0) / speed));
      std::this_thread::sleep_until(due);
    }
    const models::StereoFrame frame = ds.loadFrame(k);
    ++total;
    std::optional<vision::TrackedPose> pose;
    if (track) {
      if (k == args.from) {
        pose = stereo ? tracker->initFromPose(frame, T_cam_obj_init)
                      : tracker->initFromPose(frame.left, T_cam_obj_init);
      } else {
        pose = stereo ? tracker->track(frame) : tracker->track(frame.left);
      }
      if (pose->status == vision::TrackStatus::kInvalidInput) {
        throw std::invalid_argument("frame " + std::to_string(k) + ": " +
                                    tracker->diagnostics().message);
      }
      datasets::PoseEstimate e;
      e.frame = k;
      e.object = object;
      e.T_ref_obj = pose->T_frame_obj;
      e.status = std::string(vision::toString(pose->status));
      e.residual_px = pose->residual_px;
      writer.addPose(e);
      tracked_ok += pose->status == vision::TrackStatus::kOk;
    }
    std::optional<vision::FindResult> found;
    if (!args.find.empty() && (!args.find_once || k == args.from)) {
      ++finds;
      const auto T_world_cam = ds.groundTruthPose(k, args.camera_name);
      if (!find_uses_track && !T_world_cam) {
        throw std::invalid_argument("frame " + std::to_string(k) +
                                    ": --find needs T_world_left: no " + "ground truth of '" +
                                    args.camera_name + "' (track the object that owns " +
                                    args.find + ")");
      }
      const bool use_pose = find_uses_track && pose && pose->status == vision::TrackStatus::kOk;
      found = vision::findHole(*rig, frame.left, frame.right, *scene, args.find,
                               T_world_cam.value_or(Eigen::Isometry3d::Identity()), {},
                               use_pose ? &*pose : nullptr);
      datasets::PointEstimate p;
      p.frame = k;
      p.name = args.find;
      p.ref = "left_camera";
      p.status = std::string(vision::toString(found->summary.status));
      if (found->ok()) {
        p.p_m = found->centre_left.p_m;
        p.covariance_m2 = found->centre_left.covariance_m2;
        ++found_ok;
      } else {
        p.p_m.setConstant(std::numeric_limits<double>::quiet_NaN());
      }
      writer.addPoint(p);
    }
    if (args.overlay) {
      models::Image image = vision::toRgb(frame.left);
      if (pose) {
        vision::OverlayOptions o;
        if (pose->status != vision::TrackStatus::kOk) o.colour_rgb = {255, 0, 0};
        vision::drawWireframe(image, *camera, *cao, pose->T_frame_obj, o);
      }
      if (found && found->ok()) {
        if (const auto px = camera->project(found->centre_left.p_m)) {
          const std::array<std::uint8_t, 3> c{255, 0, 255};
          vision::drawSegment(image, *px - Eigen::Vector2d(6, 0), *px + Eigen::Vector2d(6, 0), c);
          vision::drawSegment(image, *px - Eigen::Vector2d(0, 6), *px + Eigen::Vector2d(0, 6), c);
        }
      }
      char name[64];
      std::snprintf(name, sizeof name, "overlay_%06lld.png", static_cast<long long>(k));
      vision::writePng((overlay_dir / name).string(), image);
    }
    if (tty) {
      std::fprintf(stderr, "\rreplaying frame %lld of %lld-%lld", static_cast<long long>(k),
                   static_cast<long long>(args.from), static_cast<long long>(last));
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu_s = processCpuSeconds() - cpu0;

  datasets::RunInfo info;
  info.dataset = args.dataset;
  info.object = object;
  info.camera = args.camera_name;
  info.mode = track ? std::string(stereo ? "stereo " : "mono ") +
                          vision::trackerFeaturesName(options.features)
                    : std::string("find");
  if (!args.find.empty()) info.mode += track ? " + find " + args.find : " " + args.find;
  info.model = model_file;
  info.created_by = "linework replay --rate " + args.rate;
  info.first_frame = args.from;
  info.last_frame = last;
  info.frames = total;
  info.wall_time_s = wall_s;
  info.cpu_time_s = cpu_s;
  // Real time covers one frame period per frame: N * (span / (N - 1)).
  const double span = ds.frame(last).stamp_s - stamp0;
  info.dataset_duration_s = total > 1 ? span * total / (total - 1) : 0.0;
  info.frames_per_s = wall_s > 0 ? total / wall_s : 0.0;
  info.realtime_factor = wall_s > 0 ? info.dataset_duration_s / wall_s : 0.0;
  writer.close(info);

  std::printf(
      "replayed %d frames of %s (%s) in %.2f s: %.1f frames/s, %.2fx real time (cpu %.2f s)\n",
      total, args.dataset.c_str(), info.mode.c_str(), wall_s, info.frames_per_s,
      info.realtime_factor, cpu_s);
  if (track) std::printf("  tracked %d of %d frames\n", tracked_ok, total);
  if (!args.find.empty())
    std::printf("  found %s in %d of %d frames\n", args.find.c_str(), found_ok, finds);
  std::printf("  -> %s\n", args.out.c_str());
  return (track && tracked_ok != total) || found_ok != finds ? 1 : 0;
}

}  // namespace

void addReplayCommand(CLI::App& app, CommandSet& commands) {
  auto a = std::make_shared<ReplayArgs>();
  CLI::App* replay = app.add_subcommand(
      "replay", "Feed a dataset through the vision system (tracking, Find) as if live");
  replay->add_option("DIR", a->dataset, "Dataset folder")->required();
  replay->add_option("--out", a->out, "Run folder to write (poses.csv, points.csv, run.yaml)")
      ->required();
  replay->add_option("--rate", a->rate, "max, or a speed factor (1 = real time by the stamps)")
      ->capture_default_str();
  replay->add_option("--from", a->from, "First frame")->capture_default_str();
  replay->add_option("--to", a->to, "Last frame (-1: the last)")->capture_default_str();
  replay->add_option("--object", a->object,
                     "Object to track (its Environment DB assembly model) and its ground-truth "
                     "name");
  replay->add_option("--scene", a->scene, "Environment DB (default: the bundled pole_crossarm)");
  replay->add_option("--model", a->model, "Tracker model (ViSP .cao) instead of the DB's");
  replay->add_option("--init-pose", a->init_pose,
                     "T_cam_obj of the first frame: 4x4 row-major (m) or a ViSP .0.pos "
                     "pose vector (default: its ground truth)");
  replay->add_option("--camera-name", a->camera_name, "Ground-truth name of the left camera")
      ->capture_default_str();
  replay->add_flag("--mono", a->mono, "Track with the left camera only");
  replay->add_option("--features", a->features, "edge, klt, depth (comma separated)")
      ->capture_default_str();
  replay->add_option("--config", a->config, "ViSP tracker XML settings");
  replay->add_option("--find", a->find, "Find this hole feature (stereo)");
  replay->add_flag("--find-once", a->find_once, "Find on the first frame only");
  replay->add_flag("--overlay", a->overlay, "Write overlay PNGs into RUN_DIR/overlay");
  replay->add_flag("--overwrite", a->overwrite, "Replace the estimates in --out");
  commands.add(replay, [a] { return runReplay(*a); });
}

}  // namespace linework::apps
