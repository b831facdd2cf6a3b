// The main job (`linework run`): a task sheet run by the eight agents of one process on
// the hardware of RunOptions::hardware (the simulation by default, or a recording), with
// its report, pictures and plots.
//
// ## One run
//
// The sheet must be named TaskOrder_<Task>.txt (the Task knowledge DB's naming); its folder
// is the Task knowledge DB of the run. checkSheet() types it against the DBs first (with
// the IK reachability check); a sheet with an error runs nothing. Then an AgentHost of
// every agent but the Man-machine interface starts on inproc://, with the World built
// from the perturbation drawn with the seed, and the Man-machine interface (this thread)
// sends `Man-machineInterface/TaskInstruction/<Task>` to the TaskPlanner.
//
// ## Outputs in DIR
//
//   report.json        per command: line, agent, status, duration_s, message, its key
//                      results (numbers as numbers); `success`; with trials: success_rate
//                      and, per key figure, {n, mean, median, p95, max}
//   report.html        the same for people on one self-contained page (the commands'
//                      table, the warnings, the pictures and plots embedded; no network)
//   perturbation.yaml  the drawn truth (trials: perturbations/trial_<i>.yaml)
//   find_left.png, fig9a_find.png, view_<NN>_<Command>.png, fig9_strip.png   (pictures)
//   movevf.dat, movefc.dat, plot_movevf.png, plot_movefc.png                 (servo)
// Pictures and servo data are made for the first trial only.
//
// ## Recording (--record REC_DIR)
//
// RunOptions::record_dir records the run as a Linework dataset (datasets/FORMAT.md; what
// it holds: system.hpp, "Recording"): one frame per stereo frame Find grabbed, with the
// simulation's truth, the robot state and Find's estimate in REC_DIR/estimates, so that
//   linework eval REC_DIR --estimates REC_DIR/estimates --out EVAL
// gives Find's error against the true hole centre (points: error_mm = report.json's
// Find error_mm before its rounding to 1 um), and `linework replay REC_DIR --find <hole>`
// runs Find again on the recorded images. MoveVF works on projected image points, not
// images: they go to REC_DIR/movevf/points.csv. checkRecordDir() refuses, before anything
// runs: a recording with trials (one recording is one run: record a trial with its
// --seed), a folder that already holds a dataset or an unfinished recording, and a folder
// that cannot be written. report.json then has "record": {dir, frames, rejected,
// movevf_samples, ok, error}.
//
// Key figures (physical units in the names). The agents report what the controller knows
// (sigma_mm, final_error_px, peak_force_N, model_depth_mm, t_start_s/t_end_s on the
// hardware's clock, ...); in simulation the truth observer adds error_mm and every true_*
// figure after the task (sim_system/truth_observer.hpp):
//   Find    error_mm (found centre against the true hole centre), sigma_mm
//   MoveP   true_tip_error_mm, true_tip_error_deg (true tip against the commanded pose on
//           the TRUE hole frame), true_tcp_error_mm
//   MoveVF  true_axis_distance_mm, true_axis_angle_deg (true tip against the true hole
//           axis), final_error_px
//   MoveFC  true_depth_mm (true tip past the true entry), peak_force_N
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include <linework/system/system.hpp>

namespace linework::system {

struct RunOptions {
  SystemConfig config;  ///< config.out_dir is DIR (required).
  std::string sheet;    ///< .../TaskOrder_<Task>.txt
  int trials = 0;       ///< 0: one run (no distributions); N: N runs, seeds seed..seed+N-1.
  double task_timeout_s = 1800.0;
  std::string record_dir;  ///< "" = no recording (file comment).
  /// The hardware of each trial (hardware_instance.hpp; replay_hardware.hpp chooses by
  /// name). Required.
  HardwareFactory hardware;
};

struct TrialOutcome {
  std::uint64_t seed = 0;
  tasks::TaskReport report;
  std::string perturbation_file;
  /// "" when the hardware's observer (the simulation's truth: sim_system::truthCheck)
  /// agrees with the task's success; else why not. A trial succeeds when its task
  /// succeeded and this is "".
  std::string truth_failure;
  bool succeeded() const {
    return report.status == tasks::TaskStatus::Succeeded && truth_failure.empty();
  }
};

struct RunOutcome {
  std::vector<TrialOutcome> trials;
  double success_rate = 0.0;
  bool success = false;  ///< Every trial succeeded (TrialOutcome::succeeded).
  std::string report_file;
  std::string page_file;   ///< DIR/report.html.
  std::string strip_file;  ///< "" when no pictures.
  std::vector<std::string> plots;
  RecordingInfo recording;  ///< dir "" without --record.
};

/// The sheet typed and checked as the TaskPlanner will (diagnostics not thrown). A sheet
/// not named TaskOrder_<Task>.txt gets an error at the file.
tasks::CommandTable checkSheet(const SystemConfig& config, const std::string& sheet);

/// The --record checks (file comment): throws std::invalid_argument with the reason, e.g.
/// "--record R: already holds a dataset (R/dataset.yaml); record into a new folder".
/// Creates the folder when it does not exist (to know that it can be written).
void checkRecordDir(const std::string& record_dir, int trials);

/// Runs the task (file comment). Throws models::ParseError for a bad sheet or perturbation
/// spec (nothing runs), std::invalid_argument for bad options.
RunOutcome runTask(const RunOptions& options, std::ostream* progress = nullptr);

/// report.json's text for an outcome.
std::string reportJson(const RunOptions& options, const RunOutcome& outcome);

}  // namespace linework::system
