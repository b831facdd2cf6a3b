// `linework replay`: feeds a recorded or synthetic dataset (or a live camera pair) through
// the vision system as if live, and writes its estimates into a run folder
// (datasets/estimates.hpp).
//
//   linework replay DIR --out RUN_DIR [--rate 1|max|X] [--from N] [--to M]
//                   [--object NAME [--scene ENV] | --model FILE.cao [--object NAME]]
//                   [--init-pose FILE] [--mono] [--features edge,klt] [--config XML]
//                   [--find FEATURE [--find-once]] [--overlay] [--overwrite]
//   linework replay --cameras CONFIG [--frames N] --out RUN_DIR --init-pose FILE ...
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
// Live (--cameras CONFIG, cameras/camera_config.hpp, instead of DIR): the pair's frames
// until --frames N (0: until Ctrl-C or SIGTERM, which end the run cleanly) or a camera
// fault (named on stderr, the run folder holds what was processed, exit 1). There is no
// ground truth live: tracking needs --init-pose, and Find needs the tracked object to own
// the feature; a frame whose pose is not ok gets the point status "no_pose" (nothing
// measured). --rate, --from and --to do not apply.
//
// Pacing: --rate 1 waits so that frame k is processed no earlier than its stamp after
// the first (real time); --rate X runs X times faster; --rate max does not wait.
//
// Outputs (RUN_DIR): poses.csv (the columns of `linework track`: frame,tx,ty,tz,qx,qy,
// qz,qw,status, T_cam_obj of the left camera; frame = the dataset's frame index or the
// live pair's index), points.csv (Find centres in left_camera with covariance), run.yaml
// (what ran, wall and CPU time of the frame loop, frames/s and the real-time factor; its
// dataset is "cameras:CONFIG" live), RUN_DIR/overlay/ with --overlay (each picture
// captioned with its frame number, the statuses and a legend: overlay_caption.hpp). Exit 0
// when every frame was tracked / found; 1 otherwise, and then the last line says why:
// "replay failed: 28 of 41 frames not tracked (the first, frame 13: lost, edge support
// ...)"; 2 for bad input.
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
#include <linework/cameras/camera_config.hpp>
#include <linework/cameras/live_stereo_camera.hpp>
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
#include "frame_source.hpp"
#include "output_folders.hpp"
#include "overlay_caption.hpp"
#include "stop_signal.hpp"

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
  std::string cameras;      ///< Camera config: live frames instead of DIR.
  std::int64_t frames = 0;  ///< --cameras: stop after N frames (0: until a stop signal).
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

  bool live() const { return !cameras.empty(); }
  bool tracks() const { return !object.empty() || !model.empty(); }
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

/// What the frames come from and the cameras that took them: a dataset's frames
/// first..last, or a live pair. Filled in place (the source refers to its members).
struct ReplayInput {
  std::optional<datasets::Dataset> dataset;
  std::unique_ptr<cameras::LiveStereoCamera> live_camera;
  std::unique_ptr<StopOnSignal> stop;
  std::optional<models::StereoRig> rig;
  std::optional<models::PinholeCamera> camera;  ///< The left camera.
  bool has_right = false;
  std::int64_t first = 0, last = -1;  ///< Dataset frames (live: 0, -1).
  FrameSource source;
  std::string label;  ///< run.yaml's dataset: DIR, or "cameras:CONFIG".

  /// The ground-truth pose of `name` at frame k; never any live.
  std::optional<Eigen::Isometry3d> truth(std::int64_t k, const std::string& name) const {
    return dataset ? dataset->groundTruthPose(k, name) : std::nullopt;
  }
};

/// The dataset's frames first..last, paced by their stamps at `speed` (0: no waiting).
FrameSource datasetFrameSource(const datasets::Dataset& ds, std::int64_t first, std::int64_t last,
                               double speed) {
  struct Pacing {
    std::int64_t next;
    std::optional<std::chrono::steady_clock::time_point> wall0;
  };
  auto pacing = std::make_shared<Pacing>(Pacing{first, std::nullopt});
  FrameSource source;
  source.next = [&ds, first, last, speed, pacing](models::StereoFrame& frame) {
    const std::int64_t k = pacing->next;
    if (k > last) return models::DeviceStatus::kNoData;
    if (!pacing->wall0) {
      pacing->wall0 = std::chrono::steady_clock::now();
    } else if (speed > 0) {
      const double after_s = (ds.frame(k).stamp_s - ds.frame(first).stamp_s) / speed;
      std::this_thread::sleep_until(*pacing->wall0 +
                                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(after_s)));
    }
    frame = ds.loadFrame(k);
    frame.index = k;
    ++pacing->next;
    return models::DeviceStatus::kOk;
  };
  return source;
}

