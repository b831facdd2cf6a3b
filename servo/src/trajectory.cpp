// Jerk-limited trajectory generator; the method is documented in trajectory.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <linework/servo/trajectory.hpp>

namespace linework::servo {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// Advances (p, v, a) by a segment of constant jerk j lasting t.
inline void advance(double& p, double& v, double& a, double j, double t) noexcept {
  p += t * (v + t * (0.5 * a + t * (j / 6.0)));
  v += t * (a + 0.5 * j * t);
  a += j * t;
}

/// Minimum-time change from (v0, a0) (|a0| <= A) to (v1, 0): jerk j[0], hold (0), j[2].
struct Phase {
  double t[3];
  double j[3];
  double duration;
  double displacement;  ///< from position 0
};

inline void velocityChange(double v0, double a0, double v1, double A, double J,
                           Phase& ph) noexcept {
  const double v_reach = v0 + a0 * std::abs(a0) / (2.0 * J);
  const double s = v1 >= v_reach ? 1.0 : -1.0;
  const double as = s * a0;         // start acceleration in the mirrored frame
  const double dv = s * (v1 - v0);  // velocity change in the mirrored frame
  const double ap2 = J * dv + 0.5 * as * as;
  double t1, t2, t3;
  if (ap2 <= A * A) {
    const double ap = std::sqrt(std::max(ap2, 0.0));
    t1 = (ap - as) / J;
    t2 = 0.0;
    t3 = ap / J;
  } else {
    t1 = (A - as) / J;
    t3 = A / J;
    t2 = (dv - (A * A - 0.5 * as * as) / J) / A;
  }
  ph.t[0] = std::max(t1, 0.0);
  ph.t[1] = std::max(t2, 0.0);
  ph.t[2] = std::max(t3, 0.0);
  ph.j[0] = s * J;
  ph.j[1] = 0.0;
  ph.j[2] = -s * J;
  ph.duration = ph.t[0] + ph.t[1] + ph.t[2];
  double p = 0.0, v = v0, a = a0;
  for (int k = 0; k < 3; ++k) advance(p, v, a, ph.j[k], ph.t[k]);
  ph.displacement = p;
}

/// The reduced problem after the brake segment: from (0, v0, a0), |a0| <= A, to (dp, 0, 0).
struct Reduced {
  double v0, a0, dp, V, A, J;
};

struct Eval {
  Phase a, b;
  double f;  ///< D(vp) - dp
  double duration;
};

inline void evaluate(const Reduced& r, double vp, Eval& e) noexcept {
  velocityChange(r.v0, r.a0, vp, r.A, r.J, e.a);
  // B (stop from (vp, 0)) in closed form: symmetric, so its displacement is vp tB / 2.
  const double w = std::abs(vp);
  const double tB = w * r.J <= r.A * r.A ? 2.0 * std::sqrt(w / r.J) : w / r.A + r.A / r.J;
  e.b.duration = tB;
  e.b.displacement = 0.5 * vp * tB;
  e.f = e.a.displacement + e.b.displacement - r.dp;
  e.duration = e.a.duration + tB;
}

/// Root of f in [x0, x1] with f(x0) f(x1) < 0: Illinois (regula falsi) with bisection
/// safeguard, to machine precision. At most 100 evaluations. `e` is the evaluation at the
/// returned root.
inline double findRoot(const Reduced& r, double x0, double f0, double x1, double f1,
                       Eval& e) noexcept {
  int side = 0;
  for (int it = 0; it < 100; ++it) {
    double x = (x0 * f1 - x1 * f0) / (f1 - f0);
    const double w = x1 - x0;
    if (!(x > x0 && x < x1) || it % 8 == 7) x = x0 + 0.5 * w;  // safeguard
    if (w <= 4.0 * kEps * std::max(std::abs(x0), std::abs(x1)) || w <= 1e-300) break;
    evaluate(r, x, e);
    const double f = e.f;
    if (f == 0.0) return x;
    if ((f > 0.0) == (f1 > 0.0)) {
      x1 = x;
      f1 = f;
      if (side == 1) f0 *= 0.5;
      side = 1;
    } else {
      x0 = x;
      f0 = f;
      if (side == -1) f1 *= 0.5;
      side = -1;
    }
  }
  const double x = std::abs(f0) < std::abs(f1) ? x0 : x1;
  evaluate(r, x, e);
  return x;
}

/// Time-optimal choice for the reduced problem.
struct Choice {
  double vp = 0.0;
  double cruise = 0.0;
  double duration = 0.0;  ///< A + cruise + B
  bool found = false;
};

inline void consider(Choice& best, double vp, double cruise, double duration) noexcept {
  if (!best.found || duration < best.duration) {
    best.vp = vp;
    best.cruise = cruise;
    best.duration = duration;
    best.found = true;
  }
}

Choice solveTimeOptimal(const Reduced& r) noexcept {
  Choice best;
  const double V = r.V, A = r.A, J = r.J;
  // Break points of D(vp).
  double bp[8];
  int n = 0;
  bp[n++] = -V;
  const double v_reach = r.v0 + r.a0 * std::abs(r.a0) / (2.0 * J);
  const double dlim = (A * A - 0.5 * r.a0 * r.a0) / J;
  const double b_lim = A * A / J;
  const double extra[6] = {0.0, v_reach, r.v0 + dlim, r.v0 - dlim, b_lim, -b_lim};
  for (double x : extra) {
    if (!(x > -V && x < V)) continue;
    int k = n++;  // insertion sort (at most 8 values)
    while (k > 0 && bp[k - 1] > x) {
      bp[k] = bp[k - 1];
      --k;
    }
    bp[k] = x;
  }
  bp[n++] = V;
  // Scan: pieces split at the break points, kInterior interior samples per piece. On each
  // piece tA and tB are monotone (the pieces are split where A changes direction and at
  // vp = 0), so min tA + min tB over a bracket's end points bounds T from below inside it:
  // brackets are refined in the order of that bound and skipped once it exceeds the best.
  constexpr int kInterior = 1;
  struct Bracket {
    double x0, f0, x1, f1, bound;
  };
  Bracket br[(kInterior + 1) * 7];
  int nb = 0;
  Eval e;
  double x_prev = bp[0];
  evaluate(r, x_prev, e);
  double f_prev = e.f, ta_prev = e.a.duration, tb_prev = e.b.duration;
  // Cruise candidate at -V: f(-V) >= 0.
  if (f_prev >= 0.0) consider(best, -V, f_prev / V, e.duration + f_prev / V);
  for (int k = 0; k + 1 < n; ++k) {
    const double lo = bp[k], hi = bp[k + 1];
    if (hi - lo <= 0.0) continue;
    for (int m = 1; m <= kInterior + 1; ++m) {
      const double x = m == kInterior + 1 ? hi : lo + (hi - lo) * m / (kInterior + 1.0);
      evaluate(r, x, e);
      const double f = e.f;
      if (f == 0.0) {
        consider(best, x, 0.0, e.duration);
      } else if (f_prev != 0.0 && ((f > 0.0) != (f_prev > 0.0))) {
        const double bound = std::min(ta_prev, e.a.duration) + std::min(tb_prev, e.b.duration);
        int i = nb++;  // insertion by bound
        while (i > 0 && br[i - 1].bound > bound) {
          br[i] = br[i - 1];
          --i;
        }
        br[i] = Bracket{x_prev, f_prev, x, f, bound};
      }
      x_prev = x;
      f_prev = f;
      ta_prev = e.a.duration;
      tb_prev = e.b.duration;
    }
  }
  // Cruise candidate at +V: f(V) <= 0 (e holds the evaluation at V).
  if (f_prev <= 0.0) consider(best, V, -f_prev / V, e.duration - f_prev / V);
  for (int i = 0; i < nb; ++i) {
    if (best.found && br[i].bound >= best.duration) break;
    const double root = findRoot(r, br[i].x0, br[i].f0, br[i].x1, br[i].f1, e);
    consider(best, root, 0.0, e.duration);
  }
  return best;
}

/// Start of a problem: brake segment (if |a0| > A) and the reduced problem.
struct Setup {
  double brake_t = 0.0, brake_j = 0.0;
  double p1 = 0.0;  ///< position after the brake
  Reduced r{};
};

Setup setup(const DofState& start, double target, const DofLimits& lim) noexcept {
  Setup s;
  double p = start.position, v = start.velocity, a = start.acceleration;
  const double A = lim.max_acceleration, J = lim.max_jerk;
  if (std::abs(a) > A) {
    s.brake_j = a > 0.0 ? -J : J;
    s.brake_t = (std::abs(a) - A) / J;
    advance(p, v, a, s.brake_j, s.brake_t);
    a = a > 0.0 ? A : -A;
  }
  s.p1 = p;
  s.r = Reduced{v, a, target - p, lim.max_velocity, A, J};
  return s;
}

/// Writes the profile: brake, A(vp), cruise, B, hold, integrated from `start`. Phase B and
/// the cruise length are recomputed from the integrated state at the end of A, so that
/// rounding in A (large intermediate velocities) is not multiplied by a long cruise: the
/// cruise then ends exactly where B must start to stop on the target.
void build(const DofState& start, double target, const Setup& s, double vp, double cruise,
           double hold, DofProfile& out) noexcept {
  int n = 0;
  double p = start.position, v = start.velocity, a = start.acceleration, time = 0.0;
  auto push = [&](double jj, double tt) {
    if (!(tt > 0.0)) return;
    out.knot[n] = DofState{p, v, a};
    out.knot_time_s[n] = time;
    out.duration_s[n] = tt;
    out.jerk[n] = jj;
    ++n;
    advance(p, v, a, jj, tt);
    time += tt;
  };
  push(s.brake_j, s.brake_t);
  if (s.brake_t > 0.0) a = a > 0.0 ? s.r.A : -s.r.A;  // exactly at the limit
  Phase pa, pb;
  velocityChange(v, a, vp, s.r.A, s.r.J, pa);
  for (int k = 0; k < 3; ++k) push(pa.j[k], pa.t[k]);
  a = 0.0;  // A ends at a = 0 (|a| ~ eps A before this)
  velocityChange(v, 0.0, 0.0, s.r.A, s.r.J, pb);
  if (cruise > 0.0 && v != 0.0) {
    const double tc = (target - p - pb.displacement) / v;
    if (tc >= 0.0 && std::abs(tc - cruise) <= 1e-6 * std::max(1.0, cruise)) cruise = tc;
  }
  push(0.0, cruise);
  for (int k = 0; k < 3; ++k) push(pb.j[k], pb.t[k]);
  // B ends at rest: v and a are rounding residues (~eps vp, eps A); zero them so that a long
  // hold does not drift.
  v = 0.0;
  a = 0.0;
  push(0.0, hold);
  out.knot[n] = DofState{p, v, a};
  out.knot_time_s[n] = time;
  for (int k = n; k < kMaxSegments; ++k) {
    out.duration_s[k] = 0.0;
    out.jerk[k] = 0.0;
  }
  out.num_segments = n;
  out.target_position = target;
  out.peak_velocity = vp;
}

bool finiteLimits(const DofLimits& l) noexcept {
  return std::isfinite(l.max_velocity) && std::isfinite(l.max_acceleration) &&
         std::isfinite(l.max_jerk) && l.max_velocity > 0.0 && l.max_acceleration > 0.0 &&
         l.max_jerk > 0.0;
}

bool finiteState(const DofState& s) noexcept {
  return std::isfinite(s.position) && std::isfinite(s.velocity) && std::isfinite(s.acceleration);
}

double finalTolerance(const DofState& start, double target) noexcept {
  return 1e-8 * std::max(1.0, std::abs(target - start.position));
}

bool finalOk(const DofProfile& p, const DofState& start, double target,
             const DofLimits& lim) noexcept {
  const DofState& f = p.knot[p.num_segments];
  return std::abs(f.position - target) <= finalTolerance(start, target) &&
         std::abs(f.velocity) <= 1e-9 * lim.max_velocity + 1e-12 &&
         std::abs(f.acceleration) <= 1e-9 * lim.max_acceleration + 1e-12;
}

/// Time-optimal plan; fills setup and choice.
TrajectoryStatus optimal(const DofState& start, double target, const DofLimits& lim, Setup& s,
                         Choice& c, DofProfile& out) noexcept {
  s = setup(start, target, lim);
  c = solveTimeOptimal(s.r);
  if (!c.found) return TrajectoryStatus::kNumericalError;
  build(start, target, s, c.vp, c.cruise, 0.0, out);
  out.min_duration_s = out.duration();
  out.sync = DofSync::kTimeOptimal;
  return finalOk(out, start, target, lim) ? TrajectoryStatus::kOk
                                          : TrajectoryStatus::kNumericalError;
}

/// Stretch to `duration` (> the optimal one): cruise velocity vc = vp_opt / u, u >= 1. In u
/// the duration is nearly affine (T ~ tA + tB + (dp - D(vc)) u / vp_opt), so a secant step
/// from the last two points lands close to the root: secant extrapolation until the root is
/// bracketed, then Illinois, stopping when |T - duration| <= 1e-13 max(1, duration).
/// Returns false if stretching is impossible (a cruise would have to be negative).
bool stretch(const Setup& s, const Choice& c, double duration, double& vc,
             double& cruise) noexcept {
  const double rest = duration - s.brake_t;  // time for A + cruise + B
  const double vref = c.vp;
  if (!(std::abs(vref) > 0.0)) return false;
  const Reduced& r = s.r;
  const double tol = 1e-13 * std::max(1.0, rest);
  Eval e;
  double tc = 0.0;
  bool valid = true;
  auto g = [&](double u) {
    const double v = vref / u;
    evaluate(r, v, e);
    tc = -e.f / v;
    valid = tc >= -1e-12 * std::max(1.0, rest);
    tc = std::max(tc, 0.0);
    return e.duration + tc - rest;
  };
  double u_lo = 1.0, g_lo = c.duration - rest;  // g < 0 side
  double u_hi = 0.0, g_hi = 0.0;                // g > 0 side, once found
  bool bracketed = false;
  double u_prev = 1.0, g_prev = g_lo;
  double u = 2.0;
  int side = 0;
  for (int it = 0; it < 200; ++it) {
    const double gu = g(u);
    if (!valid) return false;
    if (std::abs(gu) <= tol) {
      vc = vref / u;
      cruise = tc;
      return true;
    }
    if (gu < 0.0) {
      if (bracketed && side == -1) g_hi *= 0.5;
      side = -1;
      u_lo = u;
      g_lo = gu;
    } else {
      if (bracketed && side == 1) g_lo *= 0.5;
      side = 1;
      u_hi = u;
      g_hi = gu;
      bracketed = true;
    }
    double next;
    if (!bracketed) {
      // Secant extrapolation through (u_prev, g_prev), (u, gu); at least x1.1, at most x16.
      const double slope = (gu - g_prev) / (u - u_prev);
      next = slope > 0.0 ? u - gu / slope * 1.0000001 : 16.0 * u;
      next = std::clamp(next, 1.1 * u, 16.0 * u);
      if (!(next < 1e300)) return false;
    } else {
      next = (u_lo * g_hi - u_hi * g_lo) / (g_hi - g_lo);
      if (!(next > u_lo && next < u_hi) || it % 8 == 7) next = 0.5 * (u_lo + u_hi);
      if (std::abs(u_hi - u_lo) <= 4.0 * kEps * u_hi) next = std::abs(g_lo) < g_hi ? u_lo : u_hi;
    }
    u_prev = u;
    g_prev = gu;
    if (next == u) {
      vc = vref / u;
      cruise = tc;
      return std::abs(gu) <= 1e-9 * std::max(1.0, rest);
    }
    u = next;
  }
  return false;
}

/// Slow, robust stretch for the cases the fast one refuses (a negative cruise met on the
/// way, i.e. a band of cruise velocities that cannot end at the target: the blocked
/// interval). g(u) is scanned on u_k = 1 + 1e-6 2^k (k = 0..60, up to vc = vp / 10^12) for
/// the first sign change between two valid points, then refined by bisection (an invalid
/// midpoint ends the search). Returns false if T lies in a blocked interval.
bool stretchScan(const Setup& s, const Choice& c, double duration, double& vc,
                 double& cruise) noexcept {
  const double rest = duration - s.brake_t;
  const double vref = c.vp;
  if (!(std::abs(vref) > 0.0)) return false;
  Eval e;
  double tc = 0.0;
  bool valid = true;
  auto g = [&](double u) {
    const double v = vref / u;
    evaluate(s.r, v, e);
    tc = -e.f / v;
    valid = tc >= -1e-12 * std::max(1.0, rest);
    tc = std::max(tc, 0.0);
    return e.duration + tc - rest;
  };
  double u_prev = 1.0, g_prev = c.duration - rest;
  bool prev_valid = true;
  double step = 1e-6;
  for (int k = 0; k <= 60; ++k, step *= 2.0) {
    const double u = 1.0 + step;
    const double gu = g(u);
    const bool ok = valid;
    if (ok && prev_valid && g_prev < 0.0 && gu >= 0.0) {
      double lo = u_prev, hi = u;  // g(lo) < 0 <= g(hi)
      double tc_hi = tc;
      for (int it = 0; it < 200 && hi - lo > 4.0 * kEps * hi; ++it) {
        const double m = 0.5 * (lo + hi);
        const double gm = g(m);
        if (!valid) return false;
        if (std::abs(gm) <= 1e-13 * std::max(1.0, rest)) {
          vc = vref / m;
          cruise = tc;
          return true;
        }
        if (gm < 0.0) {
          lo = m;
        } else {
          hi = m;
          tc_hi = tc;
        }
      }
      g(hi);
      vc = vref / hi;
      cruise = std::max(tc, tc_hi * 0.0 + tc);
      return std::abs(g(hi)) <= 1e-9 * std::max(1.0, rest);
    }
    u_prev = u;
    g_prev = gu;
    prev_valid = ok;
  }
  return false;
}

/// Stretched (or padded) profile of exactly `duration` from the optimal solution.
TrajectoryStatus stretchTo(const DofState& start, double target, const DofLimits& lim,
                           const Setup& s, const Choice& c, double duration,
                           DofProfile& out) noexcept {
  const double t_opt = out.duration();
  const double t_min = out.min_duration_s;
  if (duration <= t_opt) return TrajectoryStatus::kOk;
  double vc = 0.0, cruise = 0.0;
  if (stretch(s, c, duration, vc, cruise) || stretchScan(s, c, duration, vc, cruise)) {
    build(start, target, s, vc, cruise, 0.0, out);
    // The stretched profile ends within rounding of `duration`; hold the remainder.
    const double missing = duration - out.duration();
    if (std::abs(missing) <= 1e-9 * std::max(1.0, duration)) {
      if (missing > 0.0) build(start, target, s, vc, cruise, missing, out);
      if (finalOk(out, start, target, lim)) {
        out.min_duration_s = t_min;
        out.sync = DofSync::kStretched;
        return TrajectoryStatus::kOk;
      }
    }
  }
  build(start, target, s, c.vp, c.cruise, duration - t_opt, out);
  out.min_duration_s = t_min;
  out.sync = DofSync::kPadded;
  return finalOk(out, start, target, lim) ? TrajectoryStatus::kOk
                                          : TrajectoryStatus::kNumericalError;
}

}  // namespace

