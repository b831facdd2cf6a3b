// ReplayHardware (datasets/replay_hardware.hpp): a recording made with the Recorder comes
// back as hardware: frames in order with their exact stamps and pixels, an arm and a
// platform that read the recorded joints of the grabbed frame and refuse to move, a clock
// that follows the stamps, and constructor errors that say what is wrong with the folder.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <mutex>
#include <set>
#include <support/default_models.hpp>
#include <support/files.hpp>
#include <thread>

#include <linework/datasets/recorder.hpp>
#include <linework/datasets/replay_hardware.hpp>

namespace ld = linework::datasets;
namespace lm = linework::models;
namespace fs = std::filesystem;
using lm::DeviceStatus;

namespace {

constexpr int kWidth = 16;
constexpr int kHeight = 12;

/// A gradient with the frame index and the side (0 left, 1 right) in the pixel values.
lm::Image pattern(int frame, int side) {
  lm::Image im{kWidth, kHeight, 3, std::vector<std::uint8_t>(kWidth * kHeight * 3)};
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u)
      for (int c = 0; c < 3; ++c)
        im.data[static_cast<std::size_t>((v * kWidth + u) * 3 + c)] =
            static_cast<std::uint8_t>((7 * u + 13 * v + 31 * frame + 50 * c + 100 * side) % 256);
  return im;
}

double stampOf(int frame) { return 0.5 + 0.1 * frame + 1e-7 * frame * frame; }

/// The recording's columns: an extra joint first, then the Robot DB's platform and arm
/// joints, so the replay has to pick its columns by name.
std::vector<std::string> recordedJoints() {
  std::vector<std::string> names = {"camera_pan"};
  for (const auto& n : linework::testing::lw6().platformJointNames()) names.push_back(n);
  for (const auto& n : linework::testing::lw6().armJointNames()) names.push_back(n);
  return names;
}

/// Recorded position of column j at frame k.
double positionOf(int frame, std::size_t column) { return 0.01 * (column + 1) + 0.1 * frame; }

struct Recording {
  std::vector<std::string> joint_names = recordedJoints();
  bool has_right = true;
  bool with_calibration = true;
  int frames = 4;
};

void record(const fs::path& dir, const Recording& what) {
  ld::RecorderOptions o;
  o.name = "replayed";
  o.joint_names = what.joint_names;
  o.has_right = what.has_right;
  o.has_tool_pose = false;
  if (what.with_calibration) o.calibration_file = linework::testing::lw6().stereo->calibration_path;
  ld::Recorder rec(dir.string(), o);
  for (int k = 0; k < what.frames; ++k) {
    lm::StereoFrame images;
    images.left = pattern(k, 0);
    if (what.has_right) images.right = pattern(k, 1);
    ld::RecordedFrame f;
    f.stamp_s = stampOf(k);
    f.joint_positions.resize(static_cast<Eigen::Index>(what.joint_names.size()));
    for (std::size_t j = 0; j < what.joint_names.size(); ++j)
      f.joint_positions[static_cast<Eigen::Index>(j)] = positionOf(k, j);
    ASSERT_EQ(rec.record(images, f), ld::RecordStatus::kRecorded) << rec.lastError();
  }
  ASSERT_TRUE(rec.close()) << rec.lastError();
}

/// The rig the user believes when the recording has no calibration.
lm::StereoRig userRig() {
  lm::StereoRig rig{lm::PinholeCamera(kWidth, kHeight, 100, 100, 7.5, 5.5),
                    lm::PinholeCamera(kWidth, kHeight, 101, 101, 7.5, 5.5)};
  rig.T_left_right.translation() = Eigen::Vector3d(0.1, 0, 0);
  return rig;
}

/// Expected arm or platform positions at `frame`: the recorded columns of `names`.
Eigen::VectorXd expectedPositions(int frame, const std::vector<std::string>& names) {
  const std::vector<std::string> columns = recordedJoints();
  Eigen::VectorXd q(static_cast<Eigen::Index>(names.size()));
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto it = std::find(columns.begin(), columns.end(), names[i]);
    q[static_cast<Eigen::Index>(i)] =
        positionOf(frame, static_cast<std::size_t>(it - columns.begin()));
  }
  return q;
}

