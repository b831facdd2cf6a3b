#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/calibration/targets.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/datasets/import.hpp>
#include <linework/datasets/rosbag.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/synth.hpp>
#include <linework/sim/targets.hpp>

#include "cli_inputs.hpp"
#include "command_set.hpp"
#include "commands.hpp"
#include "sim_target.hpp"

namespace linework::apps {

namespace {

// `dataset synth --target SPEC --views N`: a stereo calibration sweep of the target, as
// the simulator renders it (sim/targets.hpp), seen by the true rig (--rig or the robot's
// stereo.yaml), written as a dataset (left/, right/, frames.csv at --rate, ground truth:
// stereo_left and stereo_right in the target's frame, which is the dataset's world) with
// no calibration of its own, and the true rig in OUT/true_stereo.yaml.
//
// The sweep: sim::generateSweep's poses of the target in front of the left camera (its
// default distances, tilts and image regions; views x 50 drawn), keeping those where the
// right camera sees the whole board too (4 px inside), taken from the regions in turn.

constexpr double kTargetBorderPx = 4.0;
/// A mid-gray background (sim::TargetRenderOptions::background_gray says why not black).
constexpr int kBackgroundGray = 110;
constexpr int kSweepDrawsPerView = 50;  ///< Left-camera poses drawn per view, at most.

void refuseNonEmptyOut(const std::string& out, bool overwrite) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (overwrite || !fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec))
    throw std::invalid_argument("--out '" + out + "' is a file, not a folder");
  if (!fs::is_empty(out, ec))
    throw std::invalid_argument("--out '" + out +
                                "' exists and is not empty (give --overwrite to replace the "
                                "dataset in it)");
}

std::vector<sim::SweepPose> stereoSweep(const SimTarget& target, const models::StereoRig& rig,
                                        int views, std::uint64_t seed) {
  sim::SweepOptions o;
  // Depths at which the board's longer side spans 75 % and 45 % of the image's smaller
  // side (the sweep's default far end, 35 %, gives a 9x6 board of 40 mm
  // of ~10 px at 640 x 480, which the classic detector misses at the sweep's tilts).
  const double f_px = std::min(rig.left.intrinsics()[0], rig.left.intrinsics()[1]);
  const double side_px = std::min(rig.left.width(), rig.left.height());
  const double board_m =
      std::max(target.geometry.board.width_m(), target.geometry.board.height_m());
  o.min_distance_m = f_px * board_m / (0.75 * side_px);
  o.max_distance_m = f_px * board_m / (0.45 * side_px);
  o.count = views * kSweepDrawsPerView;
  o.seed = seed;
  o.border_px = kTargetBorderPx;
  const sim::SweepSummary sweep = sim::generateSweep(target.geometry, rig.left, o);
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  // The poses both cameras see, by the left image region of the board's centre; then
  // taken from the regions in turn, so that the regions the stereo overlap favours do
  // not crowd out the others.
  std::vector<std::vector<sim::SweepPose>> by_region(
      static_cast<size_t>(o.grid_cols * o.grid_rows));
  size_t seen = 0;
  for (const sim::SweepPose& p : sweep.poses) {
    if (sim::targetInView(target.geometry, rig.right, T_right_left * p.T_cam_target,
                          kTargetBorderPx)) {
      by_region[static_cast<size_t>(p.region)].push_back(p);
      ++seen;
    }
  }
  std::vector<sim::SweepPose> kept;
  for (size_t round = 0; seen >= static_cast<size_t>(views) && kept.size() < seen; ++round) {
    for (const auto& region : by_region) {
      if (round < region.size()) kept.push_back(region[round]);
      if (static_cast<int>(kept.size()) == views) return kept;
    }
  }
  throw std::invalid_argument(
      "--target " + target.spec.toString() + ": only " + std::to_string(seen) + " of " +
      std::to_string(sweep.poses.size()) + " poses drawn for the left camera (" + sweep.message +
      ") show the whole board in the right camera too, fewer than --views " +
      std::to_string(views) + ": use a smaller target or fewer views");
}

