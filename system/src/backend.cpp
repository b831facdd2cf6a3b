#include "backend.hpp"

#include <thread>

namespace linework::system {

SimBackend::SimBackend(models::RobotModel nominal_robot_in, models::Environment nominal_env_in,
                       models::StereoRig nominal_rig_in, sim::Perturbation p, bool realtime_in)
    : nominal_robot(std::move(nominal_robot_in)),
      true_robot(sim::perturbRobot(nominal_robot, p)),
      nominal_env(std::move(nominal_env_in)),
      true_env(sim::perturbEnvironment(nominal_env, p)),
      nominal_rig(std::move(nominal_rig_in)),
      true_rig(sim::perturbRig(nominal_rig, p)),
      perturbation(std::move(p)),
      world(sim::World::build(true_robot, true_env,
                              sim::worldOptions(perturbation,
                                                [&] {
                                                  sim::WorldOptions o;
                                                  o.seed = perturbation.seed;
                                                  return o;
                                                }()))),
      realtime(realtime_in),
      wall_start(std::chrono::steady_clock::now()) {
  sim_start_s = world.time_s();
}

void SimBackend::step(int n) {
  double sim_elapsed = 0.0;
  {
    std::lock_guard<std::mutex> lock(mutex);
    world.step(n);
    sim_elapsed = world.time_s() - sim_start_s;
  }
  if (realtime) {
    const auto due = wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(sim_elapsed));
    std::this_thread::sleep_until(due);
  }
}

Eigen::Isometry3d SimBackend::truePose(const std::string& frame) {
  std::lock_guard<std::mutex> lock(mutex);
  return world.trueWorldPose(frame);
}

}  // namespace linework::system