std::string constructionError(const fs::path& dir) {
  try {
    ld::ReplayHardware replay(dir.string(), linework::testing::lw6(), userRig());
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(ReplayHardware, FramesComeBackInOrderWithExactStampsAndPixelsThenEndOfStream) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  record(dir, {});
  ld::ReplayHardware replay(dir.string(), linework::testing::lw6(), userRig());
  lm::StereoCamera& stereo = *replay.devices().stereo;
  for (int k = 0; k < 4; ++k) {
    lm::StereoFrame frame;
    ASSERT_EQ(stereo.grab(frame), DeviceStatus::kOk) << stereo.lastError();
    EXPECT_EQ(frame.index, k);
    EXPECT_EQ(frame.stamp_s, stampOf(k));
    EXPECT_EQ(frame.left.stamp_s, stampOf(k));
    EXPECT_EQ(frame.frame_id, "stereo_left");
    const lm::Image left = pattern(k, 0);
    const lm::Image right = pattern(k, 1);
    EXPECT_EQ(frame.left.width, kWidth);
    EXPECT_EQ(frame.left.height, kHeight);
    EXPECT_EQ(frame.left.channels, 3);
    EXPECT_EQ(frame.left.data, left.data);
    EXPECT_EQ(frame.right.data, right.data);
    EXPECT_TRUE(frame.depth_left.depth_m.empty());
  }
  const std::string end = "replay " + dir.string() + ": no more frames (4 recorded)";
  lm::StereoFrame frame;
  frame.index = -7;
  EXPECT_EQ(stereo.grab(frame), DeviceStatus::kEndOfStream);
  EXPECT_EQ(stereo.lastError(), end);
  EXPECT_EQ(frame.index, -7);  // outputs unchanged
  EXPECT_EQ(stereo.grab(frame), DeviceStatus::kEndOfStream);
  EXPECT_EQ(stereo.lastError(), end);
}

TEST(ReplayHardware, ArmAndPlatformReadTheRecordedJointsOfTheGrabbedFrame) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  record(dir, {});
  const lm::RobotModel& robot = linework::testing::lw6();
  ld::ReplayHardware replay(dir.string(), robot, userRig());
  lm::HardwareSet& hw = replay.devices();
  EXPECT_EQ(hw.arm->jointNames(), robot.armJointNames());
  EXPECT_EQ(hw.arm->dof(), 6);
  EXPECT_EQ(hw.platform->jointNames(), robot.platformJointNames());
  EXPECT_EQ(hw.platform->dof(), static_cast<int>(robot.platformJointNames().size()));

  auto expectFrame = [&](int k) {
    lm::ArmState arm;
    lm::ArmState platform;
    ASSERT_EQ(hw.arm->read(arm), DeviceStatus::kOk);
    ASSERT_EQ(hw.platform->read(platform), DeviceStatus::kOk);
    EXPECT_EQ(arm.position, expectedPositions(k, robot.armJointNames())) << "frame " << k;
    EXPECT_EQ(platform.position, expectedPositions(k, robot.platformJointNames()));
    EXPECT_EQ(arm.velocity, Eigen::VectorXd::Zero(6));
    EXPECT_EQ(arm.effort, Eigen::VectorXd::Zero(6));
    EXPECT_EQ(platform.velocity.size(), platform.position.size());
    EXPECT_EQ(arm.stamp_s, stampOf(k));
    EXPECT_EQ(platform.stamp_s, stampOf(k));
  };
  expectFrame(0);  // before any grab
  lm::StereoFrame frame;
  for (int k = 0; k < 4; ++k) {
    ASSERT_EQ(hw.stereo->grab(frame), DeviceStatus::kOk);
    expectFrame(k);
  }
  ASSERT_EQ(hw.stereo->grab(frame), DeviceStatus::kEndOfStream);
  expectFrame(3);  // the last frame stays
}

