// `linework render`: the CG display as a still image. Builds the simulated world from
// the Robot DB and the Environment DB (sim::World::build) and renders it headless from
// a named view or a free eye/look-at viewpoint into a PNG.
//
// Named views
//  - overview (the default): the whole arm on its platform, the pole and the crossarm
//    with its holes, seen from behind the robot on the road side (-y), above the arm.
//    The framing is computed from the DBs: every corner of the shapes of the arm, the
//    tool and the camera bar (at the Robot DB's present state) and every scene feature
//    within kOverviewReach_m of
//    the arm base (so the truck and the pole's ground line, 9 m below, do not shrink
//    the view) fills 90 % of the image.
//  - left, right: what the stereo cameras see, through the calibration the robot file
//    names (calibration::readStereoCalibration): the left camera at the Robot DB's
//    stereo frame, the right one at T_left_right from the calibration, each with its
//    intrinsics and lens distortion (sim::SimStereoCamera, no noise). --width/--height
//    rescale the calibrated intrinsics to the requested size.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/sim/world.hpp>

#include "commands.hpp"
#include "output_folders.hpp"

namespace linework::apps {

namespace {

constexpr double kOverviewReach_m = 2.5;
constexpr double kDefaultFovDeg = 45.0;
constexpr int kDefaultWidthPx = 1280;
constexpr int kDefaultHeightPx = 960;

Eigen::Vector3d parsePoint(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      const double value = std::stod(item, &used);
      if (item.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument("");
      values.push_back(value);
    } catch (const std::exception&) {
      values.clear();
      break;
    }
  }
  if (values.size() != 3 ||
      !std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); })) {
    throw std::invalid_argument(option + ": expected three numbers x,y,z in metres (world), got '" +
                                text + "'");
  }
  return {values[0], values[1], values[2]};
}

/// A camera rescaled from its calibrated size to width x height: pixel edges scale, so
/// c' = (c + 0.5) s - 0.5 and f' = f s per axis; distortion acts on normalized
/// coordinates and is unchanged.
models::PinholeCamera rescaled(const models::PinholeCamera& camera, int width, int height) {
  const double sx = static_cast<double>(width) / camera.width();
  const double sy = static_cast<double>(height) / camera.height();
  return models::PinholeCamera(width, height, camera.fx() * sx, camera.fy() * sy,
                               (camera.cx() + 0.5) * sx - 0.5, (camera.cy() + 0.5) * sy - 0.5,
                               camera.distortion());
}

struct Viewpoint {
  Eigen::Vector3d eye_world;
  Eigen::Vector3d look_at_world;
};

/// Corners of the bounding box of a link shape, in the link frame (meshes: none).
std::vector<Eigen::Vector3d> shapeCorners(const models::LinkShape& shape) {
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  switch (shape.type) {
    case models::ShapeType::box:
      half = 0.5 * shape.box_size_m;
      break;
    case models::ShapeType::cylinder:
      half = Eigen::Vector3d(shape.radius_m, shape.radius_m, 0.5 * shape.length_m);
      break;
    case models::ShapeType::sphere:
      half = Eigen::Vector3d::Constant(shape.radius_m);
      break;
    case models::ShapeType::mesh:
      return {shape.T_link_shape.translation()};
  }
  std::vector<Eigen::Vector3d> corners;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d sign(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
    corners.push_back(shape.T_link_shape * half.cwiseProduct(sign));
  }
  return corners;
}

