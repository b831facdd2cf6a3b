// `linework find` as a user meets it: manual mode on the default set-up, the result and
// scene files, and the errors (exit status 2) for bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "support/cli.hpp"
#include "support/files.hpp"

namespace {

using linework::testing::runLinework;

const std::string kCalib = "--calib models/robots/lw6_boom/stereo.yaml";
// `linework inspect` puts the hole at (372.4, 239.6) left and (266.0, 239.6) right.
const std::string kPixels = "--manual 372.4,239.6:266.0,239.6";

}  // namespace

using ::testing::HasSubstr;

TEST(FindCli, ManualModeWritesTheResultAndTheScene) {
  const auto dir = linework::testing::testTempDir();
  const std::string out = (dir / "result.json").string();
  const std::string scene = (dir / "scene.yaml").string();
  const auto r =
      runLinework("find " + kCalib + " " + kPixels + " --out " + out + " --update-scene " + scene);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("centre in world"));
  const std::string json = linework::testing::readText(out);
  EXPECT_THAT(json, HasSubstr("\"status\": \"ok\""));
  EXPECT_THAT(json, HasSubstr("\"centre_world_m\""));
  EXPECT_THAT(linework::testing::readText(scene), HasSubstr("Hole_RoadSide_CrossArm"));
  EXPECT_FALSE(std::filesystem::exists(out + ".tmp"));
}

TEST(FindCli, UnknownFeatureListsTheHoles) {
  const auto r = runLinework("find " + kCalib + " " + kPixels + " --feature Hole_Nowhere");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("no feature 'Hole_Nowhere'"));
  EXPECT_THAT(r.output, HasSubstr("Hole_FieldSide_CrossArm"));
}

TEST(FindCli, MalformedManualIsRefused) {
  const auto r = runLinework("find " + kCalib + " --manual '372.4,239.6;266,239'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("expected 'uL,vL:uR,vR'"));
}

TEST(FindCli, UnreadableImageIsRefused) {
  const auto r =
      runLinework("find " + kCalib + " --left /nonexistent/l.png --right /nonexistent/r.png");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--left: cannot read the image '/nonexistent/l.png'"));
}

TEST(FindCli, ImageOfTheWrongSizeIsRefused) {
  const auto dir = linework::testing::testTempDir();
  const std::string img = (dir / "small.png").string();
  ASSERT_EQ(runLinework("render --view left --width 320 --height 240 --out " + img).status, 0);
  const auto r = runLinework("find " + kCalib + " --left " + img + " --right " + img);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("is 320x240 px but the calibration"));
}
