// Stereo cloud (OpenCV SGBM) and model-to-cloud registration (PCL voxel grid, outlier
// removal and k-d tree; degeneracy-aware point-to-plane ICP): see cloud_registration.hpp.
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

#include <linework/calibration/rectification.hpp>
#include <linework/models/pose.hpp>
#include <linework/vision/cloud_registration.hpp>

namespace linework::vision {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool rigidPose(const Eigen::Isometry3d& T) {
  return T.matrix().allFinite() && models::isRotation(T.linear(), 1e-6);
}

std::string fmt(const char* format, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, a);
  return buf;
}

// ---------------------------------------------------------------------------------------
// Stereo cloud

StereoCloud cloudFromRectifier(const calibration::StereoRectifier& rectifier,
                               const models::StereoFrame& frame,
                               const StereoCloudOptions& options) {
  const auto t0 = Clock::now();
  StereoCloud out;
  std::string why;
  if (!options.isValid(&why)) {
    out.message = why;
    return out;
  }
  models::Image left_rect, right_rect;
  if (!rectifier.rectify(frame.left, frame.right, left_rect, right_rect, &why)) {
    out.message = "stereo cloud: " + why;
    return out;
  }
  const calibration::StereoRectification& rect = rectifier.rectification();
  const double f = rect.P1(0, 0), cx = rect.P1(0, 2), cy = rect.P1(1, 2);
  const double b = -rect.P2(0, 3) / rect.P2(0, 0);
  out.focal_px = f;
  out.baseline_m = b;
  if (!(f > 0) || !(b > 0)) {
    out.message = "stereo cloud: the rectified pair has no positive baseline along +x";
    return out;
  }
  const auto gray = [](const models::Image& image) {
    cv::Mat m(image.height, image.width, CV_8UC(image.channels),
              const_cast<std::uint8_t*>(image.data.data()));
    if (image.channels == 1) return m.clone();
    cv::Mat g;
    cv::cvtColor(m, g, cv::COLOR_RGB2GRAY);
    return g;
  };
  const cv::Mat L = gray(left_rect), R = gray(right_rect);

  // The search starts at disparity 0 (infinity) unless told otherwise: a background beyond
  // max_depth_m must get ITS disparity, not one of the range forced on it, so that the
  // jump at an occluding edge is seen (and eroded) instead of smoothed over.
  const int d_lo = options.search_to_infinity
                       ? 0
                       : std::max(0, static_cast<int>(std::floor(f * b / options.max_depth_m)));
  const int d_hi = static_cast<int>(std::ceil(f * b / options.min_depth_m));
  int num = ((d_hi - d_lo + 1 + 15) / 16) * 16;
  num = std::min(num, ((L.cols - options.block_size_px) / 16) * 16);
  if (num < 16 || d_lo >= L.cols) {
    out.message = "stereo cloud: the depth range [" + fmt("%.3g", options.min_depth_m) + ", " +
                  fmt("%.3g", options.max_depth_m) + "] m needs disparities beyond the image";
    return out;
  }
  out.min_disparity_px = d_lo;
  out.num_disparities_px = num;
  const int bs = options.block_size_px;
  auto sgbm = cv::StereoSGBM::create(
      d_lo, num, bs, 8 * bs * bs, 32 * bs * bs, options.disp12_max_diff_px, options.pre_filter_cap,
      options.uniqueness_ratio_pct, options.speckle_window_px, options.speckle_range_px,
      options.full_dp ? cv::StereoSGBM::MODE_HH : cv::StereoSGBM::MODE_SGBM);
  // SGBM leaves the first d_lo + num columns without a disparity (their whole search range
  // is not in the right image); pad both images on the left so that only the columns
  // whose TRUE match is outside the right image (u < d) go without.
  const int pad = d_lo + num;
  cv::Mat Lp, Rp, disp_padded;
  cv::copyMakeBorder(L, Lp, 0, 0, pad, 0, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::copyMakeBorder(R, Rp, 0, 0, pad, 0, cv::BORDER_CONSTANT, cv::Scalar(0));
  sgbm->compute(Lp, Rp, disp_padded);  // CV_16S, 1/16 px; invalid = (d_lo - 1) * 16
  cv::Mat disp16 = disp_padded(cv::Rect(pad, 0, L.cols, L.rows)).clone();
  // Texture: SGBM measures disparity only where the intensity varies along the rows; in
  // flat regions its smoothness term fills in a disparity from the nearest structure
  // (e.g. the near object's disparity spread onto a flat background). Mean |dI/du| over
  // the block, grey levels per pixel.
  cv::Mat texture;
  if (options.min_texture > 0) {
    cv::Mat gx;
    cv::Sobel(L, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
    gx = cv::abs(gx);
    cv::boxFilter(gx, texture, CV_32F, cv::Size(bs, bs));
  }

  // Invalid pixels and disparity jumps, grown by edge_erode_px.
  const int invalid_below = d_lo * 16;
  cv::Mat bad(disp16.size(), CV_8U, cv::Scalar(0));
  // A jump: the disparity changes by more than jump_px over jump_window_px pixels (SGBM's
  // smoothness term turns an occluding edge into a ramp of 1 px steps, so neighbours alone
  // do not show it).
  const int jump16 = static_cast<int>(std::lround(options.jump_px * 16));
  const int w = options.jump_window_px;
  for (int v = 0; v < disp16.rows; ++v) {
    const short* row = disp16.ptr<short>(v);
    const short* next = v + w < disp16.rows ? disp16.ptr<short>(v + w) : nullptr;
    std::uint8_t* brow = bad.ptr<std::uint8_t>(v);
    for (int u = 0; u < disp16.cols; ++u) {
      if (row[u] < invalid_below) {
        brow[u] = 255;
        continue;
      }
      ++out.valid_pixels;
      if (u + w < disp16.cols && row[u + w] >= invalid_below &&
          std::abs(row[u + w] - row[u]) > jump16) {
        for (int k = 0; k <= w; ++k) brow[u + k] = 255;
      }
      if (next && next[u] >= invalid_below && std::abs(next[u] - row[u]) > jump16) {
        for (int k = 0; k <= w; ++k) bad.ptr<std::uint8_t>(v + k)[u] = 255;
      }
    }
  }
  if (options.edge_erode_px > 0) {
    const int k = 2 * options.edge_erode_px + 1;
    cv::dilate(bad, bad, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
  }
  const Eigen::Matrix3d R_left_rect = rect.R1.transpose();
  const int s = options.stride_px;
  for (int v = 0; v < disp16.rows; v += s) {
    const short* row = disp16.ptr<short>(v);
    const std::uint8_t* brow = bad.ptr<std::uint8_t>(v);
    const float* trow = texture.empty() ? nullptr : texture.ptr<float>(v);
    for (int u = 0; u < disp16.cols; u += s) {
      if (row[u] < invalid_below) continue;
      if (brow[u]) {
        ++out.eroded_pixels;
        continue;
      }
      if (trow && trow[u] < options.min_texture) {
        ++out.textureless_pixels;
        continue;
      }
      const double d = row[u] / 16.0;
      if (!(d > 0)) {
        ++out.range_pixels;
        continue;
      }
      const double z = f * b / d;
      if (z < options.min_depth_m || z > options.max_depth_m) {
        ++out.range_pixels;
        continue;
      }
      const Eigen::Vector3d p_rect((u - cx) * z / f, (v - cy) * z / f, z);
      out.points_left_m.push_back(R_left_rect * p_rect);
      out.rectified_px.emplace_back(static_cast<float>(u), static_cast<float>(v));
      out.disparity_px.push_back(static_cast<float>(d));
      out.texture.push_back(trow ? trow[u] : 0.0f);
    }
  }
  out.points = static_cast<int>(out.points_left_m.size());
  out.ok = true;
  out.message = "ok";
  out.elapsed_ms = msSince(t0);
  return out;
}

// ---------------------------------------------------------------------------------------
// Model surface

void samplePolygon(const std::vector<Eigen::Vector3d>& poly, double step, SurfaceSamples& out) {
  if (poly.size() < 3) return;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();  // Newell
  for (std::size_t k = 0; k < poly.size(); ++k) n += poly[k].cross(poly[(k + 1) % poly.size()]);
  if (n.norm() < 1e-12) return;
  n.normalize();
  // In-plane axes: along the longest edge, and n x that.
  Eigen::Vector3d ax = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Eigen::Vector3d e = poly[(k + 1) % poly.size()] - poly[k];
    if (e.squaredNorm() > ax.squaredNorm()) ax = e;
  }
  ax = (ax - n * n.dot(ax)).normalized();
  const Eigen::Vector3d ay = n.cross(ax);
  const Eigen::Vector3d o = poly[0];
  std::vector<Eigen::Vector2d> p2;
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& p : poly) {
    const Eigen::Vector2d q((p - o).dot(ax), (p - o).dot(ay));
    p2.push_back(q);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const auto inside = [&](const Eigen::Vector2d& q) {  // even-odd rule
    bool in = false;
    for (std::size_t i = 0, j = p2.size() - 1; i < p2.size(); j = i++) {
      if ((p2[i].y() > q.y()) != (p2[j].y() > q.y()) &&
          q.x() <
              (p2[j].x() - p2[i].x()) * (q.y() - p2[i].y()) / (p2[j].y() - p2[i].y()) + p2[i].x()) {
        in = !in;
      }
    }
    return in;
  };
  // Grid centred in the bounding rectangle (a face narrower than the step still gets a row).
  const int nx = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / step)));
  const int ny = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / step)));
  const double sx = (hi.x() - lo.x()) / nx, sy = (hi.y() - lo.y()) / ny;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const Eigen::Vector2d q(lo.x() + (i + 0.5) * sx, lo.y() + (j + 0.5) * sy);
      if (!inside(q)) continue;
      out.points_m.push_back(o + q.x() * ax + q.y() * ay);
      out.normals.push_back(n);
    }
  }
}

