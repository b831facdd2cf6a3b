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
  if (!(min_contrast_dn >= 0)) return fail("min_contrast_dn must be >= 0");
  if (!(max_model_rms_dn > 0)) return fail("max_model_rms_dn must be > 0");
  if (!(free_shape_min_px > 0)) return fail("free_shape_min_px must be > 0");
  if (!(fit_scale_min_px > 0)) return fail("fit_scale_min_px must be > 0");
  if (max_candidates < 1 || max_candidates > 50) return fail("max_candidates must be in [1, 50]");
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

namespace {
HoleDetection detectHoleEdges(const models::Image& image, const Ellipse& predicted,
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
}  // namespace

// ---------------------------------------------------------------------------------------
// Rim model (HoleDetectionMethod::kRimModel); see the header, "Rim model".
namespace {

/// Grey (channel mean) float copy of the image rows/cols [x0, x1] x [y0, y1] (clamped).
cv::Mat greyRegion(const models::Image& image, int x0, int y0, int x1, int y1) {
  cv::Mat grey(y1 - y0 + 1, x1 - x0 + 1, CV_32F);
  for (int v = y0; v <= y1; ++v) {
    float* row = grey.ptr<float>(v - y0);
    for (int u = x0; u <= x1; ++u) {
      const std::uint8_t* px =
          image.data.data() + (static_cast<size_t>(v) * image.width + u) * image.channels;
      row[u - x0] = image.channels == 3 ? (px[0] + px[1] + px[2]) / 3.0f : px[0];
    }
  }
  return grey;
}

/// Rim geometry: centre (ROI px), semi-axes, angle, rim blur sigma, and the image angle of
/// the lines of constant bore shading (NaN: the minor axis).
struct RimGeometry {
  Eigen::Vector2d c;
  double a, b, angle, sigma;
  double shading = std::numeric_limits<double>::quiet_NaN();
  /// The exit rim seen through the hole: this ellipse moved by exit_offset and scaled by
  /// exit_scale (bore model with the exit only).
  Eigen::Vector2d exit_offset = Eigen::Vector2d::Zero();
  double exit_scale = 1.0;
};

// Interior models (the number of interior terms): affine 1, u, v (coarse search);
// quadratic 1, u, v, u^2, uv, v^2 ((u, v) the normalised ellipse coordinates); bore:
// 1, sin(k phi), cos(k phi) for k = 1..kBoreHarmonics, and t, with sin(phi) = s the
// normalised coordinate across the lines of constant shading and t along them (header,
// "Rim model": the wall point seen through the rim has the azimuth phi).
constexpr int kAffineTerms = 3;
constexpr int kQuadraticTerms = 6;
constexpr int kBoreHarmonics = 3;
constexpr int kBoreTerms = 2 + 2 * kBoreHarmonics;
constexpr int kBoreExitTerms = kBoreTerms + 1;  // + the background seen through the exit
constexpr int kMaxInterior = std::max(kQuadraticTerms, kBoreExitTerms);
constexpr int kBasis = 1 + kMaxInterior;

/// Normalised coordinates of the offset (dx, dy) from the centre: for the bore model s
/// across and t along the shading lines (each divided by the ellipse's half-width in
/// that direction, so s, t in [-1, 1] inside), else (u, v) in the ellipse's axes.
inline void interiorCoords(const RimGeometry& g, double ca, double sa, double dx, double dy,
                           int terms, double& s, double& t) {
  const double xe = ca * dx + sa * dy, ye = -sa * dx + ca * dy;
  if (terms != kBoreTerms && terms != kBoreExitTerms) {
    s = xe / g.a;
    t = ye / g.b;
    return;
  }
  // Shading lines along e_t = (cos alpha, sin alpha); across: e_s = (-sin alpha, cos alpha).
  const double alpha = std::isfinite(g.shading) ? g.shading : g.angle + M_PI / 2;
  const double rel = alpha - g.angle;  // e_t in the ellipse's axes: (cos rel, sin rel)
  const double cr = std::cos(rel), sr = std::sin(rel);
  const double hs = std::hypot(g.a * sr, g.b * cr);  // half-width along e_s = (-sr, cr)
  const double ht = std::hypot(g.a * cr, g.b * sr);
  s = (-sr * xe + cr * ye) / hs;
  t = (cr * xe + sr * ye) / ht;
}

/// The interior basis at normalised coordinates (s, t) (interiorCoords); returns the count.
inline int interiorBasis(double s, double t, int terms, double* out) {
  if (terms == kBoreTerms || terms == kBoreExitTerms) {
    const double phi = std::asin(std::clamp(s, -1.0, 1.0));
    out[0] = 1;
    for (int k = 1; k <= kBoreHarmonics; ++k) {
      out[2 * k - 1] = std::sin(k * phi);
      out[2 * k] = std::cos(k * phi);
    }
    out[kBoreTerms - 1] = t;
    if (terms == kBoreExitTerms) out[kBoreTerms] = 0;  // filled by basisRow
    return terms;
  }
  out[0] = 1;
  out[1] = s;
  out[2] = t;
  if (terms == kAffineTerms) return kAffineTerms;
  out[3] = s * s;
  out[4] = s * t;
  out[5] = t * t;
  return kQuadraticTerms;
}

/// Fills the basis row of pixel x: [1 - w, w b_1, ..., w b_m], w the rim coverage
/// Phi(-d / sigma), d the radial distance to the rim, b the interior basis of `terms`.
inline void basisRow(const RimGeometry& g, double ca, double sa, const Eigen::Vector2d& x,
                     int terms, double* row) {
  const double dx = x.x() - g.c.x(), dy = x.y() - g.c.y();
  const double xe = ca * dx + sa * dy, ye = -sa * dx + ca * dy;
  const double rho = std::hypot(xe, ye);
  double R = g.b;
  if (rho > 1e-9) {
    const double ct = xe / rho, st = ye / rho;
    R = g.a * g.b / std::sqrt(g.b * g.b * ct * ct + g.a * g.a * st * st);
  }
  const double d = rho - R;
  const double w = 0.5 * std::erfc(d / (M_SQRT2 * g.sigma));
  row[0] = 1 - w;
  double s = 0, t = 0;
  interiorCoords(g, ca, sa, dx, dy, terms, s, t);
  const int m = interiorBasis(s, t, terms, row + 1);
  if (terms != kBoreExitTerms) {
    for (int j = 1; j <= m; ++j) row[j] *= w;
    return;
  }
  // Inside the exit rim the background replaces the wall: w_e, the exit's coverage.
  const double ex = dx - g.exit_offset.x(), ey = dy - g.exit_offset.y();
  const double xx = ca * ex + sa * ey, yx = -sa * ex + ca * ey;
  const double rx = std::hypot(xx, yx);
  const double ae = g.a * g.exit_scale, be = g.b * g.exit_scale;
  double Re = be;
  if (rx > 1e-9) {
    const double ct = xx / rx, st = yx / rx;
    Re = ae * be / std::sqrt(be * be * ct * ct + ae * ae * st * st);
  }
  const double we = 0.5 * std::erfc((rx - Re) / (M_SQRT2 * g.sigma));
  for (int j = 1; j <= kBoreTerms; ++j) row[j] *= w * (1 - we);
  row[kBoreExitTerms] = w * we;
}

struct PatchFit {
  Eigen::VectorXd residual;  // weighted (sqrt(w) r)
  Eigen::Matrix<double, kBasis, 1> coef = Eigen::Matrix<double, kBasis, 1>::Zero();
  double rss = 0;  // weighted
  bool ok = false;
};

/// Variable projection: the linear coefficients (face level, interior polynomial) solved
/// by weighted least squares for geometry g; residuals sqrt(weight) (I - model).
PatchFit solveLinear(const RimGeometry& g, const std::vector<Eigen::Vector2d>& xs,
                     const std::vector<double>& I, const std::vector<double>& weight, int terms) {
  PatchFit f;
  const int n = static_cast<int>(xs.size());
  const int k = 1 + terms;
  const double ca = std::cos(g.angle), sa = std::sin(g.angle);
  Eigen::MatrixXd B(n, k);
  double row[kBasis];
  for (int i = 0; i < n; ++i) {
    basisRow(g, ca, sa, xs[i], terms, row);
    const double sw = std::sqrt(weight[i]);
    for (int j = 0; j < k; ++j) B(i, j) = sw * row[j];
  }
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y(i) = std::sqrt(weight[i]) * I[i];
  Eigen::MatrixXd A = B.transpose() * B;
  A.diagonal().array() += 1e-9 * (A.diagonal().maxCoeff() + 1e-12);
  const Eigen::VectorXd c = A.ldlt().solve(B.transpose() * y);
  if (!c.allFinite()) return f;
  f.coef.setZero();
  f.coef.head(k) = c;
  f.residual = y - B * c;
  f.rss = f.residual.squaredNorm();
  f.ok = true;
  return f;
}

/// Interior minus face level at the rim points, RMS over 32 points (the rim contrast).
double rimContrast(const RimGeometry& g, const PatchFit& f, int terms) {
  double sum = 0;
  double b[kMaxInterior];
  const double ca = std::cos(g.angle), sa = std::sin(g.angle);
  for (int k = 0; k < 32; ++k) {
    const double t = 2 * M_PI * k / 32;
    // The rim point, just inside (0.999).
    const double xe = 0.999 * g.a * std::cos(t), ye = 0.999 * g.b * std::sin(t);
    const double dx = ca * xe - sa * ye, dy = sa * xe + ca * ye;
    double u = 0, v = 0;
    interiorCoords(g, ca, sa, dx, dy, terms, u, v);
    const int m = interiorBasis(u, v, terms, b);
    double interior = 0;
    for (int j = 0; j < m; ++j) interior += f.coef(1 + j) * b[j];
    sum += std::pow(interior - f.coef(0), 2);
  }
  return std::sqrt(sum / 32);
}

/// The pixels of `grey` (ROI) whose radial distance to the ellipse g is at most `ring` px
/// outside it (and all inside).
void patchPixels(const cv::Mat& grey, const RimGeometry& g, double ring,
                 std::vector<Eigen::Vector2d>& xs, std::vector<double>& I) {
  xs.clear();
  I.clear();
  const double reach = g.a + ring + 1;
  const int u0 = std::max(0, static_cast<int>(std::floor(g.c.x() - reach)));
  const int u1 = std::min(grey.cols - 1, static_cast<int>(std::ceil(g.c.x() + reach)));
  const int v0 = std::max(0, static_cast<int>(std::floor(g.c.y() - reach)));
  const int v1 = std::min(grey.rows - 1, static_cast<int>(std::ceil(g.c.y() + reach)));
  const double ca = std::cos(g.angle), sa = std::sin(g.angle);
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const double dx = u - g.c.x(), dy = v - g.c.y();
      const double xe = ca * dx + sa * dy, ye = -sa * dx + ca * dy;
      const double rho = std::hypot(xe, ye);
      double R = g.b;
      if (rho > 1e-9) {
        const double ct = xe / rho, st = ye / rho;
        R = g.a * g.b / std::sqrt(g.b * g.b * ct * ct + g.a * g.a * st * st);
      }
      if (rho - R > ring) continue;
      xs.emplace_back(u, v);
      I.push_back(grey.at<float>(v, u));
    }
  }
}