void openDataset(const ReplayArgs& args, ReplayInput& in) {
  const double speed = parseRate(args.rate);
  in.dataset = datasets::Dataset::open(args.dataset);
  const datasets::Dataset& ds = *in.dataset;
  if (ds.size() == 0) throw std::invalid_argument(args.dataset + ": the dataset has no frames");
  in.first = args.from;
  in.last = args.to < 0 ? ds.size() - 1 : args.to;
  if (in.first < 0 || in.last < in.first || in.last >= ds.size()) {
    throw std::invalid_argument("--from and --to must satisfy 0 <= from <= to < " +
                                std::to_string(ds.size()) + " (got " + std::to_string(args.from) +
                                ", " + std::to_string(in.last) + ")");
  }
  if (!ds.info().calibration_file.empty()) {
    in.rig = calibration::readStereoCalibration(ds.calibrationPath()).rig;
    in.camera = in.rig->left;
  } else if (ds.info().left_intrinsics_px) {
    const auto& k = *ds.info().left_intrinsics_px;
    in.camera =
        models::PinholeCamera(ds.info().width_px, ds.info().height_px, k[0], k[1], k[2], k[3]);
  } else {
    throw models::ParseError({args.dataset + "/dataset.yaml", 0, 0},
                             "the dataset has neither a calibration nor camera intrinsics");
  }
  in.has_right = ds.info().has_right;
  in.source = datasetFrameSource(ds, in.first, in.last, speed);
  in.label = args.dataset;
}

void openCameras(const ReplayArgs& args, ReplayInput& in) {
  if (args.tracks() && args.init_pose.empty()) {
    throw std::invalid_argument(
        "--cameras: give --init-pose FILE (T_cam_obj of the first frame: 4x4 row-major in m, "
        "or a ViSP .0.pos); there is no ground truth live");
  }
  in.live_camera = cameras::openStereoCamera(cameras::readCameraConfig(args.cameras));
  in.rig = in.live_camera->rig();
  in.camera = in.rig->left;
  in.has_right = in.rig->baselineMetres() > 0;
  in.stop = std::make_unique<StopOnSignal>();
  in.source = liveFrameSource(*in.live_camera, *in.stop, args.frames, args.cameras);
  in.label = "cameras:" + args.cameras;
}

/// The tracker of --object / --model, set up to start from `T_cam_obj_init`. Filled in
/// place (the tracker's prior refers to T_cam_obj_init).
struct ReplayTracking {
  std::string object;
  std::string model_file;
  std::optional<models::CaoModel> cao;
  vision::TrackerOptions options;
  std::optional<vision::ModelTracker> tracker;
  Eigen::Isometry3d T_cam_obj_init = Eigen::Isometry3d::Identity();
};

/// The first frame's T_cam_obj: --init-pose, else the ground truth of frame in.first.
Eigen::Isometry3d initialPose(const ReplayArgs& args, const ReplayInput& in,
                              const std::string& object) {
  if (!args.init_pose.empty()) return models::readPoseFile(args.init_pose);
  const auto T_world_cam = in.truth(in.first, args.camera_name);
  const auto T_world_obj =
      object == "world" ? std::optional(Eigen::Isometry3d::Identity()) : in.truth(in.first, object);
  if (!T_world_cam || !T_world_obj) {
    throw std::invalid_argument(
        "frame " + std::to_string(in.first) + ": no ground truth of '" +
        (!T_world_cam ? args.camera_name : object) +
        "' for the initial pose: give --init-pose FILE (T_cam_obj: 4x4 row-major in m, or a "
        "ViSP .0.pos)");
  }
  return T_world_cam->inverse() * *T_world_obj;
}