// ---------------------------------------------------------------------------------------
// Registration internals

struct Visible {
  std::vector<Eigen::Vector3d> points_cam, normals_cam;
  std::vector<Eigen::Vector3d> points_obj;
  bool any_in_front = false;
};

Visible visibleSamples(const SurfaceSamples& model, const models::PinholeCamera& camera,
                       const Eigen::Isometry3d& T_cam_obj, const CloudRegistrationOptions& o) {
  Visible v;
  const double cos_max = std::cos(o.max_view_angle_deg * M_PI / 180.0);
  struct Cand {
    Eigen::Vector3d p, n;
    std::size_t index;
    long long cell;
  };
  std::vector<Cand> cands;
  std::unordered_map<long long, double> zbuf;
  const double cell = o.zbuffer_cell_px;
  for (std::size_t i = 0; i < model.points_m.size(); ++i) {
    const Eigen::Vector3d p = T_cam_obj * model.points_m[i];
    if (p.z() > 0) v.any_in_front = true;
    if (p.z() <= 0.05) continue;
    const Eigen::Vector3d n = T_cam_obj.linear() * model.normals[i];
    if (n.dot(p) > -cos_max * p.norm()) continue;  // back face or grazing
    const auto px = camera.project(p);
    if (!px || !camera.inImage(*px)) continue;
    const long long cu = static_cast<long long>(std::floor((px->x() + 0.5) / cell));
    const long long cv = static_cast<long long>(std::floor((px->y() + 0.5) / cell));
    const long long key = cv * 100000 + cu;
    auto [it, inserted] = zbuf.emplace(key, p.z());
    if (!inserted) it->second = std::min(it->second, p.z());
    cands.push_back({p, n, i, key});
  }
  for (const Cand& c : cands) {
    if (c.p.z() > zbuf[c.cell] + o.zbuffer_tolerance_m) continue;
    v.points_cam.push_back(c.p);
    v.normals_cam.push_back(c.n);
    v.points_obj.push_back(model.points_m[c.index]);
  }
  return v;
}

