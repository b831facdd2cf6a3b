// The controller assembled (He & Tatsuno, sections II-IV; DESIGN.md section 7): the
// paper's eight agents, each a class of its own (system/src/agents/) with its handler
// table on a thread of its own, talking through the ZeroMQ bus (agents/bus.hpp), with the
// hardware seam (models/hardware/) behind the hardware agents.
//
// ## The agents and what they handle (messages are the paper's Sender/Command/Contents)
//
//   Man-machineInterface  the operator's side: sends TaskInstruction/<Task> to the
//                         TaskPlanner and shows the result (`linework run`, `send`, `mmi`:
//                         the CLI is its main loop; no agent process hosts it).
//   TaskPlanner           TaskInstruction/<Task>: TpMakeCommandTable on the Task knowledge
//                         DB's TaskOrder_<Task>.txt, TpExecuteCommandTable through the bus
//                         (with a HeartbeatMonitor; Wait runs here), stops at the first
//                         failing line (named file:line); after each command asks the
//                         CGDisplay for a picture. The result message carries the whole
//                         task report (encodeTaskReport below). While a task runs the
//                         planner's main loop still answers the control commands below
//                         (see "Task control"); a second TaskInstruction is rejected.
//   TaskTeachingEditor    ListTasks -> the tasks of the Task knowledge DB;
//                         CheckTask/<Task> -> the sheet's diagnostics (file:line:column).
//   MotionPlanner         MoveP (the sheet's command; TrajectoryMoveP is the paper's name,
//                         also accepted): plans the Cartesian move with servo::MoveP against
//                         its Robot and Environment DBs (every check before anything moves),
//                         then sends ControlMoveP to the ArmController and waits for it.
//                         UpdateRobotDB, UpdateEnvironmentDB: keeps its DBs current.
//   ArmController         ControlMoveP (execute the planned move), MoveVF, MoveFC, Gripper;
//                         UpdateRobotDB/UpdateEnvironmentDB from the others. Publishes
//                         "robot_state" during motions; sends UpdateRobotDB (its measured
//                         joints) to MotionPlanner, VisionSystem, CGDisplay after each.
//   VehicleController     MoveVehicle (boom joints); then UpdateRobotDB to the others.
//   VisionSystem          Find (Auto: a frame of the stereo camera, vision::findHole; Manual:
//                         the operator's clicks, ImagePointPicker), then UpdateEnvironmentDB
//                         to every agent with DBs; publishes "tracked_pose".
//   CGDisplay             Snapshot/<name>: a picture of what the controller believes (its
//                         Robot DB at the reported state, its Environment DB) from a
//                         viewpoint near the bolt and the hole (SceneRenderer).
//
// ## Task control (TaskPlanner; any sender, e.g. `linework send 'Man-machineInterface/Pause'`)
//
// tasks::TaskPlanner runs the table on a worker thread; its bus requests are relayed to
// the TaskPlanner's own thread, which owns the link (a ZeroMQ socket belongs to one
// thread) and keeps handling messages between them. Pause acts between commands (the
// command in flight finishes; a motion is not frozen halfway).
//
//   Pause    running: the next command waits. Idle: the next task starts paused (before
//            its first command), which makes single-stepping deterministic.
//   Resume   continue (idle: clears a pending Pause).
//   Step     paused: run exactly one command and pause again; running: as Pause; idle:
//            as Pause.
//   Abort    cancel the command in flight (its agent gets Abort), run nothing more; the
//            report is Aborted.
//   Status   the state and the current line.
//
// Every reply is `TaskPlanner/<Command>/<what>/<state>[/task=T/index=I/commands=N/
// name=C/line=L/where=F:L:C]` where <what> says what the command did ("pausing", "paused",
// "resuming", "stepping", "aborting", "armed: the next task starts paused", "not running",
// "status") and <state> is Idle, Running, Pausing (running; pauses after the command in
// flight), or Paused; index is the 1-based command in flight or, paused, the next to run;
// line and where are its place in the sheet. Idle has no further fields. Abort's reply
// gives the state as the Abort found it.
//
// ## Recording (SystemConfig::record; `linework run --record DIR`)
//
// With record.dir set, the host of the hardware agents records a Linework dataset
// (datasets/FORMAT.md) through datasets::Recorder:
//   - one frame per stereo frame the VisionSystem grabs for Find: the left and right
//     images, the joints of the Robot DB (platform, then arm; the measured values the
//     ArmController and VehicleController reported), T_world_tool = FK of them at the
//     TCP (believed), the calibration the vision system uses (the nominal one);
//   - ground truth of that frame from the simulation: T_world_x of stereo_left (the
//     rendered left camera, with its mount error), every Environment DB object and
//     feature, the TCP and the bolt tip; the point <hole> = the true hole centre;
//   - Find's estimate in estimates/: the point <hole> (ref world, with its covariance)
//     and the pose <hole> (ref world: the found centre, the axis of the Environment DB),
//     so `linework eval DIR --estimates DIR/estimates` gives Find's error_mm again and
//     `linework replay DIR --find <hole>` re-runs Find on the recorded images.
// MoveVF servoes on the hardware's bolt feature source (in simulation the projected points
// of sim::SimBoltFeatures, not rendered images), so it adds no dataset frame: what exists
// is recorded in
// DIR/movevf/points.csv (not part of the dataset format): per measurement
//   move,t_s,frame,stamp_s,status,tip_left_u,tip_left_v,tail_left_u,tail_left_v,
//   tip_right_u,tip_right_v,tail_right_u,tail_right_v[,<the hardware's truth columns>]
// (px of the distorted images; move = 1, 2, ... per MoveVF); in simulation the truth
// columns are true_tip_x,true_tip_y,true_tip_z,true_hole_x,true_hole_y,true_hole_z (true
// positions in the world, m; RecordingTruth, hardware_instance.hpp).
// Two frames with the same simulation time (two Finds with nothing moving between) get
// stamps 1 us apart (the format needs strictly increasing stamps). A frame the format
// refuses is counted and skipped; a write failure stops the recording (the task goes on);
// AgentHost::recording() says what happened.
//
// ControlMoveP carries the move as the MotionPlanner planned it, once (messages in
// system/src/agents/messages.hpp: typed key=value fields): the planned start and goal of the
// TCP in the arm base and the paper's speeds; the ArmController samples that trajectory at
// its own control period and solves the IK from its measured position (the paper's split:
// the motion planner makes the trajectory, the arm controller the IK and joint servo). It
// refuses the move if the arm is more than 1e-6 m / 1e-6 rad from the planned start (Robot
// DBs out of step).
//
// ## The hole, one piece of state
//
// Find (VisionSystem) and MoveVF (ArmController) change a feature's world pose. The sender
// encodes UpdateEnvironmentDB (feature, pose, covariance when measured, source), applies the
// message as it travels to its own DB and sends it to the others, which apply it by the
// same function (vision::updateEnvironment's rule); so every agent's DB holds the same
// numbers, and a MoveP in the hole's frame after a MoveVF plans and executes against the
// MoveVF's hole. The VisionSystem also publishes the pose, with its covariance, on
// "tracked_pose" (the CGDisplay subscribes).
//
// ## Hardware (the seam: models/hardware/)
//
// The hardware agents (ArmController, VehicleController, VisionSystem, CGDisplay) share one
// HardwareInstance (hardware_instance.hpp) made by the HardwareFactory given to the host:
// the simulation (sim_system::simHardwareFactory: the World built from the PERTURBED DBs
// while every agent holds the NOMINAL ones) or a recording (replay_hardware.hpp). So the
// four live in one process (AgentHost refuses otherwise). Every agent holds its own
// believed DBs; the hardware gives measurements only. No agent reads the simulation's
// truth: the simulation's truth observer adds the true_* figures to the report after the
// task (HardwareInstance::observe).
//
// ## Processes
//
// One process (`linework run`): a Broker on inproc:// and all agents as threads. Several
// processes (`linework agent NAME[,NAME...] --config system.yaml`): tcp on loopback by
// default; the process that hosts the TaskPlanner binds the broker (so the planner's
// heartbeat monitor outlives any agent it watches); optional CURVE keys. A request to an
// agent whose heartbeats stop ends within misses * period (3 x 0.25 s by default) and the
// task stops at that line naming the agent.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <linework/agents/bus.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/robot.hpp>
#include <linework/system/hardware_instance.hpp>
#include <linework/tasks/planner.hpp>
#include <linework/tasks/registry.hpp>

