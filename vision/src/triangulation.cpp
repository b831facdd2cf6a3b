// Triangulation: see the header for the math, the degenerate cases and the outputs.
#include "linework/vision/triangulation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

namespace linework::vision {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string numberText(double value) { return std::to_string(value); }

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Everything that depends on the rig only, computed once per batch.
struct Context {
  const models::StereoRig& rig;
  Eigen::Matrix3d R;   // R_right_left: p_right = R p_left + t.
  Eigen::Vector3d t;   // t_right_left.
  Eigen::Matrix3d Rt;  // R^T = R_left_right.
  Eigen::Vector3d c;   // Right optical centre in the left frame.
  Eigen::Matrix3d E;   // [t]x R: x2^T E x1 = 0.
  double sin_min_parallax;

  Context(const models::StereoRig& r, const TriangulationOptions& options) : rig(r) {
    const Eigen::Isometry3d T_rl = rig.T_right_left();
    R = T_rl.linear();
    t = T_rl.translation();
    Rt = R.transpose();
    c = rig.T_left_right.translation();
    E = skew(t) * R;
    sin_min_parallax = std::sin(options.min_parallax_rad);
  }
};

// Sine of the angle between the rays x1 (left) and x2 (right), both homogeneous normalized.
double sinParallax(const Context& ctx, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2) {
  const Eigen::Vector3d d2 = ctx.Rt * x2;
  return x1.cross(d2).norm() / (x1.norm() * d2.norm());
}

double depthRight(const Context& ctx, const Eigen::Vector3d& p) {
  return ctx.R.row(2).dot(p) + ctx.t.z();
}

// Linear (DLT) triangulation from normalized points. Returns the Euclidean point
// (possibly with infinite coordinates when the homogeneous w is 0).
Eigen::Matrix4d dltNormalMatrix(const Context& ctx, const Eigen::Vector2d& n1,
                                const Eigen::Vector2d& n2) {
  Eigen::Matrix4d A;
  // P1 = [I | 0].
  A.row(0) << -1.0, 0.0, n1.x(), 0.0;
  A.row(1) << 0.0, -1.0, n1.y(), 0.0;
  // P2 = [R | t].
  Eigen::Matrix<double, 3, 4> P2;
  P2.leftCols<3>() = ctx.R;
  P2.col(3) = ctx.t;
  A.row(2) = n2.x() * P2.row(2) - P2.row(0);
  A.row(3) = n2.y() * P2.row(2) - P2.row(1);
  for (int i = 0; i < 4; ++i) A.row(i).normalize();
  return A.transpose() * A;
}

Eigen::Vector3d dehomogenize(const Eigen::Vector4d& X) { return X.head<3>() / X(3); }

// Homogeneous DLT solution (unit 4-vector).
Eigen::Vector4d dltHomogeneous(const Context& ctx, const Eigen::Vector2d& n1,
                               const Eigen::Vector2d& n2) {
  // The right singular vector of A's smallest singular value is the eigenvector of the
  // smallest eigenvalue of A^T A (eigenvalues in increasing order). Squaring the condition
  // number is harmless here: the rows are unit, so the error of the vector is about
  // eps * (sigma_1 / sigma_3)^2, ~1e-13 for parallax angles above ~1 degree.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(dltNormalMatrix(ctx, n1, n2));
  return eig.eigenvectors().col(0);
}

Eigen::Vector3d dlt(const Context& ctx, const Eigen::Vector2d& n1, const Eigen::Vector2d& n2) {
  return dehomogenize(dltHomogeneous(ctx, n1, n2));
}

// The DLT solution for slightly perturbed inputs, by inverse iteration from the unperturbed
// solution X0 (used for the numerical Jacobian: much cheaper than a new eigensolver). With
// the shift s = 1e-9 trace(M) (keeps M + s I positive definite when the smallest eigenvalue
// is ~0), each iteration shrinks the error by (l0 + s) / (l1 + s), l0 ~ (normalized noise)^2
// ~ 1e-7 and l1 ~ parallax^2 ~ 1e-2: two iterations leave ~1e-10 of the perturbation, so
// the central difference is exact to ~1e-10 relative.
Eigen::Vector3d dltNear(const Context& ctx, const Eigen::Vector2d& n1, const Eigen::Vector2d& n2,
                        const Eigen::Vector4d& X0) {
  Eigen::Matrix4d M = dltNormalMatrix(ctx, n1, n2);
  M.diagonal().array() += 1e-9 * M.trace();
  const Eigen::LLT<Eigen::Matrix4d> llt(M);
  Eigen::Vector4d X = X0;
  for (int i = 0; i < 2; ++i) X = llt.solve(X).normalized();
  return dehomogenize(X);
}

// Midpoint of the common perpendicular. Assumes non-parallel rays (checked before).
Eigen::Vector3d midpoint(const Context& ctx, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2) {
  const Eigen::Vector3d& d1 = x1;
  const Eigen::Vector3d d2 = ctx.Rt * x2;
  const Eigen::Vector3d w = -ctx.c;
  const double a = d1.dot(d1), b = d1.dot(d2), e = d2.dot(d2);
  const double f = d1.dot(w), g = d2.dot(w);
  const double D = a * e - b * b;
  const double s = (b * g - e * f) / D;
  const double r = (a * g - b * f) / D;
  return 0.5 * (s * d1 + ctx.c + r * d2);
}

// Lindstrom's niter2 correction then linear intersection of the corrected rays. Returns
// nullopt when the corrected rays are parallel.
std::optional<Eigen::Vector3d> niter2(const Context& ctx, const Eigen::Vector3d& x1,
                                      const Eigen::Vector3d& x2) {
  const Eigen::Matrix3d& E = ctx.E;
  const Eigen::Matrix2d Et = E.topLeftCorner<2, 2>();
  Eigen::Vector2d n1 = (E.transpose() * x2).head<2>();
  Eigen::Vector2d n2 = (E * x1).head<2>();
  const double a = n2.dot(Et * n1);
  const double b = 0.5 * (n1.squaredNorm() + n2.squaredNorm());
  const double c = x2.dot(E * x1);
  const double d = std::sqrt(std::max(b * b - a * c, 0.0));
  double l = c / (b + d);
  const Eigen::Vector2d dx1 = l * n1;
  const Eigen::Vector2d dx2 = l * n2;
  n1 -= Et.transpose() * dx2;
  n2 -= Et * dx1;
  l *= 2.0 * d / (n1.squaredNorm() + n2.squaredNorm());
  Eigen::Vector3d y1 = x1, y2 = x2;
  if (std::isfinite(l)) {  // l is 0/0 only when x1, x2 are already exactly consistent
    y1.head<2>() -= l * n1;
    y2.head<2>() -= l * n2;
  }
  const Eigen::Vector3d Ry1 = ctx.R * y1;
  const Eigen::Vector3d q = y2.cross(Ry1);
  const double q2 = q.squaredNorm();
  if (!(std::sqrt(q2) >= ctx.sin_min_parallax * y2.norm() * Ry1.norm()) || q2 == 0.0) {
    return std::nullopt;
  }
  const double z1 = -y2.cross(ctx.t).dot(q) / q2;
  return Eigen::Vector3d(z1 * y1);
}

// Raw-pixel residuals of p in both cameras (4-vector) and optionally the 4x3 Jacobian.
bool residuals(const Context& ctx, const Eigen::Vector3d& p, const Eigen::Vector2d& m1,
               const Eigen::Vector2d& m2, Eigen::Vector4d& r, Eigen::Matrix<double, 4, 3>* J) {
  const Eigen::Vector3d p_right = ctx.R * p + ctx.t;
  if (J) {
    const auto j1 = ctx.rig.left.projectWithJacobians(p);
    const auto j2 = ctx.rig.right.projectWithJacobians(p_right);
    if (!j1 || !j2) return false;
    r.head<2>() = j1->pixel - m1;
    r.tail<2>() = j2->pixel - m2;
    J->topRows<2>() = j1->d_pixel_d_point;
    J->bottomRows<2>() = j2->d_pixel_d_point * ctx.R;
  } else {
    const auto u1 = ctx.rig.left.project(p);
    const auto u2 = ctx.rig.right.project(p_right);
    if (!u1 || !u2) return false;
    r.head<2>() = *u1 - m1;
    r.tail<2>() = *u2 - m2;
  }
  return true;
}

// Gauss-Newton polish of p on the raw-pixel reprojection error (keeps only improving steps).
Eigen::Vector3d refine(const Context& ctx, Eigen::Vector3d p, const Eigen::Vector2d& m1,
                       const Eigen::Vector2d& m2, int max_iterations) {
  Eigen::Vector4d r;
  Eigen::Matrix<double, 4, 3> J;
  if (!residuals(ctx, p, m1, m2, r, &J)) return p;
  double cost = r.squaredNorm();
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::Matrix3d H = J.transpose() * J;
    const Eigen::Vector3d step = H.ldlt().solve(-J.transpose() * r);
    if (!step.allFinite()) break;
    const Eigen::Vector3d candidate = p + step;
    Eigen::Vector4d rc;
    Eigen::Matrix<double, 4, 3> Jc;
    if (!residuals(ctx, candidate, m1, m2, rc, &Jc)) break;
    const double cost_c = rc.squaredNorm();
    if (!(cost_c <= cost)) break;
    p = candidate;
    r = rc;
    J = Jc;
    cost = cost_c;
    if (step.norm() <= 1e-12 * p.norm()) break;
  }
  return p;
}

