// Cloud registration benchmark (vision/cloud_registration.hpp): the crossarm assembly
// registered to the SGBM cloud of one rendered stereo pair (the robot's mast view, 1.55 m,
// true calibration, 1 grey level of noise; tests/vision/cloud_registration_sim.hpp) from
// seeded priors 10-20 mm / 1-2 deg off the truth; then the stereo tracker initialised at
// the registered pose, and, for comparison, at the prior itself. Prints per trial (verbose)
// and in summary: the registration's success rate, its errors against the truth
// (translation, its part along the bar = the crossarm's y, rotation), the prior's, the
// constrained directions, ms per registration (wall, SGBM included), and the tracker's.
//
//   build/<dir>/bench/vision_cloud_registration_bench [trials=50] [first_seed=1] [verbose=0]
// LINEWORK_CLOUD=depth registers to the renderer's depth (every 2nd pixel) with the depth
// noise of 0.25 px of disparity instead of SGBM's cloud: the registration alone.
// verbose 3 starts every trial at the truth (the floor: where the cloud pulls the model).
// LINEWORK_DUMP=prefix writes the first trial's images, disparity-coloured cloud (.xyz)
// and the registered overlay. Run from the source tree (relative model paths).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <vector>

#include <linework/vision/overlay.hpp>
#include <linework/vision/tracker.hpp>

#include "sample_stats.hpp"
#include "vision/cloud_registration_sim.hpp"

namespace lw = linework;