struct Match {
  Eigen::Vector3d p, q, n;
};

// One linearisation (see the header, "Registration" 2-3).
struct Linearised {
  int matches = 0;
  double rmse = 0;
  double lever = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 1> eigenvalues = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> eigenvectors = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix<double, 6, 1> step = Eigen::Matrix<double, 6, 1>::Zero();  // [v; L w]
  int constrained = 0;
};

// `fixed`: directions [t; r] (camera frame, about the centroid) the step must not move
// along (the degenerate directions found by a first pass), whatever this linearisation says.
Linearised linearise(const std::vector<Match>& m, const CloudRegistrationOptions& o,
                     const std::vector<Eigen::Matrix<double, 6, 1>>& fixed = {}) {
  Linearised lin;
  lin.matches = static_cast<int>(m.size());
  if (m.empty()) return lin;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Match& x : m) c += x.p;
  c /= static_cast<double>(m.size());
  double l2 = 0;
  for (const Match& x : m) l2 += (x.p - c).squaredNorm();
  const double L = std::max(1e-3, std::sqrt(l2 / m.size()));
  lin.centroid = c;
  lin.lever = L;
  std::vector<double> r(m.size()), a(m.size());
  for (std::size_t i = 0; i < m.size(); ++i) {
    r[i] = m[i].n.dot(m[i].p - m[i].q);
    a[i] = std::abs(r[i]);
  }
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  const double s = std::max(o.sigma_floor_m, 1.4826 * a[a.size() / 2]);
  const double k = (o.tukey ? 4.685 : 1.345) * s;
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  double sw = 0, swr = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    const double u = std::abs(r[i]) / k;
    const double w = o.tukey ? (u < 1 ? (1 - u * u) * (1 - u * u) : 0.0) : (u <= 1 ? 1.0 : 1 / u);
    if (w <= 0) continue;
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = m[i].n;
    J.tail<3>() = (m[i].p - c).cross(m[i].n) / L;
    H.noalias() += w * J * J.transpose();
    g.noalias() += w * r[i] * J;
    sw += w;
    swr += w * r[i] * r[i];
  }
  H /= sw;
  g /= sw;
  lin.rmse = std::sqrt(swr / sw);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(H);
  lin.eigenvalues = eig.eigenvalues();
  lin.eigenvectors = eig.eigenvectors();
  for (int j = 0; j < 6; ++j) {
    if (lin.eigenvalues(j) < o.min_eigenvalue) continue;
    ++lin.constrained;
    if (!fixed.empty()) continue;
    const Eigen::Matrix<double, 6, 1> vj = lin.eigenvectors.col(j);
    lin.step += vj * (vj.dot(-g) / lin.eigenvalues(j));
  }
  if (!fixed.empty()) {
    // The same solution remapping on the complement Q of the fixed directions: x = Q y,
    // (Q^T H Q) y = -Q^T g over its constrained eigen-directions.
    const int k = static_cast<int>(fixed.size());
    Eigen::MatrixXd F(6, k);
    for (int j = 0; j < k; ++j) {
      Eigen::Matrix<double, 6, 1> d = fixed[j];
      d.tail<3>() *= L;  // to the scaled coordinates
      F.col(j) = d.normalized();
    }
    const Eigen::MatrixXd Qfull = Eigen::HouseholderQR<Eigen::MatrixXd>(F).householderQ();
    const Eigen::MatrixXd Q = Qfull.rightCols(6 - k);
    const Eigen::MatrixXd Hr = Q.transpose() * H * Q;
    const Eigen::VectorXd gr = Q.transpose() * g;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> er(Hr);
    Eigen::VectorXd y = Eigen::VectorXd::Zero(6 - k);
    for (int j = 0; j < 6 - k; ++j) {
      if (er.eigenvalues()(j) < o.min_eigenvalue) continue;
      const Eigen::VectorXd vj = er.eigenvectors().col(j);
      y += vj * (vj.dot(-gr) / er.eigenvalues()(j));
    }
    lin.step = Q * y;
  }
  return lin;
}