std::string_view toString(TrajectoryStatus status) noexcept {
  switch (status) {
    case TrajectoryStatus::kOk:
      return "ok";
    case TrajectoryStatus::kWorking:
      return "working";
    case TrajectoryStatus::kFinished:
      return "finished";
    case TrajectoryStatus::kInvalidInput:
      return "invalid input";
    case TrajectoryStatus::kNumericalError:
      return "numerical error";
  }
  return "unknown";
}

DofState DofProfile::stateAt(double t) const noexcept {
  const int n = num_segments;
  if (n <= 0) return knot[0];
  if (!(t > 0.0)) return knot[0];
  if (t >= knot_time_s[n]) return knot[n];
  int k = 0;
  while (k + 1 < n && t >= knot_time_s[k + 1]) ++k;
  DofState s = knot[k];
  advance(s.position, s.velocity, s.acceleration, jerk[k], t - knot_time_s[k]);
  return s;
}

ProfileCheck checkProfile(const DofProfile& p, const DofLimits& lim) noexcept {
  ProfileCheck c;
  double vmax = 0.0, amax = 0.0, jmax = 0.0;
  for (int k = 0; k <= p.num_segments; ++k) {
    vmax = std::max(vmax, std::abs(p.knot[k].velocity));
    amax = std::max(amax, std::abs(p.knot[k].acceleration));
  }
  for (int k = 0; k < p.num_segments; ++k) {
    const double j = p.jerk[k], t = p.duration_s[k];
    const DofState& s = p.knot[k];
    jmax = std::max(jmax, std::abs(j));
    if (j != 0.0) {
      const double tau = -s.acceleration / j;
      if (tau > 0.0 && tau < t) {
        vmax = std::max(vmax, std::abs(s.velocity + s.acceleration * tau + 0.5 * j * tau * tau));
      }
    }
    DofState e = s;
    advance(e.position, e.velocity, e.acceleration, j, t);
    const DofState& n = p.knot[k + 1];
    c.continuity_error =
        std::max({c.continuity_error, std::abs(e.position - n.position),
                  std::abs(e.velocity - n.velocity), std::abs(e.acceleration - n.acceleration)});
  }
  c.velocity_violation = std::max(0.0, vmax / lim.max_velocity - 1.0);
  c.acceleration_violation = std::max(0.0, amax / lim.max_acceleration - 1.0);
  c.jerk_violation = std::max(0.0, jmax / lim.max_jerk - 1.0);
  const DofState& f = p.knot[p.num_segments];
  c.final_position_error = std::abs(f.position - p.target_position);
  c.final_velocity_error = std::abs(f.velocity);
  c.final_acceleration_error = std::abs(f.acceleration);
  return c;
}