namespace {

using Stats = linework::bench::SampleStats;

}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 50;
  const int first = argc > 2 ? std::atoi(argv[2]) : 1;
  const int verbose = argc > 3 ? std::atoi(argv[3]) : 0;
  const char* dump = std::getenv("LINEWORK_DUMP");
  // LINEWORK_CLOUD=depth: the renderer's depth with SGBM-like noise instead of SGBM.
  const char* source = std::getenv("LINEWORK_CLOUD");
  const bool depth_source = source && std::string(source) == "depth";

  lw::testing::CloudRegistrationSim s;
  lw::vision::TrackerOptions topt;
  topt.features = lw::vision::kEdgeFeature;  // one still frame: KLT would pull to the init
  lw::vision::ModelTracker tracker(s.rig, s.model_file, topt);
  lw::vision::StereoRegistrationOptions options;

  int ok = 0, tracked_cloud = 0, tracked_prior = 0;
  Stats prior_t, prior_y, prior_r, reg_t, reg_y, reg_xz, reg_r, ms, cloud_ms, constrained;
  Stats trk_t, trk_r, trkp_t, trkp_r;
  std::printf("cloud registration bench: %d trials from seed %d, %s\n", trials, first,
              options.registration.max_correspondence_m.size() ? "stages ok" : "");
  for (int k = 0; k < trials; ++k) {
    const std::uint64_t seed = first + k;
    std::mt19937_64 rng(seed);
    const lw::models::StereoFrame frame = s.grab(seed, 1.0, depth_source);
    // verbose 3: start at the truth (the cloud's own bias: where the registration goes).
    const Eigen::Isometry3d prior = verbose == 3 ? s.truthPose() : s.prior(rng);
    const auto t0 = std::chrono::steady_clock::now();
    lw::vision::StereoRegistrationResult r;
    if (depth_source) {
      r.summary = lw::vision::registerModelToCloud(
          s.samples, s.rig.left, prior, s.noisyDepthCloud(frame, 0.25, seed), options.registration);
    } else {
      r = lw::vision::registerModelToStereo(s.rig, frame, s.samples, prior, options,
                                            dump && k == 0);
    }
    const double wall_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const auto ep = s.error(prior);
    const auto er = s.error(r.summary.T_cam_obj);
    prior_t.add(ep.translation_mm());
    prior_y.add(std::abs(ep.t_obj.y()) * 1e3);
    prior_r.add(ep.rotation_deg());
    ms.add(wall_ms);
    cloud_ms.add(r.cloud.elapsed_ms);
    if (r.ok()) {
      ++ok;
      reg_t.add(er.translation_mm());
      reg_y.add(std::abs(er.t_obj.y()) * 1e3);
      reg_xz.add(std::hypot(er.t_obj.x(), er.t_obj.z()) * 1e3);
      reg_r.add(er.rotation_deg());
      constrained.add(r.summary.constrained);
      const lw::vision::TrackedPose p = tracker.initFromPose(frame, r.summary.T_cam_obj);
      if (p.status == lw::vision::TrackStatus::kOk) {
        ++tracked_cloud;
        trk_t.add(s.error(p.T_frame_obj).translation_mm());
        trk_r.add(s.error(p.T_frame_obj).rotation_deg());
      }
    }
    const lw::vision::TrackedPose pp = tracker.initFromPose(frame, prior);
    if (pp.status == lw::vision::TrackStatus::kOk) {
      ++tracked_prior;
      trkp_t.add(s.error(pp.T_frame_obj).translation_mm());
      trkp_r.add(s.error(pp.T_frame_obj).rotation_deg());
    }
    if (verbose) {
      std::printf(
          "seed %3llu prior %5.1f mm %4.2f deg -> t_obj [%6.1f %6.1f %6.1f] mm %4.2f deg | %s | "
          "%s | %.0f ms\n",
          static_cast<unsigned long long>(seed), ep.translation_mm(), ep.rotation_deg(),
          er.t_obj.x() * 1e3, er.t_obj.y() * 1e3, er.t_obj.z() * 1e3, er.rotation_deg(),
          r.cloud.report().c_str(), r.summary.report().c_str(), wall_ms);
      if (verbose > 1) {
        std::printf(
            "   eigenvalues %s, tracker from the prior %s\n",
            [&] {
              std::string t;
              for (int j = 0; j < 6; ++j) {
                char b[32];
                std::snprintf(b, sizeof b, "%.4f ", r.summary.eigenvalues(j));
                t += b;
              }
              return t;
            }()
                .c_str(),
            std::string(lw::vision::toString(pp.status)).c_str());
      }
    }
    if (dump && k == 0) {
      const std::string prefix = dump;
      lw::vision::writePng(prefix + "_left.png", frame.left);
      std::ofstream(prefix + "_prior.txt") << lw::models::toMatrixText(prior);
      lw::models::writeCao(prefix + "_model.cao", s.cao);
      lw::vision::writePng(prefix + "_right.png", frame.right);
      std::ofstream xyz(prefix + "_cloud.xyz");
      for (std::size_t i = 0; i < r.cloud.points_left_m.size(); ++i) {
        const Eigen::Vector3d& p = r.cloud.points_left_m[i];
        xyz << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << r.cloud.rectified_px[i].x() << ' '
            << r.cloud.rectified_px[i].y() << ' ' << r.cloud.disparity_px[i] << '\n';
      }
      lw::models::Image overlay = frame.left;
      lw::vision::OverlayOptions oo;
      oo.colour_rgb = {255, 0, 0};
      lw::vision::drawWireframe(overlay, s.rig.left, s.cao, prior, oo);
      oo.colour_rgb = {0, 255, 0};
      lw::vision::drawWireframe(overlay, s.rig.left, s.cao, r.summary.T_cam_obj, oo);
      lw::vision::writePng(prefix + "_overlay.png", overlay);
      lw::models::Image disp{frame.left.width, frame.left.height, 1, {}, 0};
      disp.data.assign(static_cast<std::size_t>(disp.width) * disp.height, 0);
      const double d0 = r.cloud.min_disparity_px, dn = r.cloud.num_disparities_px;
      for (std::size_t i = 0; i < r.cloud.points_left_m.size(); ++i) {
        const int u = static_cast<int>(r.cloud.rectified_px[i].x());
        const int v = static_cast<int>(r.cloud.rectified_px[i].y());
        disp.data[v * disp.width + u] = static_cast<std::uint8_t>(
            50 + 205 * std::clamp((r.cloud.disparity_px[i] - d0) / dn, 0.0, 1.0));
      }
      lw::vision::writePng(prefix + "_disp.png", disp);
      std::printf("dumped %s_{left,right,overlay}.png, %s_cloud.xyz (%zu points)\n", dump, dump,
                  r.cloud.points_left_m.size());
    }
  }
  std::printf("registration: %d of %d ok (%.0f%%)\n", ok, trials, 100.0 * ok / trials);
  std::printf("  prior error:  translation %s mm (along the bar %s mm), rotation %s deg\n",
              prior_t.text(2).c_str(), prior_y.text(2).c_str(), prior_r.text(2).c_str());
  std::printf("  result error: translation %s mm, along the bar %s mm, across (x, z) %s mm\n",
              reg_t.text(2).c_str(), reg_y.text(2).c_str(), reg_xz.text(2).c_str());
  std::printf("                rotation %s deg; constrained directions %s\n", reg_r.text(2).c_str(),
              constrained.text(1).c_str());
  std::printf("  time: %s ms per registration (SGBM cloud %s ms)\n", ms.text(0).c_str(),
              cloud_ms.text(0).c_str());
  std::printf(
      "tracker (edges) initialised at the registered pose: %d of %d ok; error %s mm, %s deg\n",
      tracked_cloud, ok, trk_t.text(2).c_str(), trk_r.text(2).c_str());
  std::printf(
      "tracker (edges) initialised at the prior:           %d of %d ok; error %s mm, %s deg\n",
      tracked_prior, trials, trkp_t.text(2).c_str(), trkp_r.text(2).c_str());
  return 0;
}
