// Mono and stereo calibration: OpenCV initialisation, joint Ceres refinement, outlier
// rejection, covariance, cross-validation, epipolar check and warnings. Model and report
// definitions: stereo_calibration.hpp.
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>

#include <linework/calibration/stereo_calibration.hpp>
#include <linework/models/pose.hpp>

#include "circle_centre_bias.hpp"
#include "grid_symmetry.hpp"

namespace linework::calibration {

namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;

struct Obs {
  int id = 0;
  Eigen::Vector3d P = Eigen::Vector3d::Zero();
  Eigen::Vector2d m = Eigen::Vector2d::Zero();  // the measurement the model fits
  bool inlier = true;
  Eigen::Vector2d detected = Eigen::Vector2d::Zero();  // as detected (m before corrections)
};

struct ViewData {
  int input = 0;
  std::string name;
  std::array<std::vector<Obs>, 2> obs;
  std::array<double, 6> pose{};  // rotation vector, translation of T_left_target
  bool active = true;
  double mono_rms[2] = {0, 0};  // OpenCV calibrateCamera per-view errors
};

struct Model {
  int ncam = 1;
  std::array<std::array<double, 9>, 2> intr{};
  std::array<double, 6> ext{};  // rotation vector, translation of T_right_left
  std::vector<ViewData> views;
  int width = 0, height = 0;
};

template <typename T>
void projectPoint(const T* k, const T* p, T* uv) {
  const T x = p[0] / p[2], y = p[1] / p[2];
  const T r2 = x * x + y * y;
  const T a = T(1) + r2 * (k[4] + r2 * (k[5] + r2 * k[8]));
  const T xd = x * a + T(2) * k[6] * x * y + k[7] * (r2 + T(2) * x * x);
  const T yd = y * a + k[6] * (r2 + T(2) * y * y) + T(2) * k[7] * x * y;
  uv[0] = k[0] * xd + k[2];
  uv[1] = k[1] * yd + k[3];
}

template <typename T>
void transform(const T* pose, const T* p, T* q) {
  ceres::AngleAxisRotatePoint(pose, p, q);
  q[0] += pose[3];
  q[1] += pose[4];
  q[2] += pose[5];
}

struct LeftCost {
  Eigen::Vector3d P;
  Eigen::Vector2d m;
  template <typename T>
  bool operator()(const T* k, const T* pose, T* r) const {
    const T p[3] = {T(P.x()), T(P.y()), T(P.z())};
    T q[3], uv[2];
    transform(pose, p, q);
    projectPoint(k, q, uv);
    r[0] = T(m.x()) - uv[0];
    r[1] = T(m.y()) - uv[1];
    return true;
  }
};

struct RightCost {
  Eigen::Vector3d P;
  Eigen::Vector2d m;
  template <typename T>
  bool operator()(const T* k, const T* pose, const T* ext, T* r) const {
    const T p[3] = {T(P.x()), T(P.y()), T(P.z())};
    T q[3], s[3], uv[2];
    transform(pose, p, q);
    transform(ext, q, s);
    projectPoint(k, s, uv);
    r[0] = T(m.x()) - uv[0];
    r[1] = T(m.y()) - uv[1];
    return true;
  }
};

Eigen::Vector2d residualOf(const Model& M, const ViewData& v, int cam, const Obs& o) {
  double r[2];
  if (cam == 0) {
    LeftCost{o.P, o.m}(M.intr[0].data(), v.pose.data(), r);
  } else {
    RightCost{o.P, o.m}(M.intr[1].data(), v.pose.data(), M.ext.data(), r);
  }
  return {r[0], r[1]};
}

Eigen::Isometry3d toIso(const std::array<double, 6>& p) {
  Eigen::Vector3d aa(p[0], p[1], p[2]);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double a = aa.norm();
  if (a > 0) T.linear() = Eigen::AngleAxisd(a, aa / a).toRotationMatrix();
  T.translation() = Eigen::Vector3d(p[3], p[4], p[5]);
  return T;
}

models::PinholeCamera cameraOf(const Model& M, int c) {
  Eigen::Map<const Vec9> k(M.intr[c].data());
  return models::PinholeCamera::fromIntrinsics(M.width, M.height, k);
}

struct SolveOut {
  int iterations = 0;
  bool converged = false;
  bool usable = false;
  double cost = 0.0;
  std::string message;
};

/// A problem with the loss and manifold it uses (declared first: destroyed last).
struct BuiltProblem {
  std::unique_ptr<ceres::LossFunction> loss;
  std::unique_ptr<ceres::Manifold> subset;
  std::unique_ptr<ceres::Problem> problem;
};

/// Solves for the active views (view_mask, if given) and the cameras; cameras constant
/// when cameras_constant. huber_px <= 0: plain least squares.
SolveOut solve(Model& M, const CalibrationOptions& opt, double huber_px,
               const std::vector<char>* view_mask, bool cameras_constant,
               const std::array<bool, 2>& use_cam = {true, true}, BuiltProblem* keep = nullptr) {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  BuiltProblem built;
  built.problem = std::make_unique<ceres::Problem>(po);
  ceres::Problem* problem = built.problem.get();
  if (huber_px > 0) built.loss = std::make_unique<ceres::HuberLoss>(huber_px);
  ceres::LossFunction* loss = built.loss.get();
  std::vector<int> fixed;
  if (opt.fix_tangential) {
    fixed.push_back(6);
    fixed.push_back(7);
  }
  if (opt.fix_k3) fixed.push_back(8);
  if (!fixed.empty()) built.subset = std::make_unique<ceres::SubsetManifold>(9, fixed);
  ceres::Manifold* subset = built.subset.get();
  bool any_right = false;
  for (size_t vi = 0; vi < M.views.size(); ++vi) {
    ViewData& v = M.views[vi];
    if (!v.active || (view_mask && !(*view_mask)[vi])) continue;
    for (int c = 0; c < M.ncam; ++c) {
      if (!use_cam[c]) continue;
      for (const Obs& o : v.obs[c]) {
        if (!o.inlier) continue;
        if (c == 0) {
          problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<LeftCost, 2, 9, 6>(new LeftCost{o.P, o.m}), loss,
              M.intr[0].data(), v.pose.data());
        } else {
          problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<RightCost, 2, 9, 6, 6>(new RightCost{o.P, o.m}), loss,
              M.intr[1].data(), v.pose.data(), M.ext.data());
          any_right = true;
        }
      }
    }
  }
  SolveOut out;
  if (problem->NumResidualBlocks() == 0) {
    out.message = "no corners to solve for";
    return out;
  }
  for (int c = 0; c < M.ncam; ++c) {
    if (!problem->HasParameterBlock(M.intr[c].data())) continue;
    if (cameras_constant) {
      problem->SetParameterBlockConstant(M.intr[c].data());
    } else if (subset) {
      problem->SetManifold(M.intr[c].data(), subset);
    }
  }
  if (any_right && cameras_constant) problem->SetParameterBlockConstant(M.ext.data());
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem, &summary);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.usable = summary.IsSolutionUsable();
  out.cost = summary.final_cost;
  out.message = summary.BriefReport();
  if (keep) *keep = std::move(built);
  return out;
}

