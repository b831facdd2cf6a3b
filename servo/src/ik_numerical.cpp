// Numerical IK (Levenberg-Marquardt with joint limits and random restarts), the chain
// extraction shared with the analytic solver, and the common types of ik.hpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <stdexcept>

#include <linework/servo/ik.hpp>

#include "ik_chain.hpp"

namespace linework::servo {

namespace detail {

Eigen::Isometry3d IkChain::motion(int i, double v) const {
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  const auto k = static_cast<size_t>(i);
  if (prismatic[k]) {
    M.translation() = axis[k] * v;
  } else {
    M.linear() = Eigen::AngleAxisd(v, axis[k]).toRotationMatrix();
  }
  return M;
}

Eigen::Isometry3d IkChain::fkLink(const double* q, int k) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < k; ++i) T = T * F[static_cast<size_t>(i)] * motion(i, q[i]);
  return T;
}

Eigen::Isometry3d IkChain::fk(const double* q) const { return fkLink(q, dof) * T_last_frame; }

void IkChain::fkJacobian(const double* q, Eigen::Isometry3d& T, Jac& J) const {
  // Joint axes and origins in the base frame, then the columns of J.
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxDof> a(3, dof), p(3, dof);
  T.setIdentity();
  for (int i = 0; i < dof; ++i) {
    T = T * F[static_cast<size_t>(i)];
    a.col(i) = T.linear() * axis[static_cast<size_t>(i)];
    p.col(i) = T.translation();
    T = T * motion(i, q[i]);
  }
  T = T * T_last_frame;
  J.resize(6, dof);
  const Eigen::Vector3d pf = T.translation();
  for (int i = 0; i < dof; ++i) {
    if (prismatic[static_cast<size_t>(i)]) {
      J.col(i) << a.col(i), Eigen::Vector3d::Zero();
    } else {
      J.col(i) << a.col(i).cross(pf - p.col(i)), a.col(i);
    }
  }
}

double rotationAngle(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb) {
  return Eigen::AngleAxisd(Ra.transpose() * Rb).angle();
}

IkChain buildChain(const models::Kinematics& kin, const std::string& frame_in,
                   const std::string& who) {
  const models::RobotModel& m = kin.model();
  IkChain c;
  c.frame = frame_in.empty() ? m.tool.tcp_frame : frame_in;
  if (c.frame.empty()) {
    throw std::invalid_argument(who + ": no frame given and robot '" + m.name +
                                "' has no tool.tcp_frame");
  }
  if (!kin.hasFrame(c.frame)) {
    std::string list;
    for (const auto& n : kin.frameNames()) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument(who + ": unknown frame '" + c.frame + "' (known: " + list + ")");
  }
  c.joint_names = kin.armJointNames();
  c.dof = kin.armDof();
  if (c.dof < 1 || c.dof > kMaxDof) {
    throw std::invalid_argument(who + ": robot '" + m.name + "' has " + std::to_string(c.dof) +
                                " arm joints; the IK handles 1 to " + std::to_string(kMaxDof));
  }
  // The link the frame hangs on, then up the tree to the last arm joint's child.
  std::string link = c.frame;
  if (const models::FrameSpec* f = m.findFrame(c.frame)) link = f->link;
  if (m.stereo && m.stereo->frame == c.frame) link = m.stereo->link;
  if (m.ft && m.ft->frame == c.frame) link = m.ft->link;
  std::map<std::string, const models::JointSpec*> parent_joint;
  for (const models::JointSpec* j : m.allJoints()) parent_joint[j->child_link] = j;
  const models::JointSpec* last = m.findJoint(c.joint_names.back());
  bool below_last = false;
  for (std::string l = link;;) {
    if (l == last->child_link) {
      below_last = true;
      break;
    }
    const auto it = parent_joint.find(l);
    if (it == parent_joint.end()) break;
    l = it->second->parent_link;
  }
  if (!below_last) {
    throw std::invalid_argument(who + ": frame '" + c.frame +
                                "' is not moved by the last arm joint '" + last->name +
                                "'; IK needs a frame at or below link '" + last->child_link + "'");
  }
  // Constant transforms from the kinematics at q = 0: the child link frame of a joint at
  // q = 0 is its joint frame (robot.hpp).
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(c.dof);
  Eigen::Isometry3d T_prev = Eigen::Isometry3d::Identity();
  c.lower.resize(c.dof);
  c.upper.resize(c.dof);
  c.velocity.resize(c.dof);
  c.reach_bound_m = 0.0;
  for (int i = 0; i < c.dof; ++i) {
    const models::JointSpec* j = m.findJoint(c.joint_names[static_cast<size_t>(i)]);
    const Eigen::Isometry3d T_base_joint = kin.fk(q0, j->child_link);
    c.F.push_back(T_prev.inverse() * T_base_joint);
    c.axis.push_back(j->axis.normalized());
    c.prismatic.push_back(j->type == models::JointType::prismatic);
    c.wraps.push_back(!c.prismatic.back() &&
                      j->position_upper - j->position_lower >= 2.0 * M_PI - 1e-9);
    c.lower[i] = j->position_lower;
    c.upper[i] = j->position_upper;
    c.velocity[i] = j->velocity_limit;
    if (i > 0) c.reach_bound_m += c.F.back().translation().norm();
    if (c.prismatic.back()) {
      c.reach_bound_m += std::max(std::abs(j->position_lower), std::abs(j->position_upper));
    }
    T_prev = T_base_joint;
  }
  c.T_last_frame = T_prev.inverse() * kin.fk(q0, c.frame);
  c.reach_bound_m += c.T_last_frame.translation().norm();
  // Self-check against the kinematics at an arbitrary configuration within the limits.
  Eigen::VectorXd q(c.dof);
  for (int i = 0; i < c.dof; ++i) {
    q[i] = c.lower[i] + (0.3 + 0.05 * i) * (c.upper[i] - c.lower[i]);
  }
  const Eigen::Isometry3d T_kin = kin.fk(q, c.frame), T_own = c.fk(q.data());
  if ((T_kin.matrix() - T_own.matrix()).cwiseAbs().maxCoeff() > 1e-9) {
    throw std::logic_error(who + ": chain extraction disagrees with Kinematics::fk");
  }
  return c;
}

}  // namespace detail

