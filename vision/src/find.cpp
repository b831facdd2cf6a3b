// Find (auto and manual); see find.hpp for the method.
#include "linework/vision/find.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <linework/models/pose.hpp>
#include <linework/vision/triangulation.hpp>

namespace linework::vision {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct HoleRef {
  const models::Feature* feature = nullptr;
  const models::Object* owner = nullptr;
};

HoleRef lookupHole(const models::Environment& scene, const std::string& name) {
  HoleRef h;
  h.feature = scene.findFeature(name, &h.owner);
  if (!h.feature || h.feature->type != models::FeatureType::Hole) {
    const std::string names = holeNames(scene);
    throw std::invalid_argument(
        (h.feature
             ? "feature '" + name + "' is a " + models::toString(h.feature->type) + ", not a hole"
             : "unknown feature '" + name + "'") +
        " in the scene " + (scene.sourceFile().empty() ? scene.name() : scene.sourceFile()) +
        "; its holes are: " + (names.empty() ? "(none)" : names));
  }
  return h;
}

struct Estimate {
  Eigen::Vector3d p = Eigen::Vector3d::Constant(kNaN);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(kNaN);
  double cost = kNaN;
  double rms_px = kNaN;
  int iterations = 0;
  bool ok = false;
};

struct PlanePrior {
  bool used = false;
  Eigen::Vector3d p0, n;
  double sigma = 0;
};

/// Weighted maximum-likelihood triangulation (find.hpp step 4 and 5), from `p`.
Estimate refine(const models::StereoRig& rig, const Eigen::Vector2d& mL, const Eigen::Vector2d& mR,
                const Eigen::Matrix2d& SL, const Eigen::Matrix2d& SR, Eigen::Vector3d p,
                const PlanePrior& plane, int max_iterations) {
  Estimate e;
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  const Eigen::Matrix2d WL = SL.inverse(), WR = SR.inverse();
  const auto evaluate = [&](const Eigen::Vector3d& q, Eigen::Matrix3d* H, Eigen::Vector3d* g,
                            double* rms) -> double {
    const auto jl = rig.left.projectWithJacobians(q);
    const auto jr = rig.right.projectWithJacobians(T_rl * q);
    if (!jl || !jr) return kNaN;
    const Eigen::Vector2d rl = jl->pixel - mL, rr = jr->pixel - mR;
    const Eigen::Matrix<double, 2, 3> Jl = jl->d_pixel_d_point;
    const Eigen::Matrix<double, 2, 3> Jr = jr->d_pixel_d_point * T_rl.linear();
    double cost = rl.dot(WL * rl) + rr.dot(WR * rr);
    if (H) *H = Jl.transpose() * WL * Jl + Jr.transpose() * WR * Jr;
    if (g) *g = Jl.transpose() * WL * rl + Jr.transpose() * WR * rr;
    if (plane.used) {
      const double d = plane.n.dot(q - plane.p0) / plane.sigma;
      cost += d * d;
      if (H) *H += plane.n * plane.n.transpose() / (plane.sigma * plane.sigma);
      if (g) *g += plane.n * d / plane.sigma;
    }
    if (rms) *rms = std::sqrt((rl.squaredNorm() + rr.squaredNorm()) / 2);
    return cost;
  };
  Eigen::Matrix3d H;
  Eigen::Vector3d g;
  double rms = kNaN;
  double cost = evaluate(p, &H, &g, &rms);
  if (!std::isfinite(cost)) return e;
  int it = 0;
  for (; it < max_iterations; ++it) {
    const Eigen::Vector3d step = H.ldlt().solve(-g);
    if (!step.allFinite()) break;
    double scale = 1.0;
    bool accepted = false;
    for (int halvings = 0; halvings < 20; ++halvings, scale *= 0.5) {
      const Eigen::Vector3d q = p + scale * step;
      const double c = evaluate(q, nullptr, nullptr, nullptr);
      if (std::isfinite(c) && c <= cost) {
        p = q;
        accepted = true;
        break;
      }
    }
    if (!accepted) break;
    cost = evaluate(p, &H, &g, &rms);
    if ((scale * step).norm() < 1e-12 * std::max(1.0, p.norm())) break;
  }
  e.p = p;
  e.covariance = H.inverse();
  e.cost = cost;
  e.rms_px = rms;
  e.iterations = it;
  e.ok = p.allFinite() && e.covariance.allFinite();
  return e;
}

std::string sizeCheck(const models::Image& image, const models::PinholeCamera& camera,
                      const char* which) {
  if (image.empty() || image.width != camera.width() || image.height != camera.height()) {
    return std::string("the ") + which + " image is " + std::to_string(image.width) + "x" +
           std::to_string(image.height) + " but the calibration's " + which + " camera is " +
           std::to_string(camera.width()) + "x" + std::to_string(camera.height());
  }
  return {};
}

Eigen::Matrix3d rotationCovariance(const TrackedPose* object_pose, const Eigen::Matrix3d& R_to) {
  if (!object_pose) return Eigen::Matrix3d::Constant(kNaN);
  const Eigen::Matrix3d C = object_pose->covariance.bottomRightCorner<3, 3>();
  if (!C.allFinite()) return Eigen::Matrix3d::Constant(kNaN);
  return R_to * C * R_to.transpose();
}

struct Context {
  HoleRef hole;
  double radius_m = 0;
  Eigen::Isometry3d T_world_hole_prior;
  Eigen::Isometry3d T_left_hole_prior;
  Eigen::Isometry3d T_left_world;
  PlanePrior plane;
};

Context makeContext(const models::StereoRig& rig, const models::Environment& scene,
                    const std::string& feature, const Eigen::Isometry3d& T_world_left,
                    const FindOptions& options, const TrackedPose* object_pose) {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);
  Context c;
  c.hole = lookupHole(scene, feature);
  c.radius_m = 0.5 * c.hole.feature->diameter_m;
  c.T_left_world = models::inverse(T_world_left);
  c.T_world_hole_prior = scene.worldPose(feature);
  double plane_sigma = options.plane_prior_sigma_m;
  if (object_pose && object_pose->status == TrackStatus::kOk) {
    const Eigen::Isometry3d T_frame_hole = object_pose->T_frame_obj * c.hole.feature->T_obj_feature;
    if (object_pose->frame == "left_camera") {
      c.T_world_hole_prior = T_world_left * T_frame_hole;
    } else if (object_pose->frame == "world") {
      c.T_world_hole_prior = T_frame_hole;
    } else {
      throw std::invalid_argument("findHole: the object pose is in frame '" + object_pose->frame +
                                  "'; give it in 'world' or 'left_camera'");
    }
    if (plane_sigma == 0) {
      // Covariance of the hole centre from the object pose: delta = dt + dr x (R p), p the
      // feature's origin in the object (the lever arm), R = the object's rotation in frame.
      const Eigen::Matrix3d Ct = object_pose->covariance.topLeftCorner<3, 3>();
      const Eigen::Matrix3d Cr = object_pose->covariance.bottomRightCorner<3, 3>();
      const Eigen::Vector3d lever =
          object_pose->T_frame_obj.linear() * c.hole.feature->T_obj_feature.translation();
      Eigen::Matrix3d L;
      L << 0, -lever.z(), lever.y(), lever.z(), 0, -lever.x(), -lever.y(), lever.x(), 0;
      if (Ct.allFinite()) {
        const Eigen::Matrix3d Ch =
            Cr.allFinite() ? Eigen::Matrix3d(Ct + L * Cr * L.transpose()) : Ct;
        const Eigen::Vector3d n_world = c.T_world_hole_prior.linear().col(2);
        const Eigen::Vector3d n_frame = object_pose->frame == "left_camera"
                                            ? Eigen::Vector3d(c.T_left_world.linear() * n_world)
                                            : n_world;
        plane_sigma = std::sqrt(std::max(0.0, n_frame.dot(Ch * n_frame)));
      }
    }
  }
  c.T_left_hole_prior = c.T_left_world * c.T_world_hole_prior;
  if (plane_sigma > 0) {
    c.plane.used = true;
    c.plane.p0 = c.T_left_hole_prior.translation();
    c.plane.n = c.T_left_hole_prior.linear().col(2);
    c.plane.sigma = plane_sigma;
  }
  (void)rig;
  return c;
}

