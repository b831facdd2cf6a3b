// The held bolt in a stereo pair (bolt_features.hpp has the steps and their math).
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <linework/models/number_text.hpp>
#include <linework/vision/bolt_features.hpp>

#include "bolt_axis_fit.hpp"
#include "bolt_shank_fit.hpp"

namespace linework::vision {

namespace {

const char* const kCameraName[2] = {"left", "right"};
// Step 4b's along-axis sigmas of an image's tip (px): an end that step 4 used, the
// prediction's place when neither was, an end not used while the other image's was.
constexpr double kEndSigmaPx = 0.5, kPredictedEndSigmaPx = 1.0, kUnusedEndSigmaPx = 10.0;

std::string num(double v, int digits = 2) { return models::fixedText(v, digits); }

/// The gradient of one image's window, in window pixels; sample() takes raw pixels.
struct Gradient {
  cv::Rect window;
  cv::Mat grey;    // CV_32F, grey levels
  cv::Mat gx, gy;  // CV_32F, grey levels per px

  /// Bilinear grey level at raw pixel p; false outside the window.
  bool greyAt(const Eigen::Vector2d& p, double& v) const {
    return bilinear(p, [&](int x0, int y0, double fx, double fy) { v = at(grey, x0, y0, fx, fy); });
  }
  /// Bilinear gradient at raw pixel p; false outside the window.
  bool sample(const Eigen::Vector2d& p, Eigen::Vector2d& g) const {
    return bilinear(p, [&](int x0, int y0, double fx, double fy) {
      g = {at(gx, x0, y0, fx, fy), at(gy, x0, y0, fx, fy)};
    });
  }
  /// |g . u| at p; 0 outside the window.
  double along(const Eigen::Vector2d& p, const Eigen::Vector2d& u) const {
    Eigen::Vector2d g;
    return sample(p, g) ? std::abs(g.dot(u)) : 0.0;
  }