namespace linework::system {

/// The paper's eight agents, in its order.
const std::vector<std::string>& agentNames();
/// The four that drive the hardware (one process).
const std::vector<std::string>& hardwareAgentNames();

/// The system's configuration (system.yaml; see system/config/system.yaml).
struct SystemConfig {
  std::string robot_file = "models/robots/lw6_boom/robot.yaml";
  std::string scene_file = "models/scenes/pole_crossarm/environment.yaml";
  std::string task_db = "tasks/sheets";
  std::vector<std::string> plugins;

  agents::BusEndpoints endpoints;  ///< Default inproc.
  agents::BusSecurity security;    ///< Broker keys and this process's client keys.
  /// 0.25 s: a busy two-core machine can starve a thread for a few tenths of a second,
  /// and a lost agent is still noticed within 0.75 s.
  double heartbeat_period_s = 0.25;
  int heartbeat_misses = 3;
  /// How long the TaskPlanner waits for the heartbeats of a table's agents before it
  /// fails the task "agent X is not running".
  double startup_wait_s = 10.0;

  /// The hardware of the hardware agents: "sim" (the simulation) or "replay:DIR" (a
  /// recording); system.yaml `hardware:`, `linework run --hardware`.
  std::string hardware = "sim";
  /// What MoveVF servoes on: "hardware" (the hardware's own bolt feature source; in
  /// simulation the projected true points, a test oracle) or "images" (the ArmController
  /// measures the bolt in the stereo camera's frames, vision::StereoBoltFeatures, from its
  /// Robot DB's prediction). system.yaml `bolt_features:`, `linework run --bolt-features`.
  std::string bolt_features = "hardware";
  std::string perturbation_file = "sim/perturbations/default.yaml";  ///< "" = none.
  std::uint64_t seed = 1;
  /// Pace the simulation to the wall clock (sim time never ahead of wall time).
  bool realtime = false;
  /// Where pictures, servo histories and the drawn perturbation go; "" = nowhere.
  std::string out_dir;
  bool pictures = true;

