// The cloud-registration scenario shared by tests/vision/cloud_registration_test.cpp and
// bench/vision_cloud_registration_bench.cpp: the default scene with the crossarm moved by
// find_sim.hpp's FindSim::defaultOffset (4 mm / 1 deg off its Environment DB pose), the
// lw6_boom robot at its present state (robot.yaml: the arm ready below the hole), seen
// from the robot's stereo pair at its mast (the crossarm's road-side end ~1.55 m away,
// from above and the left) with the nominal calibration as the true one, 1 grey level of
// image noise. The model is the crossarm assembly (crossarm +
// insulators, tracker_model.hpp) in the crossarm's frame; the truth is T_left_crossarm of
// the rendered world; the priors are the truth perturbed by a seeded 10-20 mm translation
// and 1-2 deg rotation (uniform magnitudes, uniform directions).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include <linework/models/kinematics.hpp>
#include <linework/models/mesh.hpp>
#include <linework/models/pose.hpp>
#include <linework/vision/cloud_registration.hpp>
#include <linework/vision/tracker_model.hpp>

#include "vision/find_sim.hpp"

namespace linework::testing {

struct CloudRegistrationSim {
  static constexpr const char* kObject = "CrossArm";
  models::RobotModel robot;   ///< At its present state (robot.yaml): the arm ready.
  models::Environment truth;  ///< The DB with the crossarm moved by FindSim's offset.
  models::StereoRig rig;      ///< The nominal calibration, also the rendered one.
  std::unique_ptr<sim::World> world;
  std::unique_ptr<sim::Renderer> renderer;
  std::string model_file;  ///< The assembly's .cao (for the tracker).
  models::CaoModel cao;
  vision::SurfaceSamples samples;
  Eigen::Isometry3d T_world_left;

  CloudRegistrationSim()
      : robot(models::loadRobot(sourcePath("models/robots/lw6_boom/robot.yaml"))),
        truth(
            models::Environment::load(sourcePath("models/scenes/pole_crossarm/environment.yaml"))),
        rig(calibration::readStereoCalibration(sourcePath("models/robots/lw6_boom/stereo.yaml"))
                .rig) {
    truth.setWorldPose(kObject, FindSim::defaultOffset() * truth.worldPose(kObject));
    world = std::make_unique<sim::World>(sim::World::build(robot, truth));
    sim::RendererOptions options;
    options.max_width_px = 4 * rig.left.width();
    options.max_height_px = 4 * rig.left.height();
    renderer = std::make_unique<sim::Renderer>(*world, options);
    cao = vision::assemblyTrackerModel(truth, kObject);
    model_file = (std::filesystem::temp_directory_path() /
                  ("linework_cloud_registration_" + std::to_string(::getpid()) + ".cao"))
                     .string();
    models::writeCao(model_file, cao);
    samples = vision::sampleSurface(cao, 0.005);
    T_world_left = models::Kinematics(robot).fkWorld(robot.state, robot.stereo->frame);
  }
  ~CloudRegistrationSim() { std::filesystem::remove(model_file); }
  CloudRegistrationSim(const CloudRegistrationSim&) = delete;
  CloudRegistrationSim& operator=(const CloudRegistrationSim&) = delete;

  Eigen::Isometry3d truthPose() const { return T_world_left.inverse() * truth.worldPose(kObject); }
  /// The pair from the mast with `noise_dn` grey levels of noise (and the left depth).
  models::StereoFrame grab(std::uint64_t seed, double noise_dn = 1.0, bool depth = false,
                           const models::StereoRig* other_rig = nullptr) {
    sim::SimStereoCameraOptions options;
    options.pixel_noise_sigma = noise_dn;
    options.seed = seed;
    options.depth = depth;
    const models::StereoRig& r = other_rig ? *other_rig : rig;
    sim::SimStereoCamera camera(*world, *renderer, {r, r, "world", T_world_left}, options);
    models::StereoFrame frame;
    if (camera.grab(frame) != models::DeviceStatus::kOk)
      throw std::runtime_error("CloudRegistrationSim: " + camera.lastError());
    return frame;
  }

  /// The renderer's left depth as a cloud (every 2nd pixel), each point moved along its
  /// ray by Gaussian noise of SGBM's depth error for disparity_sigma_px: z^2 / (f b) sigma_d.
  std::vector<Eigen::Vector3d> noisyDepthCloud(const models::StereoFrame& frame,
                                               double disparity_sigma_px,
                                               std::uint64_t seed) const {
    std::vector<Eigen::Vector3d> cloud = vision::depthCloud(rig.left, frame.depth_left, 2);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g;
    const double fb = rig.left.fx() * rig.baselineMetres();
    for (auto& p : cloud) p *= 1 + p.z() / fb * disparity_sigma_px * g(rng);
    return cloud;
  }

  /// The truth perturbed in the left camera frame: T_prior = D T_truth, D a rotation of
  /// 1-2 deg about a random axis through the object's origin and a 10-20 mm translation.
  Eigen::Isometry3d prior(std::mt19937_64& rng) const {
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> mt(0.010, 0.020), mr(1.0, 2.0);
    Eigen::Vector3d dt(g(rng), g(rng), g(rng)), dr(g(rng), g(rng), g(rng));
    dt = dt.normalized() * mt(rng);
    dr = dr.normalized() * mr(rng) * M_PI / 180;
    const Eigen::Isometry3d T = truthPose();
    Eigen::Isometry3d P = T;
    P.linear() = models::fromRotationVector(Eigen::Vector3d::Zero(), dr).linear() * T.linear();
    P.translation() = T.translation() + dt;
    return P;
  }

  /// Error of `T` against the truth, in the object frame: translation (m) and rotation
  /// vector (rad) of T_truth^-1 T.
  struct Error {
    Eigen::Vector3d t_obj = Eigen::Vector3d::Zero(), r_obj = Eigen::Vector3d::Zero();
    double translation_mm() const { return t_obj.norm() * 1e3; }
    double rotation_deg() const { return r_obj.norm() * 180 / M_PI; }
  };
  Error error(const Eigen::Isometry3d& T) const {
    const Eigen::Isometry3d E = truthPose().inverse() * T;
    return {E.translation(), models::toRotationVector(E.linear())};
  }
};

}  // namespace linework::testing
