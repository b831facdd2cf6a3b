// Model-based frame overlay tracking with ViSP's vpMbGenericTracker (see tracker.hpp): the
// ViSP part. Compiled as C++17 (vision/CMakeLists.txt): ViSP 3.5's headers are not valid
// C++20 (template-id constructors), so this file must not include C++20-only headers
// (models/mesh.hpp, models/pose.hpp); the C++20 parts live in tracker.cpp.
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpConfig.h>
#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpPolygon3D.h>
#include <visp3/klt/vpKltOpencv.h>
#include <visp3/mbt/vpMbGenericTracker.h>
#include <visp3/me/vpMe.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <linework/vision/tracker.hpp>
#ifdef VISP_HAVE_X11
#include <visp3/gui/vpDisplayX.h>
#endif

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include <linework/models/errors.hpp>
#include <linework/models/number_text.hpp>

#include "tracker_internal.hpp"
#include "visp_output.hpp"

namespace linework::vision {

namespace {

vpHomogeneousMatrix toVisp(const Eigen::Isometry3d& T) {
  vpHomogeneousMatrix M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) M[r][c] = T.matrix()(r, c);
  return M;
}

Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

double rotationDistance(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

Eigen::Isometry3d fromVisp(const vpHomogeneousMatrix& M) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = M[r][c];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = nearestRotation(m.topLeftCorner<3, 3>());
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

bool rigid(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  return T.matrix().allFinite() &&
         (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0 &&
         T.matrix().row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-9);
}

// One camera's image pipeline: gray conversion and undistortion into a reused vpImage.
struct CameraPipe {
  models::PinholeCamera camera;
  vpCameraParameters cam;
  cv::Mat map1, map2;  // empty without distortion
  cv::Mat gray, undistorted;
  vpImage<unsigned char> I;
  // Depth (left camera only).
  cv::Mat depth, depth_undistorted;
  std::vector<vpColVector> cloud;

  explicit CameraPipe(const models::PinholeCamera& c)
      : camera(c), cam(c.fx(), c.fy(), c.cx(), c.cy()) {
    if (!c.distortion().isZero()) {
      const cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1);
      const auto& d = c.distortion();
      const cv::Mat D = (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
      cv::initUndistortRectifyMap(K, D, cv::Mat(), K, cv::Size(c.width(), c.height()), CV_32FC1,
                                  map1, map2);
    }
    I.resize(c.height(), c.width());
  }

  // Empty string when fine, else why not.
  std::string load(const models::Image& image, const char* which) {
    if (image.width != camera.width() || image.height != camera.height() ||
        (image.channels != 1 && image.channels != 3) ||
        image.data.size() !=
            static_cast<std::size_t>(image.width) * image.height * image.channels) {
      std::ostringstream s;
      s << which << " image is " << image.width << " x " << image.height << " x " << image.channels
        << " (" << image.data.size() << " bytes), the camera " << camera.width() << " x "
        << camera.height() << " (gray or RGB)";
      return s.str();
    }
    const cv::Mat in(image.height, image.width, image.channels == 1 ? CV_8UC1 : CV_8UC3,
                     const_cast<std::uint8_t*>(image.data.data()));
    const cv::Mat* src = &in;
    if (image.channels == 3) {
      cv::cvtColor(in, gray, cv::COLOR_RGB2GRAY);
      src = &gray;
    }
    cv::Mat* out = &undistorted;
    if (!map1.empty()) {
      cv::remap(*src, undistorted, map1, map2, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    } else {
      src->copyTo(undistorted);
    }
    for (int r = 0; r < out->rows; ++r) {
      std::copy(out->ptr<std::uint8_t>(r), out->ptr<std::uint8_t>(r) + out->cols, I[r]);
    }
    return {};
  }

  std::string loadDepth(const models::DepthImage& d) {
    if (d.width != camera.width() || d.height != camera.height() ||
        d.depth_m.size() != static_cast<std::size_t>(d.width) * d.height) {
      return "depth image size does not match the left camera";
    }
    const cv::Mat in(d.height, d.width, CV_32FC1, const_cast<float*>(d.depth_m.data()));
    if (!map1.empty()) {
      cv::remap(in, depth_undistorted, map1, map2, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    } else {
      in.copyTo(depth_undistorted);
    }
    const std::size_t n = static_cast<std::size_t>(d.width) * d.height;
    if (cloud.size() != n) cloud.assign(n, vpColVector(3, 0.0));
    for (int v = 0; v < d.height; ++v) {
      const float* row = depth_undistorted.ptr<float>(v);
      for (int u = 0; u < d.width; ++u) {
        const double z = row[u] > 0 && std::isfinite(row[u]) ? row[u] : 0.0;
        vpColVector& p = cloud[static_cast<std::size_t>(v) * d.width + u];
        p[0] = (u - camera.cx()) / camera.fx() * z;
        p[1] = (v - camera.cy()) / camera.fy() * z;
        p[2] = z;
      }
    }
    return {};
  }
};

// ---------------------------------------------------------------------------
// Sub-pixel edge refinement (see tracker.hpp, "Sub-pixel refinement").

using RefineOptions = linework::vision::RefineOptions;

struct RefineView {
  const cv::Mat* gray = nullptr;  // undistorted, CV_8UC1
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Isometry3d T_c_left = Eigen::Isometry3d::Identity();
};

struct EdgeSample {
  Eigen::Vector3d X_obj;
  Eigen::Vector3d tangent_obj;
};

double bilinear(const cv::Mat& I, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= I.cols || v0 + 1 >= I.rows) return -1.0;
  const double a = u - u0, b = v - v0;
  const std::uint8_t* r0 = I.ptr<std::uint8_t>(v0);
  const std::uint8_t* r1 = I.ptr<std::uint8_t>(v0 + 1);
  return (1 - b) * ((1 - a) * r0[u0] + a * r0[u0 + 1]) + b * ((1 - a) * r1[u0] + a * r1[u0 + 1]);
}

Eigen::Vector3d newell(const std::vector<Eigen::Vector3d>& p) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d& a = p[i];
    const Eigen::Vector3d& b = p[(i + 1) % p.size()];
    n.x() += (a.y() - b.y()) * (a.z() + b.z());
    n.y() += (a.z() - b.z()) * (a.x() + b.x());
    n.z() += (a.x() - b.x()) * (a.y() + b.y());
  }
  return n;
}

// 3D samples of the visible model curves for a camera at T_c_obj.
void modelSamples(const detail::ModelGeometry& g, const Eigen::Isometry3d& T_c_obj,
                  const RefineView& view, const RefineOptions& o, std::vector<EdgeSample>& out) {
  out.clear();
  const Eigen::Vector3d C = T_c_obj.inverse().translation();
  const double f = 0.5 * (view.fx + view.fy);
  const auto pxLength = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d A = T_c_obj * a, B = T_c_obj * b;
    if (A.z() <= 0.01 || B.z() <= 0.01) return -1.0;
    return f * (A.head<2>() / A.z() - B.head<2>() / B.z()).norm();
  };
  const auto segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const double len = pxLength(a, b);
    if (len < 2 * o.sample_step_px) return;
    const int n = static_cast<int>(len / o.sample_step_px);
    for (int k = 1; k < n; ++k) out.push_back({a + (b - a) * (double(k) / n), b - a});
  };
  std::map<std::pair<int, int>, bool> edges;
  for (const auto& face : g.faces) {
    std::vector<Eigen::Vector3d> poly;
    for (int i : face.points) poly.push_back(g.points[i]);
    if (poly.size() < 3) continue;
    const bool front = newell(poly).dot(C - poly.front()) > 0;
    for (std::size_t k = 0; k < face.points.size(); ++k) {
      const int a = face.points[k], b = face.points[(k + 1) % face.points.size()];
      auto& v = edges[{std::min(a, b), std::max(a, b)}];
      v = v || front;
    }
  }
  for (const auto& [e, visible] : edges) {
    if (visible) segment(g.points[e.first], g.points[e.second]);
  }
  for (const auto& [a, b] : g.free_lines) segment(g.points[a], g.points[b]);
  // A circle: the whole rim when its plane faces the camera, else the half whose outward
  // radial direction faces it (the silhouette of a cylinder's far end).
  const auto circle = [&](const Eigen::Vector3d& c, Eigen::Vector3d n, double r) {
    n.normalize();
    const Eigen::Vector3d Cc = T_c_obj * c;
    if (Cc.z() <= 0.01 || f * r / Cc.z() < o.min_circle_radius_px) return;
    const bool facing = n.dot(C - c) > 0;
    const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
    const int count = std::max(8, static_cast<int>(2 * M_PI * f * r / Cc.z() / o.sample_step_px));
    for (int k = 0; k < count; ++k) {
      const double t = 2 * M_PI * k / count;
      const Eigen::Vector3d radial = std::cos(t) * u + std::sin(t) * v;
      const Eigen::Vector3d p = c + r * radial;
      if (!facing && radial.dot(C - p) <= 0) continue;
      out.push_back({p, -std::sin(t) * u + std::cos(t) * v});
    }
  };
  for (const auto& ci : g.circles) {
    const Eigen::Vector3d& c = g.points[ci.centre];
    circle(c, (g.points[ci.a] - c).cross(g.points[ci.b] - c), ci.radius_m);
  }
  for (const auto& cy : g.cylinders) {
    const Eigen::Vector3d& a = g.points[cy.a];
    const Eigen::Vector3d& b = g.points[cy.b];
    const Eigen::Vector3d axis = (b - a).normalized();
    Eigen::Vector3d side = axis.cross(C - a);
    if (side.norm() > 1e-9) {
      side = side.normalized() * cy.radius_m;
      segment(a + side, b + side);
      segment(a - side, b - side);
    }
    circle(a, -axis, cy.radius_m);
    circle(b, axis, cy.radius_m);
  }
}

