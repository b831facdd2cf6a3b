// The `linework` command line: wires the modules, nothing more (DESIGN.md section 3).
#include <CLI/CLI.hpp>
#include <iostream>

#include <linework/models/errors.hpp>
#include <linework/models/log.hpp>

#include "command_set.hpp"
#include "commands.hpp"
#include "data_paths.hpp"

using linework::apps::addRobotAndScene;

int main(int argc, char** argv) {
  namespace apps = linework::apps;
  CLI::App app{
      "Linework: open robot controller for a power-distribution-line maintenance robot.\n"
      "Exit status: 0 success, 1 failure, 2 bad input (file, argument)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "linework 0.1.0");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str()
      ->check([](const std::string& text) {
        return linework::log::parseLevel(text) ? std::string()
                                               : "'" + text +
                                                     "' is not a log level (trace, debug, info, "
                                                     "warn, error, off)";
      });

  CLI::App* models = app.add_subcommand("models", "Robot and Environment DBs: show, import");
  models->require_subcommand(1);
  std::string show_file;
  CLI::App* show =
      models->add_subcommand("show", "Print a readable summary of a robot or scene file");
  show->add_option("FILE", show_file, "Robot DB or Environment DB (YAML)")->required();

  apps::ImportArgs import_args;
  CLI::App* import =
      models->add_subcommand("import", "Convert a CAD file (.3ds .obj .stl .dae ...) to DB meshes");
  import->add_option("FILE", import_args.input, "CAD file to read (through assimp)")->required();
  import->add_option("--out", import_args.out_dir, "Folder to write .obj/.stl/.cao files into")
      ->required();
  import
      ->add_option("--unit-scale", import_args.unit_scale,
                   "File units to metres (1 for m, 0.001 for mm, 0.0254 for inches)")
      ->check(CLI::PositiveNumber);
  import->add_flag("--merge", import_args.merge, "One mesh for the whole file");
  import->add_flag("--overwrite", import_args.overwrite, "Replace files that exist");

  apps::InspectArgs inspect_args;
  CLI::App* inspect = app.add_subcommand(
      "inspect", "Load robot, scene and stereo calibration together; locate the target feature");
  addRobotAndScene(inspect, inspect_args.robot_file, inspect_args.scene_file);
  inspect->add_option("--feature", inspect_args.feature, "Feature to locate")
      ->capture_default_str();

  apps::RenderArgs render_args;
  CLI::App* render = app.add_subcommand(
      "render", "Render the simulated robot and scene from a virtual viewpoint into a PNG");
  addRobotAndScene(render, render_args.robot_file, render_args.scene_file);
  render->add_option("--view", render_args.view,
                     "Named view: overview (default; arm, pole and crossarm), left, right "
                     "(the stereo cameras, with their calibration)");
  render->add_option("--eye", render_args.eye, "Free view: eye position x,y,z (world, m)");
  render->add_option("--look-at", render_args.look_at,
                     "Free view: point looked at x,y,z (world, m)");
  render->add_option("--width", render_args.width_px, "Image width, px")
      ->check(CLI::Range(1, 8192));
  render->add_option("--height", render_args.height_px, "Image height, px")
      ->check(CLI::Range(1, 8192));
  render->add_option("--fov", render_args.fov_deg,
                     "Vertical field of view of overview and free views, degrees (default 45)");
  render->add_option("--out", render_args.out, "PNG file to write")->required();

  CLI::App* dataset =
      app.add_subcommand("dataset", "Datasets: synthesise, show, import, export, convert");
  dataset->require_subcommand(1);
  apps::SynthArgs synth_args;
  CLI::App* synth = dataset->add_subcommand(
      "synth",
      "Simulate a joint trajectory (or render a calibration sweep of a target), write a dataset "
      "with truth");
  addRobotAndScene(synth, synth_args.robot_file, synth_args.scene_file);
  synth->add_option("--trajectory", synth_args.trajectory_file,
                    "CSV of waypoints: time_s,<joint>... (rad, m)");
  synth->add_option("--sweep", synth_args.sweep, "Named sweep: default");
  synth->add_option("--target", synth_args.target,
                    "Calibration sweep of a target instead (as calibrate's --board: "
                    "chessboard:9x6:0.04, aprilgrid:..., circles:...); true rig in "
                    "OUT/true_stereo.yaml");
  synth->add_option("--views", synth_args.views, "--target: stereo views to render")
      ->capture_default_str();
  synth->add_option("--rig", synth_args.rig_file,
                    "--target: stereo calibration file of the rig to render (default: the "
                    "robot's)");
  synth->add_option("--out", synth_args.out_dir, "Dataset folder to write")->required();
  synth->add_option("--rate", synth_args.frame_rate_hz, "Frame rate, Hz")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  synth->add_option("--noise", synth_args.noise_dn, "Image noise sigma, grey levels")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  synth->add_option("--perturb", synth_args.perturbation_file,
                    "Perturbation spec (truth differs from the model), e.g. "
                    "sim/perturbations/default.yaml");
  synth->add_option("--seed", synth_args.seed, "Seed of noise and perturbation draws")
      ->capture_default_str();
  synth->add_flag("--depth", synth_args.depth, "Also write left depth images");
  synth->add_flag("--overwrite", synth_args.overwrite, "Replace a dataset in --out");
  std::string dataset_dir;
  bool decode_images = false;
  CLI::App* dataset_show = dataset->add_subcommand("show", "Validate a dataset and summarise it");
  dataset_show->add_option("DIR", dataset_dir, "Dataset folder")->required();
  dataset_show->add_flag("--decode", decode_images, "Decode every image too");

  apps::TriangulateArgs tri_args;
  CLI::App* tri = app.add_subcommand(
      "triangulate", "Triangulate raw pixel pairs of a calibrated stereo pair, with covariance");
  tri->add_option("--calib", tri_args.calib_file, "Stereo calibration (OpenCV FileStorage)")
      ->required();
  tri->add_option("--pixels", tri_args.pixels_file, "CSV: u_left,v_left,u_right,v_right (raw px)")
      ->required();
  tri->add_option("--out", tri_args.out_file, "CSV to write: x,y,z (m), covariance, error")
      ->required();
  tri->add_option("--method", tri_args.method, "optimal, dlt or midpoint")->capture_default_str();
  tri->add_option("--sigma", tri_args.sigma_px, "Pixel noise for the covariance, px")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();

  apps::CommandSet commands;
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "Calibrate cameras: mono, stereo, hand-eye; convert files; print a target");
  calibrate->require_subcommand(1);
  apps::addCalibrateCommands(*calibrate, commands);
  apps::addHandEyeCommands(*calibrate, commands);
  apps::addFindCommand(app, commands);
  apps::addTrackCommand(app, commands);
  apps::addTasksCommands(app, commands);
  apps::addRunCommand(app, commands);
  apps::addAgentCommands(app, commands);
  apps::addReplayCommand(app, commands);
  apps::addEvalCommand(app, commands);
  apps::addDatasetImportCommand(*dataset, commands);
  apps::addTuneVfCommand(app, commands);
  apps::addAprilTagCommand(app, commands);
  apps::addCaptureCommand(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int status = app.exit(e);
    return status == 0 ? 0 : 2;
  }

  linework::log::setLevel(*linework::log::parseLevel(log_level));
  try {
    if (show->parsed()) return apps::modelsShow(show_file);
    if (import->parsed()) return apps::modelsImport(import_args);
    if (inspect->parsed()) return apps::inspect(inspect_args);
    if (render->parsed()) return apps::render(render_args);
    if (synth->parsed()) return apps::datasetSynth(synth_args);
    if (tri->parsed()) return apps::triangulate(tri_args);
    if (dataset_show->parsed()) return apps::datasetShow(dataset_dir, decode_images);
    if (const auto status = commands.runParsed()) return *status;
  } catch (const linework::models::ParseError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "linework: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "linework: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
