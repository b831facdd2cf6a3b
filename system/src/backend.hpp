// The simulated hardware shared by the hardware agents of one process (system.hpp).
#pragma once

#include <Eigen/Geometry>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/hardware.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/perturbation.hpp>
#include <linework/sim/world.hpp>

namespace linework::system {

/// The truth: World built from the perturbed models. Every access to `world` is under
/// `mutex` (the World is not thread-safe).
struct SimBackend {
  models::RobotModel nominal_robot, true_robot;
  models::Environment nominal_env, true_env;
  models::StereoRig nominal_rig, true_rig;
  sim::Perturbation perturbation;
  sim::World world;
  std::mutex mutex;
  bool realtime = false;
  std::chrono::steady_clock::time_point wall_start;
  double sim_start_s = 0.0;

  SimBackend(models::RobotModel nominal_robot, models::Environment nominal_env,
             models::StereoRig nominal_rig, sim::Perturbation p, bool realtime);

  /// Steps the physics n steps under the mutex (paced to the wall clock when realtime).
  void step(int n);
  /// True pose of a world frame, under the mutex.
  Eigen::Isometry3d truePose(const std::string& frame);
};

}  // namespace linework::system
