// Model-based tracker benchmark (vision/tracker.hpp): the default scene's simulated stereo
// sequence (sim::namedSweep("default"), 10 Hz, 1 grey level of noise), the crossarm
// assembly (crossarm + insulators, vision::assemblyTrackerModel) tracked from a prior
// 2 mm / 0.3 deg off the first frame. Prints, for mono and stereo, edge and edge+klt,
// with and without the sub-pixel refinement: frames tracked, translation error (mean,
// max, mm), geodesic rotation error (mean, max, deg) against the simulation's truth, and
// wall time per frame (ms; measured, never asserted).
//
//   build/<dir>/bench/vision_tracker_bench [frame_rate_hz]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/pose.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/synth.hpp>
#include <linework/vision/tracker.hpp>
#include <linework/vision/tracker_model.hpp>

namespace lw = linework;

int main(int argc, char** argv) {
  const double rate_hz = argc > 1 ? std::atof(argv[1]) : 10.0;
  const std::string src = LINEWORK_BENCH_SOURCE_DIR;
  const auto robot = lw::models::loadRobot(src + "/models/robots/lw6_boom/robot.yaml");
  const auto scene =
      lw::models::Environment::load(src + "/models/scenes/pole_crossarm/environment.yaml");
  const auto rig = lw::calibration::readStereoCalibration(robot.stereo->calibration_path).rig;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("linework_tracker_bench_" + std::to_string(::getpid()));
  lw::sim::SynthOptions synth;
  synth.frame_rate_hz = rate_hz;
  synth.image_noise_sigma_dn = 1.0;
  synth.seed = 3;
  synth.overwrite = true;
  lw::sim::synthesizeDataset(robot, scene, rig, lw::sim::namedSweep("default", robot), dir.string(),
                             synth);
  const auto dataset = lw::datasets::Dataset::open(dir.string());
  std::vector<lw::models::StereoFrame> frames;
  std::vector<Eigen::Isometry3d> truth;
  for (std::int64_t k = 0; k < dataset.size(); ++k) {
    frames.push_back(dataset.loadFrame(k));
    truth.push_back(dataset.groundTruthPose(k, "stereo_left")->inverse() *
                    *dataset.groundTruthPose(k, "CrossArm"));
  }
  const std::string model = (dir / "crossarm_assembly.cao").string();
  lw::models::writeCao(model, lw::vision::assemblyTrackerModel(scene, "CrossArm"));

  std::mt19937_64 rng(20261213);
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d dt = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * 0.002;
  const Eigen::Vector3d dr =
      Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * 0.3 * M_PI / 180;
  const Eigen::Isometry3d prior = lw::models::fromRotationVector(dt, dr) * truth[0];

  std::printf("default sweep, %zu frames at %.1f Hz, 640x480, noise 1 DN; crossarm assembly\n",
              frames.size(), rate_hz);
  std::printf("%-7s %-9s %-7s %6s %9s %9s %9s %9s %9s\n", "camera", "features", "refine", "ok",
              "t_mean", "t_max", "r_mean", "r_max", "ms/frame");
  for (int stereo = 0; stereo < 2; ++stereo) {
    for (unsigned features : {unsigned(lw::vision::kEdgeFeature),
                              unsigned(lw::vision::kEdgeFeature | lw::vision::kKltFeature)}) {
      for (int refine = 1; refine >= 0; --refine) {
        lw::vision::TrackerOptions options;
        options.features = features;
        options.refine.enabled = refine != 0;
        options.loss.max_residual_px = 5.0;
        std::optional<lw::vision::ModelTracker> tracker;
        if (stereo) {
          tracker.emplace(rig, model, options);
        } else {
          tracker.emplace(rig.left, model, options);
        }
        double sum_t = 0, max_t = 0, sum_r = 0, max_r = 0;
        int ok = 0;
        const auto t0 = std::chrono::steady_clock::now();
        for (std::size_t k = 0; k < frames.size(); ++k) {
          lw::vision::TrackedPose p;
          if (k == 0) {
            p = stereo ? tracker->initFromPose(frames[k], prior)
                       : tracker->initFromPose(frames[k].left, prior);
          } else {
            p = stereo ? tracker->track(frames[k]) : tracker->track(frames[k].left);
          }
          if (p.status != lw::vision::TrackStatus::kOk) continue;
          ++ok;
          const double et = (p.T_frame_obj.translation() - truth[k].translation()).norm() * 1e3;
          const double er =
              lw::models::rotationDistance(p.T_frame_obj.linear(), truth[k].linear()) * 180 / M_PI;
          sum_t += et;
          sum_r += er;
          max_t = std::max(max_t, et);
          max_r = std::max(max_r, er);
        }
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count() /
            frames.size();
        std::printf("%-7s %-9s %-7s %3d/%-3zu %6.3f mm %6.3f mm %6.3f deg %6.3f deg %7.1f\n",
                    stereo ? "stereo" : "mono", lw::vision::trackerFeaturesName(features).c_str(),
                    refine ? "yes" : "no", ok, frames.size(), ok ? sum_t / ok : NAN, max_t,
                    ok ? sum_r / ok : NAN, max_r, ms);
      }
    }
  }
  std::filesystem::remove_all(dir);
  return 0;
}