TrajectoryStatus planTimeOptimal(const DofState& start, double target_position,
                                 const DofLimits& limits, DofProfile& profile) noexcept {
  if (!finiteLimits(limits) || !finiteState(start) || !std::isfinite(target_position))
    return TrajectoryStatus::kInvalidInput;
  Setup s;
  Choice c;
  return optimal(start, target_position, limits, s, c, profile);
}

TrajectoryStatus planWithDuration(const DofState& start, double target_position,
                                  const DofLimits& limits, double duration_s,
                                  DofProfile& profile) noexcept {
  if (!finiteLimits(limits) || !finiteState(start) || !std::isfinite(target_position) ||
      !std::isfinite(duration_s))
    return TrajectoryStatus::kInvalidInput;
  Setup s;
  Choice c;
  const TrajectoryStatus st = optimal(start, target_position, limits, s, c, profile);
  if (st != TrajectoryStatus::kOk) return st;
  if (duration_s < profile.duration() * (1.0 - 1e-12)) return TrajectoryStatus::kInvalidInput;
  return stretchTo(start, target_position, limits, s, c, duration_s, profile);
}

double restToRestDuration(double distance, const DofLimits& lim) noexcept {
  const double h = std::abs(distance);
  const double V = lim.max_velocity, A = lim.max_acceleration, J = lim.max_jerk;
  if (h == 0.0) return 0.0;
  // Case 1: the maximum velocity is reached (B&M eq. 3.19 with v0 = v1 = 0).
  const double ta = V * J >= A * A ? A / J + V / A : 2.0 * std::sqrt(V / J);
  const double tv = h / V - ta;
  if (tv > 0.0) return 2.0 * ta + tv;
  // Case 2: no cruise (eqs. 3.26-3.27); the acceleration limit is reached if Ta >= 2 Tj.
  const double tj = A / J;
  const double delta = A * A * A * A / (J * J) + 4.0 * h * A;
  const double ta2 = (A * A / J + std::sqrt(delta)) / (2.0 * A);
  if (ta2 >= 2.0 * tj) return 2.0 * ta2;
  // Neither limit: four jerk phases of Tj = (h / (2 J))^(1/3).
  return 4.0 * std::cbrt(h / (2.0 * J));
}