void addNoise(models::Image& image, double sigma_dn, std::mt19937_64& rng) {
  if (!(sigma_dn > 0)) return;
  std::normal_distribution<double> noise(0.0, sigma_dn);
  for (std::uint8_t& v : image.data)
    v = static_cast<std::uint8_t>(std::clamp(std::lround(v + noise(rng)), 0L, 255L));
}

std::string noiseText(double sigma_dn) {
  std::ostringstream o;
  o << sigma_dn;
  return o.str();
}

int datasetSynthTarget(const SynthArgs& args) {
  namespace fs = std::filesystem;
  const calibration::TargetSpec spec = calibration::parseTargetSpec(args.target);
  if (args.views < 1)
    throw std::invalid_argument("--views must be at least 1, got " + std::to_string(args.views));
  if (!args.perturbation_file.empty() || args.depth)
    throw std::invalid_argument("--perturb and --depth are for robot sweeps, not --target");
  refuseNonEmptyOut(args.out_dir, args.overwrite);
  const SimTarget target = simTarget(spec, true, "dataset synth --target");
  std::string rig_file = args.rig_file;
  if (rig_file.empty()) {
    const models::RobotModel robot = models::loadRobot(args.robot_file);
    if (!robot.stereo)
      throw models::ParseError({args.robot_file, 0, 0}, "the robot has no stereo pair to render");
    rig_file = robot.stereo->calibration_path;
  }
  const models::StereoRig rig = calibration::readStereoCalibration(rig_file).rig;
  const std::vector<sim::SweepPose> poses = stereoSweep(target, rig, args.views, args.seed);

  // Texture: 2048 px along the board's longer side (finer than the image at the sweep's
  // nearest distance, where the board spans 75 % of the image's smaller side).
  const double longer_m =
      std::max(target.geometry.board.width_m(), target.geometry.board.height_m());
  sim::TargetRenderOptions ro;
  ro.background_gray = kBackgroundGray;
  sim::TargetRenderer renderer(target.texture(2048.0 / longer_m), ro);

  datasets::DatasetInfo info;
  fs::path leaf = fs::path(args.out_dir).lexically_normal();
  if (leaf.filename().empty()) leaf = leaf.parent_path();  // "out/sweep/"
  info.name = leaf.filename().string();
  if (info.name.empty()) info.name = "calibration_sweep";
  info.description = "Synthetic stereo calibration sweep of " + spec.describe() + " (" +
                     spec.toString() + "), " + std::to_string(args.views) + " views, true rig " +
                     rig_file +
                     " (copied to true_stereo.yaml); ground truth: the cameras in the "
                     "target's frame; image noise " +
                     noiseText(args.noise_dn) + " DN, seed " + std::to_string(args.seed);
  info.created_by = "linework dataset synth --target " + spec.toString() + " --views " +
                    std::to_string(args.views) + " --seed " + std::to_string(args.seed);
  info.has_right = true;
  datasets::DatasetWriter writer(args.out_dir, info, "", {.overwrite = args.overwrite});
  std::mt19937_64 rng(args.seed);
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  for (size_t k = 0; k < poses.size(); ++k) {
    const Eigen::Isometry3d T_left_target = poses[k].T_cam_target;
    const Eigen::Isometry3d T_right_target = T_right_left * T_left_target;
    models::StereoFrame frame;
    frame.index = static_cast<std::int64_t>(k);
    frame.stamp_s = static_cast<double>(k) / args.frame_rate_hz;
    for (auto [camera, T, image] : {std::tuple{&rig.left, &T_left_target, &frame.left},
                                    std::tuple{&rig.right, &T_right_target, &frame.right}}) {
      if (renderer.render(*camera, *T, *image) != sim::RenderStatus::kOk)
        throw std::runtime_error("view " + std::to_string(k) + ": " + renderer.lastError());
      addNoise(*image, args.noise_dn, rng);
    }
    writer.addFrame(frame.stamp_s, frame);
    writer.addGroundTruthPose(frame.index, "stereo_left", T_left_target.inverse());
    writer.addGroundTruthPose(frame.index, "stereo_right", T_right_target.inverse());
  }
  writer.close();
  const std::string truth = (fs::path(args.out_dir) / "true_stereo.yaml").string();
  calibration::WriteOptions wo;
  wo.comment = "The TRUE rig that rendered this dataset (" + info.created_by + ", from " +
               rig_file + "): compare a calibration of the dataset with it";
  calibration::writeStereoCalibration(truth, calibration::makeStereoCalibration(rig), wo);
  std::cout << "wrote " << poses.size() << " stereo views of " << spec.describe() << " to "
            << args.out_dir << " (" << rig.left.width() << "x" << rig.left.height()
            << " px); true rig: " << truth << "\n"
            << "calibrate: linework calibrate stereo --left '" << args.out_dir
            << "/left/*.png' --right '" << args.out_dir << "/right/*.png' --board "
            << spec.toString() << " --out " << args.out_dir << "/calibrated/stereo.yaml\n";
  return 0;
}

}  // namespace

