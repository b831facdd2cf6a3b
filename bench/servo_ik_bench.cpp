// IK success rate and time on random reachable poses of the lw6_boom arm (ABB IRB 2400
// class), tool frame "tool":
//   - linework::servo::IkSolver (numerical, LM with limits + random restarts, 5 ms budget),
//   - linework::servo::AnalyticIk::solveNearest (closed form, nearest to the seed),
//   - the anchor, KDL's ChainIkSolverPos_NR_JL alone (ChainFkSolverPos_recursive +
//     ChainIkSolverVel_pinv, 100 iterations, eps 1e-6), no restarts,
// on the same poses and the same seeds. Poses: q uniform within the Robot DB's limits
// (seeded), T = Kinematics::fk(q). Seeds: another uniform q per pose. Success: the
// answer is within the joint limits and KDL's FK of it is within 1e-5 m and 1e-4 rad
// of T. Times are wall time per call (steady_clock), one thread.
// Poses: LINEWORK_TRIALS (default 10 000), seed LINEWORK_SEED. Run from the source tree.
// Then Google Benchmark timings of the same calls cycling through 1000 of the poses.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <string>
#include <vector>

#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/ik.hpp>

#include "support/property.hpp"

namespace {

using namespace linework;
using Clock = std::chrono::steady_clock;

constexpr double kTolP = 1e-5, kTolR = 1e-4;

KDL::Frame toKdl(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0),
                                  R(2, 1), R(2, 2)),
                    KDL::Vector(T.translation().x(), T.translation().y(), T.translation().z()));
}

/// The KDL chain base -> frame from the Robot DB (as models/src/kinematics.cpp does: a
/// fixed segment with the joint origin, then the joint with an identity tip).
KDL::Chain kdlChain(const models::Kinematics& kin, const std::string& frame) {
  KDL::Chain chain;
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(kin.armDof());
  Eigen::Isometry3d T_prev = Eigen::Isometry3d::Identity();
  for (const std::string& name : kin.armJointNames()) {
    const models::JointSpec* j = kin.model().findJoint(name);
    const Eigen::Isometry3d T_base_joint = kin.fk(q0, j->child_link);
    chain.addSegment(
        KDL::Segment(KDL::Joint(KDL::Joint::None), toKdl(T_prev.inverse() * T_base_joint)));
    chain.addSegment(KDL::Segment(
        KDL::Joint(name, KDL::Vector::Zero(), KDL::Vector(j->axis.x(), j->axis.y(), j->axis.z()),
                   KDL::Joint::RotAxis),
        KDL::Frame::Identity()));
    T_prev = T_base_joint;
  }
  chain.addSegment(
      KDL::Segment(KDL::Joint(KDL::Joint::None), toKdl(T_prev.inverse() * kin.fk(q0, frame))));
  return chain;
}

struct Case {
  Eigen::Isometry3d T;
  Eigen::VectorXd q_seed;
};

/// Thread CPU time, s: on a shared machine the wall time includes time the thread was
/// not running, the CPU time does not.
double cpuNow() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Timer {
  Clock::time_point w0 = Clock::now();
  double c0 = cpuNow();
  double wall() const { return std::chrono::duration<double>(Clock::now() - w0).count(); }
  double cpu() const { return cpuNow() - c0; }
};

struct Stats {
  std::string name;
  int ok = 0, n = 0;
  std::vector<double> t, c;
  void add(bool success, const Timer& timer) {
    const double cpu = timer.cpu(), wall = timer.wall();
    ++n;
    ok += success ? 1 : 0;
    t.push_back(wall);
    c.push_back(cpu);
  }
  static void stats(std::vector<double>& v, double& mean, double& median, double& p99,
                    double& max) {
    std::sort(v.begin(), v.end());
    double sum = 0.0;
    for (double x : v) sum += x;
    mean = sum / static_cast<double>(v.size()) * 1e6;
    median = v[v.size() / 2] * 1e6;
    p99 = v[static_cast<size_t>(0.99 * static_cast<double>(v.size() - 1))] * 1e6;
    max = v.back() * 1e6;
  }
  void print() {
    double m, med, p99, mx, cm, cmed, cp99, cmx;
    stats(t, m, med, p99, mx);
    stats(c, cm, cmed, cp99, cmx);
    std::printf(
        "%-36s %6d/%-6d %8.3f %%  wall mean %8.2f max %9.2f | cpu mean %8.2f median "
        "%8.2f p99 %9.2f max %9.2f us\n",
        name.c_str(), ok, n, 100.0 * ok / n, m, mx, cm, cmed, cp99, cmx);
  }
};

