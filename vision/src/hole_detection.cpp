// Hole (rim ellipse) detection; see hole_detection.hpp for the method.
#include "linework/vision/hole_detection.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace linework::vision {

namespace {

Eigen::Matrix2d rotation(double angle) {
  Eigen::Matrix2d R;
  R << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  return R;
}

/// Parameters (cx, cy, a, b, angle).
using EllipseParams = Eigen::Matrix<double, 5, 1>;

EllipseParams toParams(const Ellipse& e) {
  EllipseParams p;
  p << e.centre_px.x(), e.centre_px.y(), e.semi_major_px, e.semi_minor_px, e.angle_rad;
  return p;
}

Ellipse fromParams(const EllipseParams& p) {
  Ellipse e;
  e.centre_px = p.head<2>();
  double a = std::abs(p(2)), b = std::abs(p(3)), angle = p(4);
  if (b > a) {
    std::swap(a, b);
    angle += M_PI / 2;
  }
  angle = std::remainder(angle, M_PI);  // in [-pi/2, pi/2]
  e.semi_major_px = a;
  e.semi_minor_px = b;
  e.angle_rad = angle;
  return e;
}

/// Sampson distance of x to the ellipse p: Q / |grad Q| with Q = (x'/a)^2 + (y'/b)^2 - 1
/// in the ellipse frame (a rotation, so |grad Q| is the same in pixels).
double sampson(const EllipseParams& p, const Eigen::Vector2d& x) {
  const double c = std::cos(p(4)), s = std::sin(p(4));
  const Eigen::Vector2d d = x - p.head<2>();
  const double xe = c * d.x() + s * d.y(), ye = -s * d.x() + c * d.y();
  const double ia2 = 1.0 / (p(2) * p(2)), ib2 = 1.0 / (p(3) * p(3));
  const double q = xe * xe * ia2 + ye * ye * ib2 - 1.0;
  const double g = 2.0 * std::hypot(xe * ia2, ye * ib2);
  return g > 1e-12 ? q / g : 0.0;
}

struct FitResult {
  EllipseParams params;
  Eigen::Matrix<double, 5, 5> JtJ = Eigen::Matrix<double, 5, 5>::Zero();
  double sum_sq = 0.0;
  bool ok = false;
};

/// Levenberg-damped Gauss-Newton on the Sampson distances (numeric Jacobian, central
/// differences of 1e-6 of the scale: truncation ~1e-12 relative, far below pixel noise).
FitResult fitEllipseSampson(const std::vector<Eigen::Vector2d>& pts, EllipseParams p,
                            int max_iterations = 30) {
  FitResult r;
  const int n = static_cast<int>(pts.size());
  if (n < 5) return r;
  const auto cost = [&](const EllipseParams& q) {
    double s = 0;
    for (const auto& x : pts) s += std::pow(sampson(q, x), 2);
    return s;
  };
  double lambda = 1e-3;
  double current = cost(p);
  Eigen::MatrixXd J(n, 5);
  Eigen::VectorXd d(n);
  for (int it = 0; it < max_iterations; ++it) {
    const double scale = std::max(1.0, std::abs(p(2)));
    for (int i = 0; i < n; ++i) d(i) = sampson(p, pts[i]);
    for (int k = 0; k < 5; ++k) {
      const double h = 1e-6 * (k == 4 ? 1.0 : scale);
      EllipseParams pp = p, pm = p;
      pp(k) += h;
      pm(k) -= h;
      for (int i = 0; i < n; ++i) J(i, k) = (sampson(pp, pts[i]) - sampson(pm, pts[i])) / (2 * h);
    }
    const Eigen::Matrix<double, 5, 5> A = J.transpose() * J;
    const Eigen::Matrix<double, 5, 1> g = J.transpose() * d;
    bool improved = false;
    for (int tries = 0; tries < 10; ++tries) {
      Eigen::Matrix<double, 5, 5> Ad = A;
      Ad.diagonal() += lambda * (A.diagonal().array() + 1e-9).matrix();
      const EllipseParams step = Ad.ldlt().solve(-g);
      if (!step.allFinite()) break;
      const EllipseParams candidate = p + step;
      const double c = cost(candidate);
      if (c <= current && std::abs(candidate(2)) > 0.3 && std::abs(candidate(3)) > 0.3) {
        const bool small = step.head<4>().norm() < 1e-9 * scale && std::abs(step(4)) < 1e-9;
        p = candidate;
        current = c;
        lambda = std::max(1e-9, lambda / 10);
        improved = true;
        if (small) it = max_iterations;
        break;
      }
      lambda *= 10;
    }
    if (!improved) break;
  }
  // Jacobian at the final estimate, for the covariance.
  const double scale = std::max(1.0, std::abs(p(2)));
  for (int k = 0; k < 5; ++k) {
    const double h = 1e-6 * (k == 4 ? 1.0 : scale);
    EllipseParams pp = p, pm = p;
    pp(k) += h;
    pm(k) -= h;
    for (int i = 0; i < n; ++i) J(i, k) = (sampson(pp, pts[i]) - sampson(pm, pts[i])) / (2 * h);
  }
  r.params = p;
  r.JtJ = J.transpose() * J;
  r.sum_sq = current;
  r.ok = p.allFinite() && std::abs(p(2)) > 0.3 && std::abs(p(3)) > 0.3;
  return r;
}

/// Algebraic start for a point set: OpenCV's AMS fit.
bool amsStart(const std::vector<Eigen::Vector2d>& pts, EllipseParams& p) {
  if (pts.size() < 6) return false;
  std::vector<cv::Point2f> cv_pts;
  for (const auto& x : pts)
    cv_pts.emplace_back(static_cast<float>(x.x()), static_cast<float>(x.y()));
  cv::RotatedRect rr;
  try {
    rr = cv::fitEllipseAMS(cv_pts);
  } catch (const cv::Exception&) {
    return false;
  }
  p << rr.center.x, rr.center.y, 0.5 * rr.size.width, 0.5 * rr.size.height, rr.angle * M_PI / 180.0;
  return p.allFinite() && p(2) > 0 && p(3) > 0;
}

/// Bilinear sample of a float image, clamped at the border.
double sample(const cv::Mat& img, double u, double v) {
  u = std::clamp(u, 0.0, img.cols - 1.000001);
  v = std::clamp(v, 0.0, img.rows - 1.000001);
  const int x = static_cast<int>(u), y = static_cast<int>(v);
  const double fx = u - x, fy = v - y;
  const float* r0 = img.ptr<float>(y);
  const float* r1 = img.ptr<float>(std::min(y + 1, img.rows - 1));
  const int x1 = std::min(x + 1, img.cols - 1);
  return (1 - fy) * ((1 - fx) * r0[x] + fx * r0[x1]) + fy * ((1 - fx) * r1[x] + fx * r1[x1]);
}

double derivative(const cv::Mat& img, const Eigen::Vector2d& p, const Eigen::Vector2d& n) {
  return sample(img, p.x() + 0.5 * n.x(), p.y() + 0.5 * n.y()) -
         sample(img, p.x() - 0.5 * n.x(), p.y() - 0.5 * n.y());
}

/// Median of the samples of `img` on the ring between scales s0 and s1 of `e` (e centred in
/// ROI coordinates): the face level around the hole.
double ringMedian(const cv::Mat& img, const Ellipse& e, double s0, double s1) {
  std::vector<double> values;
  for (double s = s0; s <= s1 + 1e-9; s += 0.25 * (s1 - s0)) {
    Ellipse r = e;
    r.semi_major_px *= s;
    r.semi_minor_px *= s;
    const int n = std::max(16, static_cast<int>(2 * M_PI * r.semi_major_px));
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d p = r.pointAt(2 * M_PI * k / n);
      if (p.x() < 0 || p.y() < 0 || p.x() > img.cols - 1 || p.y() > img.rows - 1) continue;
      values.push_back(sample(img, p.x(), p.y()));
    }
  }
  if (values.empty()) return 0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

HoleDetection refuse(HoleDetectionStatus status, std::string reason) {
  HoleDetection d;
  d.status = status;
  d.reason = std::move(reason);
  return d;
}

std::string num(double v, int decimals = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(decimals);
  s << v;
  return s.str();
}

}  // namespace

