// The held bolt measured in rendered stereo images (vision/bolt_features.hpp) against the
// simulation's truth, at the start of MoveVF in the InsertBolt scene:
//   for each seeded perturbation draw (sim/perturbations/default.yaml unless given), MoveP
//   takes the bolt to 4 cm before the hole as the believed models place it, then F frames
//   are grabbed (regions of interest, the default noise and latency) while the arm holds;
//   vision::StereoBoltFeatures measures them from the believed kinematics' prediction.
// Three configurations run on the same frames (each trial is set up once per configuration:
// the same seeded draw, noise and motion): the default (the edges' axis with the kinematic
// axis prior, step 4b), the same without the prior (the anchor: step 4's plane
// intersection alone, as before the prior), and the shaded shank model
// (BoltMeasureOptions::shank_model) with the prior.
// Printed per method: the tip's and the tail point's pixel error against the TRUE pixels
// (sim::SimBoltFeatures::truePixels, the true points through the true cameras) per image,
// p50 / p95 / max, whole and split into the part across the true image axis (what moves
// the bolt off the hole's axis) and the part along it (what moves it along its axis); the rate of
// lost frames and their reasons; and the cost per stereo pair of the measurement alone
// (measureBolt) and of the windowed render, beside a whole rendered pair (the anchor: what a servo
// reading whole images pays).
//
//   build/.../bench/vision_bolt_features_bench [trials=20] [first_seed=1] [frames=20]
//       [perturbation.yaml]
// Run from the source tree.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include <linework/models/kinematics.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/vision/bolt_features.hpp>

#include "stats.hpp"
#include "support/movevf_rig.hpp"

using namespace linework;
using Clock = std::chrono::steady_clock;