Eigen::Isometry3d applyStep(const Linearised& lin) {
  const Eigen::Vector3d v = lin.step.head<3>();
  const Eigen::Vector3d w = lin.step.tail<3>() / lin.lever;
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  D.linear() = models::fromRotationVector(Eigen::Vector3d::Zero(), w).linear();
  D.translation() = lin.centroid + v - D.linear() * lin.centroid;
  return D;
}

StereoRegistrationResult registerStereo(const calibration::StereoRectifier& rectifier,
                                        const models::StereoFrame& frame,
                                        const SurfaceSamples& model,
                                        const Eigen::Isometry3d& T_left_obj_prior,
                                        const StereoRegistrationOptions& options,
                                        bool keep_points) {
  StereoRegistrationResult out;
  CloudRegistrationSummary& S = out.summary;
  S.T_cam_obj = T_left_obj_prior;
  std::string why;
  if (!options.registration.isValid(&why)) {
    S.message = why;
    return out;
  }
  if (!rigidPose(T_left_obj_prior)) {
    S.message = "the prior is not a rigid transform";
    return out;
  }
  const models::PinholeCamera& camera = rectifier.rig().left;
  const Visible vis = visibleSamples(model, camera, T_left_obj_prior, options.registration);
  if (vis.points_cam.empty()) {
    if (!vis.any_in_front) {
      S.message = "the prior puts the model behind the camera";
    } else {
      S.status = CloudRegistrationStatus::kTooFewPoints;
      S.message = "no model surface faces the camera inside the image at the prior";
    }
    return out;
  }
  double zmin = 1e300, zmax = 0;
  for (const auto& p : vis.points_cam) {
    zmin = std::min(zmin, p.z());
    zmax = std::max(zmax, p.z());
  }
  StereoCloudOptions copt = options.cloud;
  copt.min_depth_m = std::max(0.1, zmin - options.depth_margin_m);
  copt.max_depth_m = zmax + options.depth_margin_m;
  out.cloud = cloudFromRectifier(rectifier, frame, copt);
  if (!out.cloud.ok) {
    S.message = out.cloud.message;
    return out;
  }
  S = registerModelToCloud(model, camera, T_left_obj_prior, out.cloud.points_left_m,
                           options.registration);
  S.elapsed_ms += out.cloud.elapsed_ms;
  if (!keep_points) {
    out.cloud.points_left_m = {};
    out.cloud.rectified_px = {};
    out.cloud.disparity_px = {};
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Public: options, reports

bool StereoCloudOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& text) {
    if (why) *why = "StereoCloudOptions: " + text;
    return false;
  };
  if (!(min_depth_m > 0 && min_depth_m < max_depth_m && std::isfinite(max_depth_m)))
    return fail("need 0 < min_depth_m < max_depth_m (finite)");
  if (block_size_px < 1 || block_size_px > 11 || block_size_px % 2 == 0)
    return fail("block_size_px must be odd in [1, 11]");
  if (uniqueness_ratio_pct < 0 || uniqueness_ratio_pct > 100)
    return fail("uniqueness_ratio_pct must be in [0, 100]");
  if (speckle_window_px < 0 || speckle_range_px < 0)
    return fail("speckle_window_px and speckle_range_px must be >= 0");
  if (pre_filter_cap < 1 || pre_filter_cap > 63) return fail("pre_filter_cap must be in [1, 63]");
  if (edge_erode_px < 0) return fail("edge_erode_px must be >= 0");
  if (!(jump_px > 0) || jump_window_px < 1)
    return fail("jump_px must be > 0 and jump_window_px >= 1");
  if (stride_px < 1) return fail("stride_px must be >= 1");
  if (!(min_texture >= 0)) return fail("min_texture must be >= 0");
  return true;
}

std::string StereoCloud::report() const {
  if (!ok) return "stereo cloud: none (" + message + ")";
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "stereo cloud: %d points (valid %d, eroded %d, textureless %d, out of range %d), d "
                "in [%d, %d) px, %.0f ms",
                points, valid_pixels, eroded_pixels, textureless_pixels, range_pixels,
                min_disparity_px, min_disparity_px + num_disparities_px, elapsed_ms);
  return buf;
}

StereoCloud stereoCloud(const models::StereoRig& rig, const models::StereoFrame& frame,
                        const StereoCloudOptions& options) {
  try {
    const calibration::StereoRectifier rectifier(rig);
    return cloudFromRectifier(rectifier, frame, options);
  } catch (const std::exception& e) {
    StereoCloud out;
    out.message = std::string("stereo cloud: ") + e.what();
    return out;
  }
}