void setUpTracking(const ReplayArgs& args, const ReplayInput& in, bool stereo,
                   const std::optional<models::Environment>& scene, const std::string& scene_file,
                   ReplayTracking& t) {
  t.object = args.object;
  t.model_file = args.model;
  if (t.model_file.empty()) {
    if (!scene->findObject(t.object)) {
      throw std::invalid_argument("--object: '" + t.object + "' is not an object of " + scene_file);
    }
    fs::create_directories(args.out);
    t.model_file = (fs::path(args.out) / "model.cao").string();
    models::writeCao(t.model_file, vision::assemblyTrackerModel(*scene, t.object));
  } else if (t.object.empty()) {
    t.object = fs::path(t.model_file).stem().string();
  }
  t.cao = models::readCao(t.model_file);
  t.options.features = vision::parseTrackerFeatures(args.features);
  t.options.config_xml = args.config;
  std::string why;
  if (!t.options.isValid(&why)) throw std::invalid_argument(why);
  if (stereo)
    t.tracker.emplace(*in.rig, t.model_file, t.options);
  else
    t.tracker.emplace(*in.camera, t.model_file, t.options);
  t.T_cam_obj_init = initialPose(args, in, t.object);
  t.tracker->setPosePrior([&t](const models::Image&, const std::optional<Eigen::Isometry3d>& good) {
    return std::optional<Eigen::Isometry3d>(good ? *good : t.T_cam_obj_init);
  });
}

/// Tracks one frame (the first is initialised) and adds its poses.csv line.
vision::TrackedPose trackFrame(const models::StereoFrame& frame, bool first, bool stereo,
                               ReplayTracking& t, datasets::EstimatesWriter& writer) {
  vision::ModelTracker& tracker = *t.tracker;
  const vision::TrackedPose pose =
      first ? (stereo ? tracker.initFromPose(frame, t.T_cam_obj_init)
                      : tracker.initFromPose(frame.left, t.T_cam_obj_init))
            : (stereo ? tracker.track(frame) : tracker.track(frame.left));
  if (pose.status == vision::TrackStatus::kInvalidInput) {
    throw std::invalid_argument("frame " + std::to_string(frame.index) + ": " +
                                tracker.diagnostics().message);
  }
  datasets::PoseEstimate e;
  e.frame = frame.index;
  e.object = t.object;
  e.T_ref_obj = pose.T_frame_obj;
  e.status = std::string(vision::toString(pose.status));
  e.residual_px = pose.residual_px;
  writer.addPose(e);
  return pose;
}

/// What Find needs besides the images: the scene, the feature and how its prior comes.
struct ReplayFind {
  const std::string* feature = nullptr;
  const models::Environment* scene = nullptr;
  bool uses_track = false;  ///< The tracked object owns the feature.
};

/// Measures the hole in one frame and adds its points.csv line. The prior is the tracked
/// pose when ok and the object owns the feature, else the ground-truth camera pose; live
/// without an ok pose nothing is measured (status "no_pose", returns nullopt).
std::optional<vision::FindResult> findInFrame(const models::StereoFrame& frame,
                                              const ReplayArgs& args, const ReplayInput& in,
                                              const ReplayFind& f,
                                              const std::optional<vision::TrackedPose>& pose,
                                              datasets::EstimatesWriter& writer) {
  datasets::PointEstimate p;
  p.frame = frame.index;
  p.name = *f.feature;
  p.ref = "left_camera";
  p.p_m.setConstant(std::numeric_limits<double>::quiet_NaN());
  const bool use_pose = f.uses_track && pose && pose->status == vision::TrackStatus::kOk;
  const auto T_world_cam = in.truth(frame.index, args.camera_name);
  if (!use_pose && !T_world_cam) {
    if (in.live_camera) {
      p.status = "no_pose";
      writer.addPoint(p);
      return std::nullopt;
    }
    if (!f.uses_track) {
      throw std::invalid_argument("frame " + std::to_string(frame.index) +
                                  ": --find needs T_world_left: no ground truth of '" +
                                  args.camera_name + "' (track the object that owns " + *f.feature +
                                  ")");
    }
  }
  vision::FindResult found = vision::findHole(
      *in.rig, frame.left, frame.right, *f.scene, *f.feature,
      T_world_cam.value_or(Eigen::Isometry3d::Identity()), {}, use_pose ? &*pose : nullptr);
  p.status = std::string(vision::toString(found.summary.status));
  if (found.ok()) {
    p.p_m = found.centre_left.p_m;
    p.covariance_m2 = found.centre_left.covariance_m2;
  }
  writer.addPoint(p);
  return found;
}