int datasetSynth(const SynthArgs& args) {
  const int sources = (args.trajectory_file.empty() ? 0 : 1) + (args.sweep.empty() ? 0 : 1) +
                      (args.target.empty() ? 0 : 1);
  if (sources != 1) {
    throw std::invalid_argument(
        "give exactly one of --trajectory FILE, --sweep NAME and --target SPEC");
  }
  if (!args.target.empty()) return datasetSynthTarget(args);
  const models::RobotModel robot = models::loadRobot(args.robot_file);
  const models::Environment scene = models::Environment::load(args.scene_file);
  if (!robot.stereo) {
    throw models::ParseError({args.robot_file, 0, 0}, "the robot has no stereo pair to render");
  }
  const calibration::StereoCalibration calib =
      calibration::readStereoCalibration(robot.stereo->calibration_path);
  const sim::JointTrajectory trajectory = args.sweep.empty()
                                              ? sim::readJointTrajectory(args.trajectory_file)
                                              : sim::namedSweep(args.sweep, robot);
  sim::SynthOptions options;
  options.frame_rate_hz = args.frame_rate_hz;
  options.image_noise_sigma_dn = args.noise_dn;
  options.depth = args.depth;
  options.seed = args.seed;
  options.perturbation_file = args.perturbation_file;
  options.calibration_file = robot.stereo->calibration_path;
  options.overwrite = args.overwrite;
  options.created_by =
      "linework dataset synth " +
      (args.sweep.empty() ? "--trajectory " + args.trajectory_file : "--sweep " + args.sweep) +
      " --seed " + std::to_string(args.seed);
  const sim::SynthSummary summary =
      sim::synthesizeDataset(robot, scene, calib.rig, trajectory, args.out_dir, options);
  std::cout << summary.message << "\n";
  return 0;
}

int datasetShow(const std::string& dir, bool decode_images) {
  const datasets::Dataset ds = datasets::Dataset::open(dir, {.decode_images = decode_images});
  const datasets::DatasetInfo& info = ds.info();
  std::cout << "Dataset '" << info.name << "' (" << dir << ")\n";
  if (!info.description.empty()) std::cout << "  " << info.description << "\n";
  if (!info.created_by.empty()) std::cout << "  created by: " << info.created_by << "\n";
  std::cout << "  " << ds.size() << " frames, " << info.width_px << "x" << info.height_px << "x"
            << info.channels << (info.has_right ? ", stereo" : ", left only")
            << (info.has_depth ? ", depth" : "") << "\n";
  if (ds.size() > 0) {
    std::cout << "  time " << ds.frame(0).stamp_s << " .. " << ds.frame(ds.size() - 1).stamp_s
              << " s\n";
  }
  std::cout << "  joints: " << info.joint_names.size()
            << (info.has_tool_pose ? ", tool pose per frame" : "") << "\n"
            << "  calibration: " << (info.calibration_file.empty() ? "none" : ds.calibrationPath())
            << "\n"
            << "  ground truth: " << ds.groundTruthPoses().size() << " poses, "
            << ds.groundTruthPoints().size() << " points\n"
            << (decode_images ? "  every image decoded\n" : "");
  return 0;
}

}  // namespace linework::apps