/// The overview framing (file comment). The points of interest are the corners of the
/// robot's link shapes and the scene's features within kOverviewReach_m of the arm base.
/// The view direction is fixed (behind the arm, road side, above); the look-at point
/// and the distance are iterated until the projected points are centred and fill 90 %
/// of the image in its tighter direction.
Viewpoint overview(const models::RobotModel& robot, const models::Environment& scene, int width,
                   int height, double fov_deg) {
  const models::Kinematics kinematics(robot);
  const Eigen::Vector3d base =
      kinematics.worldBase(kinematics.platformPositions(robot.state)).translation();
  std::vector<Eigen::Vector3d> points{base};
  const auto add = [&](const Eigen::Vector3d& p) {
    if ((p - base).norm() <= kOverviewReach_m) points.push_back(p);
  };
  // The arm, its tool and the camera bar; not the platform, whose boom and truck
  // reach far down.
  std::vector<std::string> links{robot.arm.base_link};
  for (const models::JointSpec& joint : robot.arm.joints) links.push_back(joint.child_link);
  for (const models::JointSpec& joint : robot.tool.joints) links.push_back(joint.child_link);
  if (robot.stereo) links.push_back(robot.stereo->link);
  for (const models::LinkSpec& link : robot.links) {
    if (std::find(links.begin(), links.end(), link.name) == links.end()) continue;
    if (!kinematics.hasFrame(link.name)) continue;
    const Eigen::Isometry3d T_world_link = kinematics.fkWorld(robot.state, link.name);
    for (const models::LinkShape& shape : link.shapes) {
      for (const Eigen::Vector3d& corner : shapeCorners(shape)) add(T_world_link * corner);
    }
  }
  for (const models::Object& object : scene.objects()) {
    for (const models::Feature& feature : object.features) {
      if (scene.hasFrame(feature.name)) add(scene.worldPose(feature.name).translation());
    }
  }
  Eigen::Vector3d lo = points.front(), hi = points.front();
  for (const Eigen::Vector3d& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Eigen::Vector3d look_at = 0.5 * (lo + hi);
  const double tan_v = std::tan(0.5 * fov_deg * M_PI / 180.0);
  const double tan_h = tan_v * width / height;
  // Behind the arm (-x), on the road side (-y), above: the crossarm's front face (the
  // holes) is seen past the arm, the pole behind it.
  const Eigen::Vector3d direction = Eigen::Vector3d(-0.60, -0.45, 0.65).normalized();
  double distance = 1.1 * (hi - lo).norm() / std::min(tan_v, tan_h);
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Isometry3d T_world_cam =
        sim::Renderer::lookAt(look_at + distance * direction, look_at);
    const Eigen::Isometry3d T_cam_world = T_world_cam.inverse();
    Eigen::Vector2d n_lo(1e9, 1e9), n_hi(-1e9, -1e9);
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d q = T_cam_world * p;
      const Eigen::Vector2d n = q.head<2>() / std::max(q.z(), 1e-3);
      n_lo = n_lo.cwiseMin(n);
      n_hi = n_hi.cwiseMax(n);
    }
    const Eigen::Vector2d mid = 0.5 * (n_lo + n_hi);
    look_at +=
        distance * (mid.x() * T_world_cam.linear().col(0) + mid.y() * T_world_cam.linear().col(1));
    const double fill =
        std::max(0.5 * (n_hi.x() - n_lo.x()) / tan_h, 0.5 * (n_hi.y() - n_lo.y()) / tan_v);
    distance *= std::clamp(fill / 0.9, 0.5, 2.0);
  }
  return {look_at + distance * direction, look_at};
}

void writePng(const std::string& path, const models::Image& rgb) {
  cv::Mat image_bgr(rgb.height, rgb.width, CV_8UC3);  // OpenCV writes BGR
  for (int v = 0; v < rgb.height; ++v) {
    const std::uint8_t* src = rgb.data.data() + static_cast<size_t>(v) * rgb.width * 3;
    std::uint8_t* dst = image_bgr.ptr<std::uint8_t>(v);
    for (int u = 0; u < rgb.width; ++u) {
      dst[3 * u] = src[3 * u + 2];
      dst[3 * u + 1] = src[3 * u + 1];
      dst[3 * u + 2] = src[3 * u];
    }
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, image_bgr);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write " + path + ": " + e.what());
  }
  if (!ok) throw std::runtime_error("cannot write " + path);
}

void checkOutputPath(const std::string& out) {
  namespace fs = std::filesystem;
  std::string extension = fs::path(out).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension != ".png") {
    throw std::invalid_argument("--out: the image is written as PNG; give a .png file, got '" +
                                out + "'");
  }
  checkCreatableOutputPath(out, "--out");
}

}  // namespace