void fillResult(FindResult& r, const models::StereoRig& rig, const Context& c, const Estimate& e,
                const Eigen::Isometry3d& T_world_left, const std::string& feature,
                const TrackedPose* object_pose) {
  FindSummary& s = r.summary;
  s.iterations = e.iterations;
  s.final_cost = e.cost;
  s.plane_prior_used = c.plane.used;
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  if (auto px = rig.left.project(e.p)) s.left.reprojection_px = *px;
  if (auto px = rig.right.project(T_rl * e.p)) s.right.reprojection_px = *px;
  s.prior_offset_m = (e.p - c.T_left_hole_prior.translation()).norm();
  const Eigen::Matrix3d R_wl = T_world_left.linear();

  r.centre_left.name = r.centre_world.name = feature;
  r.centre_left.frame = "left_camera";
  r.centre_world.frame = "world";
  r.centre_left.p_m = e.p;
  r.centre_left.covariance_m2 = e.covariance;
  r.centre_world.p_m = T_world_left * e.p;
  r.centre_world.covariance_m2 = R_wl * e.covariance * R_wl.transpose();
  r.centre_left.residual_px = r.centre_world.residual_px = e.rms_px;
  r.centre_left.status = r.centre_world.status = TrackStatus::kOk;

  r.hole_left.object = r.hole_world.object = feature;
  r.hole_left.frame = "left_camera";
  r.hole_world.frame = "world";
  r.hole_left.T_frame_obj = c.T_left_hole_prior;
  r.hole_left.T_frame_obj.translation() = e.p;
  r.hole_world.T_frame_obj = T_world_left * r.hole_left.T_frame_obj;
  r.hole_left.covariance.setConstant(kNaN);
  r.hole_world.covariance.setConstant(kNaN);
  r.hole_left.covariance.topLeftCorner<3, 3>() = r.centre_left.covariance_m2;
  r.hole_world.covariance.topLeftCorner<3, 3>() = r.centre_world.covariance_m2;
  // Rotation: from the tracked object pose when given (converted to each frame).
  Eigen::Matrix3d R_world_from = Eigen::Matrix3d::Identity();
  if (object_pose && object_pose->frame == "left_camera") R_world_from = R_wl;
  const Eigen::Matrix3d Cw = rotationCovariance(object_pose, R_world_from);
  r.hole_world.covariance.bottomRightCorner<3, 3>() = Cw;
  r.hole_left.covariance.bottomRightCorner<3, 3>() = R_wl.transpose() * Cw * R_wl;
  if (Cw.allFinite()) {
    r.hole_world.covariance.topRightCorner<3, 3>().setZero();
    r.hole_world.covariance.bottomLeftCorner<3, 3>().setZero();
    r.hole_left.covariance.topRightCorner<3, 3>().setZero();
    r.hole_left.covariance.bottomLeftCorner<3, 3>().setZero();
  }
  r.hole_left.residual_px = r.hole_world.residual_px = e.rms_px;
  r.hole_left.status = r.hole_world.status = TrackStatus::kOk;
  s.status = TrackStatus::kOk;
}

FindResult failure(FindResult r, TrackStatus status, std::string message) {
  r.summary.status = status;
  r.summary.message = std::move(message);
  r.centre_left.status = r.centre_world.status = status;
  r.hole_left.status = r.hole_world.status = status;
  return r;
}

/// Triangulates (mL, mR) with covariances, optionally with the conic bias correction.
FindResult solve(const models::StereoRig& rig, const Context& c, FindResult r,
                 const Eigen::Isometry3d& T_world_left, const std::string& feature,
                 const FindOptions& options, const TrackedPose* object_pose, bool correct_bias) {
  FindSummary& s = r.summary;
  TriangulationOptions topt;
  topt.compute_covariance = false;
  const TriangulatedPoint first = triangulate(rig, s.left.measured_px, s.right.measured_px, topt);
  if (!first.ok()) {
    return failure(std::move(r), TrackStatus::kDegenerate,
                   "the two centres do not triangulate: " + std::string(toString(first.status)));
  }
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  Estimate e = refine(rig, s.left.measured_px, s.right.measured_px, s.left.covariance_px2,
                      s.right.covariance_px2, first.p_left_m, c.plane, options.max_iterations);
  if (!e.ok) return failure(std::move(r), TrackStatus::kDegenerate, "the refinement diverged");
  if (correct_bias) {
    const Eigen::Vector3d n_left = c.T_left_hole_prior.linear().col(2);
    for (int pass = 0; pass < 2; ++pass) {
      const CircleProjection pl = projectCircle(rig.left, e.p, n_left, c.radius_m);
      const CircleProjection pr =
          projectCircle(rig.right, T_rl * e.p, T_rl.linear() * n_left, c.radius_m);
      if (!pl.ok || !pr.ok) break;
      s.left.bias_px = pl.ellipse.centre_px - pl.centre_px;
      s.right.bias_px = pr.ellipse.centre_px - pr.centre_px;
      const Estimate next = refine(rig, s.left.measured_px - s.left.bias_px,
                                   s.right.measured_px - s.right.bias_px, s.left.covariance_px2,
                                   s.right.covariance_px2, e.p, c.plane, options.max_iterations);
      if (!next.ok) break;
      e = next;
    }
  }
  if (e.p.z() <= 0 || (T_rl * e.p).z() <= 0) {
    return failure(std::move(r), TrackStatus::kDegenerate, "the centre is behind a camera");
  }
  fillResult(r, rig, c, e, T_world_left, feature, object_pose);
  return r;
}

