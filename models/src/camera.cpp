#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <linework/models/camera.hpp>
#include <linework/models/pose.hpp>

namespace linework::models {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Shortest text that reads back as the same double ("-1", "554.2562584220407", "nan").
std::string numberText(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("PinholeCamera: " + what);
}

void requirePositiveFinite(const char* name, double value) {
  if (!std::isfinite(value) || !(value > 0.0)) {
    invalid(std::string(name) + " must be finite and > 0, got " + numberText(value));
  }
}

void requireInRange(const char* name, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi) {
    invalid(std::string(name) + " must be finite and in [" + numberText(lo) + ", " +
            numberText(hi) + "], got " + numberText(value));
  }
}

void requireFinite(const char* name, double value) {
  if (!std::isfinite(value)) {
    invalid(std::string("distortion ") + name + " must be finite, got " + numberText(value));
  }
}

/// min over u in [0, u_max] of g(u) = 1 + 3 k1 u + 5 k2 u^2 + 7 k3 u^3, the derivative
/// d(r a(r))/dr written in u = r^2. g is a cubic, so its minimum on the interval is at
/// an end point or at a root of g'(u) = 3 k1 + 10 k2 u + 21 k3 u^2.
double minRadialSlope(const Distortion& d, double u_max) {
  const auto g = [&](double u) {
    return 1.0 + u * (3.0 * d.k1 + u * (5.0 * d.k2 + u * 7.0 * d.k3));
  };
  double lowest = std::min(g(0.0), g(u_max));
  const auto consider = [&](double u) {
    if (std::isfinite(u) && u > 0.0 && u < u_max) lowest = std::min(lowest, g(u));
  };
  const double a = 21.0 * d.k3, b = 10.0 * d.k2, c = 3.0 * d.k1;
  if (a != 0.0) {
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double s = std::sqrt(disc);
      consider((-b + s) / (2.0 * a));
      consider((-b - s) / (2.0 * a));
    }
  } else if (b != 0.0) {
    consider(-c / b);
  }
  return lowest;
}

}  // namespace

bool UndistortOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!std::isfinite(tolerance_px) || !(tolerance_px > 0.0)) {
    return fail("tolerance_px must be finite and > 0, got " + numberText(tolerance_px));
  }
  if (max_iterations < 1) {
    return fail("max_iterations must be >= 1, got " + std::to_string(max_iterations));
  }
  if (max_step_halvings < 0) {
    return fail("max_step_halvings must be >= 0, got " + std::to_string(max_step_halvings));
  }
  return true;
}

std::string_view toString(UndistortTermination termination) {
  switch (termination) {
    case UndistortTermination::kConverged:
      return "converged";
    case UndistortTermination::kMaxIterations:
      return "not converged: maximum number of iterations reached";
    case UndistortTermination::kNoProgress:
      return "not converged: no step reduced the residual (no preimage under the distortion)";
    case UndistortTermination::kNotInvertible:
      return "not invertible: the solution lies where the distortion folds over";
    case UndistortTermination::kInvalidInput:
      return "invalid input: pixel is not finite";
  }
  return "unknown termination";
}

PinholeCamera::PinholeCamera(int width_px, int height_px, double fx_px, double fy_px, double cx_px,
                             double cy_px, const Distortion& distortion)
    : width_px_(width_px),
      height_px_(height_px),
      fx_px_(fx_px),
      fy_px_(fy_px),
      cx_px_(cx_px),
      cy_px_(cy_px),
      distortion_(distortion) {
  if (width_px <= 0) invalid("width_px must be > 0, got " + std::to_string(width_px));
  if (height_px <= 0) invalid("height_px must be > 0, got " + std::to_string(height_px));
  requirePositiveFinite("fx_px", fx_px);
  requirePositiveFinite("fy_px", fy_px);
  requireInRange("cx_px", cx_px, -double(width_px), 2.0 * width_px);
  requireInRange("cy_px", cy_px, -double(height_px), 2.0 * height_px);
  requireFinite("k1", distortion.k1);
  requireFinite("k2", distortion.k2);
  requireFinite("p1", distortion.p1);
  requireFinite("p2", distortion.p2);
  requireFinite("k3", distortion.k3);
}

