// `linework tune-vf`: MoveVF over a grid of gains in the InsertBolt scenario, the main job's
// wiring (system/scenario.hpp), and a recommendation.
//
//   linework tune-vf [--sheet TaskOrder_InsertBolt.txt] [--robot R] [--scene S]
//                    [--perturbation SPEC.yaml] --gains GRID [--trials N] [--seed S] --out DIR
//                    [--tolerance PX] [--filter S] [--timeout S] [--no-plots]
//
// GRID (whitespace is not allowed):
//   constant:<from>..<to>:<count>      count gains evenly from..to (count >= 1; 1: from)
//   constant:<v1>,<v2>,...             the listed gains
//   adaptive:l0=<R>,linf=<R>,slope=<R> vpAdaptiveGain(lambda_0, lambda_inf, lambda_slope_0),
//                                      each <R> a number or <from>..<to>:<count>; the grid
//                                      is every combination with linf < l0 (1/s, 1/s, 1/s
//                                      per unit of normalised image error)
//
// Each gain runs the same N trials (seeds S .. S+N-1, so the perturbations, the noise and
// the start are the same for every gain): the eight agents on the simulation (runTask) run
// the sheet's lines up to its first MoveVF, that MoveVF with the gain (and --tolerance,
// --filter, --timeout when given; else the sheet's), so Find, MoveP, the camera rate and the
// noise are the main job's (`linework run` of the same sheet, seed and perturbation gives
// the same MoveVF). Reported per gain, from each run's report: convergence rate (MoveVF
// aligned), iterations and time to converge (robot time; mean over the converged trials),
// overshoot (how far the true tip went past its goal along the initial error direction, %
// of the initial error: the truth observer's true_overshoot_pct; mean and max), final
// image error in px (total and controllable) and the true final error in mm from the hole
// axis and deg from its direction (mean, max), and the success rate: aligned with the true
// tip within 1.0 mm of the hole axis and 0.5 deg of its direction (what MoveFC takes in
// without a search: the 18 mm bore's clearance around the M16 bolt is 1 mm). Set-up
// failures (Find, MoveP) are counted and named. Recommended: the highest success rate, then
// the highest convergence rate, then the shortest mean time to converge; the line says so.
//
// Files in DIR: summary.json, summary.csv, curves.dat (t, error_px of every trial, one
// block per gain and trial), error_vs_time.png (error against time for each gain, every
// trial), summary.png (time to converge and final error per gain), the gnuplot scripts
// that drew them (gnuplot runs as a subprocess; --no-plots skips it), and runs/ (each
// trial's sheet and run folder: report.json, movevf.dat).
// Exit status: 0 done, 1 nothing converged, 2 bad input.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <tuple>

#include <linework/models/number_text.hpp>
#include <linework/servo/move_vf.hpp>
#include <linework/sim_system/sim_hardware.hpp>
#include <linework/system/run.hpp>
#include <linework/system/scenario.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"

namespace linework::apps {

namespace {

struct TuneVfArgs {
  std::string sheet, robot_file, scene_file, spec_file, gains, out_dir;
  int trials = 5;
  long long seed = 1;
  /// NaN: the sheet's.
  double tolerance_px = NAN, filter_s = NAN, timeout_s = NAN;
  bool no_plots = false;
};

/// Success: aligned and truly within these of the hole axis (file comment).
constexpr double kSuccessAxisMm = 1.0, kSuccessAngleDeg = 0.5;

std::string gridHelp() {
  return "expected 'constant:<from>..<to>:<count>', 'constant:<v1>,<v2>,...' or "
         "'adaptive:l0=<R>,linf=<R>,slope=<R>' (<R>: a number or <from>..<to>:<count>)";
}

double parseNumber(const std::string& text, const std::string& where) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v))
    throw std::invalid_argument(where + ": '" + text + "' is not a number");
  return v;
}

