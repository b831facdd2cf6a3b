// `linework eval`: estimates of run folders against a dataset's ground truth
// (datasets/evaluation.hpp).
//
//   linework eval DIR --estimates RUN_DIR [RUN_DIR ...] --out REPORT_DIR [--object NAME]
//                 [--camera NAME] [--align none|se3|sim3] [--delta N | --delta-m D]
//                 [--all-pairs] [--no-plots] [--overwrite]
//
// A report already in REPORT_DIR (report.json or report.html) is kept: exit 2 "REPORT_DIR:
// already holds an evaluation report (give --overwrite)".
//
// --align: Umeyama alignment of the estimate to the truth before the absolute errors
// (trajectory_alignment.hpp). --delta / --delta-m / --all-pairs: the pairs of the relative
// pose error (relative_pose_error.hpp, evo_rpe's). Bad values exit 2 with the texts of
// those headers; --delta with --delta-m: "give --delta or --delta-m, not both".
//
// One run: REPORT_DIR gets report.json (keys in datasets/FORMAT.md, "Evaluation report"),
// pose_errors.csv / point_errors.csv (per frame), and, drawn by gnuplot (run as a
// subprocess; skipped with a warning when it is not installed), pose_errors.png (error
// over frames), pose_histogram.png (histograms) and point_errors.png (when the run has
// points), and report.html, the figures and those plots on one self-contained page
// (eval_report_page.hpp; without images with --no-plots). Several runs (--estimates
// repeated or given several folders): each run's files in REPORT_DIR/run_1, run_2, ...
// (in the order given), REPORT_DIR/report.json with all of them
// (datasets::comparisonJson), a table side by side on stdout and
// REPORT_DIR/translation_errors.png, every run's translation error over the frames, and
// REPORT_DIR/report.html with the table, that plot and every run's figures; an error of
// one run names its folder ("RUN: frame 4: ..."). MoveVF/MoveFC results are not
// evaluated yet (report.json: motion_commands null). Exit 0 on success, 2 for bad input.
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
#include "eval_report_page.hpp"
#include "output_folders.hpp"