PinholeCamera PinholeCamera::fromIntrinsics(int width_px, int height_px, const IntrinsicVector& v) {
  return PinholeCamera(width_px, height_px, v[0], v[1], v[2], v[3],
                       Distortion{v[4], v[5], v[6], v[7], v[8]});
}

PinholeCamera::IntrinsicVector PinholeCamera::intrinsics() const {
  IntrinsicVector v;
  v << fx_px_, fy_px_, cx_px_, cy_px_, distortion_.k1, distortion_.k2, distortion_.p1,
      distortion_.p2, distortion_.k3;
  return v;
}

Eigen::Matrix3d PinholeCamera::cameraMatrix() const {
  Eigen::Matrix3d K;
  K << fx_px_, 0.0, cx_px_, 0.0, fy_px_, cy_px_, 0.0, 0.0, 1.0;
  return K;
}

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& normalized) const {
  const Distortion& d = distortion_;
  const double x = normalized.x(), y = normalized.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x),
          y * radial + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y};
}

Eigen::Matrix2d PinholeCamera::distortJacobian(const Eigen::Vector2d& normalized) const {
  const Distortion& d = distortion_;
  const double x = normalized.x(), y = normalized.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double radial_slope = d.k1 + r2 * (2.0 * d.k2 + r2 * 3.0 * d.k3);  // da/d(r^2)
  const double cross = 2.0 * x * y * radial_slope + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  Eigen::Matrix2d J;
  J << radial + 2.0 * x * x * radial_slope + 2.0 * d.p1 * y + 6.0 * d.p2 * x, cross, cross,
      radial + 2.0 * y * y * radial_slope + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  return J;
}