bool Ellipse::isFinite() const {
  return centre_px.allFinite() && std::isfinite(semi_major_px) && std::isfinite(semi_minor_px) &&
         std::isfinite(angle_rad) && semi_major_px > 0 && semi_minor_px > 0;
}

Eigen::Vector2d Ellipse::pointAt(double t) const {
  return centre_px + rotation(angle_rad) *
                         Eigen::Vector2d(semi_major_px * std::cos(t), semi_minor_px * std::sin(t));
}

Eigen::Vector2d Ellipse::normalAt(double t) const {
  const Eigen::Vector2d n_local(semi_minor_px * std::cos(t), semi_major_px * std::sin(t));
  return (rotation(angle_rad) * n_local).normalized();
}

Eigen::Matrix3d Ellipse::conic() const {
  // Q(x) = (x - c)^T R D R^T (x - c) - 1, D = diag(1/a^2, 1/b^2).
  const Eigen::Matrix2d R = rotation(angle_rad);
  const Eigen::Matrix2d A =
      R *
      Eigen::Vector2d(1 / (semi_major_px * semi_major_px), 1 / (semi_minor_px * semi_minor_px))
          .asDiagonal() *
      R.transpose();
  Eigen::Matrix3d C;
  C.topLeftCorner<2, 2>() = A;
  C.topRightCorner<2, 1>() = -A * centre_px;
  C.bottomLeftCorner<1, 2>() = (-A * centre_px).transpose();
  C(2, 2) = centre_px.dot(A * centre_px) - 1.0;
  return C;
}