using detail::IkChain;
using detail::Jac;
using detail::VecQ;
using detail::Vector6d;

// --- common types -----------------------------------------------------------------

bool IkOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& msg) {
    if (why) *why = "IkOptions: " + msg;
    return false;
  };
  if (!(position_tolerance_m > 0.0) || !std::isfinite(position_tolerance_m)) {
    return fail("position_tolerance_m must be > 0 and finite, got " +
                std::to_string(position_tolerance_m));
  }
  if (!(rotation_tolerance_rad > 0.0) || !std::isfinite(rotation_tolerance_rad)) {
    return fail("rotation_tolerance_rad must be > 0 and finite, got " +
                std::to_string(rotation_tolerance_rad));
  }
  if (!(time_budget_s > 0.0) || !std::isfinite(time_budget_s)) {
    return fail("time_budget_s must be > 0 and finite, got " + std::to_string(time_budget_s));
  }
  if (max_restarts < 0) {
    return fail("max_restarts must be >= 0, got " + std::to_string(max_restarts));
  }
  if (max_iterations_per_attempt < 1) {
    return fail("max_iterations_per_attempt must be >= 1, got " +
                std::to_string(max_iterations_per_attempt));
  }
  if (why) why->clear();
  return true;
}

std::string_view toString(IkStatus status) {
  switch (status) {
    case IkStatus::kSolved:
      return "solved";
    case IkStatus::kUnreachable:
      return "unreachable";
    case IkStatus::kOutsideLimits:
      return "outside joint limits";
    case IkStatus::kTimeout:
      return "timeout";
    case IkStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

std::string IkSummary::report() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%s%s%s%s: %d iterations, %d restarts, %d solutions, error %.2e m %.2e rad, "
                "%.1f us",
                std::string(toString(status)).c_str(), detail[0] ? " (" : "", detail,
                detail[0] ? ")" : "", iterations, restarts, solutions, position_error_m,
                rotation_error_rad, time_s * 1e6);
  return buf;
}

// --- IkSolver ---------------------------------------------------------------------

struct IkSolver::Impl {
  IkChain chain;
  IkOptions options;
  Eigen::VectorXd lower, upper;
};

