// Physics throughput of the simulated world (sim/world.hpp): steps per second and the
// real-time factor (steps/s * timestep; >= 10 is the aim, so that a 10 s insertion runs
// in under a second). Three cases:
//   DefaultWorldStep/1     the default world (lw6_boom + pole_crossarm) holding its DB state,
//                          one World::step() per call (as a 1 kHz control loop would call it);
//   DefaultWorldStep/100   the same, 100 steps per call (physics only: the end-of-call
//                          kinematics update is amortised);
//   BoltInHoleStep         a gantry rig carrying lw6_boom's tool with the bolt 10 mm deep in
//                          the crossarm's hole, shank pressed on the wall (contacts active);
//   DefaultWorldBuild      World::build (MJCF generation twice and two MuJoCo compiles).
// No anchor: raw mj_step is not reachable from here (MuJoCo stays private to sim/); the
// MuJoCo timers in the README's figures come from the same run.
//
// Run from the source tree: build/<dir>/bench/sim_physics_bench
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>
#include <support/insertion_rig.hpp>

#include <linework/models/kinematics.hpp>
#include <linework/sim/world.hpp>

namespace {

using namespace linework;

std::string dataPath(const std::string& relative) {
  if (std::filesystem::exists(relative)) return relative;
  // Not run from the source tree: this file is <source>/bench/sim_physics_bench.cpp.
  return (std::filesystem::path(__FILE__).parent_path().parent_path() / relative).string();
}

const models::RobotModel& lw6() {
  static const models::RobotModel r =
      models::loadRobot(dataPath("models/robots/lw6_boom/robot.yaml"));
  return r;
}
const models::Environment& scene() {
  static const models::Environment e =
      models::Environment::load(dataPath("models/scenes/pole_crossarm/environment.yaml"));
  return e;
}

using Clock = std::chrono::steady_clock;

/// steps_per_s and realtime_factor = simulated time / wall time of the timed loop.
void report(benchmark::State& state, const sim::World& w, double sim_start_s,
            Clock::time_point t0) {
  const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double sim_s = w.time_s() - sim_start_s;
  state.counters["steps_per_s"] = sim_s / 0.001 / wall_s;  // WorldOptions' 1 ms step
  state.counters["realtime_factor"] = sim_s / wall_s;
}

void DefaultWorldStep(benchmark::State& state) {
  sim::World w = sim::World::build(lw6(), scene());
  const int n = int(state.range(0));
  const double sim_start = w.time_s();
  const auto t0 = Clock::now();
  for (auto _ : state) {
    w.step(n);
    benchmark::ClobberMemory();
  }
  report(state, w, sim_start, t0);
}
BENCHMARK(DefaultWorldStep)->Arg(1)->Arg(100)->Unit(benchmark::kMicrosecond);

void BoltInHoleStep(benchmark::State& state) {
  const Eigen::Isometry3d T_world_hole = scene().worldPose("Hole_RoadSide_CrossArm");
  const Eigen::Vector3d start = T_world_hole * Eigen::Vector3d(0, 0.002, -0.005);
  const Eigen::Vector3d deep = T_world_hole * Eigen::Vector3d(0, 0.002, 0.010);
  const models::RobotModel rig =
      testing::gantryRig(lw6(), {start, 2.0});  // 2 N laterally: the chamfer centres it
  sim::World w = sim::World::build(rig, scene());
  const Eigen::Vector3d tip0 =
      models::Kinematics(rig).fk(Eigen::VectorXd::Zero(3), "bolt_tip").translation();
  w.arm().commandPosition(deep - tip0);
  w.step(1000);  // centred by the chamfer, 10 mm in, shank on the wall
  const std::size_t contacts = w.trueBoltContacts().size();
  const double sim_start = w.time_s();
  const auto t0 = Clock::now();
  for (auto _ : state) {
    w.step(1);
    benchmark::ClobberMemory();
  }
  report(state, w, sim_start, t0);
  state.counters["bolt_contacts"] = double(contacts);
  state.counters["tip_depth_mm"] =
      1e3 * (T_world_hole.inverse() * w.trueWorldPose("bolt_tip").translation()).z();
}
BENCHMARK(BoltInHoleStep)->Unit(benchmark::kMicrosecond);

void DefaultWorldBuild(benchmark::State& state) {
  for (auto _ : state) {
    sim::World w = sim::World::build(lw6(), scene());
    benchmark::DoNotOptimize(w.time_s());
  }
}
BENCHMARK(DefaultWorldBuild)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
