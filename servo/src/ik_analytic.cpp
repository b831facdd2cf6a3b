// Closed-form IK for ortho-parallel 6R arms with a spherical wrist; the math is in ik.hpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <linework/servo/ik.hpp>

#include "ik_chain.hpp"

namespace linework::servo {

using detail::Vector6d;

namespace {

constexpr double kTwoPi = 2.0 * M_PI;
/// Geometric checks of create(): axes parallel / perpendicular and lines meeting,
/// well above the rounding of a Robot DB (rpy in degrees, ~1e-16 rad) and below any
/// real offset.
constexpr double kStructureTol = 1e-9;
/// FK check of every solution (see ik.hpp): position (m) and rotation (rad).
constexpr double kVerifyPositionTol = 1e-9;
constexpr double kVerifyRotationTol = 1e-9;
/// |sin q5| below this is the wrist singularity.
constexpr double kWristSingular = 1e-10;

/// Planar angle of (alpha, beta).
double ang(const Eigen::Vector2d& v) { return std::atan2(v.y(), v.x()); }

/// Rotation about u by q in the (r, z) coordinates (r = u x z): (a, b) -> (a c + b s, b c - a s).
Eigen::Vector2d rotPlane(double q, const Eigen::Vector2d& v) {
  const double c = std::cos(q), s = std::sin(q);
  return {v.x() * c + v.y() * s, v.y() * c - v.x() * s};
}

/// The 2 pi copy of theta within [lo, hi] nearest ref; false if none.
bool fitLimits(double theta, double lo, double hi, double ref, double& out) {
  const double slack = 1e-12;
  const double kmin = std::ceil((lo - slack - theta) / kTwoPi);
  const double kmax = std::floor((hi + slack - theta) / kTwoPi);
  if (kmin > kmax) return false;
  const double k = std::clamp(std::round((ref - theta) / kTwoPi), kmin, kmax);
  out = std::clamp(theta + kTwoPi * k, lo, hi);
  return true;
}

/// Closest points of two lines (p + s a, q + t b); returns the distance between them and
/// the midpoint in *mid. Parallel lines return +inf.
double lineDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& q,
                    const Eigen::Vector3d& b, Eigen::Vector3d* mid) {
  const Eigen::Vector3d w = p - q;
  const double aa = a.dot(a), ab = a.dot(b), bb = b.dot(b), aw = a.dot(w), bw = b.dot(w);
  const double D = aa * bb - ab * ab;
  if (D < 1e-12) return std::numeric_limits<double>::infinity();
  const double s = (ab * bw - bb * aw) / D, t = (aa * bw - ab * aw) / D;
  const Eigen::Vector3d x = p + s * a, y = q + t * b;
  if (mid) *mid = 0.5 * (x + y);
  return (x - y).norm();
}

double pointLineDistance(const Eigen::Vector3d& x, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& a) {
  return (x - p).cross(a).norm();
}

}  // namespace

struct AnalyticIk::Impl {
  detail::IkChain chain;
  // Joint 1: origin o1 on its axis z; (r, u, z) right-handed with u = axis 2 at q = 0.
  Eigen::Vector3d o1, z, u, r;
  double b = 0.0;             ///< Lateral offset of the wrist centre along u.
  Eigen::Vector2d s, E, W;    ///< Shoulder, upper arm, forearm in (r, z).
  double K = 0.0, M = 0.0;    ///< E.W and E x W.
  Eigen::Vector3d c_frame;    ///< Wrist centre in the target frame.
  Eigen::Matrix3d R_frame_6;  ///< R_6_frame^T.
  Eigen::Matrix3d B, Q6T;     ///< Wrist basis [A4 A5 A4xA5] and Q6^T (link 3).
  double sigma = 1.0;         ///< A6 . A4 (+-1).
  double scale = 1.0;         ///< Reach bound, for the FK check.

  /// Candidates: fills out[] (within limits, FK-checked), returns their number;
  /// *geometric = solutions before the limits; *why = reason when none at all.
  int solve(const Eigen::Isometry3d& T, const double* ref, std::array<Vector6d, 8>& out,
            int* geometric, const char** why) const;
};

