// The simulated Find scenario shared by tests/vision/{hole_detection,find}_test.cpp and
// bench/vision_find_bench.cpp: the default scene (pole, crossarm with
// Hole_RoadSide_CrossArm) with the crossarm displaced from its Environment DB pose (the
// truth the Find must measure), the lw6_boom arm swung away so it does not hide the hole,
// and the nominal stereo pair placed at a seeded viewpoint about 1 m from the hole.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/perturbation.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/sim/world.hpp>
#include <linework/vision/hole_detection.hpp>

#ifndef LINEWORK_SOURCE_DIR
#define LINEWORK_SOURCE_DIR "."  // benchmarks run from the source tree
#endif

namespace linework::testing {

inline std::string sourcePath(const std::string& relative) {
  return std::string(LINEWORK_SOURCE_DIR) + "/" + relative;
}

struct FindSim {
  static constexpr const char* kFeature = "Hole_RoadSide_CrossArm";

  models::RobotModel robot;
  models::Environment nominal;  ///< What the Find is told (the Environment DB).
  models::Environment truth;    ///< What is rendered.
  models::StereoRig rig;
  std::unique_ptr<sim::World> world;
  std::unique_ptr<sim::Renderer> renderer;

  /// `T_db_true_crossarm`: how the true crossarm differs from the DB (in world, applied
  /// on the left of the DB pose).
  explicit FindSim(const Eigen::Isometry3d& T_true_db = defaultOffset())
      : robot(models::loadRobot(sourcePath("models/robots/lw6_boom/robot.yaml"))),
        nominal(
            models::Environment::load(sourcePath("models/scenes/pole_crossarm/environment.yaml"))),
        truth(nominal),
        rig(calibration::readStereoCalibration(sourcePath("models/robots/lw6_boom/stereo.yaml"))
                .rig) {
    truth.setWorldPose("CrossArm", T_true_db * nominal.worldPose("CrossArm"));
    // The arm swung to the field side and raised, out of the line of sight.
    robot.state.positions["joint_1"] = 80.0 * M_PI / 180.0;
    world = std::make_unique<sim::World>(sim::World::build(robot, truth));
    sim::RendererOptions options;
    // The ideal render of a supersampled (x2) camera with the lens's margin: ~2.1 x the image.
    options.max_width_px = 4 * rig.left.width();
    options.max_height_px = 4 * rig.left.height();
    renderer = std::make_unique<sim::Renderer>(*world, options);
  }

  /// 4 mm and 1 degree: a DB that is roughly right, as after a survey.
  static Eigen::Isometry3d defaultOffset() {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.003, -0.002, 0.0015);
    T.linear() = Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d(0.3, 0.2, 1).normalized())
                     .toRotationMatrix();
    // About the hole, so the hole moves by the translation only (plus a little).
    const Eigen::Vector3d h(1.0, 0.0, 0.6);
    T.translation() += h - T.linear() * h;
    return T;
  }

  Eigen::Isometry3d trueHole() const { return truth.worldPose(kFeature); }

  /// A left-camera pose seeing the hole from `range_m` (stereo bar centre to hole) at
  /// an azimuth/elevation off the hole axis (deg), the bar centred on the hole.
  Eigen::Isometry3d viewpoint(double range_m, double azimuth_deg, double elevation_deg) const {
    const Eigen::Isometry3d T_world_hole = nominal.worldPose(kFeature);
    const Eigen::Vector3d h = T_world_hole.translation();
    const double az = azimuth_deg * M_PI / 180, el = elevation_deg * M_PI / 180;
    // Opposite the hole axis (+x): the camera is at -x, turned by az about z, el up.
    const Eigen::Vector3d dir(-std::cos(el) * std::cos(az), -std::cos(el) * std::sin(az),
                              std::sin(el));
    const Eigen::Isometry3d T_world_bar = sim::Renderer::lookAt(h + range_m * dir, h);
    return T_world_bar * Eigen::Translation3d(-0.5 * rig.T_left_right.translation());
  }

  /// A seeded viewpoint: range in [0.9, 1.1] m, azimuth in +-[10, 35] deg, elevation in
  /// [5, 30] deg.
  Eigen::Isometry3d randomViewpoint(std::mt19937_64& rng) const {
    std::uniform_real_distribution<double> range(0.9, 1.1), az(10, 35), el(5, 30), side(0, 1);
    const double a = az(rng) * (side(rng) < 0.5 ? -1 : 1);
    return viewpoint(range(rng), a, el(rng));
  }

  /// Renders the pair from T_world_left with Gaussian image noise (grey levels).
  models::StereoFrame grab(const Eigen::Isometry3d& T_world_left, double noise_dn,
                           std::uint64_t seed) {
    sim::SimStereoCameraOptions options;
    options.pixel_noise_sigma = noise_dn;
    options.seed = seed;
    sim::SimStereoCamera camera(*world, *renderer, {rig, rig, "world", T_world_left}, options);
    models::StereoFrame frame;
    if (camera.grab(frame) != models::DeviceStatus::kOk)
      throw std::runtime_error("FindSim: " + camera.lastError());
    return frame;
  }
};

