// `linework tune-vf`: runs MoveVF in simulation under perturbations for a grid of gains
// and reports, per gain, how it converges (issue 7, item 3).
//
//   linework tune-vf [--robot R] [--scene S] [--perturbation SPEC.yaml]
//                    --gains GRID [--trials N] [--seed S] --out DIR
//                    [--bolt-sigma PX] [--hole-sigma PX] [--tolerance PX] [--filter S]
//                    [--timeout S] [--settle-error PX] [--no-plots]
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
// the start are the same for every gain): the scenario of apps/src/tune_vf_scenario.hpp
// (perturbed robot and mount, calibration errors, one frame of latency, bolt pixel noise,
// Find-like hole). Reported per gain: convergence rate (status aligned), iterations and
// time to converge (mean over the converged trials), overshoot (how far the true tip went
// past its goal along the initial error direction, % of the initial error; mean and max),
// final image error in px (total and controllable) and the true final error in mm from
// the hole axis and deg from its direction (mean, max), and the success rate (within
// 0.3 mm and 0.5 deg). Recommended: the fastest mean convergence among the gains with the
// best success rate (then convergence rate).
//
// Files in DIR: summary.json, summary.csv, curves.dat (t, error_px of every trial, one
// block per gain and trial), error_vs_time.png (error against time for each gain, every
// trial), summary.png (time to converge and final error per gain), and the gnuplot
// scripts that drew them (gnuplot runs as a subprocess; --no-plots skips it).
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

#include "command_set.hpp"
#include "data_paths.hpp"
#include "tune_vf_scenario.hpp"

