// `linework inspect`: the set-up a task runs on, checked together. Until the
// InsertBolt task exists this is the main job: it loads the Robot DB, the
// Environment DB and the stereo calibration the robot file names, and reports where
// the target feature is relative to the bolt tip and whether both cameras see it.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/models/robot.hpp>

#include "commands.hpp"

namespace linework::apps {

namespace {

std::string mm(const Eigen::Vector3d& p_m) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f) mm", 1e3 * p_m.x(), 1e3 * p_m.y(),
                1e3 * p_m.z());
  return buf;
}

std::string direction(const Eigen::Vector3d& v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", v.x() + 0.0, v.y() + 0.0, v.z() + 0.0);
  return buf;
}

std::string fixed(double value, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::string pixelReport(const models::PinholeCamera& camera, const Eigen::Isometry3d& T_world_cam,
                        const Eigen::Vector3d& p_world) {
  const Eigen::Vector3d p_cam = models::inverse(T_world_cam) * p_world;
  const auto pixel = camera.project(p_cam);
  char buf[160];
  if (!pixel) {
    std::snprintf(buf, sizeof buf, "behind the camera (z = %.1f mm)", 1e3 * p_cam.z());
  } else {
    std::snprintf(buf, sizeof buf, "pixel (%.1f, %.1f) at %.0f mm depth, %s", pixel->x(),
                  pixel->y(), 1e3 * p_cam.z(),
                  camera.inImage(*pixel) ? "in the image" : "OUTSIDE the image");
  }
  return buf;
}

}  // namespace

int inspect(const InspectArgs& args) {
  const models::RobotModel robot = models::loadRobot(args.robot_file);
  const models::Environment scene = models::Environment::load(args.scene_file);
  const models::Kinematics kinematics(robot);

  const models::Object* owner = nullptr;
  const models::Feature* feature = scene.findFeature(args.feature, &owner);
  if (!feature) {
    throw models::ParseError({args.scene_file, 0, 0},
                             "no feature named '" + args.feature + "' in the scene");
  }

  // The robot DB places the vehicle in the world; the scene says where it assumes
  // the arm base is. Report both so a mismatch is visible.
  const Eigen::Isometry3d T_world_base =
      kinematics.worldBase(kinematics.platformPositions(robot.state));
  const double base_mismatch_m =
      (T_world_base.translation() - scene.T_world_robot_base().translation()).norm();

  const Eigen::Isometry3d T_world_hole = scene.worldPose(args.feature);
  std::ostringstream out;
  out << "Robot  " << robot.name << "  (" << args.robot_file << ")\n"
      << "Scene  " << scene.name() << "  (" << args.scene_file << ")\n"
      << "Arm base in world " << mm(T_world_base.translation()) << "; the scene assumes "
      << mm(scene.T_world_robot_base().translation())
      << (base_mismatch_m > 1e-3 ? "  <-- they differ" : "") << "\n\n";

  out << "Target " << args.feature << " on " << owner->name << ": "
      << models::toString(feature->type) << ", diameter " << 1e3 * feature->diameter_m
      << " mm, depth " << 1e3 * feature->depth_m << " mm\n"
      << "  centre in world " << mm(T_world_hole.translation()) << ", axis "
      << direction(T_world_hole.linear().col(2)) << "\n";

  const std::string tip_frame = robot.tool.tcp_frame.empty() ? "tool" : robot.tool.tcp_frame;
  for (const std::string& frame : {std::string("bolt_tip"), tip_frame}) {
    if (!kinematics.hasFrame(frame)) continue;
    const Eigen::Isometry3d T_world_tip = kinematics.fkWorld(robot.state, frame);
    const Eigen::Isometry3d T_tip_hole = models::inverse(T_world_tip) * T_world_hole;
    out << "  from " << frame << ": " << mm(T_tip_hole.translation()) << " in the " << frame
        << " frame, " << fixed(1e3 * T_tip_hole.translation().norm(), 1) << " mm away; axes "
        << fixed(
               models::rotationDistance(T_world_tip.linear(), T_world_hole.linear()) * 180.0 / M_PI,
               2)
        << " deg apart\n";
    break;
  }

  if (robot.stereo) {
    const calibration::StereoCalibration calib =
        calibration::readStereoCalibration(robot.stereo->calibration_path);
    const Eigen::Isometry3d T_world_left = kinematics.fkWorld(robot.state, robot.stereo->frame);
    const Eigen::Isometry3d T_world_right = T_world_left * calib.rig.T_left_right;
    out << "\nStereo pair (" << robot.stereo->calibration_path << "): " << calib.rig.left.width()
        << "x" << calib.rig.left.height() << ", baseline " << 1e3 * calib.rig.baselineMetres()
        << " mm\n"
        << "  left camera sees the hole at  "
        << pixelReport(calib.rig.left, T_world_left, T_world_hole.translation()) << "\n"
        << "  right camera sees the hole at "
        << pixelReport(calib.rig.right, T_world_right, T_world_hole.translation()) << "\n";
  } else {
    out << "\nThe robot has no stereo pair: Find cannot triangulate.\n";
  }
  out << "\nThe InsertBolt task (Find -> MoveP -> MoveVF -> MoveFC) is "
         "tasks/sheets/TaskOrder_InsertBolt.txt (linework tasks show InsertBolt); run it in "
         "simulation with: linework run tasks/sheets/TaskOrder_InsertBolt.txt --out DIR\n";
  std::cout << out.str();
  return 0;
}

}  // namespace linework::apps