double ringWidth(double a) { return std::max(3.0, 0.7 * a); }

/// Residual floor of the coarse score, grey levels per pixel: about the image noise plus
/// what the affine interior leaves of a bore's shading.
constexpr double kScoreFloorDn = 4.0;

/// Coarse search (fixed predicted shape, rim blur 0.7 px, affine interior).
std::vector<HoleCandidate> coarseCandidates(const cv::Mat& grey, const Ellipse& predicted_roi,
                                            const HoleDetectionOptions& options) {
  struct Scored {
    Eigen::Vector2d c;
    double s, score;
  };
  std::vector<Scored> all;
  const double radius = options.search_radius_px;
  const double step = radius <= 12 ? 0.5 : 1.0;
  std::vector<Eigen::Vector2d> xs;
  std::vector<double> I, weight;
  for (int is = -2; is <= 2; ++is) {
    const double s = 1 + options.size_tolerance * is / 2.0;
    for (double dy = -radius; dy <= radius + 1e-9; dy += step) {
      for (double dx = -radius; dx <= radius + 1e-9; dx += step) {
        if (dx * dx + dy * dy > radius * radius) continue;
        RimGeometry g{predicted_roi.centre_px + Eigen::Vector2d(dx, dy),
                      s * predicted_roi.semi_major_px, s * predicted_roi.semi_minor_px,
                      predicted_roi.angle_rad, 0.7};
        patchPixels(grey, g, ringWidth(g.a), xs, I);
        if (xs.size() < 12) continue;
        weight.assign(xs.size(), 1.0);
        const PatchFit f = solveLinear(g, xs, I, weight, kAffineTerms);
        if (!f.ok) continue;
        double mean = 0;
        for (double v : I) mean += v;
        mean /= I.size();
        double tss = 0;
        for (double v : I) tss += (v - mean) * (v - mean);
        if (tss <= 1e-9) continue;
        const double explained = std::max(0.0, tss - f.rss);
        // Explained energy over what is left (plus a floor of kScoreFloorDn per pixel, so
        // that a near-uniform patch does not win): a hole in a uniform face leaves noise,
        // a straight edge (the crossarm's border) leaves the half of the ring that is not
        // the face level, however strong it is.
        const double score = explained / (f.rss + I.size() * kScoreFloorDn * kScoreFloorDn);
        all.push_back({g.c, s, score});
      }
    }
  }
  std::sort(all.begin(), all.end(),
            [](const Scored& x, const Scored& y) { return x.score > y.score; });
  std::vector<HoleCandidate> out;
  const double suppress = std::max(1.5, predicted_roi.semi_major_px);
  for (const Scored& c : all) {
    if (static_cast<int>(out.size()) >= options.max_candidates) break;
    bool near = false;
    for (const HoleCandidate& o : out) near = near || (o.centre_px - c.c).norm() < suppress;
    if (near) continue;
    out.push_back({c.c, c.s, c.score});
  }
  return out;
}