// The method's point from normalized coordinates (n1, n2); nullopt if parallel.
std::optional<Eigen::Vector3d> solve(const Context& ctx, TriangulationMethod method,
                                     const Eigen::Vector2d& n1, const Eigen::Vector2d& n2) {
  const Eigen::Vector3d x1(n1.x(), n1.y(), 1.0), x2(n2.x(), n2.y(), 1.0);
  switch (method) {
    case TriangulationMethod::kDlt:
      return dlt(ctx, n1, n2);
    case TriangulationMethod::kMidpoint:
      return midpoint(ctx, x1, x2);
    case TriangulationMethod::kOptimal:
      return niter2(ctx, x1, x2);
  }
  return std::nullopt;
}

// d(raw pixel)/d(normalized point) of one camera at an undistorted normalized point.
Eigen::Matrix2d pixelJacobian(const models::PinholeCamera& cam, const Eigen::Vector2d& n) {
  return Eigen::Vector2d(cam.fx(), cam.fy()).asDiagonal() * cam.distortJacobian(n);
}

TriangulatedPoint triangulateOne(const Context& ctx, const Eigen::Vector2d& m1,
                                 const Eigen::Vector2d& m2, const TriangulationOptions& options) {
  TriangulatedPoint out;
  if (!m1.allFinite() || !m2.allFinite()) {
    out.status = TriangulationStatus::kInvalidInput;
    return out;
  }
  const models::Undistorted u1 = ctx.rig.left.undistort(m1, options.undistort);
  const models::Undistorted u2 = ctx.rig.right.undistort(m2, options.undistort);
  if (!u1.summary.converged() || !u2.summary.converged()) {
    out.status = TriangulationStatus::kUndistortFailed;
    return out;
  }
  const Eigen::Vector2d& n1 = u1.normalized;
  const Eigen::Vector2d& n2 = u2.normalized;
  const Eigen::Vector3d x1(n1.x(), n1.y(), 1.0), x2(n2.x(), n2.y(), 1.0);
  if (!(sinParallax(ctx, x1, x2) >= ctx.sin_min_parallax) ||
      x1.cross(ctx.Rt * x2).squaredNorm() == 0.0) {
    out.status = TriangulationStatus::kParallelRays;
    return out;
  }
  std::optional<Eigen::Vector3d> p = solve(ctx, options.method, n1, n2);
  if (!p || !p->allFinite()) {
    out.status = TriangulationStatus::kParallelRays;
    return out;
  }
  out.p_left_m = *p;
  if (!(p->z() > 0.0) || !(depthRight(ctx, *p) > 0.0)) {
    out.status = TriangulationStatus::kBehindCamera;
    return out;
  }
  if (options.method == TriangulationMethod::kOptimal && options.max_refine_iterations > 0) {
    *p = refine(ctx, *p, m1, m2, options.max_refine_iterations);
    out.p_left_m = *p;
    if (!(p->z() > 0.0) || !(depthRight(ctx, *p) > 0.0)) {
      out.status = TriangulationStatus::kBehindCamera;
      return out;
    }
  }

  Eigen::Vector4d r;
  Eigen::Matrix<double, 4, 3> Jp;
  const bool want_jp =
      options.compute_covariance && options.method == TriangulationMethod::kOptimal;
  if (!residuals(ctx, *p, m1, m2, r, want_jp ? &Jp : nullptr)) {
    // Depths are positive, so this is only a non-finite projection (overflow).
    out.status = TriangulationStatus::kBehindCamera;
    return out;
  }
  out.reprojection_error_px = std::sqrt(0.5 * r.squaredNorm());
  out.status = TriangulationStatus::kOk;

  if (!options.compute_covariance) return out;
  const double var = options.pixel_sigma_px * options.pixel_sigma_px;
  if (options.method == TriangulationMethod::kOptimal) {
    out.covariance_m2 = var * (Jp.transpose() * Jp).inverse();
    return out;
  }
  // Central differences of the method in normalized coordinates, chained with the analytic
  // inverse of the pixel Jacobian of each camera.
  constexpr double h = 1e-6;
  const Eigen::Vector4d X0 = options.method == TriangulationMethod::kDlt
                                 ? Eigen::Vector4d(p->x(), p->y(), p->z(), 1.0).normalized()
                                 : Eigen::Vector4d::Zero();
  Eigen::Matrix<double, 3, 4> Jn;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector2d a1 = n1, a2 = n2, b1 = n1, b2 = n2;
    Eigen::Vector2d& ak = k < 2 ? a1 : a2;
    Eigen::Vector2d& bk = k < 2 ? b1 : b2;
    ak(k % 2) += h;
    bk(k % 2) -= h;
    std::optional<Eigen::Vector3d> pa, pb;
    if (options.method == TriangulationMethod::kDlt) {
      pa = dltNear(ctx, a1, a2, X0);
      pb = dltNear(ctx, b1, b2, X0);
    } else {
      pa = solve(ctx, options.method, a1, a2);
      pb = solve(ctx, options.method, b1, b2);
    }
    if (!pa || !pb) return out;  // covariance stays NaN
    Jn.col(k) = (*pa - *pb) / (2.0 * h);
  }
  Eigen::Matrix4d Ju = Eigen::Matrix4d::Zero();
  Ju.topLeftCorner<2, 2>() = pixelJacobian(ctx.rig.left, n1).inverse();
  Ju.bottomRightCorner<2, 2>() = pixelJacobian(ctx.rig.right, n2).inverse();
  const Eigen::Matrix<double, 3, 4> J = Jn * Ju;
  out.covariance_m2 = var * J * J.transpose();
  return out;
}

}  // namespace