std::vector<Eigen::Vector3d> depthCloud(const models::PinholeCamera& camera,
                                        const models::DepthImage& depth, int stride_px) {
  std::vector<Eigen::Vector3d> out;
  if (stride_px < 1 || depth.width != camera.width() || depth.height != camera.height() ||
      depth.depth_m.size() != static_cast<std::size_t>(depth.width) * depth.height) {
    return out;
  }
  for (int v = 0; v < depth.height; v += stride_px) {
    for (int u = 0; u < depth.width; u += stride_px) {
      const double z = depth.depth_m[static_cast<std::size_t>(v) * depth.width + u];
      if (!(z > 0) || !std::isfinite(z)) continue;
      const models::Undistorted x = camera.undistort(Eigen::Vector2d(u, v));
      if (!x.summary.converged()) continue;
      out.emplace_back(z * x.normalized.x(), z * x.normalized.y(), z);
    }
  }
  return out;
}

SurfaceSamples sampleSurface(const models::CaoModel& cao, double step_m) {
  if (!(step_m > 0) || !std::isfinite(step_m)) {
    throw std::invalid_argument("sampleSurface: step_m must be finite and > 0");
  }
  SurfaceSamples out;
  for (const auto& f : cao.faces_from_points) {
    std::vector<Eigen::Vector3d> poly;
    for (int i : f.indices) poly.push_back(cao.points_m.at(i));
    samplePolygon(poly, step_m, out);
  }
  for (const auto& f : cao.faces_from_lines) {
    std::vector<Eigen::Vector3d> poly;
    for (int l : f.indices) poly.push_back(cao.points_m.at(cao.lines.at(l).a));
    samplePolygon(poly, step_m, out);
  }
  for (const auto& cy : cao.cylinders) {
    const Eigen::Vector3d a = cao.points_m.at(cy.axis_a), b = cao.points_m.at(cy.axis_b);
    const double len = (b - a).norm();
    if (len < 1e-9 || !(cy.radius_m > 0)) continue;
    const Eigen::Vector3d axis = (b - a) / len;
    const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
    const int rings = std::max(1, static_cast<int>(std::ceil(len / step_m)));
    const int around = std::max(8, static_cast<int>(std::ceil(2 * M_PI * cy.radius_m / step_m)));
    for (int i = 0; i < rings; ++i) {
      const Eigen::Vector3d c = a + axis * (len * (i + 0.5) / rings);
      for (int k = 0; k < around; ++k) {
        const double t = 2 * M_PI * k / around;
        const Eigen::Vector3d radial = std::cos(t) * u + std::sin(t) * v;
        out.points_m.push_back(c + cy.radius_m * radial);
        out.normals.push_back(radial);
      }
    }
  }
  return out;
}

SurfaceSamples sampleSurface(const models::Mesh& mesh, double step_m) {
  return sampleSurface(models::toCao(mesh), step_m);
}

std::string_view toString(CloudRegistrationStatus status) {
  switch (status) {
    case CloudRegistrationStatus::kOk:
      return "ok";
    case CloudRegistrationStatus::kInvalidInput:
      return "invalid_input";
    case CloudRegistrationStatus::kTooFewPoints:
      return "too_few_points";
    case CloudRegistrationStatus::kDegenerate:
      return "degenerate";
    case CloudRegistrationStatus::kNotConverged:
      return "not_converged";
    case CloudRegistrationStatus::kRejected:
      return "rejected";
  }
  return "unknown";
}

bool CloudRegistrationOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& text) {
    if (why) *why = "CloudRegistrationOptions: " + text;
    return false;
  };
  if (!(sample_step_m > 0)) return fail("sample_step_m must be > 0");
  if (!(max_view_angle_deg > 0 && max_view_angle_deg < 90))
    return fail("max_view_angle_deg must be in (0, 90)");
  if (!(zbuffer_cell_px >= 1) || !(zbuffer_tolerance_m > 0))
    return fail("zbuffer_cell_px must be >= 1 and zbuffer_tolerance_m > 0");
  if (!(silhouette_margin_px >= 0)) return fail("silhouette_margin_px must be >= 0");
  if (!(crop_margin_m >= 0) || !(voxel_m >= 0))
    return fail("crop_margin_m and voxel_m must be >= 0");
  if (outlier_neighbours < 0 || !(outlier_sigma > 0))
    return fail("outlier_neighbours must be >= 0 and outlier_sigma > 0");
  if (max_correspondence_m.empty()) return fail("max_correspondence_m needs at least one stage");
  for (double d : max_correspondence_m)
    if (!(d > 0)) return fail("max_correspondence_m must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(converged_translation_m > 0) || !(converged_rotation_deg > 0))
    return fail("converged_* must be > 0");
  if (!(sigma_floor_m > 0)) return fail("sigma_floor_m must be > 0");
  if (!(min_eigenvalue > 0 && min_eigenvalue < 1)) return fail("min_eigenvalue must be in (0, 1)");
  if (min_constrained < 0 || min_constrained > 6) return fail("min_constrained must be in [0, 6]");
  if (min_points < 6) return fail("min_points must be >= 6");
  if (!(max_rmse_m > 0)) return fail("max_rmse_m must be > 0");
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction <= 1))
    return fail("min_inlier_fraction must be in [0, 1]");
  if (!(max_prior_translation_m > 0) || !(max_prior_rotation_deg > 0))
    return fail("max_prior_* must be > 0");
  return true;
}

