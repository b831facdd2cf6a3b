// Rendered stereo pairs per second: SimStereoCamera at 640 x 480 on Mesa llvmpipe
// (or whatever OpenGL EGL finds), ideal and with the lens distortion and noise of the
// shipped calibration. Aim (the render issue): >= 20 pairs/s on the development machine.
//
// Run from the source tree (it reads the default Robot and Environment DBs from
// models/ relative to the working directory):
//   build/release/bench/sim_render_bench --benchmark_counters_tabular=true
// The label says which scene was rendered: the world built from the DBs, or, when
// World::build fails, a stand-in MJCF scene of similar size (a pole, a crossarm, a
// floor and a few boxes) so the figure still exists.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/hardware.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/sim_camera.hpp>
#include <linework/sim/world.hpp>

namespace lw = linework;

namespace {

// A stand-in scene: the default scene's pole and crossarm in the same place, a floor
// and an arm-sized stack of boxes, lit like a daylight scene, plus the stereo site.
constexpr const char* kStandInMjcf = R"(<mujoco>
  <visual><headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/></visual>
  <worldbody>
    <light pos="0 -2 6" dir="0.2 0.3 -1" directional="true" castshadow="true"/>
    <geom type="plane" size="20 20 0.1" pos="0 0 -8.9" rgba="0.4 0.45 0.35 1"/>
    <geom type="cylinder" size="0.13 6" pos="1.175 0.84 -4.9" rgba="0.72 0.71 0.68 1"/>
    <geom type="box" size="0.0375 0.9 0.0375" pos="1.0375 0.84 0.6" rgba="0.62 0.64 0.66 1"/>
    <geom type="box" size="0.5 0.5 0.05" pos="0 0 -0.05" rgba="0.9 0.6 0.1 1"/>
    <geom type="capsule" size="0.08" fromto="0 0 0 0.1 0 0.615" rgba="0.9 0.5 0.1 1"/>
    <geom type="capsule" size="0.07" fromto="0.1 0 0.615 0.1 0 1.32" rgba="0.9 0.5 0.1 1"/>
    <geom type="capsule" size="0.06" fromto="0.1 0 1.32 0.85 0 1.45" rgba="0.9 0.5 0.1 1"/>
    <geom type="cylinder" size="0.04 0.05" pos="0.9 0 1.4" rgba="0.2 0.2 0.2 1"/>
    <site name="stereo_left" %s/>
  </worldbody>
</mujoco>)";

/// MJCF pos/quat attributes of a pose.
std::string poseAttributes(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  char buf[200];
  std::snprintf(buf, sizeof buf, "pos=\"%.9g %.9g %.9g\" quat=\"%.9g %.9g %.9g %.9g\"",
                T.translation().x(), T.translation().y(), T.translation().z(), q.w(), q.x(), q.y(),
                q.z());
  return buf;
}

struct Fixture {
  std::unique_ptr<lw::sim::World> world;
  std::unique_ptr<lw::sim::Renderer> renderer;
  std::string scene_label;
  std::string frame = "stereo_left";
};

Fixture makeFixture(int multisamples, int shadow_map_px) {
  Fixture f;
  const lw::models::RobotModel robot = lw::models::loadRobot("models/robots/lw6_boom/robot.yaml");
  const lw::models::Environment scene =
      lw::models::Environment::load("models/scenes/pole_crossarm/environment.yaml");
  if (robot.stereo) f.frame = robot.stereo->frame;
  try {
    f.world = std::make_unique<lw::sim::World>(lw::sim::World::build(robot, scene));
    f.scene_label = "lw6_boom + pole_crossarm";
  } catch (const std::exception& e) {
    static bool said = false;
    if (!said) {
      std::fprintf(stderr, "sim_render_bench: World::build failed (%s); using a stand-in scene\n",
                   e.what());
      said = true;
    }
    // The stand-in's camera site where the Robot DB puts the left camera.
    const Eigen::Isometry3d T_world_left =
        lw::models::Kinematics(robot).fkWorld(robot.state, f.frame);
    char mjcf[4096];
    std::snprintf(mjcf, sizeof mjcf, kStandInMjcf, poseAttributes(T_world_left).c_str());
    f.world = std::make_unique<lw::sim::World>(lw::sim::World::fromMjcf(mjcf));
    f.frame = "stereo_left";
    f.scene_label = "stand-in scene";
  }
  lw::sim::RendererOptions options;
  options.max_width_px = 2048;  // the x2 supersampled ideal render of the stereo pair
  options.max_height_px = 2048;
  options.multisamples = multisamples;
  options.shadows = shadow_map_px > 0;
  options.shadow_map_px = shadow_map_px;
  f.renderer = std::make_unique<lw::sim::Renderer>(*f.world, options);
  return f;
}