/// RUN_DIR/overlay/overlay_<frame>.png: the wireframe (red when not ok), the hole (a
/// magenta cross where found, a red x where predicted when not found), and the caption
/// (overlay_caption.hpp: frame number, statuses, legend).
void writeOverlay(const fs::path& dir, const models::StereoFrame& frame,
                  const models::PinholeCamera& camera, const ReplayTracking* t,
                  const std::optional<vision::TrackedPose>& pose, const std::string& feature,
                  const std::optional<vision::FindResult>& found) {
  models::Image image = vision::toRgb(frame.left);
  std::vector<OverlayStatus> statuses;
  if (t && pose) {
    const bool ok = pose->status == vision::TrackStatus::kOk;
    vision::OverlayOptions o;
    if (!ok) o.colour_rgb = {255, 0, 0};
    vision::drawWireframe(image, camera, *t->cao, pose->T_frame_obj, o);
    statuses.push_back({t->object, std::string(vision::toString(pose->status)), ok});
  }
  if (found) {
    const auto cross = [&](const Eigen::Vector2d& px, const std::array<std::uint8_t, 3>& c,
                           bool diagonal) {
      const Eigen::Vector2d a = diagonal ? Eigen::Vector2d(6, 6) : Eigen::Vector2d(6, 0);
      const Eigen::Vector2d b = diagonal ? Eigen::Vector2d(6, -6) : Eigen::Vector2d(0, 6);
      vision::drawSegment(image, px - a, px + a, c);
      vision::drawSegment(image, px - b, px + b, c);
    };
    if (found->ok()) {
      if (const auto px = camera.project(found->centre_left.p_m)) cross(*px, {255, 0, 255}, false);
    } else if (found->summary.left.predicted.centre_px.allFinite()) {
      cross(found->summary.left.predicted.centre_px, {255, 0, 0}, true);
    }
    statuses.push_back(
        {feature, std::string(vision::toString(found->summary.status)), found->ok()});
  }
  drawOverlayCaption(image, frame.index, statuses);
  char name[64];
  std::snprintf(name, sizeof name, "overlay_%06lld.png", static_cast<long long>(frame.index));
  vision::writePng((dir / name).string(), image);
}

/// How often something failed, and the first time with its reason (for the last line).
struct FailureTally {
  int count = 0;
  std::int64_t first_frame = -1;
  std::string first_reason;

  void add(std::int64_t frame, const std::string& reason) {
    if (count++ > 0) return;
    first_frame = frame;
    first_reason = reason.empty() ? "no reason given" : reason;
  }
  /// "N of M WHAT (the first, frame K: REASON)".
  std::string text(int of, const std::string& what) const {
    return std::to_string(count) + " of " + std::to_string(of) + " " + what +
           " (the first, frame " + std::to_string(first_frame) + ": " + first_reason + ")";
  }
};

/// What the frame loop saw.
struct ReplayCounts {
  int total = 0, tracked_ok = 0, finds = 0, found_ok = 0;
  FailureTally not_tracked, not_found;
  double stamp_first_s = 0, stamp_last_s = 0;
  std::int64_t index_first = 0, index_last = -1;
};

void checkArgs(const ReplayArgs& args) {
  if (args.dataset.empty() == args.cameras.empty()) {
    throw std::invalid_argument("give the frames: a dataset DIR or --cameras CONFIG");
  }
  if (!args.tracks() && args.find.empty()) {
    throw std::invalid_argument(
        "nothing to replay: give --object NAME or --model FILE.cao (tracking) and/or --find "
        "FEATURE");
  }
  if (!args.init_pose.empty() && !args.tracks()) {
    throw std::invalid_argument("--init-pose needs tracking (--object or --model)");
  }
  refuseToOverwrite(args.out, {"run.yaml", "poses.csv"}, "estimates", args.overwrite);
}

