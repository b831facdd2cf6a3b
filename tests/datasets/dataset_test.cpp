// The dataset format (datasets/dataset.hpp, datasets/FORMAT.md): what is written
// reads back exactly, and each kind of damage is reported naming file, line and frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <support/files.hpp>
#include <support/property.hpp>

#include <linework/datasets/dataset.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

namespace ld = linework::datasets;
namespace lm = linework::models;
namespace fs = std::filesystem;
using linework::testing::readText;
using linework::testing::writeText;

namespace {

lm::Image noiseImage(std::mt19937_64& rng, int w, int h, int channels) {
  lm::Image im{w, h, channels, std::vector<std::uint8_t>(static_cast<size_t>(w) * h * channels)};
  std::uniform_int_distribution<int> byte(0, 255);
  for (auto& b : im.data) b = static_cast<std::uint8_t>(byte(rng));
  return im;
}

ld::DatasetInfo info() {
  ld::DatasetInfo i;
  i.name = "unit";
  i.description = "written by dataset_test";
  i.joint_names = {"joint_1", "joint_2"};
  i.has_depth = true;
  i.has_tool_pose = true;
  return i;
}

// Writes `frames` frames of seeded noise images; returns the frames written.
std::vector<lm::StereoFrame> writeDataset(const fs::path& dir, int frames) {
  auto rng = linework::testing::rng();
  std::normal_distribution<double> n(0, 1);
  ld::DatasetWriter writer(dir.string(), info(), "models/robots/lw6_boom/stereo.yaml");
  std::vector<lm::StereoFrame> written;
  for (int k = 0; k < frames; ++k) {
    lm::StereoFrame f;
    f.left = noiseImage(rng, 32, 24, 3);
    f.right = noiseImage(rng, 32, 24, 3);
    f.depth_left = {32, 24, std::vector<float>(32 * 24)};
    for (auto& d : f.depth_left.depth_m) d = static_cast<float>(1.0 + 0.5 * std::abs(n(rng)));
    const auto T = lm::fromRpy({n(rng), n(rng), n(rng)}, {n(rng), n(rng), n(rng)});
    writer.addFrame(0.1 * k, f, Eigen::Vector2d(n(rng), n(rng)), T);
    writer.addGroundTruthPose(k, "Hole_RoadSide_CrossArm", T);
    writer.addGroundTruthPoint(k, "bolt_tip", T.translation());
    written.push_back(std::move(f));
  }
  writer.close();
  return written;
}

std::string openError(const fs::path& dir) {
  try {
    ld::Dataset::open(dir.string());
  } catch (const lm::ParseError& e) {
    return e.what();
  }
  return "(no error)";
}

void replaceInFile(const fs::path& file, const std::string& from, const std::string& to) {
  std::string text = readText(file);
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  writeText(file, text);
}

}  // namespace

TEST(Dataset, WriteReadRoundTrip) {
  const fs::path dir = linework::testing::testTempDir() / "ds";
  const auto written = writeDataset(dir, 5);
  const ld::Dataset ds = ld::Dataset::open(dir.string(), {.decode_images = true});
  ASSERT_EQ(ds.size(), 5);
  EXPECT_EQ(ds.info().name, "unit");
  EXPECT_EQ(ds.info().joint_names, (std::vector<std::string>{"joint_1", "joint_2"}));
  EXPECT_EQ(ds.info().width_px, 32);
  EXPECT_TRUE(fs::exists(ds.calibrationPath()));
  for (int k = 0; k < 5; ++k) {
    const lm::StereoFrame f = ds.loadFrame(k);
    EXPECT_EQ(f.left.data, written[k].left.data) << "frame " << k;  // PNG is lossless
    EXPECT_EQ(f.right.data, written[k].right.data) << "frame " << k;
    // Depth is stored in units of depth_scale_m: rounding error at most half a unit.
    for (size_t i = 0; i < f.depth_left.depth_m.size(); ++i) {
      ASSERT_NEAR(f.depth_left.depth_m[i], written[k].depth_left.depth_m[i],
                  0.5 * ds.info().depth_scale_m + 1e-6);
    }
    EXPECT_DOUBLE_EQ(ds.frame(k).stamp_s, 0.1 * k);
    // Numbers are written with the shortest round-trip text: exact.
    const auto gt = ds.groundTruthPose(k, "Hole_RoadSide_CrossArm");
    ASSERT_TRUE(gt.has_value());
    EXPECT_LT((gt->matrix() - ds.frame(k).T_world_tool->matrix()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(*ds.groundTruthPoint(k, "bolt_tip"), gt->translation());
  }
  EXPECT_FALSE(ds.groundTruthPose(0, "nothing").has_value());
}

TEST(Dataset, WriterRefusesToOverwriteAndBadFrames) {
  const fs::path dir = linework::testing::testTempDir() / "ds";
  writeDataset(dir, 1);
  EXPECT_THROW(ld::DatasetWriter(dir.string(), info()), std::runtime_error);
  ld::DatasetWriter w(dir.string(), info(), "", {.overwrite = true});
  auto rng = linework::testing::rng();
  lm::StereoFrame f;
  f.left = noiseImage(rng, 8, 8, 1);
  f.right = noiseImage(rng, 8, 8, 1);
  f.depth_left = {8, 8, std::vector<float>(64, 1.0f)};
  try {
    w.addFrame(0.0, f, Eigen::VectorXd(3), Eigen::Isometry3d::Identity());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "frame 0: 3 joint positions, the dataset has 2 joints");
  }
  w.addFrame(1.0, f, Eigen::Vector2d::Zero(), Eigen::Isometry3d::Identity());
  try {
    w.addFrame(1.0, f, Eigen::Vector2d::Zero(), Eigen::Isometry3d::Identity());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "frame 1: stamp 1 s is not after 1 s");
  }
  f.right = noiseImage(rng, 9, 8, 1);
  EXPECT_THROW(w.addFrame(2.0, f, Eigen::Vector2d::Zero(), Eigen::Isometry3d::Identity()),
               std::invalid_argument);
}

