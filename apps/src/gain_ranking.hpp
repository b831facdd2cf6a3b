// How `linework tune-vf` ranks the gains it tried, the 95 % intervals of its figures, and
// the warnings it gives with the recommendation. Pure: no simulation, no files.
//
// ## Figures and their 95 % intervals (Interval95)
//
//   success rate     k successes of n trials that ran: the Wilson score interval,
//                    centre (p + z^2 / 2n) / (1 + z^2 / n), half-width
//                    z / (1 + z^2 / n) sqrt(p (1 - p) / n + z^2 / 4n^2), p = k / n,
//                    z = the normal's 0.975 quantile (1.95996); 8 of 10: [0.490, 0.943].
//   time to converge mean of the converged trials' times (s), mean +- t s / sqrt(n),
//   final error      mean of the trials' true distances from the hole axis (mm), likewise;
//                    t = Student's t 0.975 quantile with n - 1 degrees of freedom
//                    (Boost.Math), s the sample standard deviation. n = 1: no interval
//                    ("n/a"); n = 0: no estimate either.
//
// ## The ranking rule (rankGains; kRankingRule says it)
//
// Highest success rate first, then the shortest mean time to converge, then the smallest
// mean final error, all on the point estimates; a figure that is not defined (no trial ran,
// nothing converged) ranks after every defined one; exact ties keep the grid order. The
// recommendation is the first gain if it converged at least once (else none). The deciding
// figure is the first of the three on which the recommendation and the runner-up differ.
//
// ## Warnings (rankGains fills Ranking::warnings, in this order)
//
//   edge   the recommended gain is the smallest or the largest tried (for an adaptive grid,
//          per parameter that took more than one value); edgeWarning has the text.
//   noise  the recommendation and the runner-up are within noise: their 95 % intervals on
//          the deciding figure overlap ("... is within noise of the runner-up ..."), or,
//          with 1 trial, there is no interval to tell ("... cannot be told from ...").
//          With the text, the trial count per gain that would separate them if the means
//          and spreads stayed as observed (trialsToSeparate*): the smallest n at which the
//          two intervals' half-widths add up to no more than the difference,
//            times, errors: t(0.975, n - 1) (s1 + s2) / sqrt(n) <= |m1 - m2|,
//                           i.e. n ~ (t (s1 + s2) / |m1 - m2|)^2;
//            rates:         the Wilson intervals of p1 and p2 at n trials no longer
//                           overlap (k = p n need not be whole; for p away from 0 and 1
//                           this is n ~ (z (sqrt(p1 q1) + sqrt(p2 q2)) / |p1 - p2|)^2, and
//                           unlike that normal approximation it holds at p = 0 or 1:
//                           1 against 0 needs n > z^2, 4 trials).
#pragma once

#include <string>
#include <vector>

namespace linework::apps {

/// A figure's estimate and 95 % interval; NaN where not defined (see the file comment).
struct Interval95 {
  double estimate, low, high;
  bool hasInterval() const;  ///< low and high are numbers.
};

/// Wilson score interval of `successes` in `trials` (file comment). trials <= 0: all NaN.
/// Throws std::invalid_argument when successes is outside 0..trials.
Interval95 wilsonInterval(int successes, int trials);

/// Mean and Student-t interval of the samples (file comment). Empty: all NaN; one sample:
/// the estimate, low and high NaN.
Interval95 meanInterval(const std::vector<double>& samples);

/// Sample standard deviation (n - 1); NaN with fewer than 2 samples.
double sampleStandardDeviation(const std::vector<double>& samples);

/// Both have intervals and they share at least a point.
bool intervalsOverlap(const Interval95& a, const Interval95& b);

/// The smallest n >= 2 with t(0.975, n - 1) (s1 + s2) / sqrt(n) <= |m1 - m2|; 0 when it is
/// not defined (an input is NaN, or m1 == m2, or s1 + s2 == 0 where any n separates);
/// 10000000 when it would be more (a cap: far beyond any simulation budget).
int trialsToSeparateMeans(double m1, double s1, double m2, double s2);

/// The smallest n >= 2 at which the Wilson intervals of rates p1 and p2 over n trials do
/// not overlap (file comment); 0 when p1 == p2 or an input is NaN; 1000000 when even that
/// many would not (a cap: far beyond any simulation budget).
int trialsToSeparateRates(double p1, double p2);

/// One gain's figures, per trial.
struct GainFigures {
  std::string label;           ///< "constant 0.8", as printed.
  std::vector<double> params;  ///< Its grid coordinates: {lambda_0} or {l0, linf, slope}.
  int trials = 0;              ///< Trials whose MoveVF ran (set-up failures not counted).
  int successes = 0;
  std::vector<double> times_s;          ///< Time to converge of each converged trial.
  std::vector<double> final_errors_mm;  ///< True distance from the hole axis, each trial.
};

enum class RankFigure { kSuccessRate, kTimeToConverge, kFinalError, kNone };

/// "success rate", "time to converge", "final error", "none".
std::string toString(RankFigure figure);

/// The rule, one line, as printed and written to summary.json.
extern const char* const kRankingRule;

/// What the rule shows about a set of gains.
struct Ranking {
  std::vector<int> order;                   ///< Indices into the gains, best first.
  int recommended = -1;                     ///< order[0] when it converged at least once; else -1.
  int runner_up = -1;                       ///< order[1] when there is one and a recommendation.
  RankFigure deciding = RankFigure::kNone;  ///< Between the two; kNone: no runner-up.
  std::vector<std::string> warnings;        ///< File comment, "Warnings".
};

/// The ranking, recommendation and warnings (file comment). `names` name the grid
/// coordinates of GainFigures::params ({"lambda_0"} or {"l0", "linf", "slope"}); every
/// gain has that many params (else std::invalid_argument).
Ranking rankGains(const std::vector<GainFigures>& gains, const std::vector<std::string>& names);

/// The edge warnings of gain `chosen` on the grid (file comment), e.g. for a constant grid
/// "the recommended gain 0.8 is the largest tried: the best may lie beyond; extend the
/// grid", for an adaptive grid "the recommended gain's l0 2 is the smallest tried: ...";
/// a grid of one gain: "the recommended gain 1 is the only one tried: nothing to compare
/// it with; try a grid". Empty when it is inside on every coordinate.
std::vector<std::string> edgeWarnings(const std::vector<GainFigures>& gains, int chosen,
                                      const std::vector<std::string>& names);

/// "0.490" style text of an interval: "[low, high]" with `digits` decimals, or "n/a".
std::string intervalText(const Interval95& v, int digits);

}  // namespace linework::apps