/// Grey level (channel mean) of `im` at (u, v), bilinear; NaN outside the image.
double greyAt(const models::Image& im, double u, double v) {
  if (!(u >= 0 && v >= 0 && u <= im.width - 1 && v <= im.height - 1)) return kNaN;
  const int x = std::min(static_cast<int>(u), im.width - 2);
  const int y = std::min(static_cast<int>(v), im.height - 2);
  const double fx = u - x, fy = v - y;
  const auto g = [&](int xx, int yy) {
    const std::uint8_t* px =
        im.data.data() + (static_cast<size_t>(yy) * im.width + xx) * im.channels;
    return im.channels == 3 ? (px[0] + px[1] + px[2]) / 3.0 : static_cast<double>(px[0]);
  };
  return (1 - fy) * ((1 - fx) * g(x, y) + fx * g(x + 1, y)) +
         fy * ((1 - fx) * g(x, y + 1) + fx * g(x + 1, y + 1));
}

/// Stereo fallback (find.hpp step 2b): the patch around a hole accepted in one image
/// (src) is found in the other (dst) by robust matching.
struct HoleMatch {
  bool ok = false;
  Eigen::Vector2d centre_px = Eigen::Vector2d::Constant(kNaN);
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Constant(kNaN);
  double matched_fraction = 0;  ///< Of the hole's contrast energy, at the result.
  double rms_dn = kNaN;         ///< Weighted RMS residual of the matched pixels.
  std::string why;              ///< Why not, when !ok.
};

/// 1-sigma error added to a matched centre (find.hpp step 2b), px.
constexpr double kMatchBiasPx = 0.25;

/// Tukey's biweight of r / tau (1 at 0, 0 beyond tau).
inline double tukey(double r, double tau) {
  const double t = r / tau;
  return std::abs(t) < 1 ? (1 - t * t) * (1 - t * t) : 0.0;
}