struct RefineResult {
  bool ok = false;
  Eigen::Isometry3d T_left_obj = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double residual_px = 0;
  int samples = 0;
  int candidates = 0;  // model samples projected inside the images (last iteration)
};

// Gauss-Newton on point-to-edge distances along the projected normals, edges found at
// sub-pixel positions (parabola through the gradient peak), Huber weights.
RefineResult refineEdges(const detail::ModelGeometry& g, const std::vector<RefineView>& views,
                         Eigen::Isometry3d T, const RefineOptions& o) {
  RefineResult result;
  std::vector<EdgeSample> samples;
  const int half = static_cast<int>(std::ceil(o.search_px / 0.5));
  std::vector<double> profile(2 * half + 3);
  struct Row {
    Eigen::Matrix<double, 1, 6> J;
    double r;
  };
  std::vector<Row> rows;
  std::vector<double> abs_r;
  for (int it = 0; it < o.iterations; ++it) {
    rows.clear();
    int candidates = 0;
    for (const RefineView& view : views) {
      const Eigen::Isometry3d T_c_obj = view.T_c_left * T;
      modelSamples(g, T_c_obj, view, o, samples);
      const Eigen::Matrix3d R_cl = view.T_c_left.linear();
      for (const EdgeSample& s : samples) {
        const Eigen::Vector3d Xl = T * s.X_obj;
        const Eigen::Vector3d X = view.T_c_left * Xl;
        if (X.z() <= 0.01) continue;
        const Eigen::Vector2d p(view.fx * X.x() / X.z() + view.cx,
                                view.fy * X.y() / X.z() + view.cy);
        const Eigen::Vector3d X2 = X + T_c_obj.linear() * s.tangent_obj.normalized() * 1e-3;
        const Eigen::Vector2d p2(view.fx * X2.x() / X2.z() + view.cx,
                                 view.fy * X2.y() / X2.z() + view.cy);
        Eigen::Vector2d t2 = p2 - p;
        if (t2.norm() < 1e-9) continue;
        t2.normalize();
        const Eigen::Vector2d n(-t2.y(), t2.x());
        // Intensity profile along n at 0.5 px steps, then its derivative.
        bool inside = true;
        for (int k = 0; k < 2 * half + 3; ++k) {
          const Eigen::Vector2d q = p + (k - half - 1) * 0.5 * n;
          profile[k] = bilinear(*view.gray, q.x(), q.y());
          if (profile[k] < 0) {
            inside = false;
            break;
          }
        }
        if (!inside) continue;
        ++candidates;
        int best = -1;
        double best_g = 0;
        for (int k = 1; k <= 2 * half + 1; ++k) {
          const double gk = std::abs(profile[k + 1] - profile[k - 1]);  // per px
          if (gk > best_g) {
            best_g = gk;
            best = k;
          }
        }
        if (best <= 1 || best >= 2 * half + 1 || best_g < o.min_gradient) continue;
        const double gm = std::abs(profile[best] - profile[best - 2]);
        const double gp = std::abs(profile[best + 2] - profile[best]);
        const double denom = gm - 2 * best_g + gp;
        const double delta = denom < 0 ? 0.5 * (gm - gp) / denom : 0.0;
        const double offset_px = ((best - half - 1) + std::clamp(delta, -0.5, 0.5)) * 0.5;
        Eigen::Matrix<double, 2, 3> dp;
        dp << view.fx / X.z(), 0, -view.fx * X.x() / (X.z() * X.z()), 0, view.fy / X.z(),
            -view.fy * X.y() / (X.z() * X.z());
        Eigen::Matrix<double, 3, 6> dX;
        Eigen::Matrix3d Xx;
        Xx << 0, -Xl.z(), Xl.y(), Xl.z(), 0, -Xl.x(), -Xl.y(), Xl.x(), 0;
        dX.leftCols<3>() = R_cl;
        dX.rightCols<3>() = -R_cl * Xx;
        rows.push_back({n.transpose() * dp * dX, -offset_px});
      }
    }
    result.candidates = candidates;
    if (rows.size() < 12) return result;
    abs_r.resize(rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) abs_r[i] = std::abs(rows[i].r);
    std::nth_element(abs_r.begin(), abs_r.begin() + abs_r.size() / 2, abs_r.end());
    const double sigma = std::max(0.05, 1.4826 * abs_r[abs_r.size() / 2]);
    const double k = 1.345 * sigma;
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    double sw = 0, swr2 = 0;
    for (const Row& row : rows) {
      const double a = std::abs(row.r);
      const double w = a <= k ? 1.0 : k / a;
      H += w * row.J.transpose() * row.J;
      b += w * row.J.transpose() * row.r;
      sw += w;
      swr2 += w * row.r * row.r;
    }
    Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(H);
    if (ldlt.info() != Eigen::Success) return result;
    const Eigen::Matrix<double, 6, 1> xi = -ldlt.solve(b);
    if (!xi.allFinite()) return result;
    Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
    const double angle = xi.tail<3>().norm();
    if (angle > 1e-12)
      D.linear() = Eigen::AngleAxisd(angle, xi.tail<3>() / angle).toRotationMatrix();
    D.translation() = xi.head<3>();
    T = D * T;
    result.samples = static_cast<int>(rows.size());
    result.residual_px = std::sqrt(swr2 / sw);
    const double dof = std::max(1.0, sw - 6.0);
    const Eigen::Matrix<double, 6, 6> C =
        (swr2 / dof) * ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
    const Eigen::Vector3d t = T.translation();
    Eigen::Matrix3d tx;
    tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
    Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Identity();
    J.topRightCorner<3, 3>() = -tx;
    result.covariance = J * C * J.transpose();
    if (xi.head<3>().norm() < 1e-7 && angle < 1e-7) break;
  }
  result.ok = true;
  result.T_left_obj = T;
  return result;
}

}  // namespace