  /// Recording of the run (file comment, "Recording"); dir "" = none. Not read from
  /// system.yaml.
  struct Record {
    std::string dir;
    std::string object;       ///< Default object of the estimates (the Find target).
    std::string description;  ///< Into dataset.yaml.
  } record;

  /// Reads a system.yaml. Throws models::ParseError "file:line:column: message" for an
  /// unknown key, a wrong type, a bad transport or port. Relative paths in the file are
  /// taken as they are (relative to the working directory, like the CLI's).
  static SystemConfig load(const std::string& path);
};

/// What a recording holds (AgentHost::recording()).
struct RecordingInfo {
  std::string dir;  ///< "" when not recording.
  std::int64_t frames = 0;
  std::int64_t rejected = 0;        ///< Frames the format refused (not written).
  std::int64_t movevf_samples = 0;  ///< Lines of movevf/points.csv.
  bool ok = true;                   ///< No write failure, closed properly.
  std::string error;                ///< The last problem ("" when none).
};

struct BrokerInfo {
  std::uint64_t routed = 0, rejected = 0;
  std::vector<std::string> last_rejections;
};

/// Hosts a set of agents (threads) of one process, and the broker when asked.
class AgentHost {
 public:
  /// Starts `names` (each from agentNames(), except Man-machineInterface, which the CLI
  /// is); the hardware agents on the hardware that `hardware` makes. Throws
  /// std::invalid_argument for an unknown name, a hardware agent without the other three,
  /// hardware agents without a factory, or a bad config; models::ParseError for bad DB or
  /// perturbation files; std::runtime_error when the broker cannot bind or the recording
  /// cannot be created.
  AgentHost(const SystemConfig& config, const std::vector<std::string>& names, bool host_broker,
            std::shared_ptr<agents::BusContext> context = nullptr,
            const HardwareFactory& hardware = {});
  ~AgentHost();  ///< stop().
  AgentHost(const AgentHost&) = delete;
  AgentHost& operator=(const AgentHost&) = delete;

  /// Asks every agent to stop after its present command and joins the threads.
  void stop();
  std::shared_ptr<agents::BusContext> context() const;
  const agents::BusEndpoints& endpoints() const;  ///< As bound (ports resolved).
  /// The broker's counters (zeros when this host has no broker).
  BrokerInfo brokerInfo() const;
  /// Commands handled and rejected by the agent `name` of this host.
  std::pair<std::uint64_t, std::uint64_t> agentCounts(const std::string& name) const;
  /// The drawn truth (empty when this host has no hardware, or it has none).
  RunTruth truth() const;
  /// The hardware of the hardware agents; nullptr when this host has none. For the run
  /// harness (HardwareInstance::observe), never for an agent.
  HardwareInstance* hardware() const;
  /// The recording (SystemConfig::record); final after stop(), which closes it.
  RecordingInfo recording() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// The TaskInstruction result: the report as key=value fields (and back).
tasks::CommandResult encodeTaskReport(const tasks::TaskReport& report);
tasks::TaskReport decodeTaskReport(const tasks::CommandResult& result);

/// The Man-machine interface's request: `Man-machineInterface/TaskInstruction/<task>` to the
/// TaskPlanner, waiting up to `timeout` for the report. A bus failure (no TaskPlanner, lost)
/// becomes a Failed report saying so.
tasks::TaskReport sendTaskInstruction(agents::AgentLink& link, const std::string& task,
                                      std::chrono::duration<double> timeout,
                                      const agents::HeartbeatMonitor* monitor = nullptr);

/// The sheet check of the TaskPlanner (IK reachability through servo::ArmIk at the Robot
/// DB's present state): a SheetContext loaded from the DBs.
tasks::SheetContext checkedContext(const std::string& robot_file, const std::string& scene_file);

/// A registry with the built-ins and the plugins (std::invalid_argument from loadPlugin).
tasks::CommandRegistry makeRegistry(const std::vector<std::string>& plugins);

}  // namespace linework::system
