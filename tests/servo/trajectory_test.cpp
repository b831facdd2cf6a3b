// Properties of the jerk-limited trajectory generator (servo/trajectory.hpp), on seeded random
// cases (LINEWORK_TRIALS, LINEWORK_SEED; default 10^4 cases per property).
//
// Tolerances, derived:
//  - limits: every segment is computed from the limits by a few flops, so an excess is
//    rounding, ~10 eps relative; 1e-9 relative (the goal) leaves a wide margin.
//  - final state: the root of the final-position equation is found to machine precision in
//    the peak velocity; the position error is |dD/dvp| * eps * |vp| plus the integration
//    rounding (~eps * |p|), far below 1e-8 * max(1, |move|) (the 1e-8 goal).
//  - duration: restToRestDuration() is the closed form of Biagiotti & Melchiorri 2008,
//    section 3.4; both are a few flops from the limits, so 1e-9 relative.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include <linework/servo/trajectory.hpp>

#include "support/property.hpp"

// Counts heap allocations in this binary, to check that planning and sampling never allocate.
namespace {
thread_local long g_allocations = 0;
}  // namespace
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace linework::servo {
namespace {

using linework::testing::replay;
using linework::testing::rng;
using linework::testing::trials;
using linework::testing::uniform;
using ::testing::HasSubstr;

constexpr double kLimitTol = 1e-9;
constexpr double kFinalTol = 1e-8;

/// Log-uniform draw in [lo, hi].
double logUniform(std::mt19937_64& g, double lo, double hi) {
  return std::exp(uniform(g, std::log(lo), std::log(hi)));
}

DofLimits randomLimits(std::mt19937_64& g) {
  return DofLimits{logUniform(g, 0.05, 5.0), logUniform(g, 0.05, 20.0), logUniform(g, 0.1, 200.0)};
}

/// A start inside the feasible set: |a0| <= A and |v0 + a0|a0|/(2J)| <= V.
DofState randomFeasibleStart(std::mt19937_64& g, const DofLimits& l) {
  for (;;) {
    DofState s{uniform(g, -2.0, 2.0), uniform(g, -l.max_velocity, l.max_velocity),
               uniform(g, -l.max_acceleration, l.max_acceleration)};
    if (std::abs(s.velocity + s.acceleration * std::abs(s.acceleration) / (2.0 * l.max_jerk)) <=
        l.max_velocity)
      return s;
  }
}

void expectWithinLimits(const DofProfile& p, const DofLimits& l, const char* what, int trial) {
  const ProfileCheck c = checkProfile(p, l);
  EXPECT_LE(c.velocity_violation, kLimitTol) << what << " trial " << trial << replay();
  EXPECT_LE(c.acceleration_violation, kLimitTol) << what << " trial " << trial << replay();
  EXPECT_LE(c.jerk_violation, kLimitTol) << what << " trial " << trial << replay();
  EXPECT_LE(c.final_position_error,
            kFinalTol * std::max(1.0, std::abs(p.target_position - p.knot[0].position)))
      << what << " trial " << trial << replay();
  EXPECT_LE(c.final_velocity_error, kFinalTol) << what << " trial " << trial << replay();
  EXPECT_LE(c.final_acceleration_error, kFinalTol) << what << " trial " << trial << replay();
  EXPECT_LE(c.continuity_error, 1e-10) << what << " trial " << trial << replay();
}

// --- An independent oracle for the minimum time (family of trajectory.hpp) -----------------
// Written separately from the implementation: the phases are integrated by small explicit
// formulas, and the peak velocity is scanned densely (4001 points + bisection on each sign
// change), so a root the planner's sparse scan misses shows up as a shorter duration here.
struct OraclePhase {
  double t = 0.0, disp = 0.0;
};
OraclePhase oracleChange(double v0, double a0, double v1, double A, double J) {
  const double vr = v0 + a0 * std::abs(a0) / (2 * J);
  const double s = v1 >= vr ? 1 : -1;
  const double a = s * a0, dv = s * (v1 - v0);
  double peak = std::sqrt(std::max(0.0, J * dv + a * a / 2));
  double hold = 0;
  if (peak > A) {
    peak = A;
    hold = (dv - (A * A - a * a / 2) / J) / A;
  }
  const double t1 = std::max(0.0, (peak - a) / J), t3 = peak / J;
  // Displacement by the mean velocity of each constant-jerk piece: dp = v t + a t^2/2 + j t^3/6.
  double p = 0, v = v0, acc = a0;
  const double js[3] = {s * J, 0, -s * J}, ts[3] = {t1, std::max(hold, 0.0), t3};
  for (int k = 0; k < 3; ++k) {
    p += v * ts[k] + acc * ts[k] * ts[k] / 2 + js[k] * ts[k] * ts[k] * ts[k] / 6;
    v += acc * ts[k] + js[k] * ts[k] * ts[k] / 2;
    acc += js[k] * ts[k];
  }
  return {t1 + ts[1] + t3, p};
}

double oracleMinTime(DofState st, double target, const DofLimits& l) {
  const double V = l.max_velocity, A = l.max_acceleration, J = l.max_jerk;
  double brake = 0;
  if (std::abs(st.acceleration) > A) {
    brake = (std::abs(st.acceleration) - A) / J;
    const double j = st.acceleration > 0 ? -J : J;
    st.position +=
        st.velocity * brake + st.acceleration * brake * brake / 2 + j * brake * brake * brake / 6;
    st.velocity += st.acceleration * brake + j * brake * brake / 2;
    st.acceleration = st.acceleration > 0 ? A : -A;
  }
  const double dp = target - st.position;
  auto f = [&](double vp, double& T) {
    const OraclePhase a = oracleChange(st.velocity, st.acceleration, vp, A, J);
    const OraclePhase b = oracleChange(vp, 0, 0, A, J);
    T = a.t + b.t;
    return a.disp + b.disp - dp;
  };
  double best = std::numeric_limits<double>::infinity(), T = 0;
  const int n = 4000;
  double x0 = -V, T0 = 0, f0 = f(x0, T0);
  if (f0 >= 0) best = std::min(best, T0 + f0 / V);
  for (int i = 1; i <= n; ++i) {
    const double x1 = -V + 2 * V * i / n;
    double T1 = 0;
    const double f1 = f(x1, T1);
    if (f1 == 0) best = std::min(best, T1);
    if ((f0 < 0) != (f1 < 0)) {
      double lo = x0, hi = x1, flo = f0;
      for (int it = 0; it < 200 && hi - lo > 1e-15 * V; ++it) {
        const double m = (lo + hi) / 2;
        const double fm = f(m, T);
        if ((fm < 0) == (flo < 0)) {
          lo = m;
          flo = fm;
        } else {
          hi = m;
        }
      }
      f((lo + hi) / 2, T);
      best = std::min(best, T);
    }
    x0 = x1;
    f0 = f1;
  }
  if (f0 <= 0)
    best = std::min(
        best, T0 * 0 + [&] {
          double Tv = 0;
          const double fv = f(V, Tv);
          return Tv - fv / V;
        }());
  return brake + best;
}

// --- Tests ----------------------------------------------------------------------------------

TEST(TrajectoryTest, RestToRestDurationEqualsClosedFormOptimum) {
  auto g = rng();
  const int n = trials(10000);
  int regimes[3] = {0, 0, 0};  // cruise reached / acceleration limit only / neither
  for (int i = 0; i < n; ++i) {
    const DofLimits l = randomLimits(g);
    const double p0 = uniform(g, -1, 1);
    const double dist = logUniform(g, 1e-4, 10.0) * (uniform(g, 0, 1) < 0.5 ? -1 : 1);
    DofProfile p;
    ASSERT_EQ(planTimeOptimal(DofState{p0, 0, 0}, p0 + dist, l, p), TrajectoryStatus::kOk)
        << "trial " << i << replay();
    const double expected = restToRestDuration(dist, l);
    EXPECT_NEAR(p.duration(), expected, 1e-9 * expected) << "trial " << i << replay();
    expectWithinLimits(p, l, "rest-to-rest", i);
    const ProfileCheck c = checkProfile(p, l);
    (void)c;
    const double vpeak = std::abs(p.peak_velocity);
    regimes[vpeak >= l.max_velocity * (1 - 1e-12) ? 0 : 1]++;
  }
  // The distribution covers both the cruise and the no-cruise regimes.
  EXPECT_GT(regimes[0], n / 20);
  EXPECT_GT(regimes[1], n / 20);
}

TEST(TrajectoryTest, RestToRestKnownCase) {
  // Biagiotti & Melchiorri-style example: h = 10, V = 5, A = 10, J = 30 (V J >= A^2):
  // Tj = A/J = 1/3, Ta = Tj + V/A = 5/6, T = h/V + Ta = 2 + 5/6.
  DofProfile p;
  ASSERT_EQ(planTimeOptimal(DofState{0, 0, 0}, 10.0, DofLimits{5, 10, 30}, p),
            TrajectoryStatus::kOk);
  EXPECT_NEAR(p.duration(), 2.0 + 5.0 / 6.0, 1e-12);
  EXPECT_EQ(p.num_segments, 7);
  EXPECT_NEAR(p.peak_velocity, 5.0, 1e-12);
}

TEST(TrajectoryTest, RandomFeasibleStartsRespectLimitsAndReachTarget) {
  auto g = rng();
  const int n = trials(10000);
  for (int i = 0; i < n; ++i) {
    const DofLimits l = randomLimits(g);
    const DofState s = randomFeasibleStart(g, l);
    const double target = uniform(g, -2, 2);
    DofProfile p;
    ASSERT_EQ(planTimeOptimal(s, target, l, p), TrajectoryStatus::kOk) << "trial " << i << replay();
    expectWithinLimits(p, l, "feasible start", i);
  }
}

TEST(TrajectoryTest, DurationIsTheMinimumOverTheProfileFamily) {
  auto g = rng();
  const int n = std::max(1, trials(10000) / 10);  // the oracle costs ~10^4 evaluations
  for (int i = 0; i < n; ++i) {
    const DofLimits l = randomLimits(g);
    const DofState s = randomFeasibleStart(g, l);
    const double target = uniform(g, -2, 2);
    DofProfile p;
    ASSERT_EQ(planTimeOptimal(s, target, l, p), TrajectoryStatus::kOk) << "trial " << i << replay();
    const double oracle = oracleMinTime(s, target, l);
    // The planner must never be slower than the dense scan (it finds every root the scan
    // finds, to machine precision); it may be marginally faster when the scan's grid misses
    // a pair of close roots, never by more than rounding otherwise.
    EXPECT_LE(p.duration(), oracle * (1 + 1e-9) + 1e-12) << "trial " << i << replay();
  }
}

TEST(TrajectoryTest, StartsOutsideTheLimitsBrakeThenRespectThem) {
  auto g = rng();
  const int n = trials(10000);
  for (int i = 0; i < n; ++i) {
    const DofLimits l = randomLimits(g);
    DofState s{uniform(g, -2, 2), uniform(g, -3, 3) * l.max_velocity,
               uniform(g, -3, 3) * l.max_acceleration};
    const double target = uniform(g, -2, 2);
    DofProfile p;
    ASSERT_EQ(planTimeOptimal(s, target, l, p), TrajectoryStatus::kOk)
        << "trial " << i << " start " << s.position << " " << s.velocity << " " << s.acceleration
        << " target " << target << " limits " << l.max_velocity << " " << l.max_acceleration << " "
        << l.max_jerk << " final " << p.knot[p.num_segments].position << " "
        << p.knot[p.num_segments].velocity << replay();
    const ProfileCheck c = checkProfile(p, l);
    EXPECT_LE(c.jerk_violation, kLimitTol) << "trial " << i << replay();
    EXPECT_LE(c.final_position_error, kFinalTol * std::max(1.0, std::abs(target - s.position)))
        << "trial " << i << replay();
    EXPECT_LE(c.final_velocity_error, kFinalTol);
    EXPECT_LE(c.final_acceleration_error, kFinalTol);
    // |a| never grows beyond max(|a0|, A); once a knot is inside the feasible set, every later
    // point stays within the limits.
    bool inside = false;
    for (int k = 0; k <= p.num_segments; ++k) {
      const DofState& q = p.knot[k];
      EXPECT_LE(std::abs(q.acceleration),
                std::max(std::abs(s.acceleration), l.max_acceleration) * (1 + kLimitTol));
      const double reach =
          q.velocity + q.acceleration * std::abs(q.acceleration) / (2 * l.max_jerk);
      if (!inside && std::abs(q.acceleration) <= l.max_acceleration * (1 + kLimitTol) &&
          std::abs(q.velocity) <= l.max_velocity * (1 + kLimitTol) &&
          std::abs(reach) <= l.max_velocity * (1 + kLimitTol))
        inside = true;
      if (inside) {
        EXPECT_LE(std::abs(q.velocity), l.max_velocity * (1 + kLimitTol)) << "trial " << i;
        EXPECT_LE(std::abs(q.acceleration), l.max_acceleration * (1 + kLimitTol)) << "trial " << i;
      }
    }
    EXPECT_TRUE(inside) << "trial " << i << replay();
  }
}

TEST(TrajectoryTest, SynchronisedDofsFinishTogetherWithinLimits) {
  auto g = rng();
  const int n = std::max(1, trials(10000) / 4);
  TrajectoryPlanner planner;
  JerkLimitedTrajectory traj;
  int padded = 0, stretched = 0, total = 0;
  for (int i = 0; i < n; ++i) {
    const int dof = 1 + static_cast<int>(uniform(g, 0, kMaxDof));
    std::array<DofState, kMaxDof> s;
    std::array<double, kMaxDof> target;
    std::array<DofLimits, kMaxDof> l;
    for (int d = 0; d < dof; ++d) {
      l[d] = randomLimits(g);
      s[d] = randomFeasibleStart(g, l[d]);
      target[d] = uniform(g, -2, 2);
    }
    const auto k = static_cast<std::size_t>(dof);
    ASSERT_EQ(planner.plan(std::span(s.data(), k), std::span(target.data(), k),
                           std::span(l.data(), k), traj),
              TrajectoryStatus::kOk)
        << planner.lastError() << " trial " << i << replay();
    EXPECT_TRUE(planner.lastError().empty());
    double tmax = 0;
    for (int d = 0; d < dof; ++d) tmax = std::max(tmax, traj.profile(d).min_duration_s);
    EXPECT_NEAR(traj.duration(), tmax, 1e-12 * tmax);
    for (int d = 0; d < dof; ++d) {
      const DofProfile& p = traj.profile(d);
      EXPECT_NEAR(p.duration(), traj.duration(), 1e-9 * std::max(1.0, traj.duration()))
          << "dof " << d << " trial " << i << replay();
      expectWithinLimits(p, l[d], "synchronised", i);
      ++total;
      padded += p.sync == DofSync::kPadded;
      stretched += p.sync == DofSync::kStretched;
    }
  }
  RecordProperty("padded_fraction", std::to_string(double(padded) / total));
  // Stretching works for the large majority; padding is the documented fallback only.
  EXPECT_LT(padded, total / 20) << padded << " of " << total << " padded";
  EXPECT_GT(stretched, total / 3);
}

TEST(TrajectoryTest, RestToRestDofsAreAlwaysStretchedNeverPadded) {
  auto g = rng();
  const int n = std::max(1, trials(10000) / 4);
  TrajectoryPlanner planner;
  JerkLimitedTrajectory traj;
  for (int i = 0; i < n; ++i) {
    std::array<DofState, 6> s{};
    std::array<double, 6> target;
    std::array<DofLimits, 6> l;
    for (int d = 0; d < 6; ++d) {
      l[d] = randomLimits(g);
      s[d].position = uniform(g, -2, 2);
      target[d] = uniform(g, -2, 2);
    }
    ASSERT_EQ(planner.plan(s, target, l, traj), TrajectoryStatus::kOk) << planner.lastError();
    for (int d = 0; d < 6; ++d) {
      EXPECT_NE(traj.profile(d).sync, DofSync::kPadded)
          << "dof " << d << " trial " << i << replay();
      expectWithinLimits(traj.profile(d), l[d], "rest sync", i);
    }
  }
}

TEST(TrajectoryTest, RequestedMinimumDurationIsHonoured) {
  TrajectoryPlanner planner;
  JerkLimitedTrajectory traj;
  const std::array<DofState, 2> s{DofState{0, 0, 0}, DofState{1, 0.2, -0.1}};
  const std::array<double, 2> target{0.5, -0.3};
  const std::array<DofLimits, 2> l{DofLimits{1, 2, 10}, DofLimits{1, 2, 10}};
  ASSERT_EQ(planner.plan(s, target, l, traj, 7.5), TrajectoryStatus::kOk) << planner.lastError();
  EXPECT_DOUBLE_EQ(traj.duration(), 7.5);
  for (int d = 0; d < 2; ++d) {
    EXPECT_NEAR(traj.profile(d).duration(), 7.5, 1e-9);
    expectWithinLimits(traj.profile(d), l[d], "min duration", d);
  }
  DofProfile p;
  EXPECT_EQ(planWithDuration(s[0], 0.5, l[0], 0.1, p), TrajectoryStatus::kInvalidInput);
  ASSERT_EQ(planWithDuration(s[0], 0.5, l[0], 3.0, p), TrajectoryStatus::kOk);
  EXPECT_NEAR(p.duration(), 3.0, 1e-9);
  EXPECT_EQ(p.sync, DofSync::kStretched);
}

TEST(TrajectoryTest, SamplingIsContinuousAndConsistent) {
  auto g = rng();
  const int n = std::max(1, trials(10000) / 20);
  TrajectoryPlanner planner;
  JerkLimitedTrajectory traj;
  for (int i = 0; i < n; ++i) {
    std::array<DofState, 3> s;
    std::array<double, 3> target;
    std::array<DofLimits, 3> l;
    for (int d = 0; d < 3; ++d) {
      l[d] = randomLimits(g);
      s[d] = randomFeasibleStart(g, l[d]);
      target[d] = uniform(g, -2, 2);
    }
    ASSERT_EQ(planner.plan(s, target, l, traj), TrajectoryStatus::kOk);
    const double T = traj.duration();
    std::array<double, 3> p, v, a, p2, v2, a2;
    EXPECT_EQ(traj.sample(0.0, p, v, a),
              T > 0 ? TrajectoryStatus::kWorking : TrajectoryStatus::kFinished);
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(p[d], s[d].position);
      EXPECT_EQ(v[d], s[d].velocity);
      EXPECT_EQ(a[d], s[d].acceleration);
    }
    EXPECT_EQ(traj.sample(T + 1.0, p, v, a), TrajectoryStatus::kFinished);
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR(p[d], target[d], kFinalTol * std::max(1.0, std::abs(target[d] - s[d].position)));
      EXPECT_NEAR(v[d], 0.0, kFinalTol);
    }
    // Central differences: position' = velocity, velocity' = acceleration. With jerk <= J
    // the error of a central difference of step h is <= J h^2 / 6 (velocity) away from the
    // knots; a knot inside the stencil changes only the third derivative, so the same bound.
    const double h = 1e-5;
    for (int m = 0; m < 20; ++m) {
      const double t = uniform(g, h, std::max(h, T - h));
      traj.sample(t + h, p, v, a);
      traj.sample(t - h, p2, v2, a2);
      std::array<double, 3> pc, vc, ac;
      traj.sample(t, pc, vc, ac);
      for (int d = 0; d < 3; ++d) {
        const double J = l[d].max_jerk;
        EXPECT_NEAR((p[d] - p2[d]) / (2 * h), vc[d],
                    J * h * h / 6 + 1e-9 * (1 + std::abs(p[d])) / h)
            << "trial " << i;
        EXPECT_NEAR((v[d] - v2[d]) / (2 * h), ac[d], J * h + 1e-9 * (1 + std::abs(v[d])) / h)
            << "trial " << i;
      }
    }
  }
}