struct ModelTracker::Impl {
  TrackerOptions options;
  std::string model_file;
  std::string object;
  bool is_stereo = false;
  Eigen::Isometry3d T_right_left = Eigen::Isometry3d::Identity();
  std::vector<CameraPipe> pipes;
  std::vector<std::string> names;  // ViSP camera names, left first
  std::unique_ptr<vpMbGenericTracker> tracker;
  bool initialised = false;
  bool depth_loaded = false;
  std::optional<Eigen::Isometry3d> last_good;
  PosePrior prior;
  StereoPosePrior stereo_prior;
  const models::StereoFrame* stereo_frame = nullptr;  // the frame track() is on, if stereo
  TrackDiagnostics diag;
  detail::ModelGeometry geometry;

  // Sub-pixel refinement of pose (in place); false when it could not run.
  bool refine(TrackedPose& pose) {
    std::vector<RefineView> views;
    for (std::size_t c = 0; c < pipes.size(); ++c) {
      RefineView v;
      v.gray = &pipes[c].undistorted;
      v.fx = pipes[c].camera.fx();
      v.fy = pipes[c].camera.fy();
      v.cx = pipes[c].camera.cx();
      v.cy = pipes[c].camera.cy();
      v.T_c_left = c == 0 ? Eigen::Isometry3d::Identity() : T_right_left;
      views.push_back(v);
    }
    const RefineResult r = refineEdges(geometry, views, pose.T_frame_obj, options.refine);
    diag.refine_samples = r.samples;
    diag.refine_candidates = r.candidates;
    if (!r.ok) return false;
    pose.T_frame_obj = r.T_left_obj;
    pose.covariance = r.covariance;
    pose.residual_px = r.residual_px;
    diag.residual_px = r.residual_px;
    std::map<std::string, const vpImage<unsigned char>*> images;
    std::map<std::string, vpHomogeneousMatrix> poses;
    images[names[0]] = &pipes[0].I;
    poses[names[0]] = toVisp(pose.T_frame_obj);
    if (is_stereo) {
      images[names[1]] = &pipes[1].I;
      poses[names[1]] = toVisp(T_right_left * pose.T_frame_obj);
    }
    // initFromPose, not setPose: ViSP 3.5's setPose re-initialises anyway for models with
    // cylinders and prints a warning per frame.
    withVispOutputLogged([&] { tracker->initFromPose(images, poses); });
    return true;
  }

