#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <linework/calibration/hand_eye.hpp>
#include <linework/models/pose.hpp>

#include "cv_convert.hpp"
#include "visp_bridge.hpp"

namespace linework::calibration {

namespace {

using detail::distortionToCv;
using detail::toCv;
using detail::toEigen;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

std::string fmt(double v, const char* format = "%.3g") {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

bool isRigid(const Eigen::Isometry3d& T) {
  return T.matrix().allFinite() && models::isRotation(T.linear(), 1e-6);
}

/// Pose as the centre of its local parametrisation: T = (exp([w]x) R0, t0 + v).
struct Centre {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

template <typename T>
void perturbed(const Centre& c, const T* p, Eigen::Matrix<T, 3, 3>& R, Eigen::Matrix<T, 3, 1>& t) {
  Eigen::Matrix<T, 3, 3> dR;
  ceres::AngleAxisToRotationMatrix(p, dR.data());  // column-major, as Eigen's
  R = dR * c.R.cast<T>();
  t = c.t.cast<T>() + Eigen::Matrix<T, 3, 1>(p[3], p[4], p[5]);
}

Eigen::Isometry3d apply(const Centre& c, const double* p) {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  perturbed(c, p, R, t);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = models::nearestRotation(R);
  T.translation() = t;
  return T;
}

Centre centreOf(const Eigen::Isometry3d& T) { return {T.linear(), T.translation()}; }

/// r = [log(R_Y^T R_P) / s_r; (t_P - t_Y) / s_t] with P = A X B.
struct PoseResidual {
  PoseResidual(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, const Centre* X,
               const Centre* Y, double s_r, double s_t)
      : A(A), B(B), X(X), Y(Y), s_r(s_r), s_t(s_t) {}

  template <typename T>
  bool operator()(const T* x, const T* y, T* r) const {
    Eigen::Matrix<T, 3, 3> Rx, Ry;
    Eigen::Matrix<T, 3, 1> tx, ty;
    perturbed(*X, x, Rx, tx);
    perturbed(*Y, y, Ry, ty);
    const Eigen::Matrix<T, 3, 3> Ra = A.linear().cast<T>();
    const Eigen::Matrix<T, 3, 3> Rp = Ra * Rx * B.linear().cast<T>();
    const Eigen::Matrix<T, 3, 1> tp =
        Ra * (Rx * B.translation().cast<T>() + tx) + A.translation().cast<T>();
    const Eigen::Matrix<T, 3, 3> dR = Ry.transpose() * Rp;
    T w[3];
    ceres::RotationMatrixToAngleAxis(dR.data(), w);
    for (int k = 0; k < 3; ++k) {
      r[k] = w[k] / T(s_r);
      r[3 + k] = (tp[k] - ty[k]) / T(s_t);
    }
    return true;
  }

  Eigen::Isometry3d A, B;
  const Centre* X;
  const Centre* Y;
  double s_r, s_t;
};

/// e = m - project(camera, X^-1 M Y p), M = A'^-1 (see the file comment of hand_eye.hpp).
struct ReprojectionResidual {
  ReprojectionResidual(const Eigen::Isometry3d& M, const Eigen::Vector3d& p,
                       const Eigen::Vector2d& m, const models::PinholeCamera& cam, const Centre* X,
                       const Centre* Y)
      : M(M), p(p), m(m), cam(cam), X(X), Y(Y) {}

  template <typename T>
  bool operator()(const T* x, const T* y, T* r) const {
    Eigen::Matrix<T, 3, 3> Rx, Ry;
    Eigen::Matrix<T, 3, 1> tx, ty;
    perturbed(*X, x, Rx, tx);
    perturbed(*Y, y, Ry, ty);
    const Eigen::Matrix<T, 3, 1> p_y = Ry * p.cast<T>() + ty;
    const Eigen::Matrix<T, 3, 1> p_m = M.linear().cast<T>() * p_y + M.translation().cast<T>();
    const Eigen::Matrix<T, 3, 1> pc = Rx.transpose() * (p_m - tx);
    if (!(pc[2] > T(1e-9))) {
      r[0] = r[1] = T(0);
      return false;
    }
    const T xn = pc[0] / pc[2], yn = pc[1] / pc[2];
    const models::Distortion& d = cam.distortion();
    const T r2 = xn * xn + yn * yn;
    const T a = T(1) + r2 * (T(d.k1) + r2 * (T(d.k2) + r2 * T(d.k3)));
    const T xd = xn * a + T(2 * d.p1) * xn * yn + T(d.p2) * (r2 + T(2) * xn * xn);
    const T yd = yn * a + T(d.p1) * (r2 + T(2) * yn * yn) + T(2 * d.p2) * xn * yn;
    r[0] = T(m.x()) - (T(cam.fx()) * xd + T(cam.cx()));
    r[1] = T(m.y()) - (T(cam.fy()) * yd + T(cam.cy()));
    return true;
  }

  Eigen::Isometry3d M;
  Eigen::Vector3d p;
  Eigen::Vector2d m;
  models::PinholeCamera cam;
  const Centre* X;
  const Centre* Y;
};

/// "" when the motions A'_0^-1 A'_i make X observable; else the reason.
std::string degeneracy(const std::vector<Eigen::Isometry3d>& Ap, const HandEyeOptions& o) {
  if (Ap.size() < 3) {
    return "hand-eye needs at least 3 stations, got " + std::to_string(Ap.size());
  }
  std::vector<Eigen::Vector3d> axes;
  for (std::size_t i = 1; i < Ap.size(); ++i) {
    const Eigen::Vector3d w =
        models::toRotationVector((Ap[0].linear().transpose() * Ap[i].linear()));
    if (w.norm() >= o.min_rotation_deg * kDeg) axes.push_back(w.normalized());
  }
  if (axes.size() < 2) {
    return "fewer than two robot motions (relative to station 1) rotate by at least " +
           fmt(o.min_rotation_deg) + " deg (" + std::to_string(axes.size()) +
           "): the rotation of X is not observable; rotate the flange more between stations";
  }
  double largest = 0.0;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    for (std::size_t j = i + 1; j < axes.size(); ++j) {
      largest = std::max(largest, std::acos(std::min(1.0, std::abs(axes[i].dot(axes[j])))));
    }
  }
  if (largest < o.min_axis_angle_deg * kDeg) {
    return "all robot rotations between stations are about parallel axes (largest angle "
           "between rotation axes " +
           fmt(largest / kDeg) + " deg < " + fmt(o.min_axis_angle_deg) +
           " deg): the translation of X along that axis is not observable; rotate about at "
           "least two different axes";
  }
  return "";
}

/// Chordal mean: nearest rotation to the sum of rotations, mean of translations.
Eigen::Isometry3d meanPose(const std::vector<Eigen::Isometry3d>& poses) {
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (const auto& P : poses) {
    S += P.linear();
    t += P.translation();
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = models::nearestRotation(S);
  out.translation() = t / double(poses.size());
  return out;
}

}  // namespace

std::string_view toString(HandEyeMode mode) {
  return mode == HandEyeMode::kEyeInHand ? "eye-in-hand" : "eye-to-hand";
}

std::string_view toString(HandEyeInit init) {
  switch (init) {
    case HandEyeInit::kTsai:
      return "tsai";
    case HandEyeInit::kPark:
      return "park";
    case HandEyeInit::kHoraud:
      return "horaud";
    case HandEyeInit::kAndreff:
      return "andreff";
    case HandEyeInit::kDaniilidis:
      return "daniilidis";
    case HandEyeInit::kVisp:
      return "visp";
  }
  return "?";
}

std::string_view toString(HandEyeCost cost) {
  switch (cost) {
    case HandEyeCost::kPose:
      return "pose";
    case HandEyeCost::kReprojection:
      return "reprojection";
    case HandEyeCost::kNone:
      return "none";
  }
  return "?";
}

std::string_view toString(HandEyeTermination termination) {
  switch (termination) {
    case HandEyeTermination::kConverged:
      return "converged";
    case HandEyeTermination::kNoConvergence:
      return "iteration limit reached";
    case HandEyeTermination::kDegenerate:
      return "degenerate input";
    case HandEyeTermination::kInvalidInput:
      return "invalid input";
    case HandEyeTermination::kFailed:
      return "failed";
  }
  return "?";
}

bool HandEyeOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& m) {
    if (why) *why = "HandEyeOptions: " + m;
    return false;
  };
  if (!(std::isfinite(sigma_rotation_rad) && sigma_rotation_rad > 0)) {
    return fail("sigma_rotation_rad must be finite and > 0, got " + fmt(sigma_rotation_rad));
  }
  if (!(std::isfinite(sigma_translation_m) && sigma_translation_m > 0)) {
    return fail("sigma_translation_m must be finite and > 0, got " + fmt(sigma_translation_m));
  }
  if (!(std::isfinite(huber_scale) && huber_scale >= 0)) {
    return fail("huber_scale must be finite and >= 0, got " + fmt(huber_scale));
  }
  if (max_iterations < 1) {
    return fail("max_iterations must be >= 1, got " + std::to_string(max_iterations));
  }
  if (!(min_rotation_deg >= 0) || !(min_axis_angle_deg >= 0)) {
    return fail("min_rotation_deg and min_axis_angle_deg must be >= 0");
  }
  return true;
}

std::string HandEyeSummary::report() const {
  std::string s = "hand-eye (" + std::string(toString(mode)) + ", " + std::string(toString(init)) +
                  " init, " + std::string(toString(cost)) +
                  " cost): " + std::string(toString(termination));
  if (!ok()) return s + ": " + message;
  s += " in " + std::to_string(iterations) + " iterations; " + std::to_string(residuals.size()) +
       " stations; residuals " + fmt(rms_rotation_deg) + " deg, " + fmt(rms_translation_mm) +
       " mm rms";
  if (rms_reprojection_px) s += ", " + fmt(*rms_reprojection_px) + " px rms";
  if (std_dev_X) {
    s += "; X std dev " + fmt(std_dev_X->head<3>().norm() / kDeg) + " deg, " +
         fmt(std_dev_X->tail<3>().norm() * 1000.0) + " mm";
  }
  return s;
}

HandEyeSummary calibrateHandEye(const std::vector<HandEyeStation>& stations,
                                const HandEyeOptions& options,
                                const models::PinholeCamera* camera) {
  HandEyeSummary out;
  out.mode = options.mode;
  out.init = options.init;
  out.cost = options.cost;
  const auto invalid = [&](const std::string& m) {
    out.termination = HandEyeTermination::kInvalidInput;
    out.message = m;
    return out;
  };
  if (std::string why; !options.isValid(&why)) return invalid(why);
  const bool reprojection = options.cost == HandEyeCost::kReprojection;
  if (reprojection && !camera) return invalid("the reprojection cost needs a camera model");
  for (std::size_t i = 0; i < stations.size(); ++i) {
    const HandEyeStation& s = stations[i];
    const std::string at = "station " + std::to_string(i + 1) + ": ";
    if (!isRigid(s.T_base_flange)) return invalid(at + "T_base_flange is not a rigid transform");
    if (!isRigid(s.T_cam_target)) return invalid(at + "T_cam_target is not a rigid transform");
    if (s.points_target_m.size() != s.pixels.size()) {
      return invalid(at + std::to_string(s.points_target_m.size()) + " target points but " +
                     std::to_string(s.pixels.size()) + " pixels");
    }
    if (reprojection && s.pixels.empty()) {
      return invalid(at + "the reprojection cost needs the corner detections of every station");
    }
  }

  // A' of (1): A for eye-in-hand, A^-1 for eye-to-hand.
  std::vector<Eigen::Isometry3d> Ap, B;
  for (const HandEyeStation& s : stations) {
    Ap.push_back(options.mode == HandEyeMode::kEyeInHand ? s.T_base_flange
                                                         : models::inverse(s.T_base_flange));
    B.push_back(s.T_cam_target);
  }
  if (const std::string why = degeneracy(Ap, options); !why.empty()) {
    out.termination = HandEyeTermination::kDegenerate;
    out.message = why;
    return out;
  }

  // 1. Closed-form initial value.
  Eigen::Isometry3d X0 = Eigen::Isometry3d::Identity();
  if (options.init == HandEyeInit::kVisp) {
    std::vector<Eigen::Matrix4d> a, b;
    for (std::size_t i = 0; i < Ap.size(); ++i) {
      a.push_back(Ap[i].matrix());
      b.push_back(B[i].matrix());
    }
    Eigen::Matrix4d X;
    std::string why;
    if (!visp_bridge::handEye(b, a, X, why)) {
      out.termination = HandEyeTermination::kFailed;
      out.message = "ViSP hand-eye initialisation failed: " + why;
      return out;
    }
    X0.linear() = models::nearestRotation(X.topLeftCorner<3, 3>());
    X0.translation() = X.topRightCorner<3, 1>();
  } else {
    std::vector<cv::Mat> Ra, ta, Rb, tb;
    for (std::size_t i = 0; i < Ap.size(); ++i) {
      Ra.push_back(toCv(Ap[i].linear()));
      ta.push_back(toCv(Ap[i].translation()));
      Rb.push_back(toCv(B[i].linear()));
      tb.push_back(toCv(B[i].translation()));
    }
    static const cv::HandEyeCalibrationMethod kMethods[] = {
        cv::CALIB_HAND_EYE_TSAI, cv::CALIB_HAND_EYE_PARK, cv::CALIB_HAND_EYE_HORAUD,
        cv::CALIB_HAND_EYE_ANDREFF, cv::CALIB_HAND_EYE_DANIILIDIS};
    cv::Mat R, t;
    try {
      cv::calibrateHandEye(Ra, ta, Rb, tb, R, t, kMethods[int(options.init)]);
    } catch (const cv::Exception& e) {
      out.termination = HandEyeTermination::kFailed;
      out.message = "cv::calibrateHandEye failed: " + e.err;
      return out;
    }
    const Eigen::Matrix3d Re = toEigen(R);
    if (!Re.allFinite() || !toEigen(t).allFinite()) {
      out.termination = HandEyeTermination::kFailed;
      out.message = "cv::calibrateHandEye returned a non-finite transform";
      return out;
    }
    X0.linear() = models::nearestRotation(Re);
    X0.translation() = toEigen(t);
  }
  std::vector<Eigen::Isometry3d> Ys;
  for (std::size_t i = 0; i < Ap.size(); ++i) Ys.push_back(Ap[i] * X0 * B[i]);
  const Eigen::Isometry3d Y0 = meanPose(Ys);
  out.X_init = X0;
  out.X = X0;
  out.Y = Y0;

  // 2. Refinement.
  Centre cx = centreOf(X0), cy = centreOf(Y0);
  double px[6] = {0, 0, 0, 0, 0, 0}, py[6] = {0, 0, 0, 0, 0, 0};
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  int residual_count = 0;
  if (options.cost != HandEyeCost::kNone) {
    for (std::size_t i = 0; i < Ap.size(); ++i) {
      ceres::LossFunction* loss =
          options.huber_scale > 0 ? new ceres::HuberLoss(options.huber_scale) : nullptr;
      if (options.cost == HandEyeCost::kPose) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<PoseResidual, 6, 6, 6>(new PoseResidual(
                Ap[i], B[i], &cx, &cy, options.sigma_rotation_rad, options.sigma_translation_m)),
            loss, px, py);
        residual_count += 6;
      } else {
        delete loss;
        const Eigen::Isometry3d M = models::inverse(Ap[i]);
        for (std::size_t j = 0; j < stations[i].pixels.size(); ++j) {
          ceres::LossFunction* l =
              options.huber_scale > 0 ? new ceres::HuberLoss(options.huber_scale) : nullptr;
          problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 6, 6>(
                  new ReprojectionResidual(M, stations[i].points_target_m[j], stations[i].pixels[j],
                                           *camera, &cx, &cy)),
              l, px, py);
          residual_count += 2;
        }
      }
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = options.max_iterations;
    solver.function_tolerance = 1e-14;
    solver.gradient_tolerance = 1e-14;
    solver.parameter_tolerance = 1e-14;
    solver.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    out.iterations = int(summary.iterations.size()) - 1;
    out.initial_cost = summary.initial_cost;
    out.final_cost = summary.final_cost;
    out.message = summary.message;
    if (summary.termination_type == ceres::CONVERGENCE) {
      out.termination = HandEyeTermination::kConverged;
    } else if (summary.termination_type == ceres::NO_CONVERGENCE) {
      out.termination = HandEyeTermination::kNoConvergence;
    } else {
      out.termination = HandEyeTermination::kFailed;
      out.message = "Ceres: " + summary.message;
      return out;
    }
    out.X = apply(cx, px);
    out.Y = apply(cy, py);
    // Re-centre at the solution so that the covariance is of a perturbation (w, v) = 0.
    cx = centreOf(out.X);
    cy = centreOf(out.Y);
    std::fill(px, px + 6, 0.0);
    std::fill(py, py + 6, 0.0);
    if (options.compute_std_devs && residual_count > 12) {
      double cost = 0.0;
      problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
      const double s2 = 2.0 * cost / double(residual_count - 12);
      ceres::Covariance::Options cov_options;
      cov_options.algorithm_type = ceres::DENSE_SVD;
      cov_options.null_space_rank = -1;
      ceres::Covariance covariance(cov_options);
      const std::vector<std::pair<const double*, const double*>> blocks = {{px, px}, {py, py}};
      if (covariance.Compute(blocks, &problem)) {
        Eigen::Matrix<double, 6, 6, Eigen::RowMajor> C;
        covariance.GetCovarianceBlock(px, px, C.data());
        out.std_dev_X = (C.diagonal() * s2).cwiseSqrt();
        covariance.GetCovarianceBlock(py, py, C.data());
        out.std_dev_Y = (C.diagonal() * s2).cwiseSqrt();
      }
    }
  } else {
    out.termination = HandEyeTermination::kConverged;
    out.message = "closed-form initial value only (no refinement)";
  }

  // Residuals at the solution.
  double sr = 0, st = 0, sp = 0;
  int np = 0;
  for (std::size_t i = 0; i < Ap.size(); ++i) {
    const Eigen::Isometry3d P = Ap[i] * out.X * B[i];
    HandEyeStationResidual r;
    r.rotation_deg = models::rotationDistance(P.linear(), out.Y.linear()) / kDeg;
    r.translation_mm = (P.translation() - out.Y.translation()).norm() * 1000.0;
    if (camera && !stations[i].pixels.empty()) {
      const Eigen::Isometry3d T_cam_target =
          models::inverse(out.X) * models::inverse(Ap[i]) * out.Y;
      double s = 0;
      int n = 0;
      for (std::size_t j = 0; j < stations[i].pixels.size(); ++j) {
        const auto m = camera->project(T_cam_target * stations[i].points_target_m[j]);
        if (!m) continue;
        s += (*m - stations[i].pixels[j]).squaredNorm();
        ++n;
      }
      if (n > 0) {
        r.reprojection_rms_px = std::sqrt(s / n);
        sp += s;
        np += n;
      }
    }
    sr += r.rotation_deg * r.rotation_deg;
    st += r.translation_mm * r.translation_mm;
    out.residuals.push_back(r);
  }
  out.rms_rotation_deg = std::sqrt(sr / double(Ap.size()));
  out.rms_translation_mm = std::sqrt(st / double(Ap.size()));
  if (np > 0) out.rms_reprojection_px = std::sqrt(sp / np);
  return out;
}

