// Pose refinement benchmark (vision/pose_refinement.hpp): the crossarm's pose refined on
// one rendered stereo pair of the default scene at the robot's default state (1.55 m),
// from the prior the controller believes, over seeded draws of the default perturbation
// (tests/vision/pose_refinement_sim.hpp). Prints per draw and in summary: success count,
// the prior's and the result's errors in the left camera frame (translation mm, rotation
// deg, hole-axis deg as carried by the crossarm, and against the true drilled hole),
// CPU ms per refinement; then findHole's hole axis without and with the refined pose
// (find.hpp's tracked-object input), in the left camera frame and in the world.
//
//   build/<dir>/bench/vision_pose_refinement_bench [draws=100] [first_seed=1] [verbose=0]
// verbose: 1 = a line per draw; 2 = start from the truth (the measurement's floor); 3 = give
// the refinement the TRUE calibration (what the calibration error costs). Experiments:
// LINEWORK_PR_SCHED="16,8,4;8,4" (schedules), LINEWORK_PR_COARSE (coarse_search_px),
// LINEWORK_PR_ITER, LINEWORK_PR_LAMBDA (ViSP), LINEWORK_DUMP=prefix (left images + prior).
// Run from the source tree (it opens the bundled models with relative paths).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <vector>

#include <linework/vision/find.hpp>
#include <linework/vision/overlay.hpp>

#include "sample_stats.hpp"
#include "vision/pose_refinement_sim.hpp"

namespace lw = linework;

namespace {

double cpuMs() { return 1e3 * double(std::clock()) / CLOCKS_PER_SEC; }

using Stats = linework::bench::SampleStats;

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

}  // namespace