TrajectoryStatus JerkLimitedTrajectory::sample(double t, std::span<double> position,
                                               std::span<double> velocity,
                                               std::span<double> acceleration) const noexcept {
  const auto n = static_cast<std::size_t>(dof_);
  if (dof_ <= 0 || (!position.empty() && position.size() < n) ||
      (!velocity.empty() && velocity.size() < n) ||
      (!acceleration.empty() && acceleration.size() < n))
    return TrajectoryStatus::kInvalidInput;
  if (std::isnan(t)) t = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const DofState s = profiles_[i].stateAt(t);
    if (!position.empty()) position[i] = s.position;
    if (!velocity.empty()) velocity[i] = s.velocity;
    if (!acceleration.empty()) acceleration[i] = s.acceleration;
  }
  return t < duration_s_ ? TrajectoryStatus::kWorking : TrajectoryStatus::kFinished;
}

TrajectoryStatus TrajectoryPlanner::plan(std::span<const DofState> start,
                                         std::span<const double> target_position,
                                         std::span<const DofLimits> limits,
                                         JerkLimitedTrajectory& out,
                                         double min_duration_s) noexcept {
  error_[0] = '\0';
  auto fail = [&](TrajectoryStatus st, const char* fmt, auto... args) {
    std::snprintf(error_.data(), error_.size(), fmt, args...);
    return st;
  };
  const std::size_t n = start.size();
  if (n == 0 || n > static_cast<std::size_t>(kMaxDof))
    return fail(TrajectoryStatus::kInvalidInput, "dof count must be 1..%d, got %zu", kMaxDof, n);
  if (target_position.size() != n || limits.size() != n)
    return fail(TrajectoryStatus::kInvalidInput,
                "size mismatch: %zu start states, %zu targets, %zu limits", n,
                target_position.size(), limits.size());
  if (!std::isfinite(min_duration_s) || min_duration_s < 0.0)
    return fail(TrajectoryStatus::kInvalidInput, "min_duration_s must be finite and >= 0, got %g",
                min_duration_s);
  for (std::size_t i = 0; i < n; ++i) {
    const DofLimits& l = limits[i];
    const double vals[3] = {l.max_velocity, l.max_acceleration, l.max_jerk};
    const char* names[3] = {"max_velocity", "max_acceleration", "max_jerk"};
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(vals[k]) || !(vals[k] > 0.0))
        return fail(TrajectoryStatus::kInvalidInput, "dof %zu: %s must be finite and > 0, got %g",
                    i, names[k], vals[k]);
    const DofState& s = start[i];
    const double sv[3] = {s.position, s.velocity, s.acceleration};
    const char* sn[3] = {"position", "velocity", "acceleration"};
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(sv[k]))
        return fail(TrajectoryStatus::kInvalidInput, "dof %zu: start %s is not finite (%g)", i,
                    sn[k], sv[k]);
    if (!std::isfinite(target_position[i]))
      return fail(TrajectoryStatus::kInvalidInput, "dof %zu: target position is not finite (%g)", i,
                  target_position[i]);
  }
  std::array<Setup, kMaxDof> setups;
  std::array<Choice, kMaxDof> choices;
  double duration = min_duration_s;
  for (std::size_t i = 0; i < n; ++i) {
    const TrajectoryStatus st =
        optimal(start[i], target_position[i], limits[i], setups[i], choices[i], out.profiles_[i]);
    if (st != TrajectoryStatus::kOk)
      return fail(st, "dof %zu: time-optimal profile failed (start %g %g %g, target %g)", i,
                  start[i].position, start[i].velocity, start[i].acceleration, target_position[i]);
    duration = std::max(duration, out.profiles_[i].duration());
  }
  for (std::size_t i = 0; i < n; ++i) {
    const TrajectoryStatus st = stretchTo(start[i], target_position[i], limits[i], setups[i],
                                          choices[i], duration, out.profiles_[i]);
    if (st != TrajectoryStatus::kOk)
      return fail(st, "dof %zu: synchronised profile failed (duration %g s)", i, duration);
  }
  out.dof_ = static_cast<int>(n);
  out.duration_s_ = duration;
  return TrajectoryStatus::kOk;
}

}  // namespace linework::servo
