// The simulated world: MuJoCo physics of the robot on its platform, the bolt in the
// gripper and the work objects, generated from the Robot DB and the Environment DB
// (DESIGN.md section 6). The world is built from the models it is given; to make
// the truth differ from what the controller believes, build it from perturbed
// models (see perturbation.hpp) and give the controller the nominal ones.
//
// MuJoCo stays inside sim/src: this header needs only Eigen and the models.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <linework/models/environment.hpp>
#include <linework/models/hardware.hpp>
#include <linework/models/robot.hpp>

namespace linework::sim {

struct WorldOptions {
  double timestep_s = 0.001;  ///< Physics step; contact is tuned for 1 ms.
  double gravity_mps2 = 9.81;
  /// Noise and bias of the simulated wrist F/T sensor (seeded; see ForceTorqueSensor).
  Eigen::Matrix<double, 6, 1> ft_bias = Eigen::Matrix<double, 6, 1>::Zero();  ///< [N; N m]
  double ft_noise_force_N = 0.0;    ///< Standard deviation per axis.
  double ft_noise_torque_Nm = 0.0;  ///< Standard deviation per axis.
  std::uint64_t seed = 1;           ///< Seeds every random draw of the world.
  /// Empty when usable, else the reason. The timestep must be in (0, 2 ms]: the contact
  /// model's 4 ms time constant needs at least two steps (mjcf_builder.hpp).
  std::string validate() const;
};

/// One contact between the held bolt and the environment (ground truth).
struct BoltContact {
  std::string object;  ///< Environment object touched.
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitZ();  ///< Unit, into the bolt.
  double penetration_m = 0.0;  ///< Overlap of the two shapes (> 0 when they overlap).
  Eigen::Vector3d force_world_N = Eigen::Vector3d::Zero();  ///< On the bolt (normal + friction).
};

class World {
 public:
  /// Generates MJCF from the DBs and loads it. Throws std::invalid_argument with the
  /// reason (and MuJoCo's message) when the model cannot be built.
  static World build(const models::RobotModel& robot, const models::Environment& environment,
                     const WorldOptions& options = {});
  /// A world from MJCF text directly, for tests and tools (no arm or F/T devices
  /// unless the MJCF defines them the way build() does: see sim/src/mjcf_builder.hpp).
  /// The options' timestep and gravity replace the MJCF's <option>. Frames are the named
  /// bodies and sites.
  static World fromMjcf(const std::string& mjcf, const WorldOptions& options = {});
  /// The same from an MJCF file on disk (MuJoCo reads the file; relative asset paths are
  /// resolved against its folder). A file written by writeMjcf() gives back the same
  /// world: the generated MJCF holds its meshes inline and the device metadata in
  /// <custom>. Throws std::invalid_argument with MuJoCo's message.
  static World fromMjcfFile(const std::string& path, const WorldOptions& options = {});

  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  /// The generated MJCF text (what MuJoCo loaded).
  const std::string& mjcf() const;
  /// Writes mjcf() to `path` (for MuJoCo's viewer, or to inspect the model). Throws
  /// std::runtime_error when the file cannot be written.
  void writeMjcf(const std::string& path) const;
  double time_s() const;
  /// Advances the physics n steps (n <= 0: nothing). Each step updates the joint servos
  /// (rate-limited references, gravity feed-forward; sim/src/sim_devices.hpp), then
  /// MuJoCo integrates; afterwards the poses are those of the new state. If MuJoCo meets
  /// a non-finite acceleration or overflows its contact list, the devices report kFault
  /// with the reason until reset().
  void step(int n = 1);
  /// Back to the initial state (the robot at the Robot DB's present state).
  void reset();

  /// The simulated devices; valid while the world lives. The arm's joints are the Robot
  /// DB's movable arm joints; platform() has the movable platform joints (boom slew and
  /// lift), held at the DB state until commanded. A world without them (fromMjcf of a
  /// plain scene) gives a device of 0 joints and an F/T sensor whose read() is kFault.
  models::Arm& arm();
  models::Arm& platform();
  models::ForceTorqueSensor& forceTorque();

  /// Ground truth: T_world_frame of a robot frame (link, named frame, sensor frame,
  /// e.g. "bolt_tip", "tool", "stereo_left") or an environment object or feature
  /// (e.g. "Hole_RoadSide_CrossArm"), as simulated now. Throws std::out_of_range for
  /// an unknown name.
  Eigen::Isometry3d trueWorldPose(const std::string& frame) const;
  /// Ground truth: the total contact wrench on the held bolt from the environment,
  /// in world coordinates, force in N and torque in N m about the bolt tip (the present
  /// tip). Contact quantities are those of the last solved step (or of reset()'s
  /// equilibrium solve), 1 ms older than the poses. Zero without a held bolt.
  models::Wrench trueBoltContactWrench() const;
  /// Ground truth: the bolt's contacts of the last solved step.
  std::vector<BoltContact> trueBoltContacts() const;

  struct Impl;
  Impl& impl() { return *impl_; }  ///< For the renderer and tests inside sim/.
  const Impl& impl() const { return *impl_; }

 private:
  explicit World(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::sim
