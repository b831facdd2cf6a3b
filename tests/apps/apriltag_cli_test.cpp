// `linework apriltag` as a user runs it: a rendered tag (sim::TargetRenderer, a
// one-tag grid with libapriltag's 1-bit border) and a blank image, the poses.csv it
// writes, and its refusals.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/pose.hpp>
#include <linework/sim/targets.hpp>
#include <linework/vision/overlay.hpp>

#include "support/cli.hpp"
#include "support/files.hpp"

namespace lw = linework;
namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {

const lw::models::PinholeCamera kCamera(640, 480, 554.26, 554.26, 319.5, 239.5);
const std::string kIntrinsics = "--intrinsics 554.26,554.26,319.5,239.5";

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  for (std::string f; std::getline(in, f, ',');) out.push_back(f);
  return out;
}

}  // namespace

TEST(AprilTagCli, WritesEachTagsPoseAndCovariance) {
  const fs::path dir = lw::testing::testTempDir();
  fs::create_directories(dir / "images");
  lw::sim::AprilGridSpec spec;
  spec.tag_cols = spec.tag_rows = 1;
  spec.tag_size_m = 0.08;
  spec.first_id = 5;
  spec.border_bits = 1;
  lw::sim::TargetRenderer renderer(lw::sim::aprilGridTexture(spec, 4000));
  const Eigen::Isometry3d T_cam_target = lw::models::fromRotationVector(
      Eigen::Vector3d(-0.05, 0.02, 0.5), Eigen::Vector3d(M_PI - 0.4, 0.0, 0.1));
  lw::models::Image tag;
  ASSERT_EQ(renderer.render(kCamera, T_cam_target, tag), lw::sim::RenderStatus::kOk);
  lw::vision::writePng((dir / "images" / "a_tag.png").string(), tag);
  lw::models::Image blank{640, 480, 1, std::vector<std::uint8_t>(640 * 480, 128), 0.0};
  lw::vision::writePng((dir / "images" / "b_blank.png").string(), blank);

  const std::string out = (dir / "poses.csv").string();
  const auto r =
      lw::testing::runLinework("apriltag --images '" + (dir / "images").string() + "/*.png' " +
                               kIntrinsics + " --tag-size 0.08 --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("1 tag pose(s) in 1 of 2 image(s) -> " + out));
  std::ifstream in(out);
  std::string header, line, extra;
  ASSERT_TRUE(std::getline(in, header));
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_FALSE(std::getline(in, extra)) << "one tag in one image, got also: " << extra;
  const auto h = splitCsv(header), f = splitCsv(line);
  ASSERT_EQ(h.size(), 12u + 21u);
  EXPECT_EQ(h[0], "image");
  EXPECT_EQ(h[12], "c00");
  EXPECT_EQ(h.back(), "c55");
  ASSERT_EQ(f.size(), h.size());
  EXPECT_EQ(f[0], (dir / "images" / "a_tag.png").string());
  EXPECT_EQ(f[1], "5");
  EXPECT_EQ(f[2], "ok");
  // The tag frame is at the centre of the grid's tag, (S/2, S/2, 0) of the target. The
  // bounds are apriltag_test's (libapriltag's 0.1-0.2 px corner bias at ~90 px: <= ~1 mm,
  // ~0.5 deg; 3 mm and 1 deg).
  Eigen::Isometry3d T_target_tag = Eigen::Isometry3d::Identity();
  T_target_tag.translation() = Eigen::Vector3d(0.04, 0.04, 0);
  const Eigen::Isometry3d truth = T_cam_target * T_target_tag;
  const Eigen::Vector3d t(std::stod(f[3]), std::stod(f[4]), std::stod(f[5]));
  const Eigen::Quaterniond q(std::stod(f[9]), std::stod(f[6]), std::stod(f[7]), std::stod(f[8]));
  EXPECT_LT((t - truth.translation()).norm(), 0.003);
  EXPECT_LT(lw::models::rotationDistance(q.toRotationMatrix(), truth.linear()), M_PI / 180);
  EXPECT_NEAR(q.norm(), 1.0, 1e-9);
  // The covariance's diagonal (c00, c11, ..., c55 at upper-triangle positions) is positive.
  int k = 12;
  for (int i = 0; i < 6; ++i) {
    EXPECT_GT(std::stod(f[static_cast<size_t>(k)]), 0.0) << "c" << i << i;
    k += 6 - i;
  }

  // Only the blank image: nothing found is a failed job (1), the file still written.
  const auto none =
      lw::testing::runLinework("apriltag --images '" + (dir / "images").string() + "/b_*.png' " +
                               kIntrinsics + " --tag-size 0.08 --out " + out);
  EXPECT_EQ(none.status, 1) << none.output;
  EXPECT_THAT(none.output, HasSubstr("0 tag pose(s) in 0 of 1 image(s)"));
}

TEST(AprilTagCli, RefusesBadInputSayingWhat) {
  const fs::path dir = lw::testing::testTempDir();
  const std::string out = (dir / "p.csv").string();
  const std::string images = "--images '" + (dir / "none").string() + "/*.png'";
  auto run = [&](const std::string& args) { return lw::testing::runLinework("apriltag " + args); };
  auto r = run(images + " " + kIntrinsics + " --tag-size 0.08 --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --images '" + (dir / "none").string() +
                                  "/*.png' matches no file (quote the pattern so that the "
                                  "shell does not expand it)"));
  r = run(images + " " + kIntrinsics + " --family tag25h9 --tag-size 0.08 --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --family 'tag25h9' is not supported: Linework "
                                  "detects tag36h11 only"));
  fs::create_directories(dir / "im");
  lw::vision::writePng((dir / "im" / "a.png").string(),
                       {640, 480, 1, std::vector<std::uint8_t>(640 * 480, 0), 0.0});
  lw::vision::writePng((dir / "im" / "x.png").string(),
                       {64, 48, 1, std::vector<std::uint8_t>(64 * 48, 0), 0.0});
  r = run("--images '" + (dir / "im").string() + "/*.png' --tag-size 0.08 --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output,
              HasSubstr("linework: give the camera: exactly one of --intrinsics and --calib"));
  r = run("--images '" + (dir / "im").string() +
          "/*.png' --intrinsics 500,500,32 --tag-size 0.08 --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --intrinsics must be fx,fy,cx,cy (pixels, fx and "
                                  "fy > 0), got '500,500,32'"));
  r = run("--images '" + (dir / "im").string() + "/*.png' " + kIntrinsics +
          " --tag-size 0.08 --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("x.png: the image is 64x48 px but the camera is 640x480 px"));
  // An --out under a file cannot be made (a missing folder would be).
  linework::testing::writeText(dir / "file", "x");
  r = run("--images '" + (dir / "im").string() + "/*.png' " + kIntrinsics +
          " --tag-size 0.08 --out " + (dir / "file" / "p.csv").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("linework: --out '" + (dir / "file" / "p.csv").string() + "': '" +
                                  (dir / "file").string() + "' is not a folder"));
}