/// Matches the hole of `src_det` (in image `src` of camera `src_cam`) in `dst`: the template
/// T_k = I_src(c_src + k) (k on the integer grid of half-size ceil(a + max(3, 0.7 a))) against
/// I_dst(c + A k), A the Jacobian at c_src of the map src pixel -> dst pixel induced by the
/// plane (point plane_p_src, normal plane_n_src; the face the hole is drilled in; the two
/// cameras see the same grey levels, so no gain or offset). Residuals r_k beyond
/// tau = options.match_outlier_dn get no weight (Tukey's biweight), so what hides part of the
/// hole in dst (the held bolt) drops out. The positions `search_px` (the epipolar band)
/// within `radius_px` of `dst_centre0` are scored by the matched fraction of the hole's
/// contrast energy sum_k e_k tukey(r_k) / sum_k e_k, e_k = (T_k - F)^2 (F the face level,
/// the median of the template outside the rim); Gauss-Newton (IRLS) on c from the 4 best
/// separated maxima; the first refined centre with a matched fraction of at least
/// options.min_matched_fraction, a weighted RMS residual of at most
/// detection.max_model_rms_dn and that `accept` (stereo geometry and prior) takes wins.
template <typename Accept>
HoleMatch matchHole(const models::PinholeCamera& src_cam, const models::Image& src,
                    const models::PinholeCamera& dst_cam, const models::Image& dst,
                    const Eigen::Isometry3d& T_dst_src, const HoleDetection& src_det,
                    const Eigen::Vector3d& plane_p_src, const Eigen::Vector3d& plane_n_src,
                    const std::vector<Eigen::Vector2d>& search_px,
                    const Eigen::Vector2d& dst_centre0, double radius_px,
                    const FindOptions& options, Accept&& accept) {
  HoleMatch m;
  const Ellipse& e = src_det.ellipse;
  const Eigen::Vector2d c_src = e.centre_px;
  // The plane-induced map and its Jacobian (central differences of 1 px).
  const auto map = [&](const Eigen::Vector2d& x) -> std::optional<Eigen::Vector2d> {
    const models::Unprojection u = src_cam.unproject(x);
    if (!u.converged()) return std::nullopt;
    const double den = plane_n_src.dot(u.ray_cam);
    if (std::abs(den) < 1e-9) return std::nullopt;
    const double t = plane_n_src.dot(plane_p_src) / den;
    if (!(t > 0)) return std::nullopt;
    return dst_cam.project(T_dst_src * (t * u.ray_cam));
  };
  Eigen::Matrix2d A;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector2d d = Eigen::Vector2d::Unit(k);
    const auto xp = map(c_src + d), xm = map(c_src - d);
    if (!xp || !xm) {
      m.why = "the face plane does not map the hole into the other image";
      return m;
    }
    A.col(k) = 0.5 * (*xp - *xm);
  }
  // Template.
  const double a = e.semi_major_px;
  const int h = static_cast<int>(std::ceil(a + std::max(3.0, 0.7 * a)));
  std::vector<Eigen::Vector2d> mapped;
  std::vector<double> T, outside;
  for (int dy = -h; dy <= h; ++dy) {
    for (int dx = -h; dx <= h; ++dx) {
      const Eigen::Vector2d k(dx, dy);
      const double t = greyAt(src, c_src.x() + dx, c_src.y() + dy);
      if (!std::isfinite(t)) continue;
      mapped.push_back(A * k);
      T.push_back(t);
      // Outside the rim by more than 1 px: the face.
      const Eigen::Vector2d q = Eigen::Rotation2Dd(-e.angle_rad) * k;
      const double rho = std::hypot(q.x() / (e.semi_major_px + 1), q.y() / (e.semi_minor_px + 1));
      if (rho > 1) outside.push_back(t);
    }
  }
  if (outside.size() < 8) {
    m.why = "the template around the hole leaves the image";
    return m;
  }
  std::nth_element(outside.begin(), outside.begin() + outside.size() / 2, outside.end());
  const double F = outside[outside.size() / 2];
  const int n = static_cast<int>(T.size());
  std::vector<double> energy(n);
  double energy_sum = 0;
  for (int i = 0; i < n; ++i) energy_sum += energy[i] = (T[i] - F) * (T[i] - F);
  if (!(energy_sum > 0)) {
    m.why = "the template has no contrast";
    return m;
  }
  const double tau = options.match_outlier_dn;
  // Matched and contradicted fractions of the hole's contrast energy at dst centre c:
  // matched where dst agrees with the template (Tukey weight), contradicted where dst shows
  // the bare face (|J - F| < tau) where the template has hole contrast (|T - F| >= tau): a
  // hidden part of the hole shows the occluder, not the face. -1 when half the template
  // leaves the image.
  struct Score {
    double matched = -1, contradicted = 1;
    double value() const { return matched - contradicted; }
  };
  const auto evaluate = [&](const Eigen::Vector2d& c) {
    Score sc;
    int valid = 0;
    double matched = 0, contradicted = 0;
    for (int i = 0; i < n; ++i) {
      const double j = greyAt(dst, c.x() + mapped[i].x(), c.y() + mapped[i].y());
      if (!std::isfinite(j)) continue;
      ++valid;
      const double w = tukey(j - T[i], tau);
      matched += energy[i] * w;
      if (w == 0 && std::abs(j - F) < tau && std::abs(T[i] - F) >= tau) contradicted += energy[i];
    }
    if (valid < n / 2) return sc;
    sc.matched = matched / energy_sum;
    sc.contradicted = contradicted / energy_sum;
    return sc;
  };
  struct Scored {
    Eigen::Vector2d c;
    Score score;
  };
  std::vector<Scored> grid;
  for (const Eigen::Vector2d& c : search_px) {
    if ((c - dst_centre0).norm() > radius_px) continue;
    const Score sc = evaluate(c);
    if (sc.matched > 0) grid.push_back({c, sc});
  }
  std::sort(grid.begin(), grid.end(),
            [](const Scored& x, const Scored& y) { return x.score.value() > y.score.value(); });
  std::vector<Scored> maxima;
  for (const Scored& g : grid) {
    if (static_cast<int>(maxima.size()) >= 4) break;
    bool near = false;
    for (const Scored& o : maxima) near = near || (o.c - g.c).norm() < std::max(2.0, a);
    if (!near) maxima.push_back(g);
  }
  std::string last = "no position of the other image matches the hole's patch";
  for (const Scored& start : maxima) {
    // Sub-pixel: the best of a 0.1 px grid over +-0.6 px, twice (the score is piecewise
    // smooth, which Gauss-Newton on the redescending weights does not handle).
    Eigen::Vector2d c = start.c;
    Score best = start.score;
    for (const double step : {0.2, 0.05}) {
      const Eigen::Vector2d c0 = c;
      for (int iy = -6; iy <= 6; ++iy) {
        for (int ix = -6; ix <= 6; ++ix) {
          const Eigen::Vector2d q = c0 + step * Eigen::Vector2d(ix, iy);
          const Score sc = evaluate(q);
          if (sc.value() > best.value()) {
            best = sc;
            c = q;
          }
        }
      }
    }
    // Covariance of c: Gauss-Newton normal matrix of the weighted residuals at c.
    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
    double wr2 = 0, wsum = 0;
    for (int i = 0; i < n; ++i) {
      const double u = c.x() + mapped[i].x(), v = c.y() + mapped[i].y();
      const double j = greyAt(dst, u, v);
      const double gu = greyAt(dst, u + 0.5, v) - greyAt(dst, u - 0.5, v);
      const double gv = greyAt(dst, u, v + 0.5) - greyAt(dst, u, v - 0.5);
      if (!std::isfinite(j) || !std::isfinite(gu) || !std::isfinite(gv)) continue;
      const double r = j - T[i];
      const double w = tukey(r, tau);
      if (w <= 0) continue;
      const Eigen::Vector2d d(gu, gv);
      H += w * d * d.transpose();
      wr2 += w * r * r;
      wsum += w;
    }
    const double fraction = best.matched;
    const double s2 = wr2 / std::max(1.0, wsum - 2);
    const double rms = std::sqrt(s2);
    char buf[200];
    if (best.contradicted > options.max_contradicted_fraction) {
      std::snprintf(buf, sizeof buf,
                    "the best match at (%.1f, %.1f) shows the bare face where %.0f%% of the "
                    "hole's contrast is (at most %.0f%%)",
                    c.x(), c.y(), 100 * best.contradicted, 100 * options.max_contradicted_fraction);
      last = buf;
      continue;
    }
    if (fraction < options.min_matched_fraction) {
      std::snprintf(buf, sizeof buf,
                    "the best match at (%.1f, %.1f) explains %.0f%% of the hole's contrast "
                    "(at least %.0f%%)",
                    c.x(), c.y(), 100 * fraction, 100 * options.min_matched_fraction);
      last = buf;
      continue;
    }
    if (rms > options.detection.max_model_rms_dn) {
      std::snprintf(buf, sizeof buf,
                    "the match at (%.1f, %.1f) leaves %.1f grey levels RMS (at most %.1f)", c.x(),
                    c.y(), rms, options.detection.max_model_rms_dn);
      last = buf;
      continue;
    }
    std::string why;
    if (!accept(c, why)) {
      std::snprintf(buf, sizeof buf, "the match at (%.1f, %.1f) ", c.x(), c.y());
      last = buf + why;
      continue;
    }
    const Eigen::Matrix2d cov_match = s2 * H.inverse();
    if (!cov_match.allFinite()) continue;
    m.ok = true;
    m.centre_px = c;
    // The result inherits the src centre's error (mapped) plus the matching's own, plus
    // kMatchBiasPx^2: the bore seen through the hole is deeper than the rim, so its part of
    // the template matches with a smaller disparity (-0.2 px on unhidden holes at 1.55 m).
    m.covariance_px2 = A * src_det.centre_covariance_px2 * A.transpose() + cov_match +
                       kMatchBiasPx * kMatchBiasPx * Eigen::Matrix2d::Identity();
    m.matched_fraction = fraction;
    m.rms_dn = rms;
    return m;
  }
  m.why = last;
  return m;
}