TEST(TrajectoryTest, PlanningAndSamplingNeverAllocate) {
  auto g = rng();
  TrajectoryPlanner planner;
  JerkLimitedTrajectory traj;
  std::array<DofState, 6> s;
  std::array<double, 6> target;
  std::array<DofLimits, 6> l;
  std::array<double, 6> p, v, a;
  const int n = std::max(1, trials(10000) / 10);
  long allocations = 0;
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 6; ++d) {
      l[d] = randomLimits(g);
      s[d] = DofState{uniform(g, -2, 2), uniform(g, -2, 2), uniform(g, -2, 2)};  // also outside
      target[d] = uniform(g, -2, 2);
    }
    const long before = g_allocations;
    const TrajectoryStatus st = planner.plan(s, target, l, traj);
    for (double t = 0; st == TrajectoryStatus::kOk && t <= traj.duration();
         t += traj.duration() / 50)
      traj.sample(t, p, v, a);
    l[0].max_jerk = -1;  // the error path formats a message into a fixed buffer
    planner.plan(s, target, l, traj);
    allocations += g_allocations - before;
  }
  EXPECT_EQ(allocations, 0);
  // The counter works: a vector allocates.
  const long before = g_allocations;
  std::vector<double> probe(16);
  EXPECT_GT(g_allocations, before);
}

