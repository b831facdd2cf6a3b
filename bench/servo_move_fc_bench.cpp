// MoveFC (servo/move_fc.hpp) on the lw6_boom arm in the default simulated world
// (tests/servo/move_fc_trial.hpp): the M16 bolt into the crossarm's 18 mm hole.
//
//   MoveFCTrials             LINEWORK_TRIALS (100) seeded trials (LINEWORK_SEED): the believed
//                            hole off the true one by a lateral error uniform in [0, 2] mm at
//                            the entry and a tilt uniform in [0, 2] deg, in random directions,
//                            the first four at the 2 mm / 2 deg corners; the bolt starts on the
//                            believed axis 4 mm before the entry. A trial succeeds when MoveFC
//                            reports kInserted, the TRUE tip is >= 19.8 mm past the true
//                            entry and the TRUE contact force on the bolt (every 1 ms physics
//                            step) never exceeded 30 N. Prints one line per trial, then the
//                            success rate, times and peak forces (true and sensed).
//   MoveFCFromTwoCentimetres the same draws (the first tenth) from 2 cm before the entry,
//                            where MoveVF leaves the bolt.
//   MoveFCBlockedAndMissed   the two abort cases: a box in the bore 10 mm deep; the bolt 5 mm
//                            off the hole with a 1 mm spiral; and the spiral finding the hole
//                            3.5 mm off (beyond the chamfer's 2.5 mm catch). Prints status and
//                            message.
//   MoveFCInTheScenario      MoveFC in the InsertBolt scenario, the main job's wiring
//                            (system/scenario.hpp): the eight agents on the simulation run
//                            tasks/sheets/TaskOrder_InsertBolt.txt, LINEWORK_SCENARIO_TRIALS
//                            (20) trials from seed 1 of sim/perturbations/default.yaml (as
//                            `linework run --trials N --seed 1`: the same MoveFC figures). The
//                            rig trials above are controlled experiments of MoveFC's capture
//                            range; these predict the main job.
//   MoveFCControlPerPeriod   the control computation per period (F/T processing, model FK,
//                            admittance, the streamer's IK and limits): wall time of run()
//                            minus the time spent stepping the physics, per period (manual
//                            time), microseconds.
//
// Run from the source tree: build/<dir>/bench/servo_move_fc_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <servo/move_fc_trial.hpp>
#include <support/property.hpp>

#include <linework/sim_system/sim_hardware.hpp>
#include <linework/system/run.hpp>
#include <linework/system/scenario.hpp>

#include "stats.hpp"