namespace linework::apps {

namespace {

struct TuneVfArgs {
  std::string robot_file, scene_file, spec_file, gains, out_dir;
  int trials = 5;
  long long seed = 1;
  double bolt_sigma_px = 0.1, hole_sigma_px = 0.01, tolerance_px = 0.02, filter_s = 0.2;
  double timeout_s = 30.0;
  double settle_error_px = servo::MoveVFRequest{}.settle_error_px;  ///< 0: no settle phase.
  bool no_plots = false;
};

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

int runTuneVf(const TuneVfArgs& a) {
  if (a.trials <= 0)
    throw std::invalid_argument("--trials must be >= 1, got " + std::to_string(a.trials));
  if (a.seed < 0) throw std::invalid_argument("--seed must be >= 0, got " + std::to_string(a.seed));
  const std::vector<servo::VfGain> gains = parseGrid(a.gains);
  for (const auto& [v, name] : {std::pair{a.bolt_sigma_px, "--bolt-sigma"},
                                {a.hole_sigma_px, "--hole-sigma"},
                                {a.filter_s, "--filter"},
                                {a.settle_error_px, "--settle-error"}})
    if (!(std::isfinite(v) && v >= 0))
      throw std::invalid_argument(std::string(name) + " must be finite and >= 0, got " +
                                  std::to_string(v));
  if (!(a.tolerance_px > 0))
    throw std::invalid_argument("--tolerance must be > 0, got " + std::to_string(a.tolerance_px));
  if (!(a.timeout_s > 0))
    throw std::invalid_argument("--timeout must be > 0, got " + std::to_string(a.timeout_s));
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  if (ec || !fs::is_directory(a.out_dir))
    throw std::invalid_argument("--out: cannot create the folder '" + a.out_dir + "'");

  vf::Scenario sc = vf::loadScenario(a.robot_file, a.scene_file, a.spec_file);
  sc.bolt_sigma_px = a.bolt_sigma_px;
  sc.hole_sigma_px = a.hole_sigma_px;
  std::printf("tune-vf: %zu gains x %d trials (seeds %lld..%lld), perturbation %s\n", gains.size(),
              a.trials, a.seed, a.seed + a.trials - 1, a.spec_file.c_str());
  std::vector<GainResult> results;
  for (const servo::VfGain& g : gains) {
    GainResult r;
    r.gain = g;
    for (int i = 0; i < a.trials; ++i) {
      servo::MoveVFRequest req;
      req.gain = g;
      req.filter_time_constant_s = a.filter_s;
      req.tolerance_px = a.tolerance_px;
      req.timeout_s = a.timeout_s;
      req.settle_error_px = a.settle_error_px;
      const vf::Trial t = vf::runTrial(sc, std::uint64_t(a.seed + i), req);
      ++r.trials;
      if (!t.setup_ok) {
        ++r.setup_failed;
        std::printf("  seed %lld: set-up failed: %s\n", a.seed + i, t.message.c_str());
        continue;
      }
      std::vector<std::pair<double, double>> curve;
      for (const auto& h : t.vf.history) curve.emplace_back(h.t_s, h.error_px);
      r.curves.push_back(std::move(curve));
      const double mm = t.axis_error_m * 1e3, deg = t.angle_rad * 180 / M_PI;
      if (t.vf.ok()) {
        ++r.converged;
        r.iterations += t.vf.iterations;
        r.time_s += t.vf.duration_s;
      }
      if (t.vf.ok() && mm < 0.3 && deg < 0.5) ++r.success;
      r.overshoot_mean += 100 * t.overshoot;
      r.overshoot_max = std::max(r.overshoot_max, 100 * t.overshoot);
      r.final_px += t.vf.final_error_px;
      r.final_ctrl_px += t.vf.final_controllable_error_px;
      r.final_mm_mean += mm;
      r.final_mm_max = std::max(r.final_mm_max, mm);
      r.final_deg_mean += deg;
      r.final_deg_max = std::max(r.final_deg_max, deg);
    }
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
    std::printf(
        "  %-40s converged %3.0f%%  %5.1f it  %5.2f s  overshoot %5.1f%%  "
        "final %.3f px  %.3f mm (max %.3f)  %.3f deg  success %3.0f%%\n",
        gainLabel(g).c_str(), 100 * r.rate(), r.iterations, r.time_s, r.overshoot_mean, r.final_px,
        r.final_mm_mean, r.final_mm_max, r.final_deg_mean, 100 * r.successRate());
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
       << ",\n  \"trials\": " << a.trials << ",\n  \"success\": \"within 0.3 mm of the hole axis "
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
  std::printf("recommended: %s (success %.0f%%, converged %.0f%%, %.2f s, final %.3f mm)\n",
              gainLabel(b.gain).c_str(), 100 * b.successRate(), 100 * b.rate(), b.time_s,
              b.final_mm_mean);
  std::printf("wrote %s/summary.json, summary.csv, curves.dat%s\n", a.out_dir.c_str(),
              a.no_plots ? "" : ", error_vs_time.png, summary.png");
  return 0;
}

}  // namespace

void addTuneVfCommand(CLI::App& app, CommandSet& commands) {
  auto args = std::make_shared<TuneVfArgs>();
  args->robot_file = dataFile("models/robots/lw6_boom/robot.yaml");
  args->scene_file = dataFile("models/scenes/pole_crossarm/environment.yaml");
  args->spec_file = dataFile("sim/perturbations/movevf.yaml");
  CLI::App* cmd = app.add_subcommand(
      "tune-vf", "Run MoveVF in simulation for a grid of gains and recommend one");
  cmd->add_option("--robot", args->robot_file, "Robot DB")->capture_default_str();
  cmd->add_option("--scene", args->scene_file, "Environment DB")->capture_default_str();
  cmd->add_option("--perturbation", args->spec_file, "Perturbation spec")->capture_default_str();
  cmd->add_option("--gains", args->gains,
                  "Gain grid: constant:<from>..<to>:<count> | constant:<v>,<v>,... | "
                  "adaptive:l0=<R>,linf=<R>,slope=<R>")
      ->required();
  cmd->add_option("--trials", args->trials, "Trials per gain")->capture_default_str();
  cmd->add_option("--seed", args->seed, "First seed")->capture_default_str();
  cmd->add_option("--out", args->out_dir, "Output folder")->required();
  cmd->add_option("--bolt-sigma", args->bolt_sigma_px, "Bolt point pixel noise, px")
      ->capture_default_str();
  cmd->add_option("--hole-sigma", args->hole_sigma_px, "Hole centre pixel noise (Find), px")
      ->capture_default_str();
  cmd->add_option("--tolerance", args->tolerance_px, "Stop tolerance, px")->capture_default_str();
  cmd->add_option("--filter", args->filter_s, "Feature low-pass time constant, s")
      ->capture_default_str();
  cmd->add_option("--timeout", args->timeout_s, "MoveVF timeout, s")->capture_default_str();
  cmd->add_option("--settle-error", args->settle_error_px,
                  "MoveVF settle phase: standard error of the averaged image error to reach, px "
                  "(0: no settle phase)")
      ->capture_default_str();
  cmd->add_flag("--no-plots", args->no_plots, "Do not run gnuplot");
  commands.add(cmd, [args]() { return runTuneVf(*args); });
}

}  // namespace linework::apps