std::optional<AnalyticIk> AnalyticIk::create(const models::Kinematics& kinematics,
                                             const std::string& frame, std::string* why) {
  auto impl = std::make_shared<Impl>();
  impl->chain = detail::buildChain(kinematics, frame, "AnalyticIk");
  const detail::IkChain& c = impl->chain;
  const auto fail = [&](const std::string& msg) -> std::optional<AnalyticIk> {
    if (why) *why = "AnalyticIk: robot '" + kinematics.model().name + "': " + msg;
    return std::nullopt;
  };
  if (c.dof != 6) return fail(std::to_string(c.dof) + " arm joints, needs 6");
  for (int i = 0; i < 6; ++i) {
    if (c.prismatic[static_cast<size_t>(i)]) {
      return fail(c.joint_names[static_cast<size_t>(i)] + " is prismatic, needs 6 revolute");
    }
  }
  // Joint origins and axes at q = 0 in the base frame.
  std::array<Eigen::Vector3d, 6> p, A;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) {
    T = T * c.F[static_cast<size_t>(i)];
    p[static_cast<size_t>(i)] = T.translation();
    A[static_cast<size_t>(i)] = T.linear() * c.axis[static_cast<size_t>(i)];
  }
  const Eigen::Isometry3d T_base_6 = T;
  char buf[200];
  const auto num = [&](const char* fmt, double v) {
    std::snprintf(buf, sizeof buf, fmt, v);
    return std::string(buf);
  };
  const double d12 = std::abs(A[0].dot(A[1]));
  if (d12 > kStructureTol) return fail(num("axis 2 not perpendicular to axis 1 (cos %.3g)", d12));
  const double p23 = A[1].cross(A[2]).norm();
  if (p23 > kStructureTol) return fail(num("axis 3 not parallel to axis 2 (sin %.3g)", p23));
  Eigen::Vector3d wc;
  const double d45 = lineDistance(p[3], A[3], p[4], A[4], &wc);
  if (!(d45 <= kStructureTol)) {
    return fail(num("axes 4 and 5 do not meet (%.3g m apart): no spherical wrist", d45));
  }
  const double d6 = pointLineDistance(wc, p[5], A[5]);
  if (d6 > kStructureTol) {
    return fail(num("axis 6 misses the wrist centre by %.3g m: no spherical wrist", d6));
  }
  if (std::abs(A[3].dot(A[4])) > kStructureTol || std::abs(A[5].dot(A[4])) > kStructureTol) {
    return fail("axis 5 not perpendicular to axes 4 and 6");
  }
  const double p46 = A[3].cross(A[5]).norm();
  if (p46 > kStructureTol) {
    return fail(num("axes 4 and 6 not parallel at q = 0 (sin %.3g)", p46));
  }

  Impl& m = *impl;
  m.o1 = p[0];
  m.z = A[0];
  m.u = A[1];
  m.r = m.u.cross(m.z);
  const auto plane = [&](const Eigen::Vector3d& v) {
    return Eigen::Vector2d(v.dot(m.r), v.dot(m.z));
  };
  m.b = (wc - m.o1).dot(m.u);
  m.s = plane(p[1] - m.o1);
  m.E = plane(p[2] - p[1]);
  m.W = plane(wc - p[2]);
  m.K = m.E.dot(m.W);
  m.M = m.E.x() * m.W.y() - m.E.y() * m.W.x();
  if (std::hypot(m.K, m.M) < 1e-9) return fail("upper arm or forearm of zero length");
  const Eigen::Vector3d c6 = T_base_6.inverse() * wc;
  m.c_frame = c.T_last_frame.inverse() * c6;
  m.R_frame_6 = c.T_last_frame.linear().transpose();
  // Wrist axes in link 3 at q = 0 (ik.hpp): A4 = F4 a4, Q = F4 F5, A5 = Q a5, Q6 = Q F6.
  const Eigen::Matrix3d F4 = c.F[3].linear(), Q = F4 * c.F[4].linear(), Q6 = Q * c.F[5].linear();
  const Eigen::Vector3d A4 = F4 * c.axis[3], A5 = Q * c.axis[4], A6 = Q6 * c.axis[5];
  m.B.col(0) = A4;
  m.B.col(1) = A5;
  m.B.col(2) = A4.cross(A5);
  m.Q6T = Q6.transpose();
  m.sigma = A6.dot(A4) > 0 ? 1.0 : -1.0;
  m.scale = std::max(1.0, c.reach_bound_m);
  if (why) why->clear();
  return AnalyticIk(std::move(impl));
}

