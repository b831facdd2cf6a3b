// Jerk-limited trajectory generator (servo/trajectory.hpp): time per plan and accuracy.
//
// Distribution of the random cases (seeded, the same as tests/servo/trajectory_test.cpp):
// per DoF, limits log-uniform (V in [0.05, 5], A in [0.05, 20], J in [0.1, 200]), start
// position uniform in [-2, 2], start velocity and acceleration uniform within the limits and
// kept only if the start is feasible (|v0 + a0|a0|/(2J)| <= V), target position uniform in
// [-2, 2], target at rest.
//
// Timed (Google Benchmark, 4096 pre-drawn cases cycled):
//  - Plan1Dof: TrajectoryPlanner::plan for 1 DoF (time-optimal);
//  - Plan6Dof: plan for 6 DoF (time-optimal for each, then 5 stretched to the common T);
//  - Sample6Dof: JerkLimitedTrajectory::sample of a 6-DoF trajectory (control-rate cost).
// Read "us_per_dof" (counter) = microseconds per plan divided by the DoF count.
//
// Printed before the timings: an accuracy run over LINEWORK_BENCH_CASES (default 10^6)
// random cases for each of: 1 DoF (feasible start, rest-to-rest against the closed form,
// start outside the limits) and 6 DoF synchronised (feasible, outside): success fraction,
// max relative limit violation, max final-state error, max duration error vs. the closed
// form, fraction of DoFs that had to be padded (see trajectory.hpp).
//
// Anchor (Ruckig, not installed here; figures quoted in issue 6 as measured on this machine
// with Ruckig's own benchmark, whose targets have non-zero velocity/acceleration too):
// 0.8 us for 1 DoF, 6.9 us for 6 DoF, 100 % of 10^9 random cases, final-state error <= 1e-8.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <linework/servo/trajectory.hpp>

namespace ls = linework::servo;

namespace {

double logUniform(std::mt19937_64& g, double lo, double hi) {
  return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(g));
}
double uniform(std::mt19937_64& g, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(g);
}

struct Case {
  std::array<ls::DofState, 6> start;
  std::array<double, 6> target;
  std::array<ls::DofLimits, 6> limits;
};

enum class StartKind { kFeasible, kOutside, kRest };

Case randomCase(std::mt19937_64& g, StartKind kind) {
  Case c;
  for (int d = 0; d < 6; ++d) {
    ls::DofLimits& l = c.limits[d];
    l = ls::DofLimits{logUniform(g, 0.05, 5.0), logUniform(g, 0.05, 20.0),
                      logUniform(g, 0.1, 200.0)};
    ls::DofState& s = c.start[d];
    s.position = uniform(g, -2, 2);
    if (kind == StartKind::kFeasible) {
      do {
        s.velocity = uniform(g, -l.max_velocity, l.max_velocity);
        s.acceleration = uniform(g, -l.max_acceleration, l.max_acceleration);
      } while (std::abs(s.velocity + s.acceleration * std::abs(s.acceleration) / (2 * l.max_jerk)) >
               l.max_velocity);
    } else if (kind == StartKind::kOutside) {
      s.velocity = uniform(g, -3, 3) * l.max_velocity;
      s.acceleration = uniform(g, -3, 3) * l.max_acceleration;
    }
    c.target[d] = uniform(g, -2, 2);
  }
  return c;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> v = [] {
    std::mt19937_64 g(20261213);
    std::vector<Case> out;
    for (int i = 0; i < 4096; ++i) out.push_back(randomCase(g, StartKind::kFeasible));
    return out;
  }();
  return v;
}