int main(int argc, char** argv) {
  const int draws = argc > 1 ? std::atoi(argv[1]) : 100;
  const int first = argc > 2 ? std::atoi(argv[2]) : 1;
  const int verbose_level = argc > 3 ? std::atoi(argv[3]) : 0;
  const bool verbose = verbose_level != 0;
  // verbose 2: start from the truth (the measurement's floor, no convergence question).
  const bool from_truth = verbose_level == 2;
  // verbose 3: the TRUE calibration given to the refinement (what the calibration error costs).
  const bool true_rig = verbose_level == 3;
  lw::testing::PoseRefinementSim scenario;
  const auto& sim = scenario.sim;
  const Eigen::Isometry3d prior = scenario.prior();
  const Eigen::Isometry3d T_world_left = sim.believedWorldLeft();
  lw::vision::PoseRefinementOptions options;
  // Experiments: LINEWORK_PR_ITER (ViSP iterations per round), LINEWORK_PR_LAMBDA.
  if (const char* v = std::getenv("LINEWORK_PR_ITER"))
    options.tracker.max_iterations = std::atoi(v);
  if (const char* v = std::getenv("LINEWORK_PR_LAMBDA")) options.tracker.lambda = std::atof(v);
  if (const char* v = std::getenv("LINEWORK_PR_SCHED")) {  // "16,8,4;8,4"
    options.schedules.clear();
    std::string text = v;
    std::size_t a = 0;
    while (a <= text.size()) {
      const std::size_t b = std::min(text.find(';', a), text.size());
      std::vector<int> sched;
      std::size_t c = a;
      while (c < b) {
        const std::size_t e = std::min(text.find(',', c), b);
        sched.push_back(std::atoi(text.substr(c, e - c).c_str()));
        c = e + 1;
      }
      options.schedules.push_back(sched);
      a = b + 1;
    }
  }
  if (const char* v = std::getenv("LINEWORK_PR_COARSE")) options.coarse_search_px = std::atoi(v);

  Stats prior_t, prior_axis, t, rot, axis, hole_axis, ms, find_axis0, find_axis1, find_axis0_w,
      find_axis1_w, find_c0, find_c1;
  int ok = 0, within = 0, refused = 0, wrong = 0, found0 = 0, found1 = 0;
  for (int k = 0; k < draws; ++k) {
    const std::uint64_t seed = first + k;
    const auto d = sim.draw(seed);
    const auto pe = scenario.errors(prior, d);
    if (const char* dump = std::getenv("LINEWORK_DUMP")) {  // debugging: the left image
      lw::models::Image img = d.frame.left;
      const auto cao = lw::models::readCao(scenario.model_file);
      lw::vision::drawWireframe(img, sim.rig.left, cao, prior);
      lw::vision::writePng(std::string(dump) + "_" + std::to_string(seed) + ".png", img);
    }
    prior_t.add(pe.translation_mm);
    prior_axis.add(pe.axis_deg);
    const double c0 = cpuMs();
    const lw::models::StereoRig rig_used =
        true_rig ? lw::sim::perturbRig(sim.rig, d.perturbation) : sim.rig;
    const auto r = lw::vision::refineObjectPose(rig_used, d.frame, scenario.model_file,
                                                from_truth ? scenario.truth(d) : prior, options);
    const double dt_ms = cpuMs() - c0;
    ms.add(dt_ms);
    const auto e = scenario.errors(r.pose.T_frame_obj, d);
    if (r.ok()) {
      ++ok;
      t.add(e.translation_mm);
      rot.add(e.rotation_deg);
      axis.add(e.axis_deg);
      hole_axis.add(e.hole_axis_deg);
      within += e.axis_deg <= 0.3;
      wrong += e.axis_deg > 0.5;
    } else {
      ++refused;
    }
    if (verbose || !r.ok() || e.axis_deg > 0.3) {
      std::printf(
          "seed %3llu: prior %5.1f mm %4.2f deg -> %s %6.2f mm axis %5.3f deg rot %5.3f "
          "deg %.0f ms | %s\n",
          static_cast<unsigned long long>(seed), pe.translation_mm, pe.axis_deg,
          r.ok() ? "ok     " : "refused", e.translation_mm, e.axis_deg, e.rotation_deg, dt_ms,
          r.summary.report().c_str());
      const Eigen::Isometry3d T = scenario.truth(d);
      const Eigen::AngleAxisd aa(r.pose.T_frame_obj.linear() * T.linear().transpose());
      const Eigen::Vector3d rv = aa.axis() * aa.angle() * 180 / M_PI;
      const Eigen::Vector3d tv = 1e3 * (r.pose.T_frame_obj.translation() - T.translation());
      std::printf(
          "   err in left frame: t (%.2f %.2f %.2f) mm, rotvec (%.3f %.3f %.3f) deg; "
          "sigma t %.2f mm r %.3f deg\n",
          tv.x(), tv.y(), tv.z(), rv.x(), rv.y(), rv.z(),
          1e3 * std::sqrt(r.pose.covariance.topLeftCorner<3, 3>().trace()),
          std::sqrt(r.pose.covariance.bottomRightCorner<3, 3>().trace()) * 180 / M_PI);
    }
    // findHole without and with the refined pose.
    const Eigen::Isometry3d T_left_hole_true = d.T_world_left_true.inverse() * d.trueHole();
    const auto f0 = lw::vision::findHole(sim.rig, d.frame.left, d.frame.right, sim.nominal,
                                         lw::testing::PerturbedFindSim::kFeature, T_world_left);
    if (f0.ok()) {
      ++found0;
      find_axis0.add(
          angleDeg(f0.hole_left.T_frame_obj.linear().col(2), T_left_hole_true.linear().col(2)));
      find_axis0_w.add(
          angleDeg(f0.hole_world.T_frame_obj.linear().col(2), d.trueHole().linear().col(2)));
      find_c0.add(1e3 * (f0.centre_left.p_m - T_left_hole_true.translation()).norm());
    }
    if (r.ok()) {
      const auto f1 =
          lw::vision::findHole(sim.rig, d.frame.left, d.frame.right, sim.nominal,
                               lw::testing::PerturbedFindSim::kFeature, T_world_left, {}, &r.pose);
      if (f1.ok()) {
        ++found1;
        find_axis1.add(
            angleDeg(f1.hole_left.T_frame_obj.linear().col(2), T_left_hole_true.linear().col(2)));
        find_axis1_w.add(
            angleDeg(f1.hole_world.T_frame_obj.linear().col(2), d.trueHole().linear().col(2)));
        find_c1.add(1e3 * (f1.centre_left.p_m - T_left_hole_true.translation()).norm());
      }
    }
  }
  std::printf(
      "\ncrossarm pose refinement, %d draws of sim/perturbations/default.yaml (seeds %d..%d), "
      "robot at its default state\n",
      draws, first, first + draws - 1);
  std::printf("prior error: translation mm %s; hole axis deg %s\n", prior_t.text(1).c_str(),
              prior_axis.text(3).c_str());
  std::printf(
      "refined: ok %d/%d, refused %d; axis within 0.3 deg %d/%d (%.0f%%), ok but > 0.5 deg: %d\n",
      ok, draws, refused, within, draws, 100.0 * within / draws, wrong);
  std::printf("  crossarm hole axis deg     %s\n", axis.text(3).c_str());
  std::printf("  true drilled hole axis deg %s (includes the 0.3 deg/axis drilling error)\n",
              hole_axis.text(3).c_str());
  std::printf("  rotation (geodesic) deg    %s\n", rot.text(3).c_str());
  std::printf("  translation mm             %s\n", t.text(2).c_str());
  std::printf("  CPU ms per refinement      %s\n", ms.text(0).c_str());
  std::printf("findHole hole axis vs the true hole (left camera frame / world):\n");
  std::printf("  DB axis      (found %d): %s / %s; centre mm %s\n", found0,
              find_axis0.text(3).c_str(), find_axis0_w.text(3).c_str(), find_c0.text(2).c_str());
  std::printf("  refined pose (found %d): %s / %s; centre mm %s\n", found1,
              find_axis1.text(3).c_str(), find_axis1_w.text(3).c_str(), find_c1.text(2).c_str());
  return 0;
}