namespace {

using Clock = std::chrono::steady_clock;

/// e = [p_t - p; rotation vector of R_t R^T] (base frame).
/// The log map directly: R = R_t R^T, v = vee(R - R^T) / 2 = sin(theta) n,
/// cos(theta) = (tr R - 1) / 2; near theta = pi (sin small, cos < 0) v loses the axis and
/// Eigen's AngleAxis (via the quaternion) takes over.
Vector6d poseError(const Eigen::Isometry3d& T_target, const Eigen::Isometry3d& T) {
  Vector6d e;
  e.head<3>() = T_target.translation() - T.translation();
  const Eigen::Matrix3d R = T_target.linear() * T.linear().transpose();
  const Eigen::Vector3d v(0.5 * (R(2, 1) - R(1, 2)), 0.5 * (R(0, 2) - R(2, 0)),
                          0.5 * (R(1, 0) - R(0, 1)));
  const double sn = v.norm(), cs = 0.5 * (R.trace() - 1.0);
  if (cs > 0.0) {
    // theta < pi / 2: theta / sin(theta) is well conditioned (-> 1 as theta -> 0).
    e.tail<3>() = sn > 1e-300 ? Eigen::Vector3d(v * (std::atan2(sn, cs) / sn)) : v;
  } else if (sn > 1e-3) {
    e.tail<3>() = v * (std::atan2(sn, cs) / sn);
  } else {
    const Eigen::AngleAxisd aa(R);
    e.tail<3>() = aa.axis() * aa.angle();
  }
  return e;
}

bool finitePose(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

/// q into [lower, upper]: a revolute joint first tries its 2 pi copies, then clamps.
void project(const IkChain& c, VecQ& q) {
  constexpr double kTwoPi = 2.0 * M_PI;
  for (int i = 0; i < c.dof; ++i) {
    double v = q[i];
    if (!c.prismatic[static_cast<size_t>(i)]) {
      if (v > c.upper[i]) {
        v -= kTwoPi * std::ceil((v - c.upper[i]) / kTwoPi);
      } else if (v < c.lower[i]) {
        v += kTwoPi * std::ceil((c.lower[i] - v) / kTwoPi);
      }
      if (v < c.lower[i] || v > c.upper[i]) v = q[i];
    }
    q[i] = std::clamp(v, c.lower[i], c.upper[i]);
  }
}

}  // namespace

IkSolver::IkSolver(const models::Kinematics& kinematics, const std::string& frame,
                   const IkOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument("IkSolver: " + why);
  auto impl = std::make_shared<Impl>();
  impl->chain = detail::buildChain(kinematics, frame, "IkSolver");
  impl->options = options;
  impl->lower = impl->chain.lower;
  impl->upper = impl->chain.upper;
  impl_ = std::move(impl);
}

const std::string& IkSolver::frame() const { return impl_->chain.frame; }
const IkOptions& IkSolver::options() const { return impl_->options; }
int IkSolver::dof() const { return impl_->chain.dof; }
const Eigen::VectorXd& IkSolver::lowerLimits() const { return impl_->lower; }
const Eigen::VectorXd& IkSolver::upperLimits() const { return impl_->upper; }

Eigen::Isometry3d IkSolver::fk(const Eigen::VectorXd& q_arm) const {
  if (q_arm.size() != dof()) {
    throw std::invalid_argument("IkSolver::fk: q_arm has " + std::to_string(q_arm.size()) +
                                " entries, the arm " + std::to_string(dof()));
  }
  return impl_->chain.fk(q_arm.data());
}

IkSummary IkSolver::solve(const Eigen::Isometry3d& T_target, const Eigen::VectorXd& q_seed,
                          Eigen::VectorXd& q_out) const {
  const auto t0 = Clock::now();
  const IkChain& c = impl_->chain;
  const IkOptions& o = impl_->options;
  IkSummary s;
  const auto finish = [&](IkStatus status, const char* detail) {
    s.status = status;
    s.detail = detail;
    s.time_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return s;
  };
  if (q_seed.size() != c.dof || !q_seed.allFinite()) {
    return finish(IkStatus::kInvalidInput, "q_seed of the wrong size or not finite");
  }
  if (!finitePose(T_target)) return finish(IkStatus::kInvalidInput, "target pose not finite");
  q_out.resize(c.dof);

  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(o.time_budget_s));
  const double tol_p = o.position_tolerance_m, tol_r = o.rotation_tolerance_rad;

  VecQ q = q_seed;
  project(c, q);
  // Reach bound: |p_frame - p_joint1| can never exceed it.
  const double dist = (T_target.translation() - c.F[0].translation()).norm();
  if (dist > c.reach_bound_m) {
    const Vector6d e = poseError(T_target, c.fk(q.data()));
    q_out = q;
    s.position_error_m = e.head<3>().norm();
    s.rotation_error_rad = e.tail<3>().norm();
    return finish(IkStatus::kUnreachable, "target beyond the arm's reach");
  }

