// MoveVF benchmarks:
//  1. servo computation per iteration (features -> control law: undistortion, two stereo
//     triangulations, filter, the 8x6 interaction matrix from ViSP's vpFeaturePoint, its
//     SVD pseudo-inverse, the gain) in ms, Google Benchmark, on a fixed frame;
//  2. MoveVF in the InsertBolt scenario, the main job's wiring (system/scenario.hpp): the
//     eight agents on the simulation run the sheet's lines up to its first MoveVF, N seeded
//     trials (seeds S.., default 1.. as `linework run --trials N --seed 1`) of the
//     perturbation spec (default sim/perturbations/default.yaml); the truth observer's
//     figures: how often MoveVF aligned, the true tip's distance from the true hole axis and
//     angle, time to converge (robot time), and the hole input's own error. The same seeds
//     of `linework run` give the same MoveVF figures.
//
//   build/.../bench/servo_move_vf_bench [trials] [first_seed] [perturbation.yaml]
//       [--benchmark_filter=...]
// Run from the source tree.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/servo/move_vf.hpp>
#include <linework/servo/pose_streamer.hpp>
#include <linework/sim/servo_features.hpp>
#include <linework/sim/world.hpp>
#include <linework/sim_system/sim_hardware.hpp>
#include <linework/system/run.hpp>
#include <linework/system/scenario.hpp>

#include "stats.hpp"

namespace {

using namespace linework;

/// A feature source that replays one fixed frame (the bolt's true pixels at the start) so
/// the benchmark measures one MoveVF iteration: features -> control law, plus the
/// streamer's command (one IK). The world is not stepped. One item = one iteration
/// (1 / items_per_second is the time per iteration).
class FixedFrame final : public vision::ServoFeatureSource {
 public:
  explicit FixedFrame(vision::BoltImagePoints p) : p_(p) {}
  double tailOffset_m() const override { return 0.05; }
  models::DeviceStatus measure(vision::BoltImagePoints& p) override {
    p = p_;
    return models::DeviceStatus::kOk;
  }
  std::string sourceName() const override { return "fixed"; }
  std::string lastError() const override { return ""; }

