// The ranking rule, the 95 % intervals and the warnings of `linework tune-vf`
// (apps/src/gain_ranking.hpp) on hand-made figures, and where MoveVF's settle phase begins
// in a movevf.dat curve (apps/src/movevf_phases.hpp). No simulation runs.
#include "gain_ranking.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "movevf_phases.hpp"

namespace {

using namespace linework::apps;

GainFigures gain(const std::string& label, std::vector<double> params, int trials, int successes,
                 std::vector<double> times_s, std::vector<double> errors_mm) {
  GainFigures g;
  g.label = label;
  g.params = std::move(params);
  g.trials = trials;
  g.successes = successes;
  g.times_s = std::move(times_s);
  g.final_errors_mm = std::move(errors_mm);
  return g;
}

const std::vector<std::string> kConstant = {"lambda_0"};

TEST(GainRanking, WilsonIntervalMatchesTheTextbookValue) {
  // 8 of 10 at 95 %, by hand: z^2 / n = 0.38415, centre (0.8 + 0.19207) / 1.38415 = 0.71674,
  // half-width 1.96 / 1.38415 * sqrt(0.016 + 0.0096037) = 0.22658: [0.4902, 0.9433]; the
  // textbook's [0.490, 0.943]. Hand-computed to 4 decimals: 1e-4.
  const Interval95 v = wilsonInterval(8, 10);
  EXPECT_DOUBLE_EQ(v.estimate, 0.8);
  EXPECT_NEAR(v.low, 0.4902, 1e-4);
  EXPECT_NEAR(v.high, 0.9433, 1e-4);
  EXPECT_EQ(intervalText(v, 3), "[0.490, 0.943]");
  // 0 of 10: [0, z^2 / (n + z^2)] = [0, 3.8415 / 13.8415] = [0, 0.27753] (the formula at
  // p = 0; z^2 to 4 decimals: 1e-5).
  const Interval95 zero = wilsonInterval(0, 10);
  EXPECT_NEAR(zero.low, 0.0, 1e-12);
  EXPECT_NEAR(zero.high, 0.27753, 1e-5);
  // No trial: nothing defined.
  const Interval95 none = wilsonInterval(0, 0);
  EXPECT_TRUE(std::isnan(none.estimate));
  EXPECT_FALSE(none.hasInterval());
  EXPECT_EQ(intervalText(none, 3), "n/a");
  try {
    wilsonInterval(11, 10);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "wilsonInterval: 11 successes of 10 trials; expected 0..trials");
  }
}

TEST(GainRanking, StudentTIntervalMatchesAHandComputedCase) {
  // {1, 2, 3, 4, 5}: mean 3, s = sqrt(2.5) = 1.58114, t(0.975, 4) = 2.776 (table, 3
  // decimals), half-width 2.776 * 1.58114 / sqrt(5) = 1.9630: [1.037, 4.963]. The table's
  // rounding (5e-4 in t) moves the bounds by < 4e-4: 1e-3.
  const Interval95 v = meanInterval({1, 2, 3, 4, 5});
  EXPECT_DOUBLE_EQ(v.estimate, 3.0);
  EXPECT_NEAR(v.low, 1.037, 1e-3);
  EXPECT_NEAR(v.high, 4.963, 1e-3);
  EXPECT_NEAR(sampleStandardDeviation({1, 2, 3, 4, 5}), std::sqrt(2.5), 1e-12);
  // One sample: the estimate, no interval ("n/a"); none: nothing.
  const Interval95 one = meanInterval({7.5});
  EXPECT_DOUBLE_EQ(one.estimate, 7.5);
  EXPECT_FALSE(one.hasInterval());
  EXPECT_EQ(intervalText(one, 2), "n/a");
  EXPECT_TRUE(std::isnan(meanInterval({}).estimate));
  EXPECT_TRUE(std::isnan(sampleStandardDeviation({7.5})));
}