AnalyticIk::AnalyticIk(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

int AnalyticIk::Impl::solve(const Eigen::Isometry3d& T, const double* ref,
                            std::array<Vector6d, 8>& out, int* geometric, const char** why) const {
  *geometric = 0;
  *why = "";
  if (!T.matrix().allFinite()) {
    *why = "target pose not finite";
    return 0;
  }
  const Eigen::Vector3d pc = T * c_frame - o1;
  const double px = pc.dot(r), py = pc.dot(u), pz = pc.dot(z);
  const double rho2 = px * px + py * py;
  double x2 = rho2 - b * b;
  if (x2 < 0.0) {
    if (x2 < -1e-12 * scale * scale) {
      *why = "wrist centre inside the cylinder of the lateral offset about axis 1";
      return 0;
    }
    x2 = 0.0;
  }
  const double xs = std::sqrt(x2);
  const bool shoulder_singular = rho2 < 1e-20 * scale * scale;
  const Eigen::Matrix3d R_base_6 = T.linear() * R_frame_6;
  const double rhoKM = std::hypot(K, M), phi = std::atan2(M, K);
  const double EE = E.squaredNorm(), WW = W.squaredNorm();
  int n = 0;
  bool any_arm = false;
  for (int sh = 0; sh < 2; ++sh) {
    const double x = sh == 0 ? xs : -xs;
    if (sh == 1 && xs == 0.0) break;  // the two shoulder branches coincide
    const double q1 = shoulder_singular ? ref[0] : std::atan2(py, px) - std::atan2(b, x);
    const Eigen::Vector2d d(x - s.x(), pz - s.y());
    double ratio = (d.squaredNorm() - EE - WW) / (2.0 * rhoKM);
    if (std::abs(ratio) > 1.0) {
      if (std::abs(ratio) > 1.0 + 1e-12) continue;
      ratio = std::clamp(ratio, -1.0, 1.0);
    }
    any_arm = true;
    const double ac = std::acos(ratio);
    for (int el = 0; el < 2; ++el) {
      if (el == 1 && ac == 0.0) break;
      const double q3 = el == 0 ? phi + ac : phi - ac;
      const Eigen::Vector2d V = E + rotPlane(q3, W);
      const double q2 = ang(V) - ang(d);
      const double q123[6] = {q1, q2, q3, 0, 0, 0};
      const Eigen::Matrix3d R_base_3 = chain.fkLink(q123, 3).linear();
      const Eigen::Matrix3d G = B.transpose() * (R_base_3.transpose() * R_base_6) * Q6T * B;
      // G = Rx(q4) Ry(q5) Rx(sigma q6). q4 and q5 from the first column; then q6 from the
      // rest R = Ry(q5)^T Rx(q4)^T G = Rx(sigma q6), so the three angles reproduce G to
      // rounding even when sin q5 is tiny and q4 itself is ill-conditioned. The flip
      // (q4 + pi, -q5, q6' + pi) is the same rotation.
      const double sb = std::hypot(G(1, 0), G(2, 0));
      double a0, b0;
      int nw = 2;
      if (sb > kWristSingular) {
        a0 = std::atan2(G(1, 0), -G(2, 0));
        b0 = std::atan2(sb, G(0, 0));
      } else {  // axes 4 and 6 aligned: keep q4 at its reference, q6 takes the rest
        a0 = ref[3];
        b0 = G(0, 0) > 0 ? 0.0 : M_PI;
        nw = 1;
      }
      const Eigen::Matrix3d Rest =
          Eigen::AngleAxisd(b0, Eigen::Vector3d::UnitY()).toRotationMatrix().transpose() *
          Eigen::AngleAxisd(a0, Eigen::Vector3d::UnitX()).toRotationMatrix().transpose() * G;
      const double c0 = std::atan2(Rest(2, 1), Rest(1, 1));
      const double wrist[2][3] = {{a0, b0, c0}, {a0 + M_PI, -b0, c0 + M_PI}};
      for (int w = 0; w < nw; ++w) {
        ++*geometric;
        Vector6d q;
        q << q1, q2, q3, wrist[w][0], wrist[w][1], sigma * wrist[w][2];
        bool ok = true;
        for (int i = 0; i < 6 && ok; ++i) {
          const double th = std::remainder(q[i], kTwoPi);
          ok = fitLimits(th, chain.lower[i], chain.upper[i], ref[i], q[i]);
        }
        if (!ok) continue;
        const Eigen::Isometry3d Tq = chain.fk(q.data());
        const double ep = (Tq.translation() - T.translation()).norm();
        const double er = (Tq.linear() - T.linear()).norm() / std::sqrt(2.0);
        if (ep > kVerifyPositionTol || er > kVerifyRotationTol) continue;
        bool dup = false;
        for (int k = 0; k < n && !dup; ++k)
          dup = (out[static_cast<size_t>(k)] - q).cwiseAbs().maxCoeff() < 1e-9;
        if (!dup) out[static_cast<size_t>(n++)] = q;
      }
    }
  }
  if (!any_arm) *why = "wrist centre out of reach of the shoulder and elbow";
  return n;
}

int AnalyticIk::solveAll(const Eigen::Isometry3d& T_base_frame,
                         std::array<Vector6d, 8>& solutions) const noexcept {
  const double zero[6] = {0, 0, 0, 0, 0, 0};
  int geometric;
  const char* why;
  return impl_->solve(T_base_frame, zero, solutions, &geometric, &why);
}

IkSummary AnalyticIk::solveNearest(const Eigen::Isometry3d& T, const Eigen::VectorXd& q_present,
                                   Eigen::VectorXd& q_out) const {
  const auto t0 = std::chrono::steady_clock::now();
  IkSummary s;
  const auto finish = [&](IkStatus status, const char* detail) {
    s.status = status;
    s.detail = detail;
    s.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  };
  if (q_present.size() != 6 || !q_present.allFinite()) {
    return finish(IkStatus::kInvalidInput, "q_present of the wrong size or not finite");
  }
  if (!T.matrix().allFinite()) return finish(IkStatus::kInvalidInput, "target pose not finite");
  const detail::IkChain& c = impl_->chain;
  std::array<Vector6d, 8> sol;
  int geometric;
  const char* why;
  const int n = impl_->solve(T, q_present.data(), sol, &geometric, &why);
  s.solutions = n;
  q_out.resize(6);
  if (n == 0) {
    q_out = q_present;
    const Eigen::Isometry3d Tq = c.fk(q_present.data());
    s.position_error_m = (Tq.translation() - T.translation()).norm();
    s.rotation_error_rad = detail::rotationAngle(T.linear(), Tq.linear());
    if (geometric > 0) {
      return finish(IkStatus::kOutsideLimits, "every solution is outside the joint limits");
    }
    return finish(IkStatus::kUnreachable, why[0] ? why : "no solution");
  }
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) {
    double d = 0.0;
    for (int i = 0; i < 6; ++i) {
      const double e = (sol[static_cast<size_t>(k)][i] - q_present[i]) / c.velocity[i];
      d += e * e;
    }
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  q_out = sol[static_cast<size_t>(best)];
  const Eigen::Isometry3d Tq = c.fk(q_out.data());
  s.position_error_m = (Tq.translation() - T.translation()).norm();
  s.rotation_error_rad = detail::rotationAngle(T.linear(), Tq.linear());
  return finish(IkStatus::kSolved, "");
}

Eigen::Isometry3d AnalyticIk::fk(const Vector6d& q) const { return impl_->chain.fk(q.data()); }
const std::string& AnalyticIk::frame() const { return impl_->chain.frame; }

std::string AnalyticIk::describe() const {
  const Impl& m = *impl_;
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "lateral offset b %.4f m, shoulder (r %.4f, z %.4f) m from joint 1, upper arm "
                "%.4f m, forearm (elbow -> wrist centre) %.4f m, wrist centre in '%s' "
                "(%.4f, %.4f, %.4f) m",
                m.b, m.s.x(), m.s.y(), m.E.norm(), m.W.norm(), m.chain.frame.c_str(), m.c_frame.x(),
                m.c_frame.y(), m.c_frame.z());
  return buf;
}

// --- ArmIk ----------------------------------------------------------------------------

ArmIk::ArmIk(const models::Kinematics& kinematics, const std::string& frame,
             const IkOptions& options)
    : numerical_(kinematics, frame, options),
      analytic_(AnalyticIk::create(kinematics, frame, &why_not_analytic_)) {}

IkSummary ArmIk::solve(const Eigen::Isometry3d& T_base_frame, const Eigen::VectorXd& q_seed,
                       Eigen::VectorXd& q_out) const {
  if (analytic_) return analytic_->solveNearest(T_base_frame, q_seed, q_out);
  return numerical_.solve(T_base_frame, q_seed, q_out);
}

}  // namespace linework::servo