/// run.yaml's fields but the timing of the frame loop.
datasets::RunInfo runInfo(const ReplayArgs& args, const ReplayInput& in,
                          const ReplayTracking& tracking, bool stereo, const ReplayCounts& n) {
  const bool track = args.tracks();
  datasets::RunInfo info;
  info.dataset = in.label;
  info.object = tracking.object;
  info.camera = args.camera_name;
  info.mode = track ? std::string(stereo ? "stereo " : "mono ") +
                          vision::trackerFeaturesName(tracking.options.features)
                    : std::string("find");
  if (!args.find.empty()) info.mode += track ? " + find " + args.find : " " + args.find;
  if (args.live()) info.mode += " live";
  info.model = tracking.model_file;
  info.created_by = args.live() ? "linework replay --cameras " + args.cameras
                                : "linework replay --rate " + args.rate;
  info.first_frame = n.index_first;
  info.last_frame = n.index_last;
  info.frames = n.total;
  // Real time covers one frame period per frame: N * (span / (N - 1)).
  const double span = n.stamp_last_s - n.stamp_first_s;
  info.dataset_duration_s = n.total > 1 ? span * n.total / (n.total - 1) : 0.0;
  return info;
}

/// The summary lines; when the replay failed, the last says why. Returns the exit status:
/// 0 when every frame was tracked and every Find found its hole, 1 otherwise.
int printSummary(const ReplayArgs& args, const ReplayInput& in, const datasets::RunInfo& info,
                 const ReplayCounts& n, bool fault, bool stopped_by_signal, double cpu_s) {
  std::printf(
      "replayed %d frames of %s (%s) in %.2f s: %.1f frames/s, %.2fx real time (cpu %.2f s)%s\n",
      n.total, (args.live() ? args.cameras : args.dataset).c_str(), info.mode.c_str(),
      info.wall_time_s, info.frames_per_s, info.realtime_factor, cpu_s,
      stopped_by_signal ? "; stopped by a signal" : "");
  if (args.tracks()) std::printf("  tracked %d of %d frames\n", n.tracked_ok, n.total);
  if (!args.find.empty())
    std::printf("  found %s in %d of %d frames\n", args.find.c_str(), n.found_ok, n.finds);
  std::printf("  -> %s\n", args.out.c_str());
  std::vector<std::string> why;
  if (fault) why.push_back(in.live_camera->lastError());
  if (n.total == 0) why.push_back("no frame came");
  if (n.not_tracked.count > 0) why.push_back(n.not_tracked.text(n.total, "frames not tracked"));
  if (n.not_found.count > 0) why.push_back(n.not_found.text(n.finds, "Finds without " + args.find));
  if (why.empty()) return 0;
  std::string line = "replay failed: ";
  for (std::size_t k = 0; k < why.size(); ++k) line += (k ? "; " : "") + why[k];
  std::printf("%s\n", line.c_str());
  return 1;
}