struct RimFitOutcome {
  RimGeometry g;
  PatchFit fit;
  Eigen::Matrix2d centre_cov = Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double rms = std::numeric_limits<double>::quiet_NaN();
  double contrast = 0;
  int pixels = 0, inliers = 0;
  bool ok = false;
};

/// Fine fit: Levenberg-Marquardt on the geometry (centre, scale, rim blur and, when
/// free_shape, axis ratio and angle; with an exit rim in view also the exit's offset) of
/// the variable-projection residual, with Huber weights (k = 2 robust sigma) refreshed in 3
/// rounds. The exit's offset is predicted from the prior pose, whose 1 deg error moves the
/// far end of a 75 mm bore by ~0.7 px at 1 m: held fixed, that error went into the entry
/// rim (0.2 px, the worst views of vision_find_bench); the background seen through the
/// exit has contrast, so the image measures it.
RimFitOutcome fineFit(const cv::Mat& grey, const Ellipse& start, int np_shape, int terms,
                      const RimGeometry& interior, bool fit_exit) {
  RimFitOutcome out;
  const double ratio0 = start.semi_minor_px / start.semi_major_px;
  using Params = Eigen::Matrix<double, 8, 1>;
  // p = [cx, cy, sigma, a, ratio, angle, exit dx, exit dy]; fitted: the first np_shape and,
  // with the exit term, the last two.
  Params p;
  p << start.centre_px.x(), start.centre_px.y(), 0.7, start.semi_major_px, ratio0, start.angle_rad,
      interior.exit_offset.x(), interior.exit_offset.y();
  std::vector<int> free;
  for (int k = 0; k < np_shape; ++k) free.push_back(k);
  if (terms == kBoreExitTerms && fit_exit) {
    free.push_back(6);
    free.push_back(7);
  }
  const int np = static_cast<int>(free.size());
  const auto geometry = [&](const Params& q) {
    RimGeometry g = interior;
    g.c = q.head<2>();
    g.a = q(3);
    g.b = q(3) * q(4);
    g.angle = q(5);
    g.sigma = q(2);
    g.exit_offset = q.tail<2>();
    return g;
  };
  std::vector<Eigen::Vector2d> xs;
  std::vector<double> I;
  patchPixels(grey, geometry(p), ringWidth(p(3)), xs, I);
  const int n = static_cast<int>(xs.size());
  if (n < 12 + np) return out;
  std::vector<double> weight(n, 1.0);
  const Eigen::Vector2d exit0 = interior.exit_offset;
  const auto valid = [&](const Params& q) {
    return q.allFinite() && q(3) > 0.8 && q(2) >= 0.2 && q(2) <= 2.5 && q(4) > 0.1 && q(4) <= 1.0 &&
           (q.tail<2>() - exit0).norm() <= std::max(2.0, 0.5 * q(3));
  };
  PatchFit f = solveLinear(geometry(p), xs, I, weight, terms);
  if (!f.ok) return out;
  Eigen::MatrixXd J(n, np);
  const auto jacobian = [&](const Params& q, const PatchFit& at) {
    for (int k = 0; k < np; ++k) {
      const int i = free[k];
      const double h = i == 4 || i == 5 ? 1e-4 : 1e-3;
      Params qp = q, qm = q;
      qp(i) += h;
      qm(i) -= h;
      const PatchFit fp = solveLinear(geometry(qp), xs, I, weight, terms);
      const PatchFit fm = solveLinear(geometry(qm), xs, I, weight, terms);
      if (!fp.ok || !fm.ok) return false;
      J.col(k) = (fp.residual - fm.residual) / (2 * h);
    }
    (void)at;
    return true;
  };
  for (int round = 0; round < 3; ++round) {
    double lambda = 1e-3;
    f = solveLinear(geometry(p), xs, I, weight, terms);
    if (!f.ok) return out;
    for (int it = 0; it < 30; ++it) {
      if (!jacobian(p, f)) return out;
      const Eigen::MatrixXd A = J.transpose() * J;
      const Eigen::VectorXd gvec = J.transpose() * f.residual;
      bool improved = false;
      for (int tries = 0; tries < 8; ++tries) {
        Eigen::MatrixXd Ad = A;
        Ad.diagonal() += lambda * (A.diagonal().array() + 1e-9).matrix();
        // residual r = y - B c: d r / d p = J, so the step solves (J^T J) dp = -J^T r.
        const Eigen::VectorXd step = Ad.ldlt().solve(-gvec);
        Params q = p;
        for (int k = 0; k < np; ++k) q(free[k]) += step(k);
        if (!valid(q)) {
          lambda *= 10;
          continue;
        }
        const PatchFit fq = solveLinear(geometry(q), xs, I, weight, terms);
        if (fq.ok && fq.rss <= f.rss) {
          const bool small = step.head(2).norm() < 1e-6;
          p = q;
          f = fq;
          lambda = std::max(1e-9, lambda / 10);
          improved = true;
          if (small) it = 1000;
          break;
        }
        lambda *= 10;
      }
      if (!improved) break;
    }
    if (round == 2) break;
    // Huber weights from the unweighted residuals.
    std::vector<double> r(n), absr(n);
    for (int i = 0; i < n; ++i) {
      r[i] = f.residual(i) / std::sqrt(weight[i]);
      absr[i] = std::abs(r[i]);
    }
    std::nth_element(absr.begin(), absr.begin() + n / 2, absr.end());
    const double sigma = std::max(0.5, 1.4826 * absr[n / 2]);
    for (int i = 0; i < n; ++i) {
      const double k = 2.0 * sigma;
      weight[i] = std::abs(r[i]) <= k ? 1.0 : k / std::abs(r[i]);
    }
  }
  if (!jacobian(p, f)) return out;
  out.g = geometry(p);
  out.fit = f;
  out.pixels = n;
  double wsum = 0;
  for (int i = 0; i < n; ++i) {
    wsum += weight[i];
    out.inliers += weight[i] >= 1.0;
  }
  const double dof = std::max(1.0, wsum - np - 1 - terms);
  const double s2 = f.rss / dof;
  out.rms = std::sqrt(s2);
  const Eigen::MatrixXd cov =
      s2 * (J.transpose() * J).completeOrthogonalDecomposition().pseudoInverse();
  out.centre_cov = cov.topLeftCorner<2, 2>();
  out.contrast = rimContrast(out.g, f, terms);
  out.ok = out.centre_cov.allFinite();
  return out;
}