double robustSigma(const Model& M) {
  std::vector<double> a;
  for (const ViewData& v : M.views) {
    if (!v.active) continue;
    for (int c = 0; c < M.ncam; ++c) {
      for (const Obs& o : v.obs[c]) {
        if (!o.inlier) continue;
        const Eigen::Vector2d r = residualOf(M, v, c, o);
        a.push_back(std::abs(r.x()));
        a.push_back(std::abs(r.y()));
      }
    }
  }
  if (a.empty()) return 0.0;
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  return 1.4826 * a[a.size() / 2];
}

struct Rms {
  double sum = 0.0;
  int n = 0;
  void add(const Eigen::Vector2d& r) {
    sum += r.squaredNorm();
    ++n;
  }
  double value() const { return n ? std::sqrt(sum / n) : 0.0; }
};

std::string regionName(int k) {
  static const char* names[9] = {"top-left", "top",         "top-right", "left",        "centre",
                                 "right",    "bottom-left", "bottom",    "bottom-right"};
  return names[k];
}

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}

/// Views -> model with observations; checks sizes. With `single`, stereo views where only
/// one camera found the target are kept (that camera's observations only).
Model buildModel(const std::vector<CalibrationView>& views, const TargetSpec& target, int ncam,
                 bool single = false) {
  const std::vector<Eigen::Vector3d> points = targetPoints(target);
  Model M;
  M.ncam = ncam;
  for (size_t i = 0; i < views.size(); ++i) {
    const CalibrationView& in = views[i];
    const TargetDetection* det[2] = {&in.left, &in.right};
    bool has[2] = {false, false};
    int count = 0;
    for (int c = 0; c < ncam; ++c) {
      has[c] = det[c]->found && det[c]->ids.size() >= 4;
      count += has[c] ? 1 : 0;
    }
    if (count == 0 || (count < ncam && !single)) continue;
    ViewData v;
    v.input = static_cast<int>(i);
    v.name = in.name.empty() ? "view " + std::to_string(i) : in.name;
    for (int c = 0; c < ncam; ++c) {
      if (!has[c]) continue;
      const TargetDetection& d = *det[c];
      if (d.ids.size() != d.pixels.size())
        throw std::invalid_argument("calibration: " + v.name + ": detection has " +
                                    std::to_string(d.ids.size()) + " ids but " +
                                    std::to_string(d.pixels.size()) + " pixels");
      if (M.width == 0) {
        M.width = d.image_width;
        M.height = d.image_height;
      } else if (d.image_width != M.width || d.image_height != M.height) {
        throw std::invalid_argument(
            "calibration: " + v.name + " (" + (c == 0 ? "left" : "right") + ") is " +
            std::to_string(d.image_width) + "x" + std::to_string(d.image_height) +
            " px but the other images are " + std::to_string(M.width) + "x" +
            std::to_string(M.height) + " px: every image must have the same size");
      }
      for (size_t k = 0; k < d.ids.size(); ++k) {
        if (d.ids[k] < 0 || d.ids[k] >= static_cast<int>(points.size()))
          throw std::invalid_argument("calibration: " + v.name + ": point id " +
                                      std::to_string(d.ids[k]) + " is not a point of the " +
                                      target.describe());
        v.obs[c].push_back({d.ids[k], points[d.ids[k]], d.pixels[k], true, d.pixels[k]});
      }
    }
    M.views.push_back(std::move(v));
  }
  return M;
}