TEST(ReplayHardware, NothingMovesAndTheSetSaysWhy) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  record(dir, {});
  ld::ReplayHardware replay(dir.string(), linework::testing::lw6(), userRig());
  lm::HardwareSet& hw = replay.devices();
  EXPECT_EQ(hw.name, "replay of " + dir.string());
  EXPECT_EQ(hw.validate(), "");
  EXPECT_FALSE(hw.can_move);
  EXPECT_EQ(hw.why_not_moving, "the hardware is a recording (replay of " + dir.string() +
                                   "): its arm and platform cannot move");
  EXPECT_EQ(hw.wrist_ft, nullptr);
  EXPECT_EQ(hw.gripper, nullptr);
  EXPECT_EQ(hw.bolt_features, nullptr);
  EXPECT_EQ(hw.picker, nullptr);
  EXPECT_EQ(hw.renderer, nullptr);
  ASSERT_NE(hw.stereo, nullptr);

  EXPECT_EQ(hw.arm->lastError(), "");
  EXPECT_EQ(hw.arm->commandPosition(Eigen::VectorXd::Zero(6)), DeviceStatus::kUnsupported);
  EXPECT_EQ(hw.arm->lastError(),
            "the hardware is a recording (replay of " + dir.string() + "): its arm cannot move");
  EXPECT_EQ(hw.platform->commandPosition(Eigen::VectorXd::Zero(hw.platform->dof())),
            DeviceStatus::kUnsupported);
  EXPECT_EQ(hw.platform->lastError(), "the hardware is a recording (replay of " + dir.string() +
                                          "): its platform cannot move");
  lm::ArmState arm;
  ASSERT_EQ(hw.arm->read(arm), DeviceStatus::kOk);
  EXPECT_EQ(arm.position, expectedPositions(0, linework::testing::lw6().armJointNames()));
}

TEST(ReplayHardware, TheClockFollowsTheStampsAndCountsWaitsWithoutGoingBack) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  record(dir, {});
  ld::ReplayHardware replay(dir.string(), linework::testing::lw6(), userRig());
  lm::HardwareSet& hw = replay.devices();
  lm::StereoFrame frame;
  EXPECT_EQ(hw.clock->now_s(), stampOf(0));
  EXPECT_EQ(hw.clock->waitFor(0.01), DeviceStatus::kOk);
  EXPECT_EQ(hw.clock->now_s(), stampOf(0) + 0.01);
  ASSERT_EQ(hw.stereo->grab(frame), DeviceStatus::kOk);  // frame 0: before now, stays
  EXPECT_EQ(hw.clock->now_s(), stampOf(0) + 0.01);
  ASSERT_EQ(hw.stereo->grab(frame), DeviceStatus::kOk);  // frame 1
  EXPECT_EQ(hw.clock->now_s(), stampOf(1));
  EXPECT_EQ(hw.clock->waitFor(1.0), DeviceStatus::kOk);
  EXPECT_EQ(hw.clock->now_s(), stampOf(1) + 1.0);
  ASSERT_EQ(hw.stereo->grab(frame), DeviceStatus::kOk);  // frame 2 is before now: no step back
  EXPECT_EQ(hw.clock->now_s(), stampOf(1) + 1.0);
  EXPECT_EQ(hw.clock->waitFor(0.0), DeviceStatus::kInvalidInput);
  EXPECT_EQ(hw.clock->lastError(),
            "replay " + dir.string() + ": waitFor period must be finite and > 0, got 0 s");
  EXPECT_EQ(hw.clock->now_s(), stampOf(1) + 1.0);
}

TEST(ReplayHardware, TheRigIsTheRecordingsCalibrationElseTheUsers) {
  const fs::path with = linework::testing::testTempDir() / "with";
  const fs::path without = with.parent_path() / "without";
  record(with, {});
  record(without, {.with_calibration = false});
  ld::ReplayHardware a(with.string(), linework::testing::lw6(), userRig());
  EXPECT_EQ(a.devices().stereo->rig().left.width(), 640);  // models/robots/lw6_boom/stereo.yaml
  EXPECT_NEAR(a.devices().stereo->rig().baselineMetres(), 0.30, 1e-12);
  ld::ReplayHardware b(without.string(), linework::testing::lw6(), userRig());
  EXPECT_EQ(b.devices().stereo->rig().left.width(), kWidth);
  EXPECT_EQ(b.devices().stereo->rig().right.fx(), 101);
  EXPECT_EQ(b.dataset().size(), 4);
}