std::string CloudRegistrationSummary::report() const {
  char buf[512];
  std::string degenerate;
  for (const auto& d : degenerate_directions_obj) {
    // Name the direction by its larger part: a translation or a rotation axis.
    const bool is_t = d.head<3>().norm() >= d.tail<3>().norm();
    const Eigen::Vector3d a = (is_t ? d.head<3>() : d.tail<3>()).normalized();
    char one[80];
    std::snprintf(one, sizeof one, "%s%s(%.2f %.2f %.2f)", degenerate.empty() ? "" : ", ",
                  is_t ? "t" : "r", a.x(), a.y(), a.z());
    degenerate += one;
  }
  std::snprintf(buf, sizeof buf,
                "cloud registration %s: %d of %d points matched (%.2f), rmse %.1f mm, %d "
                "iterations%s, %d/6 constrained%s%s%s, %.1f mm / %.2f deg from the prior, %.0f ms",
                std::string(toString(status)).c_str(), inliers, cropped_points, inlier_fraction,
                rmse_m * 1e3, iterations, converged ? "" : " (not converged)", constrained,
                degenerate.empty() ? "" : " (prior kept along ", degenerate.c_str(),
                degenerate.empty() ? "" : ", object frame)", prior_offset_m * 1e3, prior_offset_deg,
                elapsed_ms);
  std::string line = buf;
  if (status != CloudRegistrationStatus::kOk) line += ": " + message;
  return line;
}

// ---------------------------------------------------------------------------------------
// Public: registration