/// Stereo pairing of the coarse candidates (find.hpp step 2): every left x right pair is
/// triangulated; pairs with an RMS reprojection residual above max_pair_residual_px or
/// farther than 4 sigmas from the prior centre (laterally sigma = prior_sigma_m, along the
/// line of sight sigma_z with the calibration's disparity error) are refused; the others are
/// ranked by cost = -2 ln(score_l) - 2 ln(score_r) + (lateral / sigma)^2 / 2 +
/// (along / sigma_z)^2 / 2 + (residual / 2 px)^2 / 2 and refined in that order
/// (refineHole) until both images accept.
void pairCandidates(const models::StereoRig& rig, const models::Image& left,
                    const models::Image& right, const Context& c, const FindOptions& options,
                    const HoleDetectionOptions& dl, const HoleDetectionOptions& dr,
                    FindSummary& s) {
  const auto& cl = s.left.detection.candidates;
  const auto& cr = s.right.detection.candidates;
  if (cl.empty() || cr.empty()) return;
  struct Pair {
    size_t i, j;
    double cost;
    Eigen::Vector3d p;
  };
  std::vector<Pair> pairs;
  TriangulationOptions topt;
  topt.compute_covariance = false;
  const Eigen::Vector3d p0 = c.T_left_hole_prior.translation();
  const double sigma = options.prior_sigma_m > 0 ? options.prior_sigma_m : 0.05;
  const double fb = rig.left.fx() * rig.T_left_right.translation().norm();
  const double sigma_z = std::hypot(
      sigma, p0.squaredNorm() / std::max(1e-9, fb) * options.calibration_disparity_sigma_px);
  const Eigen::Vector3d ray = p0.normalized();
  constexpr double kResidualSigmaPx = 2.0;
  // The stereo and prior gates of a pair of centres; on false `why` says which failed.
  const auto gate = [&](const Eigen::Vector2d& pl, const Eigen::Vector2d& pr, TriangulatedPoint& t,
                        double& lateral, double& along, std::string* why) {
    t = triangulate(rig, pl, pr, topt);
    char buf[200];
    if (!t.ok()) {
      if (why) *why = "does not triangulate with the other image's centre";
      return false;
    }
    if (t.reprojection_error_px > options.max_pair_residual_px) {
      std::snprintf(buf, sizeof buf, "is %.1f px RMS off the epipolar geometry (at most %.1f)",
                    t.reprojection_error_px, options.max_pair_residual_px);
      if (why) *why = buf;
      return false;
    }
    const Eigen::Vector3d d = t.p_left_m - p0;
    along = d.dot(ray);
    lateral = (d - along * ray).norm();
    if (lateral > 4 * sigma * std::sqrt(2.0) || std::abs(along) > 4 * sigma_z) {
      std::snprintf(buf, sizeof buf,
                    "triangulates %.0f mm across and %.0f mm along the line of sight from the "
                    "prior (4 sigma: %.0f and %.0f mm)",
                    1e3 * lateral, 1e3 * along, 1e3 * 4 * sigma * std::sqrt(2.0),
                    1e3 * 4 * sigma_z);
      if (why) *why = buf;
      return false;
    }
    return true;
  };
  for (size_t i = 0; i < cl.size(); ++i) {
    for (size_t j = 0; j < cr.size(); ++j) {
      if (!(cl[i].score > 0 && cr[j].score > 0)) continue;
      TriangulatedPoint t;
      double lateral = 0, along = 0;
      if (!gate(cl[i].centre_px, cr[j].centre_px, t, lateral, along, nullptr)) continue;
      const double res = t.reprojection_error_px / kResidualSigmaPx;
      const double cost = -2 * std::log(cl[i].score) - 2 * std::log(cr[j].score) +
                          0.5 * std::pow(lateral / sigma, 2) + 0.5 * std::pow(along / sigma_z, 2) +
                          0.5 * res * res;
      pairs.push_back({i, j, cost, t.p_left_m});
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& a, const Pair& b) { return a.cost < b.cost; });
  // Start of the fine fit: the candidate's centre with the size and shape of the circle
  // at the pair's triangulated depth (the prior's normal).
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  const Eigen::Vector3d n0 = c.T_left_hole_prior.linear().col(2);
  const auto start = [&](const Ellipse& predicted, const HoleCandidate& k, const Eigen::Vector3d& p,
                         bool is_left) {
    Ellipse e = predicted;
    const CircleProjection cp =
        is_left ? projectCircle(rig.left, p, n0, c.radius_m)
                : projectCircle(rig.right, T_rl * p, T_rl.linear() * n0, c.radius_m);
    if (cp.ok) e = cp.ellipse;
    e.centre_px = k.centre_px;
    return e;
  };
  // Fine fits of the tried pairs, kept for the fallback (one per side and pair).
  struct Tried {
    HoleDetection a, b;
    Eigen::Vector3d p;
  };
  std::vector<Tried> tried;
  for (const Pair& p : pairs) {
    if (static_cast<int>(tried.size()) >= options.max_pairs_tried) break;
    Tried t;
    t.p = p.p;
    const Ellipse start_l = start(s.left.predicted, cl[p.i], p.p, true);
    const Ellipse start_r = start(s.right.predicted, cr[p.j], p.p, false);
    t.a = refineHole(left, start_l, s.left.predicted, dl);
    if (t.a.ok()) t.b = refineHole(right, start_r, s.right.predicted, dr);
    // The rim's size at the pair's depth is known to ~1%: a fit far from it has locked onto
    // something else (the exit rim seen through the bore); it is fitted again with the size
    // and shape held at the pair's, and refused if that fails too (find.hpp step 2).
    for (auto [det, st] : {std::pair{&t.a, &start_l}, std::pair{&t.b, &start_r}}) {
      if (!det->ok()) continue;
      const double mismatch = det->ellipse.semi_major_px / st->semi_major_px - 1;
      if (std::abs(mismatch) <= options.max_size_mismatch) continue;
      const bool is_left = det == &t.a;
      HoleDetectionOptions held = is_left ? dl : dr;
      held.fit_scale_min_px = held.free_shape_min_px = std::numeric_limits<double>::infinity();
      HoleDetection again = refineHole(is_left ? left : right, *st,
                                       is_left ? s.left.predicted : s.right.predicted, held);
      if (again.ok()) {
        *det = std::move(again);
        continue;
      }
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "rejected the ellipse at (%.1f, %.1f): its semi-major axis %.2f px is %+.0f%% "
                    "off the %.2f px of the rim at the pair's depth (at most %.0f%%)",
                    det->ellipse.centre_px.x(), det->ellipse.centre_px.y(),
                    det->ellipse.semi_major_px, 100 * mismatch, st->semi_major_px,
                    100 * options.max_size_mismatch);
      det->status = HoleDetectionStatus::kNotFound;
      det->reason = buf;
    }
    // The two images of one hole have the same noise and a similar model mismatch: a fit
    // that leaves much more than the other has something else in its patch (the held
    // bolt's end over the rim), and is refused (find.hpp step 2).
    if (t.a.ok() && t.b.ok()) {
      HoleDetection& worse = t.a.model_rms_dn > t.b.model_rms_dn ? t.a : t.b;
      const double other = std::min(t.a.model_rms_dn, t.b.model_rms_dn);
      if (worse.model_rms_dn > options.max_model_rms_ratio * other) {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "rejected the ellipse at (%.1f, %.1f): its patch model leaves %.1f grey "
                      "levels RMS, more than %.1f x the other image's %.1f",
                      worse.ellipse.centre_px.x(), worse.ellipse.centre_px.y(), worse.model_rms_dn,
                      options.max_model_rms_ratio, other);
        worse.status = HoleDetectionStatus::kNotFound;
        worse.reason = buf;
        // The hole is partly hidden in that image: other pairs would only pair look-alikes;
        // step 2b matches the accepted fit into the other image instead.
        tried.push_back(std::move(t));
        break;
      }
    }
    if (t.a.ok() && t.b.ok()) {
      t.a.candidates = cl;
      t.b.candidates = cr;
      s.left.detection = std::move(t.a);
      s.right.detection = std::move(t.b);
      return;
    }
    tried.push_back(std::move(t));
  }
  // Step 2b: a hole accepted in the left image whose partner in the right image is hidden in
  // part (the held bolt in front of it) is matched into the right image, and vice versa.
  std::string match_why;
  if (options.match_partly_hidden) {
    struct Source {
      bool left;
      const HoleDetection* det;
      Eigen::Vector3d p;
    };
    std::vector<Source> sources;
    for (const Tried& t : tried) {
      if (t.a.ok()) sources.push_back({true, &t.a, t.p});
      if (t.b.ok()) sources.push_back({false, &t.b, t.p});
    }
    // The single-image detections (every candidate refined in order) when no pair gave one.
    for (const FindView* v : {&s.left, &s.right}) {
      if (!v->detection.ok()) continue;
      // Depth of the prior, on the ray of the detected centre.
      sources.push_back({v == &s.left, &v->detection, p0});
    }
    const Eigen::Vector3d n_left = n0;
    std::vector<Eigen::Vector2d> done_left, done_right;
    for (const Source& src : sources) {
      auto& done = src.left ? done_left : done_right;
      bool seen = false;
      for (const auto& d : done) seen = seen || (d - src.det->ellipse.centre_px).norm() < 0.5;
      if (seen) continue;
      done.push_back(src.det->ellipse.centre_px);
      const models::PinholeCamera& cam_s = src.left ? rig.left : rig.right;
      const models::PinholeCamera& cam_d = src.left ? rig.right : rig.left;
      const Eigen::Isometry3d T_ds = src.left ? T_rl : T_rl.inverse();
      const Eigen::Vector3d plane_p = src.left ? src.p : Eigen::Vector3d(T_rl * src.p);
      const Eigen::Vector3d plane_n = src.left ? n_left : Eigen::Vector3d(T_rl.linear() * n_left);
      FindView& vd = src.left ? s.right : s.left;
      const double radius = src.left ? dr.search_radius_px : dl.search_radius_px;
      // Search positions: the epipolar band of the source centre, depths within the prior's
      // gate along the line of sight, +-2 px across the line (calibration error).
      std::vector<Eigen::Vector2d> band;
      {
        const models::Unprojection u = cam_s.unproject(src.det->ellipse.centre_px);
        const Eigen::Vector3d p0s = src.left ? p0 : Eigen::Vector3d(T_rl * p0);
        const double t0 = u.converged() ? p0s.dot(u.ray_cam) : 0.0;
        const double reach = 4 * sigma_z;
        // Step: 0.25 px of disparity, fb / z^2 px per metre.
        const double dt = std::max(1e-4, 0.25 * t0 * t0 / std::max(1e-9, fb));
        bool have_prev = false;
        Eigen::Vector2d prev = Eigen::Vector2d::Zero();
        for (double t = std::max(0.05, t0 - reach); u.converged() && t <= t0 + reach; t += dt) {
          const auto x = cam_d.project(T_ds * (t * u.ray_cam));
          if (!x) continue;
          if (have_prev && (*x - prev).norm() > 1e-9) {
            const Eigen::Vector2d dir = (*x - prev).normalized();
            const Eigen::Vector2d across(-dir.y(), dir.x());
            for (double o = -2.0; o <= 2.0 + 1e-9; o += 0.5) band.push_back(*x + o * across);
          }
          prev = *x;
          have_prev = true;
        }
      }
      const auto accept = [&](const Eigen::Vector2d& c, std::string& why) {
        TriangulatedPoint t;
        double lateral = 0, along = 0;
        return src.left ? gate(src.det->ellipse.centre_px, c, t, lateral, along, &why)
                        : gate(c, src.det->ellipse.centre_px, t, lateral, along, &why);
      };
      const HoleMatch m =
          matchHole(cam_s, src.left ? left : right, cam_d, src.left ? right : left, T_ds, *src.det,
                    plane_p, plane_n, band, vd.predicted.centre_px, radius, options, accept);
      if (!m.ok) {
        if (match_why.empty()) {
          char buf[120];
          std::snprintf(buf, sizeof buf, "; the hole found in the %s image at (%.1f, %.1f) ",
                        src.left ? "left" : "right", src.det->ellipse.centre_px.x(),
                        src.det->ellipse.centre_px.y());
          match_why = buf + std::string("was not found in the other by matching: ") + m.why;
        }
        continue;
      }
      HoleDetection ds = *src.det;
      HoleDetection dd;
      dd.status = HoleDetectionStatus::kOk;
      dd.ellipse = vd.predicted;
      dd.ellipse.centre_px = m.centre_px;
      dd.centre_covariance_px2 = m.covariance_px2;
      dd.model_rms_dn = m.rms_dn;
      dd.contrast_dn = ds.contrast_dn * m.matched_fraction;
      ds.candidates = src.left ? cl : cr;
      dd.candidates = src.left ? cr : cl;
      FindView& vs = src.left ? s.left : s.right;
      vs.detection = std::move(ds);
      vd.detection = std::move(dd);
      vd.matched = true;
      vd.matched_fraction = m.matched_fraction;
      return;
    }
  }
  // No consistent pair: report it on both sides unless a side already failed.
  const std::string why =
      (pairs.empty() ? "no left/right pair of rim candidates is consistent with the "
                       "stereo geometry and the prior"
                     : "no consistent left/right pair of rim candidates passed the fit") +
      match_why;
  for (FindView* v : {&s.left, &s.right}) {
    if (!v->detection.ok()) {
      if (!match_why.empty()) v->detection.reason += match_why;
      continue;
    }
    v->detection.status = HoleDetectionStatus::kNotFound;
    v->detection.reason = why;
  }
}