/// "<v>" or "<from>..<to>:<count>".
std::vector<double> parseRange(const std::string& text, const std::string& where) {
  const size_t dots = text.find("..");
  if (dots == std::string::npos) return {parseNumber(text, where)};
  const size_t colon = text.find(':', dots);
  if (colon == std::string::npos)
    throw std::invalid_argument(where + ": the range '" + text + "' has no ':<count>'");
  const double a = parseNumber(text.substr(0, dots), where);
  const double b = parseNumber(text.substr(dots + 2, colon - dots - 2), where);
  const double n = parseNumber(text.substr(colon + 1), where);
  if (n < 1 || n != std::floor(n) || n > 1000)
    throw std::invalid_argument(where + ": the count of '" + text +
                                "' must be an integer in 1..1000");
  std::vector<double> v;
  for (int i = 0; i < int(n); ++i) v.push_back(n == 1 ? a : a + (b - a) * i / (n - 1));
  return v;
}

std::vector<servo::VfGain> parseGrid(const std::string& text) {
  const std::string where = "--gains '" + text + "'";
  const size_t colon = text.find(':');
  if (colon == std::string::npos) throw std::invalid_argument(where + ": " + gridHelp());
  const std::string law = text.substr(0, colon), rest = text.substr(colon + 1);
  std::vector<servo::VfGain> out;
  const auto positive = [&](double v, const std::string& name) {
    if (!(v > 0))
      throw std::invalid_argument(where + ": " + name + " must be > 0, got " + std::to_string(v));
  };
  if (law == "constant") {
    std::vector<double> values;
    if (rest.find("..") != std::string::npos) {
      values = parseRange(rest, where);
    } else {
      std::stringstream ss(rest);
      std::string item;
      while (std::getline(ss, item, ',')) values.push_back(parseNumber(item, where));
      if (values.empty()) throw std::invalid_argument(where + ": " + gridHelp());
    }
    for (double v : values) {
      positive(v, "a constant gain");
      out.push_back({servo::GainLaw::kConstant, v, 0.0, 0.0});
    }
    return out;
  }
  if (law != "adaptive")
    throw std::invalid_argument(where + ": unknown gain law '" + law + "'; " + gridHelp());
  std::map<std::string, std::vector<double>> keys;
  std::stringstream ss(rest);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const size_t eq = item.find('=');
    const std::string key = eq == std::string::npos ? item : item.substr(0, eq);
    if (eq == std::string::npos || (key != "l0" && key != "linf" && key != "slope"))
      throw std::invalid_argument(where + ": '" + item + "' is not l0=, linf= or slope=; " +
                                  gridHelp());
    if (keys.count(key)) throw std::invalid_argument(where + ": " + key + " is given twice");
    keys[key] = parseRange(item.substr(eq + 1), where);
  }
  for (const char* k : {"l0", "linf", "slope"})
    if (!keys.count(k))
      throw std::invalid_argument(where + ": adaptive needs l0, linf and slope (" + k +
                                  " is missing)");
  for (double l0 : keys["l0"])
    for (double li : keys["linf"])
      for (double sl : keys["slope"]) {
        positive(l0, "l0");
        positive(li, "linf");
        positive(sl, "slope");
        if (li < l0) out.push_back({servo::GainLaw::kAdaptive, l0, li, sl});
      }
  if (out.empty())
    throw std::invalid_argument(where + ": no combination has linf < l0 (vpAdaptiveGain needs it)");
  return out;
}

std::string gainLabel(const servo::VfGain& g) {
  char b[96];
  if (g.law == servo::GainLaw::kConstant)
    std::snprintf(b, sizeof b, "constant %.3g", g.lambda_0);
  else
    std::snprintf(b, sizeof b, "adaptive l0=%.3g linf=%.3g slope=%.3g", g.lambda_0, g.lambda_inf,
                  g.lambda_slope_0);
  return b;
}

struct GainResult {
  servo::VfGain gain;
  int trials = 0, converged = 0, success = 0, setup_failed = 0;
  double iterations = 0, time_s = 0, overshoot_mean = 0, overshoot_max = 0;
  double final_px = 0, final_ctrl_px = 0, final_mm_mean = 0, final_mm_max = 0, final_deg_mean = 0,
         final_deg_max = 0;
  std::vector<std::vector<std::pair<double, double>>> curves;
  double rate() const { return trials ? double(converged) / trials : 0.0; }
  double successRate() const { return trials ? double(success) / trials : 0.0; }
};

void writeFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