  void build() {
    std::string why;
    if (!options.isValid(&why)) throw std::invalid_argument(why);
    if (!std::filesystem::is_regular_file(model_file)) {
      throw models::ParseError({model_file, 0, 0}, "cannot open the tracker model file");
    }
    // Linework's reader first: it names the line of a bad record, where ViSP's loader
    // would throw a bare message (or read garbage).
    geometry = detail::readTrackerModel(model_file);
    object = std::filesystem::path(model_file).stem().string();

    int type = 0;
    if (options.features & kEdgeFeature) type |= vpMbGenericTracker::EDGE_TRACKER;
    if (options.features & kKltFeature) type |= vpMbGenericTracker::KLT_TRACKER;
    std::vector<int> types{
        type |
        ((options.features & kDepthFeature) ? int(vpMbGenericTracker::DEPTH_DENSE_TRACKER) : 0)};
    if (is_stereo) types.push_back(type);
    tracker = std::make_unique<vpMbGenericTracker>(types);
    names = tracker->getCameraNames();

    vpMe me;
    me.setMaskSize(options.me.mask_size);
    me.setMaskNumber(options.me.mask_number);
    me.setRange(options.me.range_px);
    me.setThreshold(options.me.threshold);
    me.setMu1(options.me.mu1);
    me.setMu2(options.me.mu2);
    me.setSampleStep(options.me.sample_step_px);
    vpKltOpencv klt;
    klt.setMaxFeatures(options.klt.max_features);
    klt.setWindowSize(options.klt.window_size_px);
    klt.setQuality(options.klt.quality);
    klt.setMinDistance(options.klt.min_distance_px);
    klt.setHarrisFreeParameter(options.klt.harris_k);
    klt.setBlockSize(options.klt.block_size);
    klt.setPyramidLevels(options.klt.pyramid_levels);

    if (!options.config_xml.empty()) {
      try {
        withVispOutputLogged([&] {
          if (is_stereo) {
            tracker->loadConfigFile(options.config_xml, options.config_xml, false);
          } else {
            tracker->loadConfigFile(options.config_xml, false);
          }
        });
      } catch (const vpException& e) {
        throw models::ParseError({options.config_xml, 0, 0},
                                 std::string("ViSP cannot read the tracker config: ") + e.what());
      }
    } else {
      if (options.features & kEdgeFeature) tracker->setMovingEdge(me);
      if (options.features & kKltFeature) {
        tracker->setKltOpencv(klt);
        tracker->setKltMaskBorder(static_cast<unsigned>(options.klt.mask_border_px));
      }
      if (options.features & kDepthFeature) {
        tracker->setDepthDenseSamplingStep(options.depth_sampling_step_px,
                                           options.depth_sampling_step_px);
      }
      tracker->setAngleAppear(vpMath::rad(options.angle_appear_deg));
      tracker->setAngleDisappear(vpMath::rad(options.angle_disappear_deg));
      tracker->setNearClippingDistance(options.near_clipping_m);
      tracker->setFarClippingDistance(options.far_clipping_m);
      tracker->setClipping(vpPolygon3D::NEAR_CLIPPING | vpPolygon3D::FAR_CLIPPING |
                           vpPolygon3D::FOV_CLIPPING);
      tracker->setScanLineVisibilityTest(options.scanline_visibility);
    }
    // The calibration always wins over the XML's camera block.
    if (is_stereo) {
      tracker->setCameraParameters(pipes[0].cam, pipes[1].cam);
      std::map<std::string, vpHomogeneousMatrix> transforms;
      transforms[names[0]] = vpHomogeneousMatrix();
      transforms[names[1]] = toVisp(T_right_left);
      tracker->setCameraTransformationMatrix(transforms);
    } else {
      tracker->setCameraParameters(pipes[0].cam);
    }
    tracker->setLambda(options.lambda);
    tracker->setMaxIter(static_cast<unsigned>(options.max_iterations));
    tracker->setProjectionErrorComputation(true);
    tracker->setCovarianceComputation(options.compute_covariance);
    try {
      withVispOutputLogged([&] {
        if (is_stereo) {
          tracker->loadModel(model_file, model_file, false);
        } else {
          tracker->loadModel(model_file, false);
        }
      });
    } catch (const vpException& e) {
      throw models::ParseError({model_file, 0, 0},
                               std::string("ViSP cannot load the model: ") + e.what());
    }
  }