CircleProjection projectCircle(const models::PinholeCamera& camera,
                               const Eigen::Vector3d& centre_cam, const Eigen::Vector3d& normal_cam,
                               double radius_m, int samples) {
  CircleProjection out;
  if (!centre_cam.allFinite() || !normal_cam.allFinite() || normal_cam.norm() < 1e-12 ||
      !(radius_m > 0) || samples < 6) {
    return out;
  }
  const Eigen::Vector3d n = normal_cam.normalized();
  Eigen::Vector3d e1 = n.unitOrthogonal();
  const Eigen::Vector3d e2 = n.cross(e1);
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < samples; ++k) {
    const double t = 2 * M_PI * k / samples;
    const auto px = camera.project(centre_cam + radius_m * (std::cos(t) * e1 + std::sin(t) * e2));
    if (!px) return out;
    pts.push_back(*px);
  }
  const auto c = camera.project(centre_cam);
  if (!c) return out;
  EllipseParams start;
  if (!amsStart(pts, start)) return out;
  const FitResult fit = fitEllipseSampson(pts, start, 50);
  if (!fit.ok) return out;
  out.ellipse = fromParams(fit.params);
  out.centre_px = *c;
  out.ok = true;
  return out;
}

bool HoleDetectionOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& m) {
    if (why) *why = "HoleDetectionOptions: " + m;
    return false;
  };
  if (!(blur_sigma_px >= 0 && blur_sigma_px <= 5)) return fail("blur_sigma_px must be in [0, 5]");
  if (!(search_radius_px >= 0 && search_radius_px <= 200))
    return fail("search_radius_px must be in [0, 200]");
  if (!(size_tolerance > 0 && size_tolerance < 1)) return fail("size_tolerance must be in (0, 1)");
  if (!(shape_tolerance > 0 && shape_tolerance <= 1))
    return fail("shape_tolerance must be in (0, 1]");
  if (edge_samples < 8 || edge_samples > 720) return fail("edge_samples must be in [8, 720]");
  if (!(edge_search_px >= 0.5 && edge_search_px <= 20))
    return fail("edge_search_px must be in [0.5, 20]");
  if (!(min_edge_gradient_dn >= 0)) return fail("min_edge_gradient_dn must be >= 0");
  if (min_edge_points < 6) return fail("min_edge_points must be >= 6");
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction <= 1))
    return fail("min_inlier_fraction must be in [0, 1]");
  if (!(min_outlier_px > 0)) return fail("min_outlier_px must be > 0");
  if (!(max_fit_rms_px > 0)) return fail("max_fit_rms_px must be > 0");
  return true;
}

