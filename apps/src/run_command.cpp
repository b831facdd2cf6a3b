// `linework run`: the main job, a task sheet run by the eight agents of one process
// (system/include/linework/system/run.hpp), in simulation or on a recording.
//
// Writes DIR/report.json and DIR/report.html (run.hpp, "Outputs in DIR").
//
//   linework run tasks/sheets/TaskOrder_InsertBolt.txt [--robot R] [--scene S]
//                [--trials N] [--seed S] [--perturb FILE] [--plugin LIB...] [--no-pictures]
//                [--realtime] [--record REC_DIR] [--hardware sim|replay:REC_DIR]
//                [--bolt-features hardware|images] --out DIR [--overwrite]
//
// --hardware replay:REC_DIR runs the same agents on a recording made with --record: its
// frames are the stereo camera, its joints a read-only arm (motion commands are refused).
//
// --record REC_DIR records the run as a Linework dataset (run.hpp, "Recording"); evaluate
// Find against the truth with `linework eval REC_DIR --estimates REC_DIR/estimates --out E`.
// It cannot be combined with --trials.
//
// Exit status: 0 the task succeeded (every trial), 1 it failed (the report names the
// line), 2 bad input (a sheet with errors: nothing runs, every file:line:column printed).
#include <CLI/CLI.hpp>
#include <iostream>

#include <linework/sim_system/sim_hardware.hpp>
#include <linework/system/replay_hardware.hpp>
#include <linework/system/run.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"
#include "output_folders.hpp"

namespace linework::apps {

namespace {

struct RunArgs {
  std::string sheet, robot_file, scene_file, out_dir, perturb;
  std::vector<std::string> plugins;
  int trials = 0;
  std::uint64_t seed = 1;
  bool no_pictures = false;
  bool realtime = false;
  bool overwrite = false;
  std::string record_dir;
  std::string hardware = "sim";
  std::string bolt_features = "hardware";
};

int runRun(const RunArgs& a) {
  system::RunOptions o;
  o.config.robot_file = a.robot_file;
  o.config.scene_file = a.scene_file;
  o.config.plugins = a.plugins;
  o.config.perturbation_file = a.perturb == "none" ? std::string() : a.perturb;
  o.config.seed = a.seed;
  o.config.out_dir = a.out_dir;
  o.config.pictures = !a.no_pictures;
  o.config.realtime = a.realtime;
  o.sheet = a.sheet;
  o.trials = a.trials;
  o.record_dir = a.record_dir;
  o.config.hardware = a.hardware;
  o.config.bolt_features = a.bolt_features;
  o.hardware = system::hardwareFactory(a.hardware, sim_system::simHardwareFactory());
  const bool replay = a.hardware != "sim";
  if (replay && (a.trials > 0 || !a.record_dir.empty()))
    throw std::invalid_argument(
        "--hardware " + a.hardware +
        ": a replay is one run of its recording (no --trials, no --record)");
  refuseToOverwrite(a.out_dir, {"report.json", "report.html"}, "a run report", a.overwrite);
  system::checkRecordDir(o.record_dir, o.trials);  // exit 2 before anything runs
  const tasks::CommandTable table = system::checkSheet(o.config, o.sheet);
  if (!table.ok()) {
    std::cerr << table.diagnosticsText();
    std::cerr << a.sheet << ": " << table.errorCount() << " error"
              << (table.errorCount() == 1 ? "" : "s") << "; nothing was run\n";
    return 2;
  }
  std::cout << "Running " << a.sheet << " (" << table.commands.size() << " commands) ";
  if (replay) {
    std::cout << "on " << a.hardware << "\n";
  } else {
    std::cout << "in simulation, perturbation "
              << (o.config.perturbation_file.empty() ? "none" : o.config.perturbation_file)
              << ", seed " << a.seed
              << (a.trials ? ", " + std::to_string(a.trials) + " trials" : "") << "\n";
  }
  const system::RunOutcome r = system::runTask(o, &std::cout);
  if (a.trials) {
    std::cout << "success rate " << r.success_rate * 100.0 << "% of " << r.trials.size()
              << " trials\n";
  }
  std::cout << "report: " << r.report_file << "\n";
  std::cout << "page: " << r.page_file << "\n";
  if (!r.strip_file.empty()) std::cout << "pictures: " << r.strip_file << "\n";
  for (const auto& p : r.plots) std::cout << "plot: " << p << "\n";
  if (!r.recording.dir.empty()) {
    const auto& rec = r.recording;
    std::cout << "recording: " << rec.dir << " (" << rec.frames << " frame"
              << (rec.frames == 1 ? "" : "s") << ", " << rec.movevf_samples
              << " MoveVF samples in movevf/points.csv"
              << (rec.rejected ? ", " + std::to_string(rec.rejected) + " frames refused" : "")
              << ")" << (rec.ok ? "" : "; FAILED: " + rec.error) << "\n"
              << "evaluate: linework eval " << rec.dir << " --estimates " << rec.dir
              << "/estimates --out " << rec.dir << "/eval\n";
  }
  return r.success ? 0 : 1;
}

}  // namespace

void addRunCommand(CLI::App& app, CommandSet& commands) {
  auto args = std::make_shared<RunArgs>();
  args->perturb = dataFile("sim/perturbations/default.yaml");
  CLI::App* run = app.add_subcommand(
      "run",
      "Run a task sheet with the eight agents, in simulation or on a recording (report, "
      "pictures, plots)");
  run->add_option("sheet", args->sheet, "Task sheet TaskOrder_<Task>.txt")->required();
  addRobotAndScene(run, args->robot_file, args->scene_file);
  run->add_option("--out", args->out_dir, "Output folder (report.json, pictures)")->required();
  run->add_option("--trials", args->trials, "Run N times with seeds seed..seed+N-1 (statistics)")
      ->check(CLI::Range(0, 100000));
  run->add_option("--seed", args->seed, "Seed of the perturbation draw")->capture_default_str();
  run->add_option("--perturb", args->perturb, "Perturbation spec ('none': the nominal truth)")
      ->capture_default_str();
  run->add_option("--plugin", args->plugins, "Shared library adding commands");
  run->add_flag("--no-pictures", args->no_pictures, "Skip the CG display's pictures");
  run->add_flag("--realtime", args->realtime, "Pace the simulation to the wall clock");
  run->add_flag("--overwrite", args->overwrite, "Replace the report of an earlier run in --out");
  run->add_option("--record", args->record_dir,
                  "Record the run as a dataset (Find's stereo frames, truth, robot state, "
                  "estimates) into this new folder");
  run->add_option("--hardware", args->hardware,
                  "What the agents run on: sim (the simulation) or replay:REC_DIR (a recording "
                  "made with --record; motion commands are refused)")
      ->capture_default_str();
  run->add_option("--bolt-features", args->bolt_features,
                  "What MoveVF servoes on: hardware (the hardware's bolt points; in simulation "
                  "the projected true points) or images (the bolt measured in the stereo frames)")
      ->check(CLI::IsMember({"hardware", "images"}))
      ->capture_default_str();
  commands.add(run, [args]() { return runRun(*args); });
}

}  // namespace linework::apps