TEST(GainRanking, TrialsToSeparateMatchHandComputedCounts) {
  // Means 0 and 2, s = 1 each: the smallest n with t(0.975, n - 1) * 2 / sqrt(n) <= 2, i.e.
  // t(n - 1) <= sqrt(n); from the t table: n = 6: 2.571 > 2.449; n = 7: 2.447 <= 2.646.
  EXPECT_EQ(trialsToSeparateMeans(0, 1, 2, 1), 7);
  EXPECT_EQ(trialsToSeparateMeans(2, 1, 0, 1), 7);
  EXPECT_EQ(trialsToSeparateMeans(1, 1, 1, 1), 0);    // equal means: never
  EXPECT_EQ(trialsToSeparateMeans(1, 0, 2, 0), 0);    // no spread: any n
  EXPECT_EQ(trialsToSeparateMeans(1, NAN, 2, 1), 0);  // 1 trial: no spread known
  // Rates 1 and 0: Wilson low of n/n is n / (n + z^2), high of 0/n is z^2 / (n + z^2):
  // apart when n > z^2 = 3.84: 4.
  EXPECT_EQ(trialsToSeparateRates(1.0, 0.0), 4);
  // Rates 1 and 0.5: apart when n / 2 - z^2 / 2 > z sqrt(n / 4 + z^2 / 4) (the Wilson
  // bounds times n + z^2): n = 11: 3.579 < 3.775; n = 12: 4.079 > 3.901.
  EXPECT_EQ(trialsToSeparateRates(1.0, 0.5), 12);
  EXPECT_EQ(trialsToSeparateRates(0.5, 0.5), 0);
}

TEST(GainRanking, RanksBySuccessThenTimeThenFinalError) {
  const std::vector<GainFigures> gains = {
      gain("constant 0.5", {0.5}, 4, 3, {10, 11, 12}, {0.5, 0.6, 0.5, 1.2}),
      gain("constant 1", {1.0}, 4, 4, {12, 13, 12, 13}, {0.3, 0.3, 0.3, 0.3}),
      gain("constant 2", {2.0}, 4, 4, {9, 9.5, 10, 9.5}, {0.3, 0.4, 0.3, 0.4}),
      gain("constant 3", {3.0}, 4, 4, {9.5, 9.5, 9.5, 9.5}, {0.2, 0.3, 0.2, 0.3}),
      gain("constant 4", {4.0}, 4, 0, {}, {2, 2, 2, 2}),  // never converged
  };
  const Ranking r = rankGains(gains, kConstant);
  // Success 3/4 ranks 0.5 after the 4/4 gains; among those the time (1: 12.5 s last), and
  // 2 and 3 tie on 9.5 s, so the final error puts 3 (0.25 mm) before 2 (0.35 mm).
  EXPECT_EQ(r.order, (std::vector<int>{3, 2, 1, 0, 4}));
  EXPECT_EQ(r.recommended, 3);
  EXPECT_EQ(r.runner_up, 2);
  EXPECT_EQ(r.deciding, RankFigure::kFinalError);
  // 3 is inside the grid: no edge warning. Final errors: s = 0.057735 for both, t(0.975, 3)
  // = 3.1824, half-width 0.091869: [0.158, 0.342] and [0.258, 0.442] overlap. Trials:
  // t(n - 1) (2 s) / sqrt(n) <= 0.1, t(n - 1) / sqrt(n) <= 0.866: n = 7: 2.447 / 2.646 =
  // 0.925; n = 8: 2.365 / 2.828 = 0.836: 8.
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0],
            "the recommended gain constant 3 is within noise of the runner-up constant 2 on the "
            "deciding figure, final error: 95 % intervals [0.158, 0.342] mm and [0.258, 0.442] "
            "mm overlap; about 8 trials per gain would separate them (the smallest n with "
            "t(0.975, n - 1) (s1 + s2) / sqrt(n) <= |m1 - m2|, i.e. n ~ (t (s1 + s2) / |m1 - "
            "m2|)^2, from the observed means and standard deviations)");
  EXPECT_THAT(std::string(kRankingRule),
              ::testing::StartsWith("the highest success rate, then the shortest mean time to "
                                    "converge, then the smallest mean final error"));
}

TEST(GainRanking, WarnsWhenTheRecommendedGainIsAtTheEdgeOfTheGrid) {
  // 0.8 converges fastest with times far apart (no noise warning: [4.9, 5.1] vs [8.9, 9.1]).
  const std::vector<GainFigures> gains = {
      gain("constant 0.2", {0.2}, 3, 3, {13, 13.1, 12.9}, {0.3, 0.3, 0.3}),
      gain("constant 0.4", {0.4}, 3, 3, {9, 9.05, 8.95}, {0.3, 0.3, 0.3}),
      gain("constant 0.8", {0.8}, 3, 3, {5, 5.05, 4.95}, {0.3, 0.3, 0.3}),
  };
  const Ranking r = rankGains(gains, kConstant);
  EXPECT_EQ(r.recommended, 2);
  EXPECT_EQ(r.deciding, RankFigure::kTimeToConverge);
  EXPECT_EQ(r.warnings, (std::vector<std::string>{
                            "the recommended gain 0.8 is the largest tried: the best may lie "
                            "beyond; extend the grid"}));
  EXPECT_EQ(edgeWarnings(gains, 0, kConstant),
            (std::vector<std::string>{"the recommended gain 0.2 is the smallest tried: the best "
                                      "may lie beyond; extend the grid"}));
  EXPECT_TRUE(edgeWarnings(gains, 1, kConstant).empty());
  // Adaptive: per coordinate that the grid varied (linf was not).
  const std::vector<GainFigures> adaptive = {
      gain("a", {1, 0.5, 10}, 1, 1, {1}, {0}),
      gain("b", {2, 0.5, 10}, 1, 1, {1}, {0}),
      gain("c", {2, 0.5, 20}, 1, 1, {1}, {0}),
  };
  EXPECT_EQ(edgeWarnings(adaptive, 2, {"l0", "linf", "slope"}),
            (std::vector<std::string>{
                "the recommended gain's l0 2 is the largest tried: the best may lie beyond; "
                "extend the grid",
                "the recommended gain's slope 20 is the largest tried: the best may lie beyond; "
                "extend the grid"}));
  EXPECT_EQ(edgeWarnings({gains[0]}, 0, kConstant),
            (std::vector<std::string>{"the recommended gain 0.2 is the only one tried: nothing "
                                      "to compare it with; try a grid"}));
}

