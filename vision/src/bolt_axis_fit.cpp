// The bolt's 3-D axis by Gauss-Newton on its image lines and the kinematic prior
// (bolt_axis_fit.hpp has the residuals).
#include "bolt_axis_fit.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace linework::vision::detail {

namespace {

constexpr int kResiduals = 3 + 3 + 2 + 3;
using Residuals = Eigen::Matrix<double, kResiduals, 1>;
using Jacobian = Eigen::Matrix<double, kResiduals, 5>;

/// Two unit vectors normal to the unit u and to each other.
void normals(const Eigen::Vector3d& u, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d helper =
      std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  e1 = u.cross(helper).normalized();
  e2 = u.cross(e1);
}

/// The length l along the axis between the two projected points of a predicted line.
constexpr double kLineSpan_m = 0.02;

bool residuals(const AxisFitInput& in, const Eigen::Vector3d& T, const Eigen::Vector3d& u,
               const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, Residuals& r) {
  for (int c = 0; c < 2; ++c) {
    const AxisLine& l = in.line[c];
    const auto P0 = l.camera->project(l.T_cam_left * T);
    const auto P1 = l.camera->project(l.T_cam_left * (T - kLineSpan_m * u));
    if (!P0 || !P1) return false;
    const Eigen::Vector2d span = *P0 - *P1;
    if (span.norm() < 1e-9) return false;
    const Eigen::Vector2d dp = span.normalized();
    const Eigen::Vector2d np(-dp.y(), dp.x());
    const Eigen::Vector2d q = l.point_px - l.centroid_back_px * l.dir;
    r(3 * c) = np.dot(q - *P0) / l.sigma_across_px;
    r(3 * c + 1) = (l.dir.x() * dp.y() - l.dir.y() * dp.x()) / l.sigma_angle_rad;
    r(3 * c + 2) = l.dir.dot(*P0 - l.point_px) / l.sigma_along_px;
  }
  if (in.sigma_prior_rad > 0) {
    r(6) = p1.dot(u) / in.sigma_prior_rad;
    r(7) = p2.dot(u) / in.sigma_prior_rad;
  } else {
    r(6) = r(7) = 0;
  }
  if (in.sigma_prior_tip_m > 0)
    r.tail<3>() = (T - in.prior_tip_m) / in.sigma_prior_tip_m;
  else
    r.tail<3>().setZero();
  return true;
}

/// The state moved by the local update x = (dT, alpha, beta).
void moved(const Eigen::Vector3d& T, const Eigen::Vector3d& u, const Eigen::Matrix<double, 5, 1>& x,
           Eigen::Vector3d& T_out, Eigen::Vector3d& u_out) {
  Eigen::Vector3d f1, f2;
  normals(u, f1, f2);
  T_out = T + x.head<3>();
  u_out = (u + x(3) * f1 + x(4) * f2).normalized();
}

}  // namespace

bool fitAxis(const AxisFitInput& in, AxisFit& fit) {
  constexpr int kIterations = 8;
  constexpr double kStep = 1e-6;  // forward difference, m and rad alike
  Eigen::Vector3d p1, p2;
  normals(in.prior_axis, p1, p2);
  Eigen::Vector3d T = in.tip_m, u = in.axis.normalized();
  Residuals r;
  Jacobian J;
  for (int it = 0; it <= kIterations; ++it) {
    if (!residuals(in, T, u, p1, p2, r)) return false;
    for (int k = 0; k < 5; ++k) {
      Eigen::Matrix<double, 5, 1> x = Eigen::Matrix<double, 5, 1>::Zero();
      x(k) = kStep;
      Eigen::Vector3d Tk, uk;
      moved(T, u, x, Tk, uk);
      Residuals rk;
      if (!residuals(in, Tk, uk, p1, p2, rk)) return false;
      J.col(k) = (rk - r) / kStep;
    }
    const Eigen::Matrix<double, 5, 5> H = J.transpose() * J;
    Eigen::LDLT<Eigen::Matrix<double, 5, 5>> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return false;
    if (it == kIterations) {  // the covariance at the solution
      const Eigen::Matrix<double, 5, 5> C = ldlt.solve(Eigen::Matrix<double, 5, 5>::Identity());
      fit.tip_covariance_m2 = C.topLeftCorner<3, 3>();
      fit.axis_sigma_rad = std::sqrt(0.5 * C.bottomRightCorner<2, 2>().trace());
      break;
    }
    const Eigen::Matrix<double, 5, 1> x = ldlt.solve(-J.transpose() * r);
    Eigen::Vector3d Tn, un;
    moved(T, u, x, Tn, un);
    T = Tn, u = un;
  }
  fit.tip_m = T;
  fit.axis = u;
  fit.rms = std::sqrt(r.squaredNorm() / kResiduals);
  return true;
}

}  // namespace linework::vision::detail