CloudRegistrationSummary registerModelToCloud(const SurfaceSamples& model_obj,
                                              const models::PinholeCamera& camera,
                                              const Eigen::Isometry3d& T_cam_obj_prior,
                                              const std::vector<Eigen::Vector3d>& cloud_cam_m,
                                              const CloudRegistrationOptions& o) {
  const auto t0 = Clock::now();
  CloudRegistrationSummary S;
  S.T_cam_obj = T_cam_obj_prior;
  S.cloud_points = static_cast<int>(cloud_cam_m.size());
  const auto finish = [&](CloudRegistrationStatus status, std::string message) {
    S.status = status;
    S.message = std::move(message);
    S.prior_offset_m = (S.T_cam_obj.translation() - T_cam_obj_prior.translation()).norm();
    S.prior_offset_deg =
        models::rotationDistance(S.T_cam_obj.linear(), T_cam_obj_prior.linear()) * 180 / M_PI;
    S.elapsed_ms = msSince(t0);
    return S;
  };
  try {
    std::string why;
    if (!o.isValid(&why)) return finish(CloudRegistrationStatus::kInvalidInput, why);
    if (!rigidPose(T_cam_obj_prior))
      return finish(CloudRegistrationStatus::kInvalidInput, "the prior is not a rigid transform");
    if (model_obj.points_m.size() != model_obj.normals.size() || model_obj.points_m.empty())
      return finish(CloudRegistrationStatus::kInvalidInput,
                    "the model has no surface samples (or normals and points differ in number)");

    // Visible model at the prior, and the crop box in the object frame.
    const Visible vis = visibleSamples(model_obj, camera, T_cam_obj_prior, o);
    S.model_samples = static_cast<int>(vis.points_cam.size());
    if (vis.points_cam.empty()) {
      if (!vis.any_in_front)
        return finish(CloudRegistrationStatus::kInvalidInput,
                      "the prior puts the model behind the camera");
      return finish(CloudRegistrationStatus::kTooFewPoints,
                    "no model surface faces the camera inside the image at the prior");
    }
    Eigen::Vector3d lo = vis.points_obj[0], hi = vis.points_obj[0];
    for (const auto& p : vis.points_obj) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    lo.array() -= o.crop_margin_m;
    hi.array() += o.crop_margin_m;
    const Eigen::Isometry3d T_obj_cam = T_cam_obj_prior.inverse();
    // The model's silhouette at the prior, grown by silhouette_margin_px.
    cv::Mat mask;
    if (o.silhouette_margin_px > 0) {
      mask = cv::Mat(camera.height(), camera.width(), CV_8U, cv::Scalar(0));
      for (const auto& p : vis.points_cam) {
        const auto px = camera.project(p);
        if (!px) continue;
        const int u = static_cast<int>(std::lround(px->x())),
                  v = static_cast<int>(std::lround(px->y()));
        if (u >= 0 && v >= 0 && u < mask.cols && v < mask.rows) mask.at<std::uint8_t>(v, u) = 255;
      }
      const int k = 2 * static_cast<int>(std::ceil(o.silhouette_margin_px)) + 1;
      cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
    }
    pcl::PointCloud<pcl::PointXYZ>::Ptr cropped(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : cloud_cam_m) {
      if (!p.allFinite()) continue;
      const Eigen::Vector3d q = T_obj_cam * p;
      if ((q.array() < lo.array()).any() || (q.array() > hi.array()).any()) continue;
      if (!mask.empty()) {
        const auto px = camera.project(p);
        if (!px) continue;
        const int u = static_cast<int>(std::lround(px->x())),
                  v = static_cast<int>(std::lround(px->y()));
        if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows || !mask.at<std::uint8_t>(v, u))
          continue;
      }
      cropped->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                       static_cast<float>(p.z())));
    }
    if (o.voxel_m > 0 && !cropped->empty()) {
      pcl::VoxelGrid<pcl::PointXYZ> grid;
      grid.setInputCloud(cropped);
      const float leaf = static_cast<float>(o.voxel_m);
      grid.setLeafSize(leaf, leaf, leaf);
      pcl::PointCloud<pcl::PointXYZ>::Ptr filtered(new pcl::PointCloud<pcl::PointXYZ>);
      grid.filter(*filtered);
      cropped = filtered;
    }
    if (o.outlier_neighbours > 0 && static_cast<int>(cropped->size()) > o.outlier_neighbours) {
      pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
      sor.setInputCloud(cropped);
      sor.setMeanK(o.outlier_neighbours);
      sor.setStddevMulThresh(o.outlier_sigma);
      pcl::PointCloud<pcl::PointXYZ>::Ptr filtered(new pcl::PointCloud<pcl::PointXYZ>);
      sor.filter(*filtered);
      cropped = filtered;
    }
    S.cropped_points = static_cast<int>(cropped->size());
    if (S.cropped_points < o.min_points) {
      return finish(CloudRegistrationStatus::kTooFewPoints,
                    "the cloud has " + std::to_string(S.cropped_points) +
                        " points near the model at the prior (need " +
                        std::to_string(o.min_points) + ")");
    }

    // The model at the prior, searched for each cloud point.
    pcl::PointCloud<pcl::PointXYZ>::Ptr model_cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : vis.points_cam) {
      model_cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                           static_cast<float>(p.z())));
    }
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(model_cloud);
    std::vector<Eigen::Vector3d> cloud(cropped->size());
    for (std::size_t i = 0; i < cropped->size(); ++i)
      cloud[i] = (*cropped)[i].getVector3fMap().cast<double>();

    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // moves the cloud onto the model
    std::vector<Eigen::Matrix<double, 6, 1>> fixed;       // second pass: kept directions
    std::vector<Match> matches;
    std::vector<int> index(1);
    std::vector<float> d2(1);
    const auto match = [&](double dmax) {
      matches.clear();
      const double dmax2 = dmax * dmax;
      for (const auto& p0 : cloud) {
        const Eigen::Vector3d p = T * p0;
        const pcl::PointXYZ query(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                  static_cast<float>(p.z()));
        if (tree.nearestKSearch(query, 1, index, d2) < 1 || d2[0] > dmax2) continue;
        matches.push_back({p, vis.points_cam[index[0]], vis.normals_cam[index[0]]});
      }
    };
    const double conv_rot = o.converged_rotation_deg * M_PI / 180;
    Linearised lin;
    bool stage_converged = false;
    int too_few = -1;
    double too_few_at = 0;
    // One pass of all stages from the prior; false when the matches ran out.
    const auto pass = [&]() {
      T = Eigen::Isometry3d::Identity();
      for (double dmax : o.max_correspondence_m) {
        stage_converged = false;
        for (int it = 0; it < o.max_iterations; ++it) {
          match(dmax);
          if (static_cast<int>(matches.size()) < o.min_points) {
            too_few = static_cast<int>(matches.size());
            too_few_at = dmax;
            return false;
          }
          lin = linearise(matches, o, fixed);
          ++S.iterations;
          T = applyStep(lin) * T;
          if (lin.step.head<3>().norm() < o.converged_translation_m &&
              lin.step.tail<3>().norm() / lin.lever < conv_rot) {
            stage_converged = true;
            break;
          }
        }
      }
      return true;
    };
    // Pass 1 finds the degenerate directions at the result (with the tight correspondences
    // of the last stage); the early, wide stages may have moved along them on the strength
    // of outliers, so when there are any, pass 2 starts again from the prior with them
    // fixed in every iteration.
    bool ran = pass();
    if (ran) {
      match(o.max_correspondence_m.back());
      lin = linearise(matches, o);
      for (int j = 0; j < 6; ++j) {
        if (lin.eigenvalues(j) >= o.min_eigenvalue) continue;
        Eigen::Matrix<double, 6, 1> d = lin.eigenvectors.col(j);
        d.tail<3>() /= lin.lever;  // to [t; r]
        fixed.push_back(d);
      }
      if (!fixed.empty()) ran = pass();
    }
    if (!ran) {
      S.inliers = too_few;
      S.T_cam_obj = T.inverse() * T_cam_obj_prior;
      return finish(CloudRegistrationStatus::kTooFewPoints,
                    "only " + std::to_string(too_few) + " cloud points within " +
                        fmt("%.0f", too_few_at * 1e3) + " mm of the model (need " +
                        std::to_string(o.min_points) + ")");
    }
    // The final state: matches, RMS and directions at the result.
    match(o.max_correspondence_m.back());
    lin = linearise(matches, o);
    S.converged = stage_converged;
    S.inliers = lin.matches;
    S.inlier_fraction = static_cast<double>(S.inliers) / S.cropped_points;
    S.rmse_m = lin.rmse;
    S.constrained = lin.constrained;
    S.eigenvalues = lin.eigenvalues;
    S.lever_m = lin.lever;
    const Eigen::Isometry3d T_cam_obj = T.inverse() * T_cam_obj_prior;
    const Eigen::Matrix3d R_obj_cam = T_cam_obj.linear().transpose();
    // The matches are of the cloud moved onto the model at the PRIOR: c is there.
    S.centroid_obj_m = T_cam_obj_prior.inverse() * lin.centroid;
    for (int j = 0; j < 6; ++j) {
      if (lin.eigenvalues(j) >= o.min_eigenvalue) continue;
      Eigen::Matrix<double, 6, 1> d;
      d.head<3>() = R_obj_cam * lin.eigenvectors.col(j).head<3>();
      d.tail<3>() = R_obj_cam * lin.eigenvectors.col(j).tail<3>();
      S.degenerate_directions_obj.push_back(d);
    }
    if (S.inliers < o.min_points) {
      S.T_cam_obj = T_cam_obj;
      return finish(CloudRegistrationStatus::kTooFewPoints,
                    "only " + std::to_string(S.inliers) + " cloud points match the model (need " +
                        std::to_string(o.min_points) + ")");
    }
    if (S.constrained < o.min_constrained) {
      return finish(CloudRegistrationStatus::kDegenerate,
                    "only " + std::to_string(S.constrained) +
                        " of 6 directions constrained (need " + std::to_string(o.min_constrained) +
                        "): the cloud does not fix the pose (a single plane fixes 3)");
    }
    S.T_cam_obj = T_cam_obj;
    if (!S.converged) {
      return finish(
          CloudRegistrationStatus::kNotConverged,
          "the last stage did not converge in " + std::to_string(o.max_iterations) + " iterations");
    }
    finish(CloudRegistrationStatus::kOk, "ok");
    if (S.rmse_m > o.max_rmse_m) {
      return finish(
          CloudRegistrationStatus::kRejected,
          "rmse " + fmt("%.1f", S.rmse_m * 1e3) + " mm > " + fmt("%.1f", o.max_rmse_m * 1e3));
    }
    if (S.inlier_fraction < o.min_inlier_fraction) {
      return finish(CloudRegistrationStatus::kRejected, "inlier fraction " +
                                                            fmt("%.2f", S.inlier_fraction) + " < " +
                                                            fmt("%.2f", o.min_inlier_fraction));
    }
    if (S.prior_offset_m > o.max_prior_translation_m ||
        S.prior_offset_deg > o.max_prior_rotation_deg) {
      return finish(CloudRegistrationStatus::kRejected,
                    "the pose is " + fmt("%.0f", S.prior_offset_m * 1e3) + " mm / " +
                        fmt("%.1f", S.prior_offset_deg) + " deg from the prior (bound " +
                        fmt("%.0f", o.max_prior_translation_m * 1e3) + " mm / " +
                        fmt("%.1f", o.max_prior_rotation_deg) + " deg)");
    }
    return S;
  } catch (const std::exception& e) {
    S.T_cam_obj = T_cam_obj_prior;
    return finish(CloudRegistrationStatus::kInvalidInput, std::string("exception: ") + e.what());
  }
}

