// `linework eval`: estimates of a run folder against a dataset's ground truth
// (datasets/evaluation.hpp).
//
//   linework eval DIR --estimates RUN_DIR --out REPORT_DIR [--object NAME] [--camera NAME]
//                 [--no-plots]
//
// REPORT_DIR gets report.json (keys in datasets/FORMAT.md, "Evaluation report"),
// pose_errors.csv / point_errors.csv (per frame), and, drawn by gnuplot (run as a
// subprocess; skipped with a warning when it is not installed), pose_errors.png (error
// over frames), pose_histogram.png (histograms) and point_errors.png (when the run has
// points). MoveVF/MoveFC results are not evaluated yet (report.json: motion_commands
// null). Exit 0 on success, 2 for bad input.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>
#include <linework/datasets/evaluation.hpp>

#include "cli_inputs.hpp"
#include "command_set.hpp"

namespace linework::apps {

namespace {

namespace fs = std::filesystem;

struct EvalArgs {
  std::string dataset;
  std::string estimates;
  std::string out;
  std::string object;
  std::string camera;
  bool no_plots = false;
};

std::string quotedForGnuplot(const fs::path& p) {
  std::string s = "'";
  for (char c : p.string()) s += c == '\'' ? std::string("''") : std::string(1, c);
  return s + "'";
}

bool haveGnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

// Runs gnuplot on `script`; false (with the reason on stderr) when it fails.
bool runGnuplot(const fs::path& script) {
  const std::string cmd = "gnuplot " + quotedForGnuplot(script) + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return false;
  std::string output;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) output += buf;
  const int status = pclose(pipe);
  if (status != 0) std::cerr << "warning: gnuplot failed on " << script << ":\n" << output;
  return status == 0;
}

std::vector<std::string> plot(const datasets::Evaluation& ev, const fs::path& out) {
  std::vector<std::string> written;
  const fs::path script = out / "plots.gp";
  std::ostringstream gp;
  gp << "set terminal pngcairo size 900,600 font 'sans,11'\nset datafile separator ','\n"
     << "set grid\nset key top left\n";
  const auto& p = ev.poses;
  if (p.ok > 0) {
    const fs::path data = out / "pose_errors.csv";
    gp << "set output " << quotedForGnuplot(out / "pose_errors.png") << "\n"
       << "set multiplot layout 2,1 title 'Tracked " << p.object << " against ground truth ("
       << p.ok << " of " << p.frames << " frames ok)'\n"
       << "set ylabel 'translation error [mm]'\nunset xlabel\n"
       << "plot " << quotedForGnuplot(data)
       << " using 1:($2 == 1 ? $3 : NaN) skip 1 with linespoints pt 7 ps 0.6 lc rgb '#1f77b4' "
          "title sprintf('mean %.3f mm, RMSE %.3f mm, drift %.4f mm/frame', "
       << p.translation_mm.mean << ", " << p.translation_mm.rmse << ", "
       << p.drift_translation_mm_per_frame << ")\n"
       << "set ylabel 'rotation error [deg]'\nset xlabel 'frame'\n"
       << "plot " << quotedForGnuplot(data)
       << " using 1:($2 == 1 ? $4 : NaN) skip 1 with linespoints pt 7 ps 0.6 lc rgb '#d62728' "
          "title sprintf('mean %.3f deg, max %.3f deg', "
       << p.rotation_deg.mean << ", " << p.rotation_deg.max << ")\n"
       << "unset multiplot\n";
    written.push_back("pose_errors.png");
    const double wt = std::max(p.translation_mm.max / 12.0, 1e-6);
    const double wr = std::max(p.rotation_deg.max / 12.0, 1e-6);
    gp << "set output " << quotedForGnuplot(out / "pose_histogram.png") << "\n"
       << "set multiplot layout 1,2 title 'Error histograms (" << p.ok << " frames)'\n"
       << "set style fill solid 0.6 border -1\nset ylabel 'frames'\nset yrange [0:*]\n"
       << "set xrange [0:*]\nset xlabel 'translation error [mm]'\nw = " << wt
       << "\nset boxwidth w\n"
       << "plot " << quotedForGnuplot(data)
       << " using (w*floor($3/w)+w/2):($2 == 1 ? 1 : 0) skip 1 smooth freq with boxes lc rgb "
          "'#1f77b4' notitle\n"
       << "set xlabel 'rotation error [deg]'\nw = " << wr << "\nset boxwidth w\n"
       << "plot " << quotedForGnuplot(data)
       << " using (w*floor($4/w)+w/2):($2 == 1 ? 1 : 0) skip 1 smooth freq with boxes lc rgb "
          "'#d62728' notitle\n"
       << "unset multiplot\nset yrange [*:*]\nset xrange [*:*]\nset boxwidth\n";
    written.push_back("pose_histogram.png");
  }
  if (ev.points.ok > 0) {
    gp << "set output " << quotedForGnuplot(out / "point_errors.png") << "\n"
       << "set title 'Measured points against ground truth (" << ev.points.ok << " of "
       << ev.points.estimates << " ok)'\nset xlabel 'frame'\nset ylabel 'point error [mm]'\n"
       << "plot " << quotedForGnuplot(out / "point_errors.csv")
       << " using 1:3 skip 1 with linespoints pt 7 ps 0.6 lc rgb '#2ca02c' "
          "title sprintf('mean %.3f mm, max %.3f mm', "
       << ev.points.error_mm.mean << ", " << ev.points.error_mm.max << ")\n";
    written.push_back("point_errors.png");
  }
  if (written.empty()) return written;
  writeFileAtomically(script.string(), gp.str());
  if (!haveGnuplot()) {
    std::cerr << "warning: gnuplot is not installed: no plots (the script is " << script << ")\n";
    return {};
  }
  if (!runGnuplot(script)) return {};
  return written;
}

int runEval(const EvalArgs& args) {
  const datasets::Dataset ds = datasets::Dataset::open(args.dataset);
  const datasets::Estimates est = datasets::readEstimates(args.estimates);
  const datasets::Evaluation ev =
      datasets::evaluate(ds, est, {.object = args.object, .camera = args.camera});
  const fs::path out(args.out);
  fs::create_directories(out);
  {
    std::ostringstream csv;
    csv.precision(10);
    csv << "frame,ok,translation_mm,rotation_deg,dx_m,dy_m,dz_m\n";
    for (const auto& e : ev.poses.per_frame) {
      csv << e.frame << ',' << (e.status == "ok" ? 1 : 0) << ',' << e.translation_mm << ','
          << e.rotation_deg << ',' << e.translation_error_m.x() << ',' << e.translation_error_m.y()
          << ',' << e.translation_error_m.z() << '\n';
    }
    writeFileAtomically((out / "pose_errors.csv").string(), csv.str());
    std::ostringstream pts;
    pts.precision(10);
    pts << "frame,name,error_mm,nees\n";
    for (const auto& e : ev.points.per_point) {
      pts << e.frame << ',' << e.name << ',' << e.error_mm << ',' << e.nees << '\n';
    }
    writeFileAtomically((out / "point_errors.csv").string(), pts.str());
  }
  writeFileAtomically((out / "report.json").string(), ev.toJson(args.dataset, args.estimates));
  std::cout << ev.report();
  const std::vector<std::string> plots = args.no_plots ? std::vector<std::string>{} : plot(ev, out);
  std::cout << "report: " << (out / "report.json").string();
  for (const auto& p : plots) std::cout << ", " << p;
  std::cout << "\n";
  return 0;
}

}  // namespace

void addEvalCommand(CLI::App& app, CommandSet& commands) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand(
      "eval", "Accuracy of a run's estimates against a dataset's ground truth (JSON + plots)");
  eval->add_option("DIR", a->dataset, "Dataset folder (with ground truth)")->required();
  eval->add_option("--estimates", a->estimates,
                   "Run folder (linework replay --out, or DIR/estimates of a recording)")
      ->required();
  eval->add_option("--out", a->out, "Report folder to write")->required();
  eval->add_option("--object", a->object, "Evaluated object (default: run.yaml's)");
  eval->add_option("--camera", a->camera,
                   "Ground-truth name of the left camera (default: run.yaml's)");
  eval->add_flag("--no-plots", a->no_plots, "Only report.json and the CSVs");
  commands.add(eval, [a] { return runEval(*a); });
}

}  // namespace linework::apps
