// The simulation as the controller's hardware: one run's World, built from the PERTURBED
// Robot and Environment DBs (the truth, drawn from the perturbation spec with the seed),
// behind the seam's devices (models/hardware/hardware_set.hpp), while every agent holds
// the NOMINAL models. Its truth observer (truth_observer.hpp) samples the World after
// every step and scores the finished task; nothing in the controller calls it.
//
// Devices (all under one lock: the World is not thread-safe):
//   clock        waitFor(period) steps the physics round(period / timestep) steps, paced to
//                the wall clock when realtime (never catching up after idling by more than
//                50 ms), then lets the observer sample.
//   arm, platform, wrist_ft   the World's joint servos and F/T sensor.
//   gripper      acknowledges Open and Close: the simulation holds the bolt fixed.
//   stereo       the rendered pair (sim::SimStereoCamera with the perturbed rig, noise
//                and latency); its renderer is made on the first grab, on the grabbing
//                thread, and released after each grab.
//   bolt_features  sim::SimBoltFeatures: the true bolt points projected ("projected", a
//                test oracle, see sim/servo_features.hpp), latency and noise of the draw.
//   picker       the simulated operator: clicks the true hole centre to the nearest pixel.
//   renderer     the CG display's pictures, drawn from the BELIEVED DBs it is given.
#pragma once

#include <memory>

#include <linework/system/hardware_instance.hpp>
#include <linework/system/system.hpp>

namespace linework::sim_system {

class SimHardware final : public system::HardwareInstance {
 public:
  /// Draws the perturbation (config.perturbation_file with config.seed; none when "") and
  /// builds the World. Throws models::ParseError for a bad spec, std::invalid_argument when
  /// the robot has no stereo mount or holds no bolt, or the World cannot be built.
  SimHardware(const system::SystemConfig& config, const models::RobotModel& robot,
              const models::Environment& environment, const models::StereoRig& rig);
  ~SimHardware() override;

  models::HardwareSet& devices() override;
  system::RecordingTruth* recordingTruth() override;
  system::RunTruth truth() const override;
  /// The truth observer's figures (truth_observer.hpp) and truthCheck().
  std::string observe(const tasks::CommandTable& table, tasks::TaskReport& report) override;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// The factory of `linework run` and `linework agent` on the simulation.
system::HardwareFactory simHardwareFactory();

}  // namespace linework::sim_system