StereoRegistrationResult registerModelToStereo(const models::StereoRig& rig,
                                               const models::StereoFrame& frame,
                                               const SurfaceSamples& model_obj,
                                               const Eigen::Isometry3d& T_left_obj_prior,
                                               const StereoRegistrationOptions& options,
                                               bool keep_points) {
  try {
    const calibration::StereoRectifier rectifier(rig);
    return registerStereo(rectifier, frame, model_obj, T_left_obj_prior, options, keep_points);
  } catch (const std::exception& e) {
    StereoRegistrationResult out;
    out.summary.T_cam_obj = T_left_obj_prior;
    out.summary.message = std::string("stereo registration: ") + e.what();
    return out;
  }
}

CloudInitResult initTrackerFromStereoCloud(ModelTracker& tracker, const models::StereoRig& rig,
                                           const models::StereoFrame& frame,
                                           const SurfaceSamples& model_obj,
                                           const Eigen::Isometry3d& T_left_obj_prior,
                                           const StereoRegistrationOptions& options) {
  CloudInitResult out;
  out.registration = registerModelToStereo(rig, frame, model_obj, T_left_obj_prior, options);
  if (out.registration.ok()) {
    out.pose = tracker.initFromPose(frame, out.registration.summary.T_cam_obj);
  } else {
    out.pose.object = tracker.objectName();
    out.pose.frame = "left_camera";
    out.pose.T_frame_obj = T_left_obj_prior;
    out.pose.status = TrackStatus::kLost;
    out.pose.stamp_s = frame.stamp_s;
  }
  return out;
}

StereoPosePrior stereoCloudPosePrior(
    const models::StereoRig& rig, SurfaceSamples model_obj,
    std::function<std::optional<Eigen::Isometry3d>(const std::optional<Eigen::Isometry3d>&)> coarse,
    StereoRegistrationOptions options, std::shared_ptr<CloudRegistrationSummary> last) {
  auto rectifier = std::make_shared<const calibration::StereoRectifier>(rig);
  auto model = std::make_shared<const SurfaceSamples>(std::move(model_obj));
  return
      [rectifier, model, coarse = std::move(coarse), options = std::move(options), last](
          const models::StereoFrame& frame,
          const std::optional<Eigen::Isometry3d>& last_good) -> std::optional<Eigen::Isometry3d> {
        const std::optional<Eigen::Isometry3d> start = coarse ? coarse(last_good) : last_good;
        if (!start) return std::nullopt;
        const StereoRegistrationResult r =
            registerStereo(*rectifier, frame, *model, *start, options, false);
        if (last) *last = r.summary;
        if (!r.ok()) return std::nullopt;
        return r.summary.T_cam_obj;
      };
}

}  // namespace linework::vision