  // Loads the frame's images; "" or why not.
  std::string load(const models::Image& left, const models::Image* right,
                   const models::DepthImage* depth) {
    if (std::string why = pipes[0].load(left, is_stereo ? "left" : "the"); !why.empty()) return why;
    if (is_stereo) {
      if (!right || right->empty()) return "stereo tracking needs the right image";
      if (std::string why = pipes[1].load(*right, "right"); !why.empty()) return why;
    }
    depth_loaded = false;
    if ((options.features & kDepthFeature) && depth && !depth->depth_m.empty()) {
      if (std::string why = pipes[0].loadDepth(*depth); !why.empty()) return why;
      depth_loaded = true;
    }
    return {};
  }

  // One ViSP tracking iteration on the loaded images. Throws vpException.
  void visp_track() {
    std::map<std::string, const vpImage<unsigned char>*> images;
    images[names[0]] = &pipes[0].I;
    if (is_stereo) images[names[1]] = &pipes[1].I;
    if (options.features & kDepthFeature) {
      std::map<std::string, const std::vector<vpColVector>*> clouds;
      std::map<std::string, unsigned int> widths, heights;
      static const std::vector<vpColVector> empty;
      clouds[names[0]] = depth_loaded ? &pipes[0].cloud : &empty;
      widths[names[0]] = depth_loaded ? pipes[0].camera.width() : 0;
      heights[names[0]] = depth_loaded ? pipes[0].camera.height() : 0;
      withVispOutputLogged([&] { tracker->track(images, clouds, widths, heights); });
    } else {
      withVispOutputLogged([&] { tracker->track(images); });
    }
  }

  void visp_init(const Eigen::Isometry3d& T_cam_obj) {
    std::map<std::string, const vpImage<unsigned char>*> images;
    std::map<std::string, vpHomogeneousMatrix> poses;
    images[names[0]] = &pipes[0].I;
    poses[names[0]] = toVisp(T_cam_obj);
    if (is_stereo) {
      images[names[1]] = &pipes[1].I;
      poses[names[1]] = toVisp(T_right_left * T_cam_obj);
    }
    withVispOutputLogged([&] { tracker->initFromPose(images, poses); });
  }

  // Fills the pose and diagnostics from the tracker's state; checks loss.
  TrackedPose evaluate(const std::optional<Eigen::Isometry3d>& reference, bool check_jump) {
    TrackedPose pose;
    pose.object = object;
    pose.frame = is_stereo ? "left_camera" : "camera";
    vpHomogeneousMatrix cMo;
    tracker->getPose(cMo);
    pose.T_frame_obj = fromVisp(cMo);
    diag.edge_features = static_cast<int>(tracker->getNbFeaturesEdge());
    diag.klt_features = static_cast<int>(tracker->getNbFeaturesKlt());
    diag.depth_features = static_cast<int>(tracker->getNbFeaturesDepthDense());
    diag.projection_error_deg = tracker->getProjectionError();
    const vpColVector e = tracker->getError();
    const vpColVector w = tracker->getRobustWeights();
    double sw = 0, swe = 0;
    const unsigned n = std::min(e.getRows(), w.getRows());
    // Depth residuals (metres) are the last rows; use the image ones only.
    const unsigned image_rows =
        std::min<unsigned>(n, static_cast<unsigned>(diag.edge_features + 2 * diag.klt_features));
    for (unsigned i = 0; i < image_rows; ++i) {
      sw += w[i];
      swe += w[i] * e[i] * e[i];
    }
    diag.residual_px = sw > 0 ? std::sqrt(swe / sw) * pipes[0].camera.fx()
                              : std::numeric_limits<double>::quiet_NaN();
    pose.residual_px = diag.residual_px;
    if (options.compute_covariance) {
      try {
        const vpMatrix C = tracker->getCovarianceMatrix();
        if (C.getRows() == 6 && C.getCols() == 6) {
          Eigen::Matrix<double, 6, 6> c;
          for (int r = 0; r < 6; ++r)
            for (int k = 0; k < 6; ++k) c(r, k) = C[r][k];
          const Eigen::Vector3d t = pose.T_frame_obj.translation();
          Eigen::Matrix3d tx;
          tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
          Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
          J.topLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();
          J.topRightCorner<3, 3>() = tx;
          J.bottomRightCorner<3, 3>() = -Eigen::Matrix3d::Identity();
          pose.covariance = J * c * J.transpose();
        }
      } catch (const vpException&) {
      }
    }

    std::string why;
    const auto& loss = options.loss;
    if (!rigid(pose.T_frame_obj) || !pose.T_frame_obj.translation().allFinite()) {
      why = "the pose is not finite";
    } else if (options.refine.enabled && (options.features & kEdgeFeature) && !refine(pose)) {
      why = "the sub-pixel edge refinement found too few edges (" +
            std::to_string(diag.refine_samples) + ")";
    } else if ((options.features & kEdgeFeature) && diag.edge_features < loss.min_edge_features) {
      why = "too few moving edges (" + std::to_string(diag.edge_features) + " < " +
            std::to_string(loss.min_edge_features) + ")";
    } else if (!(options.features & kEdgeFeature) && diag.klt_features < loss.min_klt_features) {
      why = "too few KLT points (" + std::to_string(diag.klt_features) + " < " +
            std::to_string(loss.min_klt_features) + ")";
    } else if ((options.features & kEdgeFeature) && !std::isnan(diag.projection_error_deg) &&
               !(diag.projection_error_deg <= loss.max_projection_error_deg)) {
      why = "projection error " + std::to_string(diag.projection_error_deg) + " deg > " +
            std::to_string(loss.max_projection_error_deg);
    } else if (options.refine.enabled && (options.features & kEdgeFeature) &&
               diag.refine_candidates > 0 &&
               double(diag.refine_samples) / diag.refine_candidates < loss.min_edge_support) {
      why = "edge support " +
            models::fixedText(double(diag.refine_samples) / diag.refine_candidates, 3) + " < " +
            models::fixedText(loss.min_edge_support, 3) + " (" +
            std::to_string(diag.refine_samples) + " of " + std::to_string(diag.refine_candidates) +
            " model samples on an image edge)";
    } else if (!(diag.residual_px <= loss.max_residual_px)) {
      why = "residual " + std::to_string(diag.residual_px) + " px > " +
            std::to_string(loss.max_residual_px);
    } else if (check_jump && reference) {
      const double dt = (pose.T_frame_obj.translation() - reference->translation()).norm();
      const double dr = rotationDistance(pose.T_frame_obj.linear(), reference->linear());
      if (dt > loss.max_translation_jump_m) {
        why = "the pose jumped by " + std::to_string(dt) + " m";
      } else if (dr * 180.0 / M_PI > loss.max_rotation_jump_deg) {
        why = "the pose jumped by " + std::to_string(dr * 180.0 / M_PI) + " deg";
      }
    }
    pose.status = why.empty() ? TrackStatus::kOk : TrackStatus::kLost;
    diag.message = !why.empty() ? why
                   : (options.features & kEdgeFeature) && std::isnan(diag.projection_error_deg)
                       ? "ok (ViSP's projection error is NaN: not checked on this frame)"
                       : "ok";
    return pose;
  }