void planBench(benchmark::State& state, std::size_t dof) {
  const auto& cs = cases();
  ls::TrajectoryPlanner planner;
  ls::JerkLimitedTrajectory traj;
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = cs[i++ & 4095];
    auto st = planner.plan(std::span(c.start.data(), dof), std::span(c.target.data(), dof),
                           std::span(c.limits.data(), dof), traj);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(traj);
  }
  state.counters["us_per_dof"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(dof),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void Plan1Dof(benchmark::State& state) { planBench(state, 1); }
void Plan6Dof(benchmark::State& state) { planBench(state, 6); }

void Sample6Dof(benchmark::State& state) {
  const Case& c = cases()[0];
  ls::TrajectoryPlanner planner;
  ls::JerkLimitedTrajectory traj;
  planner.plan(c.start, c.target, c.limits, traj);
  std::array<double, 6> p, v, a;
  double t = 0.0;
  const double dt = traj.duration() / 1000.0;
  for (auto _ : state) {
    auto st = traj.sample(t, p, v, a);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(p);
    t += dt;
    if (t > traj.duration()) t = 0.0;
  }
}

BENCHMARK(Plan1Dof)->Unit(benchmark::kMicrosecond);
BENCHMARK(Plan6Dof)->Unit(benchmark::kMicrosecond);
BENCHMARK(Sample6Dof)->Unit(benchmark::kNanosecond);

struct Accuracy {
  long cases = 0, ok = 0, dofs = 0, padded = 0;
  double v_viol = 0, a_viol = 0, j_viol = 0, pos_err = 0, vel_err = 0, acc_err = 0, t_err = 0;
  double continuity = 0;
  bool limits_apply = true;
};

void account(Accuracy& acc, const ls::DofProfile& p, const ls::DofLimits& l, bool limits_apply) {
  const ls::ProfileCheck c = ls::checkProfile(p, l);
  if (limits_apply) {
    acc.v_viol = std::max(acc.v_viol, c.velocity_violation);
    acc.a_viol = std::max(acc.a_viol, c.acceleration_violation);
  }
  acc.j_viol = std::max(acc.j_viol, c.jerk_violation);
  acc.pos_err = std::max(acc.pos_err, c.final_position_error);
  acc.vel_err = std::max(acc.vel_err, c.final_velocity_error);
  acc.acc_err = std::max(acc.acc_err, c.final_acceleration_error);
  acc.continuity = std::max(acc.continuity, c.continuity_error);
  acc.limits_apply = limits_apply;
  ++acc.dofs;
  acc.padded += p.sync == ls::DofSync::kPadded;
}

Accuracy run(long n, std::size_t dof, StartKind kind, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  ls::TrajectoryPlanner planner;
  ls::JerkLimitedTrajectory traj;
  Accuracy acc;
  for (long i = 0; i < n; ++i) {
    const Case c = randomCase(g, kind);
    const auto st = planner.plan(std::span(c.start.data(), dof), std::span(c.target.data(), dof),
                                 std::span(c.limits.data(), dof), traj);
    ++acc.cases;
    if (st != ls::TrajectoryStatus::kOk) continue;
    ++acc.ok;
    for (std::size_t d = 0; d < dof; ++d) {
      account(acc, traj.profile(static_cast<int>(d)), c.limits[d], kind != StartKind::kOutside);
      if (kind == StartKind::kRest && dof == 1) {
        const double T = ls::restToRestDuration(c.target[0] - c.start[0].position, c.limits[0]);
        acc.t_err = std::max(acc.t_err, std::abs(traj.duration() - T) / T);
      }
    }
  }
  return acc;
}

void print(const char* name, const Accuracy& a, bool rest_to_rest) {
  std::printf("%-34s cases %8ld  success %.7f  max viol ", name, a.cases,
              double(a.ok) / double(a.cases));
  if (a.limits_apply)
    std::printf("v %.1e a %.1e", a.v_viol, a.a_viol);
  else
    std::printf("v  (n/a)  a  (n/a) ");
  std::printf(" j %.1e  max final err p %.1e v %.1e a %.1e  knot snap %.1e", a.j_viol, a.pos_err,
              a.vel_err, a.acc_err, a.continuity);
  if (rest_to_rest) std::printf("  max |T - T_closed_form|/T %.1e", a.t_err);
  std::printf("  padded %ld of %ld DoFs\n", a.padded, a.dofs);
}

}  // namespace

int main(int argc, char** argv) {
  long n = 1000000;
  if (const char* s = std::getenv("LINEWORK_BENCH_CASES")) n = std::max(1L, std::atol(s));
  std::printf(
      "Accuracy over random cases (distribution in the file comment; violations are\n"
      "relative, max(0, |x|/limit - 1), v/a not applicable to starts outside the limits;\n"
      "final errors absolute (the integrated final knot); \"knot snap\": largest value\n"
      "zeroed at the end of a phase that must end at a = 0 or at rest, i.e. the rounding\n"
      "residue of v and a before the snap):\n");
  print("1 DoF, feasible start", run(n, 1, StartKind::kFeasible, 1), false);
  print("1 DoF, rest to rest", run(n, 1, StartKind::kRest, 2), true);
  print("1 DoF, start outside limits", run(n, 1, StartKind::kOutside, 3), false);
  print("6 DoF synchronised, feasible start", run(n, 6, StartKind::kFeasible, 4), false);
  print("6 DoF synchronised, outside limits", run(n, 6, StartKind::kOutside, 5), false);
  std::printf(
      "Anchor (Ruckig, quoted, not run here): 0.8 us for 1 DoF, 6.9 us for 6 DoF "
      "(1.15 us/DoF), 100%% of 10^9 cases, final-state error <= 1e-8.\n\n");
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
