// MoveVF benchmarks (issue 7):
//  1. servo computation per iteration (features -> control law: undistortion, two stereo
//     triangulations, filter, the 8x6 interaction matrix from ViSP's vpFeaturePoint, its
//     SVD pseudo-inverse, the gain) in ms, Google Benchmark, on a recorded-like frame;
//  2. the acceptance run: N seeded trials (default 100) of sim/perturbations/movevf.yaml,
//     MoveP then MoveVF, judged on the ground truth: success rate (within 0.3 mm of the
//     true hole axis and 0.5 deg of its direction), MoveP's error, time to converge.
//
//   build/.../bench/servo_move_vf_bench [trials] [bolt_sigma_px] [hole_sigma_px] [tolerance_px]
//       [settle_error_px] [settle_start_px]
//       [--benchmark_filter=...]
// Run from the source tree. Diagnostics (environment): LINEWORK_BENCH_VERBOSE=1 prints every
// trial with its MoveP standoff and roll and its end error split into the hole input's own
// error (the measurement against the same without noise) and the rest;
// LINEWORK_BENCH_SEED the first seed (1000); LINEWORK_BENCH_TIMEOUT_S MoveVF's timeout
// (30 s); LINEWORK_BENCH_HOLE_ROT_DEG the hole's orientation error per axis.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <vector>

#include "../apps/src/tune_vf_scenario.hpp"

