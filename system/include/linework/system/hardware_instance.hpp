// The hardware of one run, as the AgentHost of the hardware agents holds it: the devices
// behind the seam (models/hardware/hardware_set.hpp) and what only the hardware's own
// side may add to a run, outside the controller (the simulation's truth).
//
// Implementations: sim_system::SimHardware (the simulation, with its truth observer) and
// ReplayHardwareInstance (replay_hardware.hpp: a recording). The controller talks only to
// devices(); recordingTruth() and observe() are called by the run harness and the
// recorder, never by an agent.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/hardware/hardware_set.hpp>
#include <linework/models/robot.hpp>
#include <linework/tasks/planner.hpp>
#include <linework/tasks/sheet.hpp>

namespace linework::datasets {
struct RecordedFrame;
}

namespace linework::system {

struct SystemConfig;

/// The perturbation that is the truth of a run (for the report); empty without one.
struct RunTruth {
  std::string perturbation_yaml;  ///< The drawn perturbation as a spec (YAML).
  std::string description;        ///< For people.
};

/// What a recording of a run adds beyond what the controller measured: the simulation's
/// ground truth (datasets/FORMAT.md). Called by the recorder, on the recording thread.
class RecordingTruth {
 public:
  virtual ~RecordingTruth() = default;
  /// Adds the truth of now to a Find frame: poses of the left camera (as `camera`), of
  /// every Environment DB object and feature, of `tcp` and `tip`; the point `hole`.
  virtual void annotateFrame(const std::string& camera, const std::string& tcp,
                             const std::string& tip, const std::string& hole,
                             datasets::RecordedFrame& frame) = 0;
  /// The names of the columns that movevfValues() adds to each MoveVF sample of
  /// movevf/points.csv, comma separated (the simulation: the true tip and hole centre).
  virtual std::string movevfColumns() const = 0;
  /// Their values now, comma separated.
  virtual std::string movevfValues(const std::string& tip, const std::string& hole) = 0;
};

class HardwareInstance {
 public:
  virtual ~HardwareInstance() = default;
  virtual models::HardwareSet& devices() = 0;
  /// nullptr: a recording of this hardware has no ground truth.
  virtual RecordingTruth* recordingTruth() { return nullptr; }
  virtual RunTruth truth() const { return {}; }
  /// After the task: adds the observer's true_* figures to the report's records (the
  /// commands of `table`, by index) and returns "" or why the truth disagrees with the
  /// task's success. The default (real hardware, replay) has no truth: "".
  virtual std::string observe(const tasks::CommandTable& table, tasks::TaskReport& report) {
    (void)table;
    (void)report;
    return "";
  }
};

/// Makes the hardware of one run from the configuration (its seed, perturbation, realtime)
/// and the believed models. Throws std::invalid_argument / models::ParseError with the
/// reason.
using HardwareFactory = std::function<std::unique_ptr<HardwareInstance>(
    const SystemConfig& config, const models::RobotModel& robot,
    const models::Environment& environment, const models::StereoRig& rig)>;

}  // namespace linework::system