struct Region {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

bool regionFor(const models::Image& image, const Ellipse& predicted,
               const HoleDetectionOptions& options, Region& r, std::string& why) {
  const double reach = options.search_radius_px +
                       predicted.semi_major_px * (1 + options.size_tolerance) +
                       ringWidth(predicted.semi_major_px * (1 + options.size_tolerance)) + 3;
  const Eigen::Vector2d c0 = predicted.centre_px;
  r.x0 = std::max(0, static_cast<int>(std::floor(c0.x() - reach)));
  r.y0 = std::max(0, static_cast<int>(std::floor(c0.y() - reach)));
  r.x1 = std::min(image.width - 1, static_cast<int>(std::ceil(c0.x() + reach)));
  r.y1 = std::min(image.height - 1, static_cast<int>(std::ceil(c0.y() + reach)));
  if (r.x1 - r.x0 < 8 || r.y1 - r.y0 < 8) {
    why = "the predicted hole at pixel (" + num(c0.x(), 1) + ", " + num(c0.y(), 1) +
          ") and its search region are outside the " + std::to_string(image.width) + "x" +
          std::to_string(image.height) + " image";
    return false;
  }
  return true;
}

std::string checkInput(const models::Image& image, const Ellipse& predicted,
                       const HoleDetectionOptions& options) {
  std::string why;
  if (!options.isValid(&why)) return why;
  if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * image.channels) {
    return "the image is empty or its size does not match its data (need 1 or 3 channels of 8 "
           "bits)";
  }
  if (!predicted.isFinite()) return "the predicted ellipse is not finite";
  return {};
}

