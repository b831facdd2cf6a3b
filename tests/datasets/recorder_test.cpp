// The Recorder (datasets/recorder.hpp) and run folders (datasets/estimates.hpp): what is
// recorded reads back exactly through Dataset::open and readEstimates, an unfinished
// recording is a consistent prefix that the reader recognises, bad frames are refused
// with a status (never an exception) and the recording goes on.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <support/files.hpp>
#include <support/property.hpp>

#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>
#include <linework/datasets/recorder.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/pose.hpp>

namespace ld = linework::datasets;
namespace lm = linework::models;
namespace fs = std::filesystem;

namespace {

lm::Image noiseImage(std::mt19937_64& rng, int w, int h) {
  lm::Image im{w, h, 1, std::vector<std::uint8_t>(static_cast<size_t>(w) * h)};
  std::uniform_int_distribution<int> byte(0, 255);
  for (auto& b : im.data) b = static_cast<std::uint8_t>(byte(rng));
  return im;
}

ld::RecorderOptions options() {
  ld::RecorderOptions o;
  o.name = "recorded";
  o.joint_names = {"joint_1", "joint_2"};
  o.calibration_file = "models/robots/lw6_boom/stereo.yaml";
  o.tracked_object = "CrossArm";
  return o;
}

struct Recorded {
  std::vector<lm::StereoFrame> images;
  std::vector<ld::RecordedFrame> frames;
};

Recorded makeFrames(int n) {
  auto rng = linework::testing::rng();
  std::normal_distribution<double> g(0, 1);
  Recorded r;
  for (int k = 0; k < n; ++k) {
    lm::StereoFrame im;
    im.left = noiseImage(rng, 16, 12);
    im.right = noiseImage(rng, 16, 12);
    ld::RecordedFrame f;
    f.stamp_s = k == 0 ? 0.0 : 0.1 * k + 0.01 * std::abs(g(rng));  // frame 0 at 0 s
    f.joint_positions = Eigen::Vector2d(g(rng), g(rng));
    f.T_world_tool = lm::fromRpy({g(rng), g(rng), g(rng)}, {g(rng), g(rng), g(rng)});
    ld::PoseEstimate p;
    p.T_ref_obj = lm::fromRpy({g(rng), g(rng), 1 + std::abs(g(rng))}, {g(rng), g(rng), g(rng)});
    p.status = k == 2 ? "lost" : "ok";
    p.residual_px = 0.3 + 0.1 * std::abs(g(rng));
    f.poses.push_back(p);
    ld::PointEstimate q;
    q.name = "Hole_RoadSide_CrossArm";
    q.p_m = Eigen::Vector3d(g(rng), g(rng), g(rng));
    q.covariance_m2 = Eigen::Matrix3d::Identity() * 1e-6;
    f.points.push_back(q);
    f.truth_poses.push_back({0, "stereo_left", lm::fromRpy({g(rng), g(rng), g(rng)}, {0, 0, 0})});
    f.truth_points.push_back(
        {0, "Hole_RoadSide_CrossArm", Eigen::Vector3d(g(rng), g(rng), g(rng))});
    r.images.push_back(im);
    r.frames.push_back(f);
  }
  return r;
}

}  // namespace

TEST(Recorder, WhatIsRecordedReadsBackAsDatasetAndEstimates) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  const Recorded in = makeFrames(5);
  {
    ld::Recorder rec(dir.string(), options());
    for (std::size_t k = 0; k < in.frames.size(); ++k) {
      ASSERT_EQ(rec.record(in.images[k], in.frames[k]), ld::RecordStatus::kRecorded)
          << rec.lastError();
    }
    ASSERT_TRUE(rec.close());
    EXPECT_EQ(rec.record(in.images[0], in.frames[0]), ld::RecordStatus::kClosed);
  }
  const ld::Dataset ds = ld::Dataset::open(dir.string(), {.decode_images = true});
  ASSERT_EQ(ds.size(), 5);
  EXPECT_EQ(ds.info().joint_names, options().joint_names);
  EXPECT_FALSE(ds.calibrationPath().empty());
  const ld::Estimates est = ld::readEstimates((dir / "estimates").string(), true);
  EXPECT_EQ(est.info.object, "CrossArm");
  EXPECT_EQ(est.info.frames, 5);
  ASSERT_EQ(est.poses.size(), 5u);
  ASSERT_EQ(est.points.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    const auto& f = in.frames[static_cast<std::size_t>(k)];
    // Numbers are written with the shortest text that reads back as the same double;
    // quaternions are normalised on reading, hence 1e-12 rather than equality.
    EXPECT_EQ(ds.frame(k).stamp_s, f.stamp_s);
    EXPECT_EQ(ds.frame(k).joint_positions, f.joint_positions);
    EXPECT_TRUE(ds.frame(k).T_world_tool->isApprox(*f.T_world_tool, 1e-12));
    EXPECT_EQ(ds.loadFrame(k).left.data, in.images[static_cast<std::size_t>(k)].left.data);
    EXPECT_EQ(est.poses[k].frame, k);
    EXPECT_EQ(est.poses[k].object, "CrossArm");  // the default object filled in
    EXPECT_EQ(est.poses[k].status, f.poses[0].status);
    EXPECT_DOUBLE_EQ(est.poses[k].residual_px, f.poses[0].residual_px);
    EXPECT_TRUE(est.poses[k].T_ref_obj.isApprox(f.poses[0].T_ref_obj, 1e-12));
    EXPECT_EQ(est.points[k].p_m, f.points[0].p_m);
    EXPECT_EQ(est.points[k].covariance_m2, f.points[0].covariance_m2);
    EXPECT_TRUE(ds.groundTruthPose(k, "stereo_left")->isApprox(f.truth_poses[0].T_world_x, 1e-12));
    EXPECT_EQ(*ds.groundTruthPoint(k, "Hole_RoadSide_CrossArm"), f.truth_points[0].p_world_m);
  }
}

