// `linework tune-vf`: MoveVF over a grid of gains in the InsertBolt scenario, the main job's
// wiring (system/scenario.hpp), and a recommendation.
//
//   linework tune-vf [--sheet TaskOrder_InsertBolt.txt] [--robot R] [--scene S]
//                    [--perturbation SPEC.yaml] --gains GRID [--trials N] [--seed S] --out DIR
//                    [--tolerance PX] [--filter S] [--timeout S] [--no-plots] [--overwrite]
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
// failures (Find, MoveP) are counted and named.
//
// Recommended (apps/src/gain_ranking.hpp has the rule, the intervals and the warnings):
// the highest success rate, then the shortest mean time to converge, then the smallest
// mean final error; printed and written to summary.json with the ranked table and the
// 95 % intervals (Wilson for the rates, mean +- t s / sqrt(n) for times and errors, n/a with
// one trial), and warnings when the recommended gain is at an edge of the grid or within
// noise of the runner-up (with the trial count that would separate them). The time to
// converge is split into MoveVF's approach (servo) and settle phases, the boundary taken
// from each trial's movevf.dat (apps/src/movevf_phases.hpp: the report does not carry it).
//
// Files in DIR: summary.json, summary.csv, curves.dat (t, error_px, phase of every trial,
// one block per trial, an index per gain), error_vs_time.png (error against time for each
// gain, every trial; the recommended gain thick and black, its mean settle phase shaded,
// the settle decisions as points, the tolerance as a red line), summary.png (top: time to
// converge per gain as approach + settle bars from 0 with its interval; bottom: final error
// and success rate with their intervals and the success limit; the recommended gain in
// orange), summary.dat and the gnuplot scripts that drew them (gnuplot runs as a
// subprocess; --no-plots skips it), report.html (the setup, the recommendation, the
// warnings, the rule, the ranked table and the two plots embedded: apps/src/
// tune_vf_report_page.hpp), and runs/ (each trial's sheet and run folder: report.json,
// movevf.dat).
// Exit status: 0 done, 1 nothing converged, 2 bad input.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include <linework/models/number_text.hpp>
#include <linework/servo/move_vf.hpp>
#include <linework/sim_system/sim_hardware.hpp>
#include <linework/system/run.hpp>
#include <linework/system/scenario.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"
#include "gain_ranking.hpp"
#include "movevf_phases.hpp"
#include "output_folders.hpp"
#include "tune_vf_report_page.hpp"