int runReplay(const ReplayArgs& args) {
  checkArgs(args);
  ReplayInput in;
  if (args.live())
    openCameras(args, in);
  else
    openDataset(args, in);
  const bool track = args.tracks();
  const bool stereo = !args.mono && in.has_right && in.rig.has_value();
  if (!args.find.empty() && !(in.has_right && in.rig)) {
    throw std::invalid_argument(args.live() ? "--find needs a stereo pair: the calibration of " +
                                                  args.cameras + " has no baseline"
                                            : "--find needs a stereo dataset with a calibration");
  }

  std::optional<models::Environment> scene;
  const std::string scene_file =
      args.scene.empty() ? dataFile("models/scenes/pole_crossarm/environment.yaml") : args.scene;
  if ((track && args.model.empty()) || !args.find.empty()) {
    scene = models::Environment::load(scene_file);
  }
  ReplayTracking tracking;
  if (track) setUpTracking(args, in, stereo, scene, scene_file, tracking);
  ReplayFind find;
  if (!args.find.empty()) {
    const models::Object* owner = nullptr;
    if (!scene->findFeature(args.find, &owner)) {
      throw std::invalid_argument("--find: '" + args.find + "' is not a feature of " + scene_file +
                                  " (holes: " + vision::holeNames(*scene) + ")");
    }
    find = {&args.find, &*scene, track && owner && owner->name == tracking.object};
    if (args.live() && !find.uses_track) {
      throw std::invalid_argument(
          "--find " + args.find + " with --cameras: track the object that owns it (its " +
          "tracked pose is the hole's prior; there is no ground truth of the camera live)");
    }
  }

  // Everything is checked: the run folder is written from here on.
  if (in.live_camera) {
    std::cout << "linework replay: " << in.live_camera->description() << "\n" << std::flush;
  }
  fs::create_directories(args.out);
  datasets::EstimatesWriter writer(args.out,
                                   {.extended_pose_columns = false, .overwrite = args.overwrite});
  const fs::path overlay_dir = fs::path(args.out) / "overlay";
  if (args.overlay) fs::create_directories(overlay_dir);

  const bool tty = isatty(fileno(stderr));
  ReplayCounts n;
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = processCpuSeconds();
  models::StereoFrame frame;
  models::DeviceStatus grabbed = models::DeviceStatus::kOk;
  while ((grabbed = in.source.next(frame)) == models::DeviceStatus::kOk) {
    if (n.total == 0) {
      n.stamp_first_s = frame.stamp_s;
      n.index_first = frame.index;
    }
    n.stamp_last_s = frame.stamp_s;
    n.index_last = frame.index;
    std::optional<vision::TrackedPose> pose;
    if (track) {
      pose = trackFrame(frame, n.total == 0, stereo, tracking, writer);
      if (pose->status == vision::TrackStatus::kOk) {
        ++n.tracked_ok;
      } else {
        n.not_tracked.add(frame.index, std::string(vision::toString(pose->status)) + ", " +
                                           tracking.tracker->diagnostics().message);
      }
    }
    std::optional<vision::FindResult> found;
    if (find.feature && (!args.find_once || n.total == 0)) {
      ++n.finds;
      found = findInFrame(frame, args, in, find, pose, writer);
      if (found && found->ok()) {
        ++n.found_ok;
      } else {
        n.not_found.add(frame.index,
                        found ? std::string(vision::toString(found->summary.status)) + ", " +
                                    found->summary.message
                              : "no_pose, the object was not tracked (no ground truth live)");
      }
    }
    ++n.total;
    if (args.overlay)
      writeOverlay(overlay_dir, frame, *in.camera, track ? &tracking : nullptr, pose, args.find,
                   found);
    if (tty && args.live()) {
      std::fprintf(stderr, "\rreplaying live frame %lld", static_cast<long long>(frame.index));
    } else if (tty) {
      std::fprintf(stderr, "\rreplaying frame %lld of %lld-%lld",
                   static_cast<long long>(frame.index), static_cast<long long>(in.first),
                   static_cast<long long>(in.last));
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu_s = processCpuSeconds() - cpu0;
  const bool stopped_by_signal = in.stop && in.stop->requested();
  in.stop.reset();

  datasets::RunInfo info = runInfo(args, in, tracking, stereo, n);
  info.wall_time_s = wall_s;
  info.cpu_time_s = cpu_s;
  info.frames_per_s = wall_s > 0 ? n.total / wall_s : 0.0;
  info.realtime_factor = wall_s > 0 ? info.dataset_duration_s / wall_s : 0.0;
  writer.close(info);
  return printSummary(args, in, info, n, grabbed == models::DeviceStatus::kFault, stopped_by_signal,
                      cpu_s);
}

}  // namespace

void addReplayCommand(CLI::App& app, CommandSet& commands) {
  auto a = std::make_shared<ReplayArgs>();
  CLI::App* replay = app.add_subcommand(
      "replay",
      "Feed a dataset (or a live camera pair) through the vision system (tracking, Find) as if "
      "live");
  CLI::Option* dir = replay->add_option("DIR", a->dataset, "Dataset folder");
  CLI::Option* cameras =
      replay->add_option("--cameras", a->cameras,
                         "Camera config (cameras/camera_config.hpp): live frames instead of DIR");
  cameras->excludes(dir);
  replay->add_option("--frames", a->frames, "--cameras: stop after N frames (default: Ctrl-C)")
      ->check(CLI::NonNegativeNumber)
      ->needs(cameras);
  replay->add_option("--out", a->out, "Run folder to write (poses.csv, points.csv, run.yaml)")
      ->required();
  replay->add_option("--rate", a->rate, "max, or a speed factor (1 = real time by the stamps)")
      ->capture_default_str()
      ->excludes(cameras);
  replay->add_option("--from", a->from, "First frame")->capture_default_str()->excludes(cameras);
  replay->add_option("--to", a->to, "Last frame (-1: the last)")
      ->capture_default_str()
      ->excludes(cameras);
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