/// The MoveVF fields tune-vf sets in the sheet, in the sheet's units (tasks/COMMANDS.md).
std::vector<std::pair<std::string, std::string>> moveVFFields(const servo::VfGain& g,
                                                              const TuneVfArgs& a) {
  std::vector<std::pair<std::string, std::string>> f = {
      {"gain", g.law == servo::GainLaw::kConstant ? "Constant" : "Adaptive"},
      {"lambda_0", models::exactText(g.lambda_0)},
      {"lambda_inf", models::exactText(g.lambda_inf)},
      {"lambda_slope_0", models::exactText(g.lambda_slope_0)}};
  if (std::isfinite(a.tolerance_px)) f.emplace_back("tolerance", models::exactText(a.tolerance_px));
  if (std::isfinite(a.filter_s)) f.emplace_back("filter", models::exactText(a.filter_s * 1e3));
  if (std::isfinite(a.timeout_s))
    f.emplace_back("timeout", models::exactText(std::round(a.timeout_s * 1e3)));
  return f;
}

std::vector<std::pair<double, double>> readCurve(const std::filesystem::path& dat) {
  std::vector<std::pair<double, double>> curve;
  std::ifstream in(dat);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t = 0, e = 0;
    if (s >> t >> e) curve.emplace_back(t, e);
  }
  return curve;
}

/// One trial of one gain: the scenario run, its MoveVF folded into `r`.
void runTrial(const TuneVfArgs& a, const std::string& sheet, std::uint64_t seed,
              const std::filesystem::path& dir, GainResult& r) {
  system::RunOptions o;
  o.sheet = sheet;
  o.config.robot_file = a.robot_file;
  o.config.scene_file = a.scene_file;
  o.config.perturbation_file = a.spec_file == "none" ? std::string() : a.spec_file;
  o.config.seed = seed;
  o.config.out_dir = dir.string();
  o.config.pictures = false;
  o.hardware = sim_system::simHardwareFactory();
  const system::RunOutcome out = system::runTask(o);
  const tasks::TaskReport& report = out.trials.front().report;
  ++r.trials;
  const tasks::CommandRecord* vf = system::findRecord(report, "MoveVF");
  if (!vf || (vf->status != tasks::CommandStatus::Succeeded &&
              vf->status != tasks::CommandStatus::Failed)) {
    ++r.setup_failed;
    std::printf("  seed %llu: set-up failed: %s\n", static_cast<unsigned long long>(seed),
                report.message.c_str());
    return;
  }
  const auto num = [&](const char* key) { return system::resultNumber(*vf, key); };
  r.curves.push_back(readCurve(dir / "movevf.dat"));
  const double mm = num("true_axis_distance_mm"), deg = num("true_axis_angle_deg");
  const bool aligned = vf->status == tasks::CommandStatus::Succeeded;
  if (aligned) {
    ++r.converged;
    r.iterations += num("iterations");
    r.time_s += num("t_end_s") - num("t_start_s");
  }
  if (aligned && mm < kSuccessAxisMm && deg < kSuccessAngleDeg) ++r.success;
  r.overshoot_mean += num("true_overshoot_pct");
  r.overshoot_max = std::max(r.overshoot_max, num("true_overshoot_pct"));
  r.final_px += num("final_error_px");
  r.final_ctrl_px += num("final_controllable_error_px");
  r.final_mm_mean += mm;
  r.final_mm_max = std::max(r.final_mm_max, mm);
  r.final_deg_mean += deg;
  r.final_deg_max = std::max(r.final_deg_max, deg);
}

void average(GainResult& r) {
  const int ran = r.trials - r.setup_failed;
  if (r.converged) {
    r.iterations /= r.converged;
    r.time_s /= r.converged;
  }
  if (ran) {
    for (double* v :
         {&r.overshoot_mean, &r.final_px, &r.final_ctrl_px, &r.final_mm_mean, &r.final_deg_mean})
      *v /= ran;
  }
}