/// Image angle (from +u towards +v) of the lines of constant bore shading of a hole at
/// `centre_cam` with axis `normal_cam`: the image direction, at the centre, of the line of
/// sight projected onto the hole's face (a ray entering the rim at a point travels along it
/// to the wall; the wall point it meets, and so its shading, is the same along that line).
/// NaN when the hole is seen along its axis (no direction) or does not project.
double shadingAngle(const models::PinholeCamera& camera, const Eigen::Vector3d& centre_cam,
                    const Eigen::Vector3d& normal_cam) {
  const auto j = camera.projectWithJacobians(centre_cam);
  if (!j || !(centre_cam.norm() > 0)) return kNaN;
  const Eigen::Vector3d d = centre_cam.normalized();
  const Eigen::Vector3d n = normal_cam.normalized();
  const Eigen::Vector3d t = d - d.dot(n) * n;
  if (t.norm() < 1e-3) return kNaN;
  const Eigen::Vector2d image = j->d_pixel_d_point * t.normalized();
  if (!(image.norm() > 0)) return kNaN;
  return std::atan2(image.y(), image.x());
}

std::string mm3(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.2f, %.2f, %.2f)", 1e3 * v.x(), 1e3 * v.y(), 1e3 * v.z());
  return buf;
}

}  // namespace