TargetPoseEstimate estimateTargetPose(const models::PinholeCamera& camera,
                                      const std::vector<Eigen::Vector3d>& points_target_m,
                                      const std::vector<Eigen::Vector2d>& pixels) {
  TargetPoseEstimate out;
  if (points_target_m.size() != pixels.size()) {
    out.message = std::to_string(points_target_m.size()) + " target points but " +
                  std::to_string(pixels.size()) + " pixels";
    return out;
  }
  if (pixels.size() < 4) {
    out.message = "a target pose needs at least 4 points, got " + std::to_string(pixels.size());
    return out;
  }
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    object.emplace_back(points_target_m[i].x(), points_target_m[i].y(), points_target_m[i].z());
    image.emplace_back(pixels[i].x(), pixels[i].y());
  }
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(object, image, toCv(camera.cameraMatrix()),
                      distortionToCv(camera.distortion()), rvec, tvec, false,
                      cv::SOLVEPNP_ITERATIVE)) {
      out.message = "cv::solvePnP failed";
      return out;
    }
  } catch (const cv::Exception& e) {
    out.message = "cv::solvePnP failed: " + e.err;
    return out;
  }
  const Eigen::Vector3d w = toEigen(rvec), t = toEigen(tvec);
  if (!w.allFinite() || !t.allFinite()) {
    out.message = "cv::solvePnP returned a non-finite pose";
    return out;
  }
  out.T_cam_target = models::fromRotationVector(t, w);
  double s = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const auto m = camera.project(out.T_cam_target * points_target_m[i]);
    if (!m) {
      out.message =
          "the estimated pose puts target point " + std::to_string(i + 1) + " behind the camera";
      return out;
    }
    s += (*m - pixels[i]).squaredNorm();
  }
  out.rms_px = std::sqrt(s / double(pixels.size()));
  out.ok = true;
  return out;
}

}  // namespace linework::calibration