struct Setup {
  models::Kinematics kin;
  servo::IkSolver numerical;
  servo::AnalyticIk analytic;
  std::vector<Case> cases;
  Eigen::VectorXd lower, upper;

  Setup()
      : kin(models::loadRobot("models/robots/lw6_boom/robot.yaml")),
        numerical(kin, "tool"),
        analytic(*servo::AnalyticIk::create(kin, "tool")) {
    lower = numerical.lowerLimits();
    upper = numerical.upperLimits();
    auto rng = testing::rng();
    const int n = testing::trials(10000);
    const auto draw = [&] {
      Eigen::VectorXd q(6);
      for (int i = 0; i < 6; ++i) q[i] = testing::uniform(rng, lower[i], upper[i]);
      return q;
    };
    for (int k = 0; k < n; ++k) {
      const Eigen::VectorXd q = draw();
      cases.push_back({kin.fk(q, "tool"), draw()});
    }
  }

  bool valid(const Eigen::Isometry3d& T, const Eigen::VectorXd& q) const {
    for (int i = 0; i < 6; ++i) {
      if (q[i] < lower[i] - 1e-12 || q[i] > upper[i] + 1e-12) return false;
    }
    const Eigen::Isometry3d Tq = kin.fk(q, "tool");
    return (Tq.translation() - T.translation()).norm() <= kTolP &&
           Eigen::AngleAxisd(Tq.linear().transpose() * T.linear()).angle() <= kTolR;
  }
};

Setup& setup() {
  static Setup s;
  return s;
}

struct Kdl {
  KDL::Chain chain;
  KDL::JntArray qmin, qmax;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainIkSolverVel_pinv vel;
  KDL::ChainIkSolverPos_NR_JL ik;
  explicit Kdl(const Setup& s)
      : chain(kdlChain(s.kin, "tool")),
        qmin(6),
        qmax(6),
        fk(chain),
        vel(chain),
        ik(chain, (qmin.data = s.lower, qmin), (qmax.data = s.upper, qmax), fk, vel, 100, 1e-6) {}
};