bool FindOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& m) {
    if (why) *why = "FindOptions: " + m;
    return false;
  };
  if (!detection.isValid(why)) return false;
  if (!(extra_sigma_px >= 0 && std::isfinite(extra_sigma_px)))
    return fail("extra_sigma_px must be finite and >= 0");
  if (!(manual_sigma_px > 0 && std::isfinite(manual_sigma_px)))
    return fail("manual_sigma_px must be finite and > 0");
  if (!(plane_prior_sigma_m >= 0 && std::isfinite(plane_prior_sigma_m)))
    return fail("plane_prior_sigma_m must be finite and >= 0");
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!(prior_sigma_m >= 0 && std::isfinite(prior_sigma_m)))
    return fail("prior_sigma_m must be finite and >= 0");
  if (!(max_search_radius_px > 0 && max_search_radius_px <= 200))
    return fail("max_search_radius_px must be in (0, 200]");
  if (!(max_pair_residual_px > 0)) return fail("max_pair_residual_px must be > 0");
  if (!(calibration_disparity_sigma_px >= 0 && std::isfinite(calibration_disparity_sigma_px)))
    return fail("calibration_disparity_sigma_px must be finite and >= 0");
  if (max_pairs_tried < 1) return fail("max_pairs_tried must be >= 1");
  if (!(max_model_rms_ratio >= 1 && std::isfinite(max_model_rms_ratio)))
    return fail("max_model_rms_ratio must be finite and >= 1");
  if (!(max_size_mismatch > 0 && std::isfinite(max_size_mismatch)))
    return fail("max_size_mismatch must be finite and > 0");
  if (!(match_outlier_dn > 0 && std::isfinite(match_outlier_dn)))
    return fail("match_outlier_dn must be finite and > 0");
  if (!(min_matched_fraction > 0 && min_matched_fraction <= 1))
    return fail("min_matched_fraction must be in (0, 1]");
  if (!(max_contradicted_fraction >= 0 && max_contradicted_fraction <= 1))
    return fail("max_contradicted_fraction must be in [0, 1]");
  return true;
}

std::string FindSummary::report() const {
  std::ostringstream s;
  s << (manual ? "manual" : "auto") << " find: " << toString(status);
  if (status != TrackStatus::kOk) {
    s << ": " << message;
    return s.str();
  }
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "; left centre (%.2f, %.2f) px, right (%.2f, %.2f) px, conic bias %.3f/%.3f px, "
                "%d iterations, cost %.3g%s",
                left.measured_px.x(), left.measured_px.y(), right.measured_px.x(),
                right.measured_px.y(), left.bias_px.norm(), right.bias_px.norm(), iterations,
                final_cost, plane_prior_used ? ", with the plane prior" : "");
  s << buf;
  return s.str();
}

std::string holeNames(const models::Environment& scene) {
  std::string out;
  for (const models::Object& o : scene.objects()) {
    for (const models::Feature& f : o.features) {
      if (f.type != models::FeatureType::Hole) continue;
      if (!out.empty()) out += ", ";
      out += f.name;
    }
  }
  return out;
}

