// MoveP accuracy in simulation (issue 6): seeded MoveP targets around
// Hole_RoadSide_CrossArm (standoff 2..6 cm, axis shifted up to 1.5 cm and tilted up to
// 5 deg, roll +-45 deg, 2..10 cm/s), executed by the arm controller on the MuJoCo world
// built from the same DBs (the simulated robot equals its model). Prints, per target and
// in total, the final position / attitude error of the bolt tip against the simulation's
// ground truth, the tracking error, and the time (planned, simulated, wall). Then a Google
// Benchmark of MoveP::plan (trajectory, IK at every 10 ms period and the limit checks).
//
//   build/release/bench/servo_move_p_bench [--benchmark_filter=...]
//   LINEWORK_TRIALS=<n> (default 20), LINEWORK_SEED=<seed>.
// Run from the source tree (models/ paths are relative to it). Never fails on time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <support/property.hpp>
#include <vector>

#include <linework/models/pose.hpp>
#include <linework/servo/move_p.hpp>
#include <linework/sim/world.hpp>

#include "support/default_models.hpp"

namespace {

using namespace linework;
constexpr double kDeg = M_PI / 180.0;
const char* kHole = "Hole_RoadSide_CrossArm";

using linework::testing::lw6;
const models::Environment& scene() { return linework::testing::poleCrossarm(); }

servo::MovePRequest randomTarget(std::mt19937_64& rng) {
  namespace lt = linework::testing;
  servo::MovePRequest r;
  r.instruction_frame = kHole;
  r.robot_frame = "bolt_tip";
  r.motion = {lt::uniform(rng, 2.0, 10.0), 10.0, 100.0};
  const Eigen::Vector3d shift(lt::uniform(rng, -0.015, 0.015), lt::uniform(rng, -0.015, 0.015),
                              0.0);
  const Eigen::Vector3d tilt(lt::uniform(rng, -5, 5) * kDeg, lt::uniform(rng, -5, 5) * kDeg, 0.0);
  r.T_frame_target =
      models::fromRotationVector(shift, tilt) *
      servo::approachPose(lt::uniform(rng, 0.02, 0.06), lt::uniform(rng, -45, 45) * kDeg);
  return r;
}

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void accuracy() {
  const int n = linework::testing::trials(20);
  auto rng = linework::testing::rng();
  sim::World world = sim::World::build(lw6(), scene());
  servo::ArmController controller(lw6(), world.arm());
  const servo::MoveP move_p(lw6(), scene());
  std::printf(
      "MoveP accuracy in simulation (robot = model), %d seeded targets around %s, "
      "seed %llu, control period 10 ms, physics 1 ms\n",
      n, kHole, static_cast<unsigned long long>(linework::testing::seed()));
  std::printf("%3s %8s %9s %9s %9s %9s %10s %10s %10s %9s\n", "#", "path_mm", "v_cm/s", "plan_ms",
              "T_plan_s", "T_sim_s", "wall_s", "err_mm", "err_deg", "track_mrad");
  std::vector<double> ep, er, plan_ms, sim_s, wall_s;
  int done = 0;
  for (int i = 0; i < n; ++i) {
    const servo::MovePRequest r = randomTarget(rng);
    const auto t0 = std::chrono::steady_clock::now();
    const servo::MovePPlan plan = move_p.plan(r, controller);
    const auto t1 = std::chrono::steady_clock::now();
    const double sim0 = world.time_s();
    const servo::MovePSummary s = move_p.execute(plan, controller, [&] {
      world.step(10);
      return true;
    });
    const auto t2 = std::chrono::steady_clock::now();
    if (s.status != servo::MovePStatus::kDone) {
      std::printf("%3d %s\n", i, s.report().c_str());
      continue;
    }
    ++done;
    const Eigen::Isometry3d T_target = world.trueWorldPose(kHole) * r.T_frame_target;
    const Eigen::Isometry3d T_tip = world.trueWorldPose("bolt_tip");
    ep.push_back((T_tip.translation() - T_target.translation()).norm());
    er.push_back(models::rotationDistance(T_tip.rotation(), T_target.rotation()));
    plan_ms.push_back(seconds(t0, t1) * 1e3);
    sim_s.push_back(world.time_s() - sim0);
    wall_s.push_back(seconds(t1, t2));
    std::printf("%3d %8.1f %9.2f %9.2f %9.3f %9.3f %10.3f %10.5f %10.6f %9.3f\n", i,
                s.path_length_m * 1e3, r.motion.velocity_cmps, plan_ms.back(), s.planned_duration_s,
                sim_s.back(), wall_s.back(), ep.back() * 1e3, er.back() / kDeg,
                s.tracking.max_error * 1e3);
  }
  auto max = [](const std::vector<double>& v) {
    return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
  };
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? NAN : s / double(v.size());
  };
  int within = 0;
  for (size_t i = 0; i < ep.size(); ++i) within += ep[i] < 0.5e-3 && er[i] < 0.1 * kDeg;
  std::printf(
      "summary: %d/%d done, %d within 0.5 mm and 0.1 deg; position error mean %.5f max "
      "%.5f mm; attitude error mean %.6f max %.6f deg; plan %.2f ms mean; simulated "
      "%.3f s mean; wall %.3f s mean (%.1fx real time)\n\n",
      done, n, within, mean(ep) * 1e3, max(ep) * 1e3, mean(er) / kDeg, max(er) / kDeg,
      mean(plan_ms), mean(sim_s), mean(wall_s), mean(sim_s) / mean(wall_s));
}

void BM_MovePPlan(benchmark::State& state) {
  sim::World world = sim::World::build(lw6(), scene());
  servo::ArmController controller(lw6(), world.arm());
  const servo::MoveP move_p(lw6(), scene());
  servo::MovePRequest r;
  r.instruction_frame = kHole;
  r.robot_frame = "bolt_tip";
  r.T_frame_target = servo::approachPose(0.02);
  for (auto _ : state) {
    servo::MovePPlan p = move_p.plan(r, controller);
    benchmark::DoNotOptimize(p.joint_path.positions.data());
    state.counters["periods"] = p.joint_path.samples();
  }
}
BENCHMARK(BM_MovePPlan)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  accuracy();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
