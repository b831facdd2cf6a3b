// Find (auto and manual); see find.hpp for the method.
#include "linework/vision/find.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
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
  for (size_t i = 0; i < cl.size(); ++i) {
    for (size_t j = 0; j < cr.size(); ++j) {
      if (!(cl[i].score > 0 && cr[j].score > 0)) continue;
      const TriangulatedPoint t = triangulate(rig, cl[i].centre_px, cr[j].centre_px, topt);
      if (!t.ok() || t.reprojection_error_px > options.max_pair_residual_px) continue;
      const Eigen::Vector3d d = t.p_left_m - p0;
      const double along = d.dot(ray);
      const double lateral = (d - along * ray).norm();
      if (lateral > 4 * sigma * std::sqrt(2.0) || std::abs(along) > 4 * sigma_z) continue;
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
  int tried = 0;
  for (const Pair& p : pairs) {
    if (tried++ >= options.max_pairs_tried) break;
    HoleDetection a =
        refineHole(left, start(s.left.predicted, cl[p.i], p.p, true), s.left.predicted, dl);
    if (!a.ok()) continue;
    HoleDetection b =
        refineHole(right, start(s.right.predicted, cr[p.j], p.p, false), s.right.predicted, dr);
    if (!b.ok()) continue;
    a.candidates = cl;
    b.candidates = cr;
    s.left.detection = std::move(a);
    s.right.detection = std::move(b);
    return;
  }
  // No consistent pair: report it on both sides unless a side already failed.
  const std::string why = pairs.empty()
                              ? "no left/right pair of rim candidates is consistent with the "
                                "stereo geometry and the prior"
                              : "no consistent left/right pair of rim candidates passed the fit";
  for (FindView* v : {&s.left, &s.right}) {
    if (!v->detection.ok()) continue;
    v->detection.status = HoleDetectionStatus::kNotFound;
    v->detection.reason = why;
  }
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
  const HoleRef h = lookupHole(scene, feature);
  const Eigen::Isometry3d T_new = result.hole_world.T_frame_obj;
  const Eigen::Vector3d before = scene.worldPose(feature).translation();
  try {
    scene.setWorldPose(feature, T_new);
    return "moved " + feature + " by " + mm3(T_new.translation() - before) + " mm (world)";
  } catch (const std::invalid_argument&) {
    const Eigen::Vector3d delta = T_new.translation() - before;
    Eigen::Isometry3d T_world_obj = scene.worldPose(h.owner->name);
    T_world_obj.translation() += delta;
    scene.setWorldPose(h.owner->name, T_world_obj);
    return "the hole moved too far off its face to stay drilled; moved its object " +
           h.owner->name + " by " + mm3(delta) + " mm (world) instead";
  }
}

}  // namespace linework::vision