namespace linework::apps {

namespace {

namespace fs = std::filesystem;

struct EvalArgs {
  std::string dataset;
  std::vector<std::string> estimates;
  std::string out;
  std::string object;
  std::string camera;
  std::string align = "none";
  std::int64_t delta_frames = 1;
  double delta_m = 0;
  bool delta_given = false, delta_m_given = false;
  bool all_pairs = false;
  bool no_plots = false;
  bool overwrite = false;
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

// Writes `script` and runs gnuplot on it: `written` when it drew them, else nothing (a
// warning on stderr).
std::vector<std::string> render(const fs::path& script, const std::string& text,
                                const std::vector<std::string>& written) {
  if (written.empty()) return written;
  writeFileAtomically(script.string(), text);
  if (!haveGnuplot()) {
    std::cerr << "warning: gnuplot is not installed: no plots (the script is " << script << ")\n";
    return {};
  }
  if (!runGnuplot(script)) return {};
  return written;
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
  return render(script, gp.str(), written);
}

// Each run's translation error over the frames, one line per run (several runs).
std::vector<std::string> plotComparison(const std::vector<datasets::EvaluatedRun>& runs,
                                        const std::vector<fs::path>& run_dirs,
                                        const fs::path& out) {
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                   "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  const datasets::AlignmentMethod align = runs.front().evaluation.poses.alignment.method;
  std::ostringstream gp;
  gp << "set terminal pngcairo size 900,500 font 'sans,11'\nset datafile separator ','\n"
     << "set grid\nset key top left\nset output "
     << quotedForGnuplot(out / "translation_errors.png") << "\n"
     << "set title 'Translation error against ground truth, " << runs.size() << " runs"
     << (align == datasets::AlignmentMethod::kNone
             ? std::string()
             : " (after " + datasets::toString(align) + " alignment)")
     << "'\n"
     << "set xlabel 'frame'\nset ylabel 'translation error [mm]'\nplot ";
  int lines = 0;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto& p = runs[k].evaluation.poses;
    if (p.ok == 0) continue;
    std::string title = runs[k].label;
    for (char& c : title) {
      if (c == '\'') c = ' ';  // no quote in the gnuplot string
    }
    char rmse[32];
    std::snprintf(rmse, sizeof rmse, "%.4g", p.translation_mm.rmse);
    gp << (lines++ ? ", \\\n  " : "") << quotedForGnuplot(run_dirs[k] / "pose_errors.csv")
       << " using 1:($2 == 1 ? $3 : NaN) skip 1 with linespoints pt 7 ps 0.5 lc rgb '"
       << kColours[k % (sizeof kColours / sizeof *kColours)] << "' title '" << k + 1 << ": "
       << title << " (RMSE " << rmse << " mm)' noenhanced";
  }
  gp << "\n";
  if (lines == 0) return {};
  return render(out / "plots.gp", gp.str(), {"translation_errors.png"});
}

void writeCsvs(const datasets::Evaluation& ev, const fs::path& out) {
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

// The options, checked before any run is read.
datasets::EvaluationOptions evaluationOptions(const EvalArgs& args) {
  if (args.delta_given && args.delta_m_given) {
    throw std::invalid_argument("give --delta or --delta-m, not both");
  }
  datasets::EvaluationOptions o;
  o.object = args.object;
  o.camera = args.camera;
  o.align = datasets::parseAlignmentMethod(args.align);
  o.rpe.delta_frames = args.delta_frames;
  if (args.delta_m_given) o.rpe.delta_m = args.delta_m;
  o.rpe.all_pairs = args.all_pairs;
  o.rpe.validate();
  return o;
}

void printReportLine(const fs::path& out, const std::vector<std::string>& plots) {
  std::cout << "report: " << (out / "report.json").string() << ", report.html";
  for (const auto& p : plots) std::cout << ", " << p;
  std::cout << "\n";
}

int runEval(const EvalArgs& args) {
  const datasets::EvaluationOptions options = evaluationOptions(args);
  refuseToOverwrite(args.out, {"report.json", "report.html"}, "an evaluation report",
                    args.overwrite);
  const datasets::Dataset ds = datasets::Dataset::open(args.dataset);
  const fs::path out(args.out);
  if (args.estimates.size() == 1) {
    const datasets::Estimates est = datasets::readEstimates(args.estimates.front());
    const datasets::Evaluation ev = datasets::evaluate(ds, est, options);
    fs::create_directories(out);
    writeCsvs(ev, out);
    writeFileAtomically((out / "report.json").string(),
                        ev.toJson(args.dataset, args.estimates.front()));
    std::cout << ev.report();
    const std::vector<std::string> plots =
        args.no_plots ? std::vector<std::string>{} : plot(ev, out);
    writeEvalPage(out, args.dataset, {args.estimates.front(), ev}, plots);
    printReportLine(out, plots);
    return 0;
  }
  // Several runs: all evaluated before anything is written, an error names its run.
  std::vector<datasets::EvaluatedRun> runs;
  for (const std::string& dir : args.estimates) {
    try {
      runs.push_back({dir, datasets::evaluate(ds, datasets::readEstimates(dir), options)});
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(dir + ": " + e.what());
    }
  }
  fs::create_directories(out);
  std::vector<fs::path> run_dirs;
  std::vector<std::vector<std::string>> run_plots;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const fs::path dir = out / ("run_" + std::to_string(k + 1));
    fs::create_directories(dir);
    writeCsvs(runs[k].evaluation, dir);
    writeFileAtomically((dir / "report.json").string(),
                        runs[k].evaluation.toJson(args.dataset, runs[k].label));
    std::cout << "run " << k + 1 << ": " << runs[k].label << "\n" << runs[k].evaluation.report();
    const std::vector<std::string> plots =
        args.no_plots ? std::vector<std::string>{} : plot(runs[k].evaluation, dir);
    writeEvalPage(dir, args.dataset, runs[k], plots);
    printReportLine(dir, plots);
    run_dirs.push_back(dir);
    run_plots.push_back(plots);
  }
  writeFileAtomically((out / "report.json").string(), datasets::comparisonJson(args.dataset, runs));
  std::cout << "\n" << datasets::comparisonTable(runs);
  const std::vector<std::string> plots =
      args.no_plots ? std::vector<std::string>{} : plotComparison(runs, run_dirs, out);
  writeComparisonPage(out, args.dataset, runs, run_dirs, run_plots, plots);
  printReportLine(out, plots);
  return 0;
}

}  // namespace

void addEvalCommand(CLI::App& app, CommandSet& commands) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand(
      "eval", "Accuracy of a run's estimates against a dataset's ground truth (JSON + plots)");
  eval->add_option("DIR", a->dataset, "Dataset folder (with ground truth)")->required();
  eval->add_option("--estimates", a->estimates,
                   "Run folder(s) (linework replay --out, or DIR/estimates of a recording); "
                   "several are compared side by side")
      ->required()
      ->expected(1, -1);
  eval->add_option("--out", a->out, "Report folder to write")->required();
  eval->add_option("--object", a->object, "Evaluated object (default: run.yaml's)");
  eval->add_option("--camera", a->camera,
                   "Ground-truth name of the left camera (default: run.yaml's)");
  eval->add_option("--align", a->align,
                   "Align the estimate to the truth first (Umeyama): none, se3 or sim3 (with "
                   "scale, for mono)")
      ->capture_default_str();
  eval->add_option("--delta", a->delta_frames,
                   "Relative pose error between frames this many apart (default 1)");
  eval->add_option("--delta-m", a->delta_m,
                   "Relative pose error between frames this far apart on the true path (m)");
  eval->add_flag("--all-pairs", a->all_pairs,
                 "Relative pose error over every pair at the delta (evo's --all_pairs)");
  eval->add_flag("--no-plots", a->no_plots,
                 "Only report.json, the CSVs and report.html without images");
  eval->add_flag("--overwrite", a->overwrite, "Replace an earlier report in --out");
  commands.add(eval, [a, eval] {
    a->delta_given = eval->count("--delta") > 0;
    a->delta_m_given = eval->count("--delta-m") > 0;
    return runEval(*a);
  });
}

}  // namespace linework::apps