TEST(ReplayHardware, AnImageThatCannotBeDecodedIsAFaultAndTheReplayGoesOn) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  record(dir, {});
  linework::testing::writeText(dir / "left" / "000001.png", "not a png");
  ld::ReplayHardware replay(dir.string(), linework::testing::lw6(), userRig());
  lm::HardwareSet& hw = replay.devices();
  lm::StereoFrame frame;
  ASSERT_EQ(hw.stereo->grab(frame), DeviceStatus::kOk);
  EXPECT_EQ(hw.stereo->grab(frame), DeviceStatus::kFault);
  EXPECT_EQ(hw.stereo->lastError(), "replay " + dir.string() + ": " +
                                        (dir / "left" / "000001.png").string() +
                                        ": frame 1: unreadable image");
  EXPECT_EQ(frame.index, 0);
  lm::ArmState arm;
  ASSERT_EQ(hw.arm->read(arm), DeviceStatus::kOk);
  EXPECT_EQ(arm.stamp_s, stampOf(0));  // the arm stays at the frame last delivered
  ASSERT_EQ(hw.stereo->grab(frame), DeviceStatus::kOk);
  EXPECT_EQ(frame.index, 2);
}

TEST(ReplayHardware, GrabsFromSeveralThreadsDeliverEveryFrameOnce) {
  const fs::path dir = linework::testing::testTempDir() / "rec";
  record(dir, {.frames = 12});
  ld::ReplayHardware replay(dir.string(), linework::testing::lw6(), userRig());
  lm::HardwareSet& hw = replay.devices();
  std::mutex mutex;
  std::multiset<std::int64_t> seen;
  std::atomic<bool> done{false};
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&] {
      lm::StereoFrame frame;
      while (hw.stereo->grab(frame) == DeviceStatus::kOk) {
        EXPECT_EQ(frame.left.data, pattern(static_cast<int>(frame.index), 0).data);
        std::lock_guard lock(mutex);
        seen.insert(frame.index);
      }
    });
  }
  std::thread reader([&] {
    lm::ArmState arm;
    double last = 0;
    while (!done) {
      ASSERT_EQ(hw.arm->read(arm), DeviceStatus::kOk);
      EXPECT_GE(arm.stamp_s, last);
      last = arm.stamp_s;
      EXPECT_GE(hw.clock->now_s(), arm.stamp_s);
    }
  });
  for (auto& t : threads) t.join();
  done = true;
  reader.join();
  std::multiset<std::int64_t> all;
  for (std::int64_t k = 0; k < 12; ++k) all.insert(k);
  EXPECT_EQ(seen, all);
  lm::ArmState arm;
  ASSERT_EQ(hw.arm->read(arm), DeviceStatus::kOk);
  EXPECT_EQ(arm.stamp_s, stampOf(11));
}

TEST(ReplayHardware, ConstructorErrorsSayWhatIsWrongWithTheFolder) {
  const fs::path root = linework::testing::testTempDir();
  const fs::path none = root / "none";
  EXPECT_EQ(constructionError(none), "replay " + none.string() + ": no such folder");

  const fs::path empty = root / "empty";
  fs::create_directories(empty);
  EXPECT_EQ(constructionError(empty), "replay " + empty.string() + ": " +
                                          (empty / "dataset.yaml").string() +
                                          ": no dataset.yaml: not a Linework dataset");

  const fs::path unfinished = root / "unfinished";
  fs::create_directories(unfinished);
  linework::testing::writeText(unfinished / "frames.csv", "frame,stamp_s,left\n");
  EXPECT_EQ(constructionError(unfinished),
            "replay " + unfinished.string() + ": " + (unfinished / "dataset.yaml").string() +
                ": no dataset.yaml: not a Linework dataset, or its writer did not finish "
                "(frames.csv exists)");

  const fs::path mono = root / "mono";
  record(mono, {.has_right = false});
  EXPECT_EQ(constructionError(mono),
            "replay " + mono.string() +
                ": the recording has no right images; the stereo camera needs both");

  const fs::path no_joint_3 = root / "no_joint_3";
  std::vector<std::string> joints = recordedJoints();
  joints.erase(std::find(joints.begin(), joints.end(), "joint_3"));
  record(no_joint_3, {.joint_names = joints});
  EXPECT_EQ(
      constructionError(no_joint_3),
      "replay " + no_joint_3.string() + ": the recording has no joint 'joint_3' of the Robot DB");

  const fs::path no_frames = root / "no_frames";
  record(no_frames, {.frames = 0});
  EXPECT_EQ(constructionError(no_frames),
            "replay " + no_frames.string() + ": the recording has no frames");
}