int runTuneVf(const TuneVfArgs& a) {
  if (a.trials <= 0)
    throw std::invalid_argument("--trials must be >= 1, got " + std::to_string(a.trials));
  if (a.seed < 0) throw std::invalid_argument("--seed must be >= 0, got " + std::to_string(a.seed));
  const std::vector<servo::VfGain> gains = parseGrid(a.gains);
  if (!(std::isnan(a.filter_s) || (std::isfinite(a.filter_s) && a.filter_s >= 0)))
    throw std::invalid_argument("--filter must be finite and >= 0, got " +
                                std::to_string(a.filter_s));
  if (!(std::isnan(a.tolerance_px) || a.tolerance_px > 0))
    throw std::invalid_argument("--tolerance must be > 0, got " + std::to_string(a.tolerance_px));
  if (!(std::isnan(a.timeout_s) || a.timeout_s > 0))
    throw std::invalid_argument("--timeout must be > 0, got " + std::to_string(a.timeout_s));
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  if (ec || !fs::is_directory(a.out_dir))
    throw std::invalid_argument("--out: cannot create the folder '" + a.out_dir + "'");
  const tasks::CommandRegistry registry = tasks::CommandRegistry::withBuiltins();
  // The sheets first, so that a bad sheet or value is refused before anything runs.
  std::vector<fs::path> sheets;
  for (std::size_t k = 0; k < gains.size(); ++k) {
    const fs::path dir = fs::path(a.out_dir) / "runs" / ("gain_" + std::to_string(k));
    fs::create_directories(dir);
    sheets.push_back(dir / "TaskOrder_TuneVF.txt");
    writeFile(sheets.back(),
              system::sheetUpTo(a.sheet, "MoveVF", moveVFFields(gains[k], a), registry));
    system::SystemConfig c;
    c.robot_file = a.robot_file;
    c.scene_file = a.scene_file;
    const tasks::CommandTable table = system::checkSheet(c, sheets.back().string());
    if (!table.ok()) throw std::invalid_argument(table.diagnosticsText());
  }
  std::printf(
      "tune-vf: %zu gains x %d trials (seeds %lld..%lld), %s up to its MoveVF, "
      "perturbation %s\n",
      gains.size(), a.trials, a.seed, a.seed + a.trials - 1, a.sheet.c_str(), a.spec_file.c_str());
  std::vector<GainResult> results;
  for (std::size_t k = 0; k < gains.size(); ++k) {
    GainResult r;
    r.gain = gains[k];
    for (int i = 0; i < a.trials; ++i)
      runTrial(a, sheets[k].string(), std::uint64_t(a.seed + i),
               sheets[k].parent_path() / ("seed_" + std::to_string(a.seed + i)), r);
    average(r);
    std::printf(
        "  %-40s converged %3.0f%%  %5.1f it  %5.2f s  overshoot %5.1f%%  "
        "final %.3f px  %.3f mm (max %.3f)  %.3f deg  success %3.0f%%\n",
        gainLabel(r.gain).c_str(), 100 * r.rate(), r.iterations, r.time_s, r.overshoot_mean,
        r.final_px, r.final_mm_mean, r.final_mm_max, r.final_deg_mean, 100 * r.successRate());
    std::fflush(stdout);
    results.push_back(std::move(r));
  }
  // Recommendation.
  int best = -1;
  for (int i = 0; i < int(results.size()); ++i) {
    const GainResult& r = results[i];
    if (!r.converged) continue;
    if (best < 0) {
      best = i;
      continue;
    }
    const GainResult& b = results[best];
    const auto key = [](const GainResult& x) {
      return std::make_tuple(-x.successRate(), -x.rate(), x.time_s);
    };
    if (key(r) < key(b)) best = i;
  }

  const fs::path out(a.out_dir);
  std::ostringstream csv, json, dat;
  csv << "gain,law,lambda_0,lambda_inf,lambda_slope_0,trials,convergence_rate,iterations,"
         "time_to_converge_s,overshoot_mean_pct,overshoot_max_pct,final_error_px,"
         "final_controllable_error_px,final_error_mm_mean,final_error_mm_max,"
         "final_angle_deg_mean,final_angle_deg_max,success_rate\n";
  json << "{\n  \"perturbation\": \"" << a.spec_file << "\",\n  \"seed\": " << a.seed
       << ",\n  \"trials\": " << a.trials << ",\n  \"sheet\": \"" << a.sheet
       << "\",\n  \"success\": \"aligned, and the true tip within 1.0 mm of the hole axis "
       << "and 0.5 deg of its direction\",\n  \"gains\": [\n";
  for (size_t i = 0; i < results.size(); ++i) {
    const GainResult& r = results[i];
    const servo::VfGain& g = r.gain;
    const char* law = g.law == servo::GainLaw::kConstant ? "constant" : "adaptive";
    char line[512];
    std::snprintf(
        line, sizeof line,
        "%zu,%s,%.6g,%.6g,%.6g,%d,%.4f,%.2f,%.4f,%.3f,%.3f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.4f\n", i,
        law, g.lambda_0, g.lambda_inf, g.lambda_slope_0, r.trials, r.rate(), r.iterations, r.time_s,
        r.overshoot_mean, r.overshoot_max, r.final_px, r.final_ctrl_px, r.final_mm_mean,
        r.final_mm_max, r.final_deg_mean, r.final_deg_max, r.successRate());
    csv << line;
    std::snprintf(
        line, sizeof line,
        "    {\"label\": \"%s\", \"law\": \"%s\", \"lambda_0\": %.6g, \"lambda_inf\": %.6g, "
        "\"lambda_slope_0\": %.6g, \"convergence_rate\": %.4f, \"iterations\": %.2f, "
        "\"time_to_converge_s\": %.4f, \"overshoot_mean_pct\": %.3f, "
        "\"overshoot_max_pct\": %.3f, \"final_error_px\": %.5f, "
        "\"final_controllable_error_px\": %.5f, \"final_error_mm_mean\": %.5f, "
        "\"final_error_mm_max\": %.5f, \"final_angle_deg_mean\": %.5f, "
        "\"final_angle_deg_max\": %.5f, \"success_rate\": %.4f}%s\n",
        gainLabel(g).c_str(), law, g.lambda_0, g.lambda_inf, g.lambda_slope_0, r.rate(),
        r.iterations, r.time_s, r.overshoot_mean, r.overshoot_max, r.final_px, r.final_ctrl_px,
        r.final_mm_mean, r.final_mm_max, r.final_deg_mean, r.final_deg_max, r.successRate(),
        i + 1 < results.size() ? "," : "");
    json << line;
    for (const auto& c : r.curves) {
      for (const auto& [t, e] : c) dat << t << " " << std::max(e, 1e-4) << "\n";
      dat << "\n";
    }
    dat << "\n";  // two blank lines: a gnuplot index per gain
  }
  json << "  ],\n  \"recommended\": "
       << (best >= 0 ? "\"" + gainLabel(results[best].gain) + "\"" : std::string("null"))
       << "\n}\n";
  writeFile(out / "summary.csv", csv.str());
  writeFile(out / "summary.json", json.str());
  writeFile(out / "curves.dat", dat.str());

  if (!a.no_plots) {
    std::ostringstream gp1, gp2;
    gp1 << "set terminal pngcairo size 1000,600 noenhanced\nset output 'error_vs_time.png'\n"
        << "set title 'MoveVF image error against time (" << a.trials << " trials per gain)'\n"
        << "set xlabel 'time [s]'\nset ylabel 'RMS image error [px]'\nset logscale y\n"
        << "set grid\nset key outside right\nplot ";
    for (size_t i = 0; i < results.size(); ++i)
      gp1 << (i ? ", " : "") << "'curves.dat' index " << i << " with lines lc " << i % 8 + 1
          << " dt " << i / 8 + 1 << " lw " << (i / 8 ? 2 : 1) << " title '"
          << gainLabel(results[i].gain) << "'";
    gp1 << "\n";
    gp2 << "reset\nset terminal pngcairo size 1000,600 noenhanced\nset output 'summary.png'\n"
        << "set datafile separator ','\nset title 'MoveVF per gain: time to converge and final "
           "error (ground truth)'\n"
        << "set xlabel 'gain (index, see summary.csv)'\nset ylabel 'time to converge [s]'\n"
        << "set y2label 'final error from the hole axis [mm]'\nset ytics nomirror\nset y2tics\n"
        << "set grid\nset style fill solid 0.5\nset boxwidth 0.4\nset xtics (";
    for (size_t i = 0; i < results.size(); ++i) {
      const servo::VfGain& g = results[i].gain;
      char lab[64];
      if (g.law == servo::GainLaw::kConstant)
        std::snprintf(lab, sizeof lab, "%.2g", g.lambda_0);
      else
        std::snprintf(lab, sizeof lab, "%.2g/%.2g/%.2g", g.lambda_0, g.lambda_inf,
                      g.lambda_slope_0);
      gp2 << (i ? ", " : "") << "'" << lab << "' " << i;
    }
    gp2 << ")\nplot 'summary.csv' every ::1 using 1:9 with boxes title 'time to converge [s]', "
        << "'' every ::1 using 1:14 axes x1y2 with linespoints lw 2 pt 7 title 'final error mean "
           "[mm]', "
        << "'' every ::1 using 1:15 axes x1y2 with linespoints lw 1 pt 6 title 'final error max "
           "[mm]'\n";
    writeFile(out / "error_vs_time.gp", gp1.str());
    writeFile(out / "summary.gp", gp2.str());
    const std::string cmd =
        "cd '" + fs::absolute(out).string() + "' && gnuplot error_vs_time.gp summary.gp 2>&1";
    if (std::system(cmd.c_str()) != 0)
      std::printf("tune-vf: gnuplot failed or is not installed: no plots (the data is in %s)\n",
                  a.out_dir.c_str());
  }
  if (best < 0) {
    std::printf("tune-vf: no gain converged; wrote %s\n", a.out_dir.c_str());
    return 1;
  }
  const GainResult& b = results[best];
  std::printf(
      "recommended: %s (success %.0f%%, converged %.0f%%, %.2f s, final %.3f mm): the highest "
      "success rate, then convergence rate, then the shortest mean time to converge\n",
      gainLabel(b.gain).c_str(), 100 * b.successRate(), 100 * b.rate(), b.time_s, b.final_mm_mean);
  std::printf("wrote %s/summary.json, summary.csv, curves.dat%s\n", a.out_dir.c_str(),
              a.no_plots ? "" : ", error_vs_time.png, summary.png");
  return 0;
}

}  // namespace