TEST(GainRanking, WarnsWhenRatesOverlapOrOneTrialCannotTell) {
  // 2/2 against 1/2: Wilson [0.342, 1.000] and [0.095, 0.905] overlap; rates 1 and 0.5: 12.
  const Ranking rates = rankGains({gain("constant 1", {1}, 2, 2, {10, 11}, {0.3, 0.3}),
                                   gain("constant 2", {2}, 2, 1, {9, 9}, {0.3, 1.5})},
                                  kConstant);
  EXPECT_EQ(rates.recommended, 0);
  EXPECT_EQ(rates.deciding, RankFigure::kSuccessRate);
  ASSERT_EQ(rates.warnings.size(), 2u);
  EXPECT_EQ(rates.warnings[0],
            "the recommended gain 1 is the smallest tried: the best may lie beyond; extend the "
            "grid");
  EXPECT_THAT(rates.warnings[1],
              ::testing::StartsWith("the recommended gain constant 1 is within noise of the "
                                    "runner-up constant 2 on the deciding figure, success rate: "
                                    "95 % intervals [0.342, 1.000] and [0.095, 0.905] overlap; "
                                    "about 12 trials per gain would separate them (the smallest "
                                    "n at which the Wilson intervals"));
  // One trial each, the time decides: no interval to tell.
  const Ranking one = rankGains(
      {gain("constant 1", {1}, 1, 1, {10}, {0.3}), gain("constant 2", {2}, 1, 1, {12}, {0.3})},
      kConstant);
  ASSERT_EQ(one.warnings.size(), 2u);
  EXPECT_EQ(one.warnings[1],
            "the recommended gain constant 1 cannot be told from the runner-up constant 2 on the "
            "deciding figure, time to converge: with 1 trial there is no interval (10.000 "
            "against 12.000 s); run at least 2 trials per gain");
  // Nothing converged: no recommendation, no warning.
  const Ranking none = rankGains({gain("constant 1", {1}, 2, 0, {}, {3, 3})}, kConstant);
  EXPECT_EQ(none.recommended, -1);
  EXPECT_EQ(none.runner_up, -1);
  EXPECT_TRUE(none.warnings.empty());
  try {
    rankGains({gain("x", {1, 2}, 1, 1, {1}, {1})}, kConstant);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "rankGains: the gain 'x' has 2 grid coordinates; expected 1");
  }
}

TEST(MoveVFPhases, SettleStartsAtTheRowBeforeTheFirstLongStep) {
  // Servo rows every 0.02 s with 5 lost frames (a 0.12 s step, 6 periods) at 0.50 s, then
  // settle decisions 0.5 s and 0.4 s apart (25 and 20 periods).
  std::vector<std::pair<double, double>> curve;
  for (int k = 1; k <= 25; ++k) curve.emplace_back(0.02 * k, 1.0 / k);
  for (int k = 1; k <= 20; ++k) curve.emplace_back(0.62 + 0.02 * k, 0.01);
  const int last_servo = int(curve.size()) - 1;  // t = 1.02 s
  curve.emplace_back(1.52, 0.005);
  curve.emplace_back(1.92, 0.004);
  EXPECT_EQ(settleStartRow(curve), last_servo);
  curve.resize(std::size_t(last_servo) + 1);  // the servo phase alone
  EXPECT_EQ(settleStartRow(curve), -1);
  EXPECT_EQ(settleStartRow({{0.02, 1.0}, {1.0, 0.5}}), -1);  // too short to tell a period
}

}  // namespace