  // Initialise at a pose on the loaded images and refine; returns the evaluated pose.
  TrackedPose initialiseAt(const Eigen::Isometry3d& T_cam_obj) {
    try {
      visp_init(T_cam_obj);
      for (int k = 0; k < options.init_refine_iterations; ++k) visp_track();
    } catch (const vpException& e) {
      initialised = false;
      TrackedPose lost = failed(TrackStatus::kLost, std::string("ViSP: ") + e.what());
      lost.T_frame_obj = T_cam_obj;
      return lost;
    }
    initialised = true;
    TrackedPose pose = evaluate(std::nullopt, false);
    if (pose.status == TrackStatus::kOk) {
      last_good = pose.T_frame_obj;
    } else {
      initialised = false;
    }
    return pose;
  }

  TrackedPose failed(TrackStatus status, const std::string& why) {
    TrackedPose pose;
    pose.object = object;
    pose.frame = is_stereo ? "left_camera" : "camera";
    pose.status = status;
    if (last_good) pose.T_frame_obj = *last_good;
    diag = TrackDiagnostics{};
    diag.message = why;
    return pose;
  }

  TrackedPose tryPrior(const models::Image& left) {
    std::optional<Eigen::Isometry3d> guess;
    if (stereo_prior && stereo_frame) {
      try {
        guess = stereo_prior(*stereo_frame, last_good);
      } catch (const std::exception& e) {
        return failed(TrackStatus::kLost, std::string("pose prior failed: ") + e.what());
      }
    } else if (prior) {
      try {
        guess = prior(left, last_good);
      } catch (const std::exception& e) {
        return failed(TrackStatus::kLost, std::string("pose prior failed: ") + e.what());
      }
    }
    if (!guess) {
      return failed(initialised ? TrackStatus::kLost : TrackStatus::kNotInitialised,
                    "no pose prior to (re-)initialise from");
    }
    if (!rigid(*guess)) return failed(TrackStatus::kLost, "the pose prior is not rigid");
    TrackedPose pose = initialiseAt(*guess);
    diag.reinitialised = true;
    return pose;
  }

  TrackedPose trackFrame(const models::Image& left, const models::Image* right,
                         const models::DepthImage* depth, double stamp_s) {
    if (std::string why = load(left, right, depth); !why.empty()) {
      TrackedPose pose = failed(TrackStatus::kInvalidInput, why);
      pose.stamp_s = stamp_s;
      return pose;
    }
    TrackedPose pose;
    if (!initialised) {
      pose = tryPrior(left);
    } else {
      bool threw = false;
      std::string what;
      try {
        visp_track();
      } catch (const vpException& e) {
        threw = true;
        what = e.what();
      }
      if (threw) {
        pose = failed(TrackStatus::kLost, "ViSP: " + what);
      } else {
        pose = evaluate(last_good, true);
        diag.reinitialised = false;
      }
      if (pose.status == TrackStatus::kOk) {
        last_good = pose.T_frame_obj;
      } else {
        const std::string first_reason = diag.message;
        initialised = false;
        if (options.reinitialise_on_loss && (prior || (stereo_prior && stereo_frame))) {
          pose = tryPrior(left);
          if (pose.status != TrackStatus::kOk) diag.message = first_reason + "; " + diag.message;
        }
      }
    }
    pose.stamp_s = stamp_s;
    return pose;
  }
};

ModelTracker::ModelTracker(const models::PinholeCamera& camera, const std::string& cao_file,
                           const TrackerOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->model_file = cao_file;
  impl_->pipes.emplace_back(camera);
  impl_->build();
}

