// Find accuracy in simulation (issue 5, "Done when"): rendered stereo of the default scene
// from seeded viewpoints 0.9-1.1 m from Hole_RoadSide_CrossArm, image noise 2 grey levels,
// FindOptions defaults (sigma = 0.3 px per detected centre coordinate). Prints the success
// rate (found, and within 1 mm of the truth), error statistics and covariance consistency
// (mean NEES, expected 3, and the fraction inside the chi-square(3) 95% bound 7.815).
//   build/<dir>/bench/vision_find_bench [trials, default 100]   (run from the source tree)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <linework/vision/find.hpp>

#include "vision/find_sim.hpp"

int main(int argc, char** argv) {
  namespace lv = linework::vision;
  const int n = argc > 1 ? std::atoi(argv[1]) : 100;
  linework::testing::FindSim sim;
  std::mt19937_64 rng(20261213);
  const Eigen::Vector3d truth = sim.trueHole().translation();
  // Mode 0: stereo only. Mode 1: with a tracked CrossArm pose (as the model-based tracker
  // would give), drawn around the TRUE pose with 0.5 mm / 0.2 deg per axis and carrying
  // that covariance: its entry plane is then a measurement of the depth along the axis.
  const Eigen::Isometry3d T_world_arm_true = sim.truth.worldPose("CrossArm");
  for (const int mode : {0, 1}) {
    const double plane_sigma = mode == 1 ? 0.0005 : 0.0;
    int found = 0, within = 0, inside95 = 0;
    double nees = 0;
    std::vector<double> errors, depth_errors;
    rng.seed(20261213);
    for (int trial = 0; trial < n; ++trial) {
      const Eigen::Isometry3d T_world_left = sim.randomViewpoint(rng);
      const auto frame = sim.grab(T_world_left, 2.0, 1000 + trial);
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
      lv::FindOptions options;
      const auto r = lv::findHole(sim.rig, frame.left, frame.right, sim.nominal,
                                  linework::testing::FindSim::kFeature, T_world_left, options,
                                  mode == 1 ? &arm : nullptr);
      if (!r.ok()) continue;
      ++found;
      const Eigen::Vector3d e = r.centre_world.p_m - truth;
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
        "(3 expected), chi2(3) 95%% fraction %.2f\n",
        plane_sigma > 0 ? "with a tracked crossarm (0.5 mm, 0.2 deg)" : "stereo only", n, found,
        100.0 * found / n, within, 100.0 * within / n, 1e3 * std::sqrt(rms / std::max(1, found)),
        1e3 * std::sqrt(rms_depth / std::max(1, found)), pct(0.5), pct(0.95), pct(1.0),
        nees / std::max(1, found), static_cast<double>(inside95) / std::max(1, found));
  }
  return 0;
}