// `linework dataset import` and `linework dataset convert` (datasets/import.hpp):
//
//   linework dataset import --format sequence --left PATTERN [--right PATTERN --calib FILE]
//                           [--intrinsics fx,fy,cx,cy | --calib FILE] [--poses PATTERN
//                           --pose-kind cam_obj|world_cam --object NAME] [--first N --last M]
//                           [--rate HZ | --stamps FILE] [--gray] --out DIR [--overwrite]
//   linework dataset import --format euroc EUROC_DIR [--max-frames N --step K] --out DIR
//   linework dataset import --format rosbag BAG --left-topic T --right-topic T
//                           [--camera-info-topics LEFT,RIGHT] [--gt-topic T [--gt-frame NAME]]...
//                           [--max-skew S] [--gray] --out DIR
//     (--gt-topic and --gt-frame repeat: the i-th --gt-frame names the i-th --gt-topic's
//      poses; one --gt-topic alone may leave out --gt-frame: stereo_left)
//   linework dataset export --format rosbag DIR --out BAG [--estimates RUN] [--topic-prefix P]
//   linework dataset convert DIR --out DIR2 [--gray] [--from N --to M]
namespace linework::apps {

namespace {

struct DatasetImportArgs {
  std::string format;
  std::string source;
  std::string left, right, poses, pose_kind = "cam_obj", object = "object";
  std::string camera_name = "stereo_left";
  std::string calib, intrinsics, stamps;
  int first = 0, last = -1;
  double rate_hz = 10.0;
  std::int64_t max_frames = -1;
  int step = 1;
  std::string left_topic, right_topic, info_topics;
  std::vector<std::string> gt_topics, gt_frames;
  double max_skew_s = 1e-3;
  bool gray = false;
  std::string name;
  std::string out;
  bool overwrite = false;
};

void checkOut(const std::string& out, bool overwrite) {
  namespace fs = std::filesystem;
  if (!overwrite &&
      (fs::exists(fs::path(out) / "dataset.yaml") || fs::exists(fs::path(out) / "frames.csv"))) {
    throw std::invalid_argument(out + ": already holds a dataset (give --overwrite)");
  }
}

// The --gt-topic / --gt-frame pairs, in order (see the file comment).
std::vector<datasets::RosbagTruthTopic> truthTopics(const DatasetImportArgs& a) {
  std::vector<std::string> names = a.gt_frames;
  if (names.empty() && a.gt_topics.size() == 1) names.push_back("stereo_left");
  if (names.size() != a.gt_topics.size()) {
    throw std::invalid_argument(
        "give one --gt-frame NAME per --gt-topic TOPIC, in the same order (got " +
        std::to_string(a.gt_topics.size()) + " --gt-topic and " +
        std::to_string(a.gt_frames.size()) +
        " --gt-frame; a single --gt-topic without --gt-frame is named stereo_left)");
  }
  std::vector<datasets::RosbagTruthTopic> out;
  for (std::size_t i = 0; i < names.size(); ++i) out.push_back({a.gt_topics[i], names[i]});
  return out;
}

// --format euroc and rosbag read a SOURCE (`what`), not the sequence's patterns.
void refuseSequenceOptions(const DatasetImportArgs& a, const std::string& what) {
  if (a.source.empty()) throw std::invalid_argument("--format " + a.format + " needs " + what);
  if (!a.left.empty() || !a.right.empty() || !a.poses.empty()) {
    throw std::invalid_argument("--left/--right/--poses are for --format sequence");
  }
}

datasets::RosbagImportOptions rosbagOptions(const DatasetImportArgs& a) {
  refuseSequenceOptions(a, "the bag file");
  datasets::RosbagImportOptions o;
  o.left_topic = a.left_topic;
  o.right_topic = a.right_topic;
  if (!a.info_topics.empty()) {
    const auto comma = a.info_topics.find(',');
    if (comma == std::string::npos || a.info_topics.find(',', comma + 1) != std::string::npos) {
      throw std::invalid_argument("--camera-info-topics must be LEFT,RIGHT, got '" + a.info_topics +
                                  "'");
    }
    o.left_info_topic = a.info_topics.substr(0, comma);
    o.right_info_topic = a.info_topics.substr(comma + 1);
  }
  o.ground_truth = truthTopics(a);
  o.max_skew_s = a.max_skew_s;
  o.gray = a.gray;
  o.name = a.name;
  o.created_by = "linework dataset import --format rosbag " + a.source;
  o.overwrite = a.overwrite;
  return o;
}

int runDatasetImport(const DatasetImportArgs& a) {
  checkOut(a.out, a.overwrite);
  datasets::ImportSummary summary;
  if (a.format == "sequence") {
    if (!a.source.empty()) {
      throw std::invalid_argument("--format sequence takes no SOURCE folder ('" + a.source +
                                  "'): give --left PATTERN");
    }
    datasets::SequenceImportOptions o;
    o.left_pattern = a.left;
    o.right_pattern = a.right;
    o.pose_pattern = a.poses;
    if (a.pose_kind == "cam_obj") {
      o.pose_kind = datasets::PoseFileKind::kCamObj;
    } else if (a.pose_kind == "world_cam") {
      o.pose_kind = datasets::PoseFileKind::kWorldCam;
    } else {
      throw std::invalid_argument("--pose-kind must be cam_obj or world_cam, got '" + a.pose_kind +
                                  "'");
    }
    o.object_name = a.object;
    o.camera_name = a.camera_name;
    o.calibration_file = a.calib;
    if (!a.intrinsics.empty()) o.intrinsics_px = parseIntrinsics(a.intrinsics, "--intrinsics");
    o.first = a.first;
    o.last = a.last;
    o.rate_hz = a.rate_hz;
    o.stamps_file = a.stamps;
    o.gray = a.gray;
    o.name = a.name;
    o.created_by = "linework dataset import --format sequence --left " + a.left;
    o.overwrite = a.overwrite;
    summary = datasets::importSequence(o, a.out);
  } else if (a.format == "euroc") {
    refuseSequenceOptions(a, "the EuRoC folder");
    datasets::EurocImportOptions o;
    o.camera_name = a.camera_name;
    o.max_frames = a.max_frames;
    o.step = a.step;
    o.name = a.name;
    o.created_by = "linework dataset import --format euroc " + a.source;
    o.overwrite = a.overwrite;
    summary = datasets::importEuroc(a.source, a.out, o);
  } else if (a.format == "rosbag") {
    const datasets::RosbagImportOptions o = rosbagOptions(a);
    summary = datasets::importRosbag(a.source, a.out, o);
  } else {
    throw std::invalid_argument("--format must be sequence, euroc or rosbag, got '" + a.format +
                                "'");
  }
  std::cout << summary.message << "\n";
  return 0;
}

struct DatasetExportArgs {
  std::string format, in, out, estimates, topic_prefix = "/linework";
  bool overwrite = false;
};

struct DatasetConvertArgs {
  std::string in, out, name;
  bool gray = false, overwrite = false;
  std::int64_t from = 0, to = -1;
};

}  // namespace

void addDatasetImportCommand(CLI::App& dataset, CommandSet& commands) {
  auto a = std::make_shared<DatasetImportArgs>();
  CLI::App* imp = dataset.add_subcommand(
      "import",
      "Import an image sequence (printf pattern, pose files), a EuRoC folder or a ROS 1 bag");
  imp->add_option("--format", a->format, "sequence | euroc | rosbag")->required();
  imp->add_option("SOURCE", a->source, "EuRoC folder (the one holding mav0/) or ROS 1 bag file");
  imp->add_option("--left", a->left, "sequence: left/mono images, printf pattern (Image_%04d.pgm)");
  imp->add_option("--right", a->right, "sequence: right images pattern (stereo, needs --calib)");
  imp->add_option("--poses", a->poses, "sequence: per-frame 4x4 row-major pose files, pattern (m)");
  imp->add_option("--pose-kind", a->pose_kind, "cam_obj (T_cam_obj) | world_cam (T_world_cam)")
      ->capture_default_str();
  imp->add_option("--object", a->object, "sequence: ground-truth name of the object (cam_obj)")
      ->capture_default_str();
  imp->add_option("--camera-name", a->camera_name, "Ground-truth name of the left camera")
      ->capture_default_str();
  imp->add_option("--calib", a->calib, "sequence: calibration file (OpenCV FileStorage)");
  imp->add_option("--intrinsics", a->intrinsics, "sequence, mono: pinhole fx,fy,cx,cy (px)");
  imp->add_option("--first", a->first, "sequence: first frame number")->capture_default_str();
  imp->add_option("--last", a->last, "sequence: last frame number (-1: until an image is missing)")
      ->capture_default_str();
  imp->add_option("--rate", a->rate_hz, "sequence: frame rate for the stamps, Hz")
      ->capture_default_str();
  imp->add_option("--stamps", a->stamps, "sequence: file of one stamp (s) per line");
  imp->add_flag("--gray", a->gray, "sequence, rosbag: convert colour images to gray");
  imp->add_option("--max-frames", a->max_frames, "euroc: at most this many frames");
  imp->add_option("--step", a->step, "euroc: every step-th stereo pair")->capture_default_str();
  imp->add_option("--left-topic", a->left_topic,
                  "rosbag: left sensor_msgs/Image or CompressedImage");
  imp->add_option("--right-topic", a->right_topic, "rosbag: right image topic");
  imp->add_option("--camera-info-topics", a->info_topics,
                  "rosbag: LEFT,RIGHT sensor_msgs/CameraInfo topics (into the calibration)");
  imp->add_option("--gt-topic", a->gt_topics,
                  "rosbag: ground truth, geometry_msgs/PoseStamped or TransformStamped "
                  "(repeat for several)")
      ->allow_extra_args(false)
      ->take_all();
  imp->add_option("--gt-frame", a->gt_frames,
                  "rosbag: ground-truth name of the poses of the --gt-topic in the same place "
                  "(one per --gt-topic; default for a single one: stereo_left)")
      ->allow_extra_args(false)
      ->take_all();
  imp->add_option("--max-skew", a->max_skew_s, "rosbag: largest left/right stamp difference, s")
      ->capture_default_str();
  imp->add_option("--name", a->name, "Dataset name (default: the folder's name)");
  imp->add_option("--out", a->out, "Dataset folder to write")->required();
  imp->add_flag("--overwrite", a->overwrite, "Replace a dataset in --out");
  commands.add(imp, [a] { return runDatasetImport(*a); });

  auto e = std::make_shared<DatasetExportArgs>();
  CLI::App* exp = dataset.add_subcommand(
      "export", "Write a dataset (and a run's estimates) to a ROS 1 bag, for RViz");
  exp->add_option("--format", e->format, "rosbag")->required();
  exp->add_option("DIR", e->in, "Dataset folder")->required();
  exp->add_option("--out", e->out, "Bag file to write")->required();
  exp->add_option("--estimates", e->estimates, "Run folder (linework replay --out) to add");
  exp->add_option("--topic-prefix", e->topic_prefix, "Prefix of every topic")
      ->capture_default_str();
  exp->add_flag("--overwrite", e->overwrite, "Replace the bag file");
  commands.add(exp, [e] {
    if (e->format != "rosbag") {
      throw std::invalid_argument("--format must be rosbag, got '" + e->format + "'");
    }
    datasets::RosbagExportOptions o;
    o.estimates_dir = e->estimates;
    o.topic_prefix = e->topic_prefix;
    o.overwrite = e->overwrite;
    std::cout << datasets::exportRosbag(e->in, e->out, o).message << "\n";
    return 0;
  });

  auto c = std::make_shared<DatasetConvertArgs>();
  CLI::App* conv = dataset.add_subcommand(
      "convert", "Copy a dataset: a frame range, optionally converted to gray");
  conv->add_option("DIR", c->in, "Dataset folder")->required();
  conv->add_option("--out", c->out, "Dataset folder to write")->required();
  conv->add_flag("--gray", c->gray, "Convert colour images to gray");
  conv->add_option("--from", c->from, "First frame")->capture_default_str();
  conv->add_option("--to", c->to, "Last frame (-1: the last)")->capture_default_str();
  conv->add_option("--name", c->name, "Dataset name (default: the folder's name)");
  conv->add_flag("--overwrite", c->overwrite, "Replace a dataset in --out");
  commands.add(conv, [c] {
    checkOut(c->out, c->overwrite);
    datasets::ConvertOptions o;
    o.gray = c->gray;
    o.first = c->from;
    o.last = c->to;
    o.name = c->name;
    o.overwrite = c->overwrite;
    o.created_by = "linework dataset convert " + c->in + (c->gray ? " --gray" : "");
    std::cout << datasets::convertDataset(c->in, c->out, o).message << "\n";
    return 0;
  });
}

}  // namespace linework::apps