ModelTracker::ModelTracker(const models::StereoRig& rig, const std::string& cao_file,
                           const TrackerOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (!rigid(rig.T_left_right)) {
    throw std::invalid_argument("ModelTracker: the rig's T_left_right is not a rigid transform");
  }
  if (rig.left.width() != rig.right.width() || rig.left.height() != rig.right.height()) {
    // ViSP handles different sizes, but Linework's rigs never have them; say so early.
    throw std::invalid_argument("ModelTracker: left and right images differ in size");
  }
  impl_->options = options;
  impl_->model_file = cao_file;
  impl_->is_stereo = true;
  impl_->T_right_left = rig.T_left_right.inverse();
  impl_->pipes.emplace_back(rig.left);
  impl_->pipes.emplace_back(rig.right);
  impl_->build();
}

ModelTracker::~ModelTracker() = default;
ModelTracker::ModelTracker(ModelTracker&&) noexcept = default;
ModelTracker& ModelTracker::operator=(ModelTracker&&) noexcept = default;

bool ModelTracker::stereo() const { return impl_->is_stereo; }
const TrackerOptions& ModelTracker::options() const { return impl_->options; }
const std::string& ModelTracker::objectName() const { return impl_->object; }

TrackedPose ModelTracker::initFromPose(const models::StereoFrame& frame,
                                       const Eigen::Isometry3d& T_cam_obj) {
  if (std::string why = impl_->load(frame.left, &frame.right, &frame.depth_left); !why.empty()) {
    return impl_->failed(TrackStatus::kInvalidInput, why);
  }
  if (!rigid(T_cam_obj)) {
    return impl_->failed(TrackStatus::kInvalidInput, "the initial pose is not a rigid transform");
  }
  TrackedPose pose;
  try {
    pose = impl_->initialiseAt(T_cam_obj);
  } catch (const std::exception& e) {
    // ViSP can throw after its own initialisation too (the sub-pixel refinement gives the
    // pose back to it; e.g. "the camera is inside the cylinder" for a pose far off).
    impl_->initialised = false;
    pose = impl_->failed(TrackStatus::kLost, std::string("ViSP: ") + e.what());
    pose.T_frame_obj = T_cam_obj;
  }
  pose.stamp_s = frame.stamp_s;
  return pose;
}

TrackedPose ModelTracker::initFromPose(const models::Image& image,
                                       const Eigen::Isometry3d& T_cam_obj) {
  if (impl_->is_stereo) {
    return impl_->failed(TrackStatus::kInvalidInput, "a stereo tracker needs a stereo frame");
  }
  models::StereoFrame frame;
  frame.left = image;
  frame.stamp_s = image.stamp_s;
  return initFromPose(frame, T_cam_obj);
}

TrackedPose ModelTracker::initFromClicks(const models::Image& image, const std::string& init_file) {
  if (!std::filesystem::is_regular_file(init_file)) {
    throw models::ParseError({init_file, 0, 0}, "cannot open the .init file");
  }
#ifdef VISP_HAVE_X11
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display) {
    throw std::runtime_error(
        "click initialisation needs an X11 display ($DISPLAY is not set); initialise from a pose "
        "instead");
  }
  if (std::string why = impl_->pipes[0].load(image, "the"); !why.empty()) {
    throw std::invalid_argument(why);
  }
  vpImage<unsigned char>& I = impl_->pipes[0].I;
  vpDisplayX window(I, 0, 0, "Linework: click the points of " + init_file);
  try {
    impl_->tracker->initClick(I, init_file, true);
  } catch (const vpException& e) {
    throw models::ParseError({init_file, 0, 0}, std::string("ViSP: ") + e.what());
  }
  vpHomogeneousMatrix cMo;
  impl_->tracker->getPose(cMo);
  impl_->initialised = true;
  TrackedPose pose = impl_->evaluate(std::nullopt, false);
  if (pose.status == TrackStatus::kOk) impl_->last_good = pose.T_frame_obj;
  return pose;
#else
  (void)image;
  throw std::runtime_error("click initialisation needs ViSP built with X11");
#endif
}

void ModelTracker::setPosePrior(PosePrior prior) { impl_->prior = std::move(prior); }

void ModelTracker::setStereoPosePrior(StereoPosePrior prior) {
  impl_->stereo_prior = std::move(prior);
}

TrackedPose ModelTracker::track(const models::StereoFrame& frame) {
  impl_->stereo_frame = impl_->is_stereo ? &frame : nullptr;
  try {
    TrackedPose pose =
        impl_->trackFrame(frame.left, &frame.right, &frame.depth_left, frame.stamp_s);
    impl_->stereo_frame = nullptr;
    return pose;
  } catch (const std::exception& e) {
    impl_->stereo_frame = nullptr;
    impl_->initialised = false;
    return impl_->failed(TrackStatus::kLost, e.what());
  }
}

TrackedPose ModelTracker::track(const models::Image& image) {
  if (impl_->is_stereo) {
    return impl_->failed(TrackStatus::kInvalidInput, "a stereo tracker needs a stereo frame");
  }
  try {
    return impl_->trackFrame(image, nullptr, nullptr, image.stamp_s);
  } catch (const std::exception& e) {
    impl_->initialised = false;
    return impl_->failed(TrackStatus::kLost, e.what());
  }
}