  std::mt19937_64 rng(o.seed);
  double best_cost = std::numeric_limits<double>::infinity();
  VecQ q_best = q;
  Vector6d e_best = Vector6d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Isometry3d T;
  Jac J(6, c.dof), J_new(6, c.dof);
  using MatQ =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, detail::kMaxDof, detail::kMaxDof>;
  MatQ H(c.dof, c.dof), A(c.dof, c.dof);
  VecQ g(c.dof), dq(c.dof), q_new(c.dof);
  bool timed_out = false;

  for (int attempt = 0; attempt <= o.max_restarts; ++attempt) {
    if (attempt > 0) {
      if (Clock::now() >= deadline) {
        timed_out = true;
        break;
      }
      ++s.restarts;
      for (int i = 0; i < c.dof; ++i) {
        q[i] = std::uniform_real_distribution<double>(c.lower[i], c.upper[i])(rng);
      }
    }
    c.fkJacobian(q.data(), T, J);
    Vector6d e = poseError(T_target, T);
    double cost = e.squaredNorm();
    // Marquardt's damping: start small (near Gauss-Newton), x10 on a rejected step,
    // /3 on a kept one (tuned on the lw6 arm: 1e-5..1e-2 and /10 cost more iterations).
    double lambda = 1e-3;
    int stall = 0;
    for (int it = 0; it < o.max_iterations_per_attempt; ++it) {
      if (cost < best_cost) {
        best_cost = cost;
        q_best = q;
        e_best = e;
      }
      if (e.head<3>().norm() <= tol_p && e.tail<3>().norm() <= tol_r) {
        q_out = q;
        s.position_error_m = e.head<3>().norm();
        s.rotation_error_rad = e.tail<3>().norm();
        s.solutions = 1;
        return finish(IkStatus::kSolved, "");
      }
      if ((it & 7) == 7 && Clock::now() >= deadline) {
        timed_out = true;
        break;
      }
      H.noalias() = J.transpose() * J;
      g.noalias() = J.transpose() * e;
      bool accepted = false;
      while (lambda < 1e10) {
        A = H;
        for (int i = 0; i < c.dof; ++i) A(i, i) += lambda * (H(i, i) + 1e-9);
        dq = A.llt().solve(g);
        // Active set: a joint resting on a limit that the step pushes outward is held
        // there and the step re-solved without it, so the step slides along the limit
        // instead of being cut by the clamp (joints that wrap by 2 pi are never held).
        bool held = false;
        VecQ gh = g;
        for (int i = 0; i < c.dof; ++i) {
          if (c.wraps[static_cast<size_t>(i)]) continue;
          if ((q[i] <= c.lower[i] && dq[i] < 0.0) || (q[i] >= c.upper[i] && dq[i] > 0.0)) {
            A.row(i).setZero();
            A.col(i).setZero();
            A(i, i) = 1.0;
            gh[i] = 0.0;
            held = true;
          }
        }
        if (held) dq = A.llt().solve(gh);
        q_new = q + dq;
        project(c, q_new);
        c.fkJacobian(q_new.data(), T, J_new);
        ++s.iterations;
        const Vector6d e_new = poseError(T_target, T);
        const double cost_new = e_new.squaredNorm();
        if (cost_new < cost) {
          stall = (cost - cost_new < 1e-6 * cost) ? stall + 1 : 0;
          q = q_new;
          J = J_new;
          e = e_new;
          cost = cost_new;
          lambda = std::max(lambda / 3.0, 1e-9);
          accepted = true;
          break;
        }
        lambda *= 10.0;
      }
      if (!accepted || stall >= 4) break;  // local minimum (often at a limit): restart
    }
    if (timed_out) break;
    if (cost < best_cost) {
      best_cost = cost;
      q_best = q;
      e_best = e;
    }
  }
  q_out = q_best;
  s.position_error_m = e_best.head<3>().norm();
  s.rotation_error_rad = e_best.tail<3>().norm();
  if (timed_out) return finish(IkStatus::kTimeout, "no solution within the time budget");
  return finish(IkStatus::kUnreachable, "no solution within the joint limits in any attempt");
}

}  // namespace linework::servo