namespace {

using namespace linework;
namespace vf = linework::apps::vf;

vf::Scenario load() {
  return vf::loadScenario("models/robots/lw6_boom/robot.yaml",
                          "models/scenes/pole_crossarm/environment.yaml",
                          "sim/perturbations/movevf.yaml");
}

double g_tolerance_px = 0.015;
servo::MoveVFRequest g_defaults;  // the settle fields (arguments 5 and 6)

servo::MoveVFRequest request() {
  servo::MoveVFRequest r = g_defaults;
  r.gain = {servo::GainLaw::kConstant, 1.0, 0.0, 0.0};
  r.filter_time_constant_s = 0.2;
  r.tolerance_px = g_tolerance_px;
  r.hold_frames = 10;
  r.timeout_s = 30.0;
  if (const char* v = std::getenv("LINEWORK_BENCH_TIMEOUT_S")) r.timeout_s = std::atof(v);
  return r;
}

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
  const vf::Scenario sc = load();
  sim::World world = sim::World::build(sc.robot, sc.scene);
  const sim::SimStereoCameraSetup setup{sc.rig, sc.rig};
  const sim::HoleMeasurement hole = sim::measureHoleForServo(world, setup, sc.hole);
  sim::SimBoltFeatures bolt(world, setup);
  vision::BoltImagePoints p;
  bolt.truePixels(p);
  FixedFrame frames(p);
  servo::PoseStreamer streamer(sc.robot, world.arm(), "bolt_tip");
  streamer.start();
  servo::MoveVFRequest r = request();
  r.T_left_hole = hole.T_left_hole * Eigen::Translation3d(0.01, 0.005, 0.03);
  r.max_velocity_mps = 1e-9;  // the arm stays put: each iteration is the same computation
  r.max_angular_velocity_radps = 1e-9;
  const servo::MoveVF vf(sc.rig);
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

void acceptance(int n, double bolt_sigma, double hole_sigma) {
  vf::Scenario sc = load();
  sc.bolt_sigma_px = bolt_sigma;
  sc.hole_sigma_px = hole_sigma;
  // Diagnostics: LINEWORK_BENCH_HOLE_ROT_DEG sets the hole's orientation error per axis.
  if (const char* rot = std::getenv("LINEWORK_BENCH_HOLE_ROT_DEG"))
    sc.hole_rotation_sigma_rad = std::atof(rot) * M_PI / 180;
  int aligned = 0, ok = 0, movep_far = 0, setup_failed = 0;
  std::vector<double> mm, deg, movep_mm, t_conv, iter_ms, settle_s, settle_frames, corrections;
  const int seed0 =
      std::getenv("LINEWORK_BENCH_SEED") ? std::atoi(std::getenv("LINEWORK_BENCH_SEED")) : 1000;
  for (int i = 0; i < n; ++i) {
    const vf::Trial t = vf::runTrial(sc, seed0 + i, request());
    if (!t.setup_ok) {
      ++setup_failed;
      std::printf("seed %d: set-up failed: %s\n", seed0 + i, t.message.c_str());
      continue;
    }
    movep_mm.push_back(t.movep_axis_error_m * 1e3);
    movep_far += t.movep_axis_error_m >= 3e-3;
    mm.push_back(t.axis_error_m * 1e3);
    deg.push_back(t.angle_rad * 180 / M_PI);
    if (t.vf.ok()) {
      ++aligned;
      t_conv.push_back(t.vf.duration_s);
    }
    if (t.vf.iterations > 0) iter_ms.push_back(1e3 * t.vf_wall_s / t.vf.iterations);
    const bool good = t.vf.ok() && t.axis_error_m < 0.3e-3 && t.angle_rad < 0.5 * M_PI / 180;
    ok += good;
    if (t.vf.settle_start_s >= 0) {
      settle_s.push_back(t.vf.duration_s - t.vf.settle_start_s);
      settle_frames.push_back(t.vf.settle_frames);
      corrections.push_back(t.vf.settle_corrections);
    }
    if (!good || std::getenv("LINEWORK_BENCH_VERBOSE")) {
      std::printf("seed %d: %.3f mm, %.3f deg; %s\n", seed0 + i, t.axis_error_m * 1e3,
                  t.angle_rad * 180 / M_PI, t.vf.report().c_str());
      // The input's own share: the hole measurement's goal offset and axis direction
      // against the exact (noise-free) measurement, next to the final tip offset and bolt
      // direction against the true axis (hole frame x, y; mm and deg).
      const Eigen::Vector2d dt = (t.tip_offset_m - t.hole_goal_offset_m) * 1e3;
      const Eigen::Vector2d da = (t.bolt_dir - t.hole_axis_dir) * 180 / M_PI;
      std::printf(
          "  MoveP standoff %.0f mm roll %.0f deg; hole input %.3f mm %.3f deg; tip (%.3f, "
          "%.3f) mm = input (%.3f, %.3f) + rest (%.3f, %.3f) [%.3f]; dir (%.3f, %.3f) deg = "
          "input (%.3f, %.3f) + rest (%.3f, %.3f) [%.3f]\n",
          t.movep_standoff_m * 1e3, t.movep_roll_rad * 180 / M_PI, t.hole_axis_error_m * 1e3,
          t.hole_angle_rad * 180 / M_PI, t.tip_offset_m.x() * 1e3, t.tip_offset_m.y() * 1e3,
          t.hole_goal_offset_m.x() * 1e3, t.hole_goal_offset_m.y() * 1e3, dt.x(), dt.y(), dt.norm(),
          t.bolt_dir.x() * 180 / M_PI, t.bolt_dir.y() * 180 / M_PI,
          t.hole_axis_dir.x() * 180 / M_PI, t.hole_axis_dir.y() * 180 / M_PI, da.x(), da.y(),
          da.norm());
    }
  }
  const auto mean = [](const std::vector<double>& v) {
    return v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  };
  const auto pct = [](std::vector<double> v, double q) {
    if (v.empty()) return double(NAN);
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, size_t(q * (v.size() - 1) + 0.5))];
  };
  std::printf(
      "MoveVF acceptance, %d trials (movevf.yaml, bolt %.3g px, hole %.3g px, constant gain 1, "
      "tolerance %.3g px x 10 frames, 40 Hz, 1 frame latency):\n",
      n, bolt_sigma, hole_sigma, g_tolerance_px);
  std::printf("  set-up failures %d\n", setup_failed);
  std::printf("  MoveP alone: off the true axis mean %.2f mm, min %.2f mm; >= 3 mm in %d/%zu\n",
              mean(movep_mm), pct(movep_mm, 0), movep_far, movep_mm.size());
  std::printf("  MoveVF: aligned %d/%zu; within 0.3 mm and 0.5 deg: %d/%d (%.1f%%)\n", aligned,
              mm.size(), ok, n, 100.0 * ok / n);
  std::printf(
      "  MoveVF final: axis mean %.3f mm, p99 %.3f mm, max %.3f mm; angle mean %.3f deg, "
      "p99 %.3f deg, max %.3f deg\n",
      mean(mm), pct(mm, 0.99), pct(mm, 1), mean(deg), pct(deg, 0.99), pct(deg, 1));
  std::printf(
      "  time to converge mean %.2f s, max %.2f s; servo computation (incl. streamer IK) "
      "%.3f ms per iteration\n",
      mean(t_conv), pct(t_conv, 1), mean(iter_ms));
  std::printf(
      "  settle phase in %zu trials: mean %.2f s (max %.2f s), %.0f frames averaged, %.1f "
      "corrections\n",
      settle_s.size(), mean(settle_s), pct(settle_s, 1), mean(settle_frames), mean(corrections));
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  const int n = argc > 1 ? std::atoi(argv[1]) : 100;
  const double bolt = argc > 2 ? std::atof(argv[2]) : 0.1;
  const double hole = argc > 3 ? std::atof(argv[3]) : 0.01;
  if (argc > 4) g_tolerance_px = std::atof(argv[4]);
  if (argc > 5) g_defaults.settle_error_px = std::atof(argv[5]);
  if (argc > 6) g_defaults.settle_start_px = std::atof(argv[6]);
  if (n > 0) acceptance(n, bolt, hole);
  return 0;
}