FindResult findHole(const models::StereoRig& rig, const models::Image& left,
                    const models::Image& right, const models::Environment& scene,
                    const std::string& feature, const Eigen::Isometry3d& T_world_left,
                    const FindOptions& options, const TrackedPose* object_pose) {
  const Context c = makeContext(rig, scene, feature, T_world_left, options, object_pose);
  FindResult r;
  FindSummary& s = r.summary;
  for (const std::string& problem :
       {sizeCheck(left, rig.left, "left"), sizeCheck(right, rig.right, "right")}) {
    if (!problem.empty()) return failure(std::move(r), TrackStatus::kInvalidInput, problem);
  }
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  const Eigen::Vector3d p0 = c.T_left_hole_prior.translation();
  const Eigen::Vector3d n0 = c.T_left_hole_prior.linear().col(2);
  const CircleProjection pl = projectCircle(rig.left, p0, n0, c.radius_m);
  const CircleProjection pr = projectCircle(rig.right, T_rl * p0, T_rl.linear() * n0, c.radius_m);
  if (!pl.ok || !pr.ok) {
    return failure(
        std::move(r), TrackStatus::kNotFound,
        "the prior puts " + feature + " behind the " + (pl.ok ? "right" : "left") + " camera");
  }
  s.left.predicted = pl.ellipse;
  s.right.predicted = pr.ellipse;
  HoleDetectionOptions dl = options.detection, dr = options.detection;
  if (options.prior_sigma_m > 0) {
    const Eigen::Vector3d p0r = T_rl * p0;
    const double fl = std::max(rig.left.fx(), rig.left.fy()),
                 fr = std::max(rig.right.fx(), rig.right.fy());
    dl.search_radius_px =
        std::min(options.max_search_radius_px,
                 std::max(dl.search_radius_px, 3 * fl * options.prior_sigma_m / p0.z()));
    dr.search_radius_px =
        std::min(options.max_search_radius_px,
                 std::max(dr.search_radius_px, 3 * fr * options.prior_sigma_m / p0r.z()));
  }
  // The lines of constant bore shading in each image (hole_detection.hpp, "Rim model").
  dl.shading_angle_rad = shadingAngle(rig.left, p0, n0);
  dr.shading_angle_rad = shadingAngle(rig.right, T_rl * p0, T_rl.linear() * n0);
  // The exit (or the floor) of the bore, depth_m along the axis: where it shows through.
  if (const double depth = c.hole.feature->depth_m; depth > 0) {
    const Eigen::Vector3d q0 = p0 + depth * n0;
    const CircleProjection el = projectCircle(rig.left, q0, n0, c.radius_m);
    const CircleProjection er = projectCircle(rig.right, T_rl * q0, T_rl.linear() * n0, c.radius_m);
    if (el.ok) {
      dl.exit_offset_px = el.ellipse.centre_px - pl.ellipse.centre_px;
      dl.exit_scale = el.ellipse.semi_major_px / pl.ellipse.semi_major_px;
    }
    if (er.ok) {
      dr.exit_offset_px = er.ellipse.centre_px - pr.ellipse.centre_px;
      dr.exit_scale = er.ellipse.semi_major_px / pr.ellipse.semi_major_px;
    }
  }
  s.left.detection = detectHole(left, pl.ellipse, dl);
  s.right.detection = detectHole(right, pr.ellipse, dr);
  if (options.detection.method == HoleDetectionMethod::kRimModel) {
    pairCandidates(rig, left, right, c, options, dl, dr, s);
  }
  if (!s.left.detection.ok() || !s.right.detection.ok()) {
    std::string why;
    for (const auto* v : {&s.left, &s.right}) {
      if (v->detection.ok()) continue;
      if (!why.empty()) why += "; ";
      why += std::string(v == &s.left ? "left" : "right") + " image: " + v->detection.reason;
    }
    const bool invalid = s.left.detection.status == HoleDetectionStatus::kInvalidInput ||
                         s.right.detection.status == HoleDetectionStatus::kInvalidInput;
    return failure(std::move(r), invalid ? TrackStatus::kInvalidInput : TrackStatus::kNotFound,
                   feature + " not found: " + why);
  }
  const Eigen::Matrix2d extra =
      options.extra_sigma_px * options.extra_sigma_px * Eigen::Matrix2d::Identity();
  for (FindView* v : {&s.left, &s.right}) {
    v->measured_px = v->detection.ellipse.centre_px;
    v->covariance_px2 = v->detection.centre_covariance_px2 + extra;
  }
  return solve(rig, c, std::move(r), T_world_left, feature, options, object_pose,
               options.correct_conic_bias);
}

FindResult findHoleManual(const models::StereoRig& rig, const Eigen::Vector2d& pixel_left,
                          const Eigen::Vector2d& pixel_right, const models::Environment& scene,
                          const std::string& feature, const Eigen::Isometry3d& T_world_left,
                          const FindOptions& options) {
  const Context c = makeContext(rig, scene, feature, T_world_left, options, nullptr);
  FindResult r;
  FindSummary& s = r.summary;
  s.manual = true;
  if (!pixel_left.allFinite() || !pixel_right.allFinite()) {
    return failure(std::move(r), TrackStatus::kInvalidInput, "a manual pixel is not finite");
  }
  for (const auto& [px, cam, which] :
       {std::tuple{pixel_left, &rig.left, "left"}, std::tuple{pixel_right, &rig.right, "right"}}) {
    if (!cam->inImage(px)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "the %s pixel (%.1f, %.1f) is outside the %dx%d image", which,
                    px.x(), px.y(), cam->width(), cam->height());
      return failure(std::move(r), TrackStatus::kInvalidInput, buf);
    }
  }
  const Eigen::Isometry3d T_rl = rig.T_right_left();
  const Eigen::Vector3d p0 = c.T_left_hole_prior.translation();
  const Eigen::Vector3d n0 = c.T_left_hole_prior.linear().col(2);
  if (const auto pl = projectCircle(rig.left, p0, n0, c.radius_m); pl.ok)
    s.left.predicted = pl.ellipse;
  if (const auto pr = projectCircle(rig.right, T_rl * p0, T_rl.linear() * n0, c.radius_m); pr.ok)
    s.right.predicted = pr.ellipse;
  const Eigen::Matrix2d cov =
      options.manual_sigma_px * options.manual_sigma_px * Eigen::Matrix2d::Identity();
  s.left.measured_px = pixel_left;
  s.right.measured_px = pixel_right;
  s.left.covariance_px2 = s.right.covariance_px2 = cov;
  return solve(rig, c, std::move(r), T_world_left, feature, options, nullptr, false);
}

std::string updateEnvironment(models::Environment& scene, const std::string& feature,
                              const FindResult& result) {
  if (!result.ok()) {
    throw std::invalid_argument("updateEnvironment: the Find of " + feature + " did not succeed (" +
                                result.summary.message + ")");
  }
  return updateEnvironment(scene, feature, result.hole_world.T_frame_obj);
}

std::string updateEnvironment(models::Environment& scene, const std::string& feature,
                              const Eigen::Isometry3d& T_new) {
  const HoleRef h = lookupHole(scene, feature);
  const Eigen::Vector3d before = scene.worldPose(feature).translation();
  try {
    scene.setWorldPose(feature, T_new);
    return "moved " + feature + " by " + mm3(T_new.translation() - before) + " mm (world)";
  } catch (const std::invalid_argument&) {
    // The object moves rigidly so that its hole lands on T_new: position and axis (the
    // axis is the measured one when Find had the object's tracked pose, else the DB's,
    // and then the object only translates).
    const Eigen::Isometry3d T_world_obj_old = scene.worldPose(h.owner->name);
    const Eigen::Isometry3d T_hole_obj = scene.worldPose(feature).inverse() * T_world_obj_old;
    Eigen::Isometry3d T_world_obj = T_new * T_hole_obj;
    T_world_obj.linear() = Eigen::Quaterniond(T_world_obj.linear()).normalized().toRotationMatrix();
    scene.setWorldPose(h.owner->name, T_world_obj);
    const Eigen::Vector3d delta = T_world_obj.translation() - T_world_obj_old.translation();
    const double turn_deg =
        Eigen::AngleAxisd(T_world_obj_old.linear().transpose() * T_world_obj.linear()).angle() *
        180.0 / std::numbers::pi;
    char turn[48];
    std::snprintf(turn, sizeof turn, " and turned it by %.2f deg", turn_deg);
    return "the hole moved too far off its face to stay drilled; moved its object " +
           h.owner->name + " by " + mm3(delta) + " mm (world)" + turn + " instead";
  }
}

}  // namespace linework::vision