namespace linework::apps {

namespace {

struct TuneVfArgs {
  std::string sheet, robot_file, scene_file, spec_file, gains, out_dir;
  int trials = 5;
  long long seed = 1;
  /// NaN: the sheet's.
  double tolerance_px = NAN, filter_s = NAN, timeout_s = NAN;
  bool no_plots = false;
  bool overwrite = false;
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

/// One trial's movevf.dat and the row where its settle phase began (-1: none seen).
struct TrialCurve {
  std::vector<std::pair<double, double>> rows;  ///< t_s, error_px.
  int settle_row = -1;
};

struct GainResult {
  servo::VfGain gain;
  int trials = 0, converged = 0, success = 0, setup_failed = 0;
  double iterations = 0, overshoot_mean = 0, overshoot_max = 0;
  double final_px = 0, final_ctrl_px = 0, final_mm_max = 0, final_deg_mean = 0, final_deg_max = 0;
  /// Per converged trial: time to converge and its servo (approach) phase, s.
  std::vector<double> times_s, approach_s;
  std::vector<double> final_mm;  ///< Per trial that ran: true distance from the hole axis.
  std::vector<TrialCurve> curves;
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
  TrialCurve curve{readCurve(dir / "movevf.dat"), -1};
  curve.settle_row = settleStartRow(curve.rows);
  const double mm = num("true_axis_distance_mm"), deg = num("true_axis_angle_deg");
  const bool aligned = vf->status == tasks::CommandStatus::Succeeded;
  if (aligned) {
    ++r.converged;
    r.iterations += num("iterations");
    r.times_s.push_back(num("t_end_s") - num("t_start_s"));
    // No settle phase seen: all of it was the servo phase.
    r.approach_s.push_back(curve.settle_row >= 0 ? curve.rows[std::size_t(curve.settle_row)].first
                                                 : r.times_s.back());
  }
  if (aligned && mm < kSuccessAxisMm && deg < kSuccessAngleDeg) ++r.success;
  r.curves.push_back(std::move(curve));
  r.overshoot_mean += num("true_overshoot_pct");
  r.overshoot_max = std::max(r.overshoot_max, num("true_overshoot_pct"));
  r.final_px += num("final_error_px");
  r.final_ctrl_px += num("final_controllable_error_px");
  r.final_mm.push_back(mm);
  r.final_mm_max = std::max(r.final_mm_max, mm);
  r.final_deg_mean += deg;
  r.final_deg_max = std::max(r.final_deg_max, deg);
}

void average(GainResult& r) {
  const int ran = r.trials - r.setup_failed;
  if (r.converged) r.iterations /= r.converged;
  if (ran)
    for (double* v : {&r.overshoot_mean, &r.final_px, &r.final_ctrl_px, &r.final_deg_mean})
      *v /= ran;
}

double meanOf(const std::vector<double>& v) { return meanInterval(v).estimate; }

/// What the ranking needs of a gain (gain_ranking.hpp).
GainFigures figuresOf(const GainResult& r) {
  GainFigures f;
  f.label = gainLabel(r.gain);
  if (r.gain.law == servo::GainLaw::kConstant)
    f.params = {r.gain.lambda_0};
  else
    f.params = {r.gain.lambda_0, r.gain.lambda_inf, r.gain.lambda_slope_0};
  f.trials = r.trials - r.setup_failed;
  f.successes = r.success;
  f.times_s = r.times_s;
  f.final_errors_mm = r.final_mm;
  return f;
}

std::vector<std::string> gridNames(const std::vector<GainResult>& results) {
  if (!results.empty() && results.front().gain.law == servo::GainLaw::kAdaptive)
    return {"l0", "linf", "slope"};
  return {"lambda_0"};
}

/// "0.123" or "n/a" (NaN).
std::string fixedOrNa(double v, int digits) {
  if (std::isnan(v)) return "n/a";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

const char* const kIntervalsText =
    "Wilson (rates), mean +- t s / sqrt(n) (times, errors; n/a with 1 trial)";

const std::vector<std::string>& rankedHeader() {
  static const std::vector<std::string> h = {
      "rank",     "gain",   "success [95 %]",       "time to converge s [95 %]",
      "approach", "settle", "final error mm [95 %]"};
  return h;
}

/// The ranked table's cells, best first (rankedHeader's columns).
std::vector<std::vector<std::string>> rankedRows(const std::vector<GainResult>& results,
                                                 const Ranking& ranking) {
  std::vector<std::vector<std::string>> rows;
  for (std::size_t k = 0; k < ranking.order.size(); ++k) {
    const GainResult& r = results[std::size_t(ranking.order[k])];
    const int ran = r.trials - r.setup_failed;
    const Interval95 s = wilsonInterval(r.success, ran);
    const Interval95 t = meanInterval(r.times_s), e = meanInterval(r.final_mm);
    const double approach = meanOf(r.approach_s);
    rows.push_back(
        {std::to_string(k + 1), gainLabel(r.gain),
         std::to_string(r.success) + "/" + std::to_string(ran) + " " + intervalText(s, 3),
         fixedOrNa(t.estimate, 2) + " " + intervalText(t, 2), fixedOrNa(approach, 2),
         fixedOrNa(t.estimate - approach, 2), fixedOrNa(e.estimate, 3) + " " + intervalText(e, 3)});
  }
  return rows;
}

/// The ranked table with the 95 % intervals, the rule and the warnings.
void printRanking(const std::vector<std::vector<std::string>>& rows, const Ranking& ranking) {
  std::printf("ranking: %s; 95 %% intervals: %s\n", kRankingRule, kIntervalsText);
  const std::vector<std::string>& h = rankedHeader();
  std::printf("  %s  %-34s %-22s %-24s %-9s %-9s %s\n", h[0].c_str(), h[1].c_str(), h[2].c_str(),
              h[3].c_str(), h[4].c_str(), h[5].c_str(), h[6].c_str());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& c = rows[k];
    std::printf("  %c%3s  %-34s %-22s %-24s %-9s %-9s %s\n",
                ranking.order[k] == ranking.recommended ? '*' : ' ', c[0].c_str(), c[1].c_str(),
                c[2].c_str(), c[3].c_str(), c[4].c_str(), c[5].c_str(), c[6].c_str());
  }
  for (const std::string& w : ranking.warnings) std::printf("warning: %s\n", w.c_str());
}

/// [low, high], or null without an interval.
nlohmann::ordered_json intervalJson(const Interval95& v) {
  if (!v.hasInterval()) return nullptr;
  return {v.low, v.high};
}

/// NaN as null.
nlohmann::ordered_json numberJson(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

std::string summaryJson(const TuneVfArgs& a, const std::vector<GainResult>& results,
                        const Ranking& ranking, double tolerance_px) {
  nlohmann::ordered_json j;
  j["perturbation"] = a.spec_file;
  j["seed"] = a.seed;
  j["trials"] = a.trials;
  j["sheet"] = a.sheet;
  j["tolerance_px"] = numberJson(tolerance_px);
  j["success"] =
      "aligned, and the true tip within 1.0 mm of the hole axis and 0.5 deg of its direction";
  j["ranking_rule"] = kRankingRule;
  j["intervals"] =
      "95 %: Wilson score interval for rates; mean +- t(0.975, n - 1) s / sqrt(n) for times "
      "and errors (null with 1 trial)";
  j["phases"] =
      "approach_s: the servo phase of the converged trials (to the settle phase's start, from "
      "movevf.dat), settle_s = time_to_converge_s - approach_s";
  nlohmann::ordered_json gains = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < results.size(); ++i) {
    const GainResult& r = results[i];
    const servo::VfGain& g = r.gain;
    const int ran = r.trials - r.setup_failed;
    const Interval95 t = meanInterval(r.times_s), e = meanInterval(r.final_mm);
    nlohmann::ordered_json x;
    x["label"] = gainLabel(g);
    x["law"] = g.law == servo::GainLaw::kConstant ? "constant" : "adaptive";
    x["lambda_0"] = g.lambda_0;
    x["lambda_inf"] = g.lambda_inf;
    x["lambda_slope_0"] = g.lambda_slope_0;
    x["rank"] =
        int(std::find(ranking.order.begin(), ranking.order.end(), int(i)) - ranking.order.begin()) +
        1;
    x["trials"] = r.trials;
    x["setup_failed"] = r.setup_failed;
    x["convergence_rate"] = numberJson(r.rate());
    x["convergence_rate_ci95"] = intervalJson(wilsonInterval(r.converged, ran));
    x["success_rate"] = numberJson(r.successRate());
    x["success_rate_ci95"] = intervalJson(wilsonInterval(r.success, ran));
    x["iterations"] = numberJson(r.converged ? r.iterations : NAN);
    x["time_to_converge_s"] = numberJson(t.estimate);
    x["time_to_converge_s_ci95"] = intervalJson(t);
    x["approach_s"] = numberJson(meanOf(r.approach_s));
    x["settle_s"] = numberJson(t.estimate - meanOf(r.approach_s));
    x["overshoot_mean_pct"] = r.overshoot_mean;
    x["overshoot_max_pct"] = r.overshoot_max;
    x["final_error_px"] = r.final_px;
    x["final_controllable_error_px"] = r.final_ctrl_px;
    x["final_error_mm_mean"] = numberJson(e.estimate);
    x["final_error_mm_ci95"] = intervalJson(e);
    x["final_error_mm_max"] = r.final_mm_max;
    x["final_angle_deg_mean"] = r.final_deg_mean;
    x["final_angle_deg_max"] = r.final_deg_max;
    gains.push_back(std::move(x));
  }
  j["gains"] = std::move(gains);
  const auto label = [&](int i) -> nlohmann::ordered_json {
    if (i < 0) return nullptr;
    return gainLabel(results[std::size_t(i)].gain);
  };
  j["recommended"] = label(ranking.recommended);
  j["runner_up"] = label(ranking.runner_up);
  j["deciding_figure"] = toString(ranking.deciding);
  j["warnings"] = ranking.warnings;
  return j.dump(2) + "\n";
}

std::string summaryCsv(const std::vector<GainResult>& results) {
  std::ostringstream csv;
  csv << "gain,law,lambda_0,lambda_inf,lambda_slope_0,trials,convergence_rate,iterations,"
         "time_to_converge_s,overshoot_mean_pct,overshoot_max_pct,final_error_px,"
         "final_controllable_error_px,final_error_mm_mean,final_error_mm_max,"
         "final_angle_deg_mean,final_angle_deg_max,success_rate,success_rate_low,"
         "success_rate_high,time_to_converge_s_low,time_to_converge_s_high,approach_s,"
         "final_error_mm_low,final_error_mm_high\n";
  for (size_t i = 0; i < results.size(); ++i) {
    const GainResult& r = results[i];
    const servo::VfGain& g = r.gain;
    const Interval95 s = wilsonInterval(r.success, r.trials - r.setup_failed);
    const Interval95 t = meanInterval(r.times_s), e = meanInterval(r.final_mm);
    char line[640];
    std::snprintf(line, sizeof line,
                  "%zu,%s,%.6g,%.6g,%.6g,%d,%.4f,%.2f,%.4f,%.3f,%.3f,%.5f,%.5f,%.5f,%.5f,%.5f,%."
                  "5f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f\n",
                  i, g.law == servo::GainLaw::kConstant ? "constant" : "adaptive", g.lambda_0,
                  g.lambda_inf, g.lambda_slope_0, r.trials, r.rate(), r.iterations, t.estimate,
                  r.overshoot_mean, r.overshoot_max, r.final_px, r.final_ctrl_px, e.estimate,
                  r.final_mm_max, r.final_deg_mean, r.final_deg_max, r.successRate(), s.low, s.high,
                  t.low, t.high, meanOf(r.approach_s), e.low, e.high);
    csv << line;
  }
  return csv.str();
}

/// t_s, error_px (clipped at 1e-4 for the log axis), phase (0 servo, 1 settle): a block
/// per trial, two blank lines between gains (a gnuplot index per gain).
std::string curvesDat(const std::vector<GainResult>& results) {
  std::ostringstream dat;
  dat << "# t_s error_px phase (0: servo/approach, 1: settle decisions), a block per trial, an "
         "index per gain\n";
  for (const GainResult& r : results) {
    for (const TrialCurve& c : r.curves) {
      for (std::size_t k = 0; k < c.rows.size(); ++k)
        dat << c.rows[k].first << " " << std::max(c.rows[k].second, 1e-4) << " "
            << (c.settle_row >= 0 && int(k) > c.settle_row ? 1 : 0) << "\n";
      dat << "\n";
    }
    dat << "\n";
  }
  return dat.str();
}

/// Short x tic label of a gain.
std::string ticLabel(const servo::VfGain& g) {
  char lab[64];
  if (g.law == servo::GainLaw::kConstant)
    std::snprintf(lab, sizeof lab, "%.3g", g.lambda_0);
  else
    std::snprintf(lab, sizeof lab, "%.2g/%.2g/%.2g", g.lambda_0, g.lambda_inf, g.lambda_slope_0);
  return lab;
}

/// error_vs_time.gp: every trial's image error against time; the recommended gain thick
/// and black, each curve's settle decisions as points, the tolerance as a line, the
/// recommended gain's mean settle phase shaded.
std::string errorVsTimeGp(const TuneVfArgs& a, const std::vector<GainResult>& results,
                          const Ranking& ranking, double tolerance_px) {
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1100,650 noenhanced\nset output 'error_vs_time.png'\n"
     << "set title 'MoveVF image error against time (" << a.trials
     << (a.trials == 1 ? " trial" : " trials")
     << " per gain; lines: servo/approach phase, points: settle decisions)'\n"
     << "set xlabel 'time since MoveVF began [s]'\nset ylabel 'RMS image error [px] (log)'\n"
     << "set logscale y\nset xrange [0:*]\nset grid\nset key outside right\n";
  if (ranking.recommended >= 0) {
    const GainResult& b = results[std::size_t(ranking.recommended)];
    const double approach = meanOf(b.approach_s), end = meanOf(b.times_s);
    gp << "set object 1 rect from " << approach << ", graph 0 to " << end
       << ", graph 1 behind fillcolor rgb '#e8e8e8' fillstyle solid noborder\n"
       << "set label 2 'settle phase of the recommended gain (mean " << fixedOrNa(approach, 2)
       << " to " << fixedOrNa(end, 2) << " s)' at " << approach << ", graph 0.96 offset 0.5,0\n"
       << "set label 3 'recommended: " << gainLabel(b.gain) << " (thick black)' at graph 0.02, "
       << "graph 0.04\n";
  }
  if (std::isfinite(tolerance_px))
    gp << "set arrow 1 from graph 0, first " << tolerance_px << " to graph 1, first "
       << tolerance_px << " nohead lc rgb 'red' dt 2 lw 2 front\n"
       << "set label 4 'tolerance " << tolerance_px
       << " px (on the controllable error; in the settle phase its average)' at graph 0.3, "
          "first "
       << tolerance_px << " offset 0,0.7 tc rgb 'red' front\n";
  gp << "plot ";
  for (size_t i = 0; i < results.size(); ++i) {
    const bool best = int(i) == ranking.recommended;
    std::string colour = "lc " + std::to_string(i % 8 + 1) + " dt " + std::to_string(i / 8 + 1);
    if (best) colour = "lc rgb 'black'";
    gp << (i ? ", " : "") << "'curves.dat' index " << i
       << " using 1:($3 == 0 ? $2 : 1/0) with lines " << colour << " lw " << (best ? 3 : 1)
       << " title '" << gainLabel(results[i].gain) << (best ? " (recommended)" : "") << "', "
       << "'' index " << i << " using 1:($3 == 1 ? $2 : 1/0) with points " << colour << " pt 7 ps "
       << (best ? 0.8 : 0.4) << " notitle";
  }
  gp << "\n";
  return gp.str();
}

/// summary.dat (space separated, for summary.gp): index, tic label, approach, time and its
/// interval, final error and its interval, success rate and its interval, recommended 0/1.
std::string summaryPlotDat(const std::vector<GainResult>& results, const Ranking& ranking) {
  std::ostringstream dat;
  dat << "# index label approach_s time_s time_low time_high error_mm error_low error_high "
         "success success_low success_high recommended\n";
  const auto num = [](double v) { return std::isfinite(v) ? models::exactText(v) : "NaN"; };
  for (size_t i = 0; i < results.size(); ++i) {
    const GainResult& r = results[i];
    const Interval95 t = meanInterval(r.times_s), e = meanInterval(r.final_mm);
    const Interval95 s = wilsonInterval(r.success, r.trials - r.setup_failed);
    // Without an interval (1 trial) the error bar has no length.
    dat << i << " \"" << ticLabel(r.gain) << "\" " << num(meanOf(r.approach_s)) << " "
        << num(t.estimate) << " " << num(t.hasInterval() ? t.low : t.estimate) << " "
        << num(t.hasInterval() ? t.high : t.estimate) << " " << num(e.estimate) << " "
        << num(e.hasInterval() ? e.low : e.estimate) << " "
        << num(e.hasInterval() ? e.high : e.estimate) << " " << num(s.estimate) << " " << num(s.low)
        << " " << num(s.high) << " " << (int(i) == ranking.recommended ? 1 : 0) << "\n";
  }
  return dat.str();
}

/// The final error panel's top: the success limit and every interval in view, mm.
double errorAxisTop_mm(const std::vector<GainResult>& results) {
  double top = kSuccessAxisMm;
  for (const GainResult& r : results) {
    const Interval95 e = meanInterval(r.final_mm);
    for (double v : {e.estimate, e.high})
      if (std::isfinite(v)) top = std::max(top, v);
  }
  return 1.15 * top;
}

/// summary.gp: top, the time to converge per gain as approach + settle bars (y from 0) with
/// its 95 % interval; bottom, the final error with its interval and the success rate with
/// its Wilson interval; the recommended gain in orange and labelled.
std::string summaryGp(const std::vector<GainResult>& results, const Ranking& ranking) {
  std::ostringstream gp;
  const double n = double(results.size());
  gp << "reset\nset terminal pngcairo size 1100,800 noenhanced\nset output 'summary.png'\n"
     << "set multiplot layout 2,1 title 'MoveVF per gain (error bars: 95 % intervals; "
        "recommended in orange)'\n"
     << "set xrange [-0.6:" << n - 0.4 << "]\nset grid ytics\nset style fill solid 0.8 border "
     << "rgb 'grey30'\nset boxwidth 0.6\nset key outside right\n"
     << "set ylabel 'time to converge [s]'\nset yrange [0:*]\nset xlabel 'gain'\n";
  if (ranking.recommended >= 0)
    gp << "set label 1 'recommended' at " << ranking.recommended << ", graph 0.93 center "
       << "tc rgb '#d95f02' front\n";
  gp << "plot 'summary.dat' using 1:4:($13 > 0 ? 0xd95f02 : 0x3182bd):xticlabels(2) with boxes lc "
        "rgb variable title 'settle phase', "
     << "'' using 1:3:($13 > 0 ? 0xfdb863 : 0x9ecae1) with boxes lc rgb variable title 'approach "
        "(servo) phase', "
     << "'' using 1:4:5:6 with yerrorbars lc rgb 'black' pt 0 lw 1.5 title 'mean, 95 % "
        "interval'\n"
     << "unset label 1\nset ylabel 'final error from the hole axis [mm]'\nset yrange [0:"
     << errorAxisTop_mm(results) << "]\n"
     << "set y2label 'success rate'\nset y2range [0:1.05]\nset y2tics\nset ytics nomirror\n"
     << "set arrow 1 from graph 0, first " << kSuccessAxisMm << " to graph 1, first "
     << kSuccessAxisMm << " nohead lc rgb 'red' dt 2 lw 1.5\n"
     << "set label 2 'success: within " << kSuccessAxisMm
     << " mm (and 0.5 deg)' at graph 0.99, first " << kSuccessAxisMm
     << " right offset 0,0.6 tc rgb 'red'\n"
     << "plot 'summary.dat' using 1:7:8:9:xticlabels(2) with yerrorbars lc rgb '#3182bd' pt 7 "
        "lw 1.5 title 'final error [mm]', "
     << "'' using ($1 + 0.15):10:11:12 axes x1y2 with yerrorbars lc rgb '#1b9e77' pt 5 lw 1.5 "
        "title 'success rate (right)', "
     << "'' using 1:($13 > 0 ? $7 : 1/0) with points lc rgb '#d95f02' pt 6 ps 3 lw 2 title "
        "'recommended'\n"
     << "unset multiplot\n";
  return gp.str();
}

/// The MoveVF tolerance the sheet `table` runs with, px; NaN when it has no MoveVF.
double sheetTolerance(const tasks::CommandTable& table) {
  for (const tasks::CommandLine& c : table.commands)
    if (c.command == "MoveVF" && c.has("tolerance")) return c.number("tolerance");
  return NAN;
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
  refuseToOverwrite(a.out_dir, {"summary.json"}, "a tune-vf result", a.overwrite);
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  if (ec || !fs::is_directory(a.out_dir))
    throw std::invalid_argument("--out: cannot create the folder '" + a.out_dir + "'");
  const tasks::CommandRegistry registry = tasks::CommandRegistry::withBuiltins();
  // The sheets first, so that a bad sheet or value is refused before anything runs.
  std::vector<fs::path> sheets;
  double tolerance_px = NAN;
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
    tolerance_px = sheetTolerance(table);  // the same for every gain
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
        gainLabel(r.gain).c_str(), 100 * r.rate(), r.iterations, meanOf(r.times_s),
        r.overshoot_mean, r.final_px, meanOf(r.final_mm), r.final_mm_max, r.final_deg_mean,
        100 * r.successRate());
    std::fflush(stdout);
    results.push_back(std::move(r));
  }
  std::vector<GainFigures> figures;
  for (const GainResult& r : results) figures.push_back(figuresOf(r));
  const Ranking ranking = rankGains(figures, gridNames(results));
  const std::vector<std::vector<std::string>> rows = rankedRows(results, ranking);
  printRanking(rows, ranking);