 private:
  vision::BoltImagePoints p_;
};

void BM_MoveVFIteration(benchmark::State& state) {
  const models::RobotModel robot = models::loadRobot("models/robots/lw6_boom/robot.yaml");
  const models::Environment scene =
      models::Environment::load("models/scenes/pole_crossarm/environment.yaml");
  const models::StereoRig rig =
      calibration::readStereoCalibration(robot.stereo->calibration_path).rig;
  sim::World world = sim::World::build(robot, scene);
  const sim::SimStereoCameraSetup setup{rig, rig};
  const sim::HoleMeasurement hole =
      sim::measureHoleForServo(world, setup, "Hole_RoadSide_CrossArm");
  sim::SimBoltFeatures bolt(world, setup);
  vision::BoltImagePoints p;
  bolt.truePixels(p);
  FixedFrame frames(p);
  servo::PoseStreamer streamer(robot, world.arm(), "bolt_tip");
  streamer.start();
  servo::MoveVFRequest r;
  r.gain = {servo::GainLaw::kConstant, 1.0, 0.0, 0.0};
  r.filter_time_constant_s = 0.2;
  r.tolerance_px = 0.02;
  r.hold_frames = 10;
  r.T_left_hole = hole.T_left_hole * Eigen::Translation3d(0.01, 0.005, 0.03);
  r.max_velocity_mps = 1e-9;  // the arm stays put: each iteration is the same computation
  r.max_angular_velocity_radps = 1e-9;
  const servo::MoveVF vf(rig);
  const int per_run = 50;
  for (auto _ : state) {
    int n = 0;
    r.timeout_s = per_run * streamer.options().period_s;
    const servo::MoveVFSummary s = vf.run(r, streamer, frames, [&n] { return ++n < per_run + 10; });
    benchmark::DoNotOptimize(s.final_error_px);
  }
  state.SetItemsProcessed(state.iterations() * per_run);
}
BENCHMARK(BM_MoveVFIteration)->Unit(benchmark::kMillisecond);

/// N trials of the scenario up to MoveVF; prints the distributions.
void scenario(int n, std::uint64_t seed, const std::string& spec) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "linework_movevf_bench";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string sheet = (dir / "TaskOrder_MoveVFBench.txt").string();
  std::ofstream(sheet) << system::sheetUpTo("tasks/sheets/TaskOrder_InsertBolt.txt", "MoveVF", {},
                                            tasks::CommandRegistry::withBuiltins());
  system::RunOptions o;
  o.sheet = sheet;
  o.trials = n;
  o.config.seed = seed;
  o.config.perturbation_file = spec;
  o.config.out_dir = (dir / "out").string();
  o.config.pictures = false;
  o.hardware = sim_system::simHardwareFactory();
  const system::RunOutcome out = system::runTask(o);
  std::vector<double> mm, deg, t_conv, iterations, input_mm, find_mm;
  int aligned = 0, setup_failed = 0, within = 0;
  for (const system::TrialOutcome& t : out.trials) {
    const tasks::CommandRecord* vf = system::findRecord(t.report, "MoveVF");
    if (const tasks::CommandRecord* find = system::findRecord(t.report, "Find"))
      if (const double e = system::resultNumber(*find, "error_mm"); std::isfinite(e))
        find_mm.push_back(e);
    if (!vf || vf->status == tasks::CommandStatus::Skipped) {
      ++setup_failed;
      std::printf("seed %llu: set-up failed: %s\n", static_cast<unsigned long long>(t.seed),
                  t.report.message.c_str());
      continue;
    }
    const auto num = [&](const char* key) { return system::resultNumber(*vf, key); };
    mm.push_back(num("true_axis_distance_mm"));
    deg.push_back(num("true_axis_angle_deg"));
    input_mm.push_back(num("true_input_error_mm"));
    if (vf->status == tasks::CommandStatus::Succeeded) {
      ++aligned;
      t_conv.push_back(num("t_end_s") - num("t_start_s"));
      iterations.push_back(num("iterations"));
      within += mm.back() < 1.0 && deg.back() < 0.5;
    }
  }
  using linework::bench::mean;
  const auto pct = linework::bench::quantile;
  std::printf(
      "MoveVF in the InsertBolt scenario, %d trials from seed %llu (%s; the main job's Find, "
      "MoveP, camera rate and MoveVF line):\n",
      n, static_cast<unsigned long long>(seed), spec.c_str());
  std::printf("  set-up failures (Find, MoveP) %d\n", setup_failed);
  std::printf("  Find: error mean %.2f mm, p95 %.2f mm, max %.2f mm\n", mean(find_mm),
              pct(find_mm, 0.95), pct(find_mm, 1));
  std::printf("  MoveVF: aligned %d/%zu; aligned within 1.0 mm and 0.5 deg: %d\n", aligned,
              mm.size(), within);
  std::printf(
      "  MoveVF final: axis mean %.3f mm, p95 %.3f mm, p99 %.3f mm, max %.3f mm; angle mean "
      "%.3f deg, p95 %.3f deg, max %.3f deg\n",
      mean(mm), pct(mm, 0.95), pct(mm, 0.99), pct(mm, 1), mean(deg), pct(deg, 0.95), pct(deg, 1));
  std::printf("  the hole input's own error (against a perfect Find): mean %.3f mm, p95 %.3f mm\n",
              mean(input_mm), pct(input_mm, 0.95));
  std::printf(
      "  time to converge (robot time) mean %.2f s, median %.2f s, max %.2f s; iterations mean "
      "%.0f\n",
      mean(t_conv), pct(t_conv, 0.5), pct(t_conv, 1), mean(iterations));
  fs::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  const int n = argc > 1 ? std::atoi(argv[1]) : 100;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const std::string spec = argc > 3 ? argv[3] : "sim/perturbations/default.yaml";
  if (n > 0) scenario(n, seed, spec);
  return 0;
}