std::string_view toString(HoleDetectionStatus status) {
  switch (status) {
    case HoleDetectionStatus::kOk:
      return "ok";
    case HoleDetectionStatus::kNotFound:
      return "not found";
    case HoleDetectionStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

HoleDetection detectHole(const models::Image& image, const Ellipse& predicted,
                         const HoleDetectionOptions& options) {
  std::string why;
  if (!options.isValid(&why)) return refuse(HoleDetectionStatus::kInvalidInput, why);
  if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * image.channels) {
    return refuse(HoleDetectionStatus::kInvalidInput,
                  "the image is empty or its size does not match its data (need 1 or 3 "
                  "channels of 8 bits)");
  }
  if (!predicted.isFinite()) {
    return refuse(HoleDetectionStatus::kInvalidInput, "the predicted ellipse is not finite");
  }
  const double a_pred = predicted.semi_major_px, b_pred = predicted.semi_minor_px;
  const double reach =
      options.search_radius_px + a_pred * (1 + options.size_tolerance) + options.edge_search_px + 4;
  const Eigen::Vector2d c0 = predicted.centre_px;
  const int x0 = static_cast<int>(std::floor(c0.x() - reach));
  const int y0 = static_cast<int>(std::floor(c0.y() - reach));
  const int x1 = static_cast<int>(std::ceil(c0.x() + reach));
  const int y1 = static_cast<int>(std::ceil(c0.y() + reach));
  const int cx0 = std::max(0, x0), cy0 = std::max(0, y0);
  const int cx1 = std::min(image.width - 1, x1), cy1 = std::min(image.height - 1, y1);
  if (cx1 - cx0 < 8 || cy1 - cy0 < 8) {
    return refuse(HoleDetectionStatus::kInvalidInput,
                  "the predicted hole at pixel (" + num(c0.x(), 1) + ", " + num(c0.y(), 1) +
                      ") and its search region are outside the " + std::to_string(image.width) +
                      "x" + std::to_string(image.height) + " image");
  }
  // Grey region of interest, blurred.
  cv::Mat grey(cy1 - cy0 + 1, cx1 - cx0 + 1, CV_32F);
  for (int v = cy0; v <= cy1; ++v) {
    float* row = grey.ptr<float>(v - cy0);
    for (int u = cx0; u <= cx1; ++u) {
      const std::uint8_t* px =
          image.data.data() + (static_cast<size_t>(v) * image.width + u) * image.channels;
      row[u - cx0] = image.channels == 3 ? (px[0] + px[1] + px[2]) / 3.0f : px[0];
    }
  }
  if (options.blur_sigma_px > 0) {
    cv::GaussianBlur(grey, grey, cv::Size(0, 0), options.blur_sigma_px, options.blur_sigma_px,
                     cv::BORDER_REPLICATE);
  }
  const Eigen::Vector2d origin(cx0, cy0);
  // The rim separates the face (a uniform level) from an interior of any level: work on
  // the difference from the face level, D = |I - I_face|, whose OUTER boundary is the rim.
  const auto difference = [&](double face) {
    cv::Mat D;
    cv::absdiff(grey, cv::Scalar(face), D);
    return D;
  };
  double face_level = 0;
  {
    Ellipse around = predicted;
    around.centre_px -= origin;
    face_level = ringMedian(grey, around, 1.6, 1.6 + options.search_radius_px / a_pred + 1.0);
  }
  cv::Mat D = difference(face_level);

  // 2. Coarse template search (ROI coordinates).
  constexpr int kTemplate = 32;
  std::vector<Eigen::Vector2d> rim_unit(kTemplate), rim_normal(kTemplate);
  {
    Ellipse unit = predicted;
    unit.centre_px = Eigen::Vector2d::Zero();
    for (int k = 0; k < kTemplate; ++k) {
      const double t = 2 * M_PI * k / kTemplate;
      rim_unit[k] = unit.pointAt(t);
      rim_normal[k] = unit.normalAt(t);
    }
  }
  double best_score = -1;
  Eigen::Vector2d best_c = c0 - origin;
  double best_s = 1;
  const double r2 = options.search_radius_px * options.search_radius_px;
  for (double dy = -options.search_radius_px; dy <= options.search_radius_px + 1e-9; dy += 0.5) {
    for (double dx = -options.search_radius_px; dx <= options.search_radius_px + 1e-9; dx += 0.5) {
      if (dx * dx + dy * dy > r2) continue;
      const Eigen::Vector2d c = c0 - origin + Eigen::Vector2d(dx, dy);
      for (int is = -3; is <= 3; ++is) {
        const double s = 1 + options.size_tolerance * is / 3.0;
        double score = 0;
        for (int k = 0; k < kTemplate; ++k) {
          score += std::max(0.0, -derivative(D, c + s * rim_unit[k], rim_normal[k]));
        }
        if (score > best_score) {
          best_score = score;
          best_c = c;
          best_s = s;
        }
      }
    }
  }

  // 3. Edge points along the normals of the coarse rim.
  Ellipse coarse = predicted;
  coarse.centre_px = best_c;
  coarse.semi_major_px *= best_s;
  coarse.semi_minor_px *= best_s;
  face_level = ringMedian(grey, coarse, 1.5, 2.2);
  D = difference(face_level);
  const double inward = std::min(options.edge_search_px, 0.6 * coarse.semi_minor_px);
  std::vector<Eigen::Vector2d> edges;
  std::vector<double> strengths;
  for (int k = 0; k < options.edge_samples; ++k) {
    const double t = 2 * M_PI * k / options.edge_samples;
    const Eigen::Vector2d p = coarse.pointAt(t);
    const Eigen::Vector2d n = coarse.normalAt(t);
    // -dD/dn: positive where D falls going outwards. The rim is the OUTERMOST local
    // maximum that is significant (an interior edge between a dark and a bright part of
    // the bore is a maximum further in).
    std::vector<double> prof;
    std::vector<double> taus;
    for (double tau = -inward; tau <= options.edge_search_px + 1e-9; tau += 0.25) {
      taus.push_back(tau);
      prof.push_back(-derivative(D, p + tau * n, n));
    }
    const int m = static_cast<int>(prof.size());
    double peak = 0;
    for (double v : prof) peak = std::max(peak, v);
    const double threshold = std::max(options.min_edge_gradient_dn, 0.4 * peak);
    // From the outermost sample above the threshold, climb inwards to the top of that
    // hill (the middle of a flat top, which 8-bit data and bilinear sampling produce).
    int best = -1;
    for (int i = m - 2; i >= 1; --i) {
      if (prof[i] >= threshold) {
        best = i;
        break;
      }
    }
    if (best < 0) continue;
    while (best > 1 && prof[best - 1] > prof[best]) --best;
    int flat_end = best;
    while (flat_end > 1 && prof[flat_end - 1] == prof[best]) --flat_end;
    best = (best + flat_end) / 2;
    if (best >= m - 1) continue;
    // Sub-pixel: where D crosses the level half-way between the interior just inside the
    // edge (max of D within 1.5 px inwards) and the face just outside (mean of D from
    // 1.25 px outwards): unbiased for any symmetric blur of a straight step, unlike the
    // peak of a broad, lopsided derivative profile.
    std::vector<double> dval(m);
    for (int i = 0; i < m; ++i) dval[i] = sample(D, (p + taus[i] * n).x(), (p + taus[i] * n).y());
    double d_in = -1, d_out = 0;
    int n_out = 0;
    for (int i = 0; i < m; ++i) {
      const double rel = taus[i] - taus[best];
      if (rel <= 0 && rel >= -1.5) d_in = std::max(d_in, dval[i]);
      if (rel >= 1.25) {
        d_out += dval[i];
        ++n_out;
      }
    }
    d_out = n_out > 0 ? d_out / n_out : dval[m - 1];
    const double level = 0.5 * (d_in + d_out);
    int j = -1;
    for (int i = std::max(0, best - 6); i < std::min(m - 1, best + 6); ++i) {
      if (dval[i] >= level && dval[i + 1] < level) j = i;  // the outermost crossing near the peak
    }
    if (j < 0) continue;
    const double tau = taus[j] + 0.25 * (dval[j] - level) / std::max(1e-12, dval[j] - dval[j + 1]);
    const double y1p = prof[best];
    edges.push_back(p + tau * n);
    strengths.push_back(y1p);
  }
  const int found = static_cast<int>(edges.size());
  if (found < options.min_edge_points) {
    HoleDetection d = refuse(HoleDetectionStatus::kNotFound,
                             "only " + std::to_string(found) + " rim edge points of at least " +
                                 num(options.min_edge_gradient_dn, 1) +
                                 " grey levels/px were found near the predicted hole (need " +
                                 std::to_string(options.min_edge_points) + ")");
    d.edge_points = found;
    return d;
  }

  // 4. Robust Sampson fit from the coarse template.
  std::vector<Eigen::Vector2d> inl = edges;
  std::vector<double> inl_strength = strengths;
  FitResult fit;
  EllipseParams p = toParams(coarse);
  for (int round = 0; round < 4; ++round) {
    fit = fitEllipseSampson(inl, p);
    if (!fit.ok) break;
    p = fit.params;
    if (round == 3) break;
    std::vector<double> dist;
    for (const auto& x : edges) dist.push_back(std::abs(sampson(p, x)));
    std::vector<double> sorted = dist;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double mad = sorted[sorted.size() / 2];
    const double threshold = std::max(3 * 1.4826 * mad, options.min_outlier_px);
    std::vector<Eigen::Vector2d> next;
    std::vector<double> next_strength;
    for (size_t i = 0; i < edges.size(); ++i) {
      if (dist[i] <= threshold) {
        next.push_back(edges[i]);
        next_strength.push_back(strengths[i]);
      }
    }
    if (next.size() < 6) break;
    inl = std::move(next);
    inl_strength = std::move(next_strength);
  }
  HoleDetection d;
  d.edge_points = found;
  if (!fit.ok) {
    d.status = HoleDetectionStatus::kNotFound;
    d.reason = "the ellipse fit to " + std::to_string(found) + " rim edge points failed";
    return d;
  }
  d.ellipse = fromParams(fit.params);
  d.ellipse.centre_px += origin;
  d.inliers = static_cast<int>(inl.size());
  d.fit_rms_px = std::sqrt(fit.sum_sq / std::max<int>(1, d.inliers));
  double contrast = 0;
  for (double s : inl_strength) contrast += s;
  d.contrast_dn = contrast / std::max<int>(1, d.inliers);
  for (const auto& x : inl) d.edge_points_px.push_back(x + origin);
  if (d.inliers > 5) {
    const double s2 = fit.sum_sq / (d.inliers - 5);
    const Eigen::Matrix<double, 5, 5> cov =
        s2 * fit.JtJ.completeOrthogonalDecomposition().pseudoInverse();
    d.centre_covariance_px2 = cov.topLeftCorner<2, 2>();
  }

  // 6. Acceptance.
  const double size_ratio = d.ellipse.semi_major_px / a_pred;
  const double shape = d.ellipse.semi_minor_px / d.ellipse.semi_major_px;
  const double shape_pred = b_pred / a_pred;
  std::string reject;
  if (d.inliers < options.min_edge_points) {
    reject = std::to_string(d.inliers) + " edge points fit the ellipse (need " +
             std::to_string(options.min_edge_points) + ")";
  } else if (d.inliers < options.min_inlier_fraction * found) {
    reject = "only " + std::to_string(d.inliers) + " of " + std::to_string(found) +
             " edge points fit one ellipse";
  } else if (std::abs(size_ratio - 1) > options.size_tolerance) {
    reject = "its semi-major axis " + num(d.ellipse.semi_major_px) + " px is not within " +
             num(100 * options.size_tolerance, 0) + "% of the predicted " + num(a_pred) + " px";
  } else if (std::abs(shape - shape_pred) > options.shape_tolerance) {
    reject = "its axis ratio " + num(shape) + " differs from the predicted " + num(shape_pred) +
             " by more than " + num(options.shape_tolerance);
  } else if (d.fit_rms_px > options.max_fit_rms_px) {
    reject = "the edge points are " + num(d.fit_rms_px) + " px RMS off the ellipse (at most " +
             num(options.max_fit_rms_px) + ")";
  } else if ((d.ellipse.centre_px - c0).norm() > options.search_radius_px + 1.0) {
    reject = "its centre is " + num((d.ellipse.centre_px - c0).norm(), 1) +
             " px from the prediction, outside the search radius";
  } else if (!d.centre_covariance_px2.allFinite()) {
    reject = "the centre is not determined by the edge points";
  }
  if (!reject.empty()) {
    d.status = HoleDetectionStatus::kNotFound;
    d.reason = "rejected the ellipse at (" + num(d.ellipse.centre_px.x(), 1) + ", " +
               num(d.ellipse.centre_px.y(), 1) + "): " + reject;
    return d;
  }
  d.status = HoleDetectionStatus::kOk;
  return d;
}

}  // namespace linework::vision
