// Find accuracy in simulation (issue 5, "Done when"): rendered stereo of the default scene
// from seeded viewpoints 0.9-1.1 m from Hole_RoadSide_CrossArm, image noise 2 grey levels,
// FindOptions defaults (sigma = 0.3 px per detected centre coordinate). Prints the success
// rate (found, and within 1 mm of the truth), error statistics and covariance consistency
// (mean NEES, expected 3, and the fraction inside the chi-square(3) 95% bound 7.815).
// The view mode also splits the error: per image the detected minus the true ellipse centre
// (the true hole through the exact rig), its common and differential parts, and the 3-D
// error along the line of sight and across it.
//   build/<dir>/bench/vision_find_bench [trials, default 100] [all|view|view-verbose|default|
//   default-verbose]   (run from the source tree)
// Environment: LINEWORK_FIND_INTERIOR=quadratic runs the former quadratic interior model of
// the rim fit; LINEWORK_FIND_DUMP=<trial> writes that view trial's images to
// /tmp/find_dump_<trial>_{L,R}.ppm; LINEWORK_FIND_ONLY=<trial> runs that view trial alone
// (the statistics are then of it alone).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <linework/vision/find.hpp>

#include "vision/find_sim.hpp"

namespace {

/// FindOptions of the bench: the defaults; LINEWORK_FIND_INTERIOR=quadratic selects the
/// quadratic interior model of the rim fit (for comparison).
linework::vision::FindOptions benchOptions() {
  linework::vision::FindOptions o;
  if (const char* m = std::getenv("LINEWORK_FIND_INTERIOR"); m && std::string(m) == "quadratic")
    o.detection.interior = linework::vision::HoleInteriorModel::kQuadratic;
  return o;
}

/// The main job's case: the robot's present state, default perturbations, seeded draws.
void defaultState(int n, bool verbose) {
  namespace lv = linework::vision;
  const linework::testing::PerturbedFindSim sim;
  const Eigen::Isometry3d T_world_left = sim.believedWorldLeft();
  int found = 0, within1 = 0, within3 = 0, inside95 = 0;
  double nees = 0, range = 0;
  std::vector<double> errors, ideal_errors, pixel_errors;
  int correct = 0;
  for (int trial = 0; trial < n; ++trial) {
    const auto d = sim.draw(5000 + trial);
    const Eigen::Vector3d truth = d.trueHole().translation();
    range = (T_world_left.inverse() * truth).norm();
    const auto r =
        lv::findHole(sim.rig, d.frame.left, d.frame.right, sim.nominal,
                     linework::testing::PerturbedFindSim::kFeature, T_world_left, benchOptions());
    // Where the hole truly is in each image (true rig and pose), and what a Find with those
    // exact pixels would give through the believed calibration (the calibration's share).
    const auto true_rig = linework::sim::perturbRig(sim.rig, d.perturbation);
    const Eigen::Vector3d h_left = d.T_world_left_true.inverse() * truth;
    const Eigen::Vector3d n_left =
        d.T_world_left_true.linear().transpose() * d.trueHole().linear().col(2);
    const auto tl = lv::projectCircle(true_rig.left, h_left, n_left, 0.009);
    const auto tr = lv::projectCircle(true_rig.right, true_rig.T_right_left() * h_left,
                                      true_rig.T_right_left().linear() * n_left, 0.009);
    const auto ideal =
        lv::findHoleManual(sim.rig, tl.ellipse.centre_px, tr.ellipse.centre_px, sim.nominal,
                           linework::testing::PerturbedFindSim::kFeature, T_world_left);
    const double ideal_error = (ideal.centre_left.p_m - h_left).norm();
    ideal_errors.push_back(ideal_error);
    if (verbose) {
      std::printf("trial %d: %s\n", trial, r.summary.report().c_str());
      std::printf(
          "   true ellipse centres L (%.2f, %.2f) R (%.2f, %.2f); exact pixels through "
          "the believed calibration: %.2f mm\n",
          tl.ellipse.centre_px.x(), tl.ellipse.centre_px.y(), tr.ellipse.centre_px.x(),
          tr.ellipse.centre_px.y(), 1e3 * ideal_error);
    }
    if (!r.ok()) continue;
    const double px_l = (r.summary.left.measured_px - tl.ellipse.centre_px).norm();
    const double px_r = (r.summary.right.measured_px - tr.ellipse.centre_px).norm();
    pixel_errors.push_back(std::max(px_l, px_r));
    correct += std::max(px_l, px_r) < 1.0;
    if (verbose)
      std::printf("   pixel error L %.2f R %.2f px; model rms L %.2f R %.2f DN%s\n", px_l, px_r,
                  r.summary.left.detection.model_rms_dn, r.summary.right.detection.model_rms_dn,
                  r.summary.left.matched || r.summary.right.matched ? " (matched)" : "");
    ++found;
    // The truth in the BELIEVED world frame: Find reports through T_world_left (nominal),
    // so a camera mount error moves its answer; compare in the true left camera frame.
    const Eigen::Vector3d truth_left = d.T_world_left_true.inverse() * truth;
    const Eigen::Vector3d e = r.centre_left.p_m - truth_left;
    errors.push_back(e.norm());
    within1 += e.norm() <= 1e-3;
    within3 += e.norm() <= 3e-3;
    const double m2 = e.dot(r.centre_left.covariance_m2.inverse() * e);
    nees += m2;
    inside95 += m2 <= 7.815;
    if (verbose)
      std::printf("   error (left camera) %.2f mm (%.2f %.2f %.2f), NEES %.2f\n", 1e3 * e.norm(),
                  1e3 * e.x(), 1e3 * e.y(), 1e3 * e.z(), m2);
  }
  std::sort(errors.begin(), errors.end());
  std::sort(ideal_errors.begin(), ideal_errors.end());
  std::sort(pixel_errors.begin(), pixel_errors.end());
  std::printf(
      "default state: found with both centres within 1 px of the true ellipse centres: %d of "
      "%d; pixel error (worse image) median %.2f px, max %.2f px; exact pixels through the "
      "believed calibration: median %.1f mm, max %.1f mm (the calibration/intrinsics share)\n",
      correct, n, pixel_errors.empty() ? NAN : pixel_errors[pixel_errors.size() / 2],
      pixel_errors.empty() ? NAN : pixel_errors.back(), 1e3 * ideal_errors[ideal_errors.size() / 2],
      1e3 * ideal_errors.back());
  const double med = errors.empty() ? NAN : 1e3 * errors[errors.size() / 2];
  const double mx = errors.empty() ? NAN : 1e3 * errors.back();
  std::printf(
      "default robot state, default perturbations (hole %.2f m from the left camera): %d "
      "trials, found %d (%.0f%%), within 1 mm %d, within 3 mm %d (in the true left camera "
      "frame); median error %.2f mm, max %.2f mm; mean NEES %.2f (3 expected), chi2(3) 95%% "
      "fraction %.2f\n",
      range, n, found, 100.0 * found / n, within1, within3, med, mx, nees / std::max(1, found),
      static_cast<double>(inside95) / std::max(1, found));
}

/// Per-image centre errors of the view scenario (detected minus true ellipse centre, px):
/// RMS per coordinate in each image, of the common part (dL + dR) / 2 (moves the point
/// laterally) and of the differential part dL - dR (its u component is the disparity
/// error), the correlation of dL and dR per coordinate; and the 3-D error along the line of
/// sight and across it.
struct PixelErrorAnalysis {
  std::vector<Eigen::Vector2d> dl, dr;
  std::vector<double> along, across;
  void add(const Eigen::Vector2d& l, const Eigen::Vector2d& r, double a, double c) {
    dl.push_back(l);
    dr.push_back(r);
    along.push_back(a);
    across.push_back(c);
  }
  void print() const {
    const size_t n = dl.size();
    if (n == 0) return;
    Eigen::Vector2d ml = Eigen::Vector2d::Zero(), mr = Eigen::Vector2d::Zero();
    Eigen::Vector2d sl = Eigen::Vector2d::Zero(), sr = Eigen::Vector2d::Zero();
    Eigen::Vector2d sc = Eigen::Vector2d::Zero(), sd = Eigen::Vector2d::Zero();
    Eigen::Vector2d slr = Eigen::Vector2d::Zero();
    double sa = 0, sx = 0, ma = 0;
    for (size_t i = 0; i < n; ++i) {
      ml += dl[i];
      mr += dr[i];
      sl += dl[i].cwiseAbs2();
      sr += dr[i].cwiseAbs2();
      sc += (0.5 * (dl[i] + dr[i])).cwiseAbs2();
      sd += (dl[i] - dr[i]).cwiseAbs2();
      slr += dl[i].cwiseProduct(dr[i]);
      sa += along[i] * along[i];
      ma += along[i];
      sx += across[i] * across[i];
    }
    const double k = 1.0 / n;
    const Eigen::Vector2d corr =
        slr.cwiseQuotient((sl.cwiseProduct(sr)).cwiseSqrt());  // uncentred correlation
    std::printf(
        "pixel errors (detected - true ellipse centre), %zu found: mean L (%+.3f, %+.3f) R "
        "(%+.3f, %+.3f) px; RMS L (%.3f, %.3f) R (%.3f, %.3f) px; common (L+R)/2 RMS (%.3f, "
        "%.3f), differential L-R RMS (%.3f, %.3f) px; correlation of L and R (u %.2f, v %.2f); "
        "3-D error along the line of sight RMS %.2f mm (mean %+.2f), across RMS %.2f mm\n",
        n, k * ml.x(), k * ml.y(), k * mr.x(), k * mr.y(), std::sqrt(k * sl.x()),
        std::sqrt(k * sl.y()), std::sqrt(k * sr.x()), std::sqrt(k * sr.y()), std::sqrt(k * sc.x()),
        std::sqrt(k * sc.y()), std::sqrt(k * sd.x()), std::sqrt(k * sd.y()), corr.x(), corr.y(),
        1e3 * std::sqrt(k * sa), 1e3 * k * ma, 1e3 * std::sqrt(k * sx));
  }
};

}  // namespace