int render(const RenderArgs& args) {
  // Arguments first, before anything slow.
  const bool free_view = !args.eye.empty() || !args.look_at.empty();
  if (free_view && (args.eye.empty() || args.look_at.empty())) {
    throw std::invalid_argument("--eye and --look-at go together");
  }
  if (free_view && !args.view.empty()) {
    throw std::invalid_argument("give either --view or --eye/--look-at, not both");
  }
  const std::string view = free_view ? "" : (args.view.empty() ? "overview" : args.view);
  if (!free_view && view != "overview" && view != "left" && view != "right") {
    throw std::invalid_argument("--view: unknown view '" + view +
                                "'; the views are overview, left, right");
  }
  if (args.width_px < 0 || args.height_px < 0 || args.width_px > 8192 || args.height_px > 8192) {
    throw std::invalid_argument("--width/--height must be in 1 .. 8192 px");
  }
  if (args.fov_deg != 0 && !(args.fov_deg > 0 && args.fov_deg < 180)) {
    throw std::invalid_argument("--fov must be in (0, 180) degrees");
  }
  if (args.out.empty()) throw std::invalid_argument("--out: no output file given");
  checkOutputPath(args.out);
  Viewpoint viewpoint;
  if (free_view) {
    viewpoint = {parsePoint(args.eye, "--eye"), parsePoint(args.look_at, "--look-at")};
    if ((viewpoint.eye_world - viewpoint.look_at_world).norm() < 1e-9) {
      throw std::invalid_argument("--eye and --look-at are the same point");
    }
  }

  const models::RobotModel robot = models::loadRobot(args.robot_file);
  const models::Environment scene = models::Environment::load(args.scene_file);
  sim::World world = sim::World::build(robot, scene);

  models::Image rgb;
  std::string what;
  if (view == "left" || view == "right") {
    if (!robot.stereo) {
      throw std::invalid_argument("--view " + view + ": the robot " + robot.name + " (" +
                                  args.robot_file + ") has no stereo cameras");
    }
    const calibration::StereoCalibration calib =
        calibration::readStereoCalibration(robot.stereo->calibration_path);
    models::StereoRig rig = calib.rig;
    const int width = args.width_px > 0 ? args.width_px : rig.left.width();
    const int height = args.height_px > 0 ? args.height_px : rig.left.height();
    rig.left = rescaled(rig.left, width, height);
    rig.right = rescaled(calib.rig.right, width, height);
    sim::RendererOptions options;
    // Room for the ideal image that the lens distortion samples (larger than the output),
    // supersampled x2 (SimStereoCameraOptions::supersampling).
    options.max_width_px = std::max(64, 4 * width);
    options.max_height_px = std::max(64, 4 * height);
    sim::Renderer renderer(world, options);
    sim::SimStereoCamera camera(world, renderer,
                                {rig, rig, robot.stereo->frame, Eigen::Isometry3d::Identity()});
    models::StereoFrame frame;
    if (camera.grab(frame) != models::DeviceStatus::kOk) {
      throw std::runtime_error(camera.lastError());
    }
    rgb = view == "left" ? std::move(frame.left) : std::move(frame.right);
    what = "the " + view + " stereo camera (" + robot.stereo->calibration_path + ")";
  } else {
    const int width = args.width_px > 0 ? args.width_px : kDefaultWidthPx;
    const int height = args.height_px > 0 ? args.height_px : kDefaultHeightPx;
    const double fov_deg = args.fov_deg > 0 ? args.fov_deg : kDefaultFovDeg;
    if (!free_view) viewpoint = overview(robot, scene, width, height, fov_deg);
    sim::RendererOptions options;
    options.max_width_px = width;
    options.max_height_px = height;
    sim::Renderer renderer(world, options);
    const sim::RenderStatus status = renderer.renderView(
        world, viewpoint.eye_world, viewpoint.look_at_world, width, height, fov_deg, rgb);
    if (status != sim::RenderStatus::kOk) throw std::runtime_error(renderer.lastError());
    std::ostringstream s;
    s.precision(3);
    s << (free_view ? "eye " : "the overview, eye ") << viewpoint.eye_world.transpose()
      << " m looking at " << viewpoint.look_at_world.transpose() << " m";
    what = s.str();
  }
  createOutputFolders(args.out);
  writePng(args.out, rgb);
  std::cout << "wrote " << args.out << " (" << rgb.width << " x " << rgb.height << " px): " << what
            << "\n";
  return 0;
}

}  // namespace linework::apps