TEST(Recorder, AnUnfinishedRecordingIsAConsistentPrefixThatTheReaderNames) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  const Recorded in = makeFrames(3);
  auto rec = std::make_unique<ld::Recorder>(dir.string(), options());
  for (std::size_t k = 0; k < 3; ++k)
    ASSERT_EQ(rec->record(in.images[k], in.frames[k]), ld::RecordStatus::kRecorded);
  // Before close (a process that died here): every line is on disk, dataset.yaml is not.
  const std::string frames = linework::testing::readText(dir / "frames.csv");
  EXPECT_EQ(std::count(frames.begin(), frames.end(), '\n'), 4);  // header + 3 frames
  const std::string poses = linework::testing::readText(dir / "estimates" / "poses.csv");
  EXPECT_EQ(std::count(poses.begin(), poses.end(), '\n'), 4);
  try {
    ld::Dataset::open(dir.string());
    FAIL() << "opened an unfinished recording";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "dataset.yaml").string() +
                  ": no dataset.yaml: not a Linework dataset, or its writer did not finish "
                  "(frames.csv exists)");
  }
  try {
    ld::readEstimates((dir / "estimates").string(), true);
    FAIL() << "read unfinished estimates";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "estimates" / "run.yaml").string() +
                  ": no run.yaml: not a Linework run folder, or its writer did not finish "
                  "(poses.csv exists)");
  }
  rec.reset();  // the destructor closes
  EXPECT_EQ(ld::Dataset::open(dir.string()).size(), 3);
}

TEST(Recorder, BadFramesAreRejectedWithoutThrowingAndTheRecordingGoesOn) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  Recorded in = makeFrames(4);
  ld::Recorder rec(dir.string(), options());
  ASSERT_EQ(rec.record(in.images[0], in.frames[0]), ld::RecordStatus::kRecorded);

  ld::RecordedFrame wrong_joints = in.frames[1];
  wrong_joints.joint_positions = Eigen::Vector3d(0, 0, 0);
  EXPECT_EQ(rec.record(in.images[1], wrong_joints), ld::RecordStatus::kRejected);
  EXPECT_EQ(rec.lastError(), "frame 1: 3 joint positions, the dataset has 2 joints");

  ld::RecordedFrame old_stamp = in.frames[1];
  old_stamp.stamp_s = in.frames[0].stamp_s;
  EXPECT_EQ(rec.record(in.images[1], old_stamp), ld::RecordStatus::kRejected);
  EXPECT_EQ(rec.lastError(), "frame 1: stamp 0 s is not after 0 s");

  lm::StereoFrame small = in.images[1];
  small.left = lm::Image{8, 6, 1, std::vector<std::uint8_t>(48)};
  small.right = small.left;
  EXPECT_EQ(rec.record(small, in.frames[1]), ld::RecordStatus::kRejected);
  EXPECT_EQ(rec.lastError(), "frame 1: image size or channels differ from frame 0");

  ld::RecordedFrame bad_ref = in.frames[1];
  bad_ref.poses[0].ref = "base";
  EXPECT_EQ(rec.record(in.images[1], bad_ref), ld::RecordStatus::kRejected);
  EXPECT_EQ(rec.lastError(), "frame 1: pose ref 'base' must be left_camera or world");

  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_EQ(rec.record(in.images[k], in.frames[k]), ld::RecordStatus::kRecorded);
  }
  ASSERT_TRUE(rec.close());
  const ld::Dataset ds = ld::Dataset::open(dir.string());
  EXPECT_EQ(ds.size(), 4);
  EXPECT_EQ(ld::readEstimates((dir / "estimates").string()).poses.size(), 4u);
}

TEST(Recorder, RefusesAFolderThatHoldsADatasetUnlessOverwriting) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  { ld::Recorder rec(dir.string(), options()); }
  try {
    ld::Recorder again(dir.string(), options());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              dir.string() + ": already holds a dataset (overwrite it explicitly)");
  }
  ld::RecorderOptions o = options();
  o.overwrite = true;
  EXPECT_NO_THROW(ld::Recorder(dir.string(), o));
}

TEST(Estimates, ReaderNamesFileLineAndFrame) {
  const fs::path dir = linework::testing::testTempDir();
  const std::string header = "frame,tx,ty,tz,qx,qy,qz,qw,status\n";
  linework::testing::writeText(dir / "poses.csv",
                               header + "0,0,0,1,0,0,0,1,ok\n1,0,0,1,0,0,0.5,1,ok\n");
  try {
    ld::readEstimates(dir.string());
    FAIL();
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "poses.csv").string() +
                                         ":3: frame 1: quaternion norm 1.118033988749895 is not 1");
  }
  linework::testing::writeText(dir / "poses.csv",
                               header + "3,0,0,1,0,0,0,1,ok\n2,0,0,1,0,0,0,1,ok\n");
  try {
    ld::readEstimates(dir.string());
    FAIL();
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "poses.csv").string() + ":3: frame 2: out of order (after frame 3)");
  }
  linework::testing::writeText(dir / "poses.csv", "frame,x\n");
  EXPECT_THROW(ld::readEstimates(dir.string()), lm::ParseError);
}