void addTuneVfCommand(CLI::App& app, CommandSet& commands) {
  auto args = std::make_shared<TuneVfArgs>();
  args->robot_file = dataFile("models/robots/lw6_boom/robot.yaml");
  args->scene_file = dataFile("models/scenes/pole_crossarm/environment.yaml");
  args->spec_file = dataFile("sim/perturbations/default.yaml");
  args->sheet = dataFile("tasks/sheets/TaskOrder_InsertBolt.txt");
  CLI::App* cmd = app.add_subcommand(
      "tune-vf", "Run MoveVF in the InsertBolt scenario for a grid of gains and recommend one");
  cmd->add_option("--sheet", args->sheet, "Task sheet whose lines up to its first MoveVF run")
      ->capture_default_str();
  cmd->add_option("--robot", args->robot_file, "Robot DB")->capture_default_str();
  cmd->add_option("--scene", args->scene_file, "Environment DB")->capture_default_str();
  cmd->add_option("--perturbation", args->spec_file,
                  "Perturbation spec ('none': the nominal truth)")
      ->capture_default_str();
  cmd->add_option("--gains", args->gains,
                  "Gain grid: constant:<from>..<to>:<count> | constant:<v>,<v>,... | "
                  "adaptive:l0=<R>,linf=<R>,slope=<R>")
      ->required();
  cmd->add_option("--trials", args->trials, "Trials per gain")->capture_default_str();
  cmd->add_option("--seed", args->seed, "First seed")->capture_default_str();
  cmd->add_option("--out", args->out_dir, "Output folder")->required();
  cmd->add_option("--tolerance", args->tolerance_px, "Stop tolerance, px (default: the sheet's)");
  cmd->add_option("--filter", args->filter_s,
                  "Feature low-pass time constant, s (default: the sheet's)");
  cmd->add_option("--timeout", args->timeout_s, "MoveVF timeout, s (default: the sheet's)");
  cmd->add_flag("--no-plots", args->no_plots, "Do not run gnuplot");
  commands.add(cmd, [args]() { return runTuneVf(*args); });
}

}  // namespace linework::apps