std::string_view toString(TriangulationMethod method) {
  switch (method) {
    case TriangulationMethod::kDlt:
      return "dlt";
    case TriangulationMethod::kMidpoint:
      return "midpoint";
    case TriangulationMethod::kOptimal:
      return "optimal";
  }
  return "unknown";
}

std::string_view toString(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk:
      return "ok";
    case TriangulationStatus::kParallelRays:
      return "parallel rays";
    case TriangulationStatus::kBehindCamera:
      return "behind camera";
    case TriangulationStatus::kUndistortFailed:
      return "undistortion failed";
    case TriangulationStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

bool TriangulationOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (method != TriangulationMethod::kDlt && method != TriangulationMethod::kMidpoint &&
      method != TriangulationMethod::kOptimal) {
    return fail("method is not a TriangulationMethod");
  }
  if (!std::isfinite(pixel_sigma_px) || pixel_sigma_px < 0.0) {
    return fail("pixel_sigma_px must be finite and >= 0, got " + numberText(pixel_sigma_px));
  }
  if (!std::isfinite(min_parallax_rad) || min_parallax_rad < 0.0 ||
      !(min_parallax_rad < 0.5 * std::numbers::pi)) {
    return fail("min_parallax_rad must be in [0, pi/2), got " + numberText(min_parallax_rad));
  }
  if (max_refine_iterations < 0) {
    return fail("max_refine_iterations must be >= 0, got " + std::to_string(max_refine_iterations));
  }
  std::string undistort_why;
  if (!undistort.isValid(&undistort_why)) return fail("undistort: " + undistort_why);
  return true;
}