TEST(TrajectoryTest, ZeroMoveAndSampleSpans) {
  TrajectoryPlanner planner;
  JerkLimitedTrajectory traj;
  const std::array<DofState, 2> s{DofState{0.3, 0, 0}, DofState{0, 0, 0}};
  const std::array<double, 2> target{0.3, 0.0};
  const std::array<DofLimits, 2> l{DofLimits{1, 1, 1}, DofLimits{1, 1, 1}};
  ASSERT_EQ(planner.plan(s, target, l, traj), TrajectoryStatus::kOk);
  EXPECT_EQ(traj.duration(), 0.0);
  std::array<double, 2> p{};
  EXPECT_EQ(traj.sample(0.0, p, {}, {}), TrajectoryStatus::kFinished);
  EXPECT_EQ(p[0], 0.3);
  std::array<double, 1> small{};
  EXPECT_EQ(traj.sample(0.0, small, {}, {}), TrajectoryStatus::kInvalidInput);
  JerkLimitedTrajectory empty;
  EXPECT_EQ(empty.sample(0.0, p, {}, {}), TrajectoryStatus::kInvalidInput);
}

TEST(TrajectoryTest, InvalidInputIsRefusedWithAReason) {
  TrajectoryPlanner planner;
  JerkLimitedTrajectory traj;
  std::array<DofState, 2> s{};
  std::array<double, 2> target{1.0, 2.0};
  std::array<DofLimits, 2> l{DofLimits{1, 1, 1}, DofLimits{1, 1, -1}};
  EXPECT_EQ(planner.plan(s, target, l, traj), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(planner.lastError()),
              HasSubstr("dof 1: max_jerk must be finite and > 0"));
  l[1].max_jerk = 1;
  l[0].max_velocity = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(planner.plan(s, target, l, traj), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(planner.lastError()), HasSubstr("dof 0: max_velocity"));
  l[0].max_velocity = 1;
  s[1].velocity = std::numeric_limits<double>::infinity();
  EXPECT_EQ(planner.plan(s, target, l, traj), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(planner.lastError()), HasSubstr("dof 1: start velocity is not finite"));
  s[1].velocity = 0;
  target[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(planner.plan(s, target, l, traj), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(planner.lastError()), HasSubstr("dof 0: target position is not finite"));
  target[0] = 1;
  EXPECT_EQ(planner.plan(s, std::span(target.data(), 1), l, traj), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(planner.lastError()),
              HasSubstr("size mismatch: 2 start states, 1 targets"));
  EXPECT_EQ(planner.plan({}, {}, {}, traj), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(planner.lastError()), HasSubstr("dof count must be 1..8, got 0"));
  std::array<DofState, 9> s9{};
  std::array<double, 9> t9{};
  std::array<DofLimits, 9> l9{};
  EXPECT_EQ(planner.plan(s9, t9, l9, traj), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(planner.lastError()), HasSubstr("got 9"));
  EXPECT_EQ(planner.plan(s, target, l, traj, -1.0), TrajectoryStatus::kInvalidInput);
  EXPECT_THAT(std::string(planner.lastError()), HasSubstr("min_duration_s"));
  ASSERT_EQ(planner.plan(s, target, l, traj), TrajectoryStatus::kOk);
  EXPECT_TRUE(planner.lastError().empty());
  DofProfile p;
  EXPECT_EQ(planTimeOptimal(DofState{}, 1.0, DofLimits{0, 1, 1}, p),
            TrajectoryStatus::kInvalidInput);
  EXPECT_EQ(toString(TrajectoryStatus::kInvalidInput), "invalid input");
  EXPECT_EQ(toString(TrajectoryStatus::kFinished), "finished");
}

}  // namespace
}  // namespace linework::servo