/// The main job's situation: the lw6_boom robot at its PRESENT state (robot.yaml), the
/// default scene, and the truth drawn from a perturbation spec (default:
/// sim/perturbations/default.yaml) with a seed: camera mount, intrinsics, T_left_right,
/// CrossArm and hole errors, image noise. The Find is told the nominal models: T_world_left
/// from the nominal kinematics of the Robot DB at the present state, the nominal
/// calibration and the Environment DB. One World and Renderer per draw (the truth differs).
struct PerturbedFindSim {
  static constexpr const char* kFeature = FindSim::kFeature;

  models::RobotModel robot;     ///< Nominal (what the Find is told).
  models::Environment nominal;  ///< Nominal Environment DB.
  models::StereoRig rig;        ///< Nominal calibration.
  sim::PerturbationSpec spec;

  explicit PerturbedFindSim(const std::string& spec_file = "sim/perturbations/default.yaml")
      : robot(models::loadRobot(sourcePath("models/robots/lw6_boom/robot.yaml"))),
        nominal(
            models::Environment::load(sourcePath("models/scenes/pole_crossarm/environment.yaml"))),
        rig(calibration::readStereoCalibration(sourcePath("models/robots/lw6_boom/stereo.yaml"))
                .rig),
        spec(sim::PerturbationSpec::load(sourcePath(spec_file))) {}

  /// What the controller believes: the nominal left camera pose at the present state.
  Eigen::Isometry3d believedWorldLeft() const {
    return models::Kinematics(robot).fkWorld(robot.state, robot.stereo->frame);
  }

  struct Draw {
    sim::Perturbation perturbation;
    models::Environment truth;
    Eigen::Isometry3d T_world_left_true;
    models::StereoFrame frame;
    Eigen::Isometry3d trueHole() const { return truth.worldPose(kFeature); }
  };

  /// Where the true hole's rim (radius 9 mm) is centred in each image: the true pose
  /// through the true rig (the perturbed calibration). ok is false when it does not project.
  struct TrueCentres {
    bool ok = false;
    Eigen::Vector2d left_px = Eigen::Vector2d::Zero(), right_px = Eigen::Vector2d::Zero();
  };
  TrueCentres trueCentres(const Draw& d) const {
    const models::StereoRig true_rig = sim::perturbRig(rig, d.perturbation);
    const Eigen::Vector3d h = d.T_world_left_true.inverse() * d.trueHole().translation();
    const Eigen::Vector3d n =
        d.T_world_left_true.linear().transpose() * d.trueHole().linear().col(2);
    const auto l = vision::projectCircle(true_rig.left, h, n, 0.009);
    const auto r = vision::projectCircle(true_rig.right, true_rig.T_right_left() * h,
                                         true_rig.T_right_left().linear() * n, 0.009);
    return {l.ok && r.ok, l.ellipse.centre_px, r.ellipse.centre_px};
  }

  /// Draws the truth with `seed`, builds its world and renders one stereo pair.
  Draw draw(std::uint64_t seed) const {
    Draw d;
    d.perturbation = sim::drawPerturbation(spec, seed, robot, nominal);
    d.truth = sim::perturbEnvironment(nominal, d.perturbation);
    const models::RobotModel true_robot = sim::perturbRobot(robot, d.perturbation);
    sim::World world = sim::World::build(true_robot, d.truth);
    sim::RendererOptions ropt;
    ropt.max_width_px = 4 * rig.left.width();
    ropt.max_height_px = 4 * rig.left.height();
    sim::Renderer renderer(world, ropt);
    sim::SimStereoCameraOptions copt = sim::simCameraOptions(d.perturbation);
    copt.seed = seed;
    copt.latency_frames = 0;  // one still pair: latency does not matter here
    sim::SimStereoCamera camera(
        world, renderer, sim::simCameraSetup(rig, d.perturbation, robot.stereo->frame), copt);
    if (camera.grab(d.frame) != models::DeviceStatus::kOk)
      throw std::runtime_error("PerturbedFindSim: " + camera.lastError());
    d.T_world_left_true = camera.trueWorldPoseLeft();
    return d;
  }
};

}  // namespace linework::testing