bool isPair(const ViewData& v) { return !v.obs[0].empty() && !v.obs[1].empty(); }

/// cv::calibrateCamera for camera c; fills intrinsics (and poses for c = 0). Returns RMS.
double initCamera(Model& M, int c, const CalibrationOptions& opt,
                  std::vector<cv::Mat>* rvecs_out = nullptr,
                  std::vector<cv::Mat>* tvecs_out = nullptr) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  std::vector<size_t> used;
  for (size_t vi = 0; vi < M.views.size(); ++vi) {
    const ViewData& v = M.views[vi];
    if (v.obs[c].empty()) continue;
    used.push_back(vi);
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> p;
    for (const Obs& ob : v.obs[c]) {
      o.emplace_back(static_cast<float>(ob.P.x()), static_cast<float>(ob.P.y()), 0.f);
      p.emplace_back(static_cast<float>(ob.m.x()), static_cast<float>(ob.m.y()));
    }
    obj.push_back(o);
    img.push_back(p);
  }
  cv::Mat K, D, per_view, sd_i, sd_e;
  std::vector<cv::Mat> rvecs, tvecs;
  int flags = 0;
  if (opt.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (opt.fix_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  const double rms = cv::calibrateCamera(
      obj, img, cv::Size(M.width, M.height), K, D, rvecs, tvecs, sd_i, sd_e, per_view, flags,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  K.convertTo(K, CV_64F);
  D.convertTo(D, CV_64F);
  auto& k = M.intr[c];
  k = {K.at<double>(0, 0),
       K.at<double>(1, 1),
       K.at<double>(0, 2),
       K.at<double>(1, 2),
       0,
       0,
       0,
       0,
       0};
  for (int i = 0; i < std::min<int>(5, static_cast<int>(D.total())); ++i) {
    static const int map[5] = {4, 5, 6, 7, 8};
    k[map[i]] = D.at<double>(i);
  }
  if (rvecs_out) rvecs_out->assign(M.views.size(), cv::Mat());
  if (tvecs_out) tvecs_out->assign(M.views.size(), cv::Mat());
  for (size_t i = 0; i < used.size(); ++i) {
    M.views[used[i]].mono_rms[c] = per_view.at<double>(static_cast<int>(i));
    if (rvecs_out) (*rvecs_out)[used[i]] = rvecs[i];
    if (tvecs_out) (*tvecs_out)[used[i]] = tvecs[i];
  }
  return rms;
}

cv::Mat cvK(const std::array<double, 9>& k) {
  return (cv::Mat_<double>(3, 3) << k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
}
cv::Mat cvD(const std::array<double, 9>& k) {
  return (cv::Mat_<double>(1, 5) << k[4], k[5], k[6], k[7], k[8]);
}

/// Corners both cameras see, per view.
void commonPoints(const ViewData& v, std::vector<cv::Point3f>& obj, std::vector<cv::Point2f>& l,
                  std::vector<cv::Point2f>& r) {
  std::map<int, const Obs*> right;
  for (const Obs& o : v.obs[1]) right[o.id] = &o;
  for (const Obs& o : v.obs[0]) {
    const auto it = right.find(o.id);
    if (it == right.end()) continue;
    obj.emplace_back(static_cast<float>(o.P.x()), static_cast<float>(o.P.y()), 0.f);
    l.emplace_back(static_cast<float>(o.m.x()), static_cast<float>(o.m.y()));
    r.emplace_back(static_cast<float>(it->second->m.x()), static_cast<float>(it->second->m.y()));
  }
}

/// Relabels the right image of the stereo views whose corners came in a rotated order of
/// a symmetric grid (grid_symmetry.hpp), from each camera's mono board poses. Only for
/// targets whose ids come from the detection order. Returns "name: why" per view.
std::vector<std::string> relabelRotatedRightOrders(Model& M, const TargetSpec& target,
                                                   const std::vector<cv::Mat>& rvecs_l,
                                                   const std::vector<cv::Mat>& tvecs_l,
                                                   const std::vector<cv::Mat>& rvecs_r,
                                                   const std::vector<cv::Mat>& tvecs_r) {
  std::vector<std::string> notes;
  if (target.kind != TargetKind::kChessboard && target.kind != TargetKind::kCircleGrid)
    return notes;
  const std::vector<Eigen::Vector3d> points = targetPoints(target);
  const auto symmetries = detail::gridSymmetries(points, 1e-6 * target.size_m);
  auto pose = [](const cv::Mat& rv, const cv::Mat& tv) -> std::optional<Eigen::Isometry3d> {
    if (rv.empty() || tv.empty()) return std::nullopt;
    cv::Mat r, t;
    rv.convertTo(r, CV_64F);
    tv.convertTo(t, CV_64F);
    return toIso({r.at<double>(0), r.at<double>(1), r.at<double>(2), t.at<double>(0),
                  t.at<double>(1), t.at<double>(2)});
  };
  std::vector<std::optional<Eigen::Isometry3d>> A(M.views.size()), B(M.views.size());
  for (size_t v = 0; v < M.views.size(); ++v) {
    if (!isPair(M.views[v])) continue;
    A[v] = pose(rvecs_l[v], tvecs_l[v]);
    B[v] = pose(rvecs_r[v], tvecs_r[v]);
  }
  const std::vector<int> relabel = detail::rightRelabelling(A, B, symmetries);
  for (size_t v = 0; v < M.views.size(); ++v) {
    if (relabel[v] < 0) continue;
    const detail::GridSymmetry& g = symmetries[static_cast<size_t>(relabel[v])];
    for (Obs& o : M.views[v].obs[1]) {
      o.id = g.id_of[static_cast<size_t>(o.id)];
      o.P = points[static_cast<size_t>(o.id)];
    }
    notes.push_back(M.views[v].name + ": the right image's corners came in the order rotated by " +
                    std::to_string(std::lround(g.angle_rad * 180.0 / M_PI)) +
                    " deg; relabelled to match the left");
  }
  return notes;
}

/// Circle grids: every measurement becomes the detected blob centroid minus the
/// centroid's perspective offset from the circle centre's image at the current estimate
/// (circle_centre_bias.hpp). Returns the largest |offset|, px.
double correctCircleCentres(Model& M, const TargetSpec& target) {
  double largest = 0;
  const double radius = target.spacing / 2;
  for (int c = 0; c < M.ncam; ++c) {
    const models::PinholeCamera camera = cameraOf(M, c);
    const Eigen::Isometry3d T_cam_left = c == 0 ? Eigen::Isometry3d::Identity() : toIso(M.ext);
    for (ViewData& v : M.views) {
      const Eigen::Isometry3d T_cam_target = T_cam_left * toIso(v.pose);
      for (Obs& o : v.obs[c]) {
        const auto offset = detail::circleCentroidOffset(camera, T_cam_target, o.P, radius);
        if (!offset) continue;
        o.m = o.detected - *offset;
        largest = std::max(largest, offset->norm());
      }
    }
  }
  return largest;
}

/// The common corners of every view that has at least 6 (cv::stereoCalibrate's input).
void stereoCorrespondences(const Model& M, std::vector<std::vector<cv::Point3f>>& obj,
                           std::vector<std::vector<cv::Point2f>>& l,
                           std::vector<std::vector<cv::Point2f>>& r) {
  for (const ViewData& v : M.views) {
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> a, b;
    commonPoints(v, o, a, b);
    if (o.size() < 6) continue;
    obj.push_back(o);
    l.push_back(a);
    r.push_back(b);
  }
}

double modelCost(const Model& M, int* n = nullptr) {
  double s = 0;
  int count = 0;
  for (const ViewData& v : M.views) {
    if (!v.active) continue;
    for (int c = 0; c < M.ncam; ++c) {
      for (const Obs& o : v.obs[c]) {
        if (!o.inlier) continue;
        s += residualOf(M, v, c, o).squaredNorm();
        ++count;
      }
    }
  }
  if (n) *n = count;
  return 0.5 * s;
}

CalibrationResult calibrate(const std::vector<CalibrationView>& views, const TargetSpec& target,
                            const CalibrationOptions& opt, int ncam) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!opt.isValid(&why)) throw std::invalid_argument("calibration options: " + why);
  const std::string target_why = target.validate();
  if (!target_why.empty()) throw std::invalid_argument("calibration target: " + target_why);
  Model M = buildModel(views, target, ncam, opt.single_camera_views);
  int pairs = 0;
  for (const ViewData& v : M.views) pairs += (ncam == 1 || isPair(v)) ? 1 : 0;
  if (pairs < opt.min_views) {
    throw std::invalid_argument("calibration: " + std::to_string(pairs) + " view(s) with the " +
                                target.describe() +
                                (ncam == 2 ? " found in both images" : " found") + ", at least " +
                                std::to_string(opt.min_views) + " needed");
  }
  CalibrationResult res;
  res.image_width = M.width;
  res.image_height = M.height;
  res.camera_results.resize(ncam);

  // 1-2. OpenCV initialisation.
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    auto poseOf = [](const cv::Mat& rv, const cv::Mat& tv) {
      cv::Mat r, t;
      rv.convertTo(r, CV_64F);
      tv.convertTo(t, CV_64F);
      return std::array<double, 6>{r.at<double>(0), r.at<double>(1), r.at<double>(2),
                                   t.at<double>(0), t.at<double>(1), t.at<double>(2)};
    };
    res.camera_results[0].mono_rms_px = initCamera(M, 0, opt, &rvecs, &tvecs);
    for (size_t i = 0; i < M.views.size(); ++i) {
      if (!M.views[i].obs[0].empty()) M.views[i].pose = poseOf(rvecs[i], tvecs[i]);
    }
    if (ncam == 2) {
      std::vector<cv::Mat> rvecs_r, tvecs_r;
      res.camera_results[1].mono_rms_px = initCamera(M, 1, opt, &rvecs_r, &tvecs_r);
      res.views_relabelled = relabelRotatedRightOrders(M, target, rvecs, tvecs, rvecs_r, tvecs_r);
      std::vector<std::vector<cv::Point3f>> obj;
      std::vector<std::vector<cv::Point2f>> l, r;
      stereoCorrespondences(M, obj, l, r);
      if (obj.empty())
        throw std::invalid_argument(
            "calibration: no view where both cameras see at least 6 common corners");
      cv::Mat K1 = cvK(M.intr[0]), D1 = cvD(M.intr[0]), K2 = cvK(M.intr[1]), D2 = cvD(M.intr[1]);
      cv::Mat R, T, E, F;
      cv::stereoCalibrate(
          obj, l, r, K1, D1, K2, D2, cv::Size(M.width, M.height), R, T, E, F,
          cv::CALIB_FIX_INTRINSIC,
          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
      cv::Mat rv;
      cv::Rodrigues(R, rv);
      M.ext = {rv.at<double>(0), rv.at<double>(1), rv.at<double>(2),
               T.at<double>(0),  T.at<double>(1),  T.at<double>(2)};
      // Right-only views: T_left_target = T_left_right T_right_target.
      const Eigen::Isometry3d T_left_right = models::inverse(toIso(M.ext));
      for (size_t i = 0; i < M.views.size(); ++i) {
        if (!M.views[i].obs[0].empty()) continue;
        const Eigen::Isometry3d T = T_left_right * toIso(poseOf(rvecs_r[i], tvecs_r[i]));
        const Eigen::AngleAxisd aa(T.linear());
        const Eigen::Vector3d r = aa.axis() * aa.angle();
        M.views[i].pose = {
            r.x(), r.y(), r.z(), T.translation().x(), T.translation().y(), T.translation().z()};
      }
    }
  } catch (const cv::Exception& e) {
    throw std::invalid_argument(std::string("calibration: OpenCV initialisation failed (") +
                                e.what() + "); check the detections and the target size");
  }
  int n0 = 0;
  res.summary.initial_cost = modelCost(M, &n0);
  res.opencv_rms_px = std::sqrt(2 * res.summary.initial_cost / std::max(1, n0));

  // 3. Ceres: robust pass, rejection, re-solve.
  int iterations = 0;
  SolveOut s = solve(M, opt, opt.huber_px, nullptr, false);
  iterations += s.iterations;
  // 3b. Circle grids: the blob centroids' perspective bias, corrected at the estimate
  // and re-solved (two passes: the offsets change by far less than the noise after one).
  for (int pass = 0; target.kind == TargetKind::kCircleGrid && pass < 2; ++pass) {
    res.circle_centre_offset_max_px = correctCircleCentres(M, target);
    s = solve(M, opt, opt.huber_px, nullptr, false);
    iterations += s.iterations;
  }
  for (int pass = 0; pass < opt.max_rejection_passes; ++pass) {
    const double sigma = robustSigma(M);
    const double threshold = std::max(opt.outlier_sigmas * sigma, opt.outlier_min_px);
    int newly = 0;
    for (size_t vi = 0; vi < M.views.size(); ++vi) {
      ViewData& v = M.views[vi];
      if (!v.active) continue;
      int total = 0, out = 0;
      std::vector<RejectedCorner> here;
      for (int c = 0; c < ncam; ++c) {
        for (Obs& o : v.obs[c]) {
          ++total;
          if (!o.inlier) {
            ++out;
            continue;
          }
          const double e = residualOf(M, v, c, o).norm();
          if (e > threshold) {
            o.inlier = false;
            ++out;
            ++newly;
            here.push_back({v.input, c, o.id, o.m, e});
          }
        }
      }
      res.rejected.insert(res.rejected.end(), here.begin(), here.end());
      if (2 * out > total) {
        v.active = false;
        res.views_rejected.push_back(v.input);
        res.views_rejected_why.push_back(v.name + ": " + std::to_string(out) + " of " +
                                         std::to_string(total) + " corners beyond " +
                                         fmt(threshold) + " px");
      }
    }
    if (newly == 0) break;
    s = solve(M, opt, 3.0 * std::max(sigma, 1e-3), nullptr, false);
    iterations += s.iterations;
  }
  int active = 0;
  for (const ViewData& v : M.views) active += v.active ? 1 : 0;
  if (active < opt.min_views) {
    throw std::invalid_argument("calibration: only " + std::to_string(active) +
                                " views left after outlier rejection, at least " +
                                std::to_string(opt.min_views) + " needed");
  }
  BuiltProblem final_problem;
  s = solve(M, opt, 0.0, nullptr, false, {true, true}, &final_problem);
  iterations += s.iterations;
  res.summary.iterations = iterations;
  res.summary.termination = !s.usable     ? CalibrationTermination::kFailed
                            : s.converged ? CalibrationTermination::kConverged
                                          : CalibrationTermination::kMaxIterations;
  int n = 0;
  res.summary.final_cost = modelCost(M, &n);
  res.summary.message = s.message;

  // Results.
  for (int c = 0; c < ncam; ++c) res.cameras.push_back(cameraOf(M, c));
  if (ncam == 2) {
    const Eigen::Isometry3d T_right_left = toIso(M.ext);
    res.T_left_right = models::inverse(T_right_left);
    res.baseline_m = T_right_left.translation().norm();
  }
  const int free_intr = 9 - (opt.fix_k3 ? 1 : 0) - (opt.fix_tangential ? 2 : 0);
  const int p = ncam * free_intr + (ncam == 2 ? 6 : 0) + 6 * active;
  const int dof = 2 * n - p;
  res.sigma_px = dof > 0 ? std::sqrt(2 * res.summary.final_cost / dof) : 0.0;

  Rms all, cam_rms[2];
  for (const ViewData& v : M.views) {
    if (!v.active) continue;
    ViewResult vr;
    vr.view = v.input;
    vr.name = v.name;
    vr.T_left_target = toIso(v.pose);
    Rms view_all, view_cam[2];
    for (int c = 0; c < ncam; ++c) {
      for (const Obs& o : v.obs[c]) {
        if (!o.inlier) continue;
        const Eigen::Vector2d r = residualOf(M, v, c, o);
        all.add(r);
        cam_rms[c].add(r);
        view_all.add(r);
        view_cam[c].add(r);
        res.residuals.push_back({v.input, c, o.id, o.m, r});
        const int col = std::clamp(static_cast<int>((o.m.x() + 0.5) * 3 / M.width), 0, 2);
        const int row = std::clamp(static_cast<int>((o.m.y() + 0.5) * 3 / M.height), 0, 2);
        ++res.camera_results[c].region_counts[row * 3 + col];
      }
    }
    vr.rms_px = view_all.value();
    vr.left_rms_px = view_cam[0].value();
    vr.right_rms_px = view_cam[1].value();
    vr.corners = view_all.n;
    res.per_view.push_back(vr);
  }
  res.rms_px = all.value();
  for (int c = 0; c < ncam; ++c) {
    res.camera_results[c].rms_px = cam_rms[c].value();
    res.camera_results[c].corners = cam_rms[c].n;
  }

  // Covariance.
  if (opt.compute_covariance && final_problem.problem) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    co.num_threads = 1;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (int c = 0; c < ncam; ++c) blocks.emplace_back(M.intr[c].data(), M.intr[c].data());
    if (ncam == 2) blocks.emplace_back(M.ext.data(), M.ext.data());
    if (cov.Compute(blocks, final_problem.problem.get())) {
      const double s2 = res.sigma_px * res.sigma_px;
      for (int c = 0; c < ncam; ++c) {
        Eigen::Matrix<double, 9, 9, Eigen::RowMajor> C;
        cov.GetCovarianceBlock(M.intr[c].data(), M.intr[c].data(), C.data());
        res.camera_results[c].std_dev = (C.diagonal() * s2).cwiseMax(0.0).cwiseSqrt();
      }
      if (ncam == 2) {
        Eigen::Matrix<double, 6, 6, Eigen::RowMajor> C;
        cov.GetCovarianceBlock(M.ext.data(), M.ext.data(), C.data());
        res.extrinsics_std_dev = (C.diagonal() * s2).cwiseMax(0.0).cwiseSqrt();
        const Eigen::Vector3d t(M.ext[3], M.ext[4], M.ext[5]);
        const Eigen::Matrix3d Ct = C.block<3, 3>(3, 3) * s2;
        res.baseline_std_m = std::sqrt(std::max(0.0, t.dot(Ct * t))) / t.norm();
      }
    } else {
      res.warnings.push_back(
          "the covariance could not be computed (rank-deficient Jacobian): the views do not "
          "constrain every parameter; standard deviations are 0");
    }
  }
  final_problem = BuiltProblem{};

  // Cross-validation over views.
  const int K = std::min(opt.cross_validation_folds, active);
  if (K >= 2 && active >= 4) {
    Rms cv_all, cv_transfer;
    std::vector<int> active_idx;
    for (size_t i = 0; i < M.views.size(); ++i)
      if (M.views[i].active) active_idx.push_back(static_cast<int>(i));
    for (int f = 0; f < K; ++f) {
      Model T = M;
      std::vector<char> train(M.views.size(), 0);
      std::vector<int> held;
      for (size_t j = 0; j < active_idx.size(); ++j) {
        if (static_cast<int>(j) % K == f) {
          held.push_back(active_idx[j]);
        } else {
          train[active_idx[j]] = 1;
        }
      }
      solve(T, opt, 0.0, &train, false);
      for (int h : held) {
        std::vector<char> only(M.views.size(), 0);
        only[h] = 1;
        Model P = T;
        solve(P, opt, 0.0, &only, true);
        for (int c = 0; c < ncam; ++c) {
          for (const Obs& o : P.views[h].obs[c])
            if (o.inlier) cv_all.add(residualOf(P, P.views[h], c, o));
        }
        if (ncam == 2 && isPair(M.views[h])) {
          Model L = T;
          solve(L, opt, 0.0, &only, true, {true, false});
          for (const Obs& o : L.views[h].obs[1])
            if (o.inlier) cv_transfer.add(residualOf(L, L.views[h], 1, o));
        }
      }
    }
    res.cross_validation_px = cv_all.value();
    if (ncam == 2) res.cross_validation_transfer_px = cv_transfer.value();
  }

  // Epipolar error after rectification.
  if (ncam == 2) {
    try {
      const models::StereoRig rig = res.rig();
      const StereoRectification rect = computeRectification(rig);
      Rms epi;
      for (const ViewData& v : M.views) {
        if (!v.active) continue;
        std::map<int, Eigen::Vector2d> right;
        for (const Obs& o : v.obs[1])
          if (o.inlier) right[o.id] = o.m;
        for (const Obs& o : v.obs[0]) {
          if (!o.inlier) continue;
          const auto it = right.find(o.id);
          if (it == right.end()) continue;
          const auto ul = rig.left.undistort(o.m), ur = rig.right.undistort(it->second);
          if (!ul.summary.converged() || !ur.summary.converged()) continue;
          const Eigen::Vector3d pl = rect.R1 * ul.normalized.homogeneous();
          const Eigen::Vector3d pr = rect.R2 * ur.normalized.homogeneous();
          const Eigen::Vector3d ml = rect.P1 * pl.homogeneous();
          const Eigen::Vector3d mr = rect.P2 * pr.homogeneous();
          epi.add(Eigen::Vector2d(ml.y() / ml.z() - mr.y() / mr.z(), 0.0));
        }
      }
      res.epipolar_rms_px = epi.value();
    } catch (const std::exception& e) {
      res.warnings.push_back(std::string("no epipolar check: ") + e.what());
    }
  }

  // Warnings.
  const char* cam_name[2] = {"left", "right"};
  for (int c = 0; c < ncam; ++c) {
    const auto& counts = res.camera_results[c].region_counts;
    const double expected = res.camera_results[c].corners / 9.0;
    std::vector<std::string> sparse;
    for (int k = 0; k < 9; ++k) {
      if (counts[k] < opt.coverage_min_fraction * expected)
        sparse.push_back(regionName(k) + " (" + std::to_string(counts[k]) + ")");
    }
    if (!sparse.empty()) {
      std::string list;
      for (size_t i = 0; i < sparse.size(); ++i) list += (i ? ", " : "") + sparse[i];
      res.warnings.push_back(std::string(ncam == 2 ? cam_name[c] : "the") +
                             " camera: no or few corners in the " + list +
                             " of the image (corner counts; ~" + fmt(expected, 0) +
                             " expected per region): the lens model is extrapolated there; add "
                             "views with the target in those regions");
    }
  }
  if (ncam == 2) {
    const double mono =
        std::max(res.camera_results[0].mono_rms_px, res.camera_results[1].mono_rms_px);
    if (res.rms_px > opt.stereo_inconsistency_ratio * mono && res.rms_px > mono + 0.05) {
      res.warnings.push_back(
          "stereo geometry inconsistent: the stereo RMS " + fmt(res.rms_px) + " px is " +
          fmt(res.rms_px / std::max(mono, 1e-9), 1) + " times the mono RMS (left " +
          fmt(res.camera_results[0].mono_rms_px) + " px, right " +
          fmt(res.camera_results[1].mono_rms_px) +
          " px): one rigid T_left_right does not explain the pairs; are the images "
          "synchronised, and did the rig stay rigid?");
    }
    std::vector<double> vr;
    for (const ViewResult& v : res.per_view) vr.push_back(v.rms_px);
    std::nth_element(vr.begin(), vr.begin() + vr.size() / 2, vr.end());
    const double median = vr[vr.size() / 2];
    std::string bad;
    for (const ViewResult& v : res.per_view) {
      const ViewData* d = nullptr;
      for (const ViewData& x : M.views)
        if (x.input == v.view) d = &x;
      const double mono_view = d ? std::max(d->mono_rms[0], d->mono_rms[1]) : 0.0;
      if (v.rms_px > 3 * median && v.rms_px > 0.3 && mono_view < 2 * median + 0.05)
        bad += (bad.empty() ? "" : ", ") + v.name + " (" + fmt(v.rms_px) + " px stereo, " +
               fmt(mono_view) + " px mono)";
    }
    if (!bad.empty())
      res.warnings.push_back(
          "pairs whose stereo error is high while each image alone fits "
          "(not synchronised?): " +
          bad);
  }
  if (active < 6)
    res.warnings.push_back("only " + std::to_string(active) +
                           " views used: the standard deviations are large and fragile; 15-30 "
                           "views covering the image and tilted 20-45 degrees are typical");
  if (!res.rejected.empty())
    res.warnings.push_back(std::to_string(res.rejected.size()) +
                           " corner(s) rejected as outliers (listed in 'rejected')");
  for (const std::string& w : res.views_rejected_why) res.warnings.push_back("view rejected: " + w);
  for (const std::string& w : res.views_relabelled) res.warnings.push_back("view relabelled: " + w);
  if (res.summary.termination == CalibrationTermination::kMaxIterations)
    res.warnings.push_back("Ceres stopped at max_iterations before converging");

  res.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace

bool CalibrationOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (!(huber_px > 0) || !std::isfinite(huber_px)) return fail("huber_px must be > 0");
  if (!(outlier_sigmas > 0) || !std::isfinite(outlier_sigmas))
    return fail("outlier_sigmas must be > 0");
  if (!(outlier_min_px >= 0) || !std::isfinite(outlier_min_px))
    return fail("outlier_min_px must be >= 0");
  if (max_rejection_passes < 0) return fail("max_rejection_passes must be >= 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (cross_validation_folds < 0 || cross_validation_folds == 1)
    return fail("cross_validation_folds must be 0 (off) or >= 2");
  if (min_views < 2) return fail("min_views must be >= 2");
  if (!(coverage_min_fraction >= 0) || coverage_min_fraction > 1)
    return fail("coverage_min_fraction must be in [0, 1]");
  if (!(stereo_inconsistency_ratio >= 1)) return fail("stereo_inconsistency_ratio must be >= 1");
  return true;
}

std::string CalibrationSummary::report() const {
  std::ostringstream s;
  s << (termination == CalibrationTermination::kConverged       ? "converged"
        : termination == CalibrationTermination::kMaxIterations ? "max iterations"
                                                                : "failed")
    << ", " << iterations << " iterations, cost " << initial_cost << " -> " << final_cost
    << " px^2, " << fmt(seconds, 2) << " s";
  return s.str();
}

models::StereoRig CalibrationResult::rig() const {
  if (cameras.size() != 2) throw std::logic_error("CalibrationResult::rig: not a stereo result");
  return models::StereoRig{cameras[0], cameras[1], T_left_right};
}

StereoCalibration CalibrationResult::toStereoCalibration() const {
  StereoStdDevs sd;
  sd.intrinsics_left = camera_results.at(0).std_dev;
  sd.intrinsics_right = camera_results.at(1).std_dev;
  sd.extrinsics = extrinsics_std_dev;
  return makeStereoCalibration(rig(), rms_px, sd);
}

CalibrationResult calibrateMono(const std::vector<CalibrationView>& views, const TargetSpec& target,
                                const CalibrationOptions& options) {
  return calibrate(views, target, options, 1);
}

CalibrationResult calibrateStereo(const std::vector<CalibrationView>& views,
                                  const TargetSpec& target, const CalibrationOptions& options) {
  return calibrate(views, target, options, 2);
}

OpenCvStereoResult calibrateStereoOpenCv(const std::vector<CalibrationView>& views,
                                         const TargetSpec& target, const CalibrationOptions& opt) {
  Model M = buildModel(views, target, 2);
  if (M.views.size() < 3) throw std::invalid_argument("calibrateStereoOpenCv: fewer than 3 views");
  initCamera(M, 0, opt);
  initCamera(M, 1, opt);
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> l, r;
  stereoCorrespondences(M, obj, l, r);
  cv::Mat K1 = cvK(M.intr[0]), D1 = cvD(M.intr[0]), K2 = cvK(M.intr[1]), D2 = cvD(M.intr[1]);
  cv::Mat R, T, E, F;
  int flags = cv::CALIB_USE_INTRINSIC_GUESS;
  if (opt.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (opt.fix_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  OpenCvStereoResult out{models::StereoRig{cameraOf(M, 0), cameraOf(M, 1)}, 0, 0};
  out.opencv_reported_rms_px = cv::stereoCalibrate(
      obj, l, r, K1, D1, K2, D2, cv::Size(M.width, M.height), R, T, E, F, flags,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
  auto toArr = [](const cv::Mat& K, const cv::Mat& D) {
    std::array<double, 9> k = {K.at<double>(0, 0),
                               K.at<double>(1, 1),
                               K.at<double>(0, 2),
                               K.at<double>(1, 2),
                               0,
                               0,
                               0,
                               0,
                               0};
    for (int i = 0; i < std::min<int>(5, static_cast<int>(D.total())); ++i)
      k[4 + i] = D.at<double>(i);
    return k;
  };
  M.intr[0] = toArr(K1, D1);
  M.intr[1] = toArr(K2, D2);
  cv::Mat rv;
  cv::Rodrigues(R, rv);
  M.ext = {rv.at<double>(0), rv.at<double>(1), rv.at<double>(2),
           T.at<double>(0),  T.at<double>(1),  T.at<double>(2)};
  out.rig = models::StereoRig{cameraOf(M, 0), cameraOf(M, 1), models::inverse(toIso(M.ext))};
  // RMS by Linework's definition on the same corners OpenCV used (both cameras' common
  // corners), with the best board pose per view for OpenCV's cameras and rig (pose-only fit
  // starting from solvePnP): the same quantity rms_px reports.
  Rms rms;
  for (size_t vi = 0; vi < M.views.size(); ++vi) {
    ViewData& v = M.views[vi];
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> a, b;
    commonPoints(v, o, a, b);
    if (o.size() < 6) {
      v.active = false;
      continue;
    }
    // Keep only the common corners.
    std::map<int, bool> common;
    for (const Obs& x : v.obs[1]) common[x.id] = true;
    std::vector<Obs> keep0;
    for (const Obs& x : v.obs[0])
      if (common.count(x.id)) keep0.push_back(x);
    std::map<int, bool> in_left;
    for (const Obs& x : keep0) in_left[x.id] = true;
    std::vector<Obs> keep1;
    for (const Obs& x : v.obs[1])
      if (in_left.count(x.id)) keep1.push_back(x);
    v.obs[0] = keep0;
    v.obs[1] = keep1;
    cv::Mat rvec, tvec;
    cv::solvePnP(o, a, K1, D1, rvec, tvec);
    rvec.convertTo(rvec, CV_64F);
    tvec.convertTo(tvec, CV_64F);
    v.pose = {rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2),
              tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)};
    std::vector<char> only(M.views.size(), 0);
    only[vi] = 1;
    solve(M, opt, 0.0, &only, true);
    for (int c = 0; c < 2; ++c)
      for (const Obs& x : v.obs[c]) rms.add(residualOf(M, v, c, x));
  }
  out.rms_px = rms.value();
  return out;
}

}  // namespace linework::calibration
