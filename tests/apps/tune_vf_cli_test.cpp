// `linework tune-vf` as a user runs it: a small grid (2 gains x 1 trial) writes its
// summary and plots, recommends one of the gains with the ranking rule and warns that it is
// at the edge of the grid (with two gains it always is) and that one trial cannot tell it
// from the other; bad grids and trial counts are refused with exit status 2 and the full
// text. The rule, intervals and warnings themselves: gain_ranking_test.cpp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <support/cli.hpp>

namespace {

using linework::testing::runLinework;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string readAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(TuneVfCli, SmallGridWritesSummaryPlotsAndRecommendsAGain) {
  const fs::path out = fs::temp_directory_path() / "linework_tune_vf_cli_test";
  fs::remove_all(out);
  const auto r =
      runLinework("tune-vf --gains 'constant:0.8,1.6' --trials 1 --seed 3 --out " + out.string());
  std::printf("%s", r.output.c_str());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("tune-vf: 2 gains x 1 trials (seeds 3..3)"));
  EXPECT_THAT(r.output, ::testing::ContainsRegex("recommended: constant (0.8|1.6) \\(success"));
  EXPECT_THAT(r.output,
              HasSubstr("ranking: the highest success rate, then the shortest mean time to "
                        "converge, then the smallest mean final error"));
  // Which of the two wins is the simulation's; either is at an edge.
  EXPECT_THAT(r.output, ::testing::ContainsRegex(
                            "warning: the recommended gain (0.8 is the smallest|1.6 is the "
                            "largest) tried: the best may lie beyond; extend the grid\n"));
  // One trial: no interval ("n/a"), so the runner-up cannot be told apart (when both
  // succeeded, the time decides; else the Wilson intervals of 1/1 and 0/1 overlap).
  EXPECT_THAT(r.output, ::testing::ContainsRegex(
                            "warning: the recommended gain constant (0.8|1.6) (cannot be told "
                            "from|is within noise of) the runner-up constant (0.8|1.6)"));
  // One header and one row per gain.
  const std::string csv = readAll(out / "summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;
  EXPECT_THAT(csv, HasSubstr("\n0,constant,0.8,"));
  EXPECT_THAT(csv, HasSubstr("\n1,constant,1.6,"));
  const std::string json = readAll(out / "summary.json");
  EXPECT_THAT(json, HasSubstr("\"recommended\": \"constant "));
  EXPECT_THAT(json, HasSubstr("\"label\": \"constant 0.8\""));
  EXPECT_THAT(json, HasSubstr("\"ranking_rule\": \"the highest success rate, then the shortest "
                              "mean time to converge, then the smallest mean final error"));
  EXPECT_THAT(json, HasSubstr("\"time_to_converge_s_ci95\": null"));  // 1 trial: n/a
  EXPECT_THAT(json, HasSubstr("\"success_rate_ci95\": ["));           // Wilson, even at n = 1
  EXPECT_THAT(json, HasSubstr("\"warnings\": ["));
  EXPECT_THAT(json, HasSubstr("tried: the best may lie beyond; extend the grid"));
  EXPECT_THAT(json, HasSubstr("\"tolerance_px\": 0.02"));  // the sheet's
  // The plots exist and are PNG files (gnuplot is a dependency of the tool).
  for (const char* png : {"error_vs_time.png", "summary.png"}) {
    ASSERT_TRUE(fs::exists(out / png)) << png;
    EXPECT_EQ(readAll(out / png).substr(1, 3), "PNG") << png;
  }
  fs::remove_all(out);
}

TEST(TuneVfCli, BadInputIsRefusedWithExitStatus2) {
  const std::string out = (fs::temp_directory_path() / "linework_tune_vf_cli_bad").string();
  auto r = runLinework("tune-vf --gains 'constant:0.1..2.0' --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --gains 'constant:0.1..2.0': the range "
                                  "'0.1..2.0' has no ':<count>'\n"));
  r = runLinework("tune-vf --gains 'linear:1' --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output,
              HasSubstr("linework: --gains 'linear:1': unknown gain law 'linear'; expected "
                        "'constant:<from>..<to>:<count>', 'constant:<v1>,<v2>,...' or "
                        "'adaptive:l0=<R>,linf=<R>,slope=<R>' (<R>: a number or "
                        "<from>..<to>:<count>)\n"));
  r = runLinework("tune-vf --gains 'adaptive:l0=1..2:3,linf=0.3' --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --gains 'adaptive:l0=1..2:3,linf=0.3': adaptive "
                                  "needs l0, linf and slope (slope is missing)\n"));
  r = runLinework("tune-vf --gains 'constant:0.5,abc' --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --gains 'constant:0.5,abc': 'abc' is not a number\n"));
  r = runLinework("tune-vf --gains 'constant:1' --trials 0 --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --trials must be >= 1, got 0\n"));
  // A sheet without a MoveVF line has nothing to tune: refused before anything runs.
  const fs::path sheet = fs::temp_directory_path() / "linework_tune_vf_cli_bad_TaskOrder_W.txt";
  std::ofstream(sheet) << "Wait/1\n";
  r = runLinework("tune-vf --gains 'constant:1' --sheet " + sheet.string() + " --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: " + sheet.string() + ": no MoveVF line\n"));
  fs::remove(sheet);
  r = runLinework("tune-vf --gains 'constant:1..2:0' --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --gains 'constant:1..2:0': the count of '1..2:0' "
                                  "must be an integer in 1..1000\n"));
}

}  // namespace