void accuracyTable() {
  Setup& s = setup();
  Kdl kdl(s);
  Stats num{"numerical IkSolver (5 ms budget)"}, ana{"analytic AnalyticIk::solveNearest"},
      all{"analytic AnalyticIk::solveAll"}, anchor{"KDL ChainIkSolverPos_NR_JL alone"},
      num_nolimit{"numerical IkSolver (1 s budget)"};
  servo::IkOptions long_budget;
  long_budget.time_budget_s = 1.0;
  const servo::IkSolver numerical_long(s.kin, "tool", long_budget);
  double iterations = 0;
  int max_iterations = 0;
  double restarts = 0;
  int max_restarts = 0;
  Eigen::VectorXd q_out(6);
  std::array<servo::AnalyticIk::Vector6d, 8> sol;
  double n_sol = 0;
  int all_valid = 0;
  KDL::JntArray q_init(6), q_kdl(6);
  for (const Case& c : s.cases) {
    Timer t0;
    const servo::IkSummary sn = s.numerical.solve(c.T, c.q_seed, q_out);
    num.add(sn.solved() && s.valid(c.T, q_out), t0);

    Timer t1;
    const servo::IkSummary sl = numerical_long.solve(c.T, c.q_seed, q_out);
    num_nolimit.add(sl.solved() && s.valid(c.T, q_out), t1);
    restarts += sl.restarts;
    max_restarts = std::max(max_restarts, sl.restarts);
    iterations += sl.iterations;
    max_iterations = std::max(max_iterations, sl.iterations);

    Timer t2;
    const servo::IkSummary sa = s.analytic.solveNearest(c.T, c.q_seed, q_out);
    ana.add(sa.solved() && s.valid(c.T, q_out), t2);

    Timer t3;
    const int k = s.analytic.solveAll(c.T, sol);
    all.add(k > 0, t3);
    bool all_ok = k > 0;
    for (int i = 0; i < k; ++i) all_ok = all_ok && s.valid(c.T, sol[static_cast<size_t>(i)]);
    all_valid += all_ok ? 1 : 0;
    n_sol += k;

    q_init.data = c.q_seed;
    const KDL::Frame F = toKdl(c.T);
    Timer t4;
    const int rc = kdl.ik.CartToJnt(q_init, F, q_kdl);
    anchor.add(rc >= 0 && s.valid(c.T, q_kdl.data), t4);
  }
  std::printf(
      "IK on %zu random reachable poses of lw6_boom 'tool' (seed %llu), random seeds, "
      "tolerance %.0e m %.0e rad, within limits\n",
      s.cases.size(), static_cast<unsigned long long>(testing::seed()), kTolP, kTolR);
  num.print();
  num_nolimit.print();
  ana.print();
  all.print();
  anchor.print();
  const double n = static_cast<double>(s.cases.size());
  std::printf(
      "numerical (1 s budget): mean %.2f restarts per pose (max %d), mean %.1f LM "
      "iterations (max %d)\nanalytic: mean %.2f solutions within limits per pose; poses "
      "with every solution valid: %d/%zu\n",
      restarts / n, max_restarts, iterations / n, max_iterations, n_sol / n, all_valid,
      s.cases.size());
  // Work needed per pose against the iteration cap of one attempt (1 s budget: the clock
  // never ends a solve, so this is independent of the machine's load).
  for (const int cap : {10, 15, 20, 30, 50, 100}) {
    servo::IkOptions o = long_budget;
    o.max_iterations_per_attempt = cap;
    const servo::IkSolver solver(s.kin, "tool", o);
    Stats st{"  cap " + std::to_string(cap) + " iterations/attempt"};
    double it = 0, rs = 0;
    for (const Case& c : s.cases) {
      Timer t;
      const servo::IkSummary r = solver.solve(c.T, c.q_seed, q_out);
      st.add(r.solved() && s.valid(c.T, q_out), t);
      it += r.iterations;
      rs += r.restarts;
    }
    st.print();
    std::printf("      mean %.1f iterations, %.2f restarts\n", it / n, rs / n);
  }
  std::printf(
      "anchors (TRAC-IK paper, other arms): TRAC-IK 99.2-99.9 %% at ~0.35 ms; KDL "
      "NR_JL 36-60 %%. Goals: >= 99.9 %%, numerical mean <= 200 us, analytic <= 10 us\n\n");
  std::fflush(stdout);
}

void BM_Numerical(benchmark::State& st) {
  Setup& s = setup();
  Eigen::VectorXd q(6);
  size_t k = 0;
  for (auto _ : st) {
    const Case& c = s.cases[k++ % std::min<size_t>(1000, s.cases.size())];
    benchmark::DoNotOptimize(s.numerical.solve(c.T, c.q_seed, q));
  }
}
BENCHMARK(BM_Numerical);

void BM_AnalyticNearest(benchmark::State& st) {
  Setup& s = setup();
  Eigen::VectorXd q(6);
  size_t k = 0;
  for (auto _ : st) {
    const Case& c = s.cases[k++ % std::min<size_t>(1000, s.cases.size())];
    benchmark::DoNotOptimize(s.analytic.solveNearest(c.T, c.q_seed, q));
  }
}
BENCHMARK(BM_AnalyticNearest);

void BM_AnalyticAll(benchmark::State& st) {
  Setup& s = setup();
  std::array<servo::AnalyticIk::Vector6d, 8> sol;
  size_t k = 0;
  for (auto _ : st) {
    const Case& c = s.cases[k++ % std::min<size_t>(1000, s.cases.size())];
    benchmark::DoNotOptimize(s.analytic.solveAll(c.T, sol));
  }
}
BENCHMARK(BM_AnalyticAll);

void BM_KdlNrJl(benchmark::State& st) {
  Setup& s = setup();
  Kdl kdl(s);
  KDL::JntArray q_init(6), q_out(6);
  size_t k = 0;
  for (auto _ : st) {
    const Case& c = s.cases[k++ % std::min<size_t>(1000, s.cases.size())];
    q_init.data = c.q_seed;
    benchmark::DoNotOptimize(kdl.ik.CartToJnt(q_init, toKdl(c.T), q_out));
  }
}
BENCHMARK(BM_KdlNrJl);

}  // namespace

int main(int argc, char** argv) {
  accuracyTable();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
