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
  using Clock = std::chrono::steady_clock;
  Clock::time_point due;
  {
    std::lock_guard<std::mutex> lock(mutex);
    world.step(n);
    if (!realtime) return;
    const auto sim_elapsed = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(world.time_s() - sim_start_s));
    const auto now = Clock::now();
    due = wall_start + sim_elapsed;
    // Behind the wall clock by more than 50 ms (the simulation waited for a command, or
    // the machine is slow): pace from now on instead of catching up at full speed, so a
    // motion always takes its simulated time in wall time.
    if (due + std::chrono::milliseconds(50) < now) {
      wall_start = now - sim_elapsed;
      due = now;
    }
  }
  std::this_thread::sleep_until(due);
}

Eigen::Isometry3d SimBackend::truePose(const std::string& frame) {
  std::lock_guard<std::mutex> lock(mutex);
  return world.trueWorldPose(frame);
}

}  // namespace linework::system