TriangulatedPoint triangulate(const models::StereoRig& rig, const Eigen::Vector2d& pixel_left_raw,
                              const Eigen::Vector2d& pixel_right_raw,
                              const TriangulationOptions& options) {
  if (!options.isValid()) return TriangulatedPoint{};
  const Context ctx(rig, options);
  return triangulateOne(ctx, pixel_left_raw, pixel_right_raw, options);
}

void triangulateBatch(const models::StereoRig& rig, std::span<const Eigen::Vector4d> pixel_pairs,
                      const TriangulationOptions& options, std::vector<TriangulatedPoint>& out) {
  out.resize(pixel_pairs.size());
  if (!options.isValid()) {
    for (auto& o : out) o = TriangulatedPoint{};
    return;
  }
  const Context ctx(rig, options);
  for (std::size_t i = 0; i < pixel_pairs.size(); ++i) {
    const Eigen::Vector4d& q = pixel_pairs[i];
    out[i] = triangulateOne(ctx, q.head<2>(), q.tail<2>(), options);
  }
}

void triangulateBatch(const models::StereoRig& rig,
                      std::span<const Eigen::Vector2d> pixels_left_raw,
                      std::span<const Eigen::Vector2d> pixels_right_raw,
                      const TriangulationOptions& options, std::vector<TriangulatedPoint>& out) {
  const std::size_t n = std::max(pixels_left_raw.size(), pixels_right_raw.size());
  out.resize(n);
  if (pixels_left_raw.size() != pixels_right_raw.size() || !options.isValid()) {
    for (auto& o : out) o = TriangulatedPoint{};
    return;
  }
  const Context ctx(rig, options);
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = triangulateOne(ctx, pixels_left_raw[i], pixels_right_raw[i], options);
  }
}

}  // namespace linework::vision