namespace {

using namespace linework;
using namespace linework::testing::fc;
constexpr double kDeg = M_PI / 180.0;
constexpr double kDepthTolerance_m = 0.0002;  // belief vs truth over 2 deg (see the test)
constexpr double kForceBound_N = 30.0;

std::vector<TrialSetup> setups(int n) {
  auto rng = linework::testing::rng();
  std::vector<TrialSetup> out;
  for (int i = 0; i < n; ++i) {
    TrialSetup s;
    s.seed = std::uint64_t(1000 + i);
    if (i < 4) {  // corners: tilt about the offset direction, across it, both signs
      s.lateral_m = 0.002;
      s.tilt_rad = 2 * kDeg;
      s.lateral_dir_rad = 0.0;
      s.tilt_dir_rad = i * M_PI / 2;
    } else {
      s.lateral_m = linework::testing::uniform(rng, 0.0, 0.002);
      s.lateral_dir_rad = linework::testing::uniform(rng, -M_PI, M_PI);
      s.tilt_rad = linework::testing::uniform(rng, 0.0, 2 * kDeg);
      s.tilt_dir_rad = linework::testing::uniform(rng, -M_PI, M_PI);
    }
    out.push_back(s);
  }
  return out;
}

bool success(const TrialResult& r) {
  return r.summary.ok() && r.tip_in_hole.z() >= r.summary.depth_m - kDepthTolerance_m &&
         r.tip_in_hole.z() >= 0.020 - kDepthTolerance_m && r.true_peak_force_N <= kForceBound_N;
}

void MoveFCTrials(benchmark::State& state) {
  const int n = linework::testing::trials(100);
  for (auto _ : state) {
    int ok = 0, searched = 0;
    double t_sum = 0, t_max = 0, true_max = 0, true_sum = 0, sensed_max = 0, ctrl_sum = 0;
    std::printf(
        "trial  lateral_mm  tilt_deg  status        time_s  true_peak_N  sensed_peak_N  "
        "true_depth_mm\n");
    const auto list = setups(n);
    for (int i = 0; i < n; ++i) {
      const TrialResult r = runTrial(list[i]);
      const bool good = success(r);
      ok += good;
      searched += r.summary.searched;
      t_sum += r.summary.duration_s;
      t_max = std::max(t_max, r.summary.duration_s);
      true_max = std::max(true_max, r.true_peak_force_N);
      true_sum += r.true_peak_force_N;
      sensed_max = std::max(sensed_max, r.summary.peak_force_N);
      ctrl_sum += r.control_s / std::max(1, r.summary.periods);
      std::printf("%5d  %10.3f  %8.3f  %-12s  %6.2f  %11.1f  %13.1f  %13.2f%s\n", i,
                  list[i].lateral_m * 1e3, list[i].tilt_rad / kDeg,
                  std::string(servo::toString(r.summary.status)).c_str(), r.summary.duration_s,
                  r.true_peak_force_N, r.summary.peak_force_N, r.tip_in_hole.z() * 1e3,
                  good ? "" : ("  FAILED: " + r.summary.message).c_str());
    }
    std::printf(
        "MoveFC: %d/%d inserted 20 mm with true peak <= 30 N (%.1f%%), %d searched; time "
        "mean %.2f s, max %.2f s; true peak mean %.1f N, max %.1f N; sensed peak max "
        "%.1f N; control %.1f us/period (seed %llu)\n",
        ok, n, 100.0 * ok / n, searched, t_sum / n, t_max, true_sum / n, true_max, sensed_max,
        1e6 * ctrl_sum / n, static_cast<unsigned long long>(linework::testing::seed()));
    state.counters["success_pct"] = 100.0 * ok / n;
    state.counters["time_mean_s"] = t_sum / n;
    state.counters["time_max_s"] = t_max;
    state.counters["true_peak_max_N"] = true_max;
    state.counters["sensed_peak_max_N"] = sensed_max;
  }
}
BENCHMARK(MoveFCTrials)->Iterations(1)->Unit(benchmark::kSecond);

// From where MoveVF leaves the bolt: 2 cm before the entry (LINEWORK_TRIALS / 10 trials).
void MoveFCFromTwoCentimetres(benchmark::State& state) {
  const int n = std::max(1, linework::testing::trials(100) / 10);
  for (auto _ : state) {
    auto list = setups(n);
    int ok = 0;
    double t_sum = 0, true_max = 0, sensed_max = 0;
    for (auto& s : list) {
      s.gap_m = 0.020;
      const TrialResult r = runTrial(s);
      ok += success(r);
      t_sum += r.summary.duration_s;
      true_max = std::max(true_max, r.true_peak_force_N);
      sensed_max = std::max(sensed_max, r.summary.peak_force_N);
      std::printf(
          "  2 cm: lateral %.3f mm, tilt %.3f deg: %s, true peak %.1f N, true depth %.2f mm%s\n",
          s.lateral_m * 1e3, s.tilt_rad / kDeg, r.summary.report().c_str(), r.true_peak_force_N,
          r.tip_in_hole.z() * 1e3, success(r) ? "" : "  FAILED");
    }
    std::printf(
        "MoveFC from 2 cm: %d/%d inserted (%.1f%%); time mean %.2f s; true peak max %.1f N; "
        "sensed peak max %.1f N\n",
        ok, n, 100.0 * ok / n, t_sum / n, true_max, sensed_max);
    state.counters["success_pct"] = 100.0 * ok / n;
    state.counters["time_mean_s"] = t_sum / n;
    state.counters["true_peak_max_N"] = true_max;
  }
}
BENCHMARK(MoveFCFromTwoCentimetres)->Iterations(1)->Unit(benchmark::kSecond);

void MoveFCBlockedAndMissed(benchmark::State& state) {
  for (auto _ : state) {
    TrialSetup blocked;
    blocked.plug_depth_m = 0.010;
    const TrialResult a = runTrial(blocked);
    std::printf("blocked bore: %s; true peak %.1f N, arm speed after %.1e rad/s\n",
                a.summary.report().c_str(), a.true_peak_force_N, a.joint_speed_after_radps);
    TrialSetup off;
    off.lateral_m = 0.005;
    const TrialResult b = runTrial(off, [](servo::MoveFCRequest& r) { r.spiral_radius_m = 0.001; });
    std::printf("5 mm off, 1 mm spiral: %s; true peak %.1f N, arm speed after %.1e rad/s\n",
                b.summary.report().c_str(), b.true_peak_force_N, b.joint_speed_after_radps);
    TrialSetup wide;
    wide.lateral_m = 0.0035;
    wide.lateral_dir_rad = 1.0;
    const TrialResult c = runTrial(wide);
    std::printf("3.5 mm off, 3 mm spiral: %s; true peak %.1f N\n", c.summary.report().c_str(),
                c.true_peak_force_N);
    state.counters["blocked_status"] = double(a.summary.status);
    state.counters["missed_status"] = double(b.summary.status);
  }
}
BENCHMARK(MoveFCBlockedAndMissed)->Iterations(1)->Unit(benchmark::kSecond);

void MoveFCInTheScenario(benchmark::State& state) {
  const char* env = std::getenv("LINEWORK_SCENARIO_TRIALS");
  const int n = env ? std::max(1, std::atoi(env)) : 20;
  for (auto _ : state) {
    system::RunOptions o;
    o.sheet = "tasks/sheets/TaskOrder_InsertBolt.txt";
    o.trials = n;
    o.config.seed = 1;
    o.config.perturbation_file = "sim/perturbations/default.yaml";
    o.config.out_dir = (std::filesystem::temp_directory_path() / "linework_movefc_bench").string();
    o.config.pictures = false;
    o.hardware = sim_system::simHardwareFactory();
    const system::RunOutcome out = system::runTask(o);
    std::vector<double> depth, peak, sensed, duration;
    int inserted = 0, reached = 0;
    for (const system::TrialOutcome& t : out.trials) {
      const tasks::CommandRecord* fc = system::findRecord(t.report, "MoveFC");
      if (!fc || fc->status == tasks::CommandStatus::Skipped) continue;
      ++reached;
      inserted += t.succeeded();
      depth.push_back(system::resultNumber(*fc, "true_depth_mm"));
      peak.push_back(system::resultNumber(*fc, "true_peak_contact_force_N"));
      sensed.push_back(system::resultNumber(*fc, "peak_force_N"));
      duration.push_back(system::resultNumber(*fc, "t_end_s") -
                         system::resultNumber(*fc, "t_start_s"));
    }
    using linework::bench::mean;
    const auto pct = linework::bench::quantile;
    std::printf(
        "MoveFC in the InsertBolt scenario, %d trials from seed 1: reached %d, inserted (task "
        "and truth) %d; true depth mean %.2f mm, min %.2f mm; true peak contact force mean %.1f "
        "N, p95 %.1f N, p99 %.1f N, max %.1f N; sensed peak max %.1f N; time mean %.2f s\n",
        n, reached, inserted, mean(depth), pct(depth, 0), mean(peak), pct(peak, 0.95),
        pct(peak, 0.99), pct(peak, 1), pct(sensed, 1), mean(duration));
    state.counters["inserted_pct"] = 100.0 * inserted / n;
    state.counters["true_peak_p99_N"] = pct(peak, 0.99);
  }
}
BENCHMARK(MoveFCInTheScenario)->Iterations(1)->Unit(benchmark::kSecond);

void MoveFCControlPerPeriod(benchmark::State& state) {
  TrialSetup s;
  s.lateral_m = 0.002;
  s.tilt_rad = 2 * kDeg;
  int periods = 0;
  for (auto _ : state) {
    const TrialResult r = runTrial(s);
    periods = r.summary.periods;
    state.SetIterationTime(r.control_s / std::max(1, r.summary.periods));
  }
  state.counters["periods"] = periods;
}
BENCHMARK(MoveFCControlPerPeriod)->Iterations(5)->UseManualTime()->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