ImageShiftSearch ModelTracker::searchImageShift(const models::StereoFrame& frame,
                                                const Eigen::Isometry3d& T_cam_obj,
                                                int half_range_px, double sample_step_px) {
  ImageShiftSearch out;
  out.T_cam_obj = T_cam_obj;
  try {
    if (!rigid(T_cam_obj)) {
      out.message = "the pose is not a rigid transform";
      return out;
    }
    if (half_range_px < 0 || !(sample_step_px >= 1)) {
      out.message = "need half_range_px >= 0 and sample_step_px >= 1";
      return out;
    }
    Impl& im = *impl_;
    if (std::string why = im.load(frame.left, im.is_stereo ? &frame.right : nullptr, nullptr);
        !why.empty()) {
      out.message = why;
      return out;
    }
    struct Site {
      int camera, u, v;
      float nx, ny;
    };
    std::vector<Site> sites;
    std::vector<cv::Mat> gx(im.pipes.size()), gy(im.pipes.size());
    RefineOptions o = im.options.refine;
    o.sample_step_px = sample_step_px;
    std::vector<EdgeSample> samples;
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    int n_left = 0;
    for (std::size_t c = 0; c < im.pipes.size(); ++c) {
      const CameraPipe& pipe = im.pipes[c];
      cv::Mat smooth;
      cv::GaussianBlur(pipe.undistorted, smooth, cv::Size(0, 0), 1.5);
      cv::Sobel(smooth, gx[c], CV_32F, 1, 0, 3, 0.125);
      cv::Sobel(smooth, gy[c], CV_32F, 0, 1, 3, 0.125);
      RefineView view;
      view.fx = pipe.camera.fx();
      view.fy = pipe.camera.fy();
      view.cx = pipe.camera.cx();
      view.cy = pipe.camera.cy();
      view.T_c_left = c == 0 ? Eigen::Isometry3d::Identity() : im.T_right_left;
      const Eigen::Isometry3d T_c_obj = view.T_c_left * T_cam_obj;
      modelSamples(im.geometry, T_c_obj, view, o, samples);
      for (const EdgeSample& es : samples) {
        const Eigen::Vector3d X = T_c_obj * es.X_obj;
        const Eigen::Vector3d X2 = X + T_c_obj.linear() * es.tangent_obj.normalized() * 1e-3;
        if (X.z() <= 0.01 || X2.z() <= 0.01) continue;
        const Eigen::Vector2d p(view.fx * X.x() / X.z() + view.cx,
                                view.fy * X.y() / X.z() + view.cy);
        const Eigen::Vector2d p2(view.fx * X2.x() / X2.z() + view.cx,
                                 view.fy * X2.y() / X2.z() + view.cy);
        Eigen::Vector2d t = p2 - p;
        if (t.norm() < 1e-9) continue;
        t.normalize();
        const int u = static_cast<int>(std::lround(p.x())),
                  v = static_cast<int>(std::lround(p.y()));
        if (u < 0 || v < 0 || u >= pipe.camera.width() || v >= pipe.camera.height()) continue;
        sites.push_back(
            {static_cast<int>(c), u, v, static_cast<float>(-t.y()), static_cast<float>(t.x())});
        if (c == 0) {
          centroid += p;
          ++n_left;
        }
      }
    }
    out.samples = static_cast<int>(sites.size());
    if (n_left < 12 || sites.size() < 24) {
      out.message = "too little of the model projects into the images (" +
                    std::to_string(sites.size()) + " samples)";
      return out;
    }
    centroid /= n_left;
    const int width = im.pipes[0].camera.width(), height = im.pipes[0].camera.height();
    const auto score = [&](int du, int dv) {
      double sum = 0;
      for (const Site& st : sites) {
        const int u = st.u + du, v = st.v + dv;
        if (u < 0 || v < 0 || u >= width || v >= height) continue;
        const float a = gx[st.camera].at<float>(v, u), b = gy[st.camera].at<float>(v, u);
        sum += std::abs(a * st.nx + b * st.ny);
      }
      return sum / sites.size();
    };
    out.score_at_zero = score(0, 0);
    int best_u = 0, best_v = 0;
    double best = out.score_at_zero;
    for (int dv = -half_range_px; dv <= half_range_px; dv += 2) {
      for (int du = -half_range_px; du <= half_range_px; du += 2) {
        const double sc = score(du, dv);
        if (sc > best) {
          best = sc;
          best_u = du;
          best_v = dv;
        }
      }
    }
    const int cu = best_u, cv_ = best_v;
    for (int dv = cv_ - 2; dv <= cv_ + 2; ++dv) {
      for (int du = cu - 2; du <= cu + 2; ++du) {
        const double sc = score(du, dv);
        if (sc > best) {
          best = sc;
          best_u = du;
          best_v = dv;
        }
      }
    }
    out.score = best;
    out.shift_px = Eigen::Vector2d(best_u, best_v);
    const CameraPipe& left = im.pipes[0];
    const auto ray = [&](const Eigen::Vector2d& p) {
      return Eigen::Vector3d((p.x() - left.camera.cx()) / left.camera.fx(),
                             (p.y() - left.camera.cy()) / left.camera.fy(), 1.0)
          .normalized();
    };
    Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
    R.linear() = Eigen::Quaterniond::FromTwoVectors(ray(centroid), ray(centroid + out.shift_px))
                     .toRotationMatrix();
    out.T_cam_obj = R * T_cam_obj;
    out.ok = true;
  } catch (const std::exception& e) {
    out.message = e.what();
  }
  return out;
}

const TrackDiagnostics& ModelTracker::diagnostics() const { return impl_->diag; }
std::optional<Eigen::Isometry3d> ModelTracker::lastGoodPose() const { return impl_->last_good; }

}  // namespace linework::vision