/// The shipped nominal calibration (models/robots/lw6_boom/stereo.yaml): 640 x 480,
/// fx = fy = 554.256 px, centred, k1 = -0.05, k2 = 0.01, baseline 0.30 m along +x.
lw::models::StereoRig shippedRig(bool distorted) {
  lw::models::Distortion lens;
  if (distorted) {
    lens.k1 = -0.05;
    lens.k2 = 0.01;
  }
  const lw::models::PinholeCamera camera(640, 480, 554.2562584220407, 554.2562584220407, 319.5,
                                         239.5, lens);
  lw::models::StereoRig rig{camera, camera, Eigen::Isometry3d::Identity()};
  rig.T_left_right.translation() = Eigen::Vector3d(0.30, 0.0, 0.0);
  return rig;
}

std::string shadowLabel(std::int64_t shadow_map_px) {
  return shadow_map_px > 0 ? ", shadow map " + std::to_string(shadow_map_px) : ", no shadows";
}

/// Arguments: [distortion 0/1, noise sigma, depth 0/1, multisamples, shadow map px (0: off),
/// supersampling].
void BM_StereoPair(benchmark::State& state) {
  const bool distorted = state.range(0) != 0;
  const double sigma = static_cast<double>(state.range(1));
  Fixture f = makeFixture(static_cast<int>(state.range(3)), static_cast<int>(state.range(4)));
  lw::sim::SimStereoCameraOptions options;
  options.pixel_noise_sigma = sigma;
  options.depth = state.range(2) != 0;
  options.supersampling = static_cast<int>(state.range(5));
  lw::sim::SimStereoCamera camera(
      *f.world, *f.renderer,
      {shippedRig(distorted), shippedRig(distorted), f.frame, Eigen::Isometry3d::Identity()},
      options);
  lw::models::StereoFrame frame;
  for (auto _ : state) {
    if (camera.grab(frame) != lw::models::DeviceStatus::kOk) {
      state.SkipWithError(camera.lastError().c_str());
      break;
    }
    benchmark::DoNotOptimize(frame.left.data.data());
  }
  state.counters["pairs_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(f.scene_label + (distorted ? ", distorted" : ", ideal") +
                 (sigma > 0 ? ", noise" : "") + (options.depth ? ", depth" : "") + ", MSAA " +
                 std::to_string(state.range(3)) + shadowLabel(state.range(4)) + ", supersampling " +
                 std::to_string(options.supersampling));
}

/// One ideal 640 x 480 image (no SimStereoCamera), for the share of the renderer.
void BM_RenderPinhole(benchmark::State& state) {
  Fixture f = makeFixture(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const lw::models::PinholeCamera camera = shippedRig(false).left;
  const Eigen::Isometry3d T_world_cam = f.world->trueWorldPose(f.frame);
  lw::models::Image rgb;
  for (auto _ : state) {
    if (f.renderer->renderPinhole(*f.world, camera, T_world_cam, rgb) !=
        lw::sim::RenderStatus::kOk) {
      state.SkipWithError(f.renderer->lastError().c_str());
      break;
    }
    benchmark::DoNotOptimize(rgb.data.data());
  }
  state.counters["images_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(f.scene_label + ", MSAA " + std::to_string(state.range(0)) +
                 shadowLabel(state.range(1)));
}

}  // namespace

// Wall time: llvmpipe rasterises on its own threads, so CPU time of this thread is not
// the cost.
BENCHMARK(BM_RenderPinhole)
    ->ArgNames({"msaa", "shadow_px"})
    ->Args({4, 4096})
    ->Args({4, 1024})
    ->Args({4, 0})
    ->Args({0, 1024})
    ->Args({0, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_StereoPair)
    ->ArgNames({"distort", "sigma", "depth", "msaa", "shadow_px", "ss"})
    ->Args({0, 0, 0, 4, 1024, 2})  // the defaults of RendererOptions, SimStereoCameraOptions
    ->Args({1, 2, 0, 4, 1024, 2})
    ->Args({1, 2, 1, 4, 1024, 2})
    ->Args({1, 2, 0, 4, 1024, 1})
    ->Args({0, 0, 0, 4, 0, 2})
    ->Args({1, 2, 0, 4, 0, 2})
    ->Args({1, 2, 0, 4, 0, 1})
    ->Args({1, 2, 0, 0, 0, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