int main(int argc, char** argv) {
  namespace lv = linework::vision;
  const int n = argc > 1 ? std::atoi(argv[1]) : 100;
  const std::string what = argc > 2 ? argv[2] : "all";
  const bool verbose_view = what == "view-verbose";
  if (what != "all" && what != "view" && what != "default" && what != "default-verbose" &&
      !verbose_view) {
    std::fprintf(stderr,
                 "usage: vision_find_bench [trials] [all|view|view-verbose|default|"
                 "default-verbose]\n");
    return 2;
  }
  if (what == "all" || what == "default" || what == "default-verbose") {
    defaultState(n, what == "default-verbose");
    if (what != "all") return 0;
  }
  linework::testing::FindSim sim;
  std::mt19937_64 rng(20261213);
  const Eigen::Vector3d truth = sim.trueHole().translation();
  // Mode 0: stereo only. Mode 1: with a tracked CrossArm pose (as the model-based tracker
  // would give), drawn around the TRUE pose with 0.5 mm / 0.2 deg per axis and carrying
  // that covariance: its entry plane is then a measurement of the depth along the axis.
  const Eigen::Isometry3d T_world_arm_true = sim.truth.worldPose("CrossArm");
  for (const int mode : {0, 1}) {
    PixelErrorAnalysis analysis;
    const double plane_sigma = mode == 1 ? 0.0005 : 0.0;
    int found = 0, within = 0, inside95 = 0;
    double nees = 0, signed_depth = 0;
    std::vector<double> errors, depth_errors;
    rng.seed(20261213);
    for (int trial = 0; trial < n; ++trial) {
      const Eigen::Isometry3d T_world_left = sim.randomViewpoint(rng);
      const char* only = std::getenv("LINEWORK_FIND_ONLY");
      const bool skip = only && std::atoi(only) != trial;
      const auto frame =
          skip ? linework::models::StereoFrame{} : sim.grab(T_world_left, 2.0, 1000 + trial);
      lv::TrackedPose arm;
      arm.object = "CrossArm";
      arm.frame = "world";
      arm.status = lv::TrackStatus::kOk;
      std::normal_distribution<double> g(0.0, 1.0);
      const Eigen::Vector3d dt(0.0005 * g(rng), 0.0005 * g(rng), 0.0005 * g(rng));
      const Eigen::Vector3d dr = (0.2 * M_PI / 180) * Eigen::Vector3d(g(rng), g(rng), g(rng));
      arm.T_frame_obj = T_world_arm_true;
      arm.T_frame_obj.linear() = Eigen::AngleAxisd(dr.norm(), dr.normalized()).toRotationMatrix() *
                                 T_world_arm_true.linear();
      arm.T_frame_obj.translation() += dt;
      arm.covariance.setZero();
      arm.covariance.diagonal() << 2.5e-7, 2.5e-7, 2.5e-7, std::pow(0.2 * M_PI / 180, 2),
          std::pow(0.2 * M_PI / 180, 2), std::pow(0.2 * M_PI / 180, 2);
      if (skip) continue;
      const lv::FindOptions options = benchOptions();
      const auto r = lv::findHole(sim.rig, frame.left, frame.right, sim.nominal,
                                  linework::testing::FindSim::kFeature, T_world_left, options,
                                  mode == 1 ? &arm : nullptr);
      if (const char* dump = std::getenv("LINEWORK_FIND_DUMP");
          dump && mode == 0 && std::atoi(dump) == trial) {
        for (const auto* im : {&frame.left, &frame.right}) {
          const std::string name = std::string("/tmp/find_dump_") + std::to_string(trial) +
                                   (im == &frame.left ? "_L.ppm" : "_R.ppm");
          if (FILE* f = std::fopen(name.c_str(), "wb")) {
            std::fprintf(f, "P6\n%d %d\n255\n", im->width, im->height);
            std::fwrite(im->data.data(), 1, im->data.size(), f);
            std::fclose(f);
          }
        }
      }
      if (verbose_view && !r.ok()) {
        std::printf("  trial %d: %s\n", trial, r.summary.report().c_str());
        for (const auto* v : {&r.summary.left, &r.summary.right}) {
          std::printf("    %s candidates:", v == &r.summary.left ? "left" : "right");
          for (const auto& k : v->detection.candidates)
            std::printf(" (%.1f, %.1f) x%.2f %.0f;", k.centre_px.x(), k.centre_px.y(), k.scale,
                        k.score);
          std::printf("\n");
        }
      }
      if (!r.ok()) {
        if (!verbose_view)
          std::printf("  %s trial %d: not found: %s\n", mode == 1 ? "tracked" : "stereo", trial,
                      r.summary.message.c_str());
        continue;
      }
      ++found;
      const Eigen::Vector3d e = r.centre_world.p_m - truth;
      if (mode == 0) {
        // Error analysis: the detected ellipse centres minus the true ones (the true hole
        // through the exact rig), their common and differential parts, and the 3-D error
        // along the line of sight and across it.
        const Eigen::Isometry3d T_rl = sim.rig.T_right_left();
        const Eigen::Vector3d h_left = T_world_left.inverse() * truth;
        const Eigen::Vector3d n_left =
            T_world_left.linear().transpose() * sim.trueHole().linear().col(2);
        const auto tl = lv::projectCircle(sim.rig.left, h_left, n_left, 0.009);
        const auto tr =
            lv::projectCircle(sim.rig.right, T_rl * h_left, T_rl.linear() * n_left, 0.009);
        const Eigen::Vector2d dl = r.summary.left.measured_px - tl.ellipse.centre_px;
        const Eigen::Vector2d dr = r.summary.right.measured_px - tr.ellipse.centre_px;
        const Eigen::Vector3d el = T_world_left.linear().transpose() * e;
        const Eigen::Vector3d ray = h_left.normalized();
        const double along = el.dot(ray);
        const double across = (el - along * ray).norm();
        analysis.add(dl, dr, along, across);
        if (verbose_view)
          std::printf(
              "  trial %d: dL (%+.3f, %+.3f) dR (%+.3f, %+.3f) px, disparity error %+.3f px; "
              "along %+.2f mm, across %.2f mm; sigma_fit L %.3f R %.3f px; a %.2f b %.2f px; true "
              "L (%.2f, %.2f) R (%.2f, %.2f), angle L %.0f deg; fitted a L %.2f R %.2f; rms L %.2f "
              "R "
              "%.2f DN\n",
              trial, dl.x(), dl.y(), dr.x(), dr.y(), dl.x() - dr.x(), 1e3 * along, 1e3 * across,
              std::sqrt(r.summary.left.detection.centre_covariance_px2.trace() / 2),
              std::sqrt(r.summary.right.detection.centre_covariance_px2.trace() / 2),
              tl.ellipse.semi_major_px, tl.ellipse.semi_minor_px, tl.ellipse.centre_px.x(),
              tl.ellipse.centre_px.y(), tr.ellipse.centre_px.x(), tr.ellipse.centre_px.y(),
              tl.ellipse.angle_rad * 180 / M_PI, r.summary.left.detection.ellipse.semi_major_px,
              r.summary.right.detection.ellipse.semi_major_px,
              r.summary.left.detection.model_rms_dn, r.summary.right.detection.model_rms_dn);
      }
      signed_depth += (T_world_left.linear().transpose() * e).z();
      if (verbose_view)
        std::printf("  trial %d: error (left axes) %s mm\n", trial,
                    [&] {
                      char b[80];
                      const Eigen::Vector3d el = 1e3 * (T_world_left.linear().transpose() * e);
                      std::snprintf(b, sizeof b, "%.2f %.2f %.2f", el.x(), el.y(), el.z());
                      return std::string(b);
                    }()
                        .c_str());
      if (e.norm() > 1e-3)  // every miss of the goal, with its report
        std::printf(
            "  %s trial %d: %.2f mm off: %s; rim fits: a L %.2f R %.2f px, rms L %.2f R %.2f "
            "DN, matched L %d R %d\n",
            mode == 1 ? "tracked" : "stereo", trial, 1e3 * e.norm(), r.summary.report().c_str(),
            r.summary.left.detection.ellipse.semi_major_px,
            r.summary.right.detection.ellipse.semi_major_px, r.summary.left.detection.model_rms_dn,
            r.summary.right.detection.model_rms_dn, r.summary.left.matched,
            r.summary.right.matched);
      errors.push_back(e.norm());
      depth_errors.push_back(std::abs((T_world_left.linear().transpose() * e).z()));
      within += e.norm() <= 1e-3;
      const double m2 = e.dot(r.centre_world.covariance_m2.inverse() * e);
      nees += m2;
      inside95 += m2 <= 7.815;
    }
    std::sort(errors.begin(), errors.end());
    const auto pct = [&](double q) {
      return errors.empty() ? NAN
                            : 1e3 * errors[std::min<size_t>(errors.size() - 1, q * errors.size())];
    };
    double rms = 0, rms_depth = 0;
    for (size_t i = 0; i < errors.size(); ++i) {
      rms += errors[i] * errors[i];
      rms_depth += depth_errors[i] * depth_errors[i];
    }
    std::printf(
        "%s: %d trials, found %d (%.0f%%), within 1 mm %d (%.0f%% of trials); error "
        "RMS %.2f mm (depth RMS %.2f mm), median %.2f, 95%% %.2f, max %.2f mm; mean NEES %.2f "
        "(3 expected), chi2(3) 95%% fraction %.2f; mean signed depth error %.2f mm\n",
        plane_sigma > 0 ? "with a tracked crossarm (0.5 mm, 0.2 deg)" : "stereo only", n, found,
        100.0 * found / n, within, 100.0 * within / n, 1e3 * std::sqrt(rms / std::max(1, found)),
        1e3 * std::sqrt(rms_depth / std::max(1, found)), pct(0.5), pct(0.95), pct(1.0),
        nees / std::max(1, found), static_cast<double>(inside95) / std::max(1, found),
        1e3 * signed_depth / std::max(1, found));
    if (mode == 0) analysis.print();
    if (verbose_view) break;
  }
  return 0;
}