bool PinholeCamera::isDistortionInvertibleAt(const Eigen::Vector2d& normalized) const {
  if (!normalized.allFinite()) return false;
  if (!(distortJacobian(normalized).determinant() > 0.0)) return false;
  return minRadialSlope(distortion_, normalized.squaredNorm()) > 0.0;
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& p_cam) const {
  if (!p_cam.allFinite() || !(p_cam.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d distorted = distort(p_cam.head<2>() / p_cam.z());
  const Eigen::Vector2d pixel(fx_px_ * distorted.x() + cx_px_, fy_px_ * distorted.y() + cy_px_);
  if (!pixel.allFinite()) return std::nullopt;
  return pixel;
}

std::optional<ProjectionJacobians> PinholeCamera::projectWithJacobians(
    const Eigen::Vector3d& p_cam) const {
  if (!p_cam.allFinite() || !(p_cam.z() > 0.0)) return std::nullopt;
  // Same arithmetic as project(), so both return bit-identical pixels.
  const Eigen::Vector2d normalized = p_cam.head<2>() / p_cam.z();
  const double x = normalized.x(), y = normalized.y(), inv_z = 1.0 / p_cam.z();
  const Eigen::Vector2d distorted = distort(normalized);

  ProjectionJacobians out;
  out.pixel = {fx_px_ * distorted.x() + cx_px_, fy_px_ * distorted.y() + cy_px_};
  if (!out.pixel.allFinite()) return std::nullopt;

  Eigen::Matrix<double, 2, 3> d_normalized_d_point;
  d_normalized_d_point << inv_z, 0.0, -x * inv_z, 0.0, inv_z, -y * inv_z;
  const Eigen::Vector2d focal(fx_px_, fy_px_);
  out.d_pixel_d_point = focal.asDiagonal() * distortJacobian(normalized) * d_normalized_d_point;

  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  auto& J = out.d_pixel_d_intrinsics;
  // Columns: fx fy cx cy | k1 k2 p1 p2 k3.
  J << distorted.x(), 0.0, 1.0, 0.0, fx_px_ * x * r2, fx_px_ * x * r4, fx_px_ * 2.0 * x * y,
      fx_px_ * (r2 + 2.0 * x * x), fx_px_ * x * r6,  //
      0.0, distorted.y(), 0.0, 1.0, fy_px_ * y * r2, fy_px_ * y * r4, fy_px_ * (r2 + 2.0 * y * y),
      fy_px_ * 2.0 * x * y, fy_px_ * y * r6;
  return out;
}

Undistorted PinholeCamera::undistort(const Eigen::Vector2d& pixel,
                                     const UndistortOptions& options) const {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument("UndistortOptions: " + why);

  Undistorted out;
  if (!pixel.allFinite()) {
    out.normalized = out.pixel = Eigen::Vector2d::Constant(kNaN);
    out.summary = {UndistortTermination::kInvalidInput, 0, kNaN};
    return out;
  }
  const Eigen::Vector2d target((pixel.x() - cx_px_) / fx_px_, (pixel.y() - cy_px_) / fy_px_);
  // Residual of the forward model, in pixels (so the tolerance is in pixels).
  const auto residual = [&](const Eigen::Vector2d& x, Eigen::Vector2d& r) {
    r = distort(x) - target;
    return std::hypot(fx_px_ * r.x(), fy_px_ * r.y());
  };

  Eigen::Vector2d x = target;
  Eigen::Vector2d r;
  double cost = residual(x, r);
  int iterations = 0;
  UndistortTermination termination = UndistortTermination::kMaxIterations;
  while (true) {
    if (cost <= options.tolerance_px) {
      termination = UndistortTermination::kConverged;
      break;
    }
    if (iterations >= options.max_iterations) {
      termination = UndistortTermination::kMaxIterations;
      break;
    }
    ++iterations;
    // Newton step: J dx = -r, the 2x2 system solved by its adjugate.
    const Eigen::Matrix2d J = distortJacobian(x);
    const double det = J.determinant();
    const Eigen::Vector2d step =
        Eigen::Vector2d(J(1, 1) * r.x() - J(0, 1) * r.y(), -J(1, 0) * r.x() + J(0, 0) * r.y()) /
        -det;
    bool improved = false;
    if (step.allFinite()) {
      double scale = 1.0;
      for (int h = 0; h <= options.max_step_halvings; ++h, scale *= 0.5) {
        const Eigen::Vector2d candidate = x + scale * step;
        Eigen::Vector2d candidate_r;
        const double candidate_cost = residual(candidate, candidate_r);
        if (candidate_cost < cost) {
          x = candidate;
          r = candidate_r;
          cost = candidate_cost;
          improved = true;
          break;
        }
      }
    }
    if (!improved) {
      termination = UndistortTermination::kNoProgress;
      break;
    }
  }
  if (termination == UndistortTermination::kConverged && !isDistortionInvertibleAt(x)) {
    termination = UndistortTermination::kNotInvertible;
  }
  out.normalized = x;
  out.pixel = {fx_px_ * x.x() + cx_px_, fy_px_ * x.y() + cy_px_};
  out.summary = {termination, iterations, cost};
  return out;
}

Unprojection PinholeCamera::unproject(const Eigen::Vector2d& pixel,
                                      const UndistortOptions& options) const {
  const Undistorted u = undistort(pixel, options);
  Unprojection out;
  out.normalized = u.normalized;
  out.summary = u.summary;
  out.ray_cam = Eigen::Vector3d(u.normalized.x(), u.normalized.y(), 1.0).normalized();
  return out;
}

bool PinholeCamera::inImage(const Eigen::Vector2d& pixel) const {
  // Written so that NaN compares false.
  return pixel.x() >= -0.5 && pixel.x() < width_px_ - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() < height_px_ - 0.5;
}

Eigen::Isometry3d StereoRig::T_right_left() const { return inverse(T_left_right); }

}  // namespace linework::models