HoleDetection refineInRegion(const cv::Mat& grey, const Eigen::Vector2d& origin,
                             const Ellipse& start, const Ellipse& predicted,
                             const HoleDetectionOptions& options) {
  Ellipse s = start;
  s.centre_px -= origin;
  const int np = start.semi_minor_px >= options.free_shape_min_px  ? 6
                 : start.semi_major_px >= options.fit_scale_min_px ? 4
                                                                   : 3;
  int terms = options.interior == HoleInteriorModel::kBore ? kBoreTerms : kQuadraticTerms;
  RimGeometry interior{};
  interior.shading = options.shading_angle_rad;
  // The exit rim, when it shows through the entry rim (the two overlap).
  if (terms == kBoreTerms && options.exit_offset_px.allFinite() && options.exit_scale > 0 &&
      options.exit_offset_px.norm() < (1 + options.exit_scale) * start.semi_minor_px) {
    terms = kBoreExitTerms;
    interior.exit_offset = options.exit_offset_px;
    interior.exit_scale = options.exit_scale;
  }
  const RimFitOutcome o = fineFit(grey, s, np, terms, interior, options.fit_exit_offset);
  HoleDetection d;
  if (!o.ok) {
    d.status = HoleDetectionStatus::kNotFound;
    d.reason = "the rim model fit near (" + num(start.centre_px.x(), 1) + ", " +
               num(start.centre_px.y(), 1) + ") did not converge";
    return d;
  }
  d.ellipse = fromParams((EllipseParams() << o.g.c + origin, o.g.a, o.g.b, o.g.angle).finished());
  d.centre_covariance_px2 = o.centre_cov;
  d.model_rms_dn = o.rms;
  d.edge_sigma_px = o.g.sigma;
  d.contrast_dn = o.contrast;
  d.edge_points = o.pixels;
  d.inliers = o.inliers;
  for (int k = 0; k < 32; ++k) d.edge_points_px.push_back(d.ellipse.pointAt(2 * M_PI * k / 32));
  const double size_ratio = d.ellipse.semi_major_px / predicted.semi_major_px;
  const double shape = d.ellipse.semi_minor_px / d.ellipse.semi_major_px;
  const double shape_pred = predicted.semi_minor_px / predicted.semi_major_px;
  std::string reject;
  if (o.contrast < options.min_contrast_dn) {
    reject = "the rim contrast " + num(o.contrast, 1) + " grey levels is below " +
             num(options.min_contrast_dn, 1);
  } else if (std::abs(size_ratio - 1) > options.size_tolerance) {
    reject = "its semi-major axis " + num(d.ellipse.semi_major_px) + " px is not within " +
             num(100 * options.size_tolerance, 0) + "% of the predicted " +
             num(predicted.semi_major_px) + " px";
  } else if (std::abs(shape - shape_pred) > options.shape_tolerance) {
    reject = "its axis ratio " + num(shape) + " differs from the predicted " + num(shape_pred) +
             " by more than " + num(options.shape_tolerance);
  } else if (o.rms > options.max_model_rms_dn) {
    reject = "the patch model leaves " + num(o.rms, 1) + " grey levels RMS (at most " +
             num(options.max_model_rms_dn, 1) + ")";
  } else if ((d.ellipse.centre_px - predicted.centre_px).norm() > options.search_radius_px + 1.0) {
    reject = "its centre is " + num((d.ellipse.centre_px - predicted.centre_px).norm(), 1) +
             " px from the prediction, outside the search radius";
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

}  // namespace

HoleDetection refineHole(const models::Image& image, const Ellipse& start, const Ellipse& predicted,
                         const HoleDetectionOptions& options) {
  if (std::string why = checkInput(image, predicted, options); !why.empty())
    return refuse(HoleDetectionStatus::kInvalidInput, why);
  if (!start.isFinite())
    return refuse(HoleDetectionStatus::kInvalidInput, "the start ellipse is not finite");
  Region r;
  std::string why;
  if (!regionFor(image, predicted, options, r, why))
    return refuse(HoleDetectionStatus::kInvalidInput, why);
  const cv::Mat grey = greyRegion(image, r.x0, r.y0, r.x1, r.y1);
  return refineInRegion(grey, Eigen::Vector2d(r.x0, r.y0), start, predicted, options);
}

HoleDetection detectHole(const models::Image& image, const Ellipse& predicted,
                         const HoleDetectionOptions& options) {
  if (options.method == HoleDetectionMethod::kEdges)
    return detectHoleEdges(image, predicted, options);
  if (std::string why = checkInput(image, predicted, options); !why.empty())
    return refuse(HoleDetectionStatus::kInvalidInput, why);
  Region r;
  std::string why;
  if (!regionFor(image, predicted, options, r, why))
    return refuse(HoleDetectionStatus::kInvalidInput, why);
  const cv::Mat grey = greyRegion(image, r.x0, r.y0, r.x1, r.y1);
  const Eigen::Vector2d origin(r.x0, r.y0);
  Ellipse pred_roi = predicted;
  pred_roi.centre_px -= origin;
  std::vector<HoleCandidate> candidates = coarseCandidates(grey, pred_roi, options);
  for (HoleCandidate& c : candidates) c.centre_px += origin;
  if (candidates.empty() || candidates.front().score <= 0) {
    HoleDetection d =
        refuse(HoleDetectionStatus::kNotFound,
               "no rim contrast near the predicted hole at (" + num(predicted.centre_px.x(), 1) +
                   ", " + num(predicted.centre_px.y(), 1) + "): the region is uniform");
    return d;
  }
  // Refine the candidates in order; the first accepted one wins.
  HoleDetection first;
  for (size_t k = 0; k < candidates.size(); ++k) {
    Ellipse start = predicted;
    start.centre_px = candidates[k].centre_px;
    start.semi_major_px *= candidates[k].scale;
    start.semi_minor_px *= candidates[k].scale;
    HoleDetection d = refineInRegion(grey, origin, start, predicted, options);
    if (k == 0) first = d;
    if (d.ok()) {
      d.candidates = candidates;
      return d;
    }
  }
  first.candidates = candidates;
  return first;
}

}  // namespace linework::vision