TEST(Dataset, UnfinishedDatasetIsRecognised) {
  const fs::path dir = linework::testing::testTempDir() / "ds";
  writeDataset(dir, 2);
  fs::remove(dir / "dataset.yaml");
  EXPECT_EQ(openError(dir), (dir / "dataset.yaml").string() +
                                ": no dataset.yaml: not a Linework dataset, or its writer did "
                                "not finish (frames.csv exists)");
}

TEST(Dataset, MissingFrameIsNamed) {
  const fs::path dir = linework::testing::testTempDir() / "ds";
  writeDataset(dir, 4);
  // Drop line 3 (frame 1) from frames.csv.
  std::string text = readText(dir / "frames.csv");
  const size_t a = text.find("\n1,") + 1;
  text.erase(a, text.find('\n', a) + 1 - a);
  writeText(dir / "frames.csv", text);
  EXPECT_EQ(openError(dir),
            (dir / "frames.csv").string() + ":3: frame 1 is missing (this line is frame 2)");
}

TEST(Dataset, MissingAndUnreadableImagesAreNamed) {
  const fs::path dir = linework::testing::testTempDir() / "ds";
  writeDataset(dir, 3);
  fs::remove(dir / "right" / "000002.png");
  EXPECT_EQ(openError(dir), (dir / "frames.csv").string() +
                                ":4: frame 2: right image 'right/000002.png' does not exist");
  writeText(dir / "right" / "000002.png", "not a png");
  const ld::Dataset ds = ld::Dataset::open(dir.string());  // existence only
  try {
    ds.loadFrame(2);
    FAIL();
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "right/000002.png").string() + ": frame 2: unreadable image");
  }
  // With decode_images the same damage is found at open.
  EXPECT_THROW(ld::Dataset::open(dir.string(), {.decode_images = true}), lm::ParseError);
}

TEST(Dataset, TimestampsOutOfOrderAreNamed) {
  const fs::path dir = linework::testing::testTempDir() / "ds";
  writeDataset(dir, 3);
  replaceInFile(dir / "frames.csv", "\n2,0.2", "\n2,0.05");
  EXPECT_EQ(openError(dir),
            (dir / "frames.csv").string() + ":4: frame 2: stamp 0.05 s is not after 0.1 s");
}

TEST(Dataset, DescriptionAndGroundTruthAreChecked) {
  const fs::path dir = linework::testing::testTempDir() / "ds";
  writeDataset(dir, 2);
  const std::string yaml = readText(dir / "dataset.yaml");
  replaceInFile(dir / "dataset.yaml", "frame_count: 2", "frame_count: 3");
  EXPECT_EQ(openError(dir), (dir / "dataset.yaml").string() +
                                ":6:14: frame_count is 3 but frames.csv has 2 frames");
  writeText(dir / "dataset.yaml", yaml);
  replaceInFile(dir / "dataset.yaml", "format: linework-dataset", "format: other");
  EXPECT_EQ(openError(dir),
            (dir / "dataset.yaml").string() + ":2:9: format must be 'linework-dataset'");
  writeText(dir / "dataset.yaml", yaml);
  replaceInFile(dir / "groundtruth" / "points.csv", "\n1,bolt_tip", "\n7,bolt_tip");
  EXPECT_EQ(openError(dir), (dir / "groundtruth" / "points.csv").string() +
                                ":3: frame 7 is not in the dataset (2 frames)");
}