namespace {

double ms(Clock::duration d) { return 1e3 * std::chrono::duration<double>(d).count(); }

void print(const char* what, const std::vector<double>& v) {
  std::printf("  %-26s p50 %.3f  p95 %.3f  max %.3f px  (%zu)\n", what, bench::quantile(v, 0.5),
              bench::quantile(v, 0.95), bench::quantile(v, 1.0), v.size());
}

/// A signed error: its mean (the bias) and the p95 of its magnitude.
void printSigned(const char* what, const std::vector<double>& v) {
  double mean = 0;
  std::vector<double> mag;
  for (double x : v) mean += x / double(std::max<size_t>(1, v.size())), mag.push_back(std::abs(x));
  std::printf("  %-26s mean %+.3f  |.| p95 %.3f px\n", what, mean, bench::quantile(mag, 0.95));
}

struct Stats {
  const char* name = "";
  bool shank_model = false;
  bool prior = true;
  int single_edge = 0, end_predicted = 0;         // images with one edge; frames with no end seen
  std::vector<double> err[2][2];                  // [camera][tip, tail]
  std::vector<double> across[2][2], along[2][2];  // signed, px
  std::vector<double> t_measure, t_frame;
  std::map<std::string, int> lost_reasons;
  int measured = 0, lost = 0;
};

void printStats(const Stats& m) {
  std::printf(" %s:\n", m.name);
  std::printf("  frames measured %d, lost %d (%.2f %%); single-edge images %d, ends predicted %d\n",
              m.measured, m.lost, 100.0 * m.lost / std::max(1, m.measured + m.lost), m.single_edge,
              m.end_predicted);
  for (const auto& [why, n] : m.lost_reasons) std::printf("    lost %4d: %s\n", n, why.c_str());
  const char* camera_name[2] = {"left", "right"};
  const char* point_name[2] = {"tip", "tail"};
  for (int c = 0; c < 2; ++c) {
    for (int k = 0; k < 2; ++k) {
      const std::string what = std::string(camera_name[c]) + " " + point_name[k];
      print((what + " |err|").c_str(), m.err[c][k]);
      printSigned((what + " across").c_str(), m.across[c][k]);
      printSigned((what + " along").c_str(), m.along[c][k]);
    }
  }
  std::printf("  measureBolt per stereo pair: median %.3f ms (one core)\n",
              bench::quantile(m.t_measure, 0.5));
  std::printf("  windowed grab + measure per frame: median %.2f ms\n",
              bench::quantile(m.t_frame, 0.5));
}

}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 20;
  const std::uint64_t first = argc > 2 ? std::stoull(argv[2]) : 1;
  const int frames = argc > 3 ? std::atoi(argv[3]) : 20;
  const std::string spec = argc > 4 ? argv[4] : "sim/perturbations/default.yaml";
  const auto sc = apps::vf::loadScenario("models/robots/lw6_boom/robot.yaml",
                                         "models/scenes/pole_crossarm/environment.yaml", spec);
  const vision::BoltShape shape = vision::BoltShape::fromRobot(sc.robot);
  constexpr int kConfigs = 3;
  Stats stats[kConfigs];
  stats[0].name = "edges, kinematic axis prior (default)";
  stats[1].name = "edges, no prior (step 4 alone: the anchor)";
  stats[1].prior = false;
  stats[2].name = "shank model, kinematic axis prior (shank_model)";
  stats[2].shank_model = true;
  std::vector<double> t_grab_full;
  int setups_failed = 0;
  for (int trial = 0; trial < kConfigs * trials; ++trial) {
    const int draw = trial / kConfigs;
    Stats& st_m = stats[trial % kConfigs];
    const std::uint64_t seed = first + std::uint64_t(draw);
    const sim::Perturbation p = sim::drawPerturbation(*sc.spec, seed, sc.robot, sc.scene);
    sim::World world = sim::World::build(
        sim::perturbRobot(sc.robot, p), sim::perturbEnvironment(sc.scene, p), sim::worldOptions(p));
    const sim::SimStereoCameraSetup setup = sim::simCameraSetup(sc.rig, p, sc.robot.stereo->frame);
    const sim::HoleMeasurement hole = sim::measureHoleForServo(world, setup, sc.hole, {});
    const models::Kinematics kin(sc.robot);
    const Eigen::VectorXd q_platform = kin.platformPositions(sc.robot.state);
    const Eigen::Isometry3d T_world_left =
        kin.fkWorld(q_platform, Eigen::VectorXd::Zero(kin.armDof()), sc.robot.stereo->frame);
    servo::ArmController controller(sc.robot, world.arm());
    const servo::MoveP move_p(sc.robot, sc.scene);
    servo::MovePRequest mp;
    mp.instruction_frame = "world";
    mp.robot_frame = "bolt_tip";
    mp.motion = {5.0, 10.0, 100.0};
    mp.q_platform = q_platform;
    mp.free_roll.enabled = true;
    mp.T_frame_target = T_world_left * hole.T_left_hole * servo::approachPose(0.04);
    const servo::MovePPlan plan = move_p.plan(mp, controller);
    if (!hole.ok || !plan.ok() || move_p.execute(plan, controller, [&] {
                                          world.step(10);
                                          return true;
                                        }).status != servo::MovePStatus::kDone) {
      if (trial % kConfigs == 0) ++setups_failed;
      continue;
    }
    sim::RendererOptions ro;
    ro.max_width_px = ro.max_height_px = 2048;
    sim::Renderer renderer(world, ro);
    sim::SimStereoCameraOptions base;
    base.seed = seed;
    sim::SimStereoCamera camera(world, renderer, setup, sim::simCameraOptions(p, base));
    sim::SimBoltFeaturesOptions fo;
    fo.pixel_sigma_px = 0;
    fo.latency_frames = 0;
    sim::SimBoltFeatures truth(world, setup, fo);
    const vision::StereoBoltFeatures::Predict predict = [&](Eigen::Isometry3d& T, double& stamp_s,
                                                            std::string&) {
      models::ArmState s;
      world.arm().read(s);
      stamp_s = s.stamp_s;
      T = kin.fkWorld(q_platform, s.position, sc.robot.stereo->frame).inverse() *
          kin.fkWorld(q_platform, s.position, "bolt_tip");
      return true;
    };
    vision::StereoBoltFeaturesOptions so;
    so.measure.shank_model = st_m.shank_model;
    if (!st_m.prior) so.axis_prior_sigma_rad = 0.0;
    vision::StereoBoltFeatures source(camera, sc.rig, shape, predict, so);
    if (trial == 0) {  // the anchor: a whole rendered pair
      models::StereoFrame whole;
      for (int i = 0; i < 3; ++i) {
        const auto a = Clock::now();
        camera.grab(whole);
        t_grab_full.push_back(ms(Clock::now() - a));
      }
    }
    source.start();
    for (int f = 0; f < frames; ++f) {
      vision::BoltImagePoints tp;
      truth.truePixels(tp);
      vision::BoltImagePoints points;
      const auto a = Clock::now();
      const models::DeviceStatus st = source.measure(points);
      const double total = ms(Clock::now() - a);
      world.step(25);
      if (st == models::DeviceStatus::kNoData && source.lastMeasurement().message.empty())
        continue;  // the latency pipeline filling
      if (st != models::DeviceStatus::kOk) {
        ++st_m.lost;
        const std::string why = source.lastError();  // grouped by the text before a number
        ++st_m.lost_reasons[why.substr(0, why.find_first_of("0123456789"))];
        continue;
      }
      ++st_m.measured;
      const vision::BoltMeasurement& last = source.lastMeasurement();
      st_m.single_edge += (last.fit[0].single_edge != 0) + (last.fit[1].single_edge != 0);
      st_m.end_predicted += last.end_predicted;
      st_m.t_frame.push_back(total);
      for (int c = 0; c < 2; ++c) {
        const Eigen::Vector2d d = (tp.tip_px[c] - tp.tail_px[c]).normalized();
        const Eigen::Vector2d n(-d.y(), d.x());
        const Eigen::Vector2d e[2] = {points.tip_px[c] - tp.tip_px[c],
                                      points.tail_px[c] - tp.tail_px[c]};
        for (int k = 0; k < 2; ++k) {
          st_m.err[c][k].push_back(e[k].norm());
          st_m.across[c][k].push_back(e[k].dot(n));
          st_m.along[c][k].push_back(e[k].dot(d));
        }
      }
    }
    // measureBolt alone on a fresh frame at the held pose.
    models::StereoFrame frame;
    camera.setRegionsOfInterest({}, {});
    for (int i = 0; i < 3 && camera.grab(frame) != models::DeviceStatus::kOk; ++i) {
    }
    Eigen::Isometry3d T;
    std::string why;
    double stamp_s = 0;
    predict(T, stamp_s, why);
    vision::BoltAxisPrior prior;
    prior.axis_left = T.linear().col(2);
    prior.sigma_rad = so.axis_prior_sigma_rad;
    const vision::BoltMeasurement m0 =
        vision::measureBolt(frame, sc.rig, T, shape, 0.05, so.measure, prior);
    Eigen::Isometry3d T_start = T;
    if (m0.ok()) T_start.translation() = m0.tip_left_m;
    for (int i = 0; i < 5; ++i) {
      const auto a = Clock::now();
      (void)vision::measureBolt(frame, sc.rig, T_start, shape, 0.05, so.measure, prior);
      st_m.t_measure.push_back(ms(Clock::now() - a));
    }
  }
  std::printf("vision_bolt_features_bench: %d trials from seed %llu, %d frames each (%s)\n", trials,
              static_cast<unsigned long long>(first), frames, spec.c_str());
  std::printf("  set-ups failed (MoveP): %d; a whole rendered pair (the anchor): %.2f ms\n",
              setups_failed, bench::quantile(t_grab_full, 0.5));
  for (const Stats& m : stats) printStats(m);
  return 0;
}