  const fs::path out(a.out_dir);
  writeFile(out / "summary.csv", summaryCsv(results));
  writeFile(out / "summary.json", summaryJson(a, results, ranking, tolerance_px));
  writeFile(out / "curves.dat", curvesDat(results));
  bool plotted = false;
  if (!a.no_plots) {
    writeFile(out / "summary.dat", summaryPlotDat(results, ranking));
    writeFile(out / "error_vs_time.gp", errorVsTimeGp(a, results, ranking, tolerance_px));
    writeFile(out / "summary.gp", summaryGp(results, ranking));
    const std::string cmd =
        "cd '" + fs::absolute(out).string() + "' && gnuplot error_vs_time.gp summary.gp 2>&1";
    plotted = std::system(cmd.c_str()) == 0;
    if (!plotted)
      std::printf("tune-vf: gnuplot failed or is not installed: no plots (the data is in %s)\n",
                  a.out_dir.c_str());
  }
  TuneVfPage page;
  page.setup = {{"gains x trials", std::to_string(gains.size()) + " x " + std::to_string(a.trials) +
                                       " (seeds " + std::to_string(a.seed) + ".." +
                                       std::to_string(a.seed + a.trials - 1) + ")"},
                {"sheet", a.sheet + " (up to its MoveVF)"},
                {"perturbation", a.spec_file},
                {"tolerance", std::isnan(tolerance_px) ? "not set in the sheet"
                                                       : fixedOrNa(tolerance_px, 3) + " px"},
                {"success",
                 "aligned, and the true tip within 1.0 mm of the hole axis and 0.5 deg of its "
                 "direction"}};
  page.ranking_rule = kRankingRule;
  page.intervals = kIntervalsText;
  page.header = rankedHeader();
  page.rows = rows;
  page.recommended_row = ranking.recommended >= 0 ? 0 : -1;
  page.warnings = ranking.warnings;
  if (plotted) page.plots = {"error_vs_time.png", "summary.png"};
  if (ranking.recommended < 0) {
    page.recommendation = "none: no gain converged";
    writeTuneVfPage(out, page);
    std::printf("tune-vf: no gain converged; wrote %s\n", a.out_dir.c_str());
    return 1;
  }
  const GainResult& b = results[std::size_t(ranking.recommended)];
  char line[256];
  std::snprintf(line, sizeof line, "%s (success %.0f%%, converged %.0f%%, %.2f s, final %.3f mm)",
                gainLabel(b.gain).c_str(), 100 * b.successRate(), 100 * b.rate(), meanOf(b.times_s),
                meanOf(b.final_mm));
  page.recommendation = line;
  writeTuneVfPage(out, page);
  std::printf("recommended: %s: %s%s\n", line, kRankingRule,
              ranking.warnings.empty() ? "" : " (see the warnings above)");
  std::printf("wrote %s/summary.json, summary.csv, curves.dat%s, report.html\n", a.out_dir.c_str(),
              plotted ? ", error_vs_time.png, summary.png" : "");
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
  cmd->add_flag("--overwrite", args->overwrite, "Replace an earlier result in --out");
  commands.add(cmd, [args]() { return runTuneVf(*args); });
}

}  // namespace linework::apps