 private:
  /// Calls read(x0, y0, fx, fy) for raw pixel p's cell in the window; false outside it.
  template <class Read>
  bool bilinear(const Eigen::Vector2d& p, Read read) const {
    const double x = p.x() - window.x, y = p.y() - window.y;
    if (!(x >= 0 && y >= 0 && x < window.width - 1 && y < window.height - 1)) return false;
    const int x0 = int(x), y0 = int(y);
    read(x0, y0, x - x0, y - y0);
    return true;
  }
  static double at(const cv::Mat& m, int x0, int y0, double fx, double fy) {
    const float* r0 = m.ptr<float>(y0) + x0;
    const float* r1 = m.ptr<float>(y0 + 1) + x0;
    return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  }
};

bool makeGradient(const models::Image& image, const models::PixelRegion& readout, cv::Rect box,
                  Gradient& out) {
  box &= cv::Rect(0, 0, image.width, image.height);
  if (!readout.empty()) box &= cv::Rect(readout.x, readout.y, readout.width, readout.height);
  if (box.width < 8 || box.height < 8) return false;
  const int type = image.channels == 3 ? CV_8UC3 : CV_8UC1;
  const cv::Mat full(image.height, image.width, type, const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat grey;
  if (image.channels == 3) {
    cv::cvtColor(full(box), grey, cv::COLOR_RGB2GRAY);
  } else {
    grey = full(box);
  }
  grey.convertTo(out.grey, CV_32F);
  cv::Sobel(out.grey, out.gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(out.grey, out.gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  out.window = box;
  return true;
}

/// The bolt as one camera should see it at the predicted pose.
struct Predicted2D {
  Eigen::Vector2d tip, d, n;  // tip centre (raw px), axis direction tail -> tip, normal
  double half_width_px = 0;   // k r
  double length_px = 0;       // the visible shank's projected length
  double end_offset_px = 0;   // silhouette end beyond the tip centre along d
};

std::optional<Predicted2D> predict2D(const models::PinholeCamera& cam,
                                     const Eigen::Isometry3d& T_cam_tip, const BoltShape& shape,
                                     double visible_length_m) {
  const Eigen::Vector3d tip = T_cam_tip.translation();
  const Eigen::Vector3d a = T_cam_tip.linear().col(2);
  const auto pt = cam.project(tip);
  const auto pv = cam.project(tip - visible_length_m * a);
  if (!pt || !pv || tip.z() <= 0) return std::nullopt;
  Predicted2D p;
  p.tip = *pt;
  const Eigen::Vector2d span = *pt - *pv;
  p.length_px = span.norm();
  if (p.length_px < 2.0) return std::nullopt;  // seen end-on: no shank to fit
  p.d = span / p.length_px;
  p.n = Eigen::Vector2d(-p.d.y(), p.d.x());
  p.half_width_px = shape.shank_radius_m * cam.fx() / tip.z();
  // The outline's extent along d: the tip face's rim and the chamfer's base (file step 3).
  const Eigen::Vector3d e1 = T_cam_tip.linear().col(0), e2 = T_cam_tip.linear().col(1);
  double extent = 0;
  for (int i = 0; i < 32; ++i) {
    const double phi = 2 * M_PI * i / 32;
    const Eigen::Vector3d radial = std::cos(phi) * e1 + std::sin(phi) * e2;
    for (const auto& [radius, z] : {std::pair{shape.shank_radius_m - shape.chamfer_m, 0.0},
                                    std::pair{shape.shank_radius_m, -shape.chamfer_m}}) {
      if (const auto q = cam.project(tip + radius * radial + z * a))
        extent = std::max(extent, (*q - p.tip).dot(p.d));
    }
  }
  p.end_offset_px = extent;
  return p;
}

/// Step 1: the best offset (raw px) of the predicted silhouette, and its score.
std::pair<Eigen::Vector2d, double> searchOffset(const Gradient& g, const Predicted2D& p,
                                                double search_px) {
  const double prior_px = std::max(2.0, 0.6 * search_px);
  const double hw = p.half_width_px;
  const Eigen::Vector2d end = p.tip + p.end_offset_px * p.d;
  const auto score = [&](const Eigen::Vector2d& o) {
    double edges = 0;
    int ns = 0;
    for (double s = p.end_offset_px + 1.0; s <= p.length_px - 0.5; s += 1.0, ++ns) {
      const Eigen::Vector2d q = p.tip + o - (s - p.end_offset_px) * p.d;
      edges += std::min(g.along(q + hw * p.n, p.n), g.along(q - hw * p.n, p.n));
    }
    double across = 0;
    int nt = 0;
    for (double t = -0.6 * hw; t <= 0.6 * hw + 1e-9; t += 0.5, ++nt)
      across += g.along(end + o + t * p.n, p.d);
    if (ns == 0 || nt == 0) return -1e9;
    // The prior: the prediction's error is a few px; a bar-like structure farther away
    // (the gripper's fingers are bars parallel to the bolt) must be much stronger to win.
    const double prior = std::exp(-0.5 * o.squaredNorm() / (prior_px * prior_px));
    return prior * (edges / ns + 0.25 * across / nt);
  };
  Eigen::Vector2d best = Eigen::Vector2d::Zero();
  double best_score = -1e9;
  const int steps = int(std::ceil(search_px));
  // The edges fix the offset across the axis; along it the short shank's end term is
  // weak (a tip in front of a surface of its own grey has none), so along d the search
  // only spans the prediction's few px and the end is found in step 3.
  const int steps_d = std::min(steps, 3);
  for (int i = -steps; i <= steps; ++i) {
    for (int j = -steps_d; j <= steps_d; ++j) {
      const Eigen::Vector2d o = double(i) * p.n + double(j) * p.d;
      const double sc = score(o);
      if (sc > best_score) best_score = sc, best = o;
    }
  }
  const Eigen::Vector2d coarse = best;
  for (double i = -1; i <= 1 + 1e-9; i += 0.25) {
    for (double j = -1; j <= 1 + 1e-9; j += 0.25) {
      const Eigen::Vector2d o = coarse + i * p.n + j * p.d;
      const double sc = score(o);
      if (sc > best_score) best_score = sc, best = o;
    }
  }
  return {best, best_score};
}

/// Sub-pixel peak of f over t in [lo, hi] sampled every h; false when the peak is on the
/// border of the interval or under `floor`.
template <class F>
bool peak(F f, double lo, double hi, double h, double floor, double& t_peak, double& value) {
  std::vector<double> v;
  for (double t = lo; t <= hi + 1e-9; t += h) v.push_back(f(t));
  const auto it = std::max_element(v.begin(), v.end());
  const long i = it - v.begin();
  if (i == 0 || i + 1 >= long(v.size()) || *it < floor) return false;
  const double a = v[i - 1], b = v[i], c = v[i + 1];
  const double den = a - 2 * b + c;
  const double delta = den < 0 ? 0.5 * (a - c) / den : 0.0;
  t_peak = lo + (double(i) + std::clamp(delta, -0.5, 0.5)) * h;
  value = b;
  return true;
}

struct LineFit {
  double a = 0, b = 0, rms = 0;  // t = a + b s
  int n = 0;
  double s_mean = 0, s_ss = 0;  // the kept points' mean s and sum of (s - s_mean)^2
  double s_min = 0, s_max = 0;
};

/// Least squares t = a + b s, refitted without the points beyond max(3 sigma, 0.3 px)
/// until none is rejected (at most kPasses fits); sigma = 1.4826 median |r| (the MAD), so
/// that a run of points on another edge (a finger, a background edge) does not inflate the
/// scale that is to reject it (file step 2).
bool fitLine(const std::vector<Eigen::Vector2d>& st, LineFit& out) {
  constexpr int kPasses = 4;
  std::vector<Eigen::Vector2d> pts = st;
  for (int pass = 0; pass < kPasses; ++pass) {
    if (pts.size() < 3) return false;
    Eigen::MatrixXd A(pts.size(), 2);
    Eigen::VectorXd y(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      A(i, 0) = 1.0;
      A(i, 1) = pts[i].x();
      y(i) = pts[i].y();
    }
    const Eigen::Vector2d x = A.colPivHouseholderQr().solve(y);
    const Eigen::VectorXd r = y - A * x;
    out.a = x(0), out.b = x(1), out.n = int(pts.size());
    out.rms = std::sqrt(r.squaredNorm() / std::max<double>(1, double(pts.size()) - 2));
    out.s_mean = A.col(1).mean();
    out.s_ss = (A.col(1).array() - out.s_mean).square().sum();
    out.s_min = A.col(1).minCoeff();
    out.s_max = A.col(1).maxCoeff();
    std::vector<double> mag(size_t(r.size()));
    for (Eigen::Index i = 0; i < r.size(); ++i) mag[size_t(i)] = std::abs(r(i));
    std::nth_element(mag.begin(), mag.begin() + long(mag.size() / 2), mag.end());
    const double limit = std::max(3 * 1.4826 * mag[mag.size() / 2], 0.3);
    std::vector<Eigen::Vector2d> kept;
    for (size_t i = 0; i < pts.size(); ++i)
      if (std::abs(r(Eigen::Index(i))) <= limit) kept.push_back(pts[i]);
    if (kept.size() == pts.size() || pass + 1 == kPasses) break;  // out is this fit's
    pts.swap(kept);
  }
  return true;
}

/// Steps 1-3 in one image. Empty string on success, else the reason.
std::string fitImage(const Gradient& g, const Predicted2D& p, const BoltMeasureOptions& o,
                     BoltImageFit& fit) {
  const double search_px = o.search_px;
  const auto [offset, score] = searchOffset(g, p, search_px);
  if (score < o.min_search_score)
    return "no bolt within " + num(search_px, 0) + " px of the prediction (best edge score " +
           num(score) + " < min_search_score " + num(o.min_search_score) + ")";
  const double hw = p.half_width_px;
  const Eigen::Vector2d tip0 = p.tip + offset;
  // Step 2: the two silhouette edges in the (d, n) frame at the searched tip.
  std::vector<Eigen::Vector2d> side[2];
  for (double s = p.end_offset_px + 1.0; s <= p.length_px - 0.5; s += 0.5) {
    const Eigen::Vector2d c = tip0 - (s - p.end_offset_px) * p.d;
    for (int k = 0; k < 2; ++k) {
      const double sign = k == 0 ? 1.0 : -1.0;
      double t, v;
      const auto f = [&](double tt) { return g.along(c + sign * tt * p.n, p.n); };
      if (peak(f, hw - 1.5, hw + 1.5, 0.25, o.min_contrast, t, v))
        side[k].emplace_back(s - p.end_offset_px, sign * t);
    }
  }
  LineFit line[2];
  std::string unusable[2];  // why each side cannot be used; empty: usable
  for (int k = 0; k < 2; ++k) {
    const std::string edge = k == 0 ? "+n" : "-n";
    if (int(side[k].size()) < o.min_edge_points || !fitLine(side[k], line[k]) ||
        line[k].n < o.min_edge_points)
      unusable[k] = "too few points on the " + edge + " edge (" + std::to_string(side[k].size()) +
                    " < " + std::to_string(o.min_edge_points) + ")";
    else if (!o.shank_model && line[k].rms > o.max_edge_rms_px)  // the model has its own check
      unusable[k] = edge + " edge residual " + num(line[k].rms) + " px > max_edge_rms_px " +
                    num(o.max_edge_rms_px);
  }
  const bool both = unusable[0].empty() && unusable[1].empty();
  if (!both && !(o.single_edge && (unusable[0].empty() || unusable[1].empty())))
    return unusable[0].empty() ? unusable[1] : unusable[0];
  // The axis in raw pixels, t_axis(s) = a + b s, s backwards from tip0: the two edges'
  // mid-line, or one edge moved in by the predicted half-width (step 2's single edge).
  double a_axis, b_axis;
  const LineFit* used[2] = {&line[0], &line[1]};
  int n_used = 2;
  if (both) {
    const double s_mid = 0.5 * (p.length_px - p.end_offset_px);
    const double width = (line[0].a - line[1].a) + (line[0].b - line[1].b) * s_mid;
    if (std::abs(width - 2 * hw) > o.width_tolerance * 2 * hw)
      return "shank " + num(width) + " px wide, expected " + num(2 * hw) + " px";
    a_axis = 0.5 * (line[0].a + line[1].a);
    b_axis = 0.5 * (line[0].b + line[1].b);
    fit.width_px = width;
  } else {
    const int k = unusable[0].empty() ? 0 : 1;
    a_axis = line[k].a - (k == 0 ? hw : -hw);
    b_axis = line[k].b;
    // The other silhouette edge must be there, if weak: a lone edge could be the other
    // side's (the axis then a shank width off) or a background edge.
    const double other = k == 0 ? -1.0 : 1.0;
    double weak = 0;
    int nw = 0;
    for (double s = 1.0; s <= p.length_px - p.end_offset_px - 0.5; s += 1.0, ++nw) {
      const double t = a_axis + b_axis * s + other * hw;
      weak += g.along(tip0 - s * p.d + t * p.n, p.n);
    }
    if (nw == 0 || weak / nw < o.min_weak_edge_contrast)
      return unusable[1 - k] + "; the other edge has " + num(nw ? weak / nw : 0.0) +
             " grey levels per px at the shank's width (min_weak_edge_contrast " +
             num(o.min_weak_edge_contrast) + ")";
    used[0] = &line[k];
    n_used = 1;
    fit.single_edge = k == 0 ? 1 : -1;
  }
  if (o.shank_model) {  // step 2b: the shaded cylinder's axis instead of the edges' mid-line
    detail::ShankSamples in;
    in.grey = [&g](const Eigen::Vector2d& q, double& v) { return g.greyAt(q, v); };
    in.origin = tip0;
    in.d = p.d;
    in.n = p.n;
    in.radius_px = hw;
    in.s_first = 1.0;
    in.s_last = p.length_px - p.end_offset_px - 0.5;
    in.blur_px = o.shank_blur_px;
    detail::ShankFit sf;
    sf.a = a_axis, sf.b = b_axis;
    if (const std::string why = detail::fitShank(in, sf); !why.empty()) return why;
    if (std::abs(sf.a - a_axis) > o.max_model_shift_px)
      return "the shank model's axis is " + num(std::abs(sf.a - a_axis)) +
             " px from the edges' (max_model_shift_px " + num(o.max_model_shift_px) + ")";
    if (sf.rms > o.max_model_rms)
      return "shank model residual " + num(sf.rms) + " grey levels > max_model_rms " +
             num(o.max_model_rms);
    a_axis = sf.a, b_axis = sf.b;
    fit.model_rms = sf.rms;
    fit.model_sections = sf.sections;
  }
  Eigen::Vector2d dir = (p.d - b_axis * p.n).normalized();  // t grows by b per unit s back
  const Eigen::Vector2d n2(-dir.y(), dir.x());
  const Eigen::Vector2d on_axis = tip0 + a_axis * p.n;
  // Step 3: the silhouette's end along the fitted axis.
  double u_end, v_end;
  const auto f_end = [&](double u) {
    const Eigen::Vector2d q = on_axis + u * dir;
    return (g.along(q, dir) + g.along(q + 0.4 * hw * n2, dir) + g.along(q - 0.4 * hw * n2, dir)) /
           3.0;
  };
  fit.end_seen = peak(f_end, -3.0, 2.0, 0.25, o.min_contrast, u_end, v_end);
  // Not seen: the prediction's end moved across onto the fitted axis (not the search's
  // along offset, which the edges do not fix); stereo decides.
  if (!fit.end_seen) u_end = dir.dot(p.tip + p.end_offset_px * p.d - on_axis);
  fit.axis_dir = dir;
  fit.end_px = on_axis + u_end * dir;
  fit.tip_px = fit.end_px - p.end_offset_px * dir;
  fit.axis_point_px = fit.tip_px;
  // The axis' standard errors: the mid-line's are half the root sum of the two edges'
  // variances; a single edge's are its own.
  double var_a = 0, var_b = 0, s_mean = 0, s_min = 1e9, s_max = -1e9, rms2 = 0;
  fit.edge_points = 0;
  for (int i = 0; i < n_used; ++i) {
    const LineFit& l = *used[i];
    var_a += l.rms * l.rms / l.n;
    var_b += l.rms * l.rms / l.s_ss;
    s_mean += l.s_mean / n_used;
    s_min = std::min(s_min, l.s_min);
    s_max = std::max(s_max, l.s_max);
    rms2 += l.rms * l.rms / n_used;
    fit.edge_points += l.n;
  }
  const double scale = n_used == 2 ? 0.5 : 1.0;
  fit.edge_rms_px = std::sqrt(rms2);
  fit.axis_sigma_px = scale * std::sqrt(var_a);
  fit.axis_angle_sigma_rad = scale * std::sqrt(var_b);
  // The edge lines' s counts back from tip0, which is (u_end - end_offset_px) behind tip_px.
  fit.centroid_back_px = s_mean + u_end - p.end_offset_px;
  fit.fitted_length_px = s_max - s_min;
  return {};
}

/// Unit viewing ray (camera frame) through a raw pixel; false when it does not undistort.
bool ray(const models::PinholeCamera& cam, const Eigen::Vector2d& px, Eigen::Vector3d& r) {
  const models::Unprojection u = cam.unproject(px);
  if (!u.summary.converged()) return false;
  r = u.ray_cam;
  return true;
}

}  // namespace

BoltShape BoltShape::fromRobot(const models::RobotModel& robot) {
  if (!robot.tool.held_object)
    throw std::invalid_argument("robot " + robot.name + ": tool.held_object is missing");
  const models::HeldObjectSpec& h = *robot.tool.held_object;
  if (h.kind != "bolt")
    throw std::invalid_argument("robot " + robot.name + ": tool.held_object.kind is '" + h.kind +
                                "', the bolt measurement needs 'bolt'");
  if (!(h.shank_diameter_m > 0) || !(h.chamfer_m >= 0) || h.chamfer_m >= h.shank_diameter_m / 2)
    throw std::invalid_argument("robot " + robot.name +
                                ": tool.held_object needs shank_diameter_m > 0 and 0 <= "
                                "chamfer_m < shank_diameter_m / 2");
  return {h.shank_diameter_m / 2, h.chamfer_m};
}

std::string BoltMeasureOptions::validate() const {
  if (!(search_px > 0 && search_px <= 200))
    return "BoltMeasureOptions: search_px must be in (0, 200], got " + num(search_px);
  if (!(visible_length_m > 0)) return "BoltMeasureOptions: visible_length_m must be > 0";
  if (!(min_contrast >= 0)) return "BoltMeasureOptions: min_contrast must be >= 0";
  if (!(min_search_score >= 0)) return "BoltMeasureOptions: min_search_score must be >= 0";
  if (!(min_weak_edge_contrast >= 0))
    return "BoltMeasureOptions: min_weak_edge_contrast must be >= 0";
  if (min_edge_points < 3) return "BoltMeasureOptions: min_edge_points must be >= 3";
  if (!(max_edge_rms_px > 0)) return "BoltMeasureOptions: max_edge_rms_px must be > 0";
  if (!(width_tolerance > 0 && width_tolerance < 1))
    return "BoltMeasureOptions: width_tolerance must be in (0, 1), got " + num(width_tolerance);
  if (!(min_plane_angle_rad > 0 && min_plane_angle_rad < M_PI / 2))
    return "BoltMeasureOptions: min_plane_angle_rad must be in (0, pi/2)";
  if (!(max_tip_disagreement_px > 0) || !(max_prediction_error_m > 0))
    return "BoltMeasureOptions: max_tip_disagreement_px and max_prediction_error_m must be > 0";
  if (!(max_model_shift_px > 0)) return "BoltMeasureOptions: max_model_shift_px must be > 0";
  if (!(max_model_rms > 0)) return "BoltMeasureOptions: max_model_rms must be > 0";
  if (!(shank_blur_px > 0)) return "BoltMeasureOptions: shank_blur_px must be > 0";
  if (!(axis_floor_px > 0)) return "BoltMeasureOptions: axis_floor_px must be > 0";
  return {};
}

std::string StereoBoltFeaturesOptions::validate() const {
  if (const std::string why = measure.validate(); !why.empty()) return why;
  if (!(tail_offset_m > 0)) return "StereoBoltFeaturesOptions: tail_offset_m must be > 0";
  if (!(acquire_search_px >= measure.search_px))
    return "StereoBoltFeaturesOptions: acquire_search_px must be >= measure.search_px";
  if (!(region_margin_px >= 0)) return "StereoBoltFeaturesOptions: region_margin_px must be >= 0";
  if (lost_frames_before_search < 1)
    return "StereoBoltFeaturesOptions: lost_frames_before_search must be >= 1";
  if (!(axis_prior_sigma_rad >= 0) || !std::isfinite(axis_prior_sigma_rad))
    return "StereoBoltFeaturesOptions: axis_prior_sigma_rad must be finite and >= 0";
  if (!(tip_prior_sigma_m >= 0) || !std::isfinite(tip_prior_sigma_m))
    return "StereoBoltFeaturesOptions: tip_prior_sigma_m must be finite and >= 0";
  return {};
}

std::string_view toString(BoltMeasureStatus status) {
  switch (status) {
    case BoltMeasureStatus::kOk:
      return "ok";
    case BoltMeasureStatus::kNotFound:
      return "not found";
    case BoltMeasureStatus::kImplausible:
      return "implausible";
    case BoltMeasureStatus::kDegenerate:
      return "degenerate";
    case BoltMeasureStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

namespace {

/// Step 4's place of the tip along the measured axis (t, m, from x0): the images' ends
/// (t_c of those that saw one), or, with end_from_prediction, the prediction's (t_pred)
/// when neither saw it, and of two that disagree the one within max_tip_disagreement_px of
/// the prediction. Distances along the axis are compared in px of the image that sees the
/// axis most foreshortened (px_per_m: its px per m along the axis at the tip): an end's
/// error is a fraction of a px in the image, which is millimetres along an axis seen at a
/// slant. "" on success, else why.
std::string tipAlongAxis(const bool seen[2], const double t_c[2], double t_pred, double px_per_m,
                         const BoltMeasureOptions& o, double& t_tip, bool& predicted) {
  predicted = false;
  if (!seen[0] && !seen[1]) {
    if (!o.end_from_prediction) return "bolt: the end of the shank has no contrast in either image";
    t_tip = t_pred;
    predicted = true;
    return "";
  }
  const double max_m = o.max_tip_disagreement_px / px_per_m;
  if (seen[0] && seen[1] && std::abs(t_c[0] - t_c[1]) > max_m) {
    const std::string why = "bolt: the two images put the tip " +
                            num(1e3 * std::abs(t_c[0] - t_c[1])) + " mm (" +
                            num(std::abs(t_c[0] - t_c[1]) * px_per_m) +
                            " px) apart along the axis (max_tip_disagreement_px " +
                            num(o.max_tip_disagreement_px) + ")";
    if (!o.end_from_prediction) return why;
    // One image took another edge for the end: the one that agrees with the prediction.
    const int near = std::abs(t_c[0] - t_pred) <= std::abs(t_c[1] - t_pred) ? 0 : 1;
    if (std::abs(t_c[near] - t_pred) > max_m) return why;
    t_tip = t_c[near];
    return "";
  }
  t_tip = seen[0] && seen[1] ? 0.5 * (t_c[0] + t_c[1]) : seen[0] ? t_c[0] : t_c[1];
  return "";
}

/// Step 4b's input: each image's fitted line with its standard errors and the floor, the
/// tip's place along it with the sigma of what step 4 used (file comment), the start and
/// the prior.
detail::AxisFitInput axisFitInput(const BoltMeasurement& m,
                                  const models::PinholeCamera* const cams[2],
                                  const Eigen::Isometry3d& T_right_left, const bool seen[2],
                                  const double t_c[2], double t_tip, double px_per_m,
                                  const Eigen::Vector3d& tip, const Eigen::Vector3d& u,
                                  const BoltMeasureOptions& o, const BoltAxisPrior& prior) {
  detail::AxisFitInput in;
  const Eigen::Isometry3d T_cam_left[2] = {Eigen::Isometry3d::Identity(), T_right_left};
  for (int c = 0; c < 2; ++c) {
    const BoltImageFit& f = m.fit[c];
    detail::AxisLine& l = in.line[c];
    l.camera = cams[c];
    l.T_cam_left = T_cam_left[c];
    l.point_px = f.tip_px;
    l.dir = f.axis_dir;
    l.centroid_back_px = f.centroid_back_px;
    // The floor at both ends of the fitted shank (independent): sigma^2 / 2 at the
    // centroid, 2 sigma^2 / L^2 on the angle.
    const double floor2 = o.axis_floor_px * o.axis_floor_px;
    const double L = std::max(1.0, f.fitted_length_px);
    l.sigma_across_px = std::sqrt(f.axis_sigma_px * f.axis_sigma_px + 0.5 * floor2);
    l.sigma_angle_rad =
        std::sqrt(f.axis_angle_sigma_rad * f.axis_angle_sigma_rad + 2 * floor2 / (L * L));
    // The tip's place along the line: an end step 4 used, half a px; the prediction's
    // when neither image's end was used, a px; an end not seen or not used while the
    // other image's is, hardly constraining.
    const bool used = seen[c] && std::abs(t_c[c] - t_tip) * px_per_m <= o.max_tip_disagreement_px;
    l.sigma_along_px = used              ? kEndSigmaPx
                       : m.end_predicted ? kPredictedEndSigmaPx
                                         : kUnusedEndSigmaPx;
  }
  in.tip_m = tip;
  in.axis = u;
  in.prior_axis = prior.axis_left;
  in.sigma_prior_rad = prior.sigma_rad;
  in.prior_tip_m = prior.tip_left_m;
  in.sigma_prior_tip_m = prior.tip_sigma_m;
  // Far from the tip prior (an axis whose depth the images hardly fix): start there.
  if (prior.tip_sigma_m > 0 && (tip - prior.tip_left_m).norm() > 5 * prior.tip_sigma_m) {
    in.tip_m = prior.tip_left_m;
    in.axis = prior.axis_left;
  }
  return in;
}

BoltMeasurement failed(BoltMeasureStatus status, std::string message) {
  BoltMeasurement m;
  m.status = status;
  m.message = std::move(message);
  return m;
}

}  // namespace

BoltMeasurement measureBolt(const models::StereoFrame& frame, const models::StereoRig& rig,
                            const Eigen::Isometry3d& T_left_tip, const BoltShape& shape,
                            double tail_offset_m, const BoltMeasureOptions& o,
                            const BoltAxisPrior& prior) {
  if (const std::string why = o.validate(); !why.empty())
    return failed(BoltMeasureStatus::kInvalidInput, why);
  if (!(prior.sigma_rad >= 0) || !std::isfinite(prior.sigma_rad) ||
      !(std::abs(prior.axis_left.norm() - 1) < 1e-6))
    return failed(BoltMeasureStatus::kInvalidInput,
                  "bolt: the axis prior needs a unit axis and a finite sigma_rad >= 0");
  if (!(prior.tip_sigma_m >= 0) || !std::isfinite(prior.tip_sigma_m) ||
      !prior.tip_left_m.allFinite())
    return failed(BoltMeasureStatus::kInvalidInput,
                  "bolt: the tip prior needs a finite place and a finite tip_sigma_m >= 0");
  if (!(tail_offset_m > 0))
    return failed(BoltMeasureStatus::kInvalidInput, "bolt: tail_offset_m must be > 0");
  const models::PinholeCamera* cams[2] = {&rig.left, &rig.right};
  const models::Image* images[2] = {&frame.left, &frame.right};
  const Eigen::Isometry3d T_cam_tip[2] = {T_left_tip, rig.T_right_left() * T_left_tip};
  BoltMeasurement m;
  for (int c = 0; c < 2; ++c) {
    const models::Image& im = *images[c];
    if (im.width != cams[c]->width() || im.height != cams[c]->height() ||
        (im.channels != 1 && im.channels != 3) ||
        im.data.size() != size_t(im.width) * im.height * im.channels)
      return failed(BoltMeasureStatus::kInvalidInput,
                    std::string("bolt: the ") + kCameraName[c] + " image is " +
                        std::to_string(im.width) + " x " + std::to_string(im.height) + " x " +
                        std::to_string(im.channels) + ", the rig's camera is " +
                        std::to_string(cams[c]->width()) + " x " +
                        std::to_string(cams[c]->height()));
    const auto p = predict2D(*cams[c], T_cam_tip[c], shape, o.visible_length_m);
    if (!p)
      return failed(BoltMeasureStatus::kInvalidInput,
                    std::string("bolt: the predicted bolt is not in front of the ") +
                        kCameraName[c] + " camera, or is seen end-on");
    const double reach = o.search_px + 2 * p->half_width_px + 4;
    const Eigen::Vector2d lo = p->tip.cwiseMin(p->tip - p->length_px * p->d).array() - reach;
    const Eigen::Vector2d hi =
        p->tip.cwiseMax(p->tip - p->length_px * p->d).array() + reach + p->end_offset_px;
    Gradient g;
    if (!makeGradient(im, frame.region[c],
                      cv::Rect(cv::Point(int(std::floor(lo.x())), int(std::floor(lo.y()))),
                               cv::Point(int(std::ceil(hi.x())) + 1, int(std::ceil(hi.y())) + 1)),
                      g))
      return failed(BoltMeasureStatus::kNotFound,
                    std::string("bolt: the predicted bolt is outside the ") + kCameraName[c] +
                        " image's read-out");
    if (const std::string why = fitImage(g, *p, o, m.fit[c]); !why.empty())
      return failed(why.rfind("no bolt", 0) == 0 ? BoltMeasureStatus::kNotFound
                                                 : BoltMeasureStatus::kImplausible,
                    std::string("bolt, ") + kCameraName[c] + " image: " + why);
  }
  // Step 4: the planes of the two image axes, in the left frame.
  Eigen::Vector3d normal[2], tip_ray[2], centre[2];
  const Eigen::Isometry3d T_left_cam[2] = {Eigen::Isometry3d::Identity(), rig.T_left_right};
  for (int c = 0; c < 2; ++c) {
    Eigen::Vector3d r0, r1;
    const BoltImageFit& f = m.fit[c];
    if (!ray(*cams[c], f.tip_px, r0) || !ray(*cams[c], f.tip_px - 10.0 * f.axis_dir, r1))
      return failed(BoltMeasureStatus::kImplausible,
                    std::string("bolt: the ") + kCameraName[c] + " axis does not undistort");
    normal[c] = T_left_cam[c].linear() * r0.cross(r1).normalized();
    tip_ray[c] = T_left_cam[c].linear() * r0;
    centre[c] = T_left_cam[c].translation();
  }
  Eigen::Vector3d u = normal[0].cross(normal[1]);
  const double s_angle = u.norm();
  if (s_angle < std::sin(o.min_plane_angle_rad))
    return failed(BoltMeasureStatus::kDegenerate,
                  "bolt: its axis lies along the epipolar lines (the two image planes are " +
                      num(std::asin(std::min(1.0, s_angle)) * 180 / M_PI) + " deg apart)");
  u /= s_angle;
  if (u.dot(T_left_tip.linear().col(2)) < 0) u = -u;
  // A point on both planes: n0 . x = n0 . c0 (= 0), n1 . x = n1 . c1, closest to the origin.
  Eigen::Matrix<double, 3, 3> A;
  A.row(0) = normal[0].transpose();
  A.row(1) = normal[1].transpose();
  A.row(2) = u.transpose();
  const Eigen::Vector3d x0 = A.colPivHouseholderQr().solve(
      Eigen::Vector3d(normal[0].dot(centre[0]), normal[1].dot(centre[1]), 0.0));
  // Each tip ray's closest point on the axis line x0 + t u.
  double t_c[2];
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector3d& r = tip_ray[c];
    const Eigen::Vector3d w = x0 - centre[c];
    const double b = u.dot(r), d = u.dot(w), e = r.dot(w);
    const double den = 1 - b * b;
    if (den < 1e-9)
      return failed(BoltMeasureStatus::kDegenerate,
                    std::string("bolt: the ") + kCameraName[c] + " camera looks along its axis");
    t_c[c] = (b * e - d) / den;
  }
  const bool seen[2] = {m.fit[0].end_seen, m.fit[1].end_seen};
  // The smaller of the two images' px per m along the axis, at the predicted tip.
  double px_per_m = 1e9;
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector3d X = T_cam_tip[c].translation(),
                          du = T_cam_tip[c].linear() * (T_left_tip.linear().transpose() * u);
    const auto a = cams[c]->project(X), b = cams[c]->project(X + 1e-3 * du);
    if (a && b) px_per_m = std::min(px_per_m, 1e3 * (*b - *a).norm());
  }
  px_per_m = std::max(px_per_m, 1.0);  // an axis seen end-on: the check in mm then
  double t_tip = 0;
  if (const std::string why = tipAlongAxis(seen, t_c, u.dot(T_left_tip.translation() - x0),
                                           px_per_m, o, t_tip, m.end_predicted);
      !why.empty())
    return failed(BoltMeasureStatus::kImplausible, why);
  Eigen::Vector3d tip = x0 + t_tip * u;
  if (prior.sigma_rad > 0) {  // step 4b
    const detail::AxisFitInput in =
        axisFitInput(m, cams, rig.T_right_left(), seen, t_c, t_tip, px_per_m, tip, u, o, prior);
    detail::AxisFit af;
    if (!detail::fitAxis(in, af))
      return failed(BoltMeasureStatus::kImplausible,
                    "bolt: the axis fit with the kinematic prior has no solution");
    tip = af.tip_m;
    u = af.axis;
    m.tip_covariance_left_m2 = af.tip_covariance_m2;
    m.axis_sigma_rad = af.axis_sigma_rad;
  }
  if ((tip - T_left_tip.translation()).norm() > o.max_prediction_error_m)
    return failed(BoltMeasureStatus::kImplausible,
                  "bolt: measured " + num(1e3 * (tip - T_left_tip.translation()).norm(), 1) +
                      " mm from the prediction (max_prediction_error_m " +
                      num(1e3 * o.max_prediction_error_m, 1) + " mm)");
  const Eigen::Vector3d tail = tip - tail_offset_m * u;
  const Eigen::Isometry3d T_right_left = rig.T_right_left();
  const auto tl = rig.left.project(tip), bl = rig.left.project(tail);
  const auto tr = rig.right.project(T_right_left * tip),
             br = rig.right.project(T_right_left * tail);
  if (!tl || !bl || !tr || !br)
    return failed(BoltMeasureStatus::kImplausible, "bolt: the measured axis is behind a camera");
  m.points.tip_px[0] = *tl, m.points.tail_px[0] = *bl;
  m.points.tip_px[1] = *tr, m.points.tail_px[1] = *br;
  m.points.frame = frame.index;
  m.points.stamp_s = frame.stamp_s;
  m.tip_left_m = tip;
  m.axis_left = u;
  m.status = BoltMeasureStatus::kOk;
  return m;
}

void boltRegions(const models::StereoRig& rig, const Eigen::Isometry3d& T_left_tip,
                 const BoltShape& shape, const BoltMeasureOptions& o, double margin_px,
                 models::PixelRegion regions[2]) {
  const models::PinholeCamera* cams[2] = {&rig.left, &rig.right};
  const Eigen::Isometry3d T_cam_tip[2] = {T_left_tip, rig.T_right_left() * T_left_tip};
  for (int c = 0; c < 2; ++c) {
    regions[c] = {};
    const auto p = predict2D(*cams[c], T_cam_tip[c], shape, o.visible_length_m);
    if (!p) continue;  // the whole image
    const double reach = margin_px + o.search_px + 2 * p->half_width_px + 6;
    const Eigen::Vector2d tail = p->tip - p->length_px * p->d;
    const Eigen::Vector2d lo = p->tip.cwiseMin(tail).array() - reach;
    const Eigen::Vector2d hi = p->tip.cwiseMax(tail).array() + reach + p->end_offset_px;
    cv::Rect r(cv::Point(int(std::floor(lo.x())), int(std::floor(lo.y()))),
               cv::Point(int(std::ceil(hi.x())) + 1, int(std::ceil(hi.y())) + 1));
    r &= cv::Rect(0, 0, cams[c]->width(), cams[c]->height());
    if (r.area() > 0) regions[c] = {r.x, r.y, r.width, r.height};
  }
}

StereoBoltFeatures::StereoBoltFeatures(models::StereoCamera& camera, models::StereoRig rig,
                                       BoltShape shape, Predict predict,
                                       const StereoBoltFeaturesOptions& options)
    : camera_(camera),
      rig_(std::move(rig)),
      shape_(shape),
      predict_(std::move(predict)),
      options_(options) {
  if (const std::string why = options.validate(); !why.empty()) throw std::invalid_argument(why);
  if (!predict_) throw std::invalid_argument("StereoBoltFeatures: no prediction function");
}

StereoBoltFeatures::~StereoBoltFeatures() { stop(); }

void StereoBoltFeatures::stop() {
  (void)camera_.setRegionsOfInterest(models::PixelRegion{}, models::PixelRegion{});
}

void StereoBoltFeatures::setRegions(const Eigen::Isometry3d& T_left_tip) {
  BoltMeasureOptions wide = options_.measure;
  if (!acquired_) wide.search_px = options_.acquire_search_px;
  models::PixelRegion regions[2];
  boltRegions(rig_, T_left_tip, shape_, wide, options_.region_margin_px, regions);
  (void)camera_.setRegionsOfInterest(regions[0], regions[1]);  // kUnsupported: whole frames
}

models::DeviceStatus StereoBoltFeatures::start() {
  correction_.setIdentity();
  acquired_ = false;
  lost_in_row_ = 0;
  last_ = {};
  Eigen::Isometry3d T;
  std::string why;
  if (!predict_(T, start_stamp_s_, why)) {
    last_error_ = "bolt features: no prediction of the bolt: " + why;
    return models::DeviceStatus::kFault;
  }
  setRegions(T);
  return models::DeviceStatus::kOk;
}

models::DeviceStatus StereoBoltFeatures::measure(BoltImagePoints& points) {
  models::StereoFrame& frame = last_frame_;
  const models::DeviceStatus st = camera_.grab(frame);
  if (st != models::DeviceStatus::kOk) {
    last_error_ = "bolt features: no stereo frame: " + camera_.lastError();
    return st == models::DeviceStatus::kNoData ? st : models::DeviceStatus::kFault;
  }
  Eigen::Isometry3d T_kin;
  double now_s = 0;
  std::string why;
  if (!predict_(T_kin, now_s, why)) {
    last_error_ = "bolt features: no prediction of the bolt: " + why;
    return models::DeviceStatus::kFault;
  }
  if (frame.stamp_s < start_stamp_s_) {  // taken before the stream: the arm was elsewhere
    last_ = failed(BoltMeasureStatus::kNotFound,
                   "bolt features: the frame was taken " +
                       num(1e3 * (start_stamp_s_ - frame.stamp_s), 0) +
                       " ms before the measurement started (a camera latency)");
    last_error_ = last_.message;
    return models::DeviceStatus::kNoData;
  }
  const Eigen::Isometry3d T_pred = correction_ * T_kin;
  last_prediction_ = T_pred;
  BoltMeasureOptions o = options_.measure;
  if (!acquired_) o.search_px = options_.acquire_search_px;
  // Where neither image sees the shank's end, its place along the axis is the
  // prediction's: the last measured end's moved by the arm, or before any, the believed
  // kinematics' (class comment).
  o.end_from_prediction = true;
  BoltAxisPrior prior;
  prior.axis_left = T_kin.linear().col(2).normalized();
  prior.sigma_rad = options_.axis_prior_sigma_rad;
  prior.tip_left_m = T_kin.translation();
  prior.tip_sigma_m = prior.sigma_rad > 0 ? options_.tip_prior_sigma_m : 0.0;
  last_ = measureBolt(frame, rig_, T_pred, shape_, options_.tail_offset_m, o, prior);
  if (!last_.ok()) {
    last_error_ = last_.message;
    // The correction stays good while the arm's motion is fed forward; only a run of lost
    // frames (the bolt not where it is predicted) widens the search again.
    if (++lost_in_row_ >= options_.lost_frames_before_search) acquired_ = false;
    setRegions(T_pred);
    return models::DeviceStatus::kNoData;
  }
  // The measured pose: the predicted one moved to the measured tip and turned (least
  // rotation) onto the measured axis; the roll about the axis is not seen and is kept.
  Eigen::Isometry3d T_meas = T_pred;
  T_meas.linear() = Eigen::Quaterniond::FromTwoVectors(T_pred.linear().col(2), last_.axis_left)
                        .toRotationMatrix() *
                    T_pred.linear();
  T_meas.translation() = last_.tip_left_m;
  correction_ = T_meas * T_kin.inverse();
  acquired_ = true;
  lost_in_row_ = 0;
  setRegions(T_meas);
  points = last_.points;
  last_error_.clear();
  return models::DeviceStatus::kOk;
}

}  // namespace linework::vision
