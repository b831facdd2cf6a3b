// Cartesian MoveP trajectory; the method and the paper mapping are documented in
// cartesian_trajectory.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include <linework/servo/cartesian_trajectory.hpp>

namespace linework::servo {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool positiveFinite(double x) { return std::isfinite(x) && x > 0.0; }

bool checkFields(std::initializer_list<std::pair<const char*, double>> fields, const char* type,
                 std::string* why) {
  for (const auto& [name, value] : fields) {
    if (!positiveFinite(value)) {
      if (why)
        *why = std::string(type) + "." + name + " must be finite and > 0, got " +
               std::to_string(value);
      return false;
    }
  }
  return true;
}

bool finitePose(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

struct Geometry {
  Eigen::Quaterniond q0, q1;
  Eigen::Vector3d delta, axis_base;
  double length, angle;
};

/// Translation, shorter-arc quaternions, geodesic angle in [0, pi] and its base-frame axis.
Geometry geometry(const Eigen::Isometry3d& T0, const Eigen::Isometry3d& T1) noexcept {
  Geometry g;
  g.q0 = Eigen::Quaterniond(T0.linear()).normalized();
  g.q1 = Eigen::Quaterniond(T1.linear()).normalized();
  if (g.q0.dot(g.q1) < 0.0) g.q1.coeffs() = -g.q1.coeffs();
  g.delta = T1.translation() - T0.translation();
  g.length = g.delta.norm();
  const Eigen::Quaterniond rel = g.q0.conjugate() * g.q1;  // R0^T R1, w >= 0
  const double s = rel.vec().norm();
  g.angle = 2.0 * std::atan2(s, std::abs(rel.w()));
  g.axis_base = s > 0.0 ? Eigen::Vector3d(g.q0 * (rel.vec() / s)) : Eigen::Vector3d::UnitX();
  return g;
}

}  // namespace

bool CartesianLimits::isValid(std::string* why) const {
  return checkFields({{"velocity_mps", velocity_mps},
                      {"acceleration_mps2", acceleration_mps2},
                      {"jerk_mps3", jerk_mps3},
                      {"angular_velocity_radps", angular_velocity_radps},
                      {"angular_acceleration_radps2", angular_acceleration_radps2},
                      {"angular_jerk_radps3", angular_jerk_radps3}},
                     "CartesianLimits", why);
}

bool PaperMotionParameters::isValid(std::string* why) const {
  return checkFields({{"velocity_cmps", velocity_cmps},
                      {"angular_velocity_degps", angular_velocity_degps},
                      {"sampling_ms", sampling_ms}},
                     "PaperMotionParameters", why);
}

bool PaperProfileShape::isValid(std::string* why) const {
  for (const auto& [name, value] :
       {std::pair{"accel_fraction", accel_fraction}, std::pair{"jerk_fraction", jerk_fraction}}) {
    if (!(std::isfinite(value) && value > 0.0 && value <= 0.5)) {
      if (why)
        *why = std::string("PaperProfileShape.") + name + " must be in (0, 0.5], got " +
               std::to_string(value);
      return false;
    }
  }
  return true;
}

CartesianLimits limitsFromPaper(const PaperMotionParameters& parameters, double path_length_m,
                                double angle_rad, const PaperProfileShape& shape) {
  std::string why;
  if (!parameters.isValid(&why)) throw std::invalid_argument("limitsFromPaper: " + why);
  if (!shape.isValid(&why)) throw std::invalid_argument("limitsFromPaper: " + why);
  if (!(std::isfinite(path_length_m) && path_length_m >= 0.0))
    throw std::invalid_argument("limitsFromPaper: path_length_m must be finite and >= 0, got " +
                                std::to_string(path_length_m));
  if (!(std::isfinite(angle_rad) && angle_rad >= 0.0))
    throw std::invalid_argument("limitsFromPaper: angle_rad must be finite and >= 0, got " +
                                std::to_string(angle_rad));
  const double v_avg = parameters.velocity_cmps * 0.01;
  const double w_avg = parameters.angular_velocity_degps * kPi / 180.0;
  double T = std::max(path_length_m / v_avg, angle_rad / w_avg);
  if (!(T > 0.0)) T = 1.0;
  const double Ta = shape.accel_fraction * T, Tj = shape.jerk_fraction * Ta;
  const double sv = 1.0 / (T * (1.0 - shape.accel_fraction));
  const double sa = sv / (Ta - Tj);
  const double sj = sa / Tj;
  // The slower of translation/rotation has L_eff = L (its average is met exactly); the
  // other gets the limits of a move at its own average over T (looser, never binding).
  const double L = v_avg * T, theta = w_avg * T;
  return CartesianLimits{sv * L, sa * L, sj * L, sv * theta, sa * theta, sj * theta};
}

TrajectoryStatus CartesianTrajectory::plan(const Eigen::Isometry3d& T_base_start,
                                           const Eigen::Isometry3d& T_base_goal,
                                           const CartesianLimits& limits) noexcept {
  error_[0] = '\0';
  auto fail = [&](const char* what) {
    std::snprintf(error_.data(), error_.size(), "%s", what);
    return TrajectoryStatus::kInvalidInput;
  };
  if (!finitePose(T_base_start)) return fail("T_base_start is not finite");
  if (!finitePose(T_base_goal)) return fail("T_base_goal is not finite");
  const double fields[6] = {limits.velocity_mps,
                            limits.acceleration_mps2,
                            limits.jerk_mps3,
                            limits.angular_velocity_radps,
                            limits.angular_acceleration_radps2,
                            limits.angular_jerk_radps3};
  const char* names[6] = {
      "velocity_mps",           "acceleration_mps2",           "jerk_mps3",
      "angular_velocity_radps", "angular_acceleration_radps2", "angular_jerk_radps3"};
  for (int k = 0; k < 6; ++k) {
    if (!positiveFinite(fields[k])) {
      std::snprintf(error_.data(), error_.size(),
                    "CartesianLimits.%s must be finite and > 0, got %g", names[k], fields[k]);
      return TrajectoryStatus::kInvalidInput;
    }
  }
  const Geometry g = geometry(T_base_start, T_base_goal);
  // Limits of s: the tightest of translation (x / L) and rotation (x / theta).
  double sl[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity()};
  if (g.length > 0.0)
    for (int k = 0; k < 3; ++k) sl[k] = std::min(sl[k], fields[k] / g.length);
  if (g.angle > 0.0)
    for (int k = 0; k < 3; ++k) sl[k] = std::min(sl[k], fields[3 + k] / g.angle);
  const bool still = !(g.length > 0.0) && !(g.angle > 0.0);
  const DofLimits s_limits = still ? DofLimits{1.0, 1.0, 1.0} : DofLimits{sl[0], sl[1], sl[2]};
  DofProfile law;
  const TrajectoryStatus st = planTimeOptimal(DofState{}, still ? 0.0 : 1.0, s_limits, law);
  if (st != TrajectoryStatus::kOk) {
    std::snprintf(error_.data(), error_.size(), "time law: %s (L = %g m, angle = %g rad)",
                  toString(st).data(), g.length, g.angle);
    return st;
  }
  T_base_start_ = T_base_start;
  T_base_goal_ = T_base_goal;
  q_start_ = g.q0;
  q_goal_ = g.q1;
  delta_m_ = g.delta;
  axis_base_ = g.axis_base;
  length_m_ = g.length;
  angle_rad_ = g.angle;
  limits_ = limits;
  time_law_ = law;
  sampling_s_ = 0.1;
  return TrajectoryStatus::kOk;
}

TrajectoryStatus CartesianTrajectory::planFromPaper(const Eigen::Isometry3d& T_base_start,
                                                    const Eigen::Isometry3d& T_base_goal,
                                                    const PaperMotionParameters& parameters,
                                                    const PaperProfileShape& shape) noexcept {
  error_[0] = '\0';
  if (!finitePose(T_base_start) || !finitePose(T_base_goal)) {
    std::snprintf(error_.data(), error_.size(), "%s is not finite",
                  finitePose(T_base_start) ? "T_base_goal" : "T_base_start");
    return TrajectoryStatus::kInvalidInput;
  }
  CartesianLimits limits;
  try {
    const Geometry g = geometry(T_base_start, T_base_goal);
    limits = limitsFromPaper(parameters, g.length, g.angle, shape);
  } catch (const std::exception& e) {
    std::snprintf(error_.data(), error_.size(), "%s", e.what());
    return TrajectoryStatus::kInvalidInput;
  }
  const TrajectoryStatus st = plan(T_base_start, T_base_goal, limits);
  if (st == TrajectoryStatus::kOk) sampling_s_ = parameters.sampling_ms * 1e-3;
  return st;
}

TrajectoryStatus CartesianTrajectory::sample(double t, CartesianSample& out) const noexcept {
  const double T = time_law_.duration();
  if (std::isnan(t)) t = 0.0;
  t = std::clamp(t, 0.0, T);
  out.time_s = t;
  if (t >= T) {
    out.s = 1.0;
    out.T_base_tool = T_base_goal_;
    out.linear_velocity_mps.setZero();
    out.angular_velocity_radps.setZero();
    out.linear_acceleration_mps2.setZero();
    return TrajectoryStatus::kFinished;
  }
  const DofState st = time_law_.stateAt(t);
  const double s = std::clamp(st.position, 0.0, 1.0);
  out.s = s;
  out.T_base_tool.setIdentity();
  out.T_base_tool.linear() = q_start_.slerp(s, q_goal_).toRotationMatrix();
  out.T_base_tool.translation() = T_base_start_.translation() + s * delta_m_;
  out.linear_velocity_mps = st.velocity * delta_m_;
  out.angular_velocity_radps = (st.velocity * angle_rad_) * axis_base_;
  out.linear_acceleration_mps2 = st.acceleration * delta_m_;
  return TrajectoryStatus::kWorking;
}

CartesianSample CartesianTrajectory::sample(double t) const noexcept {
  CartesianSample s;
  sample(t, s);
  return s;
}

std::vector<CartesianSample> CartesianTrajectory::sampleTable(double dt_s) const {
  if (!positiveFinite(dt_s))
    throw std::invalid_argument(
        "CartesianTrajectory::sampleTable: dt_s must be finite and > 0, got " +
        std::to_string(dt_s));
  const double T = duration();
  const double steps = std::floor(T / dt_s);
  if (steps > 1e7)
    throw std::invalid_argument("CartesianTrajectory::sampleTable: " + std::to_string(steps) +
                                " samples (duration " + std::to_string(T) + " s, dt " +
                                std::to_string(dt_s) + " s) exceed 10^7");
  const auto n = static_cast<long>(steps);
  std::vector<CartesianSample> table;
  table.reserve(static_cast<std::size_t>(n + 2));
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt_s;
    if (k > 0 && t >= T * (1.0 - 1e-12)) break;  // the last sample is exactly T
    table.push_back(sample(t));
  }
  if (T > 0.0 || table.empty()) table.push_back(sample(T));
  return table;
}

std::vector<CartesianSample> CartesianTrajectory::samplePositionTable() const {
  return sampleTable(sampling_s_);
}

}  // namespace linework::servo
